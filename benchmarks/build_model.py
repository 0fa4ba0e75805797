"""Benchmark: the L-35's ``build_model`` and stress recovery, this tree against a baseline.

Run from the repository root, with a baseline tree of the code before (e.g.
``git worktree add /tmp/base main`` or ``git archive main | tar -x -C /tmp/base``)::

    .venv/bin/python benchmarks/build_model.py --baseline /tmp/base
        [--sizes "1 mm" "0.5 mm"] [--threads 2 1] [--runs 3]

Every measurement is a fresh process (this script re-invoked with ``--worker``), with
``NUMBA_NUM_THREADS``, ``MKL_NUM_THREADS`` and ``OMP_NUM_THREADS`` set to the thread
count (1 thread: a study's worker). The two trees alternate run by run and the table
gives medians, so a busy machine slows both alike. A worker reports

* ``fresh``: the first ``build_model(case)`` in the process (imports and the case
  already loaded; numba's cached kernels are loaded and dispatched for the first time,
  and every array is new memory);
* ``warm``: the best of three later calls, and the stages of one warm call;
* ``peak MB``: the rise of the peak RSS over the first call (the returned model
  included);
* ``stresses``: ``recover_stresses`` of the case's static field and three probes (seven
  displacement fields, as ``jerkfem run`` asks), warm.

Before the timings, unless ``--no-check``, both trees build the 1 mm model and the
script asserts that the reduced K and M agree to 1e-13 (max |difference| / max |entry|).
"""

from __future__ import annotations

import argparse
import json
import os
import statistics
import subprocess
import sys
import tempfile
from pathlib import Path

REPO = Path(__file__).resolve().parents[1]
CASE = "cases/l35.yaml"
ROUND_OFF = 1e-13

WORKER = r"""
import json, os, resource, sys, time
repo, size, dump = sys.argv[1], sys.argv[2], sys.argv[3]
sys.path.insert(0, repo)
os.chdir(repo)
import numpy as np

def rss():
    with open("/proc/self/statm") as f:
        return int(f.read().split()[1]) * os.sysconf("SC_PAGE_SIZE")

from fem.builders import build_model
from fem.case import load_case

case = load_case("cases/l35.yaml", [f"mesh.size={size}"])
before = rss()
t = time.perf_counter()
model = build_model(case)
fresh = time.perf_counter() - t
peak = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss * 1024 - before
warm = []
for _ in range(3):
    t = time.perf_counter()
    model = build_model(case)
    warm.append(time.perf_counter() - t)

# the stages of a warm call, by the functions both trees have
from fem import assembly
from fem.builders.solid import SolidBuilder
from fem.material import IsotropicMaterial
from fem.mesh.quality import cell_volumes
from fem.model import reference_masses

mesh = model.mesh
materials = [IsotropicMaterial(m.youngs_modulus, m.poisson_ratio, m.density)
             for m in (case.material, case.base_material)]
mid = np.zeros(mesh.n_cells, dtype=np.int64)
mid[mesh.cell_sets["base"]] = 1
stages = {}
t = time.perf_counter(); SolidBuilder().build_mesh(case); stages["mesh"] = time.perf_counter() - t
t = time.perf_counter(); pattern = assembly.build_pattern(mesh.cells, mesh.n_nodes)
stages["pattern"] = time.perf_counter() - t
t = time.perf_counter(); K, M = assembly.assemble(mesh, "hex20", materials, mid, pattern=pattern)
stages["assemble-pattern"] = time.perf_counter() - t
masses = reference_masses(model.point_mass)
t = time.perf_counter(); model.reduction.reduced_matrices(K, M, masses)
stages["reduced_matrices"] = time.perf_counter() - t
t = time.perf_counter(); model.reduction.rigid_translation_loads(M, masses)
stages["rigid_loads"] = time.perf_counter() - t
t = time.perf_counter(); cell_volumes(mesh); stages["cell_volumes"] = time.perf_counter() - t

# stresses: the static field and three probes (re, im), random but fixed fields
from types import SimpleNamespace
from fem.stress import recover_stresses
rng = np.random.default_rng(0)
n_red = model.K.shape[0]
freqs = [1.0, 40.0, 500.0]
static = SimpleNamespace(q=rng.standard_normal(n_red) * 1e-6, accel=9.80665)
harmonic = SimpleNamespace(
    probes=[{"probe": f"p{k}", "frequency_hz": f} for k, f in enumerate(freqs)],
    probe_states={f: rng.standard_normal(n_red) + 1j * rng.standard_normal(n_red) for f in freqs},
    levels=[9.80665],
)
recover_stresses(case, model, static, harmonic)
t = time.perf_counter(); recover_stresses(case, model, static, harmonic)
stresses = time.perf_counter() - t
if dump != "-":
    Kr, Mr = model.K.tocsr(), getattr(model.M, "sparse", model.M).tocsr()
    Kr.sort_indices(); Mr.sort_indices()
    np.savez(dump, K=Kr.data, Ki=Kr.indices, Kp=Kr.indptr, M=Mr.data, Mi=Mr.indices, Mp=Mr.indptr,
             influence=model.influence, total_mass=model.total_mass,
             part_masses=np.array(sorted(model.part_masses.items()), dtype=object),
             Ksum=model.K.sum(), n_red=n_red)
print(json.dumps({"fresh": fresh, "warm": min(warm), "peak_mb": peak / 1e6,
                  "stresses": stresses, "stages": stages, "n_cells": int(mesh.n_cells),
                  "n_dofs": int(n_red), "nnz_K": int(model.K.nnz),
                  "nnz_M": int(getattr(model.M, "sparse", model.M).nnz)}))
"""


def run_worker(repo: Path, size: str, threads: int, dump: str = "-") -> dict:
    env = dict(os.environ)
    for key in ("NUMBA_NUM_THREADS", "MKL_NUM_THREADS", "OMP_NUM_THREADS"):
        env[key] = str(threads)
    env["PYTHONPATH"] = str(repo)
    env.setdefault("NUMPY_MADVISE_HUGEPAGE", "0")  # as the jerkfem command (fem/cli.py)
    out = subprocess.run(
        [sys.executable, "-c", WORKER, str(repo), size, dump],
        env=env, capture_output=True, text=True, check=True,
    )  # fmt: skip
    return json.loads(out.stdout.strip().splitlines()[-1])


def check_equal(baseline: Path) -> float:
    """Largest max |difference| / max |entry| of the reduced K and M, 1 mm, both trees."""
    import numpy as np
    import scipy.sparse as sp

    with tempfile.TemporaryDirectory() as tmp:
        new, old = Path(tmp) / "new.npz", Path(tmp) / "old.npz"
        run_worker(REPO, "1 mm", 2, str(new))
        run_worker(baseline, "1 mm", 2, str(old))
        a, b = np.load(new), np.load(old)
        worst = 0.0
        for m in ("K", "M"):  # the stored zeros may differ: compare values, not patterns
            A, B = (sp.csr_matrix((z[m], z[m + "i"], z[m + "p"])) for z in (a, b))
            print(f"{m}: nnz this {A.nnz}, baseline {B.nnz}")
            worst = max(worst, float(abs(A - B).max() / abs(B).max()))
        worst = max(worst, float(np.abs(a["influence"] - b["influence"]).max()
                                 / np.abs(b["influence"]).max()))  # fmt: skip
        worst = max(worst, float(abs(a["total_mass"] - b["total_mass"]) / b["total_mass"]))
        for (name, x), (_, y) in zip(
            np.load(new, allow_pickle=True)["part_masses"],
            np.load(old, allow_pickle=True)["part_masses"],
            strict=True,
        ):
            print(f"part mass {name}: this {x:.15g} baseline {y:.15g}")
            worst = max(worst, abs(x - y) / y)
    return worst


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("--baseline", type=Path, required=True, help="tree of the code before")
    parser.add_argument("--sizes", nargs="+", default=["1 mm", "0.5 mm"])
    parser.add_argument("--threads", nargs="+", type=int, default=[2, 1])
    parser.add_argument("--runs", type=int, default=3, help="alternating runs per tree")
    parser.add_argument("--no-check", action="store_true")
    args = parser.parse_args()
    with open("/proc/loadavg") as f:
        print(f"load average before: {' '.join(f.read().split()[:3])}")
    if not args.no_check:
        worst = check_equal(args.baseline)
        print(f"reduced K, M at 1 mm: max |this - baseline| / max |entry| = {worst:.1e}")
        assert worst <= ROUND_OFF, worst
    trees = {"baseline": args.baseline, "this": REPO}
    for w in (1, 2):  # compile or load both trees' numba caches before timing
        for tree in trees.values():
            run_worker(tree, "1 mm", w)
    rows = []
    for size in args.sizes:
        for threads in args.threads:
            results = {name: [] for name in trees}
            for _ in range(args.runs):
                for name, tree in trees.items():
                    results[name].append(run_worker(tree, size, threads))
            rows.append((size, threads, results))
    keys = ["fresh", "warm", "peak_mb", "stresses"]
    stage_keys = list(rows[0][2]["this"][0]["stages"])
    print(f"\nmedians of {args.runs} alternating fresh processes per tree")
    header = "| size | threads | tree | " + " | ".join(keys + stage_keys) + " |"
    print(header)
    print("|" + "---|" * (header.count("|") - 1))
    for size, threads, results in rows:
        for name, runs in results.items():
            values = [statistics.median(r[k] for r in runs) for k in keys]
            values += [statistics.median(r["stages"][k] for r in runs) for k in stage_keys]
            cells = " | ".join(f"{v:.0f}" if k == "peak_mb" else f"{v:.3f}"
                               for k, v in zip(keys + stage_keys, values, strict=True))  # fmt: skip
            print(f"| {size} | {threads} | {name} | {cells} |")
        run = results["this"][0]
        print(f"| {size} | {threads} | (model) | {run['n_cells']} cells, {run['n_dofs']} DOFs, "
              f"nnz K {run['nnz_K']}, M {run['nnz_M']} |")  # fmt: skip
        ratio = [
            statistics.median(r[k] for r in results["baseline"])
            / statistics.median(r[k] for r in results["this"])
            for k in ("fresh", "warm", "stresses")
        ]
        print(f"| {size} | {threads} | speed-up | fresh {ratio[0]:.2f}x, warm {ratio[1]:.2f}x, "
              f"stresses {ratio[2]:.2f}x |")  # fmt: skip
    with open("/proc/loadavg") as f:
        print(f"load average after: {' '.join(f.read().split()[:3])}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
