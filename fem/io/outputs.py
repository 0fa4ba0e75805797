"""Everything a run writes into its results directory, from an ``Analysis``.

Files (see README "Outputs"): summary.json, modes.csv, modes.vtu, static.vtu,
stress_along_strip.csv, report.md, report.html, mode_1.png ... (renderings of the first
modes) and, with a harmonic section, frf.csv,
probes.csv, calibration.csv, harmonic.vtu and PNG figures; with a transient section,
transient.csv and transient.png (:mod:`fem.transient.outputs`).
"""

from __future__ import annotations

import contextlib
import shutil
import time
from collections.abc import Mapping
from pathlib import Path

import numpy as np

from fem import __version__
from fem.constants import RAD_TO_DEG
from fem.design_checks import checks
from fem.io.design import design_summary
from fem.io.figures import FigureDrawing, draws_figures
from fem.io.files import write_csv, write_json, write_vtu
from fem.io.html_report import html_report
from fem.io.renders import ModeRenderings, mode_field_data, mode_fields
from fem.io.report import markdown_report
from fem.io.staging import write_text
from fem.pipeline import Analysis
from fem.references import reference_of
from fem.sensor import G_ACCEL

#: where the renderer puts the thumbnails for report.html (removed once it is written)
THUMBNAILS = ".jerkfem-thumbnails"


def summary(analysis: Analysis, case_sha256: str) -> dict:
    """The machine-readable results (keys are a contract; see README)."""
    m, modal, case = analysis.model, analysis.modal, analysis.case
    out: dict = {
        "jerkfem_version": __version__,
        "case": {"name": case.name, "source": str(case.source), "sha256": case_sha256},
        "model": {
            "n_nodes": m.mesh.n_nodes,
            "n_elements": m.mesh.n_cells,
            "n_dofs": m.n_dofs,
            "element": m.element,
            "cell_type": m.mesh.cell_type,
            "total_mass_kg": m.total_mass,
            "part_masses_kg": m.part_masses,
        },
        "modal": {
            "frequencies_hz": modal.frequencies_hz,
            "effective_mass_fraction_x": modal.effective_mass_fraction[:, 0],
            "effective_mass_fraction_y": modal.effective_mass_fraction[:, 1],
            "effective_mass_fraction_z": modal.effective_mass_fraction[:, 2],
            "effective_mass_kg_z": modal.effective_mass[:, 2],
            "participation_factor_z": modal.participation[:, 2],
            "shift_rad2_s2": modal.shift,
            "max_relative_residual": float(modal.residuals.max()),
        },
        "static_1g": {
            "tip_deflection_mm": analysis.static.tip_deflection * 1e3,
            "gyro_rotation_rad": analysis.static.gyro_rotation,
            "gyro_rotation_deg": analysis.static.gyro_rotation * RAD_TO_DEG,
        },
        "references": analysis.closed_forms.as_summary(),
        "warnings": list(analysis.warnings),
        "design": design_summary(analysis),
        "checks": [c.as_dict() for c in checks(analysis)],
    }
    static = analysis.static
    load_g = static.accel / G_ACCEL
    # the static load case at static.acceleration; the 1 G numbers above and below are
    # its response scaled (the model is linear)
    out["static_load"] = {
        "acceleration_g": load_g,
        "tip_deflection_mm": static.tip_deflection * load_g * 1e3,
        "gyro_rotation_deg": static.gyro_rotation * load_g * RAD_TO_DEG,
    }
    stresses = analysis.stresses
    if stresses is not None:
        at_load = stresses.static
        location_mm = [v * 1e3 for v in at_load.location_m]
        out["static_1g"].update(
            {
                "max_von_mises_mpa": at_load.max_von_mises_pa / load_g * 1e-6,
                "max_von_mises_location_mm": location_mm,
                "max_bending_stress_mpa": at_load.max_bending_stress_pa / load_g * 1e-6,
            }
        )
        out["static_load"].update(
            {
                "max_von_mises_mpa": at_load.max_von_mises_pa * 1e-6,
                "max_von_mises_location_mm": location_mm,
                "max_bending_stress_mpa": at_load.max_bending_stress_pa * 1e-6,
            }
        )
    paper = reference_of(case)
    if paper is not None:  # only a case that asks for the paper's numbers gets them
        out["paper"] = paper.VALUES.as_dict()
    if m.point_mass is not None:
        out["model"]["point_mass"] = {
            "mass_kg": m.point_mass.mass,
            "coupling": m.point_mass.coupling,
            "coupled_nodes": int(m.point_mass.coupled_nodes.size),
        }
    h = analysis.harmonic
    if h is not None:
        out["harmonic"] = {
            "method": h.method,
            "damping": h.damping_note,
            "n_frequencies": int(h.freq_hz.size),
            "range_hz": [float(h.freq_hz[0]), float(h.freq_hz[-1])],
            "accelerations_g": h.levels / G_ACCEL,
            "probes": [
                {
                    k: r[k]
                    for k in (
                        "frequency_hz",
                        "acceleration_g",
                        "tip_deflection_mm",
                        "angular_velocity_deg_s",
                        "S_a_deg_s_per_G",
                        "S_j_deg_s_per_G_s",
                        "S_j_mV_per_G_s",
                    )
                }  # fmt: skip
                for r in h.probes
            ],
        }
        if stresses is not None:
            for row, level in zip(out["harmonic"]["probes"], _probe_level_stresses(h, stresses),
                                  strict=True):  # fmt: skip
                row["max_von_mises_mpa"] = level.max_von_mises_pa * 1e-6
        gyro_mV = h.sensitivity.S_j_mV_per_G_s[0] / max(h.sensitivity.S_j_deg_s_per_G_s[0], 1e-300)
        b = h.band
        out["sensitivity"] = {
            "band_hz": list(b.band_hz),
            "S_j_band_mean_deg_s_per_G_s": b.mean,
            "S_j_band_mean_mV_per_G_s": b.mean * gyro_mV,
            "S_j_band_min_deg_s_per_G_s": b.minimum,
            "S_j_band_max_deg_s_per_G_s": b.maximum,
            "S_j_band_variation_pct": b.variation_pct,
            "S_j_static_deg_s_per_G_s": analysis.static.gyro_rotation * RAD_TO_DEG,
        }
        c = h.calibration
        out["calibration"] = {
            "slope_mV_per_G_s": c.slope_mV_per_G_s,
            "intercept_mV": c.intercept_mV,
            "slope_through_origin_mV_per_G_s": c.slope_through_origin_mV_per_G_s,
            "r_squared": c.r_squared,
            "linearity_pct": c.linearity_pct,
            "max_jerk_G_s": c.max_jerk_G_s,
            "max_jerk_m_s3": c.max_jerk_G_s * G_ACCEL,
            "max_jerk_at_frequency_hz": c.max_jerk_frequency_hz,
            "n_points": c.n_points,
        }
    if analysis.transient is not None:
        from fem.transient.outputs import transient_summary

        out["transient"] = transient_summary(analysis.transient)
    return out


def _probe_level_stresses(h, stresses) -> list:
    """The StressSummary of each row of ``h.probes`` (one row per probe and level)."""
    by_label = {p.probe: p.per_level for p in stresses.probes}
    seen: dict[str, int] = {}
    out = []
    for row in h.probes:
        i = seen.get(row["probe"], 0)
        seen[row["probe"]] = i + 1
        out.append(by_label[row["probe"]][i])
    return out


def _write_stresses(analysis: Analysis, d: Path) -> None:
    """stress_along_strip.csv and, with VTU output, static.vtu (see README "Outputs")."""
    s = analysis.stresses
    along = s.along_strip
    write_csv(
        d / "stress_along_strip.csv",
        {
            "x_mm": along.x_m * 1e3,
            "sigma_xx_mpa": along.sigma_xx_pa * 1e-6,
            "von_mises_mpa": along.von_mises_pa * 1e-6,
        },
    )
    if analysis.case.output.vtu:
        fields = {
            "displacement": analysis.model.node_displacements(analysis.static.q),
            "stress": s.static_tensor_pa.reshape(-1, 9),
            "von_mises": s.static_von_mises_pa,
        }
        write_vtu(d / "static.vtu", analysis.model.mesh, fields)


def write_outputs(
    analysis: Analysis,
    directory: Path,
    case_sha256: str,
    echo=None,
    renderings: ModeRenderings | None = None,
    timings: Mapping[str, float] | None = None,
    figures: FigureDrawing | None = None,
) -> dict:
    """Write every result file into ``directory`` (an empty staging directory: files are
    written directly, the swap of the whole directory makes the run atomic).

    ``renderings`` are the run's mode renderings and ``figures`` its figure worker,
    started early (see :mod:`fem.io.renders`, :mod:`fem.io.figures`); without them, a
    case that asks for renderings gets them started here (and closed), and its figures
    are drawn by this process after the tables. The workers render and draw while the
    tables are written; report.html, which holds their pictures, comes last.
    ``timings`` are stages before the analysis (``load case``, ...), written into
    ``timings.json`` first, then the analysis' and the output stages (this process's),
    then the workers' own, which overlap them (``renderer_s``, ``figures_s``).
    """
    echo = echo or (lambda s: None)
    d = Path(directory)
    stages = _Clock()
    data = summary(analysis, case_sha256)
    modal = analysis.modal
    k = modal.frequencies_hz.size
    scratch = d / THUMBNAILS
    with contextlib.ExitStack() as stack:
        if renderings is None:
            renderings = ModeRenderings.start(analysis.case, echo)
            if renderings is not None:
                stack.enter_context(renderings)
        if figures is None and draws_figures(analysis.case):
            figures = FigureDrawing(echo, worker=False)  # drawn here, after the tables
        if figures is not None and analysis.harmonic is not None:
            figures.submit(analysis, d)  # the longest job of the output stage: first
        fields = mode_fields(analysis.model, modal)
        if renderings is not None:
            scratch.mkdir()
            stack.callback(shutil.rmtree, scratch, ignore_errors=True)
            renderings.submit(analysis.model, modal, d, scratch)
        cols = {"mode": np.arange(1, k + 1), "frequency_hz": modal.frequencies_hz}
        for i, ax in enumerate("xyz"):
            cols[f"participation_{ax}_sqrt_kg"] = modal.participation[:, i]
        for i, ax in enumerate("xyz"):
            cols[f"effective_mass_{ax}_kg"] = modal.effective_mass[:, i]
        for i, ax in enumerate("xyz"):
            cols[f"effective_mass_fraction_{ax}"] = modal.effective_mass_fraction[:, i]
        write_csv(d / "modes.csv", cols)
        if analysis.case.output.vtu:
            write_vtu(
                d / "modes.vtu", analysis.model.mesh, fields,
                mode_field_data(analysis.model, modal, analysis.case),
            )  # fmt: skip
        stages.lap("write modes")
        if analysis.stresses is not None:
            _write_stresses(analysis, d)
            stages.lap("write stresses")
        if analysis.harmonic is not None:
            _write_harmonic(analysis, d, stages)
        if analysis.transient is not None:
            from fem.transient.outputs import write_transient

            write_transient(
                analysis.transient, d, analysis.case.output.plots, analysis.case.sensor.band_hz
            )
            stages.lap("write transient")
        write_text(d / "report.md", markdown_report(analysis))
        stages.lap("write report.md")
        if figures is not None:  # first: drawn here (without a worker) while it renders
            figures.collect()
            stages.add(figures.stages)  # the wait for the worker, or the drawing here
        if renderings is not None:
            renderings.collect()
            stages.lap("render wait")
        thumbnails = renderings.thumbnails if renderings is not None else {}
        write_text(d / "report.html", html_report(analysis, d, thumbnails, case_sha256))
        stages.lap("write report.html")
    times = {**(timings or {}), **analysis.timings, **stages.times}
    record = {"stages_s": times}
    if renderings is not None and renderings.pool.times:
        record["renderer_s"] = renderings.pool.times  # the worker's own, overlapping
    if figures is not None and figures.times:
        record["figures_s"] = figures.times  # likewise
    write_json(d / "timings.json", record)  # kept out of the summary:
    write_json(d / "summary.json", data)  # two runs of one case give identical summaries
    echo(f"  wrote {len(list(d.iterdir()))} files")
    return data


class _Clock:
    """Wall time of consecutive output stages (``lap(name)`` ends one)."""

    def __init__(self) -> None:
        self.times: dict[str, float] = {}
        self._t = time.perf_counter()

    def lap(self, name: str) -> None:
        now = time.perf_counter()
        self.times[name] = self.times.get(name, 0.0) + now - self._t
        self._t = now

    def add(self, times: Mapping[str, float]) -> None:
        """Stages timed elsewhere, which end now."""
        for name, seconds in times.items():
            self.times[name] = self.times.get(name, 0.0) + seconds
        self._t = time.perf_counter()


def _write_harmonic(analysis: Analysis, d: Path, stages: _Clock) -> None:
    h = analysis.harmonic
    s = h.sensitivity
    f = h.freq_hz
    w = 2 * np.pi * f
    cols = {
        "frequency_hz": f,
        "tip_deflection_mm_per_G": np.abs(h.tip_per_accel) * G_ACCEL * 1e3,
        "tip_deflection_phase_deg": np.angle(h.tip_per_accel, deg=True),
        "gyro_rotation_deg_per_G": np.abs(h.theta_per_accel) * G_ACCEL * RAD_TO_DEG,
        "gyro_rotation_phase_deg": np.angle(h.theta_per_accel, deg=True),
        "angular_velocity_deg_s_per_G": w * np.abs(h.theta_per_accel) * G_ACCEL * RAD_TO_DEG,
        "S_a_deg_s_per_G": s.S_a_deg_s_per_G,
        "S_a_phase_deg": s.S_a_phase_deg,
        "S_j_deg_s_per_G_s": s.S_j_deg_s_per_G_s,
        "S_j_phase_deg": s.S_j_phase_deg,
        "S_a_mV_per_G": s.S_a_mV_per_G,
        "S_j_mV_per_G_s": s.S_j_mV_per_G_s,
    }
    for a in h.levels:
        g = f"{a / G_ACCEL:g}G"
        cols[f"tip_deflection_mm_at_{g}"] = np.abs(h.tip_per_accel) * a * 1e3
        cols[f"angular_velocity_deg_s_at_{g}"] = w * np.abs(h.theta_per_accel) * a * RAD_TO_DEG
    write_csv(d / "frf.csv", cols)
    # probes.csv in the paper's Table 3 layout: one row per level, two columns per probe
    probe_cols: dict = {"acceleration_g": h.levels / G_ACCEL}
    for label in dict.fromkeys(r["probe"] for r in h.probes):
        rows = [r for r in h.probes if r["probe"] == label]
        tag = f"{rows[0]['frequency_hz']:.6g}Hz"
        probe_cols[f"U_tip_mm_at_{tag}"] = [r["tip_deflection_mm"] for r in rows]
        probe_cols[f"Omega_tip_deg_s_at_{tag}"] = [r["angular_velocity_deg_s"] for r in rows]
    write_csv(d / "probes.csv", probe_cols)
    c = h.calibration
    write_csv(
        d / "calibration.csv",
        {
            "frequency_hz": c.freq_hz,
            "acceleration_g": c.accel_g,
            "jerk_G_s": c.jerk_G_s,
            "jerk_m_s3": c.jerk_m_s3,
            "angular_velocity_deg_s": c.omega_deg_s,
            "voltage_mV": c.voltage_mV,
            "fit_voltage_mV": c.slope_mV_per_G_s * c.jerk_G_s + c.intercept_mV,
        },
    )
    if analysis.case.output.vtu:
        fields = {}
        for fp, u in h.probe_fields.items():
            tag = f"u_per_G_{fp:.6g}Hz"
            fields[f"{tag}_real"] = u.real
            fields[f"{tag}_imag"] = u.imag
            fields[f"{tag}_amplitude"] = np.abs(u)
            fields[f"{tag}_phase_deg"] = np.angle(u, deg=True)
        model = analysis.model
        if model.dofs_per_node == 6:  # a beam model: the nodes' rotations per G too
            n = model.mesh.n_nodes
            for fp, q in h.probe_states.items():
                theta = model.reduction.expand(q)[: 6 * n].reshape(n, 6)[:, 3:6]
                fields[f"rot_per_G_{fp:.6g}Hz_real"] = theta.real
                fields[f"rot_per_G_{fp:.6g}Hz_imag"] = theta.imag
        if analysis.stresses is not None:  # the largest over the phase cycle, Pa per G
            for fp, vm in analysis.stresses.probe_von_mises_pa_per_g.items():
                fields[f"von_mises_pa_per_G_{fp:.6g}Hz"] = vm
        field_data = mode_field_data(model, analysis.modal, analysis.case)
        field_data.pop("gyroscope_displacements", None)  # per mode; probes have none
        field_data["probe_frequencies_hz"] = list(h.probe_fields)
        write_vtu(d / "harmonic.vtu", model.mesh, fields, field_data)
    stages.lap("write harmonic tables")
