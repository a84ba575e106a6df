"""Baxter drivers: the real robot through rosbridge (:mod:`.rosbridge`)."""
