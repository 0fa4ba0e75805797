"""Reports read the Analysis; the paper appears only for a case that asks for it."""

from __future__ import annotations

import html
from pathlib import Path

import pytest

from fem.case import load_case
from fem.errors import CaseError
from fem.io.html_report import html_report
from fem.io.outputs import summary
from fem.io.report import markdown_report, terminal_summary
from fem.pipeline import analyse
from fem.references import paper_l35, reference_of

CASES = Path(__file__).resolve().parents[1] / "cases"
ALUMINIUM = ["material.youngs_modulus=69 GPa", "material.density=2700 kg/m^3"]


def _analysis(name: str, overrides=()):
    return analyse(load_case(CASES / name, ["mesh.element=beam", *overrides]))


@pytest.fixture(scope="module")
def l35():
    return _analysis("l35.yaml")


@pytest.fixture(scope="module")
def fabricated():
    return _analysis("l35-fabricated.yaml")


@pytest.fixture(scope="module")
def aluminium():
    return _analysis("l35.yaml", ALUMINIUM)


def _reports(analysis, tmp_path: Path) -> tuple[str, str]:
    page = html_report(analysis, tmp_path, case_sha256="ab" * 32)
    return markdown_report(analysis), html.unescape(page)


def test_the_l35_cases_ask_for_the_paper_and_the_fabricated_one_does_not() -> None:
    for name in ("l35", "l35-gmsh-hex", "l35-gmsh-tet", "l35-abaqus"):
        assert reference_of(load_case(CASES / f"{name}.yaml")) is paper_l35, name
    assert reference_of(load_case(CASES / "l35-fabricated.yaml")) is None


def test_an_unknown_reference_names_the_key() -> None:
    with pytest.raises(CaseError, match="reference"):
        load_case(CASES / "l35.yaml", ["reference=paper-l36"])


def test_l35_reports_compare_with_the_paper(l35, tmp_path: Path) -> None:
    md, page = _reports(l35, tmp_path)
    for text in (md, page):
        assert "A Developed Jerk Sensor for Seismic Vibration Measurements" in text
        assert "| 138.95 |" in text or "<td>138.95</td>" in text
        assert "0.0516" in text and "4844" in text
        assert "Eq. 26" in text and "the gyroscope mass at the tip" in text
    assert 'id="paper"' in page
    assert summary(l35, "")["paper"] == paper_l35.VALUES.as_dict()
    assert summary(l35, "")["paper"]["f1_hz_fea"] == 138.95


def test_fabricated_reports_never_mention_the_paper(fabricated, tmp_path: Path) -> None:
    md, page = _reports(fabricated, tmp_path)
    for text in (md, page):
        for word in (
            "paper",
            "Paper",
            "5 g mass",
            "mass at the tip",
            "Eq. 26",
            "Table 3",
            "138.95",
            "0.0516",
        ):
            assert word not in text, word
        assert "Euler–Bernoulli exact, mass where the case puts it" in text
        assert "Rayleigh" in text
    assert "paper" not in summary(fabricated, "")
    assert 'id="paper"' not in page


def test_a_different_design_gets_the_formulas_not_the_papers_results(aluminium, tmp_path):
    md, page = _reports(aluminium, tmp_path)
    for text in (md, page):
        assert "not the paper's design" in text
        assert "material.youngs_modulus 69 GPa (the paper: 195 GPa)" in text
        assert "Eq. 26" in text  # its formula, evaluated for this strip
        for number in ("138.95", "0.0516", "4844", "1026.11"):
            assert number not in text, number
    forms = aluminium.closed_forms
    assert f"| paper Eq. 26 as printed | {forms.f1_hz_eq26_as_printed:.5g} |" in md


def test_design_differences_name_every_changed_key() -> None:
    assert paper_l35.design_differences(load_case(CASES / "l35.yaml")) == []
    fab = paper_l35.design_differences(load_case(CASES / "l35-fabricated.yaml"))
    assert fab == [
        "geometry.cantilever.length 30 mm (the paper: 35 mm)",
        "point_mass.mass 3 g (the paper: 5 g)",
        "point_mass.position[0] 25 mm (the paper: 30 mm)",
    ]
    bare = paper_l35.design_differences(load_case(CASES / "l35.yaml", ["point_mass=null"]))
    assert bare[-2:] == [
        "point_mass.mass absent (the paper: 5 g)",
        "point_mass.position[0] absent (the paper: 30 mm)",
    ]


def test_terminal_summary_reads_the_analysis(l35) -> None:
    lines = terminal_summary(l35).splitlines()
    assert lines[0] == "design L-35:"
    assert "  strip (length x width x thickness): 35 x 20 x 0.5 mm" in lines
    head = lines.index(next(x for x in lines if x.lstrip().startswith("mode")))
    assert lines[head + 1].split()[:2] == ["1", f"{l35.modal.frequencies_hz[0]:.3f}"]
    static = lines[head + 1 + l35.modal.frequencies_hz.size]
    tip_mm = l35.static.tip_deflection * 1e3
    assert static.startswith(f"static 1 G: tip deflection {tip_mm:.5f} mm")
    band = l35.harmonic.band
    sj = lines[head + 2 + l35.modal.frequencies_hz.size]
    assert sj.startswith(f"S_j in 0.1-40 Hz: {band.mean:.5f} (deg/s)/(G/s) = ")
    # 5 mV/(deg/s) gyroscope: mV/(G/s) is five times (deg/s)/(G/s)
    assert f"= {band.mean * 5:.4f} mV/(G/s)" in sj
    assert f"jerk = gyroscope reading / S_j with S_j = {band.mean:.5f}" in terminal_summary(l35)
    checks_at = lines.index("checks:")
    assert [x.split()[1] for x in lines[checks_at + 1 :]] == [
        "first_frequency:", "sj_flatness:", "gyro_range_in_band:", "gyro_range_at_resonance:",
        "max_stress:", "max_jerk:",
    ]  # fmt: skip
    without = analyse(load_case(CASES / "l35.yaml", ["mesh.element=beam", "harmonic=null"]))
    text = terminal_summary(without)
    assert "S_j in" not in text and "jerk = gyroscope reading" not in text
    assert "skipped sj_flatness: no harmonic section" in text


def test_a_study_shows_table1_only_for_a_case_that_asks_for_the_paper() -> None:
    from fem.study import run_design

    assert run_design(CASES / "l35.yaml", [], ["formulas"])["paper_model"] == 10
    row = run_design(CASES / "l35.yaml", ["reference=null"], ["formulas"])
    assert "paper_model" not in row and "f1_hz_paper_fea" not in row
    assert row["f1_hz_euler_bernoulli"] == pytest.approx(137.24, abs=0.005)


@pytest.mark.parametrize(
    ("value", "kwargs", "text"),
    [
        (1e-25, {"resolution": 1e-9}, "0"),
        (-0.0, {}, "0"),
        (0.0, {}, "0"),
        (138.9512345, {}, "138.95"),
        (47512.345, {}, "47512"),
        (30966, {}, "30966"),
        (123456789.2, {}, "123456789"),
        (1.23456e-5, {}, "1.2346e-05"),
        (0.98765432, {"digits": 3}, "0.988"),
        (float("nan"), {}, "nan"),
        ("±2", {}, "±2"),
    ],
)
def test_numbers_at_sensible_precision(value, kwargs, text) -> None:
    from fem.io.numbers import number

    assert number(value, **kwargs) == text


def test_a_round_off_effective_mass_is_zero(l35) -> None:
    from fem.io.report import mode_rows

    fractions = l35.modal.effective_mass_fraction
    tiny = (abs(fractions) < 1e-9) & (fractions != 0)
    _, rows = mode_rows(l35)
    shown_zero = [[v == 0.0 for v in row[2:]] for row in rows]
    assert all(shown_zero[i][j] for i, j in zip(*tiny.nonzero(), strict=True))
    assert "e-1" not in markdown_report(l35).split("## Modes")[1].split("##")[0]


def test_html_is_self_contained_with_headed_tables(l35, tmp_path: Path) -> None:
    import re

    import matplotlib.pyplot as plt

    fig = plt.figure(figsize=(4, 3))  # a stand-in picture for the mode rendering
    fig.savefig(tmp_path / "mode_1.png")
    plt.close(fig)
    page = html_report(l35, tmp_path)
    assert "README" not in page and "see the" not in page.lower()
    assert page.count("<table>") == page.count("<table>\n<tr><th>")  # every table headed
    # the thumbnail opens the full picture, which is embedded once (not shown twice)
    assert '<a href="#mode-1"' in page and 'class="lightbox" id="mode-1"' in page
    full = re.findall(r'<div class="lightbox" id="mode-1">.*?src="(data:image/png;[^"]+)"', page)
    assert len(full) == 1 and page.count(full[0]) == 1
    assert 'src="http' not in page and 'href="http' not in page
    for word in ("Variation:", "Linearity:", "jerk = gyroscope reading / S_j"):
        assert word in html.unescape(page)
