"""``jerkfem transient CASE RECORD...``: one case under many ground-motion records, one
modal solve and harmonic sweep for all, one row per record."""

from __future__ import annotations

import dataclasses
import time
from pathlib import Path

from fem import __version__
from fem.commands.common import add_case_arguments, echo


def register(sub) -> None:
    p = sub.add_parser(
        "transient",
        help="run a case under several ground-motion records (one row per record)",
        description="Solve the case's modes and harmonic sweep once, then run the transient "
        "analysis (the case's transient section, or its defaults) under each record, and "
        "write transients.csv (one row per record), summary.json and one "
        "transient-N.csv per record.",
    )
    add_case_arguments(p)
    p.add_argument("records", nargs="+", type=Path, metavar="RECORD",
                   help="record files (CSV, PEER .AT2 or any format ObsPy reads)")  # fmt: skip
    p.add_argument("--component", default=None,
                   help="the trace of multi-trace files (default: the case's)")  # fmt: skip
    p.add_argument(
        "--out", type=Path, default=None,
        help="results directory (default: results/<case name>-transient/)",
    )  # fmt: skip
    p.add_argument("--force", action="store_true", help="skip the memory and cost guards")
    p.set_defaults(func=run)


def run(args) -> int:
    t0 = time.perf_counter()
    from fem.case import case_hash, load_case
    from fem.case.model import TransientSpec

    case = load_case(args.case, args.overrides)
    sha = case_hash(args.case, args.overrides)
    out = args.out if args.out is not None else Path("results") / f"{case.name}-transient"
    spec = case.transient or TransientSpec("", None, None, None, "modal")
    if args.component is not None:
        spec = dataclasses.replace(spec, component=args.component)
    echo(f"jerkfem {__version__}: {case.name} under {len(args.records)} record(s) -> {out}/")
    from fem.io.staging import staged_directory, writing

    with staged_directory(out, "transient") as stage:  # the destination is checked first
        with writing(out):  # disk full, permissions: one sentence, exit 74 or 73
            rows = transient_rows(case, spec, args.records, stage, args.force, sha)
    for row in rows:
        print(
            f"{row['record']}: PGA {row['peak_ground_acceleration_g']:.4g} G, peak jerk "
            f"{row['peak_jerk_G_s']:.4g} G/s, estimate {row['peak_jerk_estimate_G_s']:.4g} "
            f"G/s, error {row['jerk_rms_error_pct']:.3g}% (accelerometer "
            f"{row['accelerometer_jerk_rms_error_pct']:.3g}%)"
            + (", saturated" if row["saturated"] else "")
        )
    print(f"results in {out}/ ({time.perf_counter() - t0:.1f} s)")
    return 0


def transient_rows(case, spec, records, stage: Path, force: bool, sha: str) -> list[dict]:
    """Read every record (a bad one stops before any solve), solve once, run each record
    and write the files into ``stage``; the rows of transients.csv."""
    from fem.io.files import write_csv, write_json
    from fem.pipeline import analyse
    from fem.transient.analysis import case_transient
    from fem.transient.outputs import SUMMARY_KEYS, transient_columns, transient_summary
    from fem.transient.records import read_record

    read = [read_record(path, spec.component) for path in records]
    base = dataclasses.replace(case, transient=None)  # the modal solve and sweep, once
    analysis = analyse(base, echo=echo, force=force, warn=lambda m: echo(f"warning: {m}"))
    if analysis.harmonic is None:
        from fem.errors import CaseError

        raise CaseError(
            "harmonic",
            "jerkfem transient needs a harmonic section: the jerk estimate divides by the "
            "calibration's S_j; add harmonic: {range: [0 Hz, 300 Hz], damping: {ratio: 0.02}}.",
        )
    static_unit = analysis.static.q / analysis.static.accel
    with_spec = dataclasses.replace(case, transient=spec)
    rows, sections = [], []
    for index, (path, record) in enumerate(zip(records, read, strict=True), start=1):
        t = time.perf_counter()
        tr = case_transient(
            with_spec,
            analysis.model,
            analysis.modal,
            analysis.harmonic,
            static_unit,
            record,
            None,
            force,
        )
        echo(f"  record {index} ({path.name}): {time.perf_counter() - t:.2f} s")
        write_csv(stage / f"transient-{index}.csv", transient_columns(tr))
        section = transient_summary(tr)
        sections.append({"file": str(path), "csv": f"transient-{index}.csv", **section})
        rows.append({"record": str(path), **{key: section[key] for key in SUMMARY_KEYS}})
    write_csv(stage / "transients.csv", {key: [row[key] for row in rows] for key in rows[0]})
    write_json(
        stage / "summary.json",
        {
            "jerkfem_version": __version__,
            "case": {"name": case.name, "source": str(case.source), "sha256": sha},
            "method": spec.method,
            "records": sections,
        },
    )
    return rows
