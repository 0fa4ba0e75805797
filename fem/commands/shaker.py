"""``jerkfem shaker CASE``: the virtual shaker test's recordings (one CSV per recording
and index.csv) for the case's model and test plan (the case's ``shaker:`` section, or
the paper's)."""

from __future__ import annotations

import dataclasses
import time
from pathlib import Path

from fem import __version__
from fem.commands.common import add_case_arguments, echo


def register(sub) -> None:
    p = sub.add_parser(
        "shaker",
        help="produce the recordings of a virtual shaker test of the case's model",
        description="Solve the case's modes and harmonic response, drive the base with the "
        "test plan's sines (the case's shaker section, or the paper's 24 frequencies x 5 "
        "levels), pass the base acceleration and the gyroscope's rotation rate through "
        "their measurement chains and write one CSV per recording and index.csv.",
    )
    add_case_arguments(p)
    p.add_argument(
        "--out",
        type=Path,
        default=None,
        help="recordings directory (default: results/<case name>-shaker/)",
    )
    p.add_argument("--force", action="store_true", help="skip the memory and cost guards")
    p.set_defaults(func=run)


def run(args) -> int:
    t0 = time.perf_counter()
    from fem.case import case_hash, load_case

    case = load_case(args.case, args.overrides)
    sha = case_hash(args.case, args.overrides)
    out = args.out if args.out is not None else Path("results") / f"{case.name}-shaker"
    from fem.io.staging import staged_directory, writing

    with staged_directory(out, "shaker") as stage:  # the destination is checked first
        with writing(out):
            info = write_shaker(case, stage, args.force, sha)
    print(
        f"{info['recordings']} recordings ({info['plan']['frequencies']} frequencies x "
        f"{info['plan']['levels']} levels, {info['plan']['duration_s']:g} s at "
        f"{info['plan']['sampling_hz']:g} Hz) of {case.name} (first mode "
        f"{info['model']['natural_frequency_hz']:.4g} Hz) in {out}/ "
        f"({time.perf_counter() - t0:.1f} s)"
    )
    return 0


def write_shaker(case, stage: Path, force: bool, sha: str) -> dict:
    """Solve, shake and write the recordings and shaker.json into ``stage``."""
    from fem.constants import RAD_TO_DEG, STANDARD_GRAVITY
    from fem.errors import CaseError
    from fem.experiment.plan import MAX_CSV_BYTES, ShakerPlan
    from fem.experiment.recordings import write_recordings
    from fem.experiment.response import GyroResponse
    from fem.experiment.shaker import shake
    from fem.io.files import write_json
    from fem.pipeline import analyse

    if case.harmonic is None:
        raise CaseError(
            "harmonic",
            "jerkfem shaker needs a harmonic section for the model's damping and excitation "
            "direction; add harmonic: {range: [0 Hz, 300 Hz], damping: {ratio: 0.02}}.",
        )
    plan = case.shaker or ShakerPlan()
    if plan.csv_bytes > MAX_CSV_BYTES and not force:
        raise CaseError(
            "shaker",
            f"the plan's {plan.n_recordings} recordings of {plan.duration_s:g} s at "
            f"{plan.sampling_hz:g} Hz would write about {plan.csv_bytes / 1e9:.3g} GB of CSV "
            f"(the limit is {MAX_CSV_BYTES / 1e9:g} GB); shorten shaker.duration, lower "
            "shaker.sampling or thin the plan, or give --force.",
        )
    analysis = analyse(
        dataclasses.replace(case, transient=None),
        echo=echo,
        force=force,
        warn=lambda m: echo(f"warning: {m}"),
    )
    response = GyroResponse(analysis)
    sensor = case.sensor
    gyro_mV = sensor.gyro_sensitivity / RAD_TO_DEG * 1e3
    chains = {
        "gyroscope": sensor.gyro_chain.describe("deg/s", 1.0 / RAD_TO_DEG),
        "accelerometer": sensor.accelerometer_chain.describe("G", STANDARD_GRAVITY),
    }
    notes = (
        f"case: {case.name} ({case.source})",
        f"gyroscope chain: {chains['gyroscope']}",
        f"accelerometer chain: {chains['accelerometer']}",
        "units: time_s in s, accel_g in G (base acceleration), gyro_deg_s in deg/s",
    )
    t = time.perf_counter()
    recordings = shake(
        response, plan, sensor.gyro_chain, sensor.accelerometer_chain, gyro_mV, notes, echo
    )
    echo(f"  shaker: {len(recordings)} recordings: {time.perf_counter() - t:.2f} s")
    write_recordings(stage, recordings, plan.sampling_hz)
    imp = plan.imperfections
    info = {
        "jerkfem_version": __version__,
        "case": {"name": case.name, "source": str(case.source), "sha256": sha},
        "recordings": len(recordings),
        "plan": {
            "frequencies": len(plan.frequencies_hz),
            "levels": len(plan.levels),
            "frequencies_hz": list(plan.frequencies_hz),
            "levels_g": [x / STANDARD_GRAVITY for x in plan.levels],
            "duration_s": plan.duration_s,
            "sampling_hz": plan.sampling_hz,
            "settling_s": plan.settling_s,
            "calibration_hz": list(plan.calibration_hz),
            "max_frequency_hz": plan.max_frequency_hz,
            "stroke_mm": plan.stroke_m * 1e3,
            "harmonics": list(imp.harmonics),
            "spurious_frequency_hz": imp.spurious_hz,
            "spurious_amplitude_deg_s": imp.spurious_rad_s * RAD_TO_DEG,
            "level_scatter": imp.level_scatter,
            "seed": plan.seed,
        },
        "chains": chains,
        "model": {
            "method": case.harmonic.method,
            "natural_frequency_hz": float(analysis.modal.frequencies_hz[0]),
            "S_j_band_mean_deg_s_per_G_s": analysis.harmonic.band.mean,
            "calibration_slope_mV_per_G_s": analysis.harmonic.calibration.slope_mV_per_G_s,
        },
    }
    write_json(stage / "shaker.json", info)
    return info
