"""``jerkfem calibrate RECORDINGS``: S_a, S_j, the calibration curve and the natural
frequency from a directory of recordings (index.csv and one CSV per recording); with
``--case`` the model's prediction beside every measured value."""

from __future__ import annotations

import dataclasses
import time
from pathlib import Path

from fem import __version__
from fem.commands.common import echo


def _seconds(text: str) -> float:
    import argparse

    try:
        value = float(text.removesuffix("s").strip())
    except ValueError:
        value = float("nan")
    if not value > 0 or value == float("inf"):
        raise argparse.ArgumentTypeError(
            f"expected a window length in seconds such as 10, got {text!r}"
        )
    return value


def register(sub) -> None:
    p = sub.add_parser(
        "calibrate",
        help="calibrate the sensor from shaker recordings (S_a, S_j, calibration curve)",
        description="Read index.csv and the recordings of a directory, take the amplitude of "
        "both channels at the excitation frequency in three windows (start, middle, end), "
        "and write sensitivity_experimental.csv, summary.json, report.md and figures.",
    )
    p.add_argument(
        "recordings",
        type=Path,
        metavar="RECORDINGS",
        help="directory holding index.csv and the recordings",
    )
    p.add_argument(
        "--case",
        type=Path,
        default=None,
        help="a case whose model's prediction is overlaid and tabulated",
    )
    p.add_argument(
        "--set",
        dest="overrides",
        action="append",
        default=[],
        metavar="KEY=VALUE",
        help="override a key of --case (repeatable; VALUE is YAML)",
    )
    p.add_argument(
        "--window",
        type=_seconds,
        default=10.0,
        metavar="SECONDS",
        help="length of each of the three windows (default 10 s)",
    )
    p.add_argument(
        "--out",
        type=Path,
        default=None,
        help="results directory (default: RECORDINGS-calibration/)",
    )
    p.add_argument("--no-plots", action="store_true", help="skip the figures")
    p.add_argument("--force", action="store_true", help="skip the memory and cost guards")
    p.set_defaults(func=run)


def run(args) -> int:
    t0 = time.perf_counter()
    case = None
    if args.case is not None:
        from fem.case import load_case

        case = load_case(args.case, args.overrides)
    elif args.overrides:
        from fem.errors import JerkfemError

        raise JerkfemError("--set changes a key of --case; give --case CASE too.")
    recordings_dir = Path(args.recordings)
    out = args.out if args.out is not None else Path(f"{recordings_dir}-calibration")
    from fem.io.staging import staged_directory, writing

    with staged_directory(out, "calibrate") as stage:  # the destination is checked first
        with writing(out):
            summary = calibrate_into(
                stage, recordings_dir, case, args.window, not args.no_plots, args.force
            )
    e = summary["experimental"]
    line = (
        f"S_j {e['S_j_band_mean_deg_s_per_G_s']:.5g} (deg/s)/(G/s), calibration slope "
        f"{e['calibration_slope_mV_per_G_s']:.5g} mV/(G/s) (R^2 {e['r_squared']:.4f}), "
        f"natural frequency {e['natural_frequency_hz']:.4g} +- "
        f"{e['natural_frequency_uncertainty_hz']:.2g} Hz"
    )
    if "model" in summary:
        m = summary["model"]
        line += (
            f"; model: S_j {m['S_j_band_mean_deg_s_per_G_s']:.5g}, "
            f"{m['natural_frequency_hz']:.4g} Hz"
        )
    print(line)
    print(f"results in {out}/ ({time.perf_counter() - t0:.1f} s)")
    return 0


def calibrate_into(
    stage: Path, recordings_dir: Path, case, window_s: float, plots: bool, force: bool
) -> dict:
    """Read, calibrate, (with a case) predict, and write every file into ``stage``."""
    from fem.constants import RAD_TO_DEG
    from fem.errors import CaseError
    from fem.experiment.calibrate import calibrate, predict
    from fem.experiment.outputs import write_experiment
    from fem.experiment.recordings import read_recordings

    recordings = read_recordings(recordings_dir)
    echo(f"  read {len(recordings)} recordings from {recordings_dir}")
    gyro_mV = None if case is None else case.sensor.gyro_sensitivity / RAD_TO_DEG * 1e3
    experiment = calibrate(recordings, window_s, gyro_mV)
    model = None
    header = {"jerkfem_version": __version__, "recordings": str(recordings_dir)}
    if case is not None:
        if case.harmonic is None:
            raise CaseError(
                "harmonic",
                "the model's prediction needs a harmonic section (its "
                "damping); add harmonic: {range: [0 Hz, 300 Hz], damping: "
                "{ratio: 0.02}}.",
            )
        from fem.experiment.response import GyroResponse
        from fem.pipeline import analyse

        analysis = analyse(
            dataclasses.replace(case, transient=None),
            echo=echo,
            force=force,
            warn=lambda m: echo(f"warning: {m}"),
        )
        model = predict(GyroResponse(analysis), experiment, case.name)
        header["case"] = {"name": case.name, "source": str(case.source)}
    return write_experiment(
        stage, experiment, model, recordings, header, str(recordings_dir), plots
    )
