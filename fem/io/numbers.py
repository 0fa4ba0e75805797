"""Numbers as a report shows them: a few significant digits, no noise.

A report cell shows what the number means, not every bit the solver produced: 5
significant digits, plain notation from 1e-4 up to 1e12 (an 8-digit DOF count or a
47512 m/s^3 jerk stays an integer, not 4.7512e+04), and exactly 0 for a value whose
magnitude is below the quantity's resolution (an effective mass fraction of 1e-25 is
round-off of an exact zero).
"""

from __future__ import annotations

import math

import numpy as np

MASS_FRACTION_RESOLUTION = 1e-9
"""Effective mass fractions below this are round-off (they are fractions of the total
mass, computed to about 1e-12); the mode tables show them as 0."""


def number(value, digits: int = 5, resolution: float = 0.0) -> str:
    """``value`` as text: an int as it is, a float to ``digits`` significant digits, and
    0 when ``abs(value) <= resolution``; anything else by ``str``."""
    if isinstance(value, (bool, np.bool_)):
        return str(bool(value))
    if isinstance(value, (int, np.integer)):
        return str(int(value))
    if not isinstance(value, (float, np.floating)):
        return str(value)
    x = float(value)
    if math.isnan(x) or math.isinf(x):
        return str(x)
    if x == 0 or abs(x) <= resolution:
        return "0"
    magnitude = abs(x)
    if magnitude >= 10**digits and magnitude < 1e12:
        return f"{x:.0f}"
    return f"{x:.{digits}g}"


def cleaned(value: float, resolution: float) -> float:
    """``value``, or 0.0 when its magnitude is at most ``resolution`` (round-off)."""
    return 0.0 if abs(value) <= resolution else float(value)
