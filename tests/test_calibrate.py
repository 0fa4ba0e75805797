"""Calibration from recordings: the line amplitude (Hann + interpolation) is exact off
bin; calibrate(shaker(case)) recovers the model's S_j (1 % ideal, within its reported
uncertainty with the MPU-9250's noise) and its natural frequency (1 % when the plan covers
the resonance); every malformed recording is one sentence naming the file, exit 2,
nothing written."""

from __future__ import annotations

import csv
import json
import shutil
from dataclasses import replace

import numpy as np
import pytest

from fem.case import load_case
from fem.cli import main
from fem.constants import STANDARD_GRAVITY
from fem.experiment.calibrate import calibrate, hann_line, predict
from fem.experiment.outputs import EXPERIMENTAL_KEYS, read_experimental
from fem.experiment.plan import ShakerPlan
from fem.experiment.recordings import RecordingError, read_recordings, write_recordings
from fem.experiment.response import GyroResponse
from fem.experiment.shaker import shake
from fem.pipeline import analyse
from fem.transient.presets import ACCELEROMETER_PRESETS, GYRO_PRESETS, InstrumentChain

IDEAL = InstrumentChain()
G = STANDARD_GRAVITY


@pytest.fixture(scope="module")
def response() -> GyroResponse:
    return GyroResponse(analyse(load_case("cases/l35.yaml", ["mesh.element=beam"])))


@pytest.mark.parametrize("f0", [10.0, 10.037, 10.05, 47.31])
def test_the_hann_line_is_exact_between_bins(f0: float) -> None:
    t = np.arange(2500) / 250.0
    x = 0.7 * np.cos(2 * np.pi * f0 * t + 0.3) + 0.05 * np.cos(2 * np.pi * 2.5 * t)
    line = hann_line(x, 250.0, round(f0))
    assert line.amplitude == pytest.approx(0.7, rel=1e-6)
    assert line.frequency_hz == pytest.approx(f0, abs=1e-6)


def _model_S_j(response, experiment):
    return predict(response, experiment, "L-35")


def test_round_trip_with_ideal_chains_recovers_S_j(response: GyroResponse) -> None:
    plan = ShakerPlan(duration_s=6.0, settling_s=0.5)
    experiment = calibrate(shake(response, plan, IDEAL, IDEAL, 5.0), window_s=2.0)
    model = _model_S_j(response, experiment)
    measured = np.array([r.S_j.mean() for r in experiment.results])
    assert np.max(np.abs(measured / model.S_j - 1)) < 1e-3  # 0.1 %, inside the 1 % asked
    assert experiment.S_j_band_mean == pytest.approx(model.S_j_band_mean, rel=1e-3)
    assert experiment.curve.slope_mV_per_G_s == pytest.approx(
        model.curve.slope_mV_per_G_s, rel=1e-3
    )
    assert experiment.curve.n_points == 40 and experiment.curve.r_squared > 0.99
    # below resonance (the plan stops at 120 Hz) the curvature of S_j still gives f_n
    assert "below resonance" in experiment.natural.method
    assert experiment.natural.frequency_hz == pytest.approx(model.natural_frequency_hz, rel=0.01)


def test_natural_frequency_within_1pct_when_the_plan_covers_resonance(response) -> None:
    fn = float(response.natural_frequencies_hz[0])
    plan = ShakerPlan(
        frequencies_hz=tuple(np.arange(40.0, 260.0, 10.0)),
        levels=(0.1 * G, 0.2 * G),
        duration_s=4.0,
        sampling_hz=1000.0,
        settling_s=1.0,
        calibration_hz=(40.0,),
        max_frequency_hz=300.0,
    )
    experiment = calibrate(shake(response, plan, IDEAL, IDEAL, 5.0), window_s=1.0)
    natural = experiment.natural
    assert natural.damping_uncertainty is not None  # the damping was fitted too
    assert natural.frequency_hz == pytest.approx(fn, rel=0.01)
    assert natural.damping_ratio == pytest.approx(0.02, rel=0.1)
    assert abs(natural.frequency_hz - fn) < max(3 * natural.uncertainty_hz, 0.002 * fn)


def test_round_trip_with_noise_is_within_its_reported_uncertainty(response) -> None:
    """The MPU-9250's noise and quantisation: over ten seeds the recovered S_j band mean is
    within its reported 95 % uncertainty at least eight times, and the errors in units of
    the standard uncertainty scatter like a unit normal (RMS 0.5 to 1.6)."""
    plan = ShakerPlan(
        duration_s=12.0, levels=(0.1 * G, 0.6 * G, 1.2 * G), frequencies_hz=tuple(range(5, 45, 5))
    )
    gyro, accel = GYRO_PRESETS["mpu9250"], ACCELEROMETER_PRESETS["mpu9250"]
    z, inside = [], 0
    for seed in range(10):
        recordings = shake(response, replace(plan, seed=seed), gyro, accel, 5.0)
        experiment = calibrate(recordings, window_s=4.0)
        model = _model_S_j(response, experiment)
        error = experiment.S_j_band_mean - model.S_j_band_mean
        U, k = experiment.S_j_band_mean_uncertainty, experiment.coverage_factor
        assert 0 < U < 0.01 * model.S_j_band_mean and 2.0 < k < 4.5
        inside += abs(error) <= U
        z.append(error / (U / k))
    assert inside >= 8
    assert 0.5 < float(np.sqrt(np.mean(np.square(z)))) < 1.6


def _written(response, tmp_path, **plan):
    directory = tmp_path / "rec"
    directory.mkdir()
    base = dict(frequencies_hz=(10.0, 20.0, 30.0), levels=(0.5 * G,), duration_s=4.0)
    recordings = shake(response, ShakerPlan(**{**base, **plan}), IDEAL, IDEAL, 5.0)
    write_recordings(directory, recordings, 250.0)
    return directory


def test_calibrate_command_writes_the_documented_files(response, tmp_path, capsys) -> None:
    directory = _written(response, tmp_path)
    out = tmp_path / "cal"
    args = [
        "calibrate",
        str(directory),
        "--case",
        "cases/l35.yaml",
        "--set",
        "mesh.element=beam",
        "--window",
        "1",
        "--out",
        str(out),
    ]
    assert main(args) == 0
    assert "S_j" in capsys.readouterr().out
    summary = json.loads((out / "summary.json").read_text())
    for key in EXPERIMENTAL_KEYS:
        assert np.isfinite(summary["experimental"][key])
        assert f"{key}_deviation_pct" in summary["comparison"]
    assert abs(summary["comparison"]["S_j_band_mean_deg_s_per_G_s_deviation_pct"]) < 0.1
    header = (out / "sensitivity_experimental.csv").read_text().splitlines()[0].split(",")
    for column in (
        "frequency_hz",
        "level",
        "accel_amplitude_g",
        "omega_amplitude_deg_s",
        "S_a_deg_s_per_G",
        "S_j_deg_s_per_G_s",
        "S_j_deg_s_per_G_s_spread",
        "model_S_j_deg_s_per_G_s",
    ):
        assert column in header
    for name in (
        "report.md",
        "experiment_calibration.png",
        "experiment_sensitivity.png",
        "experiment_amplitudes.png",
        "experiment_spectrum.png",
    ):
        assert (out / name).is_file()
    values = read_experimental(out)
    assert values["experimental.r_squared"] == summary["experimental"]["r_squared"]
    with pytest.raises(Exception, match="not the summary.json of a jerkfem calibrate run"):
        read_experimental(directory)


def _break(directory, what):
    """Make one recording (the 20 Hz one) or the index malformed in the way ``what`` says."""
    index = directory / "index.csv"
    rows = index.read_text().splitlines()
    name = rows[2].split(",")[0]
    path = directory / name
    lines = path.read_text().splitlines()
    head = lines.index("time_s,accel_g,gyro_deg_s")
    if what == "missing channel":
        lines = [
            *lines[:head],
            "time_s,accel_g",
            *(",".join(x.split(",")[:2]) for x in lines[head + 1 :]),
        ]
    elif what == "uneven sampling":
        t, rest = lines[head + 10].split(",", 1)
        lines[head + 10] = f"{float(t) + 0.002:.6f},{rest}"
    elif what == "index sampling":
        rows[2] = rows[2].rsplit(",", 1)[0] + ",500"
    elif what == "wrong frequency":
        rows[2] = rows[2].replace(",20,", ",25,")
    elif what == "no line":
        lines = [
            *lines[: head + 1],
            *(f"{x.split(',')[0]},{x.split(',')[1]},0" for x in lines[head + 1 :]),
        ]
    elif what == "counts without scale":
        lines[head] = "time_s,accel_g,gyro_counts"
    elif what == "not a number":
        t, _, gyro = lines[head + 5].split(",")
        lines[head + 5] = f"{t},abc,{gyro}"
    elif what == "missing file":
        path.unlink()
    elif what == "too slow":
        rows[2] = rows[2].replace(",20,", ",130,")
    path.write_text("\n".join(lines) + "\n") if path.exists() else None
    index.write_text("\n".join(rows) + "\n")
    return path


@pytest.mark.parametrize(
    ("what", "fragment"),
    [
        ("missing channel", "has no gyroscope channel"),
        ("uneven sampling", "is not uniformly sampled"),
        ("index sampling", "index.csv says 500 Hz"),
        ("wrong frequency", "strongest line is at 20 Hz, not at the nominal 25 Hz"),
        ("no line", "shows no line at 20 Hz"),
        ("counts without scale", "gyro_lsb_per_deg_s"),
        ("not a number", "is not a number"),
        ("missing file", "which is not a file"),
        ("too slow", "too slowly for its 130 Hz"),
    ],
)
def test_a_malformed_recording_is_one_sentence_naming_the_file(
    response, tmp_path, capsys, what: str, fragment: str
) -> None:
    directory = _written(response, tmp_path)
    path = _break(directory, what)
    out = tmp_path / "cal"
    assert main(["calibrate", str(directory), "--window", "1", "--out", str(out)]) == 2
    err = capsys.readouterr().err.strip().splitlines()[-1]  # after the progress lines
    assert err.startswith("error: ") and fragment in err and "Traceback" not in err
    assert ("index.csv" if what == "missing file" else path.name) in err
    assert not out.exists()


def test_no_index_and_no_directory(tmp_path) -> None:
    with pytest.raises(RecordingError, match="is not a directory"):
        read_recordings(tmp_path / "none")
    with pytest.raises(RecordingError, match="has no index.csv"):
        read_recordings(tmp_path)


def test_counts_and_mV_columns_read_with_their_header_scale(response, tmp_path) -> None:
    directory = _written(response, tmp_path)
    reference = read_recordings(directory)
    for path in sorted(directory.glob("rec-*.csv")):
        lines = path.read_text().splitlines()
        head = lines.index("time_s,accel_g,gyro_deg_s")
        body = [x.split(",") for x in lines[head + 1 :]]
        lines = [
            "# accel_lsb_per_g: 16384",
            *lines[:head],
            "time_s,accel_counts,gyro_mV",
            *(f"{t},{float(a) * 16384:.9g},{float(g) * 5:.9g}" for t, a, g in body),
        ]
        path.write_text("\n".join(lines) + "\n")
    again = read_recordings(directory)
    for one, two in zip(reference, again, strict=True):
        assert np.allclose(one.accel_g, two.accel_g, rtol=1e-8)
        assert np.allclose(one.gyro_deg_s, two.gyro_deg_s, rtol=1e-8)
    shutil.rmtree(directory)


def test_the_shipped_shaker_case_end_to_end(tmp_path, capsys) -> None:
    """cases/l35-shaker.yaml (MPU-9250 chains, an imperfect shaker) on the beam model with
    6 s recordings: the calibration recovers the model's S_j within its uncertainty, the
    natural frequency within 1 % although the plan stops below it, and the drive's 2nd
    harmonic at 140 Hz near the 137 Hz resonance shows at 250 - 140 = 110 Hz."""
    recordings, out = tmp_path / "rec", tmp_path / "cal"
    common = ["--set", "mesh.element=beam"]
    shaker = ["shaker", "cases/l35-shaker.yaml", *common, "--set", "shaker.duration=6 s"]
    assert main([*shaker, "--out", str(recordings)]) == 0
    assert main(["calibrate", str(recordings), "--case", "cases/l35-shaker.yaml", *common,
                 "--window", "2", "--out", str(out), "--no-plots"]) == 0  # fmt: skip
    summary = json.loads((out / "summary.json").read_text())
    e, m = summary["experimental"], summary["model"]
    error = abs(e["S_j_band_mean_deg_s_per_G_s"] - m["S_j_band_mean_deg_s_per_G_s"])
    assert error < e["S_j_band_mean_uncertainty_deg_s_per_G_s"]
    assert e["natural_frequency_hz"] == pytest.approx(m["natural_frequency_hz"], rel=0.01)
    with open(out / "sensitivity_experimental.csv", newline="") as fh:
        rows = {(float(r["frequency_hz"]), float(r["level"])): r for r in csv.DictReader(fh)}
    at70 = rows[(70.0, 1.2)]
    assert float(at70["gyro_other_line_hz"]) == pytest.approx(110.0, abs=0.5)
    assert float(at70["gyro_other_line_deg_s"]) > 0.1 * float(at70["omega_amplitude_deg_s"])


def test_an_off_nominal_shaker_frequency_is_found(response) -> None:
    """The shaker runs at 20.37 Hz while the index says 20 Hz: the line is found at its
    true frequency and S_j, which divides by it, is still the model's at 20.37 Hz."""
    plan = ShakerPlan(frequencies_hz=(20.37, 30.0, 40.0), levels=(0.5 * G,), duration_s=6.0,
                      settling_s=1.0, calibration_hz=(20.37, 30.0, 40.0))  # fmt: skip
    recordings = shake(response, plan, IDEAL, IDEAL, 5.0)
    recordings[0] = replace(recordings[0], frequency_hz=20.0)
    result = calibrate(recordings, window_s=2.0).results[0]
    assert result.found_hz == pytest.approx(20.37, abs=1e-6)
    model = predict(response, calibrate(shake(response, plan, IDEAL, IDEAL, 5.0), 2.0), "x")
    assert result.S_j.mean() == pytest.approx(model.S_j[0], rel=1e-4)
