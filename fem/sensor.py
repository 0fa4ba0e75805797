"""Gyroscope reading -> the jerk sensor's sensitivities and calibration (paper 2.2, 2.4.5).

Per unit base acceleration a (m/s^2) the model gives the gyroscope rotation theta(w)
(complex, rad). The gyroscope reads Omega = i w theta, so

    S_a = |Omega| / |a|          ((deg/s)/G)
    S_j = |Omega| / |j| = |theta| / |a|   with j = i w a  ((deg/s)/(G/s)),

and the phase of S_j is the phase of theta (that of S_a is 90 degrees more). In the
electrical domain both are multiplied by the gyroscope sensitivity (mV/(deg/s)).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from fem.constants import RAD_TO_DEG, STANDARD_GRAVITY

G_ACCEL = STANDARD_GRAVITY  # m/s^2 per G (the name other modules import from here)


@dataclass(frozen=True)
class Sensitivity:
    """Sensitivities over frequency (arrays of the sweep's frequencies)."""

    freq_hz: np.ndarray
    S_a_deg_s_per_G: np.ndarray
    S_a_phase_deg: np.ndarray
    S_j_deg_s_per_G_s: np.ndarray
    S_j_phase_deg: np.ndarray
    S_a_mV_per_G: np.ndarray
    S_j_mV_per_G_s: np.ndarray


def sensitivities(
    freq_hz: np.ndarray, theta_per_accel: np.ndarray, gyro_mV_per_deg_s: float
) -> Sensitivity:
    """S_a and S_j from the rotation per unit acceleration (rad per m/s^2)."""
    w = 2 * np.pi * np.asarray(freq_hz, float)
    theta_per_G = np.asarray(theta_per_accel) * G_ACCEL
    omega_per_G = 1j * w * theta_per_G
    s_j = np.abs(theta_per_G) * RAD_TO_DEG
    s_a = np.abs(omega_per_G) * RAD_TO_DEG
    phase_j = np.angle(theta_per_G, deg=True)
    phase_a = np.angle(omega_per_G, deg=True)
    phase_a = np.where(w > 0, phase_a, phase_j + 90.0)
    return Sensitivity(
        np.asarray(freq_hz, float), s_a, phase_a, s_j, phase_j,
        s_a * gyro_mV_per_deg_s, s_j * gyro_mV_per_deg_s,
    )  # fmt: skip


@dataclass(frozen=True)
class BandStats:
    band_hz: tuple[float, float]
    mean: float
    minimum: float
    maximum: float
    variation_pct: float  # (max - min) / mean * 100
    n_points: int


def band_statistics(freq_hz: np.ndarray, values: np.ndarray, band_hz) -> BandStats:
    """Mean (trapezoidal over frequency), extrema and spread of ``values`` in the band."""
    f = np.asarray(freq_hz, float)
    v = np.asarray(values, float)
    sel = (f >= band_hz[0]) & (f <= band_hz[1])
    fs, vs = f[sel], v[sel]
    mean = float(np.trapezoid(vs, fs) / (fs[-1] - fs[0])) if fs.size > 1 else float(vs.mean())
    return BandStats(
        (float(band_hz[0]), float(band_hz[1])), mean, float(vs.min()), float(vs.max()),
        float((vs.max() - vs.min()) / mean * 100.0), int(fs.size),
    )  # fmt: skip


@dataclass(frozen=True)
class Calibration:
    """Theoretical calibration curve: output voltage against input jerk."""

    freq_hz: np.ndarray  # per point
    accel_g: np.ndarray
    jerk_G_s: np.ndarray
    jerk_m_s3: np.ndarray
    omega_deg_s: np.ndarray
    voltage_mV: np.ndarray
    slope_mV_per_G_s: float
    intercept_mV: float
    r_squared: float
    slope_through_origin_mV_per_G_s: float
    linearity_pct: float  # max |V - fit| / full-scale V * 100
    max_jerk_G_s: float  # jerk at which |Omega| reaches the gyroscope range (band's top S_j)
    max_jerk_frequency_hz: float

    @property
    def n_points(self) -> int:
        return int(self.freq_hz.size)


def calibration_curve(
    freqs_hz: np.ndarray,
    accels_g: np.ndarray,
    s_j_at: np.ndarray,
    gyro_mV_per_deg_s: float,
    gyro_range_deg_s: float,
    s_j_band_max: float,
    s_j_band_max_freq_hz: float,
) -> Calibration:
    """Every (frequency, level) pair: j = w a, Omega = S_j(f) j, V = Omega * sensitivity.

    ``s_j_at`` holds S_j ((deg/s)/(G/s)) at ``freqs_hz``; the fit is V = slope j + b by
    least squares; the maximum measurable jerk is gyro range / max S_j in the band.
    """
    f, a = np.meshgrid(np.asarray(freqs_hz, float), np.asarray(accels_g, float), indexing="ij")
    s = np.broadcast_to(np.asarray(s_j_at, float)[:, None], f.shape)
    jerk = 2 * np.pi * f * a
    omega = s * jerk
    volt = omega * gyro_mV_per_deg_s
    x, y = jerk.ravel(), volt.ravel()
    slope, intercept = np.polyfit(x, y, 1)
    fit = slope * x + intercept
    ss_res = float(np.sum((y - fit) ** 2))
    ss_tot = float(np.sum((y - y.mean()) ** 2))
    r2 = 1.0 - ss_res / ss_tot if ss_tot > 0 else 1.0
    slope0 = float(x @ y / (x @ x))
    linearity = float(np.max(np.abs(y - fit)) / np.max(np.abs(y)) * 100.0)
    max_jerk = gyro_range_deg_s / s_j_band_max
    return Calibration(
        f.ravel(), a.ravel(), x, x * G_ACCEL, omega.ravel(), y, float(slope), float(intercept),
        r2, slope0, linearity, float(max_jerk), float(s_j_band_max_freq_hz),
    )  # fmt: skip
