"""The design section and the design checks, for the L-35, the fabricated sensor and the
aluminium strip: the numbers each report states and the verdicts each gets."""

from __future__ import annotations

import dataclasses
import html
import math
from pathlib import Path

import pytest

from fem.case import load_case
from fem.design_checks import FLATNESS_LIMIT_PCT, checks
from fem.io.design import design_rows, design_summary
from fem.io.html_report import html_report
from fem.io.outputs import summary
from fem.io.report import markdown_report
from fem.pipeline import analyse

CASES = Path(__file__).resolve().parents[1] / "cases"
BEAM = ["mesh.element=beam"]  # the same statuses as hex20 (checked by hand), in a second


def _analysis(name: str, overrides=()):
    return analyse(load_case(CASES / f"{name}.yaml", [*BEAM, *overrides]))


@pytest.fixture(scope="module")
def l35():
    return _analysis("l35")


@pytest.fixture(scope="module")
def fabricated():
    return _analysis("l35-fabricated")


@pytest.fixture(scope="module")
def aluminium():
    return _analysis("l35-aluminium")


def _stresses_computed(analysis) -> bool:
    return getattr(analysis, "stresses", None) is not None


def _statuses(analysis) -> dict[str, str]:
    return {c.name: c.status for c in checks(analysis)}


def _rows(analysis) -> dict[str, str]:
    return {what: value for what, value, _ in design_rows(analysis)[1]}


def test_l35_design_section(l35) -> None:
    rows = _rows(l35)
    assert rows["strip (length x width x thickness)"] == "35 x 20 x 0.5 mm"
    assert rows["base (length x width x height)"] == "5 x 20 x 10 mm"
    assert rows["strip material"] == (
        "stainless-304: E 195 GPa, nu 0.27, rho 7969 kg/m^3, yield strength 252.1 MPa"
    )
    assert rows["gyroscope mass"] == "5 g"
    assert rows["gyroscope position"] == "(30, 0, 0.25) mm"
    assert rows["gyroscope coupling"].startswith("distributing, pinball radius 5 mm")
    assert rows["gyroscope data"] == "5 mV/(deg/s), range ±250 deg/s, axis y"
    assert rows["damping and method"].startswith("modal damping ratio 0.02; applied as:")
    d = design_summary(l35)
    assert d["gyroscope"]["distance_from_tip_mm"] == pytest.approx(5.0)
    assert d["material"]["yield_strength_mpa"] == pytest.approx(252.1)
    assert "Table 2" in d["material"]["sources"]["youngs_modulus"]  # the paper's values


def _stress(analysis) -> str:
    """All three sensors stay elastic: at resonance and the largest level the L-35 reaches
    about 110 MPa of 252 (the paper: "within the elastic limit"), the aluminium strip
    about 97 of 276, the fabricated sensor about 38 of 252; skipped without stresses."""
    return "pass" if _stresses_computed(analysis) else "skipped"


def test_l35_checks(l35) -> None:
    assert _statuses(l35) == {
        "first_frequency": "pass", "sj_flatness": "pass", "gyro_range_in_band": "pass",
        "gyro_range_at_resonance": "warn", "max_stress": _stress(l35), "max_jerk": "pass",
    }  # fmt: skip
    by_name = {c.name: c for c in checks(l35)}
    f1 = l35.modal.frequencies_hz[0]
    assert by_name["first_frequency"].value == pytest.approx(f1 / 40.0)
    assert by_name["sj_flatness"].value == pytest.approx(l35.harmonic.band.variation_pct)
    assert by_name["sj_flatness"].limit == pytest.approx(12.5)
    assert by_name["max_jerk"].value == pytest.approx(l35.harmonic.calibration.max_jerk_G_s)
    assert by_name["max_jerk"].limit == pytest.approx(2 * math.pi * 40 * 2)
    # the resonance probe at 2 G turns the gyroscope at least as fast as the check says
    mode_1 = [p for p in l35.harmonic.probes if p["probe"] == "mode_1"]
    assert by_name["gyro_range_at_resonance"].value >= mode_1[-1]["angular_velocity_deg_s"]
    assert by_name["gyro_range_at_resonance"].value > 1000  # the paper's Table 3: 2052


def test_fabricated_design_section(fabricated) -> None:
    rows = _rows(fabricated)
    assert rows["strip (length x width x thickness)"] == "30 x 20 x 0.5 mm"
    assert rows["base (length x width x height)"] == "30 x 30 x 15 mm"
    assert rows["gyroscope mass"] == "3 g"
    assert rows["gyroscope position"] == "(25, 0, 0.25) mm"
    assert "0.1, 0.3, 0.6, 0.9, 1.2 G" in rows["excitation"]


def test_fabricated_checks(fabricated) -> None:
    """Its f1 is more than five times the band top: stiffer than the rule asks."""
    statuses = _statuses(fabricated)
    assert statuses["first_frequency"] == "warn" and statuses["sj_flatness"] == "pass"
    assert statuses["max_stress"] == _stress(fabricated)
    first = checks(fabricated)[0]
    assert first.value > 5 and "above the rule" in first.sentence
    assert statuses["gyro_range_in_band"] == "pass" and statuses["max_jerk"] == "pass"


def test_aluminium_design_section(aluminium) -> None:
    rows = _rows(aluminium)
    assert rows["strip material"] == (
        "aluminium-6061-t6: E 68.9 GPa, nu 0.33, rho 2700 kg/m^3, yield strength 276 MPa"
    )
    assert rows["base material"] == "the strip's"
    sources = {what: source for what, _, source in design_rows(aluminium)[1]}
    assert sources["strip material"] == "ASM Handbook Vol. 2 (1990), typical values of 6061-T6"


def test_aluminium_checks(aluminium) -> None:
    """A third of the steel's stiffness: f1 about 2.2 times the band top, S_j not flat."""
    assert _statuses(aluminium) == {
        "first_frequency": "warn", "sj_flatness": "warn", "gyro_range_in_band": "pass",
        "gyro_range_at_resonance": "warn", "max_stress": _stress(aluminium), "max_jerk": "pass",
    }  # fmt: skip
    flat = checks(aluminium)[1]
    assert flat.value > FLATNESS_LIMIT_PCT and "not flat" in flat.sentence


def test_each_report_states_its_design_and_checks(l35, fabricated, aluminium, tmp_path) -> None:
    for analysis, strip in ((l35, "35 x 20 x 0.5 mm"), (fabricated, "30 x 20 x 0.5 mm"),
                            (aluminium, "35 x 20 x 0.5 mm")):  # fmt: skip
        md = markdown_report(analysis)
        page = html.unescape(html_report(analysis, tmp_path))
        for text in (md, page):
            assert text.index("Design") < text.index("Modes")
            assert strip in text
            for c in checks(analysis):
                assert c.sentence in text
        assert 'id="design"' in page and 'id="checks"' in page
        data = summary(analysis, "")
        assert data["design"]["strip_mm"]["length"] == pytest.approx(
            analysis.case.geometry.cantilever.length * 1e3
        )
        assert [c["status"] for c in data["checks"]] == [c.status for c in checks(analysis)]
        assert set(data["checks"][0]) >= {"name", "status", "value", "limit", "unit"}


def test_a_small_gyroscope_range_warns_in_the_band() -> None:
    analysis = _analysis("l35", ["sensor.gyroscope.range=10 deg/s"])
    by_name = {c.name: c for c in checks(analysis)}
    assert by_name["gyro_range_in_band"].status == "warn"
    assert by_name["max_jerk"].status == "warn"  # 10 deg/s / S_j < 2 G at 40 Hz


def test_without_a_harmonic_section_the_response_checks_are_skipped() -> None:
    analysis = _analysis("l35", ["harmonic=null"])
    statuses = _statuses(analysis)
    assert statuses["first_frequency"] == "pass"
    response = ("sj_flatness", "gyro_range_in_band", "gyro_range_at_resonance", "max_jerk")
    assert {statuses[n] for n in response} == {"skipped"}


def test_the_stress_check_reads_the_stresses(l35) -> None:
    if "stresses" not in {f.name for f in dataclasses.fields(l35)}:
        check = {c.name: c for c in checks(l35)}["max_stress"]
        assert check.status == "skipped" and "stresses not computed" in check.sentence
        return
    check = {c.name: c for c in checks(l35)}["max_stress"]
    assert "at the mode_1 probe" in check.sentence and "2 G" in check.sentence
    sigma = l35.stresses.max_von_mises_pa / 1e6
    assert check.value == pytest.approx(sigma) and check.limit == pytest.approx(252.1)
    assert check.status == ("pass" if sigma <= 252.1 else "warn")
    no_yield = analyse(load_case(CASES / "l35.yaml", [*BEAM, "material={youngs_modulus: "
                                                      "195 GPa, poisson_ratio: 0.27, density: "
                                                      "7969 kg/m^3}"]))  # fmt: skip
    assert {c.name: c for c in checks(no_yield)}["max_stress"].status == "skipped"
    weak = analyse(load_case(CASES / "l35.yaml", [*BEAM, "material.yield_strength=50 MPa"]))
    assert {c.name: c for c in checks(weak)}["max_stress"].status == "warn"


def test_the_jerk_check_holds_a_records_peak_jerk_too() -> None:
    analysis = analyse(load_case(CASES / "l35-transient.yaml", BEAM))
    check = {c.name: c for c in checks(analysis)}["max_jerk"]
    peak = float(analysis.transient.metrics["peak_jerk_G_s"])
    assert check.limit == pytest.approx(max(peak, 2 * math.pi * 40 * 2))
    assert f"the record's peak jerk {peak:.4g} G/s" in check.sentence
    assert check.status == ("pass" if check.value >= check.limit else "warn")
