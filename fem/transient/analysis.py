"""The sensor under a ground-motion record: the gyroscope's rotation rate, its measurement
chain, the jerk recovered with the calibration, and how close it is to the true jerk (and
to the jerk of a differentiated accelerometer).

Definitions (what the outputs mean):

- integration step: the record's step divided by the smallest integer that brings it to
  at most 1/(20 f_1) (20 steps per period of the first mode), the record resampled to it
  band-limited (:func:`fem.transient.records.resampled`);
- true jerk: the derivative of the baseline-corrected, resampled record by second-order
  central differences (``numpy.gradient``) at the integration step;
- jerk estimate: ``s * Omega_measured / S_j`` with ``S_j`` the calibration's slope through
  the origin in (deg/s)/(G/s) and ``s`` the sign of the gyroscope's static response to a
  positive base acceleration (so that the estimate has the jerk's sign);
- accelerometer jerk: the accelerometer chain's output differentiated by central
  differences at its own output rate;
- errors: both signals band-passed to the sensor band (4th-order Butterworth, zero phase)
  at the estimate's sample times; RMS of the difference in % of the true jerk's RMS; the
  correlation is Pearson's at zero lag and the lag the shift of the cross-correlation's peak
  (positive: the estimate is late);
- minimum detectable jerk: the gyroscope chain's in-band noise (noise density over the
  band, plus the quantisation step's q^2/12 spread over the output's Nyquist band) divided
  by S_j.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from pathlib import Path

import numpy as np
import scipy.sparse as sp
from scipy import signal

from fem.constants import RAD_TO_DEG, STANDARD_GRAVITY
from fem.resources import check_transient_steps
from fem.solve.harmonic import DampingModel
from fem.transient.chain import Measured, measure
from fem.transient.examples import record_path
from fem.transient.integrate import Response, modal_response, newmark_response
from fem.transient.presets import InstrumentChain
from fem.transient.records import Record, prepared_record, read_record

STEPS_PER_PERIOD = 20  # integration steps per period of the first mode (at least)


@dataclass(frozen=True, kw_only=True)
class TransientResult:
    """The transient analysis of one record (time series in SI on their own grids)."""

    record: Record  # baseline-corrected, scaled, resampled (its processing listed)
    method: str
    damping_note: str
    direction: str
    S_j_deg_s_per_G_s: float
    true_jerk: np.ndarray  # m/s^3 at the integration step
    omega_ideal: np.ndarray  # rad/s at the integration step
    gyroscope: Measured  # rad/s at the gyroscope's output times
    accelerometer: Measured  # m/s^2 at the accelerometer's output times
    jerk_estimate: np.ndarray  # G/s at the gyroscope's output times
    accelerometer_jerk: np.ndarray  # G/s at the accelerometer's output times
    metrics: dict = field(default_factory=dict)
    chains: dict = field(default_factory=dict)  # name -> description


def max_step(first_mode_hz: float) -> float:
    """The largest integration step for a model whose first mode is ``first_mode_hz``."""
    return 1.0 / (STEPS_PER_PERIOD * first_mode_hz)


def time_damping(damping: DampingModel, omega: np.ndarray) -> tuple[np.ndarray, float, float, str]:
    """The damping the time domain uses: modal ratios (modal method), Rayleigh alpha and
    beta (full method), and a sentence saying which equivalent is used."""
    ratios = damping.modal_ratios(omega)
    if damping.kind == "rayleigh":
        return ratios, damping.alpha, damping.beta, damping.describe() + " (as given)"
    w1 = omega[0]
    w2 = omega[1] if omega.size > 1 else None
    z1 = ratios[0]
    z2 = ratios[1] if omega.size > 1 else z1
    if w2 is None:
        alpha, beta = 0.0, 2 * z1 / w1
    else:  # Rayleigh through the first two modes' ratios
        beta = 2 * (z2 * w2 - z1 * w1) / (w2**2 - w1**2)
        alpha = 2 * z1 * w1 - beta * w1**2
    what = (
        f"structural loss factor eta = {damping.structural:g} has no time-domain form: "
        f"equivalent viscous ratio zeta = eta/2 = {0.5 * damping.structural:g} per mode"
        if damping.kind == "structural"
        else damping.describe()
    )
    full = f"; the full method uses Rayleigh C = {alpha:.6g} M + {beta:.6g} K through modes 1-2"
    return ratios, alpha, beta, what + " (modal)" + full


def run_transient(
    *,
    model,
    modal,
    damping: DampingModel,
    load: np.ndarray,
    static_unit: np.ndarray,
    gyro_readout: sp.spmatrix,
    record: Record,
    direction: str,
    scale_to_pga: float | None,
    method: str,
    S_j_deg_s_per_G_s: float,
    band_hz: tuple[float, float],
    gyroscope: InstrumentChain,
    accelerometer: InstrumentChain,
    seed: int,
    resample_factor: int | None = None,
    force: bool = False,
) -> TransientResult:
    """The transient analysis of one record as read (see the module docstring)."""
    record = prepared_record(
        record, max_step(float(modal.frequencies_hz[0])), scale_to_pga, resample_factor
    )
    dt = record.time_step
    check_transient_steps(method, record.accel.size, model.n_dofs, modal.omega.size, force)
    ratios, alpha, beta, note = time_damping(damping, modal.omega)
    R = sp.csr_matrix(gyro_readout)
    response = gyro_response(
        model, modal, ratios, alpha, beta, load, static_unit, R, record.accel, dt, method
    )
    omega_ideal = response.velocity[0]
    sign = 1.0 if float((R @ static_unit)[0]) >= 0 else -1.0
    true_jerk = np.gradient(record.accel, dt)
    rng_gyro = np.random.default_rng([seed, 0])
    rng_accel = np.random.default_rng([seed, 1])
    gyro = measure(gyroscope, omega_ideal, dt, rng_gyro)
    accel = measure(accelerometer, record.accel, dt, rng_accel)
    S_j = S_j_deg_s_per_G_s
    jerk_est = sign * gyro.value * RAD_TO_DEG / S_j  # G/s
    accel_jerk = np.gradient(accel.value, accel.time) / STANDARD_GRAVITY
    t = record.time
    metrics = jerk_metrics(
        t, true_jerk / STANDARD_GRAVITY, gyro.time, jerk_est, accel.time, accel_jerk, band_hz
    )
    metrics.update(
        peak_ground_acceleration_g=record.pga / STANDARD_GRAVITY,
        peak_angular_velocity_deg_s=float(np.max(np.abs(omega_ideal))) * RAD_TO_DEG,
        peak_measured_angular_velocity_deg_s=float(np.max(np.abs(gyro.value))) * RAD_TO_DEG,
        saturated=gyro.saturated_at is not None,
        saturated_at_s=gyro.saturated_at,
        accelerometer_saturated=accel.saturated_at is not None,
        min_detectable_jerk_G_s=min_detectable_jerk(gyroscope, band_hz, S_j),
        integration_step_s=dt,
        steps=int(t.size),
        method=method,
        damping=note,
    )
    metrics["above_noise_floor"] = metrics["peak_jerk_G_s"] > metrics["min_detectable_jerk_G_s"]
    return TransientResult(
        record=record, method=method, damping_note=note, direction=direction,
        S_j_deg_s_per_G_s=S_j, true_jerk=true_jerk, omega_ideal=omega_ideal, gyroscope=gyro,
        accelerometer=accel, jerk_estimate=jerk_est, accelerometer_jerk=accel_jerk,
        metrics=metrics,
        chains={
            "gyroscope": gyroscope.describe("deg/s", 1.0 / RAD_TO_DEG),
            "accelerometer": accelerometer.describe("G", STANDARD_GRAVITY),
        },
    )  # fmt: skip


def gyro_response(
    model, modal, ratios, alpha, beta, load, static_unit, R, accel, dt, method
) -> Response:
    """The readouts ``R`` under base acceleration ``accel`` by the chosen method."""
    if method == "full":
        return newmark_response(model.K, model.M, alpha, beta, load, R, accel, dt)
    gamma = modal.shapes.T @ load
    shapes_out = np.asarray(R @ modal.shapes)
    residual = np.asarray(R @ static_unit).ravel() - shapes_out @ (gamma / modal.eigenvalues)
    return modal_response(modal.omega, ratios, shapes_out, gamma, residual, accel, dt)


def _band(values: np.ndarray, rate: float, band_hz: tuple[float, float]) -> np.ndarray:
    lo, hi = band_hz
    nyquist = 0.5 * rate
    hi = min(hi, 0.95 * nyquist)
    if lo > 0:
        sos = signal.butter(4, [lo, hi], btype="bandpass", fs=rate, output="sos")
    else:
        sos = signal.butter(4, hi, fs=rate, output="sos")
    return signal.sosfiltfilt(sos, values)


def compare(
    t_true: np.ndarray, true: np.ndarray, t_est: np.ndarray, est: np.ndarray, band_hz
) -> tuple[float, float, float]:
    """RMS error (% of the true RMS), correlation and lag (s) of ``est`` against ``true``,
    both band-passed to ``band_hz`` at the estimate's sample times."""
    rate = 1.0 / (t_est[1] - t_est[0])
    truth = _band(np.interp(t_est, t_true, true), rate, band_hz)
    guess = _band(est, rate, band_hz)
    rms_true = float(np.sqrt(np.mean(truth**2)))
    error = float(np.sqrt(np.mean((guess - truth) ** 2))) / max(rms_true, 1e-300) * 100
    corr = float(np.corrcoef(truth, guess)[0, 1])
    xc = signal.correlate(guess, truth, mode="full")
    lag = float(int(np.argmax(xc)) - (truth.size - 1)) / rate
    return error, corr, lag


def jerk_metrics(t, true_G_s, t_gyro, jerk_est, t_accel, accel_jerk, band_hz) -> dict:
    """Peaks, band errors, correlations and lags of both jerk estimates."""
    err, corr, lag = compare(t, true_G_s, t_gyro, jerk_est, band_hz)
    a_err, a_corr, a_lag = compare(t, true_G_s, t_accel, accel_jerk, band_hz)
    return {
        "peak_jerk_G_s": float(np.max(np.abs(true_G_s))),
        "peak_jerk_estimate_G_s": float(np.max(np.abs(jerk_est))),
        "peak_accelerometer_jerk_G_s": float(np.max(np.abs(accel_jerk))),
        "jerk_rms_error_pct": err,
        "jerk_correlation": corr,
        "jerk_lag_s": lag,
        "accelerometer_jerk_rms_error_pct": a_err,
        "accelerometer_jerk_correlation": a_corr,
        "accelerometer_jerk_lag_s": a_lag,
    }


def min_detectable_jerk(chain: InstrumentChain, band_hz, S_j_deg_s_per_G_s: float) -> float:
    """The gyroscope chain's in-band noise RMS as a jerk, G/s (0 for an ideal chain)."""
    width = band_hz[1] - band_hz[0]
    variance = 0.0
    if chain.noise_density is not None:
        variance += chain.noise_density**2 * width
    if chain.lsb_per_unit is not None:
        q = 1.0 / chain.lsb_per_unit
        nyquist = 0.5 * (chain.sampling_rate_hz or np.inf)
        variance += q**2 / 12 * min(width / nyquist, 1.0) if np.isfinite(nyquist) else 0.0
    return float(np.sqrt(variance)) * RAD_TO_DEG / S_j_deg_s_per_G_s


def case_record_path(case, record: str | None = None) -> Path:
    """The file of ``case.transient.record`` (or of ``record``)."""
    folder = Path(case.source).parent if case.source != "<dict>" else Path.cwd()
    return record_path(record if record is not None else case.transient.record, folder)


def case_transient(
    case,
    model,
    modal,
    harmonic,
    static_unit,
    record: Record | str | Path | None = None,
    resample_factor: int | None = None,
    force: bool = False,
) -> TransientResult:
    """The transient analysis ``case.transient`` asks for, after the modal solve and the
    harmonic sweep (its damping and its calibration's S_j). ``record`` is the record as
    read (by :func:`fem.pipeline.prepare`) or a file replacing the case's
    (``jerkfem transient``); ``resample_factor`` overrides the automatic one; ``force``
    skips the full method's cost guard."""
    from fem.model import AXES
    from fem.solve.static import solve_static

    spec = case.transient
    direction = spec.direction or case.harmonic.direction
    load = -model.influence[:, AXES[direction]]
    if direction != case.harmonic.direction:
        static_unit = solve_static(model.K, load)
    cal = harmonic.calibration
    gyro_mV = case.sensor.gyro_sensitivity / RAD_TO_DEG * 1e3  # mV/(deg/s)
    S_j = cal.slope_through_origin_mV_per_G_s / gyro_mV
    if not isinstance(record, Record):
        path = Path(record) if record is not None else case_record_path(case)
        record = read_record(path, spec.component)
    return run_transient(
        model=model, modal=modal, damping=harmonic.damping, load=load,
        static_unit=static_unit, gyro_readout=model.readouts[f"gyro_r{case.sensor.axis}"],
        record=record, direction=direction,
        scale_to_pga=spec.scale_to_pga, method=spec.method, S_j_deg_s_per_G_s=S_j,
        band_hz=case.sensor.band_hz, gyroscope=case.sensor.gyro_chain,
        accelerometer=case.sensor.accelerometer_chain, seed=case.sensor.seed,
        resample_factor=resample_factor, force=force,
    )  # fmt: skip
