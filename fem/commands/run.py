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


def print_modes(analysis) -> None:
    m = analysis.modal
    print(f"{'mode':>4}  {'frequency (Hz)':>14}  {'eff. mass z':>11}  {'eff. mass y':>11}")
    for i, f in enumerate(m.frequencies_hz):
        fz, fy = m.effective_mass_fraction[i, 2], m.effective_mass_fraction[i, 1]
        print(f"{i + 1:>4}  {f:>14.3f}  {fz:>11.4f}  {fy:>11.4f}")


def run(args) -> int:
    t0 = time.perf_counter()
    from fem.case import case_hash, load_case

    case = load_case(args.case, args.overrides)
    sha = case_hash(args.case, args.overrides)
    stages = {"load case": time.perf_counter() - t0}
    from fem.io.renders import ModeRenderings
    from fem.io.staging import staged_directory, writing

    out = args.out if args.out is not None else Path("results") / case.name
    # the destination is checked (and the staging directory made) before any work; the
    # renderer worker imports pyvista and opens its OpenGL context while we solve; leaving
    # the blocks (an error, Ctrl-C, SIGTERM) ends the worker and removes the staging
    with staged_directory(out, "run") as stage, contextlib.ExitStack() as stack:
        echo(f"jerkfem {__version__}: {case.name} ({case.mesh.element}) -> {out}/")
        renderings = stack.enter_context(
            ModeRenderings.start(case, echo, cleanup=stage) or contextlib.nullcontext()
        )
        from fem.io.outputs import write_outputs
        from fem.pipeline import analyse

        analysis = analyse(case, echo=echo, force=args.force, warn=lambda m: echo(f"warning: {m}"))
        with writing(out):  # disk full, permissions: one sentence, exit 74 or 73
            data = write_outputs(
                analysis, stage, sha, echo=echo, renderings=renderings, timings=stages
            )
    print_modes(analysis)
    s = data["static_1g"]
    print(
        f"static 1 G: tip deflection {s['tip_deflection_mm']:.5f} mm, gyroscope rotation "
        f"{s['gyro_rotation_deg']:.5f} deg"
    )
    if "sensitivity" in data:
        sj, cal = data["sensitivity"], data["calibration"]
        print(
            f"S_j in {sj['band_hz'][0]:g}-{sj['band_hz'][1]:g} Hz: "
            f"{sj['S_j_band_mean_deg_s_per_G_s']:.5f} (deg/s)/(G/s) = "
            f"{sj['S_j_band_mean_mV_per_G_s']:.4f} mV/(G/s), variation "
            f"{sj['S_j_band_variation_pct']:.2f}%; calibration slope "
            f"{cal['slope_mV_per_G_s']:.4f} mV/(G/s), R^2 {cal['r_squared']:.4f}, "
            f"max jerk {cal['max_jerk_G_s']:.0f} G/s"
        )
    print(f"results in {out}/ ({time.perf_counter() - t0:.1f} s)")
    return 0
