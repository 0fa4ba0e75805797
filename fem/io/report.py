"""A short human-readable Markdown report of a run, with the closed-form and paper
comparisons next to the FE numbers."""

from __future__ import annotations

import numpy as np

from fem.sensor import G_ACCEL


def _table(header: list[str], rows: list[list]) -> str:
    def fmt(v):
        if isinstance(v, (float, np.floating)):
            return f"{v:.5g}"
        return str(v)

    lines = ["| " + " | ".join(header) + " |", "|" + "---|" * len(header)]
    lines += ["| " + " | ".join(fmt(v) for v in r) + " |" for r in rows]
    return "\n".join(lines)


def _pct(a: float, b: float) -> str:
    return f"{(a / b - 1) * 100:+.2f}%"


def markdown_report(an, data: dict) -> str:
    case, m, modal, ref = an.case, data["model"], an.modal, an.references
    f1 = float(modal.frequencies_hz[0])
    out = [f"# jerkfem report: {case.name}", ""]
    out += [
        f"Model: {m['element']} ({m['cell_type']}), {m['n_elements']} elements, "
        f"{m['n_nodes']} nodes, {m['n_dofs']} free DOFs; total mass "
        f"{m['total_mass_kg'] * 1e3:.4f} g "
        f"({', '.join(f'{k} {v * 1e3:.4f} g' for k, v in m['part_masses_kg'].items())}).",
        "",
        "## Modes",
        "",
        _table(
            ["mode", "frequency (Hz)", "eff. mass fraction x", "y", "z"],
            [
                [i + 1, f, *modal.effective_mass_fraction[i]]
                for i, f in enumerate(modal.frequencies_hz)
            ],
        ),
        "",
        "## First frequency against closed forms and the paper",
        "",
    ]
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
    out += [_table(["source", "f1 (Hz)", "FE vs source"], rows), ""]
    s = data["static_1g"]
    out += [
        "## Static 1 G",
        "",
        _table(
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
        ),  # fmt: skip
        "",
    ]
    h = an.harmonic
    if h is not None:
        sens, cal = data["sensitivity"], data["calibration"]
        out += [
            "## Harmonic response",
            "",
            f"{h.method} method, {h.damping_note}; {h.freq_hz.size} frequencies in "
            f"{h.freq_hz[0]:g}–{h.freq_hz[-1]:g} Hz.",
            "",
            "Probe amplitudes (paper Table 3 layout):",
            "",
        ]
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
        out += [_table(header, table_rows), ""]
        out += [
            "## Sensitivity and calibration",
            "",
            _table(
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
            ),
            "",
            "The paper's S_j = 0.0516 (deg/s)/(G/s) is Eq. 23 with the 5 g mass at the tip "
            f"({ref['eq23_S_j_deg_s_per_G_s_mass_at_tip']:.4f}); with the mass where this case "
            f"puts it, beam theory gives {ref['eq23_S_j_deg_s_per_G_s_mass_at_position']:.4f}. "
            "See README, 'Comparison with the paper'.",
            "",
        ]
    return "\n".join(out) + "\n"
