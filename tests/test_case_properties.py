"""Property-based tests of the case layer over every key of every shipped case.

For any key of any file in cases/ (except the study file), replaced by a magnitude across
60 orders (with the key's own unit, another unit or none), a wrong type or a non-finite
value: ``parse_case`` either returns a Case whose every value lies in its declared range,
or raises a one-line CaseError naming a key of the case schema.  Nothing else escapes.
"""

from __future__ import annotations

import copy
import math
import re
from pathlib import Path
from typing import Any

import yaml
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from fem.case import Case, parse_case
from fem.case.ranges import RANGES
from fem.case.schema import unknown_key
from fem.errors import CaseError

ROOT = Path(__file__).resolve().parents[1]
SHIPPED = {
    p.name: yaml.safe_load(p.read_text())
    for p in sorted((ROOT / "cases").glob("*.yaml"))
    if "base" not in yaml.safe_load(p.read_text())  # a study file names a base case
}


def _leaves(node: Any, path: str = "") -> list[str]:
    """Every key path inside ``node`` (mappings and list items, leaves and containers)."""
    found = [path] if path else []
    if isinstance(node, dict):
        for k, v in node.items():
            found += _leaves(v, f"{path}.{k}" if path else k)
    elif isinstance(node, list):
        for i, v in enumerate(node):
            found += _leaves(v, f"{path}[{i}]")
    return found


PATHS = sorted({(name, path) for name, raw in SHIPPED.items() for path in _leaves(raw)})
_STEP = re.compile(r"([A-Za-z_][A-Za-z0-9_]*)|\[(\d+)\]")


def _replace(raw: dict, path: str, value: Any) -> dict:
    steps = [n if n else int(i) for n, i in _STEP.findall(path)]
    out = copy.deepcopy(raw)
    node: Any = out
    for step in steps[:-1]:
        node = node[step]
    node[steps[-1]] = value
    return out


UNITS = ["", "mm", "m", "um", "parsec", "lightyear", "GPa", "Pa", "kg/m^3", "g/cm^3", "g",
         "kg", "kg*m^2", "Hz", "kHz", "G", "m/s^2", "deg/s", "mV/(deg/s)", "V/(rad/s)", "s",
         "1/s", "mm^2"]  # fmt: skip
MAGNITUDE = st.builds(
    lambda sign, mantissa, exponent: sign * mantissa * 10.0**exponent,
    st.sampled_from([1.0, -1.0]),
    st.floats(1.0, 9.99),
    st.integers(-30, 30),
)  # 60 orders of magnitude, either sign
QUANTITY = st.builds(lambda x, unit: f"{x:g} {unit}".strip(), MAGNITUDE, st.sampled_from(UNITS))
WRONG_TYPE = st.one_of(
    st.none(), st.booleans(), st.text(max_size=8), st.builds(list), st.builds(dict),
    st.lists(MAGNITUDE, min_size=1, max_size=7), st.integers(-(10**40), 10**40),
    st.dictionaries(st.sampled_from(["x", "ratio", "plane"]), MAGNITUDE, max_size=2),
)  # fmt: skip
NON_FINITE = st.sampled_from(
    [math.nan, math.inf, -math.inf, "nan mm", "inf Hz", "-inf G", "1e400 mm", 1e308 * 10]
)
VALUE = st.one_of(MAGNITUDE, QUANTITY, WRONG_TYPE, NON_FINITE)


def _in_range(x: float, quantity: str) -> bool:
    limits = RANGES[quantity]
    return limits.low <= x <= limits.high


def assert_within_declared_ranges(case: Case) -> None:
    """Every physical value of an accepted case lies in its declared range."""
    strip, base = case.geometry.cantilever, case.geometry.base
    lengths = [strip.length, strip.width, strip.thickness]
    lengths += [base.length, base.width, base.height] if base else []
    assert all(_in_range(v, "length") for v in lengths)
    for material in (case.material, case.base_material):
        assert _in_range(material.youngs_modulus, "youngs_modulus")
        assert _in_range(material.density, "density")
        assert -1 < material.poisson_ratio < 0.5
    if case.point_mass is not None:
        pm = case.point_mass
        assert _in_range(pm.mass, "mass") and _in_range(pm.pinball_radius, "length")
        assert all(_in_range(v, "coordinate") for v in pm.position)
        assert all(_in_range(v, "inertia") for v in pm.inertia or ())
    mesh = case.mesh
    for size in (mesh.size, mesh.size_x, mesh.size_y, mesh.base_size):
        assert size is None or _in_range(size, "length")
    assert _in_range(mesh.thickness_layers, "thickness_layers")
    assert _in_range(case.modal.modes, "modes")
    assert _in_range(case.static.acceleration, "acceleration")
    if case.harmonic is not None:
        h = case.harmonic
        assert all(_in_range(f, "frequency") for f in h.range_hz)
        assert _in_range(h.points, "points")
        assert all(_in_range(a, "acceleration") for a in h.accelerations)
        d = h.damping
        if d.kind == "ratio":
            ratios = d.ratio if isinstance(d.ratio, tuple) else (d.ratio,)
            assert all(_in_range(r, "damping_ratio") and r < 1 for r in ratios)
        elif d.kind == "structural":
            assert _in_range(d.structural, "loss_factor")
        else:
            assert (d.alpha or 0) > 0 or (d.beta or 0) > 0
    assert _in_range(case.sensor.gyro_sensitivity, "gyro_sensitivity")
    assert _in_range(case.sensor.gyro_range, "angular_velocity")
    assert all(_in_range(f, "frequency") for f in case.sensor.band_hz)
    assert all(_in_range(f, "frequency") for f in case.calibration.frequencies_hz)
    assert all(_in_range(a, "acceleration") for a in case.calibration.accelerations)


def _check(raw: dict) -> None:
    try:
        case = parse_case(raw)
    except CaseError as err:
        msg = str(err)
        assert "\n" not in msg and msg.strip()
        assert err.key, msg
        assert msg.startswith(f"{err.key}: "), msg
        # a key of the case schema, or the unknown key the value brought in
        assert unknown_key(err.key) is None or "unknown key" in msg, msg
    else:
        assert_within_declared_ranges(case)


@settings(max_examples=400, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(st.sampled_from(PATHS), VALUE)
def test_any_value_at_any_key_is_accepted_in_range_or_refused_naming_a_key(
    where: tuple[str, str], value: Any
) -> None:
    name, path = where
    _check(_replace(SHIPPED[name], path, value))


@settings(max_examples=150, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(st.sampled_from(PATHS), st.sampled_from(PATHS), VALUE, VALUE)
def test_two_bad_values_are_refused_naming_a_key(
    first: tuple[str, str], second: tuple[str, str], a: Any, b: Any
) -> None:
    raw = _replace(SHIPPED[first[0]], first[1], a)
    try:
        raw = _replace(raw, second[1], b)
    except (KeyError, IndexError, TypeError):  # the second path is gone or another case's
        pass
    _check(raw)


@settings(max_examples=150, deadline=None)
@given(st.sampled_from(PATHS), MAGNITUDE)
def test_a_magnitude_in_the_keys_own_unit_is_in_range_or_refused_naming_that_key(
    where: tuple[str, str], x: float
) -> None:
    """Replace a quantity's number but keep its unit: accepted within the declared ranges,
    or refused naming that key (out of range) or a key it must agree with."""
    name, path = where
    node: Any = SHIPPED[name]
    for n, i in _STEP.findall(path):
        node = node[n] if n else node[int(i)]
    if not isinstance(node, str) or not re.match(r"[-+0-9.]", node) or " " not in node:
        return
    unit = node.split(" ", 1)[1]
    try:
        case = parse_case(_replace(SHIPPED[name], path, f"{x:g} {unit}"))
    except CaseError as err:
        assert "\n" not in str(err) and err.key
        if "outside the range jerkfem accepts" in str(err):
            assert err.key == path, str(err)
    else:
        assert_within_declared_ranges(case)
