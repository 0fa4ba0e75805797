"""The transient analysis' files: ``transient.csv``, ``transient.png`` and its
``summary.json`` section (keys are a contract, see README)."""

from __future__ import annotations

from pathlib import Path

import numpy as np

from fem.constants import RAD_TO_DEG, STANDARD_GRAVITY
from fem.transient.analysis import TransientResult

#: summary.json transient keys, in order
SUMMARY_KEYS = (
    "peak_ground_acceleration_g",
    "peak_jerk_G_s",
    "peak_angular_velocity_deg_s",
    "peak_jerk_estimate_G_s",
    "jerk_rms_error_pct",
    "accelerometer_jerk_rms_error_pct",
    "saturated",
    "min_detectable_jerk_G_s",
)


def transient_summary(tr: TransientResult) -> dict:
    """The ``transient`` section of summary.json."""
    m = tr.metrics
    out: dict = {key: m[key] for key in SUMMARY_KEYS}
    out.update(
        record=tr.record.source,
        processing=list(tr.record.processing),
        method=tr.method,
        direction=tr.direction,
        damping=tr.damping_note,
        integration_step_s=m["integration_step_s"],
        steps=m["steps"],
        S_j_deg_s_per_G_s=tr.S_j_deg_s_per_G_s,
        gyroscope=tr.chains["gyroscope"],
        accelerometer=tr.chains["accelerometer"],
        peak_measured_angular_velocity_deg_s=m["peak_measured_angular_velocity_deg_s"],
        peak_accelerometer_jerk_G_s=m["peak_accelerometer_jerk_G_s"],
        jerk_correlation=m["jerk_correlation"],
        jerk_lag_s=m["jerk_lag_s"],
        accelerometer_jerk_correlation=m["accelerometer_jerk_correlation"],
        accelerometer_jerk_lag_s=m["accelerometer_jerk_lag_s"],
        saturated_at_s=m["saturated_at_s"],
        above_noise_floor=m["above_noise_floor"],
        true_jerk="central differences of the baseline-corrected, resampled record",
    )
    return out


def transient_columns(tr: TransientResult) -> dict[str, np.ndarray]:
    """transient.csv: everything at the gyroscope's output times."""
    t_out = tr.gyroscope.time
    t = tr.record.time
    return {
        "time_s": t_out,
        "ground_acceleration_g": np.interp(t_out, t, tr.record.accel) / STANDARD_GRAVITY,
        "true_jerk_G_s": np.interp(t_out, t, tr.true_jerk) / STANDARD_GRAVITY,
        "angular_velocity_ideal_deg_s": np.interp(t_out, t, tr.omega_ideal) * RAD_TO_DEG,
        "angular_velocity_measured_deg_s": tr.gyroscope.value * RAD_TO_DEG,
        "jerk_estimate_G_s": tr.jerk_estimate,
        "accelerometer_jerk_G_s": np.interp(t_out, tr.accelerometer.time, tr.accelerometer_jerk),
    }


def plot_transient(path: Path, tr: TransientResult, band_hz: tuple[float, float]) -> None:
    """transient.png: ground acceleration; true jerk with both estimates; their errors;
    amplitude spectra with the sensor band marked."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    cols = transient_columns(tr)
    t = cols["time_s"]
    true = cols["true_jerk_G_s"]
    fig, axes = plt.subplots(4, 1, figsize=(9, 11), constrained_layout=True)
    axes[0].plot(tr.record.time, tr.record.accel / STANDARD_GRAVITY, lw=0.6, color="k")
    axes[0].set_ylabel("ground acceleration (G)")
    axes[0].set_title(tr.record.source, fontsize=8)
    axes[1].plot(t, true, lw=0.8, color="k", label="true jerk")
    axes[1].plot(t, cols["jerk_estimate_G_s"], lw=0.6, label="gyroscope estimate")
    axes[1].plot(t, cols["accelerometer_jerk_G_s"], lw=0.6, label="accelerometer, differentiated")
    axes[1].set_ylabel("jerk (G/s)")
    axes[1].legend(fontsize=8, loc="upper right")
    axes[2].plot(t, cols["jerk_estimate_G_s"] - true, lw=0.6, label="gyroscope estimate")
    axes[2].plot(t, cols["accelerometer_jerk_G_s"] - true, lw=0.6, label="accelerometer")
    axes[2].set_ylabel("error (G/s)")
    axes[2].set_xlabel("time (s)")
    axes[2].legend(fontsize=8, loc="upper right")
    rate = 1.0 / (t[1] - t[0])
    f = np.fft.rfftfreq(t.size, 1.0 / rate)
    for name, label, color in (
        ("jerk_estimate_G_s", "gyroscope estimate", "C0"),
        ("accelerometer_jerk_G_s", "accelerometer", "C1"),
        ("true_jerk_G_s", "true jerk", "k"),
    ):
        axes[3].loglog(f[1:], np.abs(np.fft.rfft(cols[name]))[1:] * 2 / t.size, lw=0.6,
                       label=label, color=color)  # fmt: skip
    axes[3].axvspan(*band_hz, color="0.9", zorder=0, label="sensor band")
    axes[3].set_xlabel("frequency (Hz)")
    axes[3].set_ylabel("amplitude (G/s)")
    axes[3].legend(fontsize=8, loc="lower left")
    fig.savefig(path, dpi=110)
    plt.close(fig)


def write_transient(tr: TransientResult, directory: Path, plots: bool, band_hz) -> None:
    """transient.csv and (with ``plots``) transient.png into ``directory``."""
    from fem.io.files import write_csv

    write_csv(Path(directory) / "transient.csv", transient_columns(tr))
    if plots:
        plot_transient(Path(directory) / "transient.png", tr, band_hz)
