"""Checks that relate one key of a case to another (the schema checks each key alone).

Each check raises a :class:`~fem.errors.CaseError` naming the key the user should change,
with the value as written (``raw`` is the case mapping after overrides).
"""

from __future__ import annotations

from typing import Any

from fem.case.model import Case
from fem.case.overrides import lookup
from fem.errors import CaseError
from fem.units import shown, to_mm

SURFACE_TOLERANCE = 1e-3
"""How far (as a fraction of the strip thickness) a point mass may sit inside the strip and
still count as on the surface it couples to."""


def check_case(case: Case, raw: dict) -> None:
    """Refuse a case whose keys contradict each other."""
    _check_base(case, raw)
    _check_point_mass(case, raw)
    _check_mesh_sizes(case, raw)
    _check_harmonic(case, raw)
    _check_frequencies_in_sweep(case)


def _check_base(case: Case, raw: dict) -> None:
    strip, base = case.geometry.cantilever, case.geometry.base
    if base is None:
        return
    if base.width < strip.width:
        raise CaseError(
            "geometry.base.width",
            f"must be at least the cantilever width ({to_mm(strip.width):g} mm), "
            f"got {shown(lookup(raw, 'geometry.base.width'))}.",
        )
    if base.height < strip.thickness:
        raise CaseError(
            "geometry.base.height",
            f"must be at least the cantilever thickness ({to_mm(strip.thickness):g} mm), "
            f"got {shown(lookup(raw, 'geometry.base.height'))}.",
        )


def _check_point_mass(case: Case, raw: dict) -> None:
    mass, strip = case.point_mass, case.geometry.cantilever
    if mass is None:
        return
    x, y, z = mass.position
    tol = 1e-9 * strip.length
    if not -tol <= x <= strip.length + tol:
        raise CaseError(
            "point_mass.position[0]",
            f"x = {to_mm(x):g} mm lies off the strip, which runs from x = 0 to "
            f"x = {to_mm(strip.length):g} mm (geometry.cantilever.length); move it onto the strip.",
        )
    if abs(y) > strip.width / 2 + tol:
        raise CaseError(
            "point_mass.position[1]",
            f"y = {to_mm(y):g} mm lies off the strip, which spans |y| <= "
            f"{to_mm(strip.width / 2):g} mm (half of geometry.cantilever.width); move it inwards.",
        )
    half = strip.thickness / 2
    inside = SURFACE_TOLERANCE * strip.thickness
    sides = {"top": (1.0, "top"), "bottom": (-1.0, "bottom")}
    if mass.surface not in sides:
        return
    sign, name = sides[mass.surface]
    height = sign * z - half  # above the coupled surface, outwards
    if height < -inside:
        raise CaseError(
            "point_mass.position[2]",
            f"z = {to_mm(z):g} mm lies {'below' if sign > 0 else 'above'} the {name} surface "
            f"(z = {to_mm(sign * half):g} mm) that point_mass.surface: {name} couples to; "
            f"give z = {to_mm(sign * half):g} mm, or the other surface.",
        )
    if height > mass.pinball_radius:
        raise CaseError(
            "point_mass.pinball_radius",
            f"{shown(lookup(raw, 'point_mass.pinball_radius'))} does not reach the {name} "
            f"surface the mass couples to (z = {to_mm(z):g} mm is {to_mm(height):g} mm from "
            f"it), so the pinball catches no node; enlarge it, or move the mass to "
            f"z = {to_mm(sign * half):g} mm (point_mass.position[2]).",
        )


def _given(raw: dict, *names: str) -> str:
    """The first of ``mesh.<names>`` the user gave (the one that set the value)."""
    for name in names:
        if lookup(raw, f"mesh.{name}") is not None:
            return f"mesh.{name}"
    return f"mesh.{names[-1]}"


def _check_mesh_sizes(case: Case, raw: dict) -> None:
    """A generated mesh's elements may not be longer than the strip they divide (across
    the width and through the base one element is allowed: the mesher makes one)."""
    spec, strip = case.mesh, case.geometry.cantilever
    if spec.file is not None and spec.element != "beam" or spec.size is None:
        return
    if spec.size_x > strip.length * (1 + 1e-9):
        key = _given(raw, "size_x", "size")
        raise CaseError(
            key,
            f"{shown(lookup(raw, key))} is larger than the part it meshes (the strip length "
            f"geometry.cantilever.length is {to_mm(strip.length):g} mm); give at most "
            f"{to_mm(strip.length):g} mm, for an accurate result a tenth of it.",
        )


def _check_harmonic(case: Case, raw: dict) -> None:
    harmonic, modes = case.harmonic, case.modal.modes
    if harmonic is None:
        return
    ratio = harmonic.damping.ratio
    if harmonic.damping.kind == "ratio" and isinstance(ratio, tuple):
        key = "harmonic.damping.ratio"
        if len(ratio) != modes:
            raise CaseError(
                key,
                f"gives {len(ratio)} per-mode ratios but modal.modes is {modes}; "
                "give one ratio per mode.",
            )
        if harmonic.method != "modal":
            raise CaseError(
                key, "per-mode damping ratios need harmonic.method: modal; give one ratio instead."
            )
    lo, hi = harmonic.range_hz
    for i, probe in enumerate(harmonic.probes):
        key = f"harmonic.probes[{i}]"
        if isinstance(probe, str):
            number = int(probe.removeprefix("mode_"))
            if not 1 <= number <= modes:
                raise CaseError(
                    key,
                    f"expected a mode reference mode_1 to mode_{modes} (modal.modes is "
                    f"{modes}), got {shown(lookup(raw, key))}.",
                )
        elif not lo <= probe <= hi:
            raise CaseError(key, _outside_sweep(lookup(raw, key), lo, hi))


def _outside_sweep(value: Any, lo: float, hi: float) -> str:
    return (
        f"{shown(value)} lies outside the harmonic sweep harmonic.range ({lo:g} Hz to "
        f"{hi:g} Hz); move it inside, or widen harmonic.range."
    )


def _check_frequencies_in_sweep(case: Case) -> None:
    """The sensor band and the calibration frequencies are read off the sweep."""
    harmonic = case.harmonic
    if harmonic is None:
        return
    lo, hi = harmonic.range_hz
    for i, f_hz in enumerate(case.sensor.band_hz):
        if not lo <= f_hz <= hi:
            key = f"sensor.band[{i}]"
            raise CaseError(key, _outside_sweep(f"{f_hz:g} Hz", lo, hi))
    for i, f_hz in enumerate(case.calibration.frequencies_hz):
        if not lo <= f_hz <= hi:
            key = f"calibration.frequencies[{i}]"
            raise CaseError(key, _outside_sweep(f"{f_hz:g} Hz", lo, hi))
