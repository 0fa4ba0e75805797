"""What a fit varies and what it aims at: ``--vary KEY=LOW..HIGH`` and ``--target KEY=VALUE``.

A *parameter* is a numeric case key (a dotted path as ``--set`` takes it) with bounds in
the key's own units (``point_mass.mass=3 g..10 g``); the case file's schema checks both
bounds, so a bound in the wrong unit or out of the plausible range is refused with the
schema's sentence. A *target* is a summary key (``modal.frequencies_hz[0]``) with a value
in the key's unit (read from its name: ``_hz`` Hz, ``_mm`` mm, ``_deg_s_per_G_s``
(deg/s)/(G/s) ...; a plain number is in that unit), or a number read from another
results directory's summary.json (``DIR:KEY``, such as ``results/cal:experimental.
natural_frequency_hz`` from ``jerkfem calibrate``).
"""

from __future__ import annotations

import copy
import json
import math
import re
import typing
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from fem.case import KEY_PATH, apply_override, lookup, parse_case, steps_of
from fem.case.schema import CaseFile, unknown_key
from fem.errors import CaseError
from fem.units import shown, ureg

_NUMBER = re.compile(r"\s*([-+]?(?:\d+\.?\d*|\.\d+)(?:[eE][-+]?\d+)?)\s*(.*?)\s*")

#: unit of a summary key from the end of its name (after dropping an axis suffix _x/_y/_z);
#: the first match wins, so longer endings come first
KEY_UNITS: tuple[tuple[str, str], ...] = (
    ("_deg_s_per_G_s", "(deg/s)/(G/s)"),
    ("_mV_per_G_s", "mV/(G/s)"),
    ("_deg_s_per_G", "(deg/s)/G"),
    ("_deg_s", "deg/s"),
    ("_G_s", "G/s"),
    ("_m_s3", "m/s^3"),
    ("_rad2_s2", "rad^2/s^2"),
    ("_hz", "Hz"),
    ("_mm", "mm"),
    ("_mpa", "MPa"),
    ("_mV", "mV"),
    ("_deg", "deg"),
    ("_rad", "rad"),
    ("_kg", "kg"),
    ("_pct", "percent"),
    ("_g", "G"),
    ("_s", "s"),
)

#: the summary sections an evaluation of the case produces, and what each needs
MODEL_SECTIONS = ("model", "modal", "static_1g", "references")
SWEEP_SECTIONS = ("harmonic", "sensitivity", "calibration")
TRANSIENT_SECTIONS = ("transient",)


@dataclass(frozen=True)
class Parameter:
    """A case key the fit varies, in the unit its bounds were written in (``unit`` is ''
    for a plain number)."""

    key: str
    unit: str
    lower: float
    upper: float
    start: float
    argument: str

    def text(self, value: float) -> str:
        """The value as a case file writes it (``'7.1234567 g'``)."""
        return f"{value:.9g} {self.unit}" if self.unit else f"{value:.9g}"

    def case_value(self, value: float) -> str | float:
        """The value as the case mapping holds it: text with the unit, or a plain number."""
        return self.text(value) if self.unit else float(f"{value:.9g}")

    def override(self, value: float) -> str:
        """The ``--set`` override that puts ``value`` into the case."""
        return f"{self.key}={json.dumps(self.case_value(value))}"

    def value_at(self, scaled: float) -> float:
        """The value at ``scaled`` in [0, 1] of the bounds."""
        return self.lower + scaled * (self.upper - self.lower)

    def scaled(self, value: float) -> float:
        return (value - self.lower) / (self.upper - self.lower)


@dataclass(frozen=True)
class Target:
    """A summary key the fit aims at: ``value`` in ``unit`` (the key's own)."""

    key: str
    value: float
    unit: str
    source: str
    argument: str

    @property
    def section(self) -> str:
        return str(steps_of(self.key)[0])

    @property
    def mode_count(self) -> int:
        """Modes the key needs (a ``modal`` key's index + 1; 1 for any other key)."""
        steps = steps_of(self.key)
        if steps[0] == "modal" and len(steps) > 2 and isinstance(steps[2], int):
            return steps[2] + 1
        return 1


# --------------------------------------------------------------------------- units


def key_unit(key: str) -> str:
    """The unit of a summary key, from the end of its last name ('' for a plain number)."""
    names = [s for s in steps_of(key) if isinstance(s, str)]
    name = re.sub(r"_[xyz]$", "", names[-1]) if names else ""
    for ending, unit in KEY_UNITS:
        if name.endswith(ending) or f"{ending}_" in name:
            return unit
    return ""


def _angle_power(q: Any) -> int:
    """The power of the radian in a pint quantity's unit (pint calls angles plain numbers)."""
    return int(dict(q.to_root_units().unit_items()).get("radian", 0))


def _convert(text: str, unit: str) -> float | None:
    """``text`` (a number with a unit) in ``unit``, or None when the two do not match."""
    try:
        q = ureg.Quantity(text)
        wanted = ureg.Quantity(1.0, unit or "dimensionless")
        if _angle_power(q) != _angle_power(wanted):
            return None
        return float(q.to(wanted.units).magnitude)
    except Exception:  # pint raises many types (undefined unit, dimensionality, syntax)
        return None


# --------------------------------------------------------------------------- --vary


def _schema_type(path: str) -> Any:
    """The Python type the case schema stores at ``path`` (float, int, str, tuple, a
    section class, or Any where the schema takes several forms)."""
    model: Any = CaseFile
    kind: Any = CaseFile
    for step in steps_of(path):
        if isinstance(step, int):
            kind = float if kind is tuple else Any
            continue
        fields = getattr(model, "model_fields", None)
        if not fields or step not in fields:
            return Any
        kind = fields[step].annotation
        for _ in range(3):  # Optional[Annotated[float, ...]] -> float
            args = [a for a in typing.get_args(kind) if a is not type(None)]
            origin = typing.get_origin(kind)
            if origin is None or not args:
                break
            kind = args[0] if origin is not tuple else tuple
        kind = typing.get_origin(kind) or kind
        model = kind
    return kind


def _bound(text: str, argument: str, which: str) -> tuple[float, str]:
    match = _NUMBER.fullmatch(text)
    if match is None:
        raise CaseError(
            "--vary",
            f"{shown(argument)}: the {which} bound {shown(text.strip())} is not a number with "
            "a unit; write KEY=LOW..HIGH such as 'point_mass.mass=3 g..10 g'.",
        )
    return float(match.group(1)), match.group(2)


def _check_in_case(raw: dict, key: str, text: str, argument: str) -> None:
    """The case with ``key`` set to the bound ``text`` passes the schema and its checks."""
    data = copy.deepcopy(raw)
    try:
        apply_override(data, f"{key}={json.dumps(text)}")
        parse_case(data, source="<fit>")
    except CaseError as err:
        raise CaseError("--vary", f"{shown(argument)}: with {key} = {text}, {err}") from None


def parse_vary(text: str, raw: dict) -> Parameter:
    """A ``--vary KEY=LOW..HIGH`` argument against the case mapping ``raw``."""
    key, sep, bounds = str(text).partition("=")
    key = key.strip()
    low, dots, high = bounds.partition("..")
    if not sep or not dots or not KEY_PATH.fullmatch(key):
        raise CaseError(
            "--vary",
            f"{shown(text)} is malformed; write KEY=LOW..HIGH with the bounds in the key's "
            "units, such as 'point_mass.mass=3 g..10 g'.",
        )
    why = unknown_key(key)
    if why:
        raise CaseError("--vary", f"{shown(text)}: {why}")
    kind = _schema_type(key)
    current = lookup(raw, key)
    numeric_text = isinstance(current, str) and _NUMBER.match(current) is not None
    if (
        kind is int
        or kind is bool
        or isinstance(current, bool)
        or (isinstance(current, int) and kind is not float)
    ):
        raise CaseError(
            "--vary",
            f"{shown(text)}: {key} is a whole number or a switch, not a quantity a fit can "
            "vary continuously; vary a length, mass, modulus or another quantity.",
        )
    if (kind is not float and kind is not Any) or (
        current is not None and not isinstance(current, (int, float)) and not numeric_text
    ):
        held = shown(current) if current is not None else "no number"
        raise CaseError(
            "--vary",
            f"{shown(text)}: {key} holds {held}, not a numeric quantity; vary a key such as "
            "point_mass.mass or geometry.cantilever.length.",
        )
    lo, unit = _bound(low, text, "lower")
    hi_value, hi_unit = _bound(high, text, "upper")
    if hi_unit != unit:
        hi = _convert(high, unit) if unit and hi_unit else None
        if hi is None:
            raise CaseError(
                "--vary",
                f"{shown(text)}: the bounds {shown(low.strip())} and {shown(high.strip())} are "
                "not in the same unit; write both in the key's unit, such as '3 g..10 g'.",
            )
    else:
        hi = hi_value
    if not lo < hi:
        raise CaseError(
            "--vary",
            f"{shown(text)}: the lower bound must be below the upper one; write "
            f"'{key}={high.strip()}..{low.strip()}'.",
        )
    lo_text, hi_text = (f"{v!r} {unit}".strip() for v in (lo, hi))
    for bound in (lo_text, hi_text):
        _check_in_case(raw, key, bound, text)
    return Parameter(key, unit, lo, hi, _start(current, unit, lo, hi, lo_text), text)


def _start(current: Any, unit: str, lo: float, hi: float, lo_text: str) -> float:
    """The case's value in the bounds' unit (clipped into them), or their middle."""
    value = None
    if isinstance(current, str):
        value = _convert(current, unit)
    elif isinstance(current, (int, float)) and not isinstance(current, bool):
        si_unit = ureg.Quantity(lo_text).to_base_units().units
        value = float(ureg.Quantity(float(current), si_unit).to(unit or "dimensionless").magnitude)
    if value is None or not math.isfinite(value):
        return 0.5 * (lo + hi)
    return min(max(value, lo), hi)


# --------------------------------------------------------------------------- --target


def parse_target(text: str) -> Target:
    """A ``--target KEY=VALUE`` argument (VALUE a number with or without a unit, or
    ``DIR:KEY`` naming a number in DIR/summary.json)."""
    key, sep, value_text = str(text).partition("=")
    key, value_text = key.strip(), value_text.strip()
    if not sep or not KEY_PATH.fullmatch(key) or not value_text:
        raise CaseError(
            "--target",
            f"{shown(text)} is malformed; write KEY=VALUE with a summary key and a value, "
            "such as 'modal.frequencies_hz[0]=111 Hz'.",
        )
    section = str(steps_of(key)[0])
    produced = (*MODEL_SECTIONS, *SWEEP_SECTIONS, *TRANSIENT_SECTIONS)
    if section == "experimental":
        raise CaseError(
            "--target",
            f"{shown(text)}: experimental keys come from measurements (jerkfem calibrate), "
            "not from the model; aim a model key at them, such as "
            "'modal.frequencies_hz[0]=results/cal:experimental.natural_frequency_hz'.",
        )
    if section not in produced:
        raise CaseError(
            "--target",
            f"{shown(text)}: {section!r} is not a summary section the model computes; a "
            f"target is a key of {', '.join(produced)}, such as modal.frequencies_hz[0].",
        )
    unit = key_unit(key)
    if _NUMBER.match(value_text) is None and ":" in value_text:
        value = _from_results(value_text, unit, text)
    else:
        value = _value_in(value_text, unit, key, text)
    if value == 0:
        raise CaseError(
            "--target",
            f"{shown(text)}: a target of zero has no relative residual; aim at a value other "
            "than zero.",
        )
    return Target(key, value, unit, value_text, text)


def _value_in(value_text: str, unit: str, key: str, argument: str) -> float:
    match = _NUMBER.fullmatch(value_text)
    if match is None:
        raise CaseError(
            "--target",
            f"{shown(argument)}: {shown(value_text)} is not a number; write a value such as "
            f"'111 Hz' or DIR:KEY naming a value in DIR/summary.json.",
        )
    if not match.group(2):
        return float(match.group(1))
    value = _convert(value_text, unit)
    if value is None or not math.isfinite(value):
        want = f"in {unit} or convertible to it" if unit else "a plain number"
        raise CaseError(
            "--target",
            f"{shown(argument)}: {shown(value_text)} does not match {key}, which is {want}; "
            "give the value in the key's unit.",
        )
    return value


def _from_results(value_text: str, unit: str, argument: str) -> float:
    """A number from ``DIR:KEY`` (DIR a results directory or a summary.json file)."""
    where, _, source_key = value_text.rpartition(":")
    path = Path(where)
    path = path / "summary.json" if path.is_dir() else path
    if not KEY_PATH.fullmatch(source_key):
        raise CaseError("--target", f"{shown(argument)}: {shown(source_key)} is not a key "
                        "path; write DIR:KEY such as results/cal:experimental."
                        "natural_frequency_hz.")  # fmt: skip
    try:
        data = json.loads(path.read_text(encoding="utf-8"))
    except (OSError, UnicodeDecodeError, ValueError) as err:
        reason = "no such file" if isinstance(err, FileNotFoundError) else "not readable JSON"
        raise CaseError(
            "--target",
            f"{shown(argument)}: cannot read {shown(str(path))} ({reason}); give a results "
            "directory holding a summary.json, such as one jerkfem calibrate wrote.",
        ) from None
    found = lookup(data, source_key)
    if isinstance(found, bool) or not isinstance(found, (int, float)) or not math.isfinite(found):
        what = "has no key" if found is None else "holds no number at"
        sections = ", ".join(map(str, data)) if isinstance(data, dict) else "none"
        raise CaseError(
            "--target",
            f"{shown(argument)}: {shown(str(path))} {what} {source_key}; name a numeric key "
            f"of it (its sections: {sections}).",
        )
    source_unit = key_unit(source_key)
    if source_unit == unit:
        return float(found)
    value = _convert(f"{float(found)!r} {source_unit}".strip(), unit)
    if value is None:
        raise CaseError(
            "--target",
            f"{shown(argument)}: {source_key} is in {source_unit or 'plain numbers'} and the "
            f"target key in {unit or 'plain numbers'}; aim at a key of the same kind.",
        )
    return value
