"""Benchmark: design-study throughput (design points per minute), serial vs local Dask cluster.

Run from the repository root::

    .venv/bin/python benchmarks/study.py [--workers 2] [--beam-repeat 2] [--hex-designs 4]
        [--mesh-size "1 mm"] [--json FILE]

Two workloads, both Table 1 geometries (cases/table1.yaml: the 5 g mass 5 mm from the tip):

* ``beam+formulas``: the 18 designs repeated ``--beam-repeat`` times, each running the
  beam model (whole pipeline: modal, static, harmonic) and the closed forms;
* ``beam+hex20+formulas``: the first ``--hex-designs`` designs, adding the hex20 pipeline
  at ``--mesh-size`` (the paper's 1 mm by default).

Each workload runs serially in this process (``fem.study.run_serial``) and on a local
cluster of ``--workers`` single-threaded worker processes (``fem.study.run_dask``).
Both sides are warmed up first (imports and numba's cache loaded, one design per
worker), so the numbers are steady-state throughput; the cluster start-up time is
reported separately. The script also compares the two runs' rows: the beam model and
the formulas are bit-identical; hex20 rows differ in the last digits because ARPACK starts
from a random vector (``eigsh`` without ``v0`` in fem/solve/modal.py).
"""

from __future__ import annotations

import argparse
import json
import os
import sys
import time
from pathlib import Path

REPO = Path(__file__).resolve().parents[1]
if str(REPO) not in sys.path:
    sys.path.insert(0, str(REPO))


def _study(methods: list[str], n_designs: int, repeat: int, mesh_size: str):
    from fem.study import load_study, parse_study

    table1 = load_study(REPO / "cases" / "table1.yaml")
    designs = [
        {**d.settings, "label": f"{d.index}.{r}"}
        for r in range(repeat)
        for d in table1.designs[:n_designs]
    ]
    raw = {
        "name": "bench",
        "base": str(table1.base_path),
        "methods": methods,
        "designs": designs,
        "overrides": {**table1.common, "mesh.size": mesh_size},
    }
    return parse_study(raw)


def _strip_times(rows):
    return [{k: v for k, v in r.items() if not k.startswith("time_s_")} for r in rows]


def _max_rel_diff(a_rows, b_rows) -> float:
    """Largest relative difference between numeric result cells (0.0: identical)."""
    worst = 0.0
    for a, b in zip(_strip_times(a_rows), _strip_times(b_rows), strict=True):
        for k, va in a.items():
            vb = b.get(k)
            if isinstance(va, float) and isinstance(vb, float) and va != vb:
                worst = max(worst, abs(va - vb) / max(abs(va), abs(vb)))
            elif not isinstance(va, float) and va != vb:
                return float("inf")
    return worst


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--workers", type=int, default=2)
    ap.add_argument("--beam-repeat", type=int, default=2)
    ap.add_argument("--hex-designs", type=int, default=4)
    ap.add_argument("--mesh-size", default="1 mm")
    ap.add_argument("--json", type=Path, default=None)
    args = ap.parse_args(argv)

    from dask.distributed import Client

    from fem.study import local_cluster, run_dask, run_serial

    workloads = {
        "beam+formulas": _study(["beam", "formulas"], 18, args.beam_repeat, args.mesh_size),
        "beam+hex20+formulas": _study(
            ["beam", "hex20", "formulas"], args.hex_designs, 1, args.mesh_size
        ),
    }
    print(
        f"# jerkfem study throughput: {os.cpu_count()} cores, {args.workers} workers, "
        f"mesh.size {args.mesh_size}",
        flush=True,
    )
    run_serial(_study(["beam", "hex20", "formulas"], 1, 1, "2 mm"))  # warm-up: imports, JIT
    t0 = time.perf_counter()
    cluster = local_cluster(args.workers)
    client = Client(cluster)
    startup = time.perf_counter() - t0
    run_dask(_study(["beam", "hex20", "formulas"], args.workers, 1, "2 mm"), client=client)
    print(f"local cluster start-up: {startup:.1f} s", flush=True)
    results = {"cores": os.cpu_count(), "workers": args.workers, "startup_s": startup}
    header = (
        f"{'workload':<22} {'designs':>7} {'serial s':>9} {'per min':>8} "
        f"{'cluster s':>9} {'per min':>8} {'speed-up':>8}"
    )
    print(header)
    try:
        for name, study in workloads.items():
            n = len(study.designs)
            t0 = time.perf_counter()
            serial = run_serial(study)
            ts = time.perf_counter() - t0
            t0 = time.perf_counter()
            dask = run_dask(study, client=client)
            td = time.perf_counter() - t0
            diff = _max_rel_diff(serial, dask)
            errors = sum(bool(r.get("error")) for r in serial)
            print(
                f"{name:<22} {n:>7} {ts:>9.1f} {60 * n / ts:>8.1f} {td:>9.1f} "
                f"{60 * n / td:>8.1f} {ts / td:>8.2f}"
                + ("  identical rows" if diff == 0 else f"  rows differ by {diff:.1e} (relative)")
                + (f"  {errors} errors" if errors else ""),
                flush=True,
            )
            results[name] = {
                "designs": n, "serial_s": ts, "cluster_s": td, "max_rel_diff": diff,
                "serial_per_min": 60 * n / ts, "cluster_per_min": 60 * n / td,
            }  # fmt: skip
    finally:
        client.close()
        cluster.close()
    if args.json:
        args.json.write_text(json.dumps(results, indent=2) + "\n", encoding="utf-8")
    return 0


if __name__ == "__main__":
    sys.exit(main())
