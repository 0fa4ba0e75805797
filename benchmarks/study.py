"""Benchmark: design studies (issue 17 part 2), jerkfem against CalculiX on the same designs.

Run from the repository root::

    .venv/bin/python benchmarks/study.py [--workers 2] [--designs 18] [--ccx-designs 6]
        [--mesh-size "1 mm"] [--json FILE]

The designs are cases/table1.yaml's (the paper's 18 strips, the 5 g gyroscope 5 mm from
the tip), hex20 at the paper's 1 mm mesh. Printed, side by side in one run (the machine
may be loaded: read the ratios):

1. ``jerkfem study cases/table1.yaml`` as a user runs it (a fresh process: start-up,
   the local cluster of ``--workers`` processes, 18 designs x beam + hex20 + formulas,
   the files): wall time and designs per minute; and the same designs on a warm cluster.
2. Per design, hex20 f1 + band S_j + max jerk (``fem.study.evaluate_keys``, warm, in
   this process) against CalculiX on the same mesh (the deck of benchmarks/peers.py):
   ``*FREQUENCY`` with one mode (what f1 needs), and ``*FREQUENCY`` + a 1 G ``*STATIC``
   step (what f1 and S_j need), one ``ccx`` run per design.
3. One row per optimisation, each the time per hex20 design with and without it, the
   rest unchanged: the columns only (one mode, no sweep) against the whole pipeline;
   the Lanczos start at the static deflection with 3 vectors against a random start with
   20; the symbolic factorization reused across designs of one topology (PARDISO phase
   11 once; needs ``MKL_NUM_THREADS=1``, which this script sets, as the workers have);
   warm workers (imports and numba kernels once) against a fresh process per design;
   Dask workers against one process; the clamping base condensed once per base and
   reused (fem.solve.substructure) against K factored whole, over the Table 1 designs
   in file order and grouped by ``base_key``, and over ``--base-designs`` designs of
   cases/sweep-1000.yaml that share one base (``--base-designs 0`` skips these rows).
4. One row per change to the cold command's overhead (the local cluster and the
   client), each without and with, alternately: the nanny's ``MALLOC_TRIM_THRESHOLD_``
   unset and the workers' profiler off (s per design on a warm cluster, with the
   workers' CPU seconds and page faults per design); the cluster started before the
   study loads and the client without the evaluation's imports, and the files written
   while the workers exit (a fresh process doing the command's steps, s in all).

``--before DIR --rounds N`` runs ``jerkfem study cases/table1.yaml`` of the source tree
DIR (e.g. ``git worktree add DIR main``) and of this one alternately, N times each, and
prints the medians.
"""

from __future__ import annotations

import argparse
import json
import os
import shutil
import subprocess
import sys
import tempfile
import time
from pathlib import Path

os.environ.setdefault("MKL_NUM_THREADS", "1")  # as the study's workers (symbolic reuse)
REPO = Path(__file__).resolve().parents[1]
if str(REPO) not in sys.path:
    sys.path.insert(0, str(REPO))
sys.path.insert(0, str(REPO / "benchmarks"))

KEYS = [
    "modal.frequencies_hz[0]",
    "sensitivity.S_j_band_mean_deg_s_per_G_s",
    "calibration.max_jerk_G_s",
]


def _cases(n: int, mesh_size: str, element: str = "hex20"):
    from fem.study import load_study, tasks_of
    from fem.study.placeholders import case_with

    study = load_study(REPO / "cases" / "table1.yaml")
    out = []
    for t in tasks_of(study)[:n]:
        extra = [f"mesh.element={element}", f"mesh.size={mesh_size}"]
        out.append(case_with(study.base_raw, list(t.overrides) + extra))
    return out


def _sweep_cases(n: int, mesh_size: str):
    """The first ``n`` designs of cases/sweep-1000.yaml (4 masses per strip: one
    topology per strip)."""
    from fem.study import load_study, tasks_of
    from fem.study.placeholders import case_with

    study = load_study(REPO / "cases" / "sweep-1000.yaml")
    return [
        case_with(study.base_raw, list(t.overrides) + [f"mesh.size={mesh_size}"])
        for t in tasks_of(study)[:n]
    ]


def _per_design(fn, cases) -> float:
    t0 = time.perf_counter()
    for c in cases:
        fn(c)
    return (time.perf_counter() - t0) / len(cases)


def _lean(case):
    from fem.study import evaluate_keys

    return evaluate_keys(case, KEYS)


def _whole(case):
    from fem.pipeline import analyse
    from fem.solve.threads import single_threaded_blas

    with single_threaded_blas():
        return analyse(case)


def _ccx(case, steps: str) -> dict:
    """One ccx run of the design: ``freq1`` (one mode) or ``freq1+static``."""
    from peers import parse_ccx_dat, write_ccx_deck

    from fem.builders import build_model
    from fem.sensor import G_ACCEL

    model = build_model(case)
    with tempfile.TemporaryDirectory() as tmp:
        deck = Path(tmp) / "job.inp"
        write_ccx_deck(deck, case, model, with_ssd=False)
        text = deck.read_text().replace(
            "*FREQUENCY,SOLVER=SPOOLES,STORAGE=YES\n6\n", "*FREQUENCY,SOLVER=SPOOLES\n1\n"
        )
        if steps == "freq1+static":
            ref = model.mesh.n_nodes + 1
            text += (
                "*STEP\n*STATIC,SOLVER=SPOOLES\n*DLOAD\n"
                f"EALL,GRAV,{G_ACCEL},0.,0.,-1.\n*CLOAD\n"
                f"{ref},3,{-case.point_mass.mass * G_ACCEL:.9e}\n"
                "*NODE PRINT,NSET=NOUT\nU\n*END STEP\n"
            )
        deck.write_text(text)
        env = dict(os.environ, OMP_NUM_THREADS="1", CCX_NPROC_EQUATION_SOLVER="1")
        t0 = time.perf_counter()
        p = subprocess.run(["ccx", "-i", "job"], cwd=tmp, capture_output=True, text=True, env=env)
        wall = time.perf_counter() - t0
        dat = Path(tmp, "job.dat")
        if p.returncode != 0 or not dat.exists():
            return {"error": (p.stdout + p.stderr).strip().splitlines()[-1:]}
        freqs = parse_ccx_dat(dat.read_text(), 1)["freqs_hz"]
    return {"wall_s": wall, "f1_hz": freqs[0] if freqs else None}


def _cold_design(case_overrides: list[str]) -> float:
    """Wall time of one design in a fresh Python process (imports, kernels, the design)."""
    code = (
        "import sys, time; t0 = time.perf_counter()\n"
        "from fem.study import load_study, tasks_of\n"
        "from fem.study.placeholders import case_with\n"
        "from fem.study import evaluate_keys\n"
        f"s = load_study({str(REPO / 'cases' / 'table1.yaml')!r})\n"
        f"c = case_with(s.base_raw, {case_overrides!r})\n"
        f"evaluate_keys(c, {KEYS!r})\n"
        "print(time.perf_counter() - t0)\n"
    )
    env = dict(os.environ, PYTHONPATH=str(REPO))
    t0 = time.perf_counter()
    subprocess.run(
        [sys.executable, "-c", code],
        env=env,
        check=True,
        capture_output=True,
        cwd=tempfile.gettempdir(),
    )  # not the cwd's fem: `-c` puts it first
    return time.perf_counter() - t0


def _cli_study(workers: int, mesh_size: str, source: Path = REPO) -> float:
    """``jerkfem study cases/table1.yaml`` in a fresh process, as a user runs it, with
    the jerkfem of ``source`` (a source tree: this one, or ``--before``'s)."""
    with tempfile.TemporaryDirectory() as tmp:
        env = dict(os.environ, PYTHONPATH=str(source), MPLBACKEND="Agg")
        # `-m fem.cli`: the program itself, as the console script runs it (fem/cli.py's
        # start-up settings apply); the cwd, first on sys.path, holds no fem package
        cmd = [sys.executable, "-m", "fem.cli",
               "study", str(REPO / "cases" / "table1.yaml"), "--out", f"{tmp}/out",
               "--workers", str(workers), "--no-progress"]  # fmt: skip
        if mesh_size != "1 mm":
            study = REPO / "cases" / "table1.yaml"
            text = study.read_text().replace(
                "output: {vtu: false, plots: false}",
                f"output: {{vtu: false, plots: false}}\n  mesh.size: {mesh_size}",
            )
            (Path(tmp) / "l35.yaml").write_text((REPO / "cases" / "l35.yaml").read_text())
            (Path(tmp) / "table1.yaml").write_text(text)
            cmd[4] = f"{tmp}/table1.yaml"  # the study file
        t0 = time.perf_counter()
        subprocess.run(cmd, env=env, check=True, capture_output=True, cwd=tmp)
        return time.perf_counter() - t0


def _usage() -> tuple[float, int]:
    """CPU seconds (user + sys) and minor page faults of this process so far."""
    import resource

    r = resource.getrusage(resource.RUSAGE_SELF)
    return r.ru_utime + r.ru_stime, r.ru_minflt


def _on_cluster(workers: int, config: dict, study, warm_study) -> tuple[float, float, float]:
    """(wall s, workers' CPU s, workers' page faults) per design of ``study`` on a new
    local cluster with the Dask ``config``, after ``warm_study`` warmed its workers."""
    from dask.distributed import Client

    from fem.study import local_cluster, run_dask

    environ = dict(os.environ)  # a nanny writes its pre-spawn-environ into it
    cluster = local_cluster(workers, config)
    client = Client(cluster)
    try:
        run_dask(warm_study, client=client)
        before = client.run(_usage)
        t0 = time.perf_counter()
        run_dask(study, client=client)
        wall = time.perf_counter() - t0
        after = client.run(_usage)
    finally:
        client.close()
        cluster.close()
        os.environ.clear()
        os.environ.update(environ)
    n = len(study.designs)
    cpu = sum(after[w][0] - before[w][0] for w in after) / n
    faults = sum(after[w][1] - before[w][1] for w in after) / n
    return wall / n, cpu, faults


COLD_STEPS = """
import pathlib, sys, time
t0 = time.perf_counter()
early, behind = {early}, {behind}
import fem.study.runners
if not {forkserver}:  # Dask's default: each worker a spawned interpreter
    fem.study.runners.start_worker_forkserver = lambda: False
from fem.study.runners import LocalStart
if not early:
    import fem.study.evaluation  # what the client imported before LocalStart
from fem.study import load_study, run_dask, write_study
cluster = LocalStart({workers}) if early else None
study = load_study({study!r})
cluster = cluster or LocalStart({workers})
rows = run_dask(study, client=cluster.client())
cluster.close(wait=not behind)
write_study(pathlib.Path({out!r}), study, rows)
cluster.close()
"""


def _cold_steps(workers: int, early: bool, behind: bool, forkserver: bool = True) -> float:
    """Wall time of a fresh process doing ``jerkfem study cases/table1.yaml``'s steps
    (start the cluster, load the study, run it, close, write the files), with the
    cluster started before the study loads or after (``early``), the files written
    while the cluster closes or after (``behind``), and the workers forked from the
    preloaded fork server or spawned (``forkserver``), until its output pipes close."""
    with tempfile.TemporaryDirectory() as tmp:
        code = COLD_STEPS.format(early=early, behind=behind, workers=workers,
                                 forkserver=forkserver,
                                 study=str(REPO / "cases" / "table1.yaml"), out=tmp)  # fmt: skip
        env = dict(os.environ, PYTHONPATH=str(REPO), MPLBACKEND="Agg")
        env.setdefault("NUMPY_MADVISE_HUGEPAGE", "0")  # as the jerkfem command (fem/cli.py)
        t0 = time.perf_counter()
        subprocess.run(
            [sys.executable, "-c", code], env=env, check=True, capture_output=True, cwd=tmp
        )
        return time.perf_counter() - t0


def ab(without, with_, rounds: int = 2) -> tuple[float, float]:
    """The smallest of ``rounds`` alternating calls of each (without, with, without,
    with, ...): a load change on the machine hits both sides."""
    a, b = [], []
    for _ in range(rounds):
        a.append(without())
        b.append(with_())
    return min(a), min(b)


def _one_base(n: int, mesh_size: str) -> list:
    """The first ``n`` designs of cases/sweep-1000.yaml that share the first design's
    clamping base (its lengths and masses: 40 designs)."""
    from fem.solve.substructure import base_key
    from fem.study import load_study, tasks_of
    from fem.study.placeholders import case_with

    sweep = load_study(REPO / "cases" / "sweep-1000.yaml")
    first = None
    same_base = []
    for t in tasks_of(sweep):
        c = case_with(sweep.base_raw, list(t.overrides) + [f"mesh.size={mesh_size}"])
        first = first or base_key(c)
        if base_key(c) == first:
            same_base.append(c)
        if len(same_base) == n:
            break
    return same_base


def _base_rows(cases, args, ab, lean_on) -> dict:
    """The condensed base (fem.solve.substructure) against K factored whole, per hex20
    design: Table 1 in file order (a new base every design: each is condensed when seen
    again), the same designs grouped by ``base_key`` (what a runner should do), and
    designs of sweep-1000 that share one base."""
    from fem.solve.substructure import base_key
    from fem.study.lean import WARM

    out = {}
    grouped = sorted(cases, key=base_key)
    for name, cs in (("file order", cases), ("grouped by base_key", grouped)):
        plain, condensed = ab(lean_on(cs, condense_base=False), lean_on(cs))
        stats = f"{WARM.bases.builds} bases condensed, {WARM.bases.hits} reused"
        print(_row(f"base condensed: table1 {name}", plain, condensed,
                   f"({len(cs)} designs, {stats})"), flush=True)  # fmt: skip
        out[f"base_{name.split()[0]}_s"] = (plain, condensed)
    same_base = _one_base(args.base_designs, args.mesh_size)
    plain, condensed = ab(lean_on(same_base, condense_base=False), lean_on(same_base))
    mb = WARM.bases.nbytes / 2**20 / max(len(WARM.bases.bases), 1)
    print(_row("base condensed: sweep-1000 designs of one base", plain, condensed,
               f"({len(same_base)} designs, {WARM.bases.builds} condensed, {mb:.0f} MiB "
               "per base kept)"), flush=True)  # fmt: skip
    out["base_sweep_s"] = (plain, condensed)
    out["base_mib"] = mb
    return out


def _row(name: str, without: float, with_: float, note: str = "") -> str:
    return f"{name:<52} {without:>9.3f} {with_:>9.3f} {without / with_:>7.2f}x  {note}"


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--workers", type=int, default=2)
    ap.add_argument("--designs", type=int, default=18, help="Table 1 designs in part 1-2")
    ap.add_argument("--ccx-designs", type=int, default=6, help="designs ccx runs (first N)")
    ap.add_argument("--mesh-size", default="1 mm")
    ap.add_argument("--json", type=Path, default=None)
    ap.add_argument(
        "--base-designs", type=int, default=12,
        help="sweep-1000 designs of one base for the condensed-base row (0: no base rows)",
    )  # fmt: skip
    ap.add_argument(
        "--before", type=Path, default=None, metavar="DIR",
        help="a source tree of jerkfem before this work (git archive 4d884e0 | tar -x -C "
        "DIR): its `jerkfem study cases/table1.yaml` runs side by side",
    )  # fmt: skip
    ap.add_argument("--rounds", type=int, default=5, help="alternating runs with --before")
    ap.add_argument("--parts", default="12345", help="which parts to run (default 12345)")
    ap.add_argument("--sweep-designs", type=int, default=40,
                    help="sweep-1000 designs of one base in part 5")  # fmt: skip
    args = ap.parse_args(argv)
    from dask.distributed import Client

    from fem.study import load_study, local_cluster, parse_study, run_dask
    from fem.study.lean import WARM

    results: dict = {"cores": os.cpu_count(), "load_avg_start": os.getloadavg()[0]}
    print(f"# jerkfem design studies: {os.cpu_count()} cores, load {os.getloadavg()[0]:.1f}, "
          f"{args.workers} workers, hex20 mesh.size {args.mesh_size}", flush=True)  # fmt: skip

    n_t1 = len(load_study(REPO / "cases" / "table1.yaml").designs)
    table1 = load_study(REPO / "cases" / "table1.yaml")
    raw = {"name": "bench", "base": str(table1.base_path), "methods": list(table1.methods),
           "designs": [d.settings for d in table1.designs[: args.designs]],
           "overrides": {**table1.common, "mesh.size": args.mesh_size}}  # fmt: skip
    study = parse_study(raw)

    n = len(study.designs)
    if "1" in args.parts:
        # 1. the command as a user runs it, and the same designs on a warm cluster
        cli = _cli_study(args.workers, args.mesh_size)
        print(f"jerkfem study cases/table1.yaml (fresh process, {n_t1} designs x beam+hex20+"
              f"formulas): {cli:.1f} s, {60 * n_t1 / cli:.0f} designs per minute",
              flush=True)  # fmt: skip

        cluster = local_cluster(args.workers)
        client = Client(cluster)
        try:
            run_dask(study, client=client)  # warm: imports, kernels, a first design each
            t0 = time.perf_counter()
            run_dask(study, client=client)
            warm = time.perf_counter() - t0
        finally:
            client.close()
            cluster.close()
        print(f"the same {n} designs on a warm cluster: {warm:.1f} s, {60 * n / warm:.0f} designs "
              "per minute", flush=True)  # fmt: skip
        results["cli_s"], results["warm_cluster_s"], results["designs"] = cli, warm, n
        if args.before is not None:
            import statistics

            _cli_study(args.workers, "2.5 mm", args.before)  # its numba kernels compile once
            befores, nows = [], []
            for _ in range(args.rounds):
                befores.append(_cli_study(args.workers, args.mesh_size, args.before))
                nows.append(_cli_study(args.workers, args.mesh_size))
            before, cli_again = statistics.median(befores), statistics.median(nows)
            print(f"before this work (--before {args.before}), median of {args.rounds} "
                  f"alternating runs: {before:.1f} s, {60 * n_t1 / before:.0f} designs per "
                  f"minute; this tree {cli_again:.1f} s, {60 * n_t1 / cli_again:.0f} per minute: "
                  f"{before / cli_again:.2f}x (before {', '.join(f'{t:.1f}' for t in befores)}; "
                  f"this {', '.join(f'{t:.1f}' for t in nows)})", flush=True)  # fmt: skip
            results.update(before_cli_s=before, cli_again_s=cli_again, before_runs_s=befores,
                           cli_runs_s=nows)  # fmt: skip

    cases = _cases(args.designs, args.mesh_size)
    if "2" in args.parts:
        # 2. per design against CalculiX
        _lean(cases[0])  # warm
        lean_s = _per_design(_lean, cases)
        print(f"\nper hex20 design (f1, band S_j, max jerk), warm, one process: {lean_s:.3f} s")
        if shutil.which("ccx"):
            sub = cases[: args.ccx_designs]
            mine = _per_design(_lean, sub)
            for steps in ("freq1", "freq1+static"):
                runs = [_ccx(c, steps) for c in sub]
                ok = [r for r in runs if "wall_s" in r]
                ccx_s = sum(r["wall_s"] for r in ok) / max(len(ok), 1)
                f1_ours = [_lean(c)["modal.frequencies_hz[0]"] for c in sub[: len(ok)]]
                worst = max(abs(r["f1_hz"] / f - 1) for r, f in zip(ok, f1_ours, strict=False))
                print(f"CalculiX *{steps.upper()} per design ({len(ok)} designs, 1 thread): "
                      f"{ccx_s:.3f} s against jerkfem {mine:.3f} s: {ccx_s / mine:.1f}x; f1 "
                      f"agrees to {worst:.1e}", flush=True)  # fmt: skip
                results[f"ccx_{steps}_s"] = ccx_s
            results["jerkfem_ccx_subset_s"] = mine
        else:
            print("ccx not found (apt install calculix-ccx): no CalculiX rows")

    if "5" in args.parts:
        # 5. a designer's large study: the designs of cases/sweep-1000.yaml that share one
        # clamping base (its 10 lengths x 4 masses), as one worker runs them in a row (the
        # base condensed once, the symbolic factorization reused across masses; the
        # condensing included), against CalculiX on designs spread over them
        same_base = _one_base(args.sweep_designs, args.mesh_size)
        _lean(cases[0])  # kernels warm, on a design of another base
        WARM.factors.clear()
        WARM.bases.clear()
        lean_s = _per_design(_lean, same_base)
        built, hits = WARM.bases.builds, WARM.bases.hits
        print(f"\nper hex20 design of one base of sweep-1000 ({len(same_base)} designs in a row, "
              f"{built} base condensed, {hits} reused), warm, one process: {lean_s:.3f} s",
              flush=True)  # fmt: skip
        results.update(sweep_designs=len(same_base), sweep_lean_s=lean_s)
        if shutil.which("ccx"):
            step = max(len(same_base) // max(args.ccx_designs, 1), 1)
            picks = range(0, len(same_base), step)[: args.ccx_designs]
            sub = [same_base[i] for i in picks]
            runs = [_ccx(c, "freq1") for c in sub]
            ok = [(r, c) for r, c in zip(runs, sub, strict=True) if "wall_s" in r]
            ccx_s = sum(r["wall_s"] for r, _ in ok) / max(len(ok), 1)
            worst = max(abs(r["f1_hz"] / _lean(c)["modal.frequencies_hz[0]"] - 1) for r, c in ok)
            print(f"CalculiX *FREQ1 per design ({len(ok)} of them, 1 thread): {ccx_s:.3f} s "
                  f"against jerkfem {lean_s:.3f} s: {ccx_s / lean_s:.1f}x; f1 agrees to "
                  f"{worst:.1e}", flush=True)  # fmt: skip
            results["sweep_ccx_freq1_s"] = ccx_s

    if "3" in args.parts:
        # 3. one row per optimisation: seconds per hex20 design without / with it, measured
        # alternately (without, with, without, with; the smaller of each) so that a load
        # change on the machine hits both sides
        from fem.solve.linalg import STATS
        from fem.study import run_serial, tasks_of

        print(f"\n{'optimisation (s per hex20 design)':<52} {'without':>9} {'with':>9} {'gain':>8}")
        k = min(args.designs, 6)

        def lean_on(cs, **switches):
            def run() -> float:
                saved = {name: getattr(WARM, name) for name in switches}
                for name, value in switches.items():
                    setattr(WARM, name, value)
                WARM.factors.clear()
                WARM.bases.clear()
                try:
                    return _per_design(_lean, cs)
                finally:
                    for name, value in saved.items():
                        setattr(WARM, name, value)

            return run

        whole, lean = ab(lambda: _per_design(_whole, cases[:k]), lean_on(cases[:k]))
        print(_row("columns only: 1 mode, no sweep (vs whole pipeline)", whole, lean), flush=True)
        random_start, lean2 = ab(lean_on(cases[:k], static_start=False), lean_on(cases[:k]))
        print(
            _row("Lanczos from the static deflection, 3 vectors", random_start, lean2), flush=True
        )
        same = _sweep_cases(8, args.mesh_size)  # two strips x four masses
        before_reuse = STATS.counts.get("pardiso numeric only", 0)
        fresh, reused = ab(lean_on(same, reuse_symbolic=False), lean_on(same))
        hits = STATS.counts.get("pardiso numeric only", 0) - before_reuse
        print(_row("symbolic factorization reused (same topology)", fresh, reused,
                   f"(sweep-1000 designs 1-8, 2 strips x 4 masses: {hits} numeric-only "
                   "factorizations)"), flush=True)  # fmt: skip
        extra = ["mesh.element=hex20", f"mesh.size={args.mesh_size}"]
        overrides = list(tasks_of(table1)[0].overrides) + extra
        cold, warm1 = ab(lambda: _cold_design(overrides), lean_on(cases[:1]))
        print(
            _row("warm worker (imports, kernels once) vs a process each", cold, warm1), flush=True
        )
        if args.base_designs:
            results.update(_base_rows(cases, args, ab, lean_on))
        cluster = local_cluster(args.workers)
        client = Client(cluster)
        try:
            run_dask(study, client=client)

            def timed(fn):
                def run() -> float:
                    t0 = time.perf_counter()
                    fn()
                    return (time.perf_counter() - t0) / n

                return run

            serial_s, dask_s = ab(timed(lambda: run_serial(study)),
                                  timed(lambda: run_dask(study, client=client)))  # fmt: skip
        finally:
            client.close()
            cluster.close()
        print(_row(f"{args.workers} Dask workers vs one process ({n} designs, beam+hex20+formulas)",
                   serial_s, dask_s), flush=True)  # fmt: skip

        results.update(whole_s=whole, lean_s=lean, random_start_s=random_start,
                       no_reuse_s=fresh, reuse_s=reused, reuse_hits=hits, cold_s=cold,
                       serial_s=serial_s, dask_s=dask_s)  # fmt: skip
    if "4" in args.parts:
        # 4. the cold command's overhead: the local cluster's settings (a new cluster each,
        # warmed by two designs, then the designs timed), the client's order of steps
        from fem.study.runners import LOCAL_CLUSTER_CONFIG

        print(f"\n{'the cold command (s per design on a warm cluster)':<52} {'without':>9} "
              f"{'with':>9} {'gain':>8}")  # fmt: skip
        warm_study = parse_study({**raw, "designs": raw["designs"][:2]})
        trim_key = "distributed.nanny.pre-spawn-environ.MALLOC_TRIM_THRESHOLD_"
        trim = {**LOCAL_CLUSTER_CONFIG, trim_key: 65536}  # the nanny's default
        profiled = {**LOCAL_CLUSTER_CONFIG, "distributed.worker.profile.enabled": True}
        for name, without_config in [
            ("nanny's MALLOC_TRIM_THRESHOLD_=65536 unset", trim),
            ("workers' statistical profiler off", profiled),
        ]:
            runs: dict[str, list] = {"without": [], "with": []}
            for _ in range(2):
                runs["without"].append(_on_cluster(args.workers, without_config, study, warm_study))
                runs["with"].append(
                    _on_cluster(args.workers, LOCAL_CLUSTER_CONFIG, study, warm_study)
                )
            a, b = (min(runs[k]) for k in ("without", "with"))
            print(_row(name, a[0], b[0], f"(workers' CPU {a[1]:.3f} -> {b[1]:.3f} s, page faults "
                       f"{a[2]:.0f} -> {b[2]:.0f} per design)"), flush=True)  # fmt: skip
            results[f"cluster {name}"] = {"without": a, "with": b}
        print(f"{'the cold command in a fresh process (s in all)':<52}")
        late, early = ab(lambda: _cold_steps(args.workers, False, True),
                         lambda: _cold_steps(args.workers, True, True))  # fmt: skip
        print(_row("cluster started first, client without evaluation", late, early,
                   "(its workers start while the study loads)"), flush=True)  # fmt: skip
        after_close, behind = ab(lambda: _cold_steps(args.workers, True, False),
                                 lambda: _cold_steps(args.workers, True, True))  # fmt: skip
        print(_row("files written while the workers exit", after_close, behind), flush=True)
        spawned, forked = ab(lambda: _cold_steps(args.workers, True, True, forkserver=False),
                             lambda: _cold_steps(args.workers, True, True))  # fmt: skip
        print(_row("workers forked from a preloaded fork server", spawned, forked,
                   "(against spawned: imports once, on the other core)"), flush=True)  # fmt: skip
        results.update(cold_late_s=late, cold_early_s=early, cold_close_first_s=after_close,
                       cold_close_behind_s=behind, cold_spawned_s=spawned,
                       cold_forked_s=forked)  # fmt: skip
    results["load_avg_end"] = os.getloadavg()[0]
    print(f"\nload average at the end: {os.getloadavg()[0]:.1f}")
    if args.json:
        args.json.write_text(json.dumps(results, indent=2) + "\n", encoding="utf-8")
    return 0


if __name__ == "__main__":
    sys.exit(main())
