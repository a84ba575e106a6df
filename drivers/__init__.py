"""Driver interfaces (``drivers.base``) and their implementations.

Behaviours reach hardware only through the interfaces in :mod:`drivers.base`;
concrete drivers are chosen by name from a hardware profile
(:mod:`drivers.profile`) through the registry (:mod:`drivers.registry`).
"""
