"""The virtual shaker test: the plan (the paper's by default, refused when the shaker
cannot do it), the recordings' signals (exact steady state of the model, the start-up
transient cross-checked against the time integrator, the imperfections, the seeds), and
``jerkfem shaker`` on the command line."""

from __future__ import annotations

import json
from dataclasses import replace

import numpy as np
import pytest

from fem.case import load_case
from fem.cli import main
from fem.constants import STANDARD_GRAVITY
from fem.errors import CaseError
from fem.experiment.calibrate import hann_line
from fem.experiment.plan import Imperfections, ShakerPlan
from fem.experiment.response import GyroResponse
from fem.experiment.shaker import gyro_signal, shake
from fem.pipeline import analyse
from fem.transient.integrate import modal_response
from fem.transient.presets import GYRO_PRESETS, InstrumentChain

BEAM = ["mesh.element=beam"]
IDEAL = InstrumentChain()


@pytest.fixture(scope="module")
def response() -> GyroResponse:
    return GyroResponse(analyse(load_case("cases/l35.yaml", BEAM)))


def test_the_default_plan_is_the_papers() -> None:
    plan = load_case("cases/l35.yaml", ["shaker={}"]).shaker
    assert plan == ShakerPlan()
    assert plan.frequencies_hz == tuple(range(5, 121, 5)) and len(plan.frequencies_hz) == 24
    assert plan.calibration_hz == tuple(range(5, 41, 5))
    levels_g = np.array(plan.levels) / STANDARD_GRAVITY
    assert levels_g.size == 5 and levels_g.min() == pytest.approx(0.1)
    assert levels_g.max() == pytest.approx(1.2)
    assert (plan.duration_s, plan.sampling_hz, plan.n_recordings) == (60.0, 250.0, 120)
    assert load_case("cases/l35.yaml").shaker is None  # no section: the command uses ShakerPlan()


@pytest.mark.parametrize(
    ("override", "key", "fragment"),
    [
        ("shaker={levels: [2 G]}", "shaker.levels[0]", "39.7 mm stroke"),
        ("shaker={frequencies: [130 Hz]}", "shaker.frequencies[0]", "max_frequency"),
        ("shaker={sampling: 200 Hz}", "shaker.frequencies[19]", "Nyquist"),
        ("shaker={calibration_set: [7 Hz]}", "shaker.calibration_set[0]", "subset"),
        (
            "shaker={imperfections: {harmonics: [1.5]}}",
            "shaker.imperfections.harmonics[0]",
            "fraction",
        ),
        (
            "shaker={imperfections: {spurious_amplitude: 1 deg/s}}",
            "shaker.imperfections.spurious_frequency",
            "frequency",
        ),
        ("shaker={duration: -1 s}", "shaker.duration", ""),
        ("shaker={sead: 3}", "shaker.sead", "seed"),
    ],
)
def test_a_plan_the_shaker_cannot_do_is_refused(override: str, key: str, fragment: str) -> None:
    with pytest.raises(CaseError) as err:
        load_case("cases/l35.yaml", [override])
    assert err.value.key == key and fragment in str(err.value)


def test_an_ideal_recording_is_the_models_steady_state(response: GyroResponse) -> None:
    plan = ShakerPlan(
        frequencies_hz=(20.0, 110.0),
        levels=(0.5 * STANDARD_GRAVITY,),
        duration_s=6.0,
        settling_s=1.0,
    )
    recordings = shake(response, plan, IDEAL, IDEAL, 5.0)
    assert [r.frequency_hz for r in recordings] == [20.0, 110.0]
    for rec in recordings:
        assert rec.time_s.size == 1500 and rec.sampling_hz == pytest.approx(250.0)
        a = hann_line(rec.accel_g, 250.0, rec.frequency_hz)
        g = hann_line(rec.gyro_deg_s, 250.0, rec.frequency_hz)
        theta = response.theta_per_accel([rec.frequency_hz])[0]
        omega_deg_s = 2 * np.pi * rec.frequency_hz * abs(theta) * 0.5 * STANDARD_GRAVITY
        assert a.amplitude == pytest.approx(0.5, rel=1e-6)
        assert g.amplitude == pytest.approx(np.degrees(omega_deg_s), rel=1e-6)


def test_the_start_up_transient_matches_the_time_integrator(response: GyroResponse) -> None:
    """A sine switched on at rest: steady state + the closed-form start-up transient equals
    the exact first-order-hold modal integration of fem.transient (same modal model)."""
    f, dt = 60.0, 1.0 / 20000
    t = np.arange(int(0.3 / dt)) * dt
    amplitude = np.array([2.0 * np.exp(0.7j)])
    theta = response.theta_per_accel([f])
    ours = gyro_signal(response, f, amplitude, theta, t)
    accel = (amplitude[0] * np.exp(2j * np.pi * f * t)).real
    integrated = modal_response(*response.modal_readout(), accel, dt).velocity[0]
    scale = np.max(np.abs(integrated))
    assert np.max(np.abs(ours - integrated)) < 2e-3 * scale
    steady = gyro_signal(response, f, amplitude, theta, t + 100.0)  # long after: no transient
    assert np.max(np.abs(ours[:200] - steady[:200])) > 0.05 * scale  # the transient is there


def test_imperfections_appear_where_they_should(response: GyroResponse) -> None:
    imperfect = Imperfections(harmonics=(0.05,), spurious_hz=3.0, spurious_rad_s=np.radians(0.2))
    plan = ShakerPlan(
        frequencies_hz=(20.0,),
        levels=(STANDARD_GRAVITY,),
        duration_s=10.0,
        settling_s=1.0,
        imperfections=imperfect,
    )
    rec = shake(response, plan, IDEAL, IDEAL, None)[0]
    assert hann_line(rec.accel_g, 250.0, 40.0).amplitude == pytest.approx(0.05, rel=1e-4)
    assert hann_line(rec.gyro_deg_s, 250.0, 3.0).amplitude == pytest.approx(0.2, rel=1e-3)
    theta40 = abs(response.theta_per_accel([40.0])[0])
    expected = np.degrees(2 * np.pi * 40 * theta40 * 0.05 * STANDARD_GRAVITY)
    assert hann_line(rec.gyro_deg_s, 250.0, 40.0).amplitude == pytest.approx(expected, rel=1e-3)


def test_the_same_seed_gives_the_same_recordings(response: GyroResponse) -> None:
    noisy = GYRO_PRESETS["mpu9250"]
    plan = ShakerPlan(frequencies_hz=(10.0,), levels=(STANDARD_GRAVITY,), duration_s=2.0)
    one = shake(response, plan, noisy, IDEAL, None)[0]
    two = shake(response, plan, noisy, IDEAL, None)[0]
    other = shake(response, replace(plan, seed=1), noisy, IDEAL, None)[0]
    assert np.array_equal(one.gyro_deg_s, two.gyro_deg_s)
    assert not np.array_equal(one.gyro_deg_s, other.gyro_deg_s)
    # the chain is fem.transient's: quantised to the MPU-9250's 1/131 deg/s
    counts = one.gyro_deg_s * 131.0
    assert np.allclose(counts, np.round(counts), atol=1e-6)


def test_shaker_command_writes_the_documented_recordings(tmp_path, capsys) -> None:
    out = tmp_path / "rec"
    plan = "shaker={frequencies: [10 Hz, 50 Hz], levels: [0.2 G, 1 G], duration: 4 s}"
    args = ["shaker", "cases/l35.yaml", "--set", BEAM[0], "--set", plan, "--out", str(out)]
    assert main(args) == 0
    assert "4 recordings" in capsys.readouterr().out
    index = (out / "index.csv").read_text().splitlines()
    assert index[0] == "file,frequency_hz,level_g,calibration,sampling_hz"
    assert len(index) == 5 and index[1].split(",")[1:] == ["10", "0.2", "1", "250"]
    first = (out / index[1].split(",")[0]).read_text().splitlines()
    assert "# gyro_mV_per_deg_s: 5" in first
    assert "time_s,accel_g,gyro_deg_s" in first
    assert len(first) - first.index("time_s,accel_g,gyro_deg_s") - 1 == 1000
    info = json.loads((out / "shaker.json").read_text())
    assert info["recordings"] == 4 and info["chains"]["gyroscope"].startswith("ideal")


def test_shaker_without_a_harmonic_section_is_one_sentence(tmp_path, capsys) -> None:
    out = tmp_path / "rec"
    args = [
        "shaker",
        "cases/l35.yaml",
        "--set",
        BEAM[0],
        "--set",
        "harmonic=null",
        "--out",
        str(out),
    ]
    assert main(args) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert err[-1].startswith("error: harmonic:") and "damping" in err[-1]
    assert not out.exists()


def test_a_plan_too_large_to_write_is_refused_before_solving(tmp_path, capsys) -> None:
    out = tmp_path / "rec"
    plan = "shaker={duration: 100000 s, sampling: 10 kHz}"
    args = ["shaker", "cases/l35.yaml", "--set", BEAM[0], "--set", plan, "--out", str(out)]
    assert main(args) == 2
    err = capsys.readouterr().err.strip().splitlines()[-1]
    assert err.startswith("error: shaker:") and "GB of CSV" in err and "--force" in err
    assert not out.exists()
