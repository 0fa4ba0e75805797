"""Benchmark: the full harmonic method by Krylov reduced model against per-frequency
direct solves and modal superposition (issue 17, part 1).

Run from the repository root::

    .venv/bin/python benchmarks/harmonic.py [--mesh 1mm] [--direct-frequencies 8]
        [--dampings case structural rayleigh]

For each damping model (the case's constant modal ratio 0.02, structural eta = 0.04,
Rayleigh fitted to zeta = 0.02 at 10 and 200 Hz), on the L-35 with the default sweep
(``harmonic.points`` 301 plus the clustered points, all levels, band, calibration and
probes), in a subprocess of its own:

* **modal**: the modal solve (factor K - sigma M, six modes, static) plus the modal sweep
  (``fem.pipeline.harmonic_sweep`` with ``harmonic.method: modal``);
* **Krylov**: the same modal solve plus the sweep with ``harmonic.method: full`` (the
  Krylov reduced model seeded with the modes, first expansion point the modal solve's
  factorization); also the Krylov solve alone on the sweep grid (own factorization at
  the middle of the range, no modes);
* **full-direct**: ``fem.solve.harmonic.full_transfer`` timed on ``--direct-frequencies``
  frequencies of the sweep (0 Hz, 40 Hz, the top of the range and the points nearest the
  first resonance) and extrapolated per frequency to every frequency the full-direct sweep
  solves; the largest relative difference of the Krylov sweep to it, in gyroscope
  rotation and tip deflection, is taken on those frequencies.
"""

from __future__ import annotations

import argparse
import json
import os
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

DAMPINGS = {
    "case": [],
    "structural": ["harmonic.damping={structural: 0.04}"],
    "rayleigh": ["harmonic.damping={rayleigh: {ratio: 0.02, frequencies: [10 Hz, 200 Hz]}}"],
}


def worker(mesh: str, damping: str, n_direct: int) -> dict[str, Any]:
    import scipy.sparse as sp

    from fem.builders import build_model
    from fem.case import load_case
    from fem.model import AXES
    from fem.pipeline import _probe_frequencies, damping_model, harmonic_sweep
    from fem.solve.harmonic import full_transfer
    from fem.solve.krylov import krylov_solve
    from fem.solve.modal import factor_shifted, solve_modal
    from fem.solve.static import solve_static_shifted

    overrides = [*mesh_overrides(mesh), *DAMPINGS[damping]]
    build_model(load_case(CASE, ["mesh.size=2 mm"]))  # numba warm-up
    case = load_case(CASE, overrides)
    model = build_model(case)
    load = -model.influence[:, AXES["z"]]
    factor_shifted(model.K[:300, :300], sp.identity(300, format="csr"))  # library load
    t = time.perf_counter()
    lu, sigma = factor_shifted(model.K, model.M)
    modal = solve_modal(
        model.K, model.M, 6, model.influence, model.total_mass, sigma, "auto", 1e-12, lu
    )
    static = solve_static_shifted(model.K, load, lu)
    t_modal_solve = time.perf_counter() - t
    t = time.perf_counter()
    harmonic_sweep(case, model, modal, load, static, False)
    t_modal_sweep = time.perf_counter() - t
    case_full = load_case(CASE, [*overrides, "harmonic.method=full"])
    t = time.perf_counter()
    h = harmonic_sweep(case_full, model, modal, load, static, False, factorization=(lu, sigma))
    t_krylov = time.perf_counter() - t
    dmodel = damping_model(case.harmonic.damping)
    t = time.perf_counter()
    alone = krylov_solve(model.K, model.M, load, h.freq_hz, dmodel)
    t_alone = time.perf_counter() - t
    # full-direct: the frequencies it would solve, timed on a subset
    spec = case.harmonic
    wanted = np.unique(np.concatenate([h.freq_hz, case.calibration.frequencies_hz,
                                       _probe_frequencies(spec.probes, modal)]))  # fmt: skip
    f = h.freq_hz
    f1 = modal.frequencies_hz[0]
    picks = [0, int(np.argmin(abs(f - 40.0))), f.size - 1]
    picks += [int(i) for i in np.argsort(abs(f - f1)) if int(i) not in picks]
    picks = sorted(picks[:n_direct])
    R = sp.vstack([model.readouts["tip_uz"], model.readouts["gyro_ry"]]).tocsr()
    t = time.perf_counter()
    direct = full_transfer(model.K, model.M, load, f[picks], dmodel, R)
    per_freq = (time.perf_counter() - t) / len(picks)
    diff_tip = np.abs(h.tip_per_accel[picks] - direct[:, 0]) / np.abs(direct[:, 0])
    diff_theta = np.abs(h.theta_per_accel[picks] - direct[:, 1]) / np.abs(direct[:, 1])
    return {
        "n_dofs": model.n_dofs, "n_freq": int(f.size), "n_wanted": int(wanted.size),
        "n_levels": int(h.levels.size), "damping": dmodel.describe(),
        "modal_solve_s": t_modal_solve, "modal_sweep_s": t_modal_sweep,
        "krylov_sweep_s": t_krylov, "krylov_alone_s": t_alone,
        "krylov_alone": f"{alone.basis.shape[1]} vectors, {len(alone.shifts_hz)} points, "
        f"{alone.factorizations} factorizations, worst residual {alone.residuals.max():.1e}",
        "note": h.damping_note[h.damping_note.rindex("(full") + 1 : -1],
        "direct_per_freq_s": per_freq, "direct_freqs": [float(x) for x in f[picks]],
        "diff_tip": float(diff_tip.max()), "diff_theta": float(diff_theta.max()),
    }  # fmt: skip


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
    ap.add_argument("--direct-frequencies", type=int, default=8)
    ap.add_argument("--dampings", nargs="+", default=list(DAMPINGS), choices=list(DAMPINGS))
    args = ap.parse_args(argv)
    if args.worker:
        spec = json.loads(args.worker)
        print("RESULT " + json.dumps(worker(spec["mesh"], spec["damping"], spec["n_direct"])))
        return 0

    print(f"# Full harmonic method: Krylov against full-direct and modal, L-35 {args.mesh}\n\n"
          f"Machine: {machine()}; load average {os.getloadavg()[0]:.1f}\n")  # fmt: skip
    rows = []
    for name in args.dampings:
        r = call({"mesh": args.mesh, "damping": name, "n_direct": args.direct_frequencies})
        if "error" in r:
            print(f"{name}: failed: {r['error']}")
            return 1
        rows.append(r)
        print(f"- {name}: {r['damping']}; Krylov in the sweep: {r['note']}; Krylov alone: "
              f"{r['krylov_alone']}; full-direct timed at "
              f"{', '.join(f'{x:.4g}' for x in r['direct_freqs'])} Hz", flush=True)  # fmt: skip
    r0 = rows[0]
    print(f"\n{r0['n_dofs']} DOFs; sweep of {r0['n_freq']} frequencies x {r0['n_levels']} "
          f"levels (+ band, calibration, probes); full-direct solves {r0['n_wanted']} "
          "frequencies: its time is extrapolated from the seconds per frequency measured on "
          f"{args.direct_frequencies} of them. Times in seconds; 'total' includes the modal "
          "solve (factor + six modes + static) every method runs first.\n")  # fmt: skip
    print(
        "| damping | full-direct sweep (extrapolated) | Krylov sweep | Krylov alone | "
        "modal sweep | modal solve | direct/Krylov (sweep) | direct/Krylov (total) | "
        "Krylov/modal (total) | max rel. diff. rotation | max rel. diff. tip |"
    )
    print("|---|---|---|---|---|---|---|---|---|---|---|")
    for name, r in zip(args.dampings, rows, strict=True):
        direct = r["direct_per_freq_s"] * r["n_wanted"]
        solve = r["modal_solve_s"]
        krylov = r["krylov_sweep_s"]
        print(f"| {name} | {direct:.0f} ({r['direct_per_freq_s']:.2f} per freq) | "
              f"{krylov:.2f} | {r['krylov_alone_s']:.2f} | {r['modal_sweep_s']:.2f} | "
              f"{solve:.2f} | {direct / krylov:.0f}x | "
              f"{(solve + direct) / (solve + krylov):.0f}x | "
              f"{(solve + krylov) / (solve + r['modal_sweep_s']):.2f}x | "
              f"{r['diff_theta']:.1e} | {r['diff_tip']:.1e} |", flush=True)  # fmt: skip
    print("\nTargets (issue 17): direct/Krylov >= 20x, Krylov/modal <= 3x, max rel. diff. < 1e-6.")
    return 0


if __name__ == "__main__":
    sys.exit(main())
