"""The one closed-form evaluator (fem.closed_forms) against independent values."""

from __future__ import annotations

import math
from pathlib import Path

import pytest

from fem.case import load_case
from fem.closed_forms import evaluate

CASES = Path(__file__).resolve().parents[1] / "cases"

# summary.json's ``references`` keys (a contract), in order
SUMMARY_KEYS = [
    "EI_N_m2", "strip_mass_kg", "mass_position_mm", "f1_hz_eq26_as_printed",
    "f1_hz_eq26_as_tabulated", "f1_hz_euler_bernoulli", "f1_hz_euler_bernoulli_mass_at_tip",
    "f1_hz_euler_bernoulli_plate_modulus", "f1_hz_rayleigh", "eq9_tip_rotation_deg_per_G",
    "eq10_tip_deflection_mm_per_G", "beam_tip_deflection_mm_per_G",
    "beam_rotation_at_mass_deg_per_G", "eq23_S_j_deg_s_per_G_s_mass_at_tip",
    "eq23_S_j_deg_s_per_G_s_mass_at_position",
]  # fmt: skip


def test_l35_closed_forms_are_the_published_and_textbook_values() -> None:
    forms = evaluate(load_case(CASES / "l35.yaml"))
    # E W t^3 / 12 and rho W t L of the 35 x 20 x 0.5 mm strip (195 GPa, 7969 kg/m^3)
    assert forms.EI_N_m2 == pytest.approx(0.040625, rel=1e-12)
    assert forms.strip_mass_kg == pytest.approx(2.78915e-3, rel=1e-12)
    assert forms.mass_position_mm == pytest.approx(30.0, rel=1e-12)
    # paper Eq. 26: 130.18 Hz as printed, its Table 1 value 140.23 Hz with k1 at the mass
    assert forms.f1_hz_eq26_as_printed == pytest.approx(130.18, abs=0.005)
    assert forms.f1_hz_eq26_as_tabulated == pytest.approx(140.23, abs=0.005)
    # exact Euler-Bernoulli (docs/paper-formulas.md), Rayleigh just above it
    assert forms.f1_hz_euler_bernoulli == pytest.approx(137.24, abs=0.005)
    assert forms.f1_hz_euler_bernoulli_mass_at_tip == pytest.approx(112.79, abs=0.005)
    ratio = forms.f1_hz_euler_bernoulli_plate_modulus / forms.f1_hz_euler_bernoulli
    assert ratio == pytest.approx(1 / math.sqrt(1 - 0.27**2), rel=1e-9)
    assert 0 < forms.f1_hz_rayleigh / forms.f1_hz_euler_bernoulli - 1 < 1e-3
    # statics per G: mass at the tip (Eqs. 9-10) and at 30 mm (beam theory)
    assert forms.eq9_tip_rotation_deg_per_G == pytest.approx(0.050233, abs=5e-7)
    assert forms.eq10_tip_deflection_mm_per_G == pytest.approx(0.020858, abs=5e-7)
    assert forms.beam_tip_deflection_mm_per_G == pytest.approx(0.017187, abs=5e-7)
    assert forms.beam_rotation_at_mass_deg_per_G == pytest.approx(0.038973, abs=5e-7)
    assert forms.rotation_at_mass_rad_per_accel == pytest.approx(
        math.radians(0.038973) / 9.80665, rel=2e-5
    )
    summary = forms.as_summary()
    assert list(summary) == SUMMARY_KEYS
    assert summary["eq23_S_j_deg_s_per_G_s_mass_at_tip"] == summary["eq9_tip_rotation_deg_per_G"]


def test_a_strip_without_point_mass_is_the_bare_cantilever() -> None:
    case = load_case(CASES / "l35.yaml", ["point_mass=null", "harmonic=null"])
    forms = evaluate(case)
    # f1 = 1.8751^2 / (2 pi L^2) sqrt(EI / (rho A)) (Blevins Table 8-1)
    bare = 1.875104069**2 / (2 * math.pi * 0.035**2) * math.sqrt(0.040625 / (7969 * 1e-5))
    assert forms.f1_hz_euler_bernoulli == pytest.approx(bare, rel=1e-8)
    assert forms.f1_hz_euler_bernoulli_mass_at_tip == pytest.approx(bare, rel=1e-8)
    assert forms.mass_position_mm == pytest.approx(35.0)
    # with the mass "at the tip" the tabulated variant is the printed one and is left out
    assert forms.f1_hz_eq26_as_tabulated is None
    assert "f1_hz_eq26_as_tabulated" not in forms.as_summary()
    # tip deflection under self weight q L^4 / (8 EI)
    q = 7969 * 1e-5 * 9.80665
    assert forms.beam_tip_deflection_mm_per_G == pytest.approx(q * 0.035**4 / 8 / 0.040625 * 1e3)


def test_fabricated_case_uses_its_own_mass_and_position() -> None:
    forms = evaluate(load_case(CASES / "l35-fabricated.yaml"))
    assert forms.mass_position_mm == pytest.approx(25.0)
    assert forms.strip_mass_kg == pytest.approx(7969 * 0.03 * 0.02 * 0.5e-3, rel=1e-12)
    # slope at a of a point load P at a plus a uniform load q (Timoshenko & Gere):
    # P a^2 / (2 EI) + q a (3 L^2 - 3 L a + a^2) / (6 EI), per G, in degrees
    length, a, ei, g = 0.030, 0.025, 0.040625, 9.80665
    p, q = 3e-3 * g, 7969 * 1e-5 * g
    slope = p * a**2 / (2 * ei) + q * a * (3 * length**2 - 3 * length * a + a**2) / (6 * ei)
    assert forms.beam_rotation_at_mass_deg_per_G == pytest.approx(math.degrees(slope), rel=1e-12)
    # Eq. 9 moves the same mass to the tip: L^2/EI (m/2 + m_strip/6) g
    eq9 = length**2 / ei * (3e-3 / 2 + 7969 * 1e-5 * length / 6) * g
    assert forms.eq9_tip_rotation_deg_per_G == pytest.approx(math.degrees(eq9), rel=1e-12)
