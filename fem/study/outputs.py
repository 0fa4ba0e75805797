"""The study's outputs: study.csv, study.md, f1.png and tradeoff.png."""

from __future__ import annotations

import math
from collections.abc import Sequence
from pathlib import Path
from typing import Any

import numpy as np

from fem.study.constants import CRITERION, FE_METHODS, SOLID_METHODS
from fem.study.schema import Study


def columns_of(study: Study, rows: Sequence[dict]) -> list[str]:
    """The column order of study.csv: ids, varied keys, inputs, methods, paper, error."""
    cols = ["design", "label", *study.varied_keys]
    cols += ["length_mm", "width_mm", "thickness_mm", "mass_g", "mass_x_mm", "band_top_hz"]
    if any("paper_model" in r for r in rows):
        cols += ["paper_model", "f1_hz_paper_eq26", "f1_hz_paper_fea"]
    for m in study.methods:
        if m == "formulas":
            cols += [
                "f1_hz_eq26", "f1_hz_eq26_as_tabulated", "f1_hz_euler_bernoulli",
                "f1_hz_euler_bernoulli_mass_at_tip", "f1_hz_euler_bernoulli_plate_modulus",
                "S_j_band_mean_deg_s_per_G_s_eq23", "max_jerk_G_s_eq23",
                "f1_over_band_top_euler_bernoulli", "meets_criterion_euler_bernoulli",
            ]  # fmt: skip
        else:
            cols += [
                f"f1_hz_{m}", f"S_j_band_mean_deg_s_per_G_s_{m}", f"S_j_band_mean_mV_per_G_s_{m}",
                f"max_jerk_G_s_{m}", f"f1_over_band_top_{m}", f"meets_criterion_{m}",
                f"n_dofs_{m}", f"time_s_{m}",
            ]  # fmt: skip
    return [*cols, "error"]


def _cell(v: Any) -> str:
    if v is None:
        return ""
    if isinstance(v, bool):
        return "true" if v else "false"
    if isinstance(v, float):
        return f"{v:.10g}" if math.isfinite(v) else ""
    return str(v)


def write_study_csv(path: Path, study: Study, rows: Sequence[dict]) -> None:
    from fem.io.files import write_csv

    cols = columns_of(study, rows)
    write_csv(path, {c: [_cell(r.get(c)) for r in rows] for c in cols})


def _primary(study: Study) -> str | None:
    fe = [m for m in study.methods if m in SOLID_METHODS] or [
        m for m in study.methods if m == "beam"
    ]
    return fe[0] if fe else None


def _fmt(v: Any, digits: int = 5) -> str:
    if v is None or v == "":
        return ""
    if isinstance(v, bool):
        return "yes" if v else "no"
    if isinstance(v, float):
        return f"{v:.{digits}g}"
    return str(v)


def _pct(a: Any, b: Any) -> str:
    if not isinstance(a, float) or not isinstance(b, float) or b == 0:
        return ""
    return f"{(a / b - 1) * 100:+.1f}%"


def study_markdown(study: Study, rows: Sequence[dict], elapsed_s: float | None = None) -> str:
    """study.md: one row per design, every method's f1, S_j, max jerk and the criterion."""
    fe = [m for m in study.methods if m in FE_METHODS]
    formulas = "formulas" in study.methods
    paper = any("paper_model" in r for r in rows)
    prim = _primary(study)
    head = ["#", "L (mm)", "W (mm)", "t (mm)", "m (g) @ x (mm)"]
    head += [f"f1 {m} (Hz)" for m in fe]
    if formulas:
        head += ["f1 EB exact (Hz)", "f1 Eq. 26 (Hz)"]
    if paper:
        head += ["paper Eq. 26 (Hz)", "paper FEA (Hz)"]
        if prim:
            head += [f"{prim} vs paper FEA"]
    sj_methods = [*fe, *(["eq23"] if formulas else [])]
    head += [f"S_j {m}" for m in sj_methods]
    head += [f"max jerk {m} (G/s)" for m in ([prim] if prim else (["eq23"] if formulas else []))]
    crit = prim or ("euler_bernoulli" if formulas else None)
    if crit:
        head += [f"f1/f_band ({crit})", "3-5x?"]
    head += ["error"]
    lines = ["| " + " | ".join(head) + " |", "|" + "---|" * len(head)]
    for r in rows:
        mass = ""
        if "mass_g" in r:
            mass = f"{_fmt(r.get('mass_g'), 3)} @ {_fmt(r.get('mass_x_mm'), 4)}"
        ident = str(r["design"])
        if r["label"] != ident:
            ident += f" ({r['label']})"
        cells = [ident, _fmt(r.get("length_mm"), 4), _fmt(r.get("width_mm"), 4),
                 _fmt(r.get("thickness_mm"), 4), mass]  # fmt: skip
        cells += [_fmt(r.get(f"f1_hz_{m}")) for m in fe]
        if formulas:
            cells += [_fmt(r.get("f1_hz_euler_bernoulli")), _fmt(r.get("f1_hz_eq26"))]
        if paper:
            cells += [_fmt(r.get("f1_hz_paper_eq26")), _fmt(r.get("f1_hz_paper_fea"))]
            if prim:
                cells += [_pct(r.get(f"f1_hz_{prim}"), r.get("f1_hz_paper_fea"))]
        cells += [_fmt(r.get(f"S_j_band_mean_deg_s_per_G_s_{m}"), 4) for m in sj_methods]
        if prim:
            cells += [_fmt(r.get(f"max_jerk_G_s_{prim}"), 4)]
        elif formulas:
            cells += [_fmt(r.get("max_jerk_G_s_eq23"), 4)]
        if crit:
            cells += [_fmt(r.get(f"f1_over_band_top_{crit}"), 3),
                      _fmt(r.get(f"meets_criterion_{crit}"))]  # fmt: skip
        cells += [str(r.get("error") or "").replace("|", "/")]
        lines.append("| " + " | ".join(cells) + " |")
    failed = [r for r in rows if r.get("error")]
    out = [
        f"# jerkfem study: {study.name}",
        "",
        f"Base case `{study.base_path.name}`, {len(rows)} designs, methods "
        f"{', '.join(study.methods)}"
        + (f"; {len(failed)} design(s) reported an error" if failed else "")
        + (f"; {elapsed_s:.1f} s wall time" if elapsed_s is not None else "")
        + ".",
        "",
        "S_j is the mean jerk sensitivity over the sensor band in (deg/s)/(G/s) (FE: harmonic "
        "modal superposition; eq23: paper Eq. 23 with the exact Euler–Bernoulli f1 and the "
        "static slope at the mass). Max jerk = gyroscope range / largest S_j in the band. "
        f"The paper's design criterion (Sec. 2.3) asks for f1 = {CRITERION[0]:g}–"
        f"{CRITERION[1]:g} x the band's upper edge. f1 EB exact: Euler–Bernoulli with the mass "
        "where the case puts it; f1 Eq. 26: the paper's Eq. 26 as printed.",
        "",
        *lines,
        "",
    ]
    return "\n".join(out)


def _numeric(value: Any) -> tuple[float, str] | None:
    """(magnitude, unit text) of a scalar design value, or None (lists, text)."""
    from fem.units import ureg

    if isinstance(value, bool):
        return None
    if isinstance(value, (int, float)):
        return float(value), ""
    if isinstance(value, str):
        try:
            q = ureg.Quantity(value)
        except Exception:  # noqa: BLE001 - not a quantity: not plottable
            return None
        if hasattr(q, "magnitude"):
            return float(q.magnitude), f"{q.units:~}"
        return float(q), ""
    return None


#: axis labels in words for the keys studies usually vary (others: the key's last part)
WORDS = {
    "geometry.cantilever.length": "strip length",
    "geometry.cantilever.width": "strip width",
    "geometry.cantilever.thickness": "strip thickness",
    "point_mass.mass": "gyroscope mass",
    "point_mass.position[0]": "gyroscope position along the strip",
    "material.youngs_modulus": "Young's modulus of the strip",
    "material.density": "density of the strip",
    "harmonic.damping.ratio": "damping ratio",
    "design": "design number",
}


def words_of(key: str) -> str:
    """A study key as a reader says it: ``geometry.cantilever.length`` -> strip length."""
    if key in WORDS:
        return WORDS[key]
    parts = key.split(".")
    return " ".join(p.replace("_", " ") for p in parts[-2:])


#: the study figures' resolution (dots per inch)
STUDY_DPI = 120
#: room for an axes' tick labels and axis label (left, between panels) and for the title
#: and the x label (top, bottom), in inches; the PNG is cropped to the ink afterwards
LABEL_ROOM_IN = {"left": 0.8, "between": 0.85, "top": 0.55, "bottom": 0.6, "right": 0.15}


def _margins(fig, panels: int) -> None:
    """Fixed margins of :data:`LABEL_ROOM_IN` around ``panels`` axes side by side, instead
    of ``tight_layout``, which draws the figure once more to measure its texts; the
    picture is then drawn once and cropped to its ink (``fem.plot.write_cropped``)."""
    w, h = fig.get_size_inches()
    room = LABEL_ROOM_IN
    left, right = room["left"] / w, 1 - room["right"] / w
    axes_w = (w * (right - left) - (panels - 1) * room["between"]) / panels
    fig.subplots_adjust(left=left, right=right, bottom=room["bottom"] / h,
                        top=1 - room["top"] / h, wspace=room["between"] / axes_w)  # fmt: skip


def _plain_log_labels(ax) -> None:
    """The log axes of ``ax`` labelled in plain numbers (``200``, ``0.03``) by the tick
    positions matplotlib chooses, not in mathtext (``2 x 10^2``): a study's axes span a
    decade or less, where every minor tick gets a label, and mathtext parses each label
    anew (about 15 ms each: 0.57 s of table1's two figures)."""
    from matplotlib import ticker

    for axis in (ax.xaxis, ax.yaxis):
        if axis.get_scale() == "log":
            axis.set_major_formatter(ticker.LogFormatter(base=10.0))
            axis.set_minor_formatter(ticker.LogFormatter(base=10.0, labelOnlyBase=False))


def plot_tradeoff(path: Path, study: Study, rows: Sequence[dict]) -> None:
    """S_j (band mean) against f1, one point per design, for the primary method (3D,
    else beam, else the closed forms), the paper's 3-5x band-top window shaded as the
    feasible region: a stiffer strip (higher f1) is less sensitive."""
    from fem import plot

    prim = _primary(study)
    suffix, label = (prim, prim) if prim else ("eq23", "Eq. 23")
    f1_col = f"f1_hz_{prim}" if prim else "f1_hz_euler_bernoulli"
    sj_col = f"S_j_band_mean_deg_s_per_G_s_{suffix}"
    pts = [(r[f1_col], r[sj_col], r.get("design")) for r in rows
           if isinstance(r.get(f1_col), float) and isinstance(r.get(sj_col), float)]  # fmt: skip
    fig = plot.new_figure((6.4, 4.6), STUDY_DPI)
    ax = fig.subplots()
    band_top = next((r["band_top_hz"] for r in rows if "band_top_hz" in r), None)
    if band_top:
        lo, hi = CRITERION[0] * band_top, CRITERION[1] * band_top
        ax.axvspan(lo, hi, color="g", alpha=0.15,
                   label=f"feasible: f1 = {CRITERION[0]:g}-{CRITERION[1]:g} x band top "
                   f"({lo:.0f}-{hi:.0f} Hz)")  # fmt: skip
    if pts:
        f1, sj, _ = (np.array(v) for v in zip(*pts, strict=True))
        ok = (f1 >= CRITERION[0] * band_top) & (f1 <= CRITERION[1] * band_top) if band_top else (
            np.ones(f1.size, bool))  # fmt: skip
        ax.scatter(f1[ok], sj[ok], s=14, color="C2", label="meets the criterion")
        ax.scatter(f1[~ok], sj[~ok], s=14, color="C7", alpha=0.7, label="outside it")
        if ok.any():
            best = int(np.flatnonzero(ok)[np.argmax(sj[ok])])
            ax.annotate(f"most sensitive feasible design: #{pts[best][2]}",
                        (f1[best], sj[best]), textcoords="offset points", xytext=(8, 8),
                        fontsize=8, arrowprops={"arrowstyle": "-", "lw": 0.6})  # fmt: skip
    ax.set_xscale("log")
    ax.set_yscale("log")
    _plain_log_labels(ax)
    ax.set_xlabel(f"first natural frequency f1 (Hz), {label}")
    ax.set_ylabel("jerk sensitivity S_j, band mean ((deg/s)/(G/s))")
    ax.grid(True, which="both", alpha=0.3)
    ax.legend(fontsize=8, loc="lower left")
    ax.set_title(f"{study.name}: sensitivity against first natural frequency", pad=10)
    _margins(fig, 1)
    plot.write_cropped(fig, path)  # into a staging directory


def plot_f1(path: Path, study: Study, rows: Sequence[dict]) -> None:
    """f1 against each varied scalar key (one panel each), every method, criterion band."""
    from fem import plot

    series = [(f"f1_hz_{m}", m) for m in study.methods if m in FE_METHODS]
    if "formulas" in study.methods:
        series += [("f1_hz_euler_bernoulli", "Euler–Bernoulli"), ("f1_hz_eq26", "Eq. 26")]
    if any("paper_model" in r for r in rows):
        series += [("f1_hz_paper_fea", "paper FEA")]
    keys = []
    for k in study.varied_keys:
        vals = [_numeric(r.get(k)) for r in rows]
        if all(v is not None for v in vals) and len({v[1] for v in vals}) == 1:
            keys.append((k, vals))
    if not keys:
        keys = [("design", [(float(r["design"]), "") for r in rows])]
    fig = plot.new_figure((4.2 * len(keys), 4.0), STUDY_DPI)
    axes = fig.subplots(1, len(keys), squeeze=False)
    markers = "osD^v<>"
    band_top = next((r["band_top_hz"] for r in rows if "band_top_hz" in r), None)
    for ax, (k, vals) in zip(axes[0], keys, strict=True):
        x = np.array([v[0] for v in vals])
        others = [o for o, _ in keys if o != k]
        groups: dict[tuple, list[int]] = {}
        for i, r in enumerate(rows):
            groups.setdefault(tuple(str(r.get(o)) for o in others), []).append(i)
        for j, (col, label) in enumerate(series):
            y = np.array([r.get(col) if isinstance(r.get(col), float) else np.nan for r in rows])
            color = f"C{j}"
            ax.scatter(x, y, marker=markers[j % len(markers)], color=color, label=label, s=22)
            for idx in groups.values():
                idx = sorted(idx, key=lambda i: x[i])
                ax.plot(x[idx], y[idx], color=color, lw=0.7, alpha=0.5)
        if band_top:
            ax.axhspan(CRITERION[0] * band_top, CRITERION[1] * band_top, color="g", alpha=0.12,
                       label=f"{CRITERION[0]:g}–{CRITERION[1]:g} x band top")  # fmt: skip
        unit = vals[0][1]
        ax.set_xlabel(words_of(k) + (f" ({unit})" if unit else ""))
        ax.set_ylabel("first natural frequency f1 (Hz)")
        ax.set_yscale("log")
        _plain_log_labels(ax)
        ax.grid(True, which="both", alpha=0.3)
    axes[0][0].legend(fontsize=7)
    fig.suptitle(f"{study.name}: first natural frequency by method")
    _margins(fig, len(keys))
    plot.write_cropped(fig, path)  # into a staging directory


def warm_up_figures() -> None:
    """What the first figure of a process pays (``import matplotlib``, the fonts, the
    mathtext parser of the log axes' labels), paid by a thread of ``jerkfem study``'s
    client while the workers run the designs (fem.plot's warm-up figure)."""
    from fem import plot

    plot.warm_up()


def write_study(
    directory: Path, study: Study, rows: Sequence[dict], elapsed_s: float | None = None
) -> None:
    """study.csv, study.md, f1.png and tradeoff.png into ``directory`` (a staging
    directory)."""
    from fem.io.staging import write_text

    d = Path(directory)
    write_study_csv(d / "study.csv", study, rows)
    write_text(d / "study.md", study_markdown(study, rows, elapsed_s))
    plot_f1(d / "f1.png", study, rows)
    plot_tradeoff(d / "tradeoff.png", study, rows)
