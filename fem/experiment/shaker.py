"""The virtual shaker test: the recordings the paper's test (section 2.5.3) would give
for a model.

For each frequency f and level A of the plan the shaker drives the base with
``a(t) = A (cos(w t + p1) + sum_k d_k cos(k w t + p_k))`` (the harmonics ``d_k`` of the
plan's imperfections, random phases), switched on at rest at t = 0; the recording starts
after the plan's settling time. The gyroscope reads the model's rotation rate: the
steady state at every component's frequency (:class:`~fem.experiment.response.
GyroResponse`, the case's own harmonic method) plus the start-up transient, plus the
plan's spurious line seen directly by the gyroscope. Both signals go through their
measurement chains (:func:`fem.transient.chain.measure`: filter and delay, noise,
saturation, quantisation), sampled at the plan's rate, which replaces the chains' own
output rate (the data acquisition's rate is the recording's). An ideal chain is sampled
exactly; a chain with a filter runs on one grid for every recording, of at least 40
points per period of the plan's highest frequency (an integer multiple of the sampling
rate), and the chain's delay is applied to the exact signals (:func:`output_delay`).

Random numbers (phases, level scatter, chain noise) come from ``numpy.random.
default_rng([seed, recording number, stream])``: a plan with the same seed gives the same
recordings.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import replace

import numpy as np

from fem.constants import RAD_TO_DEG, STANDARD_GRAVITY
from fem.experiment.plan import ShakerPlan
from fem.experiment.recordings import Recording
from fem.experiment.response import GyroResponse
from fem.transient.chain import butterworth_delay, measure
from fem.transient.presets import InstrumentChain

POINTS_PER_PERIOD = 40  # of the plan's highest frequency, on a non-ideal chain's grid


def recording_name(index: int, freq_hz: float, level_g: float) -> str:
    return f"rec-{index:03d}-{freq_hz:g}Hz-{level_g:.4g}G.csv"


def output_delay(chain: InstrumentChain) -> tuple[float, InstrumentChain]:
    """The pure delay a chain adds after its low-pass (its datasheet delay less the
    filter's own), and the chain without it: the shaker applies that delay to its exact
    signals instead of letting :func:`~fem.transient.chain.measure` interpolate them (the
    linear interpolation would lose up to (w dt)^2 / 8 of the amplitude)."""
    filtered = butterworth_delay(chain.bandwidth_hz) if chain.bandwidth_hz is not None else 0.0
    return max((chain.delay_s or 0.0) - filtered, 0.0), replace(chain, delay_s=None)


def fine_factor(chain: InstrumentChain, sampling_hz: float, freq_hz: float) -> int:
    """How many grid points per output sample the chain's input needs."""
    if chain.bandwidth_hz is None:
        return 1
    return max(2, math.ceil(POINTS_PER_PERIOD * freq_hz / sampling_hz))


def base_signal(freq_hz: float, amplitudes: np.ndarray, t: np.ndarray) -> np.ndarray:
    """The base acceleration (m/s^2): component k (from 1) is ``Re(amplitudes[k-1]
    e^{i k w t})``."""
    return _sines(2 * np.pi * freq_hz * np.arange(1, amplitudes.size + 1), amplitudes, t)


def _sines(w: np.ndarray, amplitudes: np.ndarray, t: np.ndarray) -> np.ndarray:
    """sum_k Re(amplitudes[k] e^{i w[k] t})."""
    out = np.zeros_like(t)
    for wk, ak in zip(w, amplitudes, strict=True):
        out += abs(ak) * np.cos(wk * t + np.angle(ak))
    return out


def gyro_signal(
    response: GyroResponse,
    freq_hz: float,
    amplitudes: np.ndarray,
    theta: np.ndarray,
    t: np.ndarray,
) -> np.ndarray:
    """The gyroscope's ideal rotation rate (rad/s) under :func:`base_signal` switched on at
    rest at t = 0: each component's steady state (``theta`` per unit acceleration at its
    frequency) plus its start-up transient."""
    orders = np.arange(1, amplitudes.size + 1)
    w = 2 * np.pi * freq_hz * orders
    out = _sines(w, 1j * w * theta * amplitudes, t)
    for k, amplitude in zip(orders, amplitudes, strict=True):
        out += response.startup_rate(freq_hz * k, amplitude, t)
    return out


def shake(
    response: GyroResponse,
    plan: ShakerPlan,
    gyroscope: InstrumentChain,
    accelerometer: InstrumentChain,
    gyro_mV_per_deg_s: float | None,
    notes: tuple[str, ...] = (),
    echo: Callable[[str], None] | None = None,
) -> list[Recording]:
    """Every recording of the plan (frequency-major, levels in order)."""
    imp = plan.imperfections
    orders = np.arange(1, len(imp.harmonics) + 2)
    weights = np.concatenate([[1.0], np.asarray(imp.harmonics, float)])
    freqs = np.asarray(plan.frequencies_hz, float)
    theta = response.theta_per_accel(np.outer(freqs, orders).ravel()).reshape(freqs.size, -1)
    gyro = replace(gyroscope, sampling_rate_hz=plan.sampling_hz)
    accel = replace(accelerometer, sampling_rate_hz=plan.sampling_hz)
    n_out = int(round(plan.duration_s * plan.sampling_hz))
    skip = int(round(plan.settling_s * plan.sampling_hz))
    calibration = {round(f, 9) for f in plan.calibration_hz}
    out: list[Recording] = []
    index = 0
    for i, f in enumerate(freqs):
        for level in plan.levels:
            index += 1
            rng = np.random.default_rng([plan.seed, index, 0])
            phases = rng.uniform(0, 2 * np.pi, orders.size)
            scale = 1.0 + imp.level_scatter * rng.standard_normal() if imp.level_scatter else 1.0
            amplitudes = level * scale * weights * np.exp(1j * phases)  # m/s^2, complex
            spurious_phase = rng.uniform(0, 2 * np.pi)
            channels = {}
            for name, chain, stream in (("gyro", gyro, 1), ("accel", accel, 2)):
                delay, chain = output_delay(chain)
                m = fine_factor(chain, plan.sampling_hz, freqs.max())
                dt = 1.0 / (plan.sampling_hz * m)
                t = np.arange((skip + n_out - 1) * m + 1) * dt
                ts = np.maximum(t - delay, 0.0)  # the chain's output delay, exactly
                ideal = (
                    base_signal(f, amplitudes, ts)
                    if name == "accel"
                    else gyro_signal(response, f, amplitudes, theta[i], ts)
                )
                if name == "gyro" and imp.spurious_hz is not None and imp.spurious_rad_s:
                    ideal += imp.spurious_rad_s * np.cos(
                        2 * np.pi * imp.spurious_hz * ts + spurious_phase
                    )
                ideal[t < delay] = 0.0  # at rest before the shaker starts
                measured = measure(
                    chain, ideal, dt, np.random.default_rng([plan.seed, index, stream])
                )
                channels[name] = measured
                if measured.saturated_at is not None and echo is not None:
                    echo(
                        f"warning: the {name} saturates at {measured.saturated_at:.3g} s in the "
                        f"recording at {f:g} Hz, {level / STANDARD_GRAVITY:.4g} G"
                    )
            g, a = channels["gyro"], channels["accel"]
            level_g = level / STANDARD_GRAVITY
            out.append(
                Recording(
                    file=recording_name(index, f, level_g),
                    frequency_hz=float(f),
                    level_g=level_g,
                    time_s=np.arange(n_out) / plan.sampling_hz,
                    accel_g=a.value[skip : skip + n_out] / STANDARD_GRAVITY,
                    gyro_deg_s=g.value[skip : skip + n_out] * RAD_TO_DEG,
                    calibration=round(float(f), 9) in calibration,
                    gyro_mV_per_deg_s=gyro_mV_per_deg_s,
                    notes=(f"jerkfem shaker: {f:g} Hz at {level_g:.4g} G (nominal)", *notes),
                )
            )
    return out
