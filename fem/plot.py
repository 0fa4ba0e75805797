"""Figures of a run (matplotlib, off-screen Agg canvas).

The figures are built on :class:`matplotlib.figure.Figure` with an Agg canvas, never
through ``pyplot`` (whose import alone costs a few tenths of a second and which keeps
global figure state).
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
from matplotlib.backends.backend_agg import FigureCanvasAgg
from matplotlib.figure import Figure

G_ACCEL = 9.80665
DEG = 180.0 / np.pi
DPI = 130
GRID_ALPHA = 0.3


def _figure(figsize: tuple[float, float]) -> Figure:
    fig = Figure(figsize=figsize, dpi=DPI)
    FigureCanvasAgg(fig)
    return fig


def _save(fig: Figure, path: Path) -> None:
    """Write ``fig`` as PNG cropped to its tight bounding box (into a staging directory:
    directly)."""
    fig.savefig(path, bbox_inches="tight")


def _grid(ax) -> None:
    ax.grid(True, which="both", alpha=GRID_ALPHA)


def bode(path: Path, harmonic, modal_hz: np.ndarray, band_hz) -> None:
    """Bode magnitude (log-log) and phase of S_a and S_j (the paper's Figure 12)."""
    s = harmonic.bode
    f = s.freq_hz
    pos = f > 0
    fig = _figure((11, 7))
    ax = fig.subplots(2, 2, sharex=True)
    for col, (mag, ph, label) in enumerate(
        [
            (s.S_a_deg_s_per_G, s.S_a_phase_deg, "$|S_a|$ ((deg/s)/G)"),
            (s.S_j_deg_s_per_G_s, s.S_j_phase_deg, "$|S_j|$ ((deg/s)/(G/s))"),
        ]
    ):
        ax[0, col].loglog(f[pos], mag[pos], lw=1.4)
        ax[0, col].set_ylabel(label)
        ax[1, col].semilogx(f[pos], ph[pos], lw=1.4)
        ax[1, col].set_ylabel("phase (deg)")
        ax[1, col].set_xlabel("frequency (Hz)")
        for a in ax[:, col]:
            a.axvspan(*band_hz, color="tab:green", alpha=0.08, label="band")
            for fn in modal_hz[(modal_hz > f[pos].min()) & (modal_hz < f.max())]:
                a.axvline(fn, color="0.6", ls=":", lw=0.8)
            _grid(a)
    ax[0, 0].set_title("sensitivity to acceleration")
    ax[0, 1].set_title("sensitivity to jerk")
    fig.suptitle(f"Bode diagrams ({harmonic.method} method; {harmonic.damping.describe()})")
    _save(fig, path)


def levels(path: Path, harmonic) -> None:
    """Tip deflection and angular velocity amplitude vs frequency for each level (Fig. 11)."""
    f = harmonic.freq_hz
    fig = _figure((12, 4.5))
    ax = fig.subplots(1, 2)
    w = 2 * np.pi * f
    for a in harmonic.levels:
        ax[0].plot(f, np.abs(harmonic.tip_per_accel) * a * 1e3, lw=1.1, label=f"{a / G_ACCEL:g} G")
        ax[1].plot(f, w * np.abs(harmonic.theta_per_accel) * a * DEG, lw=1.1)
    ax[0].set_ylabel("tip deflection amplitude (mm)")
    ax[1].set_ylabel("gyroscope angular velocity (deg/s)")
    for a in ax:
        a.set_xlabel("frequency (Hz)")
        a.set_yscale("log")
        _grid(a)
    ax[0].legend(fontsize=8, ncol=3)
    _save(fig, path)


def calibration(path: Path, cal) -> None:
    """Output voltage against input jerk with the least-squares line (Figure 14)."""
    fig = _figure((6.5, 4.8))
    ax = fig.subplots()
    for f in np.unique(cal.freq_hz):
        sel = cal.freq_hz == f
        ax.plot(cal.jerk_G_s[sel], cal.voltage_mV[sel], "o", ms=4, label=f"{f:g} Hz")
    x = np.linspace(0, cal.jerk_G_s.max() * 1.05, 50)
    ax.plot(
        x,
        cal.slope_mV_per_G_s * x + cal.intercept_mV,
        "k-",
        lw=1,
        label=f"fit: {cal.slope_mV_per_G_s:.4f} mV/(G/s), $R^2$ = {cal.r_squared:.4f}",
    )
    ax.set_xlabel("input jerk (G/s)")
    ax.set_ylabel("gyroscope output (mV)")
    ax.grid(True, alpha=GRID_ALPHA)
    ax.legend(fontsize=8)
    _save(fig, path)
