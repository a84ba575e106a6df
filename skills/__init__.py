"""Behaviours (py_trees) and the planners and controller they use. Hardware only through ``drivers.base``."""
