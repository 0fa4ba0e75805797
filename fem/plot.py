"""Figures of a run (matplotlib, off-screen Agg canvas).

The figures are built on :class:`matplotlib.figure.Figure` with an Agg canvas, never
through ``pyplot`` (whose import alone costs a few tenths of a second and which keeps
global figure state). Minor ticks and grid lines of log axes are drawn as one collection
per axis (:func:`_finish_log_axes`) instead of one ``Tick`` object (five artists) per
position: the same picture at a third of the drawing time.
"""

from __future__ import annotations

from pathlib import Path

import matplotlib as mpl
import matplotlib.image  # noqa: F401  (mpl.image.imsave)
import numpy as np
from matplotlib import lines as mlines
from matplotlib import ticker
from matplotlib.backends.backend_agg import FigureCanvasAgg
from matplotlib.collections import LineCollection
from matplotlib.figure import Figure

from fem.constants import RAD_TO_DEG, STANDARD_GRAVITY

G_ACCEL = STANDARD_GRAVITY
DEG = RAD_TO_DEG
DPI = 130
GRID_ALPHA = 0.3


def _figure(figsize: tuple[float, float]) -> Figure:
    fig = Figure(figsize=figsize, dpi=DPI)
    FigureCanvasAgg(fig)
    return fig


def _save(fig: Figure, path: Path) -> None:
    """Write ``fig`` as PNG cropped to its tight bounding box (into a staging directory:
    directly).

    The same picture as ``savefig(bbox_inches="tight")`` (to within a pixel of offset),
    drawn once instead of twice: the figure is drawn, its tight box measured with the
    same renderer (whose text metrics are cached by then) and the pixels cropped
    (0.2-0.3 s of the three figures of a run: ``benchmarks/latency.py --optimisations``).
    """
    _finish_log_axes(fig)
    fig.canvas.draw()
    bbox = fig.get_tightbbox(fig.canvas.get_renderer()).padded(mpl.rcParams["savefig.pad_inches"])
    image = _crop(np.asarray(fig.canvas.buffer_rgba()), bbox, fig.dpi, fig.get_facecolor())
    mpl.image.imsave(Path(path), image, format="png", origin="upper", dpi=fig.dpi)


def _crop(pixels: np.ndarray, bbox, dpi: float, background) -> np.ndarray:
    """The part of an RGBA image (row 0 at the top) inside ``bbox`` (inches from the
    lower left corner); where the box sticks out of the image, ``background``."""
    height, width = pixels.shape[:2]
    w, h = int(bbox.width * dpi), int(bbox.height * dpi)
    left, top = round(bbox.x0 * dpi), height - h - round(bbox.y0 * dpi)  # as savefig
    out = np.empty((h, w, 4), np.uint8)
    out[...] = np.round(np.asarray(mpl.colors.to_rgba(background)) * 255).astype(np.uint8)
    x0, y0 = max(left, 0), max(top, 0)
    x1, y1 = min(left + w, width), min(top + h, height)
    if x1 > x0 and y1 > y0:
        out[y0 - top : y1 - top, x0 - left : x1 - left] = pixels[y0:y1, x0:x1]
    return out


def _grid(ax) -> None:
    """Major grid lines; the minor ones of log axes come from :func:`_finish_log_axes`."""
    ax.grid(True, which="major", alpha=GRID_ALPHA)


def _finish_log_axes(fig: Figure) -> None:
    """Cheaper minor ticks and decade labels on every log axis spanning over a decade.

    Call when all data is plotted (the positions come from the final view limits). The
    minor ticks become one tick-mark line and one grid-line collection per axis, in the
    rc styles of minor ticks and grid lines and at the zorder the axis would draw them
    at, instead of one ``Tick`` (five artists) per position; the decades are labelled
    ``10⁻¹`` in plain text instead of mathtext, which parses every label string anew in
    each process (about 10 ms each). Over more than a decade matplotlib labels only the
    decades too, so the picture stays the same at a third of the drawing time. Axes
    spanning a decade or less (where minor ticks get labels) keep matplotlib's ticks.
    """
    todo = []
    for ax in fig.axes:
        for name in "xy":
            axis = getattr(ax, f"{name}axis")
            if axis.get_scale() != "log":
                continue
            lo, hi = sorted(axis.get_view_interval())
            if not (lo > 0 and np.log10(hi / lo) > 1.0):
                continue
            locs = np.asarray(axis.get_minorticklocs(), float)
            span = 1e-9 * (hi - lo)
            todo.append((ax, name, locs[(locs >= lo - span) & (locs <= hi + span)]))
    for ax, name, _ in todo:  # after all positions are known: shared axes share tickers
        axis = getattr(ax, f"{name}axis")
        axis.set_minor_locator(ticker.NullLocator())
        axis.set_major_formatter(ticker.FuncFormatter(_decade))
    for ax, name, locs in todo:
        if locs.size:
            _add_minor_artists(ax, name, locs)


_SUPERSCRIPT = str.maketrans(
    "-0123456789", "\u207b\u2070\u00b9\u00b2\u00b3\u2074\u2075\u2076\u2077\u2078\u2079"
)


def _decade(value: float, _pos=None) -> str:
    """``10ⁿ`` for a power of ten, '' otherwise (as matplotlib's log formatter labels)."""
    if not value > 0:
        return ""
    exponent = float(np.log10(value))
    n = round(exponent)
    if abs(exponent - n) > 1e-9:
        return ""
    return "10" + str(n).translate(_SUPERSCRIPT)


def _add_minor_artists(ax, name: str, locs: np.ndarray) -> None:
    rc = mpl.rcParams
    zero, one = np.zeros_like(locs), np.ones_like(locs)
    if name == "x":
        transform = ax.get_xaxis_transform()
        ends = (np.column_stack([locs, zero]), np.column_stack([locs, one]))
        xy, marker = (locs, zero), mlines.TICKDOWN
    else:
        transform = ax.get_yaxis_transform()
        ends = (np.column_stack([zero, locs]), np.column_stack([one, locs]))
        xy, marker = (zero, locs), mlines.TICKLEFT
    axis_zorder = {True: 0.5, "line": 1.5}.get(rc["axes.axisbelow"], 2.5)  # as Axes.draw
    grid = LineCollection(
        np.stack(ends, axis=1), colors=rc["grid.color"], linewidths=rc["grid.linewidth"],
        linestyles=rc["grid.linestyle"], alpha=GRID_ALPHA, transform=transform,
        zorder=axis_zorder,
    )  # fmt: skip
    ax.add_collection(grid, autolim=False)
    marks = mlines.Line2D(
        *xy, linestyle="none", marker=marker, markersize=rc[f"{name}tick.minor.size"],
        markeredgewidth=rc[f"{name}tick.minor.width"], color=rc[f"{name}tick.color"],
        transform=transform, clip_on=False, zorder=axis_zorder,
    )  # fmt: skip
    ax.add_artist(marks)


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
