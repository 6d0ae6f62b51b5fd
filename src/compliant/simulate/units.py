"""Conversion factors to SI for the seed-001 figures (lbf, ft, in, lb): multiply to get SI.

The simulations run in SI; the seed-001 scenarios state their parameters and plot their
figures in the seed's units with these factors.
"""

from __future__ import annotations

__all__ = ["FOOT", "INCH", "POUND_FORCE", "POUND_MASS", "STANDARD_GRAVITY"]

#: Standard gravity (m/s²).
STANDARD_GRAVITY = 9.80665
#: 1 ft in metres.
FOOT = 0.3048
#: 1 in in metres.
INCH = 0.0254
#: 1 lb (avoirdupois) in kilograms.
POUND_MASS = 0.45359237
#: 1 lbf in newtons (1 lb × standard gravity).
POUND_FORCE = POUND_MASS * STANDARD_GRAVITY
