"""Plausibility warnings (fem.case.plausibility): valid but probably unintended values."""

from __future__ import annotations

from pathlib import Path

import pytest
import yaml

from fem.case import case_warnings, load_case, response_warnings
from fem.units import G_ACCEL

ROOT = Path(__file__).resolve().parents[1]
L35 = ROOT / "cases" / "l35.yaml"
#: the shipped case files (not the study files: those have a ``base:`` case)
SHIPPED = [p for p in sorted((ROOT / "cases").glob("*.yaml"))
           if "base" not in yaml.safe_load(p.read_text())]  # fmt: skip


@pytest.mark.parametrize("path", SHIPPED, ids=[p.name for p in SHIPPED])
def test_shipped_cases_raise_no_warning(path: Path) -> None:
    assert case_warnings(load_case(path)) == []


WARNED = [
    ("material.youngs_modulus=195", "material.youngs_modulus", "did you mean 195 GPa?"),
    ("material.density=7.969", "material.density", "did you mean 7.969 g/cm^3?"),
    ("point_mass.mass=5", "point_mass.mass", "did you mean 5 g?"),
    ("point_mass.inertia=[1, 0, 0]", "point_mass.inertia[0]", "strip length squared"),
    ("sensor.gyroscope.axis=x", "sensor.gyroscope.axis", "use axis: y"),
    ("sensor.gyroscope.axis=z", "sensor.gyroscope.axis", "turns about y"),
    ("harmonic.direction=y", "sensor.gyroscope.axis", "use axis: z"),
    ("harmonic.direction=x", "harmonic.direction", "use z"),
    ("material.youngs_modulus=5e12", "material.youngs_modulus", "far above"),
    (
        "base_material={youngs_modulus: 70, poisson_ratio: 0.33, density: 2700 kg/m^3}",
        "base_material.youngs_modulus",
        "did you mean 70 GPa?",
    ),
]


@pytest.mark.parametrize(("override", "key", "fragment"), WARNED, ids=[w[0][:40] for w in WARNED])
def test_warned_naming_the_key_and_the_likely_value(override: str, key: str, fragment: str) -> None:
    warnings = case_warnings(load_case(L35, [override]))
    assert len(warnings) == 1, warnings
    assert warnings[0].startswith(f"{key}: ") and fragment in warnings[0], warnings
    assert "\n" not in warnings[0]


def test_a_wrong_density_does_not_also_blame_the_mass() -> None:
    warnings = case_warnings(load_case(L35, ["material.density=7.969"]))
    assert [w.split(":")[0] for w in warnings] == ["material.density"]


def _bending(f1_hz: float, length: float) -> float:
    import math

    return G_ACCEL / (2 * math.pi * f1_hz) ** 2 / length


def test_response_warning_when_the_gyroscope_senses_almost_nothing() -> None:
    case = load_case(L35)
    bending = _bending(139.0, 0.035)
    assert response_warnings(case, 139.0, 0.9 * bending) == []
    assert response_warnings(case, 139.0, 2e-3 * bending) == []
    (warning,) = response_warnings(case, 139.0, 1e-12)
    assert warning.startswith("sensor.gyroscope.axis: ") and "harmonic.direction" in warning


def test_response_warning_ignores_undefined_input() -> None:
    case = load_case(L35)
    assert response_warnings(case, 0.0, 0.0) == []
    assert response_warnings(case, float("nan"), 0.0) == []
