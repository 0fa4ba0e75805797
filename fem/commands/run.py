"""``jerkfem run CASE``: everything the case asks for, written to a results directory."""

from __future__ import annotations

import contextlib
import time
from pathlib import Path

from fem import __version__
from fem.commands.common import add_case_arguments, echo


def register(sub) -> None:
    p = sub.add_parser(
        "run",
        help="run everything a case asks for and write the results",
        description="Build the model, solve modes (and the harmonic sweep when the case has "
        "one), and write summary.json, CSV tables, VTU files, figures and a report.",
    )
    add_case_arguments(p)
    p.add_argument(
        "--out", type=Path, default=None, help="results directory (default: results/<case name>/)"
    )
    p.add_argument(
        "--force",
        action="store_true",
        help="run even when the memory estimate says the factorization will not fit",
    )
    p.set_defaults(func=run, fast_exit=True)


def run(args) -> int:
    t0 = time.perf_counter()
    from fem.case import case_hash, load_case

    case = load_case(args.case, args.overrides)
    sha = case_hash(args.case, args.overrides)
    stages = {"load case": time.perf_counter() - t0}
    from fem.io.figures import FigureDrawing
    from fem.io.renders import ModeRenderings
    from fem.io.staging import staged_directory, writing

    out = args.out if args.out is not None else Path("results") / case.name
    # the destination is checked (and the staging directory made) before any work; the
    # renderer worker imports pyvista and opens its OpenGL context, the figure worker
    # imports matplotlib, while we solve; leaving the blocks (an error, Ctrl-C, SIGTERM)
    # ends the workers and removes the staging. On success the workers end only after
    # the staging has replaced the destination: until then a worker removes the staging
    # if this process is killed (SIGKILL), which one that had ended already could not
    after_exchange = contextlib.ExitStack()
    with after_exchange, staged_directory(out, "run") as stage, contextlib.ExitStack() as stack:
        echo(f"jerkfem {__version__}: {case.name} ({case.mesh.element}) -> {out}/")
        renderings = stack.enter_context(
            ModeRenderings.start(case, echo, cleanup=stage) or contextlib.nullcontext()
        )
        figures = stack.enter_context(
            FigureDrawing.start(case, echo, cleanup=stage, renderings=renderings)
            or contextlib.nullcontext()
        )
        from fem.io.outputs import write_outputs
        from fem.pipeline import analyse

        analysis = analyse(case, echo=echo, force=args.force, warn=lambda m: echo(f"warning: {m}"))
        with writing(out):  # disk full, permissions: one sentence, exit 74 or 73
            write_outputs(
                analysis, stage, sha, echo=echo, renderings=renderings, timings=stages,
                figures=figures,
            )  # fmt: skip
        after_exchange.enter_context(stack.pop_all())
    from fem.io.report import terminal_summary

    print(terminal_summary(analysis))
    print(f"results in {out}/ ({time.perf_counter() - t0:.1f} s)")
    return 0
