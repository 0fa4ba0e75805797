"""Physical and conversion constants, defined once (all others import them from here)."""

from __future__ import annotations

import math

STANDARD_GRAVITY = 9.80665
"""Standard acceleration of gravity, 1 G, in m/s^2 (CGPM 1901, exact by definition)."""

RAD_TO_DEG = 180.0 / math.pi
"""Degrees per radian."""
