"""The car and what it drives over: the seed's Table 1 vehicle, the tyre's pressure → stiffness
laws, roads, and the equations of motion.

* :mod:`.vehicle` — :class:`~fullcar.Vehicle`, Table 1 with validation, presets, JSON;
* :mod:`.tyre` — pressure → vertical stiffness laws and the contact patch;
* :mod:`.road` — bumps, profiles, ISO 8608 random roads, each wheel's road input;
* :mod:`.equations` — M, C, K, the batched state space, output rows and modes.
"""
