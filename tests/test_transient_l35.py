"""The transient analysis on a coarse L-35: modal superposition against direct Newmark
integration, the steady state of a long sine against the harmonic sweep, independence
from the resampling factor, and the jerk estimate of an ideal gyroscope."""

import dataclasses

import numpy as np
import pytest

from fem.case import load_case
from fem.constants import RAD_TO_DEG
from fem.pipeline import analyse
from fem.transient.analysis import case_transient
from fem.transient.examples import example_record
from fem.transient.records import read_record

COARSE = ["mesh.size=2.5 mm", "harmonic.points=61", "output.render=false"]


@pytest.fixture(scope="module")
def coarse():
    case = load_case("cases/l35-transient.yaml", COARSE)
    return analyse(case)


def _static_unit(an):
    return an.static.q / an.static.accel


def _run(an, record, **changes):
    case = an.case
    if changes:
        case = dataclasses.replace(case, transient=dataclasses.replace(case.transient, **changes))
    return case_transient(case, an.model, an.modal, an.harmonic, _static_unit(an), record)


def _csv(path, t, accel_g):
    rows = "\n".join(f"{ti:.9f},{ai:.12g}" for ti, ai in zip(t, accel_g, strict=True))
    path.write_text(f"time_s,accel_g\n{rows}\n")
    return path


def test_the_run_fills_the_analysis(coarse):
    tr = coarse.transient
    assert tr is not None and tr.method == "modal"
    assert tr.metrics["peak_ground_acceleration_g"] == pytest.approx(0.5, rel=1e-12)
    assert tr.gyroscope.time[1] == pytest.approx(1 / 250)
    assert 0 < tr.metrics["peak_angular_velocity_deg_s"] < 250
    assert tr.metrics["saturated"] is False


def test_steady_sine_equals_the_harmonic_amplitude(coarse, tmp_path):
    f = 20.0
    t = np.arange(0, 6.0, 1e-3)
    path = _csv(tmp_path / "sine.csv", t, np.sin(2 * np.pi * f * t))
    tr = _run(coarse, read_record(path), scale_to_pga=None)
    late = tr.record.time > 4.0
    amplitude = np.max(np.abs(tr.omega_ideal[late])) * RAD_TO_DEG  # deg/s at 1 G
    c = coarse.harmonic.calibration
    at = np.flatnonzero((c.freq_hz == f) & np.isclose(c.accel_g, 1.0))[0]
    assert amplitude == pytest.approx(c.omega_deg_s[at], rel=5e-3)


def test_peak_rate_does_not_depend_on_the_resampling(coarse):
    record = read_record(example_record("knet_akita"), "EW")
    an = coarse

    def peak(factor):
        tr = case_transient(
            an.case, an.model, an.modal, an.harmonic, _static_unit(an), record, factor
        )
        return np.max(np.abs(tr.omega_ideal)), tr.record.time_step

    peaks = [peak(factor) for factor in (None, 20, 40, 80)]
    assert len({step for _, step in peaks}) == 4  # the automatic step is none of the others
    values = [p for p, _ in peaks]
    assert max(values) / min(values) - 1 < 5e-3


def test_ideal_gyroscope_recovers_the_jerk_in_band(coarse, tmp_path):
    t = np.arange(0, 8.0, 2e-3)
    accel = 0.3 * np.sin(2 * np.pi * 5 * t) * np.sin(np.pi * t / 8) ** 2
    path = _csv(tmp_path / "burst.csv", t, accel)
    ideal = ["sensor.gyroscope.preset=ideal", "sensor.accelerometer.preset=ideal"]
    case = load_case("cases/l35-transient.yaml", [*COARSE, *ideal])
    case = dataclasses.replace(
        case, transient=dataclasses.replace(case.transient, scale_to_pga=None)
    )
    tr = case_transient(case, coarse.model, coarse.modal, coarse.harmonic,
                        _static_unit(coarse), read_record(path))  # fmt: skip
    m = tr.metrics
    # the estimate divides by the calibration's S_j (10-40 Hz): at 5 Hz the error is the
    # ratio of the two sensitivities
    s = coarse.harmonic.sensitivity
    at_5_hz = s.S_j_deg_s_per_G_s[np.argmin(np.abs(coarse.harmonic.freq_hz - 5.0))]
    expected_pct = abs(at_5_hz / tr.S_j_deg_s_per_G_s - 1) * 100
    assert m["jerk_rms_error_pct"] == pytest.approx(expected_pct, abs=0.3)
    assert m["jerk_correlation"] > 0.999
    assert abs(m["jerk_lag_s"]) <= 2 * tr.record.time_step
    assert m["accelerometer_jerk_rms_error_pct"] < 0.5
    peak_true = 0.3 * 2 * np.pi * 5  # G/s, about
    assert m["peak_jerk_G_s"] == pytest.approx(peak_true, rel=0.05)
    assert m["min_detectable_jerk_G_s"] == 0.0 and m["above_noise_floor"]


@pytest.mark.slow
def test_modal_agrees_with_full_newmark(coarse):
    record = read_record(example_record("knet_akita"), "EW")
    # the strongest 3 s of the record
    i = int(np.argmax(np.abs(record.accel - record.accel.mean())))
    window = dataclasses.replace(record, accel=record.accel[i - 150 : i + 150])
    modal = _run(coarse, window, method="modal").omega_ideal
    full = _run(coarse, window, method="full").omega_ideal
    assert np.max(np.abs(full)) == pytest.approx(np.max(np.abs(modal)), rel=5e-3)
    assert np.sqrt(np.mean(full**2)) == pytest.approx(np.sqrt(np.mean(modal**2)), rel=5e-3)
