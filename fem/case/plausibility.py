"""Plausibility warnings: values inside their hard range (:mod:`fem.case.ranges`) but far
outside the range their material or role suggests, so probably not what the user meant.

Each warning is one sentence naming the key and, where one fits, the likely intended
value (a bare ``youngs_modulus: 195`` is 195 Pa: "did you mean 195 GPa?").
"""

from __future__ import annotations

import math
from typing import Any

from fem.case.model import Case
from fem.case.overrides import lookup
from fem.units import G_ACCEL, shown

TYPICAL: dict[str, tuple[float, float, str]] = {
    "youngs_modulus": (1e6, 1.2e12, "1 MPa (rubber) to 1200 GPa (diamond)"),
    "density": (100.0, 25_000.0, "100 kg/m^3 (foam) to 25000 kg/m^3 (osmium)"),
    "length": (1e-5, 1.0, "10 um to 1 m"),
}
"""Quantity -> (low, high, as read) of the values its materials and parts usually have."""

UNIT_GUESSES: dict[str, tuple[tuple[str, float], ...]] = {
    "youngs_modulus": (("GPa", 1e9), ("MPa", 1e6), ("kPa", 1e3)),
    "density": (("g/cm^3", 1e3), ("kg/m^3", 1.0)),
    "length": (("mm", 1e-3), ("um", 1e-6), ("cm", 1e-2)),
    "mass": (("g", 1e-3), ("mg", 1e-6)),
}
"""Units a bare number was probably meant in, most likely first, with their SI factor."""


def did_you_mean(value: Any, quantity: str, fits: Any = None) -> str:
    """``'195 GPa'`` when ``value`` is a bare number that, read in one of
    :data:`UNIT_GUESSES`, lands in the typical range (or satisfies ``fits``); else ``''``."""
    if isinstance(value, bool) or not isinstance(value, (int, float)) or not value:
        return ""
    if fits is None:
        if quantity not in TYPICAL:
            return ""
        low, high, _ = TYPICAL[quantity]

        def fits(x: float) -> bool:
            return low <= x <= high

    for unit, factor in UNIT_GUESSES.get(quantity, ()):
        if factor != 1.0 and fits(value * factor):
            return f"{value:g} {unit}"
    return ""


def _typical(case_value: float, raw_value: Any, key: str, quantity: str) -> list[str]:
    low, high, text = TYPICAL[quantity]
    if low <= case_value <= high:
        return []
    guess = did_you_mean(raw_value, quantity)
    fix = f"did you mean {guess}?" if guess else "check the value and its unit."
    bare = " (a bare number is SI)" if isinstance(raw_value, (int, float)) else ""
    side = "below" if case_value < low else "above"
    return [f"{key}: {shown(raw_value)}{bare} is far {side} the usual {text}; {fix}"]


SENSED_AXIS = {"z": "y", "y": "z"}
"""Excitation direction -> the gyroscope axis that senses the first bending mode it drives
(bending in z turns the strip about y; bending in y, about z)."""


def case_warnings(case: Case) -> list[str]:
    """One sentence per suspicious value of ``case`` (empty when nothing is suspicious)."""
    raw = case.raw
    found: list[str] = []
    for section in ("material", "base_material"):
        if lookup(raw, section) is None:
            continue
        material = getattr(case, section)
        for name in ("youngs_modulus", "density"):
            key = f"{section}.{name}"
            found += _typical(getattr(material, name), lookup(raw, key), key, name)
    strip = case.geometry.cantilever
    for name in ("length", "width", "thickness"):
        key = f"geometry.cantilever.{name}"
        found += _typical(getattr(strip, name), lookup(raw, key), key, "length")
    if not found:  # a wrong density or length makes the mass comparison wrong too
        found += _mass_warnings(case)
    found += _axis_warnings(case)
    return found


def _mass_warnings(case: Case) -> list[str]:
    mass = case.point_mass
    if mass is None:
        return []
    strip = case.geometry.cantilever
    strip_kg = strip.length * strip.width * strip.thickness * case.material.density
    found = []
    if mass.mass > 1000 * strip_kg:
        raw_value = lookup(case.raw, "point_mass.mass")
        guess = did_you_mean(raw_value, "mass", lambda kg: kg <= 1000 * strip_kg)
        fix = f"did you mean {guess}?" if guess else "check the value and its unit."
        found.append(
            f"point_mass.mass: {shown(raw_value)} is {mass.mass / strip_kg:.3g} times the "
            f"strip's own mass ({strip_kg * 1e3:.3g} g); {fix}"
        )
    if mass.inertia is not None:
        limit = mass.mass * strip.length**2
        for i, inertia in enumerate(mass.inertia):
            if inertia > limit:
                key = f"point_mass.inertia[{i}]"
                found.append(
                    f"{key}: {shown(lookup(case.raw, key))} is more than the mass times the "
                    f"strip length squared ({limit:.3g} kg*m^2); a bare number is kg*m^2."
                )
    return found


def _axis_warnings(case: Case) -> list[str]:
    direction = case.harmonic.direction if case.harmonic else "z"
    if direction not in SENSED_AXIS:
        return [
            f"harmonic.direction: {direction} shakes the strip along its length, which hardly "
            "drives its first bending mode; use z (bending in z, sensed about y)."
        ]
    want, axis = SENSED_AXIS[direction], case.sensor.axis
    if axis == want:
        return []
    return [
        f"sensor.gyroscope.axis: {axis} cannot sense the first bending mode that excitation "
        f"along {direction} drives (the strip turns about {want}); use axis: {want}."
    ]


NEAR_ZERO = 1e-3
"""A sensed static rotation below this fraction of the bending rotation the first mode
implies counts as "near zero"."""


def response_warnings(case: Case, f1_hz: float, rotation_rad_per_g: float) -> list[str]:
    """Post-solve: a warning when the gyroscope senses almost none of the bending.

    ``f1_hz`` is the first natural frequency and ``rotation_rad_per_g`` the static rotation
    the gyroscope senses under 1 G (``analysis.static.gyro_rotation`` scaled to 1 G).  A
    1 G load bends the first mode by about ``G / (2 pi f1)^2`` at the tip, a rotation of
    about that over the strip length; far less than that means the axis or excitation
    direction misses the mode.
    """
    if not (math.isfinite(f1_hz) and f1_hz > 0 and math.isfinite(rotation_rad_per_g)):
        return []
    bending = G_ACCEL / (2 * math.pi * f1_hz) ** 2 / case.geometry.cantilever.length
    if abs(rotation_rad_per_g) >= NEAR_ZERO * bending:
        return []
    return [
        f"sensor.gyroscope.axis: the gyroscope senses almost no rotation ({rotation_rad_per_g:.3g} "
        f"rad per G against about {bending:.3g} rad of bending), so the jerk sensitivity is near "
        "zero; check sensor.gyroscope.axis and harmonic.direction."
    ]
