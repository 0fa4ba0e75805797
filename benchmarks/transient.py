"""Benchmark: the transient analysis (issue 14) on the L-35.

Run from the repository root::

    .venv/bin/python benchmarks/transient.py [--mesh 1mm] [--full-seconds 2] [--no-ccx]

1. **modal**: the K-NET Akita record (ObsPy's test data) resampled band-limited to 1 kHz
   and continued time-reversed to 60 s (60,000 samples), run by
   ``fem.transient.analysis.case_transient`` after the modal solve and the sweep (which
   it reuses): the whole transient analysis with the MPU-9250 chains, and the modal
   integration alone
   (``fem.transient.integrate.modal_response``), both at the record's 1 ms step and at the
   automatic step (20 steps per period of mode 1). Aim: under 0.2 s at 1 ms.
2. **full**: ``--full-seconds`` of that record around its peak at 1 ms (2,000 steps) by Newmark
   average acceleration on the reduced model (``newmark_response``: one factorisation,
   one solve per step), with the case's 2 % modal damping as Rayleigh through modes 1-2;
   side by side, CalculiX ``*DYNAMIC`` (direct integration, fixed 1 ms increment) on the
   same mesh, point mass, steps and Rayleigh damping (the deck of benchmarks/peers.py
   without its *FREQUENCY step). Printed: both wall times, their ratio, and the peak tip
   deflection of both.
"""

from __future__ import annotations

import argparse
import dataclasses
import os
import shutil
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

REPO = Path(__file__).resolve().parents[1]
if str(REPO) not in sys.path:
    sys.path.insert(0, str(REPO))

from benchmarks.peers import machine, mesh_overrides, write_ccx_deck  # noqa: E402

CASE = REPO / "cases" / "l35-transient.yaml"


def one_khz_record(seconds: float):
    """The Akita record, band-limited to 1 kHz, continued by itself time-reversed (no
    jump at the join) to ``seconds``."""
    from fem.transient.examples import example_record
    from fem.transient.records import baseline_corrected, read_record, resampled

    record = resampled(baseline_corrected(read_record(example_record("knet_akita"))), 10)
    n = int(round(seconds / record.time_step))
    accel = np.resize(np.concatenate([record.accel, record.accel[::-1]]), n)
    return dataclasses.replace(record, accel=accel, processing=())


def best_of(fn, repeat: int = 5) -> float:
    times = []
    for _ in range(repeat):
        t = time.perf_counter()
        fn()
        times.append(time.perf_counter() - t)
    return min(times)


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--mesh", default="1mm")
    parser.add_argument("--full-seconds", type=float, default=2.0)
    parser.add_argument("--no-ccx", action="store_true")
    parser.add_argument("--no-full", action="store_true")
    args = parser.parse_args(argv)

    from fem.case import load_case
    from fem.pipeline import analyse
    from fem.transient.analysis import case_transient, gyro_response, time_damping
    from fem.transient.records import prepared_record

    print(machine())
    case = load_case(CASE, [*mesh_overrides(args.mesh), "output.render=false"])
    t = time.perf_counter()
    an = analyse(dataclasses.replace(case, transient=None))
    seconds = time.perf_counter() - t
    print(f"L-35 {args.mesh}: {an.model.n_dofs} DOFs; modal solve and sweep {seconds:.2f} s")
    static_unit = an.static.q / an.static.accel
    record = one_khz_record(60.0)
    print(f"record: {record.accel.size} samples at {1 / record.time_step:g} Hz")

    def whole(factor):
        return case_transient(case, an.model, an.modal, an.harmonic, static_unit, record, factor)

    whole(1)  # warm-up (imports, filter design)
    ratios, alpha, beta, note = time_damping(an.harmonic.damping, an.modal.omega)
    R = an.model.readouts["gyro_ry"]
    load = -an.model.influence[:, 2]

    def integrate(prepared):
        return gyro_response(an.model, an.modal, ratios, alpha, beta, load, static_unit, R,
                             prepared.accel, prepared.time_step, "modal")  # fmt: skip

    for label, factor in (("1 ms step", 1), ("automatic step", None)):
        tr = whole(factor)
        seconds = best_of(lambda factor=factor: whole(factor))
        prepared = prepared_record(record, tr.record.time_step * 1.0000001, None,
                                   None if factor is None else factor)  # fmt: skip
        alone = best_of(lambda prepared=prepared: integrate(prepared))
        print(
            f"modal, {label} ({tr.record.time_step * 1e3:.4g} ms, {tr.record.accel.size} steps):"
            f" whole transient analysis {seconds:.3f} s, modal integration alone "
            f"{alone:.3f} s; peak rate {tr.metrics['peak_angular_velocity_deg_s']:.6g} deg/s"
        )
    if args.no_full:
        return 0
    n = int(round(args.full_seconds / record.time_step)) + 1
    start = max(int(np.argmax(np.abs(record.accel))) - n // 2, 0)  # the strongest motion
    short = dataclasses.replace(record, accel=record.accel[start : start + n])
    tip = an.model.readouts["tip_uz"]
    from fem.transient.integrate import newmark_response

    accel = prepared_record(short, 1.0, None, 1).accel
    t = time.perf_counter()
    full = newmark_response(an.model.K, an.model.M, alpha, beta, load, tip, accel, 1e-3)
    t_full = time.perf_counter() - t
    modal = gyro_response(an.model, an.modal, ratios, alpha, beta, load, static_unit, tip,
                          accel, 1e-3, "modal")  # fmt: skip
    peak_full = np.max(np.abs(full.displacement[0])) * 1e3
    peak_modal = np.max(np.abs(modal.displacement[0])) * 1e3
    print(f"full (Newmark, {n - 1} steps of 1 ms, {note}): {t_full:.2f} s; peak tip "
          f"{peak_full:.6g} mm (modal {peak_modal:.6g} mm)")  # fmt: skip
    if args.no_ccx:
        return 0
    if shutil.which("ccx") is None:
        print("CalculiX: ccx not found (apt-get install calculix-ccx); skipped")
        return 0
    ccx = run_ccx(case, an.model, accel, 1e-3, alpha, beta)
    if "error" in ccx:
        print(f"CalculiX *DYNAMIC failed: {ccx['error']}")
        return 1
    print(f"CalculiX *DYNAMIC ({n - 1} steps of 1 ms): {ccx['wall_s']:.2f} s; peak tip "
          f"{ccx['peak_tip_mm']:.6g} mm; ratio ccx / jerkfem full = "
          f"{ccx['wall_s'] / t_full:.2f}")  # fmt: skip
    return 0


def run_ccx(case, model, accel: np.ndarray, dt: float, alpha: float, beta: float) -> dict:
    """The same model under the same base acceleration by ccx *DYNAMIC (direct)."""
    g = 9.80665
    with tempfile.TemporaryDirectory() as tmp:
        deck = Path(tmp) / "job.inp"
        ids = write_ccx_deck(deck, case, model, with_ssd=False)
        lines = deck.read_text().splitlines()
        start = lines.index("*STEP")  # drop the *FREQUENCY step
        lines = lines[:start]
        times = np.arange(accel.size) * dt
        lines += ["*AMPLITUDE,NAME=BASE"]
        pairs = [f"{t:.6f},{a / g:.9e}" for t, a in zip(times, accel, strict=True)]
        lines += [",".join(pairs[i : i + 4]) for i in range(0, len(pairs), 4)]
        pm = model.point_mass
        lines += ["*STEP,INC=100000", "*DYNAMIC,DIRECT", f"{dt},{times[-1]}"]
        lines += ["*MODAL DAMPING,RAYLEIGH", f",,{alpha:.9e},{beta:.9e}"]
        lines += ["*DLOAD,AMPLITUDE=BASE", f"EALL,GRAV,{g},0.,0.,-1."]
        lines += ["*CLOAD,AMPLITUDE=BASE", f"{ids['ref']},3,{-pm.mass * g:.9e}"]
        lines += ["*NODE PRINT,NSET=NOUT,FREQUENCY=1", "U", "*END STEP"]
        deck.write_text("\n".join(lines) + "\n")
        env = dict(os.environ, OMP_NUM_THREADS=str(os.cpu_count()))
        t = time.perf_counter()
        p = subprocess.run(["ccx", "-i", "job"], cwd=tmp, capture_output=True, text=True,
                           env=env)  # fmt: skip
        wall = time.perf_counter() - t
        dat = Path(tmp, "job.dat")
        if p.returncode != 0 or not dat.exists():
            tail = (p.stdout + p.stderr).strip().splitlines()[-3:]
            return {"error": " | ".join(tail)}
        tip = ids["tip"]
        peak = 0.0
        for line in dat.read_text().splitlines():
            parts = line.split()
            if len(parts) == 4 and parts[0] == str(tip):
                peak = max(peak, abs(float(parts[3])))
    return {"wall_s": wall, "peak_tip_mm": peak * 1e3}


if __name__ == "__main__":
    raise SystemExit(main())
