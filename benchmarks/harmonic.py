"""Benchmark: cost of the harmonic sweep, modal and full method (issue 4).

Run from the repository root::

    .venv/bin/python benchmarks/harmonic.py [--mesh 1mm] [--points 601]
        [--full-frequencies 3] [--backends superlu pardiso mumps]

1. **Modal sweep overhead**: on the L-35 mesh, the time of the whole harmonic stage of
   ``jerkfem run`` (``fem.pipeline.harmonic_sweep``: a ``--points`` frequency grid plus the
   clustered points, 9 acceleration levels, the sensitivity band, the calibration points
   and the full-field probes) relative to the modal solve it reuses (factorization of
   K - sigma M + six-mode eigsh). Aim: under 5 % extra.
2. **Full method**: seconds per frequency of ``fem.solve.harmonic.full_transfer`` (one
   complex symmetric factorization and solve per frequency) for each installed backend
   that handles complex symmetric matrices (CHOLMOD does not: it is never offered one).

Each backend runs in its own subprocess so that its peak memory is its own.
"""

from __future__ import annotations

import argparse
import json
import os
import resource
import subprocess
import sys
import time
from pathlib import Path
from typing import Any

import numpy as np

REPO = Path(__file__).resolve().parents[1]
if str(REPO) not in sys.path:
    sys.path.insert(0, str(REPO))

from benchmarks.peers import CASE, machine, mesh_overrides  # noqa: E402


def worker_modal(mesh: str, points: int) -> dict[str, Any]:
    import scipy.sparse as sp

    from fem.builders import build_model
    from fem.case import load_case
    from fem.model import AXES
    from fem.pipeline import harmonic_sweep
    from fem.solve.modal import factor_shifted, solve_modal
    from fem.solve.static import solve_static_shifted

    build_model(load_case(CASE, ["mesh.size=2 mm"]))  # numba warm-up
    case = load_case(CASE, [*mesh_overrides(mesh), f"harmonic.points={points}"])
    model = build_model(case)
    factor_shifted(model.K[:300, :300], sp.identity(300, format="csr"))  # library load
    t = time.perf_counter()
    lu, sigma = factor_shifted(model.K, model.M)
    t_factor = time.perf_counter() - t
    t = time.perf_counter()
    modal = solve_modal(
        model.K, model.M, 6, model.influence, model.total_mass, sigma, "auto", 1e-12, lu
    )
    t_eig = time.perf_counter() - t
    load = -model.influence[:, AXES["z"]]
    t = time.perf_counter()
    static = solve_static_shifted(model.K, load, lu)
    t_static = time.perf_counter() - t
    t = time.perf_counter()
    h = harmonic_sweep(case, model, modal, load, static, False)
    t_h = time.perf_counter() - t
    return {
        "n_dofs": model.n_dofs, "backend": lu.backend, "factor_s": t_factor, "eigsh_s": t_eig,
        "static_s": t_static, "harmonic_s": t_h, "n_freq": int(h.freq_hz.size),
        "n_levels": int(h.levels.size), "peak_rss_mb": _rss(),
    }  # fmt: skip


def worker_full(mesh: str, backend: str, n_freq: int) -> dict[str, Any]:
    import scipy.sparse as sp

    from fem.builders import build_model
    from fem.case import load_case
    from fem.model import AXES
    from fem.solve.harmonic import DampingModel, full_transfer

    case = load_case(CASE, mesh_overrides(mesh))
    model = build_model(case)
    load = -model.influence[:, AXES["z"]]
    R = sp.vstack([model.readouts["tip_uz"], model.readouts["gyro_ry"]]).tocsr()
    freqs = np.linspace(20.0, 280.0, n_freq)
    t = time.perf_counter()
    resp = full_transfer(model.K, model.M, load, freqs, DampingModel("ratio", ratio=0.02), R,
                         backend=backend)  # fmt: skip
    wall = time.perf_counter() - t
    tip = float(abs(resp[0, 0]) * 9.80665e3)
    return {"n_dofs": model.n_dofs, "s_per_freq": wall / n_freq, "n_freq": n_freq,
            "tip_mm_per_g_20hz": tip, "peak_rss_mb": _rss()}  # fmt: skip


def _rss() -> float:
    return resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024.0


def call(spec: dict[str, Any]) -> dict[str, Any]:
    p = subprocess.run([sys.executable, __file__, "--worker", json.dumps(spec)],
                       capture_output=True, text=True)  # fmt: skip
    for line in reversed(p.stdout.splitlines()):
        if line.startswith("RESULT "):
            return json.loads(line[7:])
    return {"error": (p.stderr.strip().splitlines() or ["no output"])[-1]}


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--worker", help=argparse.SUPPRESS)
    ap.add_argument("--mesh", default="1mm")
    ap.add_argument("--points", type=int, default=601)
    ap.add_argument("--full-frequencies", type=int, default=3)
    ap.add_argument("--backends", nargs="+", default=None)
    args = ap.parse_args(argv)
    if args.worker:
        spec = json.loads(args.worker)
        if spec["task"] == "modal":
            r = worker_modal(spec["mesh"], spec["points"])
        else:
            r = worker_full(spec["mesh"], spec["backend"], spec["n_freq"])
        print("RESULT " + json.dumps(r))
        return 0

    from fem.solve.linalg import CAPABILITIES, available_backends

    print(f"# Harmonic sweep cost, L-35 {args.mesh}\n\nMachine: {machine()}; load average "
          f"{os.getloadavg()[0]:.1f}\n")  # fmt: skip
    m = call({"task": "modal", "mesh": args.mesh, "points": args.points})
    if "error" in m:
        print(f"modal benchmark failed: {m['error']}")
        return 1
    modal = m["factor_s"] + m["eigsh_s"]
    print(f"{m['n_dofs']} DOFs, backend {m['backend']}\n")
    print("| stage | seconds | relative to the modal solve |")
    print("|---|---|---|")
    print(f"| modal solve (factor {m['factor_s']:.2f} s + eigsh {m['eigsh_s']:.2f} s) | "
          f"{modal:.2f} | 100 % |")  # fmt: skip
    print(f"| static 1 G (CG on the shifted factor) | {m['static_s']:.3f} | "
          f"{100 * m['static_s'] / modal:.2f} % |")  # fmt: skip
    print(
        f"| harmonic stage: {m['n_freq']} frequencies x {m['n_levels']} levels + band, "
        f"calibration, probes | {m['harmonic_s']:.3f} | {100 * m['harmonic_s'] / modal:.2f} % |"
    )
    print("\nFull method (one complex symmetric factorization per frequency):\n")
    print("| backend | s per frequency | tip at 20 Hz (mm/G) | peak RSS (MB) |")
    print("|---|---|---|---|")
    backends = args.backends or [
        b for b in available_backends() if "complex_symmetric" in CAPABILITIES[b]
    ]
    for b in backends:
        nf = 1 if b == "superlu" and m["n_dofs"] > 2e4 else args.full_frequencies
        r = call({"task": "full", "mesh": args.mesh, "backend": b, "n_freq": nf})
        if "error" in r:
            print(f"| {b} | failed: {r['error']} | | |")
            continue
        print(f"| {b} | {r['s_per_freq']:.2f} (over {nf}) | {r['tip_mm_per_g_20hz']:.6f} | "
              f"{r['peak_rss_mb']:.0f} |", flush=True)  # fmt: skip
    return 0


if __name__ == "__main__":
    sys.exit(main())
