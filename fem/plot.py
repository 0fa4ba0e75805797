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


def new_figure(figsize: tuple[float, float], dpi: float = DPI) -> Figure:
    """A figure on its own Agg canvas (no pyplot), for :func:`write_cropped`."""
    fig = Figure(figsize=figsize, dpi=dpi)
    FigureCanvasAgg(fig)
    return fig


def _save(fig: Figure, path) -> None:
    """Write ``fig`` as PNG cropped to what it draws, ``savefig.pad_inches`` around it, into
    ``path`` (a path in a staging directory, written directly, or a binary file object).

    The picture of ``savefig(bbox_inches="tight")``, drawn once instead of twice and
    without measuring every artist's extent: the figure is drawn and the pixels cropped to
    the box of those that differ from the background, padded. The box is that of the ink
    rather than of the text boxes, so an edge can sit a few pixels closer to the ink (a
    text box holds the font's ascent above capitals). An opaque figure is written as RGB:
    the same pixels, a quarter fewer bytes to compress (``benchmarks/pictures.py``).
    """
    _finish_log_axes(fig)
    write_cropped(fig, path)


def write_cropped(fig: Figure, path) -> None:
    """:func:`_save` without the log axes' cheaper ticks: ``fig`` (on an Agg canvas) drawn
    once and written as PNG cropped to its ink (also the study figures' writer)."""
    fig.canvas.draw()
    pixels = np.asarray(fig.canvas.buffer_rgba())
    background = np.round(np.asarray(mpl.colors.to_rgba(fig.get_facecolor())) * 255)
    background = background.astype(np.uint8)
    pad = round(mpl.rcParams["savefig.pad_inches"] * fig.dpi)
    image = _crop(pixels, _ink_box(pixels, background), pad, background)
    if background[3] == 255:
        image = image[..., :3]
    _write_png(path, np.ascontiguousarray(image), fig.dpi)


def _ink_box(pixels: np.ndarray, background: np.ndarray) -> tuple[int, int, int, int]:
    """(top, bottom, left, right), the end rows and columns exclusive, of the pixels of an
    RGBA image (uint8) that differ from ``background``; the whole image when none do."""
    words = pixels.view(np.uint32)[..., 0]  # one 32-bit word per pixel
    ink = words != background.view(np.uint32)[0]
    rows, cols = np.flatnonzero(ink.any(axis=1)), np.flatnonzero(ink.any(axis=0))
    if rows.size == 0:
        return 0, pixels.shape[0], 0, pixels.shape[1]
    return int(rows[0]), int(rows[-1]) + 1, int(cols[0]), int(cols[-1]) + 1


def _crop(pixels: np.ndarray, box: tuple[int, int, int, int], pad: int, background) -> np.ndarray:
    """The part of an RGBA image inside ``box`` (:func:`_ink_box`) widened by ``pad``
    pixels on each side; where that sticks out of the image, ``background``."""
    height, width = pixels.shape[:2]
    top, bottom, left, right = box[0] - pad, box[1] + pad, box[2] - pad, box[3] + pad
    if top >= 0 and left >= 0 and bottom <= height and right <= width:
        return pixels[top:bottom, left:right]
    out = np.empty((bottom - top, right - left, 4), np.uint8)
    out[...] = background
    y0, y1, x0, x1 = max(top, 0), min(bottom, height), max(left, 0), min(right, width)
    out[y0 - top : y1 - top, x0 - left : x1 - left] = pixels[y0:y1, x0:x1]
    return out


def _write_png(path, image: np.ndarray, dpi: float) -> None:
    """``image`` (RGB or RGBA, uint8, row 0 at the top) as a PNG with the metadata
    ``savefig`` writes (the software, the resolution)."""
    from PIL import Image, PngImagePlugin

    info = PngImagePlugin.PngInfo()
    info.add_text("Software", f"Matplotlib version{mpl.__version__}, https://matplotlib.org/")
    Image.fromarray(image).save(path, format="png", pnginfo=info, dpi=(dpi, dpi))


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


#: the figures of a harmonic run: file name -> what it shows (the paper's figure numbers)
FIGURES = {
    "levels.png": "tip deflection and gyroscope angular velocity per level, with 0 to band-top "
    "zooms and the gyroscope's range (the paper's Figure 11)",
    "bode.png": "Bode diagrams of S_a and S_j with the band and f1 marked (Figure 12)",
    "electrical.png": "S_a and S_j in the electrical domain (mV), with zooms (Figure 13)",
    "calibration.png": "gyroscope output against input jerk with the fit, its intercept and "
    "R^2 (Figure 14)",
}
#: the widest title line, in characters (longer titles wrap instead of running off the edge)
TITLE_WIDTH = 95
BAND_COLOUR, RANGE_COLOUR, F1_COLOUR = "tab:green", "tab:red", "0.35"


def figures(directory: Path, analysis) -> list[str]:
    """Draw every figure of :data:`FIGURES` of a harmonic run into ``directory``; their
    names. The frequency axes follow ``output.frequency_axis`` (the Bode diagrams are
    log-log whatever it says)."""
    from fem.io.figures import figure_inputs

    return draw(directory, figure_inputs(analysis))


def draw(directory: Path, inputs) -> list[str]:
    """:func:`figures` from what they read (:class:`fem.io.figures.FigureInputs`, as the
    figure worker receives it)."""
    h, band, modal_hz = inputs.harmonic, inputs.band_hz, inputs.modal_hz
    axis = inputs.frequency_axis
    d = Path(directory)
    levels(d / "levels.png", h, band, inputs.gyro_range_deg_s, axis)
    bode(d / "bode.png", h, modal_hz, band)
    electrical(d / "electrical.png", h, band, modal_hz, axis)
    calibration(d / "calibration.png", h.calibration)
    return list(FIGURES)


def warm_up() -> None:
    """Draw a small figure into memory, as the figures are drawn (log axes, mathtext, a
    legend, the PNG writer): what a process's first figure pays for loading fonts and
    building the mathtext parser is paid here, by the figure worker while the parent
    solves. No state that changes a later picture is left behind."""
    import io

    fig = new_figure((2.0, 1.5))
    ax = fig.subplots()
    ax.loglog([1.0, 300.0], [1.0, 10.0], lw=1.4, label="1 G")
    ax.set_ylabel("$|S_a|$ (mV/G)")
    ax.set_title("(a) warm-up", fontsize=10, loc="left")
    ax.legend(fontsize=7.5)
    _grid(ax)
    _title(fig, "warm-up")
    _save(fig, io.BytesIO())


def _title(fig: Figure, text: str) -> None:
    """The figure's title, wrapped so that no line is wider than the figure."""
    import textwrap

    width = max(int(TITLE_WIDTH * fig.get_figwidth() / 11.0), 40)
    fig.suptitle(textwrap.fill(text, width), fontsize=11)


def _mark_band(ax, band_hz, label: bool = True, y: float = 0.97) -> None:
    """The band shaded, with its range written at height ``y`` (axes fraction; 0.97 the
    top, 0.03 the bottom) when ``label``."""
    ax.axvspan(*band_hz, color=BAND_COLOUR, alpha=0.08)
    if not label:
        return
    lo = ax.get_xlim()[0]
    ax.text(
        max(band_hz[0], lo), y, f" band {band_hz[0]:g}-{band_hz[1]:g} Hz",
        transform=ax.get_xaxis_transform(), ha="left", va="top" if y > 0.5 else "bottom",
        fontsize=7.5, color="darkgreen",
    )  # fmt: skip


def _mark_f1(ax, f1_hz: float, label: bool = True) -> None:
    """f1 as a dashed line, written beside it (``label``)."""
    lo, hi = ax.get_xlim()
    if not lo < f1_hz < hi:
        return
    ax.axvline(f1_hz, color=F1_COLOUR, ls="--", lw=0.9)
    if label:
        ax.text(
            f1_hz, 0.03, f" f1 = {f1_hz:.4g} Hz", transform=ax.get_xaxis_transform(),
            rotation=90, ha="right", va="bottom", fontsize=7.5, color=F1_COLOUR,
        )  # fmt: skip


def _frequency_axis(ax, axis: str, f: np.ndarray) -> np.ndarray:
    """Sets the x scale (log: positive frequencies only); the mask of ``f`` plotted."""
    if axis == "log":
        ax.set_xscale("log")
        return f > 0
    return np.ones(f.shape, bool)


def bode(path: Path, harmonic, modal_hz: np.ndarray, band_hz) -> Figure:
    """Bode magnitude (log-log) and phase of S_a and S_j (the paper's Figure 12), the band
    and f1 labelled, the damping actually applied (``harmonic.damping_note``) in the
    title."""
    s = harmonic.bode
    f = s.freq_hz
    pos = f > 0
    fig = new_figure((11, 7.4))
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
        for row, a in enumerate(ax[:, col]):
            a.set_xlim(f[pos].min(), f.max())
            _mark_band(a, band_hz, label=row == 0)
            for fn in modal_hz[(modal_hz > f[pos].min()) & (modal_hz < f.max())][1:]:
                a.axvline(fn, color="0.6", ls=":", lw=0.8)
            _mark_f1(a, float(modal_hz[0]), label=row == 0)
            _grid(a)
    ax[0, 0].set_title("sensitivity to acceleration")
    ax[0, 1].set_title("sensitivity to jerk")
    _title(fig, f"Bode diagrams ({harmonic.method} method; damping: {harmonic.damping_note})")
    _layout(fig, top=0.88)
    _save(fig, path)
    return fig


def _layout(fig: Figure, top: float) -> None:
    """Room for the (wrapped) title above the panels, and between the panels."""
    lines = fig.get_suptitle().count("\n") + 1
    fig.subplots_adjust(
        top=top - 0.03 * max(lines - 1, 0), bottom=0.09, left=0.08, right=0.97, hspace=0.28,
        wspace=0.28,
    )  # fmt: skip


def levels(
    path: Path,
    harmonic,
    band_hz=(0.1, 40.0),
    gyro_range_deg_s: float | None = None,
    frequency_axis: str = "log",
) -> Figure:
    """Tip deflection and gyroscope angular velocity amplitude against frequency for each
    level (the paper's Figure 11): (a) and (c) over the sweep, (b) and (d) zoomed into
    0 to the band's top. The gyroscope's range is a line where the angular velocity is
    plotted, and the frequencies where the largest level exceeds it are shaded."""
    f = harmonic.freq_hz
    w = 2 * np.pi * f
    tip_mm = np.abs(harmonic.tip_per_accel)[None, :] * harmonic.levels[:, None] * 1e3
    omega = (w * np.abs(harmonic.theta_per_accel))[None, :] * harmonic.levels[:, None] * DEG
    fig = new_figure((12, 8))
    ax = fig.subplots(2, 2, gridspec_kw={"width_ratios": (1.6, 1)})
    top = float(band_hz[1])
    zoom = f <= top
    for row, (values, label) in enumerate(
        [(tip_mm, "tip deflection amplitude (mm)"), (omega, "gyroscope angular velocity (deg/s)")]
    ):
        full, near = ax[row]
        shown = _frequency_axis(full, frequency_axis, f)
        for k, a in enumerate(harmonic.levels):
            lw = 1.6 if k == len(harmonic.levels) - 1 else 1.0
            label_k = f"{a / G_ACCEL:g} G" if row == 0 else None  # one legend of levels
            full.plot(f[shown], values[k, shown], lw=lw, label=label_k)
            near.plot(f[zoom], values[k, zoom], lw=lw)
        if frequency_axis == "log":
            full.set_yscale("log")
        full.set_xlim(f[shown].min(), f.max())
        near.set_xlim(0.0, top)
        near.set_ylim(0.0, 1.08 * float(values[:, zoom].max()) if zoom.any() else 1.0)
        for a in (full, near):
            a.set_ylabel(label)
            _grid(a)
        _mark_band(full, band_hz, y=0.03)
        full.set_title(f"({'ac'[row]}) {label.split(' (')[0]}", fontsize=10, loc="left")
        near.set_title(f"({'bd'[row]}) zoom into 0-{top:g} Hz", fontsize=10, loc="left")
    ax[1, 0].set_xlabel("frequency (Hz)")
    ax[1, 1].set_xlabel("frequency (Hz)")
    ax[0, 0].legend(fontsize=7.5, ncol=3, loc="upper left")
    if gyro_range_deg_s is not None:
        _range_line(ax[1, 0], ax[1, 1], f, omega[-1], harmonic.levels[-1], gyro_range_deg_s, top)
    _title(fig, "Response per level of base acceleration (the paper's Figure 11)")
    _layout(fig, top=0.92)
    _save(fig, path)
    return fig


def _range_line(full, near, f, omega_top, level, range_deg_s: float, top_hz: float) -> None:
    """The gyroscope's range on the angular-velocity panels: a line (in the zoom when it
    is within its scale, else said in words) and the frequencies where the largest level
    exceeds it shaded."""
    g = f"{level / G_ACCEL:g} G"
    full.axhline(range_deg_s, color=RANGE_COLOUR, ls="--", lw=1.1,
                 label=f"gyroscope range {range_deg_s:g} deg/s")  # fmt: skip
    over = omega_top > range_deg_s
    if over.any():
        full.fill_between(
            f, 0, 1, where=over, transform=full.get_xaxis_transform(), color=RANGE_COLOUR,
            alpha=0.1, label=f"over the range at {g}: {f[over].min():.4g}-{f[over].max():.4g} Hz",
        )  # fmt: skip
    full.legend(fontsize=7.5, loc="upper left")
    zoom = f <= top_hz
    peak = float(omega_top[zoom].max()) if zoom.any() else 0.0
    if range_deg_s <= 1.5 * near.get_ylim()[1]:
        near.axhline(range_deg_s, color=RANGE_COLOUR, ls="--", lw=1.1)
        near.set_ylim(0.0, max(near.get_ylim()[1], 1.08 * range_deg_s))
    else:
        near.text(
            0.03, 0.97, f"gyroscope range {range_deg_s:g} deg/s, above this view:\n"
            f"{g} reaches {peak:.3g} deg/s ({peak / range_deg_s:.0%} of it)",
            transform=near.transAxes, ha="left", va="top", fontsize=7.5, color=RANGE_COLOUR,
        )  # fmt: skip


def electrical(
    path: Path, harmonic, band_hz, modal_hz: np.ndarray, frequency_axis: str = "log"
) -> Figure:
    """The sensitivities in the electrical domain, the gyroscope's output in mV (the
    paper's Figure 13): (a) |S_a| in mV/G and (c) |S_j| in mV/(G/s) over the sweep, (b)
    and (d) zoomed into 0 to three times the band's top (the paper's 0-120 Hz), with the
    band mean of S_j."""
    s = harmonic.sensitivity
    f = s.freq_hz
    top = min(3.0 * float(band_hz[1]), float(f.max()))
    zoom = f <= top
    mean_mV = harmonic.band.mean * (s.S_j_mV_per_G_s[-1] / max(s.S_j_deg_s_per_G_s[-1], 1e-300))
    fig = new_figure((12, 8))
    ax = fig.subplots(2, 2, gridspec_kw={"width_ratios": (1.6, 1)})
    rows = [
        (s.S_a_mV_per_G, "$|S_a|$ (mV/G)", "acceleration"),
        (s.S_j_mV_per_G_s, "$|S_j|$ (mV/(G/s))", "jerk"),
    ]
    for row, (values, label, what) in enumerate(rows):
        full, near = ax[row]
        shown = _frequency_axis(full, frequency_axis, f)
        full.plot(f[shown], values[shown], lw=1.4)
        near.plot(f[zoom], values[zoom], lw=1.4)
        if frequency_axis == "log":
            full.set_yscale("log")
        full.set_xlim(f[shown].min(), f.max())
        near.set_xlim(0.0, top)
        near.set_ylim(0.0, 1.1 * float(values[zoom].max()) if zoom.any() else 1.0)
        for a in (full, near):
            a.set_ylabel(label)
            _grid(a)
        _mark_band(full, band_hz)
        _mark_band(near, band_hz)
        _mark_f1(full, float(modal_hz[0]))
        full.set_title(f"({'ac'[row]}) sensitivity to {what}", fontsize=10, loc="left")
        near.set_title(f"({'bd'[row]}) zoom into 0-{top:g} Hz", fontsize=10, loc="left")
    ax[1, 1].axhline(mean_mV, color="k", lw=0.8, ls="--")
    ax[1, 1].text(
        0.97, 0.05, f"band mean {mean_mV:.4g} mV/(G/s)", transform=ax[1, 1].transAxes,
        ha="right", va="bottom", fontsize=8,
    )  # fmt: skip
    ax[1, 0].set_xlabel("frequency (Hz)")
    ax[1, 1].set_xlabel("frequency (Hz)")
    _title(fig, "Sensitivities in the electrical domain: the gyroscope's output (Figure 13)")
    _layout(fig, top=0.92)
    _save(fig, path)
    return fig


def calibration(path: Path, cal) -> Figure:
    """Output voltage against input jerk with the least-squares line (the paper's Figure
    14); the fit, its intercept, R^2 and the slope through the origin written on it."""
    fig = new_figure((6.8, 5.0))
    ax = fig.subplots()
    for f in np.unique(cal.freq_hz):
        sel = cal.freq_hz == f
        ax.plot(cal.jerk_G_s[sel], cal.voltage_mV[sel], "o", ms=4, label=f"{f:g} Hz")
    x = np.linspace(0, cal.jerk_G_s.max() * 1.05, 50)
    ax.plot(x, cal.slope_mV_per_G_s * x + cal.intercept_mV, "k-", lw=1, label="least-squares fit")
    sign = "+" if cal.intercept_mV >= 0 else "-"
    ax.text(
        0.04, 0.96,
        f"V = {cal.slope_mV_per_G_s:.4g} mV/(G/s) x jerk {sign} {abs(cal.intercept_mV):.3g} mV\n"
        f"R\u00b2 = {cal.r_squared:.6f}\n"
        f"through the origin: {cal.slope_through_origin_mV_per_G_s:.4g} mV/(G/s)\n"
        f"linearity {cal.linearity_pct:.2g}% of full scale",
        transform=ax.transAxes, ha="left", va="top", fontsize=8.5,
        bbox={"boxstyle": "round", "facecolor": "white", "edgecolor": "0.7", "alpha": 0.9},
    )  # fmt: skip
    ax.set_xlabel("input jerk (G/s)")
    ax.set_ylabel("gyroscope output (mV)")
    ax.set_xlim(left=0)
    ax.set_ylim(bottom=min(0.0, float(cal.voltage_mV.min())))
    ax.grid(True, alpha=GRID_ALPHA)
    ax.legend(fontsize=8, loc="lower right")
    ax.set_title("Calibration: output voltage against jerk (Figure 14)", fontsize=11)
    _save(fig, path)
    return fig
