"""The speed-of-sound rule of the weakly compressible SPH model, one definition for the SPH front end (sph/weir.py:
the weir's c0 and its `weir.mach` lever) and the validation page (compare/validation.py: which runs pulled it).

c0 = v_max / MACH_RULE keeps the density fluctuations of a flow at speed v_max near 1 % (Monaghan 1994): the
weir's rules give c0 >= 10 v_max; `weir.mach` above MACH_RULE sets a slower sound (sph/WEIR.md, "Speed of sound").
"""
from __future__ import annotations

MACH_RULE = 0.1  # [-] v_max / c0 of the rules
