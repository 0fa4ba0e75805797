"""Units at the edges: case-file quantities in, SI floats out (and back for reports).

Inside jerkfem everything is SI (m, kg, s, N, Pa, rad).  Case files write quantities as
strings with units (``'35 mm'``, ``'195 GPa'``, ``'5 g'``, ``'0.1 G'``,
``'5 mV/(deg/s)'``); a bare number means SI.  This module is the one place where those
strings are read (with :mod:`pint`) and where SI values are turned back into the units
people read (mm, G, deg/s, mV/(deg/s)).

Two pint quirks are handled here:

* pint's default registry reads ``G`` as the *gauss* (magnetic flux density).  In a case
  file ``G`` is the standard acceleration of gravity, 9.80665 m/s^2, so the registry
  redefines the symbol ``G`` (``g`` stays the gram, ``gauss`` stays the gauss).
* pint treats the radian as dimensionless, so ``Hz``, ``1/s`` and ``deg/s`` share one
  dimensionality and ``10 Hz`` would silently convert to ``10 rad/s``.  Each dimension
  below therefore also fixes the power of the angle (0 for a frequency, 1 for an angular
  velocity, -1 for a gyroscope sensitivity), so those mix-ups are errors.
"""

from __future__ import annotations

import functools
import math
import re
import sys
from dataclasses import dataclass
from typing import Any

from fem.constants import RAD_TO_DEG, STANDARD_GRAVITY
from fem.errors import CaseError


def _import_pint():
    """``import pint``, without the dask import its compat module makes when dask is
    installed (for dask arrays of quantities, which jerkfem never makes); later imports
    of dask are unaffected. Measured: 0.19 s of the 1.7 s of ``jerkfem check`` (median of
    10 alternating runs each way, 2 busy cores); ``import dask.base`` alone is 0.18-0.28 s."""
    if "dask" in sys.modules or "pint" in sys.modules:
        import pint

        return pint
    sys.modules["dask"] = None  # importlib.util.find_spec("dask") -> None while it lasts
    try:
        import pint
    finally:
        del sys.modules["dask"]
    return pint


pint = _import_pint()

G_ACCEL = STANDARD_GRAVITY  # 1 G in m/s^2
DEG_TO_RAD = 1.0 / RAD_TO_DEG

_MAX_TEXT = 200


def _make_registry() -> pint.UnitRegistry:
    """Build the module's registry with ``G`` meaning standard gravity.

    pint caches its parsed definition files in the user's cache folder (0.15 s to parse
    them, 0.02 s to load them); without a usable cache folder it parses them."""
    try:
        reg = pint.UnitRegistry(on_redefinition="ignore", cache_folder=":auto:")
    except Exception:  # no writable cache folder, or a damaged cache file
        reg = pint.UnitRegistry(on_redefinition="ignore")
    reg.define(f"standard_gravity_G = {G_ACCEL!r} m/s^2 = G")
    check = reg.Quantity("1 G").to("m/s^2").magnitude
    if not math.isclose(check, G_ACCEL):  # pragma: no cover - guards a pint behaviour change
        raise RuntimeError(f"pint did not accept 'G' as standard gravity (1 G = {check})")
    return reg


ureg: pint.UnitRegistry = _make_registry()
"""The one unit registry of jerkfem (``G`` = 9.80665 m/s^2)."""


@dataclass(frozen=True)
class _Dimension:
    """A physical dimension a case value may have."""

    noun: str  # "a length"
    si_unit: str  # pint unit the SI magnitude is expressed in
    example: str  # "'0.5 mm'"
    angle_power: int = 0  # power of the radian in the unit

    @property
    def signature(self) -> tuple[Any, int]:
        """Dimensionality plus angle power; equal signatures mean convertible quantities."""
        return _unit_signature(self.si_unit)


DIMENSIONS: dict[str, _Dimension] = {
    "length": _Dimension("a length", "m", "'0.5 mm'"),
    "mass": _Dimension("a mass", "kg", "'5 g'"),
    "pressure": _Dimension("a pressure", "Pa", "'195 GPa'"),
    "density": _Dimension("a density", "kg/m^3", "'7969 kg/m^3'"),
    "acceleration": _Dimension("an acceleration", "m/s^2", "'0.1 G'"),
    "frequency": _Dimension("a frequency", "Hz", "'40 Hz'"),
    "angular_velocity": _Dimension("an angular velocity", "rad/s", "'250 deg/s'", 1),
    "gyro_sensitivity": _Dimension(
        "a gyroscope sensitivity (voltage per angular velocity)",
        "V/(rad/s)",
        "'5 mV/(deg/s)'",
        -1,
    ),
    "inertia": _Dimension("a moment of inertia", "kg*m^2", "'1e-9 kg*m^2'"),
    "dimensionless": _Dimension("a plain number", "dimensionless", "'0.27'"),
    "rate": _Dimension("a rate in 1/s", "1/s", "'2.5 1/s'"),
    "time": _Dimension("a time", "s", "'1e-5 s'"),
}
"""The dimensions :func:`parse_quantity` understands, by name."""

# Extra names used only to say what a wrongly dimensioned value *is*.
_EXTRA_NOUNS: dict[str, tuple[str, int]] = {
    "an angle": ("rad", 1),
    "a force": ("N", 0),
    "an area": ("m^2", 0),
    "a volume": ("m^3", 0),
    "a velocity": ("m/s", 0),
    "a jerk": ("m/s^3", 0),
    "a voltage": ("V", 0),
    "a magnetic flux density": ("T", 0),
    "a magnetic flux density in gauss (1 G means 9.80665 m/s^2 here)": ("gauss", 0),
}

_NUMBER_START = re.compile(r"\s*[-+]?\s*(\d|\.\d|inf|nan)", re.IGNORECASE)
_POWER = re.compile(r"\*\*|\^")
_EXPONENT = re.compile(r"\s*\(?\s*[-+]?\s*\d{1,2}(\.\d+)?\s*\)?")


def _signature(q: pint.Quantity) -> tuple[Any, int]:
    """Return (dimensionality, power of the radian) of a quantity."""
    root = q.to_root_units()
    return q.dimensionality, int(dict(root.unit_items()).get("radian", 0))


@functools.cache
def _unit_signature(unit: str) -> tuple[Any, int]:
    """Signature of a unit given by name (cached: the table is fixed)."""
    return _signature(ureg.Quantity(1.0, unit))


def _noun_for(q: pint.Quantity) -> str:
    """Name what kind of quantity ``q`` is, for an error message."""
    sig = _signature(q)
    for dim in DIMENSIONS.values():
        if dim.signature == sig:
            return dim.noun
    for noun, unit in _EXTRA_NOUNS.items():
        if _unit_signature(unit[0]) == sig:
            return noun
    return f"a quantity in {q.units:~}"


def shown(value: Any) -> str:
    """Render a case value for a one-line message (strings quoted, never a newline)."""
    if value is None:
        return "null"
    if isinstance(value, bool):
        return "true" if value else "false"
    if isinstance(value, (int, float)):
        text = repr(value)
        return text if len(text) <= 40 else text[:37] + "..."
    if isinstance(value, str):
        text = repr(value if len(value) <= 60 else value[:57] + "...")
        return text
    if isinstance(value, dict):
        return "a mapping"
    if isinstance(value, (list, tuple)):
        return "a list"
    return f"a {type(value).__name__}"


def _safe_powers(text: str) -> bool:
    """True if every power in ``text`` raises a unit name to a small number.

    pint evaluates numbers as Python ints, so ``10**10**10`` would hang the parser; a
    unit system never needs a number raised to a power (write ``1e-9``).
    """
    for match in _POWER.finditer(text):
        before = text[: match.start()].rstrip()
        if not before:
            return False
        if before[-1] == ")":
            depth, i = 0, len(before) - 1
            while i >= 0:
                depth += {")": 1, "(": -1}.get(before[i], 0)
                if depth == 0:
                    break
                i -= 1
            if i < 0 or any(c.isdigit() for c in before[i:]):
                return False
        elif not (before[-1].isalpha() or before[-1] == "_"):
            return False
        after = text[match.end() :]
        exponent = _EXPONENT.match(after)
        if exponent is None or _POWER.match(after[exponent.end() :].lstrip()):
            return False
    return True


def _parse_text(text: str, dim: _Dimension, key: str) -> pint.Quantity:
    """Parse a quantity string with pint, turning every failure into a CaseError."""
    want = f"{dim.noun} such as {dim.example}"
    if not text.strip():
        raise CaseError(key, f"expected {want}, got an empty string.")
    if len(text) > _MAX_TEXT or not _safe_powers(text):
        raise CaseError(key, f"could not read {shown(text)}; write {want}.")
    if not _NUMBER_START.match(text):
        raise CaseError(key, f"{shown(text)} does not start with a number; write {want}.")
    try:
        q = ureg.Quantity(text)
    except pint.UndefinedUnitError as err:
        names = ", ".join(repr(n) for n in getattr(err, "unit_names", ()) if isinstance(n, str))
        what = f" ({names} is not a known unit)" if names else ""
        raise CaseError(key, f"could not read {shown(text)}{what}; write {want}.") from None
    except Exception:  # pint's parser raises many types (tokenize, syntax, dimensionality)
        raise CaseError(key, f"could not read {shown(text)}; write {want}.") from None
    if not isinstance(q, pint.Quantity):  # e.g. a plain number after evaluation
        q = ureg.Quantity(q)
    return q


def parse_quantity(value: Any, dimension: str, key: str) -> float:
    """Return the SI magnitude of a case-file quantity.

    ``value`` is a bare int/float (already SI) or a string with a unit such as
    ``'0.5 mm'``.  ``dimension`` is a key of :data:`DIMENSIONS`; the result is in m, kg,
    Pa, kg/m^3, m/s^2, Hz, rad/s, V/(rad/s), kg m^2, 1/s, s or a plain number.  Booleans,
    other types, text without a unit (for a dimensional quantity), unknown units, the
    wrong dimension and non-finite values raise :class:`CaseError` naming ``key``.
    """
    dim = DIMENSIONS[dimension]
    want = f"{dim.noun} such as {dim.example}"
    if isinstance(value, bool) or not isinstance(value, (int, float, str)):
        raise CaseError(key, f"expected {want}, got {shown(value)}.")
    if isinstance(value, str):
        magnitude = _string_magnitude(value, dim, dimension, key)
    else:
        try:
            magnitude = float(value)
        except OverflowError:
            magnitude = math.inf
    if not math.isfinite(magnitude):
        raise CaseError(key, f"expected a finite value ({want}), got {shown(value)}.")
    return magnitude


def _string_magnitude(text: str, dim: _Dimension, dimension: str, key: str) -> float:
    """SI magnitude of a quantity string of the given dimension."""
    q = _parse_text(text, dim, key)
    want = f"{dim.noun} such as {dim.example}"
    if q.unitless and dimension != "dimensionless":
        raise CaseError(
            key,
            f"{shown(text)} has no unit; write {want} "
            f"(an unquoted number is read in SI units, {dim.si_unit}).",
        )
    if _signature(q) != dim.signature:
        raise CaseError(key, f"expected {want}, got {shown(text)} ({_noun_for(q)}).")
    try:
        return float(q.to(dim.si_unit).magnitude)
    except (OverflowError, pint.PintError, ValueError, TypeError):
        raise CaseError(key, f"could not read {shown(text)}; write {want}.") from None


def to_mm(metres: float) -> float:
    """Metres to millimetres."""
    return metres * 1e3


def to_G(accel: float) -> float:
    """m/s^2 to G (standard gravity)."""
    return accel / G_ACCEL


def to_deg_s(rad_s: float) -> float:
    """rad/s (or rad) to deg/s (or deg)."""
    return rad_s * RAD_TO_DEG


def to_mV_per_deg_s(volt_per_rad_s: float) -> float:
    """Gyroscope sensitivity V/(rad/s) to mV/(deg/s)."""
    return volt_per_rad_s * 1e3 * DEG_TO_RAD
