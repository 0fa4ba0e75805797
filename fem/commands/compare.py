"""``jerkfem compare DIR1 DIR2 ...``: two or more results directories side by side.

Reads each directory's ``summary.json`` (what ``jerkfem run`` wrote) and shows the
designs, the modes, the sensitivities and the design checks as tables with one column per
directory: in the terminal, and with ``--out DIR`` also as one self-contained HTML page,
``DIR/compare.html``. A directory that is not a run's results directory is refused with
one sentence naming it (exit 2).
"""

from __future__ import annotations

import json
from pathlib import Path

from fem.commands.common import echo

MISSING = "–"
"""A cell for a quantity a directory does not have."""


def register(sub) -> None:
    p = sub.add_parser(
        "compare",
        help="show two or more results directories side by side",
        description="Compare the results of two or more runs: their designs, modes, "
        "sensitivities and design checks, one column per results directory, in the "
        "terminal and (with --out) as one HTML page.",
    )
    p.add_argument("results", nargs="+", type=Path, metavar="DIR",
                   help="results directories written by jerkfem run")  # fmt: skip
    p.add_argument("--out", type=Path, default=None, metavar="DIR",
                   help="also write compare.html into this directory")  # fmt: skip
    p.set_defaults(func=run)


def run(args) -> int:
    from fem.errors import JerkfemError

    if len(args.results) < 2:
        raise JerkfemError(
            f"jerkfem compare needs two or more results directories, got only "
            f"{str(args.results[0])!r}; name another one."
        )
    if args.out is None:
        tables = comparison(args.results)
    else:
        from fem.io.staging import staged_directory, write_text, writing

        with staged_directory(args.out, "compare") as stage:  # the destination first
            tables = comparison(args.results)
            with writing(args.out):
                write_text(stage / "compare.html", compare_html(args.results, tables))
    for heading, (header, rows) in tables:
        print(f"{heading}:")
        print(text_table(header, rows))
        print()
    if args.out is not None:
        echo(f"wrote {args.out / 'compare.html'}")
    return 0


def read_summary(directory: Path) -> dict:
    """The summary.json of a run's results directory, or one sentence naming it."""
    from fem.errors import JerkfemError
    from fem.io.staging import read_manifest

    d = Path(directory)
    if not d.is_dir():
        raise JerkfemError(
            f"{str(d)!r} is not a directory; give the results directory of a jerkfem run."
        )
    try:
        data = json.loads((d / "summary.json").read_text(encoding="utf-8"))
    except (OSError, ValueError):
        data = None
    if read_manifest(d) is None or not isinstance(data, dict) or "modal" not in data:
        raise JerkfemError(
            f"{str(d)!r} is not a jerkfem results directory (it has no summary.json and "
            "manifest of a run); give a directory that jerkfem run wrote."
        )
    return data


Table = tuple[list[str], list[list]]


def comparison(directories: list[Path]) -> list[tuple[str, Table]]:
    """The four tables (heading, (header, rows)) of the comparison."""
    summaries = [read_summary(d) for d in directories]
    header = ["", *(f"{s['case']['name']} ({d})" for s, d in zip(summaries, directories,
                                                                 strict=True))]  # fmt: skip
    return [
        ("Design", (header, _design(summaries))),
        ("Modes and static 1 G", (header, _modes(summaries))),
        ("Sensitivities", (header, _sensitivities(summaries))),
        ("Design checks", (header, _checks(summaries))),
    ]


def _merged(columns: list[list[list]]) -> list[list]:
    """Rows ``[label, value]`` of each column -> ``[label, value1, value2, ...]`` over the
    union of the labels (in order of first appearance)."""
    labels: list[str] = []
    for column in columns:
        labels += [row[0] for row in column if row[0] not in labels]
    values = [{row[0]: row[1] for row in column} for column in columns]
    return [[label, *(v.get(label, MISSING) for v in values)] for label in labels]


def _design(summaries: list[dict]) -> list[list]:
    from fem.io.design import design_table

    columns = []
    for s in summaries:
        if "design" not in s:
            columns.append([["design", "not recorded (a run of an older jerkfem)"]])
            continue
        note = s.get("harmonic", {}).get("damping")
        columns.append([[what, value] for what, value, _ in design_table(s["design"], note)[1]])
    return _merged(columns)


def _modes(summaries: list[dict]) -> list[list]:
    columns = []
    for s in summaries:
        m = s["modal"]
        rows = [[f"mode {k + 1} (Hz)", f] for k, f in enumerate(m["frequencies_hz"])]
        rows.append(["mode 1 effective mass fraction z", m["effective_mass_fraction_z"][0]])
        static = s["static_1g"]
        rows.append(["static 1 G tip deflection (mm)", static["tip_deflection_mm"]])
        if "max_von_mises_mpa" in static:  # runs that recovered stresses
            rows.append(["static 1 G largest von Mises stress (MPa)", static["max_von_mises_mpa"]])
        columns.append(rows)
    return _merged(columns)


def _sensitivities(summaries: list[dict]) -> list[list]:
    columns = []
    for s in summaries:
        sens, cal = s.get("sensitivity"), s.get("calibration")
        if sens is None or cal is None:
            columns.append([["S_j to use: band mean ((deg/s)/(G/s))", "no harmonic section"]])
            continue
        mean = sens["S_j_band_mean_deg_s_per_G_s"]
        deviation = max(sens["S_j_band_max_deg_s_per_G_s"] / mean - 1,
                        1 - sens["S_j_band_min_deg_s_per_G_s"] / mean) * 100  # fmt: skip
        lo, hi = sens["band_hz"]
        columns.append([
            ["band (Hz)", f"{lo:g}-{hi:g}"],
            ["S_j to use: band mean ((deg/s)/(G/s))", mean],
            ["S_j to use: band mean (mV/(G/s))", sens["S_j_band_mean_mV_per_G_s"]],
            ["S_j variation over the band (%)", sens["S_j_band_variation_pct"]],
            ["S_j largest deviation from the band mean (±%)", f"±{deviation:.2f}"],
            ["calibration slope through the origin (mV/(G/s))",
             cal["slope_through_origin_mV_per_G_s"]],
            ["calibration fit: slope (mV/(G/s))", cal["slope_mV_per_G_s"]],
            ["calibration fit: intercept (mV)", cal["intercept_mV"]],
            ["calibration R^2", cal["r_squared"]],
            ["linearity, % of the largest calibration output (±%)",
             f"±{cal['linearity_pct']:.2f}"],
            ["max measurable jerk (G/s)", cal["max_jerk_G_s"]],
        ])  # fmt: skip
    return _merged(columns)


def _check_cell(c: dict) -> str:
    from fem.io.numbers import number

    if c.get("value") is None:
        return c["status"]
    return f"{c['status']}: {number(c['value'], 4)} (limit {number(c['limit'], 4)} {c['unit']})"


def _checks(summaries: list[dict]) -> list[list]:
    columns = []
    for s in summaries:
        found = s.get("checks")
        if found is None:
            columns.append([["checks", "not recorded (a run of an older jerkfem)"]])
            continue
        columns.append([[c["name"], _check_cell(c)] for c in found])
    return _merged(columns)


def text_table(header: list[str], rows: list[list]) -> str:
    """A plain-text table with aligned columns (numbers at the reports' precision)."""
    from fem.io.numbers import number

    cells = [header, *([number(v) for v in row] for row in rows)]
    widths = [max(len(r[i]) for r in cells) for i in range(len(header))]
    lines = ["  ".join(c.ljust(w) for c, w in zip(r, widths, strict=True)).rstrip()
             for r in cells]  # fmt: skip
    lines.insert(1, "  ".join("-" * w for w in widths))
    return "\n".join(lines)


def compare_html(directories: list[Path], tables: list[tuple[str, Table]]) -> str:
    """One self-contained page with the comparison's tables."""
    import html

    from fem.io.html_report import page, table

    title = "jerkfem comparison: " + ", ".join(h for h in tables[0][1][0][1:])
    body = [
        f"<h1>{html.escape(title)}</h1>",
        "<p>The results of "
        + ", ".join(html.escape(str(d)) for d in directories)
        + " side by side, one column each: the design each run was made for, its natural "
        "frequencies, its sensitivities (S_j is the jerk sensitivity: jerk = gyroscope "
        "reading / S_j, with the band mean as S_j) and its design checks (pass, warn, or "
        "skipped when the run did not compute what a check needs).</p>",
    ]
    for heading, (header, rows) in tables:
        body += [f"<h2>{html.escape(heading)}</h2>", table(header, rows)]
    return page(title, body)
