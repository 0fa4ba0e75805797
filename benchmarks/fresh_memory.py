"""Benchmark: the cost of fresh memory, with and without numpy's huge-page advice.

Run from the repository root::

    .venv/bin/python benchmarks/fresh_memory.py [--rounds 3] [--meshes 1mm 0.5mm]
        [--gib 1] [--json FILE]

numpy advises the kernel to back its large arrays with transparent huge pages
(``madvise(MADV_HUGEPAGE)``, unless ``NUMPY_MADVISE_HUGEPAGE=0``). On a virtual machine
whose guest reports free memory to the host (Linux free page reporting, e.g. Firecracker
with a balloon device), a fresh 2 MB page is faulted in by the host as a whole, and the
first touch of new memory is then many times slower than with 4 KB pages. ``jerkfem``
(fem/cli.py, ``HUGEPAGE_ADVICE``) turns the advice off unless the user's environment sets
it. Printed, each measured with the advice on and off, alternately, in fresh processes:

1. allocating and writing ``--gib`` GiB of numpy memory once (``np.ones``), after a 3 s
   pause (the time the kernel takes to report freed memory), and writing it a second
   time (memory that is already there: the same for both);
2. the whole ``jerkfem run cases/l35.yaml`` at each of ``--meshes``, with and without
   pictures: wall time, and the system CPU time (page faults) of the run and its workers.
"""

from __future__ import annotations

import argparse
import json
import os
import resource
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

REPO = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(REPO / "benchmarks"))

from peers import NO_PICTURES, machine, mesh_overrides  # noqa: E402

ADVICE = "NUMPY_MADVISE_HUGEPAGE"
SETTINGS = {"advice on (numpy's default)": "1", "advice off (jerkfem's)": "0"}

TOUCH = """
import time, numpy as np
time.sleep(3.0)
t0 = time.perf_counter(); a = np.ones({n}); t1 = time.perf_counter()
a[:] = 2.0; t2 = time.perf_counter()
print(t1 - t0, t2 - t1)
"""


def _child_cpu() -> tuple[float, float]:
    r = resource.getrusage(resource.RUSAGE_CHILDREN)
    return r.ru_utime, r.ru_stime


def touch(gib: float, value: str) -> dict[str, float]:
    """A fresh process allocating and writing ``gib`` GiB, then writing it again."""
    env = {**os.environ, ADVICE: value}
    n = int(gib * 2**30 / 8)
    out = subprocess.run([sys.executable, "-c", TOUCH.format(n=n)], env=env, check=True,
                         capture_output=True, text=True).stdout.split()  # fmt: skip
    return {"first_s_per_gib": float(out[0]) / gib, "again_s_per_gib": float(out[1]) / gib}


def run(mesh: str, pictures: bool, value: str) -> dict[str, float]:
    """The whole ``jerkfem run`` of cases/l35.yaml at ``mesh``, in a fresh process."""
    env = {**os.environ, ADVICE: value}
    exe = str(Path(sys.executable).with_name("jerkfem"))
    with tempfile.TemporaryDirectory() as tmp:
        cmd = [exe, "run", str(REPO / "cases" / "l35.yaml"), "--out", tmp + "/out"]
        for o in mesh_overrides(mesh) + ([] if pictures else NO_PICTURES):
            cmd += ["--set", o]
        u0, s0 = _child_cpu()
        t0 = time.perf_counter()
        subprocess.run(cmd, env=env, check=True, capture_output=True)
        wall = time.perf_counter() - t0
        u1, s1 = _child_cpu()
        stages = json.loads(Path(tmp, "out", "timings.json").read_text())["stages_s"]
    return {"wall_s": wall, "user_s": u1 - u0, "sys_s": s1 - s0,
            "assemble_s": stages.get("assemble model", 0.0),
            "modal_s": stages.get("modal solve", 0.0)}  # fmt: skip


def _median(rows: list[dict[str, float]], key: str) -> float:
    return statistics.median(r[key] for r in rows)


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--rounds", type=int, default=3)
    parser.add_argument("--meshes", nargs="+", default=["1mm", "0.5mm"])
    parser.add_argument("--gib", type=float, default=1.0)
    parser.add_argument("--json", type=Path)
    args = parser.parse_args()
    print(f"# Fresh memory and numpy's huge-page advice\n\nMachine: {machine()}; load average "
          f"{' '.join(f'{x:.1f}' for x in os.getloadavg())}\n")  # fmt: skip
    results: dict[str, dict] = {"touch": {k: [] for k in SETTINGS}, "runs": {}}
    for i in range(args.rounds):
        for label in list(SETTINGS)[i % 2 :] + list(SETTINGS)[: i % 2]:
            results["touch"][label].append(touch(args.gib, SETTINGS[label]))
    print(f"| {args.gib:g} GiB of numpy memory, median of {args.rounds} | first write | "
          "second write |\n|---|---|---|")  # fmt: skip
    for label, rows in results["touch"].items():
        print(f"| {label} | {_median(rows, 'first_s_per_gib'):.2f} s/GiB | "
              f"{_median(rows, 'again_s_per_gib'):.2f} s/GiB |")  # fmt: skip
    print()
    jobs = [(mesh, pictures) for mesh in args.meshes for pictures in (True, False)]
    print(f"| `jerkfem run cases/l35.yaml`, median of {args.rounds} | advice on | advice off "
          "| ratio | system CPU on / off | assemble on / off | modal on / off |\n"
          "|---|---|---|---|---|---|---|")  # fmt: skip
    for mesh, pictures in jobs:
        name = f"{mesh}, {'pictures' if pictures else 'no pictures'}"
        rows: dict[str, list] = {k: [] for k in SETTINGS}
        for i in range(args.rounds):
            for label in list(SETTINGS)[i % 2 :] + list(SETTINGS)[: i % 2]:
                print(f"[{name}] round {i + 1}: {label} ...", file=sys.stderr, flush=True)
                rows[label].append(run(mesh, pictures, SETTINGS[label]))
        results["runs"][name] = rows
        on, off = (rows[k] for k in SETTINGS)
        cells = [f"{_median(on, k):.2f} / {_median(off, k):.2f} s"
                 for k in ("sys_s", "assemble_s", "modal_s")]  # fmt: skip
        print(f"| {name} | {_median(on, 'wall_s'):.2f} s | {_median(off, 'wall_s'):.2f} s | "
              f"{_median(on, 'wall_s') / _median(off, 'wall_s'):.2f}x | " + " | ".join(cells)
              + " |", flush=True)  # fmt: skip
    if args.json:
        args.json.parent.mkdir(parents=True, exist_ok=True)
        args.json.write_text(json.dumps({"machine": machine(), **results}, indent=1))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
