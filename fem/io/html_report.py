"""``report.html``: one self-contained page a person can open and send.

Everything is inline: the CSS in a ``<style>`` element, every figure (mode renderings
and their thumbnails, Bode plots, calibration curve) as a base64 ``data:`` URI, links
only to anchors in the page. The tables are the Markdown report's (the ``*_rows``
builders of :mod:`fem.io.report`), so both reports always show the same numbers.

Sections: model summary, modes (table with thumbnails, then the renderings), closed-form
comparison, static 1 G, harmonic response (Bode plots), probe amplitudes, calibration
curve and fit, and, for a case with ``reference: paper-l35``, the comparison with the
paper. Everything is read from the typed ``Analysis``.
"""

from __future__ import annotations

import base64
import html
from collections.abc import Mapping, Sequence
from pathlib import Path
from types import ModuleType
from typing import TYPE_CHECKING

from fem import __version__
from fem.io import report
from fem.references import reference_of
from fem.render import thumbnail_png

if TYPE_CHECKING:
    from fem.pipeline import Analysis


__all__ = ["html_report", "page", "table", "PAPER_SECTION", "SECTIONS", "TRANSIENT_SECTION"]

#: (anchor, heading) of the sections of a run with a harmonic section, in page order
#: (without one, the harmonic, probe and calibration sections are left out)
SECTIONS = (
    ("design", "Design"),
    ("checks", "Design checks"),
    ("sensitivity", "The sensitivity to use"),
    ("model", "Model summary"),
    ("modes", "Modes"),
    ("closed-form", "Closed-form comparison"),
    ("static", "Static 1 G"),
    ("stresses", "Stresses"),
    ("harmonic", "Harmonic response: Bode plots"),
    ("table3", "Probe amplitudes"),
    ("calibration", "Calibration curve and fit"),
)

#: the section of a case with a transient section, after the calibration
TRANSIENT_SECTION = ("transient", "Time domain: the record, the jerk recovered")

#: the last section, only for a case that asks for the comparison with the paper
PAPER_SECTION = ("paper", "Comparison with the paper")

_CSS = """
body { font-family: -apple-system, "Segoe UI", Helvetica, Arial, sans-serif; color: #222;
       max-width: 1100px; margin: 2em auto; padding: 0 1em; line-height: 1.45; }
h1 { font-size: 1.6em; border-bottom: 2px solid #3b6ea5; padding-bottom: .2em; }
h2 { font-size: 1.25em; margin-top: 2em; color: #1d3f66; }
nav { background: #f3f6fa; padding: .5em 1em; border-radius: 4px; font-size: .92em; }
nav a { margin-right: 1.2em; color: #2a5d94; text-decoration: none; }
table { border-collapse: collapse; margin: .8em 0; font-size: .92em; }
th, td { border: 1px solid #ccd5e0; padding: .3em .6em; text-align: right; }
th { background: #eef2f7; }
td:first-child, th:first-child { text-align: left; }
td.thumb { padding: 2px; text-align: center; }
td.thumb img { width: 180px; display: block; }
figure { margin: 1em 0; }
figure img { max-width: 100%; border: 1px solid #e0e5ec; }
figcaption { font-size: .9em; color: #555; }
td.pass { color: #1b7a30; font-weight: bold; }
td.warn { color: #a15c00; font-weight: bold; }
td.skipped { color: #777; }
.lightbox { display: none; }
.lightbox:target { display: flex; position: fixed; inset: 0; background: rgba(0,0,0,.8);
                   align-items: center; justify-content: center; z-index: 10; }
.lightbox img { max-width: 95vw; max-height: 90vh; background: #fff; }
.lightbox p { color: #fff; position: absolute; bottom: 1em; }
.meta, .note { color: #555; font-size: .9em; }
.warn { background: #fff6e0; border-left: 4px solid #e0a800; padding: .4em .8em; }
"""


def _esc(value) -> str:
    return html.escape(report.fmt(value))


def table(
    header: Sequence[str],
    rows: Sequence[Sequence],
    extra: Sequence[str] = (),
    classes: Sequence[str] = (),
) -> str:
    """An HTML table with its header row; ``extra`` holds one pre-built HTML cell per row
    (thumbnails), ``classes`` a CSS class per column ('' for none)."""
    out = ["<table>", "<tr>" + "".join(f"<th>{html.escape(h)}</th>" for h in header) + "</tr>"]
    for i, row in enumerate(rows):
        cells = "".join(
            f'<td class="{classes[j]} {_esc(v)}">{_esc(v)}</td>'
            if j < len(classes) and classes[j]
            else f"<td>{_esc(v)}</td>"
            for j, v in enumerate(row)
        )
        if extra:
            cells += extra[i]
        out.append(f"<tr>{cells}</tr>")
    out.append("</table>")
    return "\n".join(out)


_table = table


#: width (px) of the mode thumbnails in the modes table
THUMBNAIL_WIDTH = 360


def _data_uri(png: Path, width: int | None = None, ready: Path | None = None) -> str | None:
    """The PNG as a data URI, optionally downscaled to ``width`` pixels (thumbnails;
    ``ready``: that thumbnail made already, by the renderer, see :func:`thumbnail_png`)."""
    if not png.is_file():
        return None
    if width is not None and ready is not None and ready.is_file():
        raw = ready.read_bytes()
    else:
        raw = png.read_bytes()
        if width is not None:
            raw = thumbnail_png(raw, width)
    return "data:image/png;base64," + base64.b64encode(raw).decode("ascii")


def _figure(png: Path, caption: str, anchor: str | None = None) -> str:
    uri = _data_uri(png)
    if uri is None:
        return f'<p class="note">({html.escape(caption)}: no figure was made.)</p>'
    ident = f' id="{anchor}"' if anchor else ""
    return (
        f'<figure{ident}><img src="{uri}" alt="{html.escape(caption)}">'
        f"<figcaption>{html.escape(caption)}</figcaption></figure>"
    )


def _probe_value(analysis: Analysis, frequency_hz: float, key: str) -> float | None:
    """A 1 G probe result at the probe nearest ``frequency_hz`` (within 2 %)."""
    harmonic = analysis.harmonic
    probes = [] if harmonic is None else [p for p in harmonic.probes if p["acceleration_g"] == 1]
    if not probes:
        return None
    best = min(probes, key=lambda p: abs(p["frequency_hz"] - frequency_hz))
    if abs(best["frequency_hz"] - frequency_hz) > 0.02 * max(frequency_hz, 1.0):
        return None
    return float(best[key])


def _paper_rows(analysis: Analysis, paper: ModuleType) -> report.Rows:
    """This run against the paper's reported numbers (FE, experiment, formulas)."""
    values = paper.VALUES
    pct = report.pct
    f1 = float(analysis.modal.frequencies_hz[0])
    rows: list[list] = [
        ["f1, paper FEA (ANSYS) (Hz)", f1, values.f1_hz_fea, pct(f1, values.f1_hz_fea)],
        ["f1, paper Eq. 26 (Hz)", f1, values.f1_hz_eq26, pct(f1, values.f1_hz_eq26)],
        ["f1, paper experiment (Hz)", f1, values.f1_hz_experiment,
         pct(f1, values.f1_hz_experiment)],
    ]  # fmt: skip
    for label, freq, key, ref in (
        ("tip deflection at 1 G, 1 Hz (mm)", 1.0, "tip_deflection_mm",
         values.tip_deflection_mm_1g_1hz),
        ("angular velocity at 1 G, 1 Hz (deg/s)", 1.0, "angular_velocity_deg_s",
         values.angular_velocity_deg_s_1g_1hz),
        ("angular velocity at 1 G, 40 Hz (deg/s)", 40.0, "angular_velocity_deg_s",
         values.angular_velocity_deg_s_1g_40hz),
        ("angular velocity at 1 G, mode 1 (deg/s)", f1, "angular_velocity_deg_s",
         values.angular_velocity_deg_s_1g_139hz),
    ):  # fmt: skip
        v = _probe_value(analysis, freq, key)
        if v is not None:
            rows.append([label, v, ref, pct(v, ref)])
    harmonic = analysis.harmonic
    if harmonic is not None:
        band, cal = harmonic.band, harmonic.calibration
        for label, v, ref in (
            ("S_j band mean ((deg/s)/(G/s))", band.mean, values.S_j_deg_s_per_G_s),
            ("S_j band mean (mV/(G/s))", band.mean * report.gyro_mV_per_deg_s(analysis),
             values.S_j_mV_per_G_s),
            ("max measurable jerk (G/s)", cal.max_jerk_G_s, values.max_jerk_G_s),
            ("calibration R^2", cal.r_squared, values.calibration_r_squared),
        ):  # fmt: skip
            rows.append([label, v, ref, pct(v, ref)])
    return ["quantity", "this run", "paper", "run vs paper"], rows


def _model_section(analysis: Analysis) -> list[str]:
    case, model = analysis.case, analysis.model
    rows: list[list] = [
        ["element", f"{model.element} ({model.mesh.cell_type})"],
        ["elements", model.mesh.n_cells],
        ["nodes", model.mesh.n_nodes],
        ["free DOFs", model.n_dofs],
        ["total mass (g)", model.total_mass * 1e3],
    ]
    rows += [[f"mass of {k} (g)", v * 1e3] for k, v in model.part_masses.items()]
    mesh_file = getattr(case.mesh, "file", None)
    rows.insert(0, ["mesh", f"file {mesh_file}" if mesh_file else "generated strip + base"])
    point_mass = model.point_mass
    if point_mass is not None:
        rows.append(
            ["point mass coupling",
             f"{point_mass.coupling}, {int(point_mass.coupled_nodes.size)} nodes"]
        )  # fmt: skip
    if analysis.harmonic is not None:
        rows.append(["harmonic sweep", report.harmonic_sentence(analysis)])
    out = [
        f"<p>{html.escape(report.model_sentence(analysis))}</p>",
        _table(["quantity", "value"], rows),
    ]
    for w in analysis.warnings:
        out.append(f'<p class="warn">warning: {html.escape(str(w))}</p>')
    return out


MODES_NOTE = (
    "Each mode's natural frequency and its effective mass fractions: the share of the "
    "model's total mass that a base motion along x, y or z sets moving in that mode (the "
    "fixed base is part of the total and never moves, so they add up to less than 1). "
    "Values below 1e-9 are "
    "round-off of an exact zero and shown as 0. Click a picture to open it full size "
    "(click again to close)."
)


def _modes_section(
    analysis: Analysis, directory: Path, thumbnails: Mapping[str, Path]
) -> list[str]:
    header, rows = report.mode_rows(analysis)
    thumbs, full = [], []
    for row in rows:
        k = int(row[0])
        png = directory / f"mode_{k}.png"
        uri = _data_uri(png, THUMBNAIL_WIDTH, thumbnails.get(png.name))
        if uri is None:
            thumbs.append('<td class="thumb">–</td>')
            continue
        caption = (
            f"Mode {k} at {float(row[1]):.2f} Hz: deformed shape coloured by displacement "
            "magnitude, undeformed outline in grey"
        )
        thumbs.append(
            f'<td class="thumb"><a href="#mode-{k}" title="{html.escape(caption)}">'
            f'<img src="{uri}" alt="mode {k}"></a></td>'
        )
        full.append(
            f'<div class="lightbox" id="mode-{k}"><a href="#modes">'
            f'<img src="{_data_uri(png)}" alt="{html.escape(caption)}"></a>'
            f"<p>{html.escape(caption)}</p></div>"
        )
    out = [f'<p class="note">{html.escape(MODES_NOTE)}</p>', _table([*header, "shape"], rows,
                                                                    thumbs)]  # fmt: skip
    if full:
        out += full
    else:
        out.append('<p class="note">No mode renderings (output.render off, or no renderer).</p>')
    return out


def _design_section(analysis: Analysis) -> list[str]:
    return [
        "<p>The sensor this report is about, as the case file describes it. Lengths in mm; "
        "x runs along the strip from the clamped root to the tip, z through the thickness; "
        "E is Young's modulus, nu Poisson's ratio, rho the density.</p>",
        _table(*report.design_rows(analysis)),
    ]


def _checks_section(analysis: Analysis) -> list[str]:
    header, rows = report.check_rows(analysis)
    return [
        f"<p>{html.escape(report.CHECKS_INTRO)}</p>",
        _table(header, rows, classes=("", "verdict")),
    ]


def _sensitivity_section(analysis: Analysis) -> list[str]:
    out = [f"<p>{html.escape(text)}</p>" for text in report.sensitivity_statement(analysis)]
    out += [
        _table(*report.sensitivity_rows(analysis)),
        f'<p class="note">{html.escape(report.VARIATION_DEFINITION)}</p>',
        f'<p class="note">{html.escape(report.LINEARITY_DEFINITION)}</p>',
    ]
    return out


def html_report(
    analysis: Analysis,
    directory: str | Path,
    thumbnails: Mapping[str, Path] | None = None,
    case_sha256: str = "",
) -> str:
    """The HTML report of a run; figures are read from ``directory`` and embedded.
    ``thumbnails`` maps PNG names (``mode_1.png``) to their thumbnails, where made
    already (:func:`fem.render.thumbnail_png`, THUMBNAIL_WIDTH wide); the others are
    made here. ``case_sha256`` (the case's hash, as in summary.json) is shown in the
    header."""
    d = Path(directory)
    case = analysis.case
    paper = reference_of(case)
    results = report.paper_results(analysis)
    title = f"jerkfem report: {case.name}"
    sections = dict(SECTIONS)
    present = {"design", "checks", "model", "modes", "closed-form", "static"}
    if getattr(analysis, "stresses", None) is not None:
        present.add("stresses")
    if analysis.harmonic is not None:
        present |= {"sensitivity", "harmonic", "table3", "calibration"}
    if analysis.transient is not None:
        sections[TRANSIENT_SECTION[0]] = TRANSIENT_SECTION[1]
        present.add(TRANSIENT_SECTION[0])
    if paper is not None:
        sections[PAPER_SECTION[0]] = PAPER_SECTION[1]
        present.add(PAPER_SECTION[0])
    nav = " ".join(
        f'<a href="#{a}">{html.escape(h)}</a>' for a, h in sections.items() if a in present
    )
    sha = case_sha256
    body: list[str] = [
        f"<h1>{html.escape(title)}</h1>",
        f'<p class="meta">jerkfem {html.escape(__version__)}; case '
        f"{html.escape(str(case.source))}{f' (sha256 {html.escape(sha[:12])}…)' if sha else ''}"
        "</p>",
        f"<nav>{nav}</nav>",
    ]

    def section(anchor: str, parts: list[str]) -> None:
        body.append(f'<h2 id="{anchor}">{html.escape(sections[anchor])}</h2>')
        body.extend(parts)

    section("design", _design_section(analysis))
    section("checks", _checks_section(analysis))
    if analysis.harmonic is not None:
        section("sensitivity", _sensitivity_section(analysis))
    section("model", _model_section(analysis))
    section("modes", _modes_section(analysis, d, thumbnails or {}))
    formulas = (
        "the paper's Eq. 26 and exact Euler–Bernoulli solutions with the point mass"
        if paper is not None
        else "exact Euler–Bernoulli solutions with the point mass where the case puts it, "
        "and Rayleigh's estimate"
    )
    section(
        "closed-form",
        [
            f"<p>The first natural frequency against the beam formulas ({formulas}).</p>",
            _table(*report.frequency_rows(analysis)),
        ],
    )
    section(
        "static",
        [
            "<p>The response to a steady base acceleration of 1 G along the excitation axis: "
            "the tip's deflection and the gyroscope's rotation (its angle, not its rate), "
            "against beam theory.</p>",
            _table(*report.static_rows(analysis)),
        ],
    )
    if "stresses" in present:
        section(
            "stresses",
            [f"<p>{html.escape(report.STRESS_NOTE)}</p>", _table(*report.stress_rows(analysis))],
        )
    h = analysis.harmonic
    if h is not None:
        figure_of = " (paper Figure 12)" if paper is not None else ""
        electrical_of = " (paper Figure 13)" if paper is not None else ""
        levels_of = " (paper Fig. 11)" if paper is not None else ""
        section(
            "harmonic",
            [
                f"<p>{html.escape(report.harmonic_sentence(analysis))}</p>",
                _figure(d / "bode.png", f"Bode diagrams of S_a and S_j{figure_of}"),
                _figure(
                    d / "levels.png",
                    f"Tip deflection and angular velocity for each acceleration level{levels_of}",
                ),
                _figure(
                    d / "electrical.png",
                    f"The electrical domain: the gyroscope's output per G and per G/s, in mV"
                    f"{electrical_of}",
                ),
            ],
        )
        layout = ["<p>In the layout of the paper's Table 3.</p>"] if paper is not None else []
        probe_note = (
            "<p>Steady-state amplitudes at the probe frequencies for each excitation level: "
            "U_tip is the tip's deflection (mm), Omega the gyroscope's angular velocity "
            "(deg/s), the reading the jerk is computed from.</p>"
        )
        section("table3", [probe_note, *layout, _table(*report.probe_rows(analysis))])
        cal = h.calibration
        fit = [
            ["slope (mV/(G/s))", cal.slope_mV_per_G_s],
            ["intercept (mV)", cal.intercept_mV],
            ["slope through the origin (mV/(G/s))", cal.slope_through_origin_mV_per_G_s],
            ["R^2", cal.r_squared],
            ["linearity (% of the largest calibration output)", cal.linearity_pct],
            ["max measurable jerk (G/s)", cal.max_jerk_G_s],
            ["calibration points", cal.n_points],
        ]
        calibration_of = " (paper Fig. 14)" if paper is not None else ""
        calibration_parts = [
            _figure(
                d / "calibration.png", f"Output voltage against jerk with the fit{calibration_of}"
            ),
            "<p>The calibration points are every pair of the calibration frequencies and "
            "levels: the jerk 2 pi f a (G/s) and the gyroscope's output (mV). The line is "
            "their least-squares fit; the sensitivity to use is discussed above.</p>",
            _table(["fit", "value"], fit),
            f'<p class="note">{html.escape(report.LINEARITY_DEFINITION)}</p>',
        ]
        section("calibration", calibration_parts)
    if analysis.transient is not None:
        section(
            "transient",
            [
                f"<p>{html.escape(report.transient_sentence(analysis))}</p>",
                _figure(
                    d / "transient.png",
                    "Ground acceleration; true jerk with both estimates; their errors; "
                    "amplitude spectra with the sensor band",
                ),
                _table(*report.transient_rows(analysis)),
            ],
        )
    if paper is not None:
        paper_parts = [f"<p>{html.escape(report.reference_sentence(analysis, paper))}</p>"]
        if results is not None:
            paper_parts.append(_table(*_paper_rows(analysis, results)))
        if results is not None and h is not None:
            paper_parts.append(f"<p>{html.escape(report.sj_note(analysis, paper))}</p>")
        section("paper", paper_parts)
    return page(title, body)


def page(title: str, body: Sequence[str]) -> str:
    """A whole self-contained HTML page: the report's style inline, ``body`` (HTML)."""
    return (
        "<!DOCTYPE html>\n"
        '<html lang="en">\n<head>\n<meta charset="utf-8">\n'
        f"<title>{html.escape(title)}</title>\n<style>{_CSS}</style>\n</head>\n<body>\n"
        + "\n".join(body)
        + "\n</body>\n</html>\n"
    )
