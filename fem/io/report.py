"""A short human-readable Markdown report of a run, with the closed-form and paper
comparisons next to the FE numbers.

The tables are built by the ``*_rows`` functions as (header, rows) so that the Markdown
report here and the HTML report (:mod:`fem.io.html_report`) show the same numbers."""

from __future__ import annotations

import numpy as np

from fem.sensor import G_ACCEL


def fmt(v) -> str:
    """A table cell as text: floats to 5 significant digits."""
    if isinstance(v, (float, np.floating)):
        return f"{v:.5g}"
    return str(v)


def _table(header: list[str], rows: list[list]) -> str:
    lines = ["| " + " | ".join(header) + " |", "|" + "---|" * len(header)]
    lines += ["| " + " | ".join(fmt(v) for v in r) + " |" for r in rows]
    return "\n".join(lines)


def _pct(a: float, b: float) -> str:
    return f"{(a / b - 1) * 100:+.2f}%"


Rows = tuple[list[str], list[list]]
"""A table as (header, rows); cells are numbers (formatted by the writer) or strings."""


def model_sentence(data: dict) -> str:
    """One sentence: element, cell counts, DOFs and masses."""
    m = data["model"]
    return (
        f"Model: {m['element']} ({m['cell_type']}), {m['n_elements']} elements, "
        f"{m['n_nodes']} nodes, {m['n_dofs']} free DOFs; total mass "
        f"{m['total_mass_kg'] * 1e3:.4f} g "
        f"({', '.join(f'{k} {v * 1e3:.4f} g' for k, v in m['part_masses_kg'].items())})."
    )


def mode_rows(an) -> Rows:
    """Mode table: frequency and effective mass fractions."""
    modal = an.modal
    return (
        ["mode", "frequency (Hz)", "eff. mass fraction x", "y", "z"],
        [[i + 1, f, *modal.effective_mass_fraction[i]] for i, f in enumerate(modal.frequencies_hz)],
    )


def frequency_rows(an) -> Rows:
    """The first frequency against the paper and the closed forms."""
    ref = an.references
    f1 = float(an.modal.frequencies_hz[0])
    rows = [
        ["FE (this run)", f1, ""],
        ["paper FEA (ANSYS, Table 1)", 138.95, _pct(f1, 138.95)],
        ["paper Eq. 26 as printed", ref["f1_hz_eq26_as_printed"],
         _pct(f1, ref["f1_hz_eq26_as_printed"])],
    ]  # fmt: skip
    if "f1_hz_eq26_as_tabulated" in ref:
        tab = ref["f1_hz_eq26_as_tabulated"]
        rows.append(["Eq. 26 with k1 at the mass (reproduces Table 1)", tab, _pct(f1, tab)])
    rows += [
        ["Euler–Bernoulli exact, mass where the case puts it", ref["f1_hz_euler_bernoulli"],
         _pct(f1, ref["f1_hz_euler_bernoulli"])],
        ["same with plate modulus E/(1-nu^2)", ref["f1_hz_euler_bernoulli_plate_modulus"],
         _pct(f1, ref["f1_hz_euler_bernoulli_plate_modulus"])],
        ["Euler–Bernoulli exact, mass at the tip", ref["f1_hz_euler_bernoulli_mass_at_tip"],
         _pct(f1, ref["f1_hz_euler_bernoulli_mass_at_tip"])],
        ["Rayleigh (static shape)", ref["f1_hz_rayleigh"], _pct(f1, ref["f1_hz_rayleigh"])],
    ]  # fmt: skip
    return ["source", "f1 (Hz)", "FE vs source"], rows


def static_rows(an, data: dict) -> Rows:
    """Static 1 G tip deflection and gyroscope rotation against beam theory and the paper."""
    ref = an.references
    s = data["static_1g"]
    return (
        ["quantity", "FE", "beam, mass at position", "paper Eq. 9/10 (mass at tip)"],
        [
            [
                "tip deflection (mm)",
                s["tip_deflection_mm"],
                ref["beam_tip_deflection_mm_per_G"],
                ref["eq10_tip_deflection_mm_per_G"],
            ],
            [
                "gyroscope rotation (deg)",
                s["gyro_rotation_deg"],
                ref["beam_rotation_at_mass_deg_per_G"],
                ref["eq9_tip_rotation_deg_per_G"],
            ],
        ],
    )


def harmonic_sentence(an) -> str:
    """Method, damping and frequency grid of the sweep."""
    h = an.harmonic
    return (
        f"{h.method} method, {h.damping_note}; {h.freq_hz.size} frequencies in "
        f"{h.freq_hz[0]:g}–{h.freq_hz[-1]:g} Hz."
    )


def probe_rows(an) -> Rows:
    """Probe amplitudes in the paper's Table 3 layout: a row per level, two columns a probe."""
    h = an.harmonic
    labels = list(dict.fromkeys(r["probe"] for r in h.probes))
    header = ["accel (G)"]
    for lab in labels:
        fr = next(r["frequency_hz"] for r in h.probes if r["probe"] == lab)
        header += [f"U_tip (mm) @ {fr:.5g} Hz", f"Omega (deg/s) @ {fr:.5g} Hz"]
    table_rows = []
    for i, a in enumerate(h.levels):
        row = [a / G_ACCEL]
        for lab in labels:
            r = [x for x in h.probes if x["probe"] == lab][i]
            row += [r["tip_deflection_mm"], r["angular_velocity_deg_s"]]
        table_rows.append(row)
    return header, table_rows


def sensitivity_rows(data: dict) -> Rows:
    """Band sensitivity and calibration fit against the paper."""
    sens, cal = data["sensitivity"], data["calibration"]
    return (
        ["quantity", "FE", "paper"],
        [
            ["S_j band mean ((deg/s)/(G/s))", sens["S_j_band_mean_deg_s_per_G_s"], 0.0516],
            ["S_j band mean (mV/(G/s))", sens["S_j_band_mean_mV_per_G_s"], 0.258],
            ["S_j variation over band (%)", sens["S_j_band_variation_pct"], "±2 (claimed)"],
            ["calibration slope (mV/(G/s))", cal["slope_mV_per_G_s"], 0.258],
            ["calibration R^2", cal["r_squared"], 0.99],
            ["linearity (% of full scale)", cal["linearity_pct"], "±1"],
            ["max measurable jerk (G/s)", cal["max_jerk_G_s"], 4844],
        ],
    )


def sj_note(an) -> str:
    """Why the paper's S_j differs from this run's (the mass position in Eq. 23)."""
    ref = an.references
    return (
        "The paper's S_j = 0.0516 (deg/s)/(G/s) is Eq. 23 with the 5 g mass at the tip "
        f"({ref['eq23_S_j_deg_s_per_G_s_mass_at_tip']:.4f}); with the mass where this case "
        f"puts it, beam theory gives {ref['eq23_S_j_deg_s_per_G_s_mass_at_position']:.4f}. "
        "See README, 'Comparison with the paper'."
    )


def markdown_report(an, data: dict) -> str:
    case = an.case
    out = [f"# jerkfem report: {case.name}", ""]
    out += [
        model_sentence(data),
        "",
        "## Modes",
        "",
        _table(*mode_rows(an)),
        "",
        "## First frequency against closed forms and the paper",
        "",
    ]
    out += [_table(*frequency_rows(an)), ""]
    out += [
        "## Static 1 G",
        "",
        _table(*static_rows(an, data)),
        "",
    ]
    h = an.harmonic
    if h is not None:
        out += [
            "## Harmonic response",
            "",
            harmonic_sentence(an),
            "",
            "Probe amplitudes (paper Table 3 layout):",
            "",
        ]
        out += [_table(*probe_rows(an)), ""]
        out += [
            "## Sensitivity and calibration",
            "",
            _table(*sensitivity_rows(data)),
            "",
            sj_note(an),
            "",
        ]
    return "\n".join(out) + "\n"
