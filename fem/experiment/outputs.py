"""The files of ``jerkfem calibrate``: ``sensitivity_experimental.csv``, ``summary.json``
(its ``experimental`` keys are a contract), figures in the manner of the paper's Figs.
15-18 and ``report.md``; and :func:`read_experimental`, which gives another command
(``jerkfem fit``) the experimental results of a calibrate directory."""

from __future__ import annotations

import json
import math
from pathlib import Path

import numpy as np

from fem.errors import JerkfemError
from fem.experiment.calibrate import AMPLITUDE_METHOD, Experiment, Prediction, periodic_hann
from fem.experiment.recordings import Recording

#: summary.json ``experimental`` keys (the contract; more keys may follow them)
EXPERIMENTAL_KEYS = (
    "S_j_band_mean_deg_s_per_G_s",
    "calibration_slope_mV_per_G_s",
    "r_squared",
    "natural_frequency_hz",
)
#: the run summary key each experimental key is compared with (``jerkfem fit`` targets)
MODEL_KEY_OF = {
    "natural_frequency_hz": "modal.frequencies_hz[0]",
    "S_j_band_mean_deg_s_per_G_s": "sensitivity.S_j_band_mean_deg_s_per_G_s",
    "calibration_slope_mV_per_G_s": "calibration.slope_mV_per_G_s",
}


def experiment_columns(exp: Experiment, model: Prediction | None = None) -> dict[str, list]:
    """sensitivity_experimental.csv: one row per recording, means and spreads (standard
    deviations) over the windows; with a model, its values and the deviations beside."""
    rows = exp.results
    cols: dict[str, list] = {
        "file": [r.file for r in rows],
        "frequency_hz": [r.frequency_hz for r in rows],
        "level": [r.level_g for r in rows],
        "calibration": [int(r.calibration) for r in rows],
    }
    for name, values in (
        ("accel_amplitude_g", lambda r: r.accel_g),
        ("omega_amplitude_deg_s", lambda r: r.omega_deg_s),
        ("S_a_deg_s_per_G", lambda r: r.S_a),
        ("S_j_deg_s_per_G_s", lambda r: r.S_j),
        ("jerk_G_s", lambda r: r.jerk_G_s),
    ):
        cols[name] = [float(values(r).mean()) for r in rows]
        cols[f"{name}_spread"] = [float(values(r).std(ddof=1)) for r in rows]
    cols["gyro_mV"] = [float(r.omega_deg_s.mean()) * exp.gyro_mV_per_deg_s for r in rows]
    cols["found_frequency_hz"] = [float(r.found_hz.mean()) for r in rows]
    cols["gyro_other_line_hz"] = [r.other_line_hz for r in rows]
    cols["gyro_other_line_deg_s"] = [r.other_line_deg_s for r in rows]
    if model is not None:
        cols["model_S_a_deg_s_per_G"] = list(model.S_a)
        cols["model_S_j_deg_s_per_G_s"] = list(model.S_j)
        cols["S_j_deviation_pct"] = [
            (m / p - 1) * 100 for m, p in zip(cols["S_j_deg_s_per_G_s"], model.S_j, strict=True)
        ]
    return cols


def experiment_summary(exp: Experiment, model: Prediction | None = None) -> dict:
    """summary.json's sections: ``experimental``, and with a model ``model`` and
    ``comparison``."""
    c, n = exp.curve, exp.natural
    out = {
        "experimental": {
            "S_j_band_mean_deg_s_per_G_s": exp.S_j_band_mean,
            "calibration_slope_mV_per_G_s": c.slope_mV_per_G_s,
            "r_squared": c.r_squared,
            "natural_frequency_hz": n.frequency_hz,
            "S_j_band_mean_uncertainty_deg_s_per_G_s": exp.S_j_band_mean_uncertainty,
            "S_j_band_mean_coverage_factor": exp.coverage_factor,
            "S_j_band_mean_mV_per_G_s": exp.S_j_band_mean * exp.gyro_mV_per_deg_s,
            "calibration_intercept_mV": c.intercept_mV,
            "calibration_r": c.r,
            "calibration_slope_through_origin_mV_per_G_s": c.slope_through_origin_mV_per_G_s,
            "linearity_pct": c.linearity_pct,
            "calibration_points": c.n_points,
            "natural_frequency_uncertainty_hz": n.uncertainty_hz,
            "damping_ratio": n.damping_ratio,
            "damping_ratio_uncertainty": n.damping_uncertainty,
            "natural_frequency_method": n.method,
            "peak_response_frequency_hz": exp.peak_frequency_hz,
            **_other_line(exp),
            "gyro_mV_per_deg_s": exp.gyro_mV_per_deg_s,
            "gyro_mV_per_deg_s_from": exp.gyro_mV_source,
            "recordings": len(exp.results),
            "window_s": exp.window_s,
            "windows": "start, middle, end",
            "amplitude_method": AMPLITUDE_METHOD,
        }
    }
    if model is not None:
        out["model"] = {
            "case": model.case_name,
            "S_j_band_mean_deg_s_per_G_s": model.S_j_band_mean,
            "calibration_slope_mV_per_G_s": model.curve.slope_mV_per_G_s,
            "r_squared": model.curve.r_squared,
            "natural_frequency_hz": model.natural_frequency_hz,
            "S_j_band_mean_at": "the calibration set's recordings (same frequencies)",
        }
        out["comparison"] = {
            f"{key}_deviation_pct": (out["experimental"][key] / out["model"][key] - 1) * 100
            for key in EXPERIMENTAL_KEYS
        }
    return out


def _other_line(exp: Experiment) -> dict:
    """The recording whose gyroscope shows the strongest line away from its excitation,
    relative to its fundamental (an alias of the resonance, a harmonic, a spurious line)."""
    worst = max(exp.results, key=lambda r: r.other_line_deg_s / r.omega_deg_s.mean())
    return {
        "strongest_other_line_hz": worst.other_line_hz,
        "strongest_other_line_ratio": worst.other_line_deg_s / float(worst.omega_deg_s.mean()),
        "strongest_other_line_file": worst.file,
    }


def read_experimental(path: str | Path) -> dict[str, float]:
    """The numeric ``experimental`` keys of a ``jerkfem calibrate`` results directory (or
    its summary.json) as ``{"experimental.KEY": value}``; a :class:`JerkfemError` (exit 2)
    naming the file when there is none."""
    path = Path(path)
    file = path / "summary.json" if path.is_dir() else path
    try:
        data = json.loads(file.read_text(encoding="utf-8"))
        section = data["experimental"]
    except (OSError, ValueError, KeyError, TypeError):
        raise JerkfemError(
            f"{file}: not the summary.json of a jerkfem calibrate run (no 'experimental' "
            "section); give the directory jerkfem calibrate wrote"
        ) from None
    return {
        f"experimental.{k}": float(v)
        for k, v in section.items()
        if isinstance(v, (int, float)) and not isinstance(v, bool)
    }


# --------------------------------------------------------------------------- figures


def _pyplot():
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    return plt


def _by_level(exp: Experiment):
    levels = sorted({r.level_g for r in exp.results})
    for level in levels:
        rows = [r for r in exp.results if r.level_g == level]
        yield level, rows


def plot_amplitudes(path: Path, exp: Experiment, model: Prediction | None = None) -> None:
    """Fig. 16: the FFT peaks of the accelerometer and the gyroscope per level; with a
    model, the gyroscope amplitude it predicts for the measured base acceleration."""
    plt = _pyplot()
    fig, axes = plt.subplots(1, 2, figsize=(10, 4), constrained_layout=True)
    index = {id(r): i for i, r in enumerate(exp.results)}
    for level, rows in _by_level(exp):
        f = [r.frequency_hz for r in rows]
        axes[0].plot(f, [r.accel_g.mean() for r in rows], "o-", ms=3, label=f"{level:.3g} G")
        axes[1].plot(f, [r.omega_deg_s.mean() for r in rows], "o-", ms=3, label=f"{level:.3g} G")
        if model is not None:
            predicted = [model.S_a[index[id(r)]] * r.accel_g.mean() for r in rows]
            label = (
                f"model ({model.case_name})"
                if level == rows[0].level_g
                and not any(line.get_label().startswith("model") for line in axes[1].lines)
                else None
            )
            axes[1].plot(f, predicted, "k-", lw=0.8, label=label)
    axes[0].set_ylabel("accelerometer amplitude (G)")
    axes[1].set_ylabel("gyroscope amplitude (deg/s)")
    for ax in axes:
        ax.set_xlabel("frequency (Hz)")
        ax.grid(alpha=0.3)
    axes[1].legend(fontsize=8, title="nominal level")
    fig.savefig(path, dpi=110)
    plt.close(fig)


def plot_sensitivities(path: Path, exp: Experiment, model: Prediction | None) -> None:
    """Fig. 17: S_a and S_j against frequency (window spreads as error bars), the model's
    overlaid."""
    plt = _pyplot()
    fig, axes = plt.subplots(1, 2, figsize=(10, 4), constrained_layout=True)
    for level, rows in _by_level(exp):
        f = [r.frequency_hz for r in rows]
        for ax, attr in ((axes[0], "S_a"), (axes[1], "S_j")):
            v = [getattr(r, attr) for r in rows]
            ax.errorbar(
                f,
                [x.mean() for x in v],
                yerr=[x.std(ddof=1) for x in v],
                fmt="o",
                ms=3,
                capsize=2,
                label=f"{level:.3g} G",
            )
    if model is not None:
        f = np.array([r.frequency_hz for r in exp.results])
        order = np.argsort(f)
        axes[0].plot(f[order], model.S_a[order], "k-", lw=1, label=f"model ({model.case_name})")
        axes[1].plot(f[order], model.S_j[order], "k-", lw=1, label=f"model ({model.case_name})")
    axes[0].set_ylabel("S_a ((deg/s)/G)")
    axes[1].set_ylabel("S_j ((deg/s)/(G/s))")
    for ax in axes:
        ax.set_xlabel("frequency (Hz)")
        ax.grid(alpha=0.3)
    axes[1].legend(fontsize=8)
    fig.savefig(path, dpi=110)
    plt.close(fig)


def plot_calibration(path: Path, exp: Experiment, model: Prediction | None) -> None:
    """Fig. 18: gyroscope output (mV) against input jerk (G/s) over the calibration set."""
    plt = _pyplot()
    cal = exp.calibration_set
    x = np.array([r.jerk_G_s.mean() for r in cal])
    y = np.array([r.omega_deg_s.mean() for r in cal]) * exp.gyro_mV_per_deg_s
    c = exp.curve
    fig, ax = plt.subplots(figsize=(6, 4.5), constrained_layout=True)
    ax.plot(x, y, "o", ms=4, label="recordings")
    line = np.array([0.0, x.max()])
    ax.plot(
        line,
        c.slope_mV_per_G_s * line + c.intercept_mV,
        "C1-",
        label=f"fit: {c.slope_mV_per_G_s:.4g} mV/(G/s), R^2 = {c.r_squared:.4f}",
    )
    if model is not None:
        m = model.curve
        ax.plot(
            line,
            m.slope_mV_per_G_s * line + m.intercept_mV,
            "k--",
            lw=1,
            label=f"model: {m.slope_mV_per_G_s:.4g} mV/(G/s)",
        )
    ax.set_xlabel("input jerk (G/s)")
    ax.set_ylabel("gyroscope output (mV)")
    ax.grid(alpha=0.3)
    ax.legend(fontsize=8)
    fig.savefig(path, dpi=110)
    plt.close(fig)


def plot_spectrum(path: Path, rec: Recording, window_s: float) -> None:
    """Fig. 15: one recording's signals (first window) and their amplitude spectra."""
    plt = _pyplot()
    n = min(rec.time_s.size, int(round(window_s * rec.sampling_hz)))
    fig, axes = plt.subplots(2, 2, figsize=(10, 6), constrained_layout=True)
    for row, (values, unit) in enumerate(((rec.accel_g, "G"), (rec.gyro_deg_s, "deg/s"))):
        x = values[:n]
        axes[row, 0].plot(rec.time_s[:n], x, lw=0.5)
        axes[row, 0].set_ylabel(f"{'accelerometer' if row == 0 else 'gyroscope'} ({unit})")
        w = periodic_hann(n)
        amp = 2 * np.abs(np.fft.rfft((x - x.mean()) * w)) / w.sum()
        axes[row, 1].semilogy(np.fft.rfftfreq(n, 1 / rec.sampling_hz), amp, lw=0.6)
        axes[row, 1].set_ylabel(f"amplitude ({unit})")
    axes[1, 0].set_xlabel("time (s)")
    axes[1, 1].set_xlabel("frequency (Hz)")
    fig.suptitle(f"{rec.file}: {rec.frequency_hz:g} Hz, {rec.level_g:.3g} G", fontsize=9)
    fig.savefig(path, dpi=110)
    plt.close(fig)


# --------------------------------------------------------------------------- report


def report_text(exp: Experiment, model: Prediction | None, source: str) -> str:
    s = experiment_summary(exp, model)
    e = s["experimental"]
    lines = [
        "# Calibration from recordings",
        "",
        f"Recordings: `{source}` ({e['recordings']}; windows {e['windows']} of "
        f"{e['window_s']:g} s). Amplitudes: {AMPLITUDE_METHOD}.",
        f"Gyroscope sensitivity {e['gyro_mV_per_deg_s']:g} mV/(deg/s), from "
        f"{e['gyro_mV_per_deg_s_from']}.",
        "",
        "| quantity | measured | " + ("model | deviation |" if model else ""),
        "|---|---|" + ("---|---|" if model else ""),
    ]
    rows = (
        ("S_j band mean ((deg/s)/(G/s))", "S_j_band_mean_deg_s_per_G_s", ".5g"),
        ("calibration slope (mV/(G/s))", "calibration_slope_mV_per_G_s", ".5g"),
        ("R^2", "r_squared", ".5f"),
        ("natural frequency (Hz)", "natural_frequency_hz", ".5g"),
    )
    for label, key, fmt in rows:
        cell = f"| {label} | {e[key]:{fmt}} |"
        if key == "S_j_band_mean_deg_s_per_G_s":
            cell = (
                f"| {label} | {e[key]:{fmt}} +- "
                f"{e['S_j_band_mean_uncertainty_deg_s_per_G_s']:.2g} (95 %, k = "
                f"{e['S_j_band_mean_coverage_factor']:.3g}) |"
            )
        if key == "natural_frequency_hz":
            cell = f"| {label} | {e[key]:{fmt}} +- {e['natural_frequency_uncertainty_hz']:.2g} |"
        if model:
            cell += f" {s['model'][key]:{fmt}} | {s['comparison'][key + '_deviation_pct']:+.3g} % |"
        lines.append(cell)
    lines += [
        "",
        f"Calibration curve: V = {e['calibration_slope_mV_per_G_s']:.5g} j "
        f"{e['calibration_intercept_mV']:+.4g} mV over {e['calibration_points']} recordings, "
        f"r = {e['calibration_r']:.5f}, linearity {e['linearity_pct']:.3g} % of the largest "
        "output.",
        f"Natural frequency: {e['natural_frequency_method']}; the largest S_a of the plan is at "
        f"{e['peak_response_frequency_hz']:g} Hz.",
        f"Strongest gyroscope line away from the excitation: {e['strongest_other_line_hz']:.4g} "
        f"Hz in {e['strongest_other_line_file']}, {e['strongest_other_line_ratio'] * 100:.3g} % "
        "of its fundamental: a harmonic, a spurious line, or an alias (a response at f above "
        "half the sampling rate fs appears at fs - f).",
        "",
        "## Per recording (means over the windows)",
        "",
        "| file | f (Hz) | level (G) | accel (G) | Omega (deg/s) | S_a | S_j | "
        + ("model S_j | dev. |" if model else ""),
        "|---|---|---|---|---|---|---|" + ("---|---|" if model else ""),
    ]
    cols = experiment_columns(exp, model)
    for i in range(len(cols["file"])):
        row = (
            f"| {cols['file'][i]} | {cols['frequency_hz'][i]:g} | {cols['level'][i]:.3g} | "
            f"{cols['accel_amplitude_g'][i]:.4g} | {cols['omega_amplitude_deg_s'][i]:.4g} | "
            f"{cols['S_a_deg_s_per_G'][i]:.4g} | {cols['S_j_deg_s_per_G_s'][i]:.4g} |"
        )
        if model:
            row += (
                f" {cols['model_S_j_deg_s_per_G_s'][i]:.4g} | "
                f"{cols['S_j_deviation_pct'][i]:+.3g} % |"
            )
        lines.append(row)
    lines += [
        "",
        "Figures: experiment_spectrum.png (Fig. 15), experiment_amplitudes.png "
        "(Fig. 16), experiment_sensitivity.png (Fig. 17), experiment_calibration.png "
        "(Fig. 18).",
        "",
    ]
    return "\n".join(lines)


def write_experiment(
    directory: Path,
    exp: Experiment,
    model: Prediction | None,
    recordings: list[Recording],
    header: dict,
    source: str,
    plots: bool = True,
) -> dict:
    """Every file of a calibrate run into ``directory``; returns the summary."""
    from fem.io.files import write_csv, write_json
    from fem.io.staging import write_text

    directory = Path(directory)
    write_csv(directory / "sensitivity_experimental.csv", experiment_columns(exp, model))
    summary = {**header, **experiment_summary(exp, model)}
    write_json(directory / "summary.json", summary)
    write_text(directory / "report.md", report_text(exp, model, source))
    if plots:
        plot_amplitudes(directory / "experiment_amplitudes.png", exp, model)
        plot_sensitivities(directory / "experiment_sensitivity.png", exp, model)
        plot_calibration(directory / "experiment_calibration.png", exp, model)
        target = min(recordings, key=lambda r: (abs(r.frequency_hz - 60.0), -r.level_g))
        plot_spectrum(directory / "experiment_spectrum.png", target, exp.window_s)
    assert all(math.isfinite(summary["experimental"][k]) for k in EXPERIMENTAL_KEYS)
    return summary
