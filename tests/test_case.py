"""Tests for fem.case (case-file parsing and validation) and fem.units."""

from __future__ import annotations

import copy
import dataclasses
import math
import re
from pathlib import Path
from typing import Any

import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from fem.case import Case, case_hash, load_case, parse_case
from fem.errors import CaseError
from fem.units import G_ACCEL, parse_quantity, to_deg_s, to_G, to_mm, to_mV_per_deg_s

L35: dict[str, Any] = {
    "name": "L-35",
    "geometry": {
        "cantilever": {"length": "35 mm", "width": "20 mm", "thickness": "0.5 mm"},
        "base": {"length": "5 mm", "width": "20 mm", "height": "10 mm"},
    },
    "material": {"youngs_modulus": "195 GPa", "poisson_ratio": 0.27, "density": "7969 kg/m^3"},
    "base_material": None,
    "point_mass": {
        "mass": "5 g",
        "position": ["30 mm", "0 mm", "0.25 mm"],
        "inertia": None,
        "pinball_radius": "5 mm",
        "coupling": "distributing",
        "surface": "top",
    },
    "mesh": {"element": "hex20", "size": "1 mm", "thickness_layers": 1},
    "modal": {"modes": 6, "shift": None},
    "static": {"acceleration": "1 G"},
    "harmonic": {
        "range": ["0 Hz", "300 Hz"],
        "points": 301,
        "cluster": True,
        "method": "modal",
        "direction": "z",
        "accelerations": [
            "0.1 G",
            "0.25 G",
            "0.5 G",
            "0.75 G",
            "1.0 G",
            "1.25 G",
            "1.5 G",
            "1.75 G",
            "2.0 G",
        ],
        "damping": {"ratio": 0.02},
        "probes": ["1 Hz", "40 Hz", "mode_1"],
    },
    "sensor": {
        "gyroscope": {"sensitivity": "5 mV/(deg/s)", "range": "250 deg/s", "axis": "y"},
        "band": ["0.1 Hz", "40 Hz"],
    },
    "calibration": {
        "frequencies": ["10 Hz", "20 Hz", "30 Hz", "40 Hz"],
        "accelerations": ["0.1 G", "0.5 G", "1 G", "2 G"],
    },
    "output": {"vtu": True, "plots": True},
}

L35_YAML = """\
name: L-35
geometry:
  cantilever: {length: 35 mm, width: 20 mm, thickness: 0.5 mm}
  base: {length: 5 mm, width: 20 mm, height: 10 mm}
material: {youngs_modulus: 195 GPa, poisson_ratio: 0.27, density: 7969 kg/m^3}
base_material: null
point_mass:
  mass: 5 g
  position: [30 mm, 0 mm, 0.25 mm]
  inertia: null
  pinball_radius: 5 mm
  coupling: distributing
  surface: top
mesh: {element: hex20, size: 1 mm, thickness_layers: 1}
modal: {modes: 6, shift: null}
static: {acceleration: 1 G}
harmonic:
  range: [0 Hz, 300 Hz]
  points: 301
  cluster: true
  method: modal
  direction: z
  accelerations: [0.1 G, 0.25 G, 0.5 G, 0.75 G, 1.0 G, 1.25 G, 1.5 G, 1.75 G, 2.0 G]
  damping: {ratio: 0.02}
  probes: [1 Hz, 40 Hz, mode_1]
sensor:
  gyroscope: {sensitivity: 5 mV/(deg/s), range: 250 deg/s, axis: y}
  band: [0.1 Hz, 40 Hz]
calibration:
  frequencies: [10 Hz, 20 Hz, 30 Hz, 40 Hz]
  accelerations: [0.1 G, 0.5 G, 1 G, 2 G]
output: {vtu: true, plots: true}
"""

DELETE = object()
_STEP = re.compile(r"([A-Za-z_][A-Za-z0-9_]*)|\[(\d+)\]")


def valid() -> dict[str, Any]:
    """A fresh copy of the L-35 case."""
    return copy.deepcopy(L35)


def mutate(raw: dict[str, Any], path: str, value: Any) -> dict[str, Any]:
    """Set (or with DELETE remove) the value at a dotted path like 'a.b[2]'."""
    steps = [name if name else int(index) for name, index in _STEP.findall(path)]
    target: Any = raw
    for step in steps[:-1]:
        target = target[step]
    if value is DELETE:
        del target[steps[-1]]
    else:
        target[steps[-1]] = value
    return raw


def assert_one_sentence(err: CaseError, key: str) -> str:
    """The message names ``key`` first and is one sentence on one line."""
    msg = str(err)
    assert err.key == key, msg
    assert msg.startswith(f"{key}: "), msg
    assert "\n" not in msg
    assert msg.endswith("."), msg
    assert re.search(r"\.\s+[A-Z]", msg) is None, msg
    return msg


def write(tmp_path: Path, text: str, name: str = "case.yaml") -> Path:
    """Write a case file and return its path."""
    path = tmp_path / name
    path.write_text(text, encoding="utf-8")
    return path


# ----------------------------------------------------------------------------- happy path


def test_l35_parses_to_si() -> None:
    case = parse_case(valid())
    assert case.name == "L-35"
    strip = case.geometry.cantilever
    assert (strip.length, strip.width, strip.thickness) == pytest.approx((35e-3, 20e-3, 0.5e-3))
    base = case.geometry.base
    assert base is not None
    assert (base.length, base.width, base.height) == pytest.approx((5e-3, 20e-3, 10e-3))
    assert case.material.youngs_modulus == pytest.approx(195e9)
    assert case.material.poisson_ratio == 0.27
    assert case.material.density == pytest.approx(7969.0)
    assert case.base_material == case.material
    pm = case.point_mass
    assert pm is not None
    assert pm.mass == pytest.approx(5e-3)
    assert pm.position == pytest.approx((30e-3, 0.0, 0.25e-3))
    assert pm.inertia is None
    assert pm.pinball_radius == pytest.approx(5e-3)
    assert (pm.coupling, pm.surface) == ("distributing", "top")
    assert case.mesh.element == "hex20"
    assert case.mesh.size == case.mesh.size_x == case.mesh.size_y == pytest.approx(1e-3)
    assert case.mesh.base_size == pytest.approx(1e-3)
    assert (case.mesh.thickness_layers, case.mesh.file) == (1, None)
    assert (case.modal.modes, case.modal.shift_hz) == (6, None)
    assert case.static.acceleration == pytest.approx(G_ACCEL)


def test_l35_harmonic_sensor_calibration() -> None:
    case = parse_case(valid())
    h = case.harmonic
    assert h is not None
    assert h.range_hz == (0.0, 300.0)
    assert (h.points, h.cluster, h.method, h.direction) == (301, True, "modal", "z")
    assert h.accelerations[0] == pytest.approx(0.980665)
    assert h.accelerations[-1] == pytest.approx(2 * 9.80665)
    assert len(h.accelerations) == 9
    assert h.damping.kind == "ratio" and h.damping.ratio == 0.02
    assert h.probes == (1.0, 40.0, "mode_1")
    s = case.sensor
    assert s.gyro_sensitivity == pytest.approx(0.005 / (math.pi / 180))
    assert s.gyro_range == pytest.approx(250 * math.pi / 180)
    assert s.axis == "y" and s.band_hz == pytest.approx((0.1, 40.0))
    assert case.calibration.frequencies_hz == (10.0, 20.0, 30.0, 40.0)
    levels = tuple(g * G_ACCEL for g in (0.1, 0.5, 1, 2))
    assert case.calibration.accelerations == pytest.approx(levels)
    assert (case.output.vtu, case.output.plots) == (True, True)


def test_case_is_frozen_hashable_and_keeps_raw() -> None:
    raw = valid()
    case = parse_case(raw, source="x.yaml")
    with pytest.raises(dataclasses.FrozenInstanceError):
        case.name = "other"  # type: ignore[misc]
    assert hash(case) == hash(parse_case(valid()))
    assert case.raw == L35 and case.raw is not raw
    assert case.source == "x.yaml"
    assert case.to_dict()["geometry"]["cantilever"]["thickness"] == pytest.approx(0.5e-3)
    assert "raw" not in case.to_dict()


def test_defaults_for_omitted_sections() -> None:
    raw = valid()
    for key in (
        "base_material",
        "point_mass",
        "modal",
        "static",
        "harmonic",
        "sensor",
        "calibration",
        "output",
    ):
        del raw[key]
    del raw["geometry"]["base"]
    case = parse_case(raw)
    assert case.geometry.base is None and case.point_mass is None and case.harmonic is None
    assert (case.modal.modes, case.modal.shift_hz) == (6, None)
    assert case.static.acceleration == G_ACCEL
    assert case.sensor.gyro_sensitivity == pytest.approx(0.005 * 180 / math.pi)
    assert case.sensor.axis == "y"
    assert case.calibration.frequencies_hz == (10.0, 20.0, 30.0, 40.0)
    assert len(case.calibration.accelerations) == 9
    assert case.output == case.output.__class__(vtu=True, plots=True)


def test_calibration_defaults_to_harmonic_levels() -> None:
    raw = valid()
    del raw["calibration"]
    raw["harmonic"]["accelerations"] = ["0.3 G"]
    case = parse_case(raw)
    assert case.calibration.accelerations == pytest.approx((0.3 * G_ACCEL,))


def test_bare_numbers_are_si_and_other_forms() -> None:
    raw = valid()
    raw["geometry"]["cantilever"]["thickness"] = 0.0005
    raw["mesh"] = {"element": "beam", "file": "meshes/L35.msh"}
    raw["point_mass"]["inertia"] = [1e-9, "2e-9 kg*m^2", 0]
    raw["harmonic"]["damping"] = {"rayleigh": {"ratio": 0.02, "frequencies": ["10 Hz", "200 Hz"]}}
    raw["harmonic"]["probes"] = [0, "mode_6"]
    case = parse_case(raw)
    assert case.geometry.cantilever.thickness == 0.0005
    assert case.mesh.file == "meshes/L35.msh" and case.mesh.size is None
    assert case.point_mass is not None and case.point_mass.inertia == (1e-9, 2e-9, 0.0)
    d = case.harmonic.damping if case.harmonic else None
    assert d is not None and d.kind == "rayleigh" and d.fit_frequencies_hz == (10.0, 200.0)
    for f in (10.0, 200.0):  # the fitted alpha, beta give the ratio at both frequencies
        w = 2 * math.pi * f
        assert d.alpha / (2 * w) + d.beta * w / 2 == pytest.approx(0.02)
    assert case.harmonic is not None and case.harmonic.probes == (0.0, "mode_6")


def test_units_helpers() -> None:
    assert parse_quantity("0.1 G", "acceleration", "k") == pytest.approx(0.980665)
    assert parse_quantity("5 g", "mass", "k") == pytest.approx(0.005)
    assert parse_quantity("1e-9 kg*m^2", "inertia", "k") == pytest.approx(1e-9)
    assert parse_quantity("2 %", "dimensionless", "k") == pytest.approx(0.02)
    assert to_mm(0.035) == pytest.approx(35)
    assert to_G(9.80665) == pytest.approx(1)
    assert to_deg_s(math.pi) == pytest.approx(180)
    assert to_mV_per_deg_s(parse_quantity("5 mV/(deg/s)", "gyro_sensitivity", "k")) == (
        pytest.approx(5)
    )


# ----------------------------------------------------------------------------- files


def test_yaml_file_matches_dict(tmp_path: Path) -> None:
    case = load_case(write(tmp_path, L35_YAML))
    assert case == parse_case(valid())
    assert case.source.endswith("case.yaml")


def test_yaml_exponent_without_dot_is_a_number(tmp_path: Path) -> None:
    text = L35_YAML.replace("inertia: null", "inertia: [1e-9, 2e-9, 3E-9]")
    case = load_case(write(tmp_path, text))
    assert case.point_mass is not None and case.point_mass.inertia == (1e-9, 2e-9, 3e-9)


def test_overrides(tmp_path: Path) -> None:
    path = write(tmp_path, L35_YAML)
    case = load_case(path, ["mesh.element=hex8i", "mesh.size=0.5 mm"])
    assert case.mesh.element == "hex8i"
    assert case.mesh.size == pytest.approx(0.5e-3)
    assert case.raw["mesh"]["size"] == "0.5 mm"
    more = ["harmonic.damping={structural: 0.04}", "point_mass=null"]
    case = load_case(path, [*more, "harmonic.accelerations[0]=0.2 G"])
    assert case.harmonic is not None and case.harmonic.damping.kind == "structural"
    assert case.harmonic.damping.structural == 0.04
    assert case.harmonic.accelerations[0] == pytest.approx(0.2 * G_ACCEL)
    assert case.point_mass is None
    assert load_case(path).mesh.element == "hex20"  # the file itself is untouched


@pytest.mark.parametrize(
    "override, key, fragment",
    [
        ("meshsize", "", "malformed"),
        ("mesh..size=1 mm", "", "malformed"),
        ("mesh.size={a: ", "mesh.size", "YAML"),
        ("name.first=L", "name", "needs a mapping"),
        ("harmonic.accelerations[20]=1 G", "harmonic.accelerations", "only 9 items"),
        ("mesh.colour=red", "mesh.colour", "unknown key"),
        ("output.extra.deep=1", "output.extra", "unknown key"),
        ("mesh.size=5 GPa", "mesh.size", "a pressure"),
    ],
)
def test_bad_overrides(tmp_path: Path, override: str, key: str, fragment: str) -> None:
    with pytest.raises(CaseError) as info:
        load_case(write(tmp_path, L35_YAML), [override])
    msg = str(info.value)
    assert info.value.key == key and fragment in msg and "\n" not in msg
    assert (key or override) in msg


def test_case_hash(tmp_path: Path) -> None:
    path = write(tmp_path, L35_YAML)
    h = case_hash(path)
    assert len(h) == 64 and h == case_hash(path, ())
    assert case_hash(path, ["mesh.size=0.5 mm"]) != h
    path.write_text(L35_YAML + "# comment\n", encoding="utf-8")
    assert case_hash(path) != h


@pytest.mark.parametrize(
    "text, fragment",
    [
        ("name: [unclosed\n", "line"),
        ("- just\n- a list\n", "top level must be a mapping"),
        ("", "empty"),
        ("name: a\nname: b\n", "appears twice"),
        ("name: x\n\tgeometry: 1\n", "line 2"),
    ],
)
def test_bad_files(tmp_path: Path, text: str, fragment: str) -> None:
    with pytest.raises(CaseError) as info:
        load_case(write(tmp_path, text))
    msg = str(info.value)
    assert fragment in msg and "\n" not in msg and msg.endswith(".")


def test_missing_and_undecodable_files(tmp_path: Path) -> None:
    with pytest.raises(CaseError, match="no such file"):
        load_case(tmp_path / "nope.yaml")
    with pytest.raises(CaseError, match="nope.yaml"):
        case_hash(tmp_path / "nope.yaml")
    bad = tmp_path / "latin1.yaml"
    bad.write_bytes(b"name: caf\xe9\n")
    with pytest.raises(CaseError, match="UTF-8"):
        load_case(bad)


# ----------------------------------------------------------------------------- bad input

BAD = [
    # unknown key
    ("geometry.cantilever.thikness", "0.5 mm", "geometry.cantilever.thikness", "'thickness'"),
    ("colour", "red", "colour", "allowed here"),
    ("harmonic.damping.zeta", 0.02, "harmonic.damping.zeta", "ratio, structural, rayleigh"),
    # missing required key
    ("geometry.cantilever.thickness", DELETE, "geometry.cantilever.thickness", "missing"),
    ("name", DELETE, "name", "missing"),
    ("mesh.size", DELETE, "mesh.size", "mesh.file"),
    ("harmonic.damping", DELETE, "harmonic.damping", "missing"),
    # wrong type
    ("geometry.cantilever", [1, 2, 3], "geometry.cantilever", "expected a mapping"),
    ("harmonic.accelerations", "1 G", "harmonic.accelerations", "expected a list"),
    ("point_mass.position", ["1 mm", "0 mm"], "point_mass.position", "exactly 3"),
    ("name", 35, "name", "'L-35'"),
    ("name", "../etc", "name", "letters, digits"),
    # missing unit, wrong dimension, unparseable
    ("geometry.cantilever.thickness", "0.5", "geometry.cantilever.thickness", "no unit"),
    ("geometry.cantilever.thickness", "0.5 GPa", "geometry.cantilever.thickness", "a pressure"),
    ("point_mass.mass", "5 G", "point_mass.mass", "an acceleration"),
    ("harmonic.range[1]", "300 deg/s", "harmonic.range[1]", "an angular velocity"),
    ("sensor.gyroscope.range", "40 Hz", "sensor.gyroscope.range", "a frequency"),
    ("sensor.gyroscope.sensitivity", "5 mV", "sensor.gyroscope.sensitivity", "gyroscope"),
    ("material.density", "7969 kg/m^^3", "material.density", "could not read"),
    ("mesh.size", "1 mmm", "mesh.size", "not a known unit"),
    ("mesh.size", "10**10**10 mm", "mesh.size", "could not read"),
    # non-positive, NaN/inf
    ("geometry.cantilever.length", "-35 mm", "geometry.cantilever.length", "greater than zero"),
    ("point_mass.mass", 0, "point_mass.mass", "greater than zero"),
    ("harmonic.accelerations[3]", "0 G", "harmonic.accelerations[3]", "greater than zero"),
    ("modal.shift", "-10 Hz", "modal.shift", "zero or more"),
    ("point_mass.inertia", ["-1e-9 kg*m^2", 0, 0], "point_mass.inertia[0]", "zero or more"),
    ("material.youngs_modulus", float("nan"), "material.youngs_modulus", "finite"),
    ("mesh.size", "inf mm", "mesh.size", "finite"),
    ("point_mass.position[2]", float("inf"), "point_mass.position[2]", "finite"),
    # Poisson ratio
    ("material.poisson_ratio", 0.5, "material.poisson_ratio", "between -1 and 0.5"),
    ("material.poisson_ratio", -1, "material.poisson_ratio", "between -1 and 0.5"),
    # point mass off the strip
    ("point_mass.position[0]", "40 mm", "point_mass.position[0]", "off the strip"),
    ("point_mass.position[0]", "-1 mm", "point_mass.position[0]", "off the strip"),
    ("point_mass.position[1]", "10.5 mm", "point_mass.position[1]", "off the strip"),
    # base block
    ("geometry.base.width", "10 mm", "geometry.base.width", "cantilever width"),
    ("geometry.base.height", "0.2 mm", "geometry.base.height", "cantilever thickness"),
    # enumerations
    ("mesh.element", "hex27", "mesh.element", "hex8, hex8i, hex20, beam"),
    ("point_mass.coupling", "glued", "point_mass.coupling", "distributing, rigid"),
    ("point_mass.surface", "side", "point_mass.surface", "top, bottom, all"),
    ("harmonic.method", "direct", "harmonic.method", "modal, full"),
    ("harmonic.direction", "w", "harmonic.direction", "x, y, z"),
    ("sensor.gyroscope.axis", 1, "sensor.gyroscope.axis", "x, y, z"),
    # ranges
    ("harmonic.range", ["300 Hz", "0 Hz"], "harmonic.range", "below"),
    ("sensor.band", ["40 Hz", "40 Hz"], "sensor.band", "below"),
    ("harmonic.range", ["0 Hz"], "harmonic.range", "exactly 2"),
    # integers
    ("mesh.thickness_layers", 0, "mesh.thickness_layers", "at least 1"),
    ("mesh.thickness_layers", 1.5, "mesh.thickness_layers", "whole number"),
    ("mesh.thickness_layers", "2", "mesh.thickness_layers", "whole number"),
    ("harmonic.points", 1, "harmonic.points", "at least 2"),
    # a boolean where a number (or a string) is expected
    ("geometry.cantilever.width", True, "geometry.cantilever.width", "got true"),
    ("modal.modes", True, "modal.modes", "got true"),
    ("material.poisson_ratio", False, "material.poisson_ratio", "got false"),
    ("output.vtu", "yes", "output.vtu", "true or false"),
    # damping and probes
    ("harmonic.damping", {"ratio": 0.02, "structural": 0.04}, "harmonic.damping", "exactly one"),
    ("harmonic.damping", {}, "harmonic.damping", "exactly one"),
    ("harmonic.damping.ratio", 1.0, "harmonic.damping.ratio", "below 1"),
    ("harmonic.damping.ratio", [0.02, 0.03], "harmonic.damping.ratio", "one ratio per mode"),
    (
        "harmonic.damping",
        {"rayleigh": {"alpha": 1.0, "ratio": 0.02}},
        "harmonic.damping.rayleigh",
        "not both",
    ),
    (
        "harmonic.damping",
        {"rayleigh": {"alpha": "1 s"}},
        "harmonic.damping.rayleigh.alpha",
        "a time",
    ),
    ("harmonic.probes[2]", "mode_7", "harmonic.probes[2]", "mode_1 to mode_6"),
    ("harmonic.probes[2]", "mode_0", "harmonic.probes[2]", "mode_1 to mode_6"),
    ("harmonic.probes", [], "harmonic.probes", "non-empty"),
    ("calibration.frequencies[0]", "0 Hz", "calibration.frequencies[0]", "greater than zero"),
    ("mesh.file", 3, "mesh.file", "mesh file path"),
]


@pytest.mark.parametrize(
    "path, value, key, fragment", BAD, ids=[f"{p}={v!r}"[:60] for p, v, _, _ in BAD]
)
def test_bad_input(path: str, value: Any, key: str, fragment: str) -> None:
    raw = mutate(valid(), path, value)
    with pytest.raises(CaseError) as info:
        parse_case(raw)
    msg = assert_one_sentence(info.value, key)
    assert fragment in msg


def test_top_level_not_a_mapping() -> None:
    with pytest.raises(CaseError, match="top level must be a mapping"):
        parse_case(["not", "a", "mapping"])  # type: ignore[arg-type]


# ----------------------------------------------------------------------------- property


def _slots(node: Any) -> list[tuple[Any, Any]]:
    """Every (container, key-or-index) pair inside ``node``, depth first."""
    out: list[tuple[Any, Any]] = []
    items = node.items() if isinstance(node, dict) else enumerate(node)
    for k, v in list(items):
        out.append((node, k))
        if isinstance(v, (dict, list)):
            out.extend(_slots(v))
    return out


def _mappings(node: Any) -> list[dict]:
    """Every mapping inside ``node`` (including itself)."""
    found = [node] if isinstance(node, dict) else []
    children = node.values() if isinstance(node, dict) else node if isinstance(node, list) else []
    for child in children:
        found.extend(_mappings(child))
    return found


WRONG = st.one_of(
    st.none(),
    st.booleans(),
    st.integers(-(10**30), 10**30),
    st.floats(allow_nan=True, allow_infinity=True),
    st.text(max_size=12),
    st.sampled_from(
        [
            "0.5 GPa",
            "mode_0",
            "mode_3",
            "-1 mm",
            "1 G",
            "nan Hz",
            "hex8i",
            "10**10**10 m",
            "1e-9",
            "0 Hz",
            "5 mV/(deg/s)",
            "250 deg/s",
            "7969 kg/m^3",
            "0.3",
            "1 mm\nx",
            "(m/s)^2",
        ]
    ),
    st.lists(st.sampled_from([0, 1.5, "1 mm", "2 Hz", None, "mode_1"]), max_size=4),
    st.dictionaries(
        st.sampled_from(["ratio", "structural", "rayleigh", "x"]),
        # a fresh empty mapping each time: one shared {} could be added into itself (a
        # cycle the generator would then recurse into)
        st.one_of(st.sampled_from([0.02, "1 Hz", None]), st.builds(dict)),
        max_size=2,
    ),
)


@st.composite
def mutated_cases(draw: st.DrawFn) -> dict[str, Any]:
    """The L-35 case with one to three random deletions, replacements or additions."""
    raw = valid()
    for _ in range(draw(st.integers(1, 3))):
        op = draw(st.sampled_from(["delete", "replace", "add"]))
        if op == "add":
            target = draw(st.sampled_from(_mappings(raw)))
            target[draw(st.text(min_size=1, max_size=8))] = draw(WRONG)
            continue
        slots = _slots(raw)
        if not slots:
            break
        container, k = draw(st.sampled_from(slots))
        if op == "delete":
            del container[k]
        else:
            container[k] = draw(WRONG)
    return raw


@settings(max_examples=250, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(mutated_cases())
def test_mutations_parse_or_raise_case_error(raw: dict[str, Any]) -> None:
    try:
        case = parse_case(raw)
    except CaseError as err:
        msg = str(err)
        assert "\n" not in msg
        assert msg.startswith(f"{err.key}: ") if err.key else msg
    else:
        assert isinstance(case, Case)
