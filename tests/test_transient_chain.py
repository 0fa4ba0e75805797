"""The measurement chain: delay, noise density, saturation, quantisation, presets."""

import numpy as np
import pytest

from fem.case import load_case
from fem.constants import RAD_TO_DEG, STANDARD_GRAVITY
from fem.transient.analysis import min_detectable_jerk
from fem.transient.chain import measure
from fem.transient.presets import ACCELEROMETER_PRESETS, GYRO_PRESETS, InstrumentChain

DT = 1e-4


def test_ideal_chain_passes_the_signal_unchanged():
    x = np.sin(np.linspace(0, 20, 5000))
    out = measure(InstrumentChain(), x, DT, np.random.default_rng(0))
    np.testing.assert_array_equal(out.value, x)
    assert out.saturated_at is None and out.filter_delay_s == 0.0


def test_low_pass_delay_matches_the_datasheet():
    chain = GYRO_PRESETS["mpu9250"]
    t = np.arange(0, 4, DT)
    f = 2.0  # well inside the band: the chain is a pure delay there
    x = np.sin(2 * np.pi * f * t)
    noiseless = InstrumentChain(bandwidth_hz=92.0, delay_s=3.9e-3, sampling_rate_hz=250.0)
    out = measure(noiseless, x, DT, np.random.default_rng(0))
    late = out.time > 1.0
    expected = np.sin(2 * np.pi * f * (out.time[late] - 3.9e-3))
    assert np.max(np.abs(out.value[late] - expected)) < 2e-3
    assert out.filter_delay_s == pytest.approx(3.9e-3)
    assert chain.delay_s == 3.9e-3 and chain.sampling_rate_hz == 250.0


def test_noise_has_the_declared_density_and_the_seed_repeats_it():
    density = 0.01 / RAD_TO_DEG  # rad/s/sqrt(Hz)
    chain = InstrumentChain(noise_density=density, sampling_rate_hz=250.0)
    zero = np.zeros(200_000)
    a = measure(chain, zero, 1e-3, np.random.default_rng([3, 0])).value
    b = measure(chain, zero, 1e-3, np.random.default_rng([3, 0])).value
    np.testing.assert_array_equal(a, b)
    assert np.std(a) == pytest.approx(density * np.sqrt(125.0), rel=0.02)


def test_saturation_and_quantisation():
    chain = GYRO_PRESETS["mpu9250"]
    lsb = 1 / (131 * RAD_TO_DEG)
    x = np.linspace(0, 300, 2501) / RAD_TO_DEG  # a ramp to 300 deg/s over 1 s
    quiet = InstrumentChain(lsb_per_unit=chain.lsb_per_unit, full_scale=chain.full_scale)
    out = measure(quiet, x, 4e-4, np.random.default_rng(0))
    assert out.saturated_at == pytest.approx(250 / 300, abs=1e-3)
    assert np.max(out.value) * RAD_TO_DEG == pytest.approx(250.0, abs=0.01)
    steps = np.round(out.value / lsb)
    np.testing.assert_allclose(out.value / lsb, steps, atol=1e-6)


def test_minimum_detectable_jerk_from_noise_density():
    chain = GYRO_PRESETS["mpu9250"]
    S_j = 0.04  # (deg/s)/(G/s)
    floor = min_detectable_jerk(chain, (0.1, 40.0), S_j)
    noise = 0.01 * np.sqrt(39.9)
    quant = (1 / 131) / np.sqrt(12) * np.sqrt(39.9 / 125)
    assert floor == pytest.approx(np.hypot(noise, quant) / S_j, rel=1e-9)
    assert min_detectable_jerk(InstrumentChain(), (0.1, 40.0), S_j) == 0.0


def test_case_presets_and_explicit_keys():
    case = load_case(
        "cases/l35.yaml",
        [
            "sensor.gyroscope.preset=mpu9250",
            "sensor.gyroscope.bandwidth=41 Hz",
            "sensor.accelerometer={preset: mpu9250, noise_density: 400 uG/sqrt(Hz)}",
            "sensor.seed=7",
        ],
    )
    gyro, acc = case.sensor.gyro_chain, case.sensor.accelerometer_chain
    assert gyro.lsb_per_unit == pytest.approx(131 * RAD_TO_DEG)
    assert gyro.bandwidth_hz == 41.0 and gyro.delay_s == 3.9e-3
    assert gyro.analog_scale is None
    assert acc.noise_density == pytest.approx(400e-6 * STANDARD_GRAVITY)
    assert acc.delay_s == ACCELEROMETER_PRESETS["mpu9250"].delay_s == 7.8e-3
    assert case.sensor.seed == 7
    plain = load_case("cases/l35.yaml")
    assert plain.sensor.gyro_chain.noise_density is None
    assert plain.sensor.gyro_chain.analog_scale == pytest.approx(plain.sensor.gyro_sensitivity)
    assert plain.sensor.accelerometer_chain == InstrumentChain()
    assert plain.transient is None
