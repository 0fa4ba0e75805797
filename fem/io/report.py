"""The human-readable reports of a run, read from the typed ``Analysis``: report.md here,
the terminal summary ``jerkfem run`` prints (:func:`terminal_summary`), and the tables of
report.html (:mod:`fem.io.html_report`).

The tables are built by the ``*_rows`` functions as (header, rows) so that the Markdown
and the HTML report show the same numbers. Every case gets the comparison with the
closed forms that hold for its own design (exact Euler-Bernoulli with its point mass
where it puts it, Rayleigh, beam statics); the paper's formulas and numbers appear only
for a case that asks for them (``reference: paper-l35``, :mod:`fem.references`).
"""

from __future__ import annotations

from types import ModuleType
from typing import TYPE_CHECKING

import numpy as np

from fem.constants import RAD_TO_DEG, STANDARD_GRAVITY
from fem.design_checks import checks
from fem.io.design import design_lines, design_rows
from fem.io.numbers import MASS_FRACTION_RESOLUTION, cleaned, number
from fem.references import reference_of

if TYPE_CHECKING:
    from fem.pipeline import Analysis


def paper_results(analysis: Analysis) -> ModuleType | None:
    """The case's reference when its published *results* apply: the case asks for it and
    is the published design. (Its formulas apply to any design: :func:`reference_of`.)"""
    paper = reference_of(analysis.case)
    if paper is None or paper.design_differences(analysis.case):
        return None
    return paper


def fmt(v) -> str:
    """A table cell as text: floats to 5 significant digits (:func:`number`)."""
    return number(v)


def _table(header: list[str], rows: list[list]) -> str:
    lines = ["| " + " | ".join(header) + " |", "|" + "---|" * len(header)]
    lines += ["| " + " | ".join(fmt(v) for v in r) + " |" for r in rows]
    return "\n".join(lines)


def pct(value: float, reference: float) -> str:
    """``value`` against ``reference`` as a signed percentage."""
    return f"{(value / reference - 1) * 100:+.2f}%"


Rows = tuple[list[str], list[list]]
"""A table as (header, rows); cells are numbers (formatted by the writer) or strings."""


def model_sentence(analysis: Analysis) -> str:
    """One sentence: element, cell counts, DOFs and masses."""
    model = analysis.model
    parts = ", ".join(f"{k} {v * 1e3:.4f} g" for k, v in model.part_masses.items())
    return (
        f"Model: {model.element} ({model.mesh.cell_type}), {model.mesh.n_cells} elements, "
        f"{model.mesh.n_nodes} nodes, {model.n_dofs} free DOFs; total mass "
        f"{model.total_mass * 1e3:.4f} g ({parts})."
    )


def mode_rows(analysis: Analysis) -> Rows:
    """Mode table: frequency and effective mass fractions."""
    modal = analysis.modal
    return (
        ["mode", "frequency (Hz)", "eff. mass fraction x", "y", "z"],
        [
            [i + 1, f, *(cleaned(x, MASS_FRACTION_RESOLUTION)
                         for x in modal.effective_mass_fraction[i])]
            for i, f in enumerate(modal.frequencies_hz)
        ],
    )  # fmt: skip


def frequency_rows(analysis: Analysis) -> Rows:
    """The first frequency against the closed forms (and the paper, when referenced)."""
    forms = analysis.closed_forms
    paper = reference_of(analysis.case)
    f1 = float(analysis.modal.frequencies_hz[0])
    rows: list[list] = [["FE (this run)", f1, ""]]
    if paper_results(analysis) is not None:
        fea = paper.VALUES.f1_hz_fea
        rows.append(["paper FEA (ANSYS, Table 1)", fea, pct(f1, fea)])
    if paper is not None:
        rows.append(["paper Eq. 26 as printed", forms.f1_hz_eq26_as_printed,
                     pct(f1, forms.f1_hz_eq26_as_printed)])  # fmt: skip
        if forms.f1_hz_eq26_as_tabulated is not None:
            tab = forms.f1_hz_eq26_as_tabulated
            rows.append(
                ["paper Eq. 26 with k1 at the mass (reproduces Table 1)", tab, pct(f1, tab)]
            )
    rows += [
        ["Euler–Bernoulli exact, mass where the case puts it", forms.f1_hz_euler_bernoulli,
         pct(f1, forms.f1_hz_euler_bernoulli)],
        ["same with plate modulus E/(1-nu^2)", forms.f1_hz_euler_bernoulli_plate_modulus,
         pct(f1, forms.f1_hz_euler_bernoulli_plate_modulus)],
    ]  # fmt: skip
    if paper is not None:
        tip = forms.f1_hz_euler_bernoulli_mass_at_tip
        rows.append(["Euler–Bernoulli exact, mass at the tip (the paper's model)", tip,
                     pct(f1, tip)])  # fmt: skip
    rows.append(["Rayleigh (static shape)", forms.f1_hz_rayleigh, pct(f1, forms.f1_hz_rayleigh)])
    return ["source", "f1 (Hz)", "FE vs source"], rows


def static_rows(analysis: Analysis) -> Rows:
    """Static 1 G tip deflection and gyroscope rotation against beam theory (and the
    paper's Eqs. 9-10 with the mass at the tip, when referenced)."""
    forms, static = analysis.closed_forms, analysis.static
    with_paper = reference_of(analysis.case) is not None
    header = ["quantity", "FE", "beam theory, mass where the case puts it"]
    rows: list[list] = [
        ["tip deflection (mm)", static.tip_deflection * 1e3, forms.beam_tip_deflection_mm_per_G],
        ["gyroscope rotation (deg)", static.gyro_rotation * RAD_TO_DEG,
         forms.beam_rotation_at_mass_deg_per_G],
    ]  # fmt: skip
    if with_paper:
        header.append("paper Eq. 9/10 (mass at the tip)")
        rows[0].append(forms.eq10_tip_deflection_mm_per_G)
        rows[1].append(forms.eq9_tip_rotation_deg_per_G)
    return header, rows


STRESS_NOTE = (
    "Von Mises stresses recovered at the elements' Gauss points and extrapolated to the "
    "nodes (beams: the section corners). The largest is taken everywhere, the strip's root "
    "included, where the re-entrant corner against the base makes the elastic stress "
    "singular: that value grows as the mesh is refined. The top-face bending stress "
    "(sigma_xx, the mean across the width; stress_along_strip.csv gives it along the "
    "strip) is the design value away from the corner. At a probe, the stresses are the "
    "largest over the phase cycle."
)


def stress_rows(analysis: Analysis) -> Rows:
    """The largest von Mises and top-face bending stresses at the static load and at each
    probe's largest level, with their share of the yield strength when the case has one."""
    stresses = analysis.stresses
    yields = [
        m.yield_strength
        for m in (analysis.case.material, analysis.case.base_material)
        if m is not None and getattr(m, "yield_strength", None)
    ]
    yield_pa = min(yields) if yields else None
    header = ["load", "largest von Mises (MPa)", "where: x, y, z (mm)",
              "top-face bending (MPa)"]  # fmt: skip
    if yield_pa is not None:
        header.append(f"von Mises / yield {yield_pa / 1e6:.4g} MPa")

    def row(label: str, summary) -> list:
        where = ", ".join(f"{c * 1e3:.3g}" for c in summary.location_m)
        cells = [label, summary.max_von_mises_pa / 1e6, where,
                 summary.max_bending_stress_pa / 1e6]  # fmt: skip
        if yield_pa is not None:
            cells.append(f"{100 * summary.max_von_mises_pa / yield_pa:.3g} %")
        return cells

    rows = [row(f"static {analysis.static.accel / STANDARD_GRAVITY:g} G", stresses.static)]
    levels = analysis.harmonic.levels if analysis.harmonic is not None else ()
    for probe in stresses.probes:
        if probe.per_level:
            level_g = levels[-1] / STANDARD_GRAVITY if len(levels) else float("nan")
            label = f"{probe.probe} ({probe.frequency_hz:.5g} Hz), {level_g:g} G"
            rows.append(row(label, probe.per_level[-1]))
    return header, rows


def harmonic_sentence(analysis: Analysis) -> str:
    """Method, damping and frequency grid of the sweep."""
    harmonic = analysis.harmonic
    return (
        f"{harmonic.method} method, {harmonic.damping_note}; {harmonic.freq_hz.size} "
        f"frequencies in {harmonic.freq_hz[0]:g}–{harmonic.freq_hz[-1]:g} Hz."
    )


def probe_rows(analysis: Analysis) -> Rows:
    """Probe amplitudes in the paper's Table 3 layout: a row per level, two columns a probe."""
    harmonic = analysis.harmonic
    labels = list(dict.fromkeys(r["probe"] for r in harmonic.probes))
    header = ["accel (G)"]
    for label in labels:
        freq = next(r["frequency_hz"] for r in harmonic.probes if r["probe"] == label)
        header += [f"U_tip (mm) @ {freq:.5g} Hz", f"Omega (deg/s) @ {freq:.5g} Hz"]
    table_rows = []
    for i, accel in enumerate(harmonic.levels):
        row = [accel / STANDARD_GRAVITY]
        for label in labels:
            probe = [x for x in harmonic.probes if x["probe"] == label][i]
            row += [probe["tip_deflection_mm"], probe["angular_velocity_deg_s"]]
        table_rows.append(row)
    return header, table_rows


def gyro_mV_per_deg_s(analysis) -> float:
    """The gyroscope's output per angular rate, mV/(deg/s) (the case gives V/(rad/s))."""
    return analysis.case.sensor.gyro_sensitivity / RAD_TO_DEG * 1e3


def _pct_of(value: float, reference: float) -> str:
    return f"{(value / reference - 1) * 100:+.2f} %"


def band_deviation_pct(analysis: Analysis) -> float:
    """The largest deviation of S_j in the band from the band mean, in % (the paper's
    "±x %" of a constant sensitivity)."""
    band = analysis.harmonic.band
    return max(band.maximum / band.mean - 1, 1 - band.minimum / band.mean) * 100


def gyro_full_scale_mV(analysis: Analysis) -> float:
    """The gyroscope's full-scale output: its range times its sensitivity (mV)."""
    return analysis.case.sensor.gyro_range * RAD_TO_DEG * gyro_mV_per_deg_s(analysis)


VARIATION_DEFINITION = (
    "Variation: (largest S_j - smallest S_j) / band mean over the band, in %. Stated as "
    "±% (the way published sensors state it): the largest deviation of S_j from the band "
    "mean, the largest error of a jerk read with the band mean anywhere in the band."
)
LINEARITY_DEFINITION = (
    "Linearity: the largest distance of a calibration point from the fitted line, in % of "
    "the largest calibration output, stated as ±% (the way published sensors state it)."
)


def sensitivity_statement(analysis: Analysis) -> list[str]:
    """Which S_j to use, said plainly, and how the other two differ from it."""
    h = analysis.harmonic
    band, cal = h.band, h.calibration
    gyro = gyro_mV_per_deg_s(analysis)
    mean_mv = band.mean * gyro
    lo, hi = band.band_hz
    f_top = band.band_hz[1]
    use = (
        f"Use S_j = {fmt(band.mean)} (deg/s)/(G/s) = {fmt(mean_mv)} mV/(G/s): jerk = "
        "gyroscope reading / S_j (the reading in deg/s gives the jerk in G/s; in mV, "
        f"through the gyroscope's {fmt(gyro)} mV/(deg/s), likewise). This S_j is the band "
        f"mean, the average of S_j over {lo:g}-{hi:g} Hz: it belongs to the sensor, not to "
        "a choice of calibration points or levels, and a jerk read with it anywhere in the "
        f"band is within {_pct_of(band.minimum, band.mean)} to "
        f"{_pct_of(band.maximum, band.mean)} of the true jerk (S_j runs from "
        f"{fmt(band.minimum)} to {fmt(band.maximum)} (deg/s)/(G/s))."
    )
    others = (
        "The other two: the calibration slope through the origin, "
        f"{fmt(cal.slope_through_origin_mV_per_G_s)} mV/(G/s) "
        f"({_pct_of(cal.slope_through_origin_mV_per_G_s, mean_mv)} from the band mean), "
        "fits reading = S_j x jerk to the calibration points; it weights the largest jerks "
        f"(the highest frequencies and levels) most, so it leans towards S_j near {f_top:g} "
        "Hz. The least-squares fit with intercept, reading = "
        f"{fmt(cal.slope_mV_per_G_s)} mV/(G/s) x jerk {cal.intercept_mV:+.3g} mV "
        f"({_pct_of(cal.slope_mV_per_G_s, mean_mv)}), is the usual calibration line; "
        "its intercept is no offset of the sensor (at rest the gyroscope reads 0) but the "
        "trace of S_j rising with frequency, so it is not for converting readings. The "
        "three agree when S_j is flat over the band (f1 far above it) and part as much as "
        "S_j varies."
    )
    return [use, others]


def sensitivity_rows(analysis: Analysis) -> Rows:
    """Band sensitivity and calibration fit, ours and in the paper's terms (against the
    paper's numbers, for its design)."""
    harmonic = analysis.harmonic
    band, cal = harmonic.band, harmonic.calibration
    gyro = gyro_mV_per_deg_s(analysis)
    full_scale = gyro_full_scale_mV(analysis)
    linearity_fs = cal.linearity_pct * float(np.max(np.abs(cal.voltage_mV))) / full_scale
    rows: list[list] = [
        ["S_j to use: band mean ((deg/s)/(G/s))", band.mean],
        ["S_j to use: band mean (mV/(G/s))", band.mean * gyro],
        ["S_j smallest and largest in the band ((deg/s)/(G/s))",
         f"{fmt(band.minimum)} to {fmt(band.maximum)}"],
        ["S_j variation over the band, (max - min) / mean (%)", band.variation_pct],
        ["S_j as ±%: the largest deviation from the band mean (%)",
         f"±{band_deviation_pct(analysis):.2f}"],
        ["calibration slope through the origin (mV/(G/s))", cal.slope_through_origin_mV_per_G_s],
        ["calibration fit with intercept: slope (mV/(G/s))", cal.slope_mV_per_G_s],
        ["calibration fit with intercept: intercept (mV)", cal.intercept_mV],
        ["calibration R^2", cal.r_squared],
        ["linearity, % of the largest calibration output (±%)", f"±{cal.linearity_pct:.2f}"],
        [f"linearity, % of the gyroscope's full scale {fmt(full_scale)} mV (±%)",
         f"±{linearity_fs:.2f}"],
        ["max measurable jerk (G/s)", cal.max_jerk_G_s],
    ]  # fmt: skip
    paper = paper_results(analysis)
    if paper is None:
        return ["quantity", "FE"], rows
    values = paper.VALUES
    claims = [
        values.S_j_deg_s_per_G_s,
        values.S_j_mV_per_G_s,
        "",
        "",
        f"{paper.S_J_VARIATION_CLAIM} (claimed)",
        "",
        values.S_j_mV_per_G_s,
        "",
        values.calibration_r_squared,
        paper.LINEARITY_CLAIM,
        "",
        values.max_jerk_G_s,
    ]
    return ["quantity", "FE", "paper"], [[*r, c] for r, c in zip(rows, claims, strict=True)]


def check_rows(analysis: Analysis) -> Rows:
    """The design checks: one row each with its verdict and number."""
    rows = [
        [c.name, c.status, "" if c.value is None else c.value,
         "" if c.limit is None else c.limit, c.unit, c.sentence]
        for c in checks(analysis)
    ]  # fmt: skip
    return ["check", "verdict", "value", "limit", "unit", "what was compared"], rows


CHECKS_INTRO = (
    "Each check compares one number of this run with a limit: pass, warn, or skipped "
    "when the run did not compute what it needs. f1 is held against the design rule "
    "that it be 3 to 5 times the top of the band, the variation of S_j against the 12.5 % that "
    "rule allows, the gyroscope's angular velocity at the largest level against its "
    "range (in the band, and at resonance), the largest stress against the yield "
    "strength, and the measurable jerk against the largest jerk of the levels."
)


def sj_note(analysis: Analysis, paper: ModuleType) -> str:
    """Why the paper's S_j differs from this run's (the mass position in Eq. 23)."""
    forms = analysis.closed_forms
    return (
        f"The paper's S_j = {paper.VALUES.S_j_deg_s_per_G_s:g} (deg/s)/(G/s) is its Eq. 23 "
        "with the gyroscope mass at the tip "
        f"({forms.eq23_S_j_deg_s_per_G_s_mass_at_tip:.4f} for this strip and mass); with "
        "the mass where this case puts it, beam theory gives "
        f"{forms.eq23_S_j_deg_s_per_G_s_mass_at_position:.4f}."
    )


def reference_sentence(analysis: Analysis, paper: ModuleType) -> str:
    """Which paper the report compares with, and whether the case is that paper's design."""
    text = f"Compared with the paper {paper.CITATION}."
    differences = paper.design_differences(analysis.case)
    if differences:
        text += (
            " This case is not the paper's design: it differs in "
            + "; ".join(differences)
            + ". Its formulas are evaluated for this design; its results (FEA, Table 3, "
            "sensitivity) belong to its own design and are not compared."
        )
    return text


def transient_sentence(analysis: Analysis) -> str:
    """What the time-domain section shows: the record, its processing, the method."""
    tr = analysis.transient
    steps = ", ".join(tr.record.processing)
    return (
        f"The record {tr.record.source} ({steps}) along {tr.direction}, integrated by the "
        f"{tr.method} method; {tr.damping_note}. The jerk estimate is the measured "
        f"angular velocity divided by S_j = {fmt(tr.S_j_deg_s_per_G_s)} (deg/s)/(G/s); "
        "errors are RMS differences to the true jerk band-passed to sensor.band, in % of "
        "its RMS."
    )


def transient_rows(analysis: Analysis) -> Rows:
    """The time-domain metrics, one row each (summary.json ``transient``)."""
    from fem.transient.outputs import transient_summary  # only runs that have one

    s = transient_summary(analysis.transient)
    saturated = "no" if not s["saturated"] else f"yes, from {fmt(s['saturated_at_s'])} s"
    rows = [
        ["peak ground acceleration (G)", s["peak_ground_acceleration_g"]],
        ["peak true jerk (G/s)", s["peak_jerk_G_s"]],
        ["peak angular velocity, ideal gyroscope (deg/s)", s["peak_angular_velocity_deg_s"]],
        ["peak angular velocity, measured (deg/s)", s["peak_measured_angular_velocity_deg_s"]],
        ["peak jerk estimate from the gyroscope (G/s)", s["peak_jerk_estimate_G_s"]],
        ["gyroscope jerk: RMS error in the band (%)", s["jerk_rms_error_pct"]],
        ["gyroscope jerk: correlation, lag (s)",
         f"{fmt(s['jerk_correlation'])}, {fmt(s['jerk_lag_s'])}"],
        ["peak jerk from the differentiated accelerometer (G/s)",
         s["peak_accelerometer_jerk_G_s"]],
        ["accelerometer jerk: RMS error in the band (%)", s["accelerometer_jerk_rms_error_pct"]],
        ["accelerometer jerk: correlation, lag (s)",
         f"{fmt(s['accelerometer_jerk_correlation'])}, {fmt(s['accelerometer_jerk_lag_s'])}"],
        ["gyroscope saturated", saturated],
        ["minimum detectable jerk (G/s)", s["min_detectable_jerk_G_s"]],
        ["record above the noise floor", "yes" if s["above_noise_floor"] else "no"],
        ["integration step (s), steps", f"{fmt(s['integration_step_s'])}, {s['steps']}"],
    ]  # fmt: skip
    return ["quantity", "value"], rows


def markdown_report(analysis: Analysis) -> str:
    """report.md: model, modes, closed forms, statics, harmonic response, sensitivity."""
    case = analysis.case
    paper = reference_of(case)
    frequency_heading = "First frequency against closed forms" + (
        " and the paper" if paper is not None else ""
    )
    out = [f"# jerkfem report: {case.name}", ""]
    if paper is not None:
        out += [reference_sentence(analysis, paper), ""]
    out += ["## Design", "", _table(*design_rows(analysis)), ""]
    out += ["## Design checks", "", CHECKS_INTRO, "", _table(*check_rows(analysis)), ""]
    if analysis.harmonic is not None:
        out += ["## The sensitivity to use", "", *_paragraphs(sensitivity_statement(analysis))]
    out += [
        model_sentence(analysis),
        "",
        "## Modes",
        "",
        _table(*mode_rows(analysis)),
        "",
        f"## {frequency_heading}",
        "",
        _table(*frequency_rows(analysis)),
        "",
        "## Static 1 G",
        "",
        _table(*static_rows(analysis)),
        "",
    ]
    if getattr(analysis, "stresses", None) is not None:
        out += ["## Stresses", "", STRESS_NOTE, "", _table(*stress_rows(analysis)), ""]
    if analysis.harmonic is not None:
        layout = " (paper Table 3 layout)" if paper is not None else ""
        out += [
            "## Harmonic response",
            "",
            harmonic_sentence(analysis),
            "",
            f"Probe amplitudes{layout}:",
            "",
            _table(*probe_rows(analysis)),
            "",
            "## Sensitivity and calibration",
            "",
            _table(*sensitivity_rows(analysis)),
            "",
            VARIATION_DEFINITION,
            "",
            LINEARITY_DEFINITION,
            "",
        ]
        if paper_results(analysis) is not None:
            out += [sj_note(analysis, paper), ""]
    if analysis.transient is not None:
        out += [
            "## Time domain",
            "",
            transient_sentence(analysis),
            "",
            _table(*transient_rows(analysis)),
            "",
        ]
    return "\n".join(out) + "\n"


def _paragraphs(texts: list[str]) -> list[str]:
    out: list[str] = []
    for text in texts:
        out += [text, ""]
    return out


def terminal_summary(analysis: Analysis) -> str:
    """The lines ``jerkfem run`` prints when it is done: the design, the modes, the static
    1 G response and, with a harmonic section, the sensitivity to use and the
    calibration; then the design checks."""
    lines = [f"design {analysis.case.name}:"]
    lines += [f"  {line}" for line in design_lines(analysis)]
    modal = analysis.modal
    lines.append(f"{'mode':>4}  {'frequency (Hz)':>14}  {'eff. mass z':>11}  {'eff. mass y':>11}")
    for i, f in enumerate(modal.frequencies_hz):
        fz, fy = (cleaned(modal.effective_mass_fraction[i, k], MASS_FRACTION_RESOLUTION)
                  for k in (2, 1))  # fmt: skip
        lines.append(f"{i + 1:>4}  {f:>14.3f}  {fz:>11.4f}  {fy:>11.4f}")
    static = analysis.static
    lines.append(
        f"static 1 G: tip deflection {static.tip_deflection * 1e3:.5f} mm, gyroscope rotation "
        f"{static.gyro_rotation * RAD_TO_DEG:.5f} deg"
    )
    harmonic = analysis.harmonic
    if harmonic is not None:
        band, cal = harmonic.band, harmonic.calibration
        lines.append(
            f"S_j in {band.band_hz[0]:g}-{band.band_hz[1]:g} Hz: "
            f"{band.mean:.5f} (deg/s)/(G/s) = "
            f"{band.mean * gyro_mV_per_deg_s(analysis):.4f} mV/(G/s), variation "
            f"{band.variation_pct:.2f}% (±{band_deviation_pct(analysis):.2f}% about the mean); "
            f"calibration slope {cal.slope_mV_per_G_s:.4f} mV/(G/s), R^2 {cal.r_squared:.4f}, "
            f"max jerk {cal.max_jerk_G_s:.0f} G/s"
        )
        lines.append(
            f"jerk = gyroscope reading / S_j with S_j = {band.mean:.5f} (deg/s)/(G/s), the "
            "band mean (report.md says why and how the calibration slopes differ)"
        )
    lines.append("checks:")
    for c in checks(analysis):
        lines.append(f"  {c.status:<7} {c.name}: {c.sentence}")
    return "\n".join(lines)
