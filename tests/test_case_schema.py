"""The declared case schema: plausible ranges, keys against each other, the reference key,
YAML limits, and the study's key paths (fem.case.schema, fem.case.checks)."""

from __future__ import annotations

import re
import subprocess
import sys
from pathlib import Path

import pytest

from fem.case import REFERENCES, load_case
from fem.case.ranges import RANGES
from fem.case.schema import TOP_KEYS, unknown_key
from fem.errors import CaseError

ROOT = Path(__file__).resolve().parents[1]
L35 = ROOT / "cases" / "l35.yaml"

REFUSED = [
    # absurd sizes with real length units, and numerically singular magnitudes
    ("geometry.cantilever.length=35 parsecs", "geometry.cantilever.length", "1 um to 10 m"),
    ("geometry.cantilever.length=1 lightyear", "geometry.cantilever.length", "1 um to 10 m"),
    ("geometry.cantilever.length=1e30 mm", "geometry.cantilever.length", "1 um to 10 m"),
    ("geometry.cantilever.length=35", "geometry.cantilever.length", "did you mean 35 mm"),
    ("geometry.cantilever.thickness=1e-30 mm", "geometry.cantilever.thickness", "1 um"),
    ("material.density=1e-300 kg/m^3", "material.density", "1 kg/m^3 to 1e5 kg/m^3"),
    ("material.youngs_modulus=1e-3 Pa", "material.youngs_modulus", "1 Pa to 10 TPa"),
    ("point_mass.inertia=[1e30, 0, 0]", "point_mass.inertia[0]", "0 to 100 kg*m^2"),
    ("point_mass.mass=1e-20 kg", "point_mass.mass", "1 ug to 1000 kg"),
    ("harmonic.range=[0 Hz, 1e12 Hz]", "harmonic.range[1]", "0 Hz to 1 MHz"),
    ("harmonic.accelerations[0]=1e9 G", "harmonic.accelerations[0]", "1e4 G"),
    ("sensor.gyroscope.sensitivity=1e9 mV/(deg/s)", "sensor.gyroscope.sensitivity", "V/(rad/s)"),
    ("sensor.gyroscope.range=1e-9 deg/s", "sensor.gyroscope.range", "rad/s"),
    (
        "mesh={element: hex20, file: a.msh, sets: {fixed: {plane: 'x = 3 parsec'}, tip: X}}",
        "mesh.sets.fixed.plane",
        "-10 m",
    ),  # fmt: skip
    # counts: checked as numbers before anything becomes an integer
    ("harmonic.points=1000000000", "harmonic.points", "2 to 100000000"),
    ("modal.modes=1e400", "modal.modes", "whole number"),
    ("mesh.thickness_layers=100000000000000000000", "mesh.thickness_layers", "1 to 100"),
    # zero damping
    ("harmonic.damping.ratio=0", "harmonic.damping.ratio", "infinite at resonance"),
    (
        "harmonic.damping.ratio=[0.02, 0, 0.02, 0.02, 0.02, 0.02]",
        "harmonic.damping.ratio[1]",
        "infinite",
    ),  # fmt: skip
    ("harmonic.damping={structural: 0}", "harmonic.damping.structural", "infinite"),
    ("harmonic.damping={rayleigh: {alpha: 0, beta: 0}}", "harmonic.damping.rayleigh", "infinite"),
    ("harmonic.damping={rayleigh: {alpha: 0}}", "harmonic.damping.rayleigh", "infinite"),
    # the point mass and the surface it couples to
    ("point_mass.position[2]=-0.25 mm", "point_mass.position[2]", "below the top surface"),
    ("point_mass.position[2]=0 mm", "point_mass.position[2]", "below the top surface"),
    ("point_mass.position[2]=20 mm", "point_mass.pinball_radius", "catches no node"),
    ("point_mass.surface=bottom", "point_mass.position[2]", "above the bottom surface"),
    # frequencies read off the sweep
    ("sensor.band=[0.1 Hz, 400 Hz]", "sensor.band[1]", "harmonic.range"),
    ("calibration.frequencies=[10 Hz, 500 Hz]", "calibration.frequencies[1]", "harmonic.range"),
    ("harmonic.probes=[1 Hz, 400 Hz]", "harmonic.probes[1]", "harmonic.range"),
    ("harmonic.range=[50 Hz, 300 Hz]", "harmonic.probes[0]", "harmonic.range"),
    # a mesh size larger than the part blames the size the user gave
    ("mesh.size=50 mm", "mesh.size", "larger than the part"),
    ("mesh.size_x=50 mm", "mesh.size_x", "geometry.cantilever.length"),
    ("mesh={element: beam, size: 36 mm}", "mesh.size", "larger than the part"),
    # the reference
    ("reference=paper", "reference", "paper-l35"),
    ("reference=1", "reference", "paper-l35"),
]


@pytest.mark.parametrize(("override", "key", "fragment"), REFUSED, ids=[r[0][:50] for r in REFUSED])
def test_refused_naming_the_key(override: str, key: str, fragment: str) -> None:
    with pytest.raises(CaseError) as info:
        load_case(L35, [override])
    msg = str(info.value)
    assert info.value.key == key, msg
    assert msg.startswith(f"{key}: ") and "\n" not in msg
    assert fragment in msg, msg


ACCEPTED = [
    "point_mass.position[2]=0.2504 mm",  # just above the top surface
    "point_mass.position[2]=1 mm",  # above the surface, inside the pinball
    "point_mass.surface=all",
    "point_mass=null",
    "harmonic.damping={rayleigh: {alpha: 1.5}}",
    "harmonic=null",  # no sweep: the band and calibration are not checked against one
    "mesh.size=20 mm",
    "mesh.size_y=30 mm",  # one element across the width: the mesher makes one
    "mesh.base_size=11 mm",
    "mesh.element=beam",
]


@pytest.mark.parametrize("override", ACCEPTED)
def test_accepted(override: str) -> None:
    load_case(L35, [override])


def test_surface_tolerance_is_a_thousandth_of_the_thickness() -> None:
    load_case(L35, ["point_mass.position[2]=0.24951 mm"])  # 0.49 um inside: on the surface
    with pytest.raises(CaseError, match="below the top surface"):
        load_case(L35, ["point_mass.position[2]=0.2494 mm"])


def test_reference_key() -> None:
    assert REFERENCES == ("paper-l35",)
    assert load_case(L35).reference is None or load_case(L35).reference == "paper-l35"
    assert load_case(L35, ["reference=paper-l35"]).reference == "paper-l35"
    assert load_case(L35, ["reference=null"]).reference is None
    assert "reference" in TOP_KEYS


def test_every_range_is_ordered_and_documented() -> None:
    for name, limits in RANGES.items():
        assert limits.low < limits.high, name
        assert limits.text and limits.noun, name


@pytest.mark.parametrize("depth", [40, 300, 5000])
def test_deeply_nested_yaml_is_one_sentence(tmp_path: Path, depth: int) -> None:
    path = tmp_path / "deep.yaml"
    path.write_text("name: x\ngeometry: " + "[" * depth + "]" * depth + "\n")
    with pytest.raises(CaseError, match=r"line 2: lists and mappings are nested more than 32"):
        load_case(path)


def test_alias_bombs_are_refused(tmp_path: Path) -> None:
    lines = ["a: &a [1, 2, 3, 4, 5, 6, 7, 8, 9, 10]"]
    for i, name in enumerate("bcdef"):
        prev = "abcdef"[i]
        lines.append(f"{name}: &{name} [{', '.join([f'*{prev}'] * 10)}]")
    path = tmp_path / "bomb.yaml"
    path.write_text("\n".join(lines) + "\n")
    with pytest.raises(CaseError, match="more than 100000 values"):
        load_case(path)


def test_recursive_alias_is_refused(tmp_path: Path) -> None:
    path = tmp_path / "cycle.yaml"
    path.write_text("name: &a [*a]\n")
    with pytest.raises(CaseError, match="nested more than"):
        load_case(path)


@pytest.mark.parametrize(
    ("path", "fragment"),
    [
        ("geometry.cantilever.thikness", "did you mean 'thickness'"),
        ("colour", "top level"),
        ("mesh.sets.fixd", "did you mean 'fixed'"),
        ("mesh.size.x", "holds a value"),
    ],
)
def test_unknown_key_paths(path: str, fragment: str) -> None:
    problem = unknown_key(path)
    assert problem is not None and fragment in problem


@pytest.mark.parametrize(
    "path",
    ["geometry.cantilever.length", "point_mass.position[2]", "mesh.sets.fixed.plane",
     "harmonic.damping.rayleigh.beta", "reference", "output.render_modes"],
)  # fmt: skip
def test_known_key_paths(path: str) -> None:
    assert unknown_key(path) is None


CLI = [
    ["--set", "geometry.cantilever.length=35 parsecs"],
    ["--set", "harmonic.damping.ratio=0"],
    ["--set", "point_mass.position[2]=-0.25 mm"],
    ["--set", "mesh.size=50 mm"],
]


@pytest.mark.parametrize("args", CLI, ids=[a[1] for a in CLI])
@pytest.mark.parametrize("command", ["check", "run"])
def test_cli_refuses_with_one_line_and_writes_nothing(
    tmp_path: Path, command: str, args: list[str]
) -> None:
    out = tmp_path / "out"
    extra = ["--out", str(out)] if command == "run" else []
    result = subprocess.run(
        [sys.executable, "-m", "fem.cli", command, str(L35), *args, *extra],
        capture_output=True, text=True, cwd=tmp_path, timeout=120,
    )  # fmt: skip
    lines = [ln for ln in result.stderr.splitlines() if ln.strip()]
    assert result.returncode == 2, result.stderr
    assert len(lines) == 1 and lines[0].startswith("error: "), result.stderr
    key = args[1].split("=")[0]
    assert re.sub(r"\[\d+\]", "", key).split(".")[0] in lines[0]
    assert "Traceback" not in result.stderr
    assert not out.exists()
    assert list(tmp_path.iterdir()) == []
