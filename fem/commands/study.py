"""``jerkfem study STUDY``: run a design study (many case variants) as Dask tasks."""

from __future__ import annotations

import json
import logging
import time
from concurrent.futures import ThreadPoolExecutor, wait
from pathlib import Path

from fem.commands.common import echo


def register(sub) -> None:
    p = sub.add_parser(
        "study",
        help="run a design study: beam, 3D and closed-form f1 and S_j for many designs",
        description="Expand a study file (a grid or a list of case variants of one base "
        "case), run every design by the beam model, the 3D model and the closed forms, and "
        "write study.csv, study.md, f1.png and tradeoff.png (S_j vs f1). Each design is "
        "evaluated for its columns only (one mode, one factorization, one static solve). "
        "Designs run as Dask tasks on a local cluster (one worker process per core) or on "
        "the cluster given by --scheduler; finished rows go to OUT.partial.jsonl meanwhile.",
    )
    p.add_argument("study", type=Path, help="study file (YAML)")
    p.add_argument(
        "--out", type=Path, default=None,
        help="results directory (default: the study's output key, else results/<name>/)",
    )  # fmt: skip
    p.add_argument(
        "--scheduler", default=None, metavar="ADDRESS",
        help="address of a running Dask scheduler, e.g. tcp://host:8786 (default: start a "
        "local cluster)",
    )  # fmt: skip
    p.add_argument("--serial", action="store_true", help="run in this process, no Dask")
    p.add_argument(
        "--workers", type=int, default=None, metavar="N",
        help="worker processes of the local cluster (default: one per core)",
    )  # fmt: skip
    p.add_argument(
        "--no-progress", action="store_true",
        help="no progress (default: a bar on a terminal, otherwise a line every 10 s)",
    )  # fmt: skip
    p.set_defaults(func=run, fast_exit=True)  # the cluster is closed by then (run)


def run(args) -> int:
    from fem.errors import CaseError

    t0 = time.perf_counter()
    if args.serial and args.scheduler:
        raise CaseError("--scheduler", "cannot be combined with --serial; drop one of them.")
    if args.workers is not None and args.workers < 1:
        raise CaseError("--workers", f"must be at least 1, got {args.workers}.")
    cluster = None
    if not args.serial and not args.scheduler:
        from fem.study.runners import LocalStart

        cluster = LocalStart(args.workers)  # its workers start while the study loads
    try:
        return _study(args, t0, cluster)
    except BaseException:
        # an interrupt, a signal to the group (which ends the workers too) or an error:
        # the command says it in one line; what Dask logs while its cluster closes with
        # workers gone (the scheduler's cancelled streams) is not news
        logging.getLogger("distributed").setLevel(logging.CRITICAL)
        raise
    finally:
        if cluster is not None:
            cluster.close()


def _study(args, t0: float, cluster) -> int:
    from fem.io.staging import staged_directory, writing
    from fem.study import load_study, run_dask, run_serial, write_study
    from fem.study.outputs import warm_up_figures

    study = load_study(args.study)
    out = args.out or study.output or Path("results") / study.name
    where = (
        "serially" if args.serial else f"on {args.scheduler}" if args.scheduler else
        "on a local Dask cluster"
    )  # fmt: skip
    echo(
        f"study {study.name}: {len(study.designs)} designs x [{', '.join(study.methods)}] "
        f"{where} -> {out}/"
    )
    progress = not args.no_progress
    figures_thread = ThreadPoolExecutor(1, thread_name_prefix="jerkfem-study-figures")
    with staged_directory(out, "study") as stage, figures_thread:  # destination checked first
        partial = Path(out).parent / f"{Path(out).name}.partial.jsonl"
        echo(f"  rows are appended to {partial} as designs finish (removed at the end)")
        with writing(partial, "--out"), open(partial, "w", encoding="utf-8") as sink:

            def on_row(row: dict) -> None:
                sink.write(json.dumps(row, default=str) + "\n")
                sink.flush()

            try:
                if args.serial:
                    rows = run_serial(study, progress=progress, on_row=on_row)
                else:  # this process waits for the workers: it readies the figures
                    warm_figures = figures_thread.submit(warm_up_figures)
                    client = cluster.client() if cluster is not None else None
                    rows = run_dask(study, args.scheduler, args.workers, progress,
                                    client=client, on_row=on_row)  # fmt: skip
                    wait([warm_figures])  # its failure, if any, is write_study's to say
            except BaseException:  # Ctrl-C, SIGTERM, a lost scheduler: keep what is done
                sink.flush()
                echo(f"  the designs finished so far are in {partial} (one JSON row a line)")
                raise
        if cluster is not None:
            cluster.close(wait=False)  # the workers exit while the files are written
        elapsed = time.perf_counter() - t0
        with writing(out):
            write_study(stage, study, rows, elapsed)
    partial.unlink(missing_ok=True)
    print((Path(out) / "study.md").read_text(encoding="utf-8"))
    failed = [r for r in rows if r.get("error")]
    for r in failed:
        echo(f"  design {r['design']} ({r['label']}): {r['error']}")
    echo(
        f"{len(rows) - len(failed)} of {len(rows)} designs ran without error; results in "
        f"{out}/ ({elapsed:.1f} s)"
    )
    return 0
