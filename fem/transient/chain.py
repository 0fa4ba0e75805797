"""A sensor's measurement chain applied to its ideal signal (SI units, on the
integration grid): low-pass filter and delay, output sampling, noise, saturation,
quantisation, in that order (the order of the hardware: the MEMS's analog front end and
DLPF, then the ADC at the output data rate).

- Low-pass: a second-order Butterworth at the bandwidth (bilinear transform at the
  integration step), whose own low-frequency group delay (sqrt(2) / (2 pi f_c)) is
  topped up by a pure delay to the datasheet's delay when that is longer.
- Noise: white, Gaussian, of the chain's one-sided density: added before the filter
  when there is one (the filter shapes it, as in the part), otherwise at the output
  rate with standard deviation density * sqrt(rate / 2). Reproducible from the seed.
- Saturation: clipped at +-full scale; the first saturated time is reported.
- Quantisation: a digital output is rounded to whole LSBs.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from scipy import signal

from fem.transient.presets import InstrumentChain


@dataclass(frozen=True)
class Measured:
    """A chain's output: ``time`` (s) and ``value`` (SI) at its output samples."""

    time: np.ndarray
    value: np.ndarray
    saturated_at: float | None  # first saturated time, s (None: never)
    filter_delay_s: float  # total delay of the low-pass and the added delay


def butterworth_delay(bandwidth_hz: float) -> float:
    """Low-frequency group delay of a second-order Butterworth low-pass, s."""
    return np.sqrt(2.0) / (2 * np.pi * bandwidth_hz)


def measure(
    chain: InstrumentChain, ideal: np.ndarray, dt: float, rng: np.random.Generator
) -> Measured:
    """The chain's output for the ideal signal ``ideal`` sampled every ``dt`` s."""
    x = np.asarray(ideal, float)
    t = np.arange(x.size) * dt
    delay = 0.0
    if chain.bandwidth_hz is not None and chain.bandwidth_hz < 0.5 / dt:
        if chain.noise_density is not None:
            x = x + rng.standard_normal(x.size) * chain.noise_density * np.sqrt(0.5 / dt)
        b, a = signal.butter(2, chain.bandwidth_hz, fs=1.0 / dt)
        x = signal.lfilter(b, a, x)
        delay = butterworth_delay(chain.bandwidth_hz)
        noise_added = True
    else:
        noise_added = False
    extra = max((chain.delay_s or 0.0) - delay, 0.0)
    delay += extra
    if chain.sampling_rate_hz is not None:
        t_out = np.arange(0.0, t[-1] + 1e-12, 1.0 / chain.sampling_rate_hz)
    else:
        t_out = t
    # sample the (delayed) signal at the output times: value(t) = x(t - extra)
    y = np.interp(t_out - extra, t, x, left=0.0)
    if chain.noise_density is not None and not noise_added:
        rate = 1.0 / (t_out[1] - t_out[0])
        y = y + rng.standard_normal(y.size) * chain.noise_density * np.sqrt(0.5 * rate)
    saturated_at = None
    if chain.full_scale is not None:
        over = np.flatnonzero(np.abs(y) >= chain.full_scale)
        if over.size:
            saturated_at = float(t_out[over[0]])
        y = np.clip(y, -chain.full_scale, chain.full_scale)
    if chain.lsb_per_unit is not None:
        y = np.round(y * chain.lsb_per_unit) / chain.lsb_per_unit
    return Measured(t_out, y, saturated_at, delay)
