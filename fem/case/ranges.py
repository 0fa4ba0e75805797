"""The plausible range of every physical quantity a case file gives.

A value outside its range is refused up front (a :class:`~fem.errors.CaseError` naming
the key and the range): far outside, the model is numerically singular or the mesh
absurd long before the result could mean anything (a 1e-30 mm strip, a 35 parsec one, a
1e30 kg m^2 gyroscope).  The ranges are deliberately wide: every sensor jerkfem is for,
from a MEMS cantilever to a bench-top beam, lies well inside them.
"""

from __future__ import annotations

from dataclasses import dataclass


@dataclass(frozen=True)
class PlausibleRange:
    """Hard limits ``low <= value <= high`` (SI), with the range as a person reads it."""

    low: float
    high: float
    text: str
    noun: str


RANGES: dict[str, PlausibleRange] = {
    "length": PlausibleRange(1e-6, 10.0, "1 um to 10 m", "a length"),
    "coordinate": PlausibleRange(-10.0, 10.0, "-10 m to 10 m", "a coordinate"),
    "tolerance": PlausibleRange(1e-12, 1.0, "1e-12 m to 1 m", "a tolerance"),
    "mesh_unit": PlausibleRange(1e-9, 10.0, "1 nm to 10 m", "a file length unit"),
    "youngs_modulus": PlausibleRange(1.0, 1e13, "1 Pa to 10 TPa", "a Young's modulus"),
    "density": PlausibleRange(1.0, 1e5, "1 kg/m^3 to 1e5 kg/m^3", "a density"),
    "mass": PlausibleRange(1e-9, 1e3, "1 ug to 1000 kg", "a point mass"),
    "inertia": PlausibleRange(0.0, 1e2, "0 to 100 kg*m^2", "a moment of inertia"),
    "frequency": PlausibleRange(0.0, 1e6, "0 Hz to 1 MHz", "a frequency"),
    "acceleration": PlausibleRange(
        1e-5, 1e5, "1e-5 m/s^2 to 1e5 m/s^2 (1e-6 G to 1e4 G)", "an acceleration"
    ),  # fmt: skip
    "damping_ratio": PlausibleRange(1e-6, 1.0, "1e-6 up to (not including) 1", "a damping ratio"),
    "loss_factor": PlausibleRange(1e-6, 2.0, "1e-6 to 2", "a structural loss factor"),
    "rayleigh_alpha": PlausibleRange(0.0, 1e6, "0 to 1e6 1/s", "a Rayleigh alpha"),
    "rayleigh_beta": PlausibleRange(0.0, 1.0, "0 to 1 s", "a Rayleigh beta"),
    "gyro_sensitivity": PlausibleRange(
        1e-9, 1e3, "1e-9 to 1000 V/(rad/s)", "a gyroscope sensitivity"
    ),  # fmt: skip
    "angular_velocity": PlausibleRange(1e-3, 1e5, "1e-3 to 1e5 rad/s", "a gyroscope range"),
    "modes": PlausibleRange(1, 1000, "1 to 1000", "a number of modes"),
    "points": PlausibleRange(2, 100_000_000, "2 to 100000000", "a number of sweep points"),
    "thickness_layers": PlausibleRange(1, 100, "1 to 100", "a number of layers"),
    "render_modes": PlausibleRange(1, 100, "1 to 100", "a number of rendered modes"),
}
"""Quantity (or count) name -> its hard range; the README's table of plausible ranges."""


def outside(value: float, quantity: str) -> PlausibleRange | None:
    """The range ``value`` (SI, finite) lies outside of, or None when it is inside."""
    limits = RANGES[quantity]
    if limits.low <= value <= limits.high:
        return None
    return limits
