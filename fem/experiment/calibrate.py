"""Calibration from recordings (the paper's sections 2.5.3, 3.2): per recording, three
windows (start, middle, end) and the amplitude of each channel at the excitation
frequency; then S_a, S_j, the calibration curve and the natural frequency.

Amplitude: the FFT of the window with a Hann window, the largest bin within 3 % (at
least 3 bins) of the nominal frequency, and Grandke's interpolation between it and its
larger neighbour, which for the Hann window is exact for a single sine at any frequency
(on or between bins): with ``r = |X[k+-1]| / |X[k]|``, the offset is ``d = (2 r - 1) / (r +
1)`` bins and the amplitude ``2 |X[k]| pi d (1 - d^2) / (sin(pi d) sum(w))``. Why this and
not a sine fit at the nominal frequency: the frequency the shaker and the data
acquisition's clock really deliver is not exactly the nominal one, and the interpolation
finds it (a fit at the nominal frequency loses amplitude as the offset grows); the Hann
window's sidelobes fall as 1/k^3, so the shaker's harmonics and spurious lines do not leak
into the line; and it is the paper's FFT of the windows, made independent of where the
line falls between bins.

A recording whose accelerometer's strongest line is not at its nominal frequency, or
whose gyroscope shows no line there above its noise, is refused (one sentence naming the
file).

- S_a = gyroscope amplitude (deg/s) / accelerometer amplitude (G); S_j = S_a / (2 pi f)
  ((deg/s)/(G/s)), f the accelerometer's line frequency as found in the window; each is
  the mean over the windows, with the windows' standard deviation as its spread.
- Calibration curve: the gyroscope amplitude in mV (deg/s times the gyroscope's
  sensitivity) against the input jerk 2 pi f x accelerometer amplitude (G/s, f as found),
  over the calibration set; least squares V = slope j + intercept: slope, intercept,
  R^2, Pearson's r, linearity = max |V - fit| / max V x 100 %.
- S_j band mean: the mean of S_j over the calibration set's n recordings; its standard
  uncertainty from the windows' spreads s_i, ``u = sqrt(sum(s_i^2 / n_w)) / n``, expanded
  to 95 % coverage (GUM): ``U = k u`` with k Student's t at 97.5 % for the effective
  degrees of freedom of Welch-Satterthwaite, ``(sum u_i^2)^2 / sum(u_i^4 / (n_w - 1))``,
  u_i = s_i / sqrt(n_w) (a few noisy recordings with three windows each have few).
- Natural frequency: an SDOF fit ``S_a(f) = C f / sqrt((1 - r^2)^2 + (2 z r)^2)``, r = f /
  f_n, to every recording's S_a with relative weights (scipy.optimize.curve_fit); its
  uncertainty is the square root of the covariance's diagonal (scaled by the residuals).
  When the response has no peak inside the plan (largest S_a at the highest frequency),
  the damping cannot be identified: z is fixed at 0.02 and only C and f_n are fitted
  (the curvature of S_j below resonance gives f_n); the output says so.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from scipy import optimize, stats

from fem.experiment.recordings import Recording, RecordingError

WINDOW_NAMES = ("start", "middle", "end")
SEARCH_FRACTION = 0.03  # the line is looked for within 3 % of the nominal frequency
MIN_SEARCH_BINS = 3
#: a line must exceed this many times the spectrum's median (noise alone reaches about 3
#: in the few bins searched)
MIN_LINE_TO_NOISE = 5.0
OTHER_LINES_ABOVE_HZ = 1.0  # the other lines of the gyroscope are looked for above this
FIXED_DAMPING = 0.02  # the damping assumed when the plan has no resonance peak
DEFAULT_MV_PER_DEG_S = 5.0  # the paper's gyroscope (analog output), when nothing says
AMPLITUDE_METHOD = "FFT with a Hann window and Grandke's interpolation between the two largest bins"


@dataclass(frozen=True)
class Line:
    """One channel's line in one window: amplitude and the frequency found (Hz)."""

    amplitude: float
    frequency_hz: float
    line_to_noise: float


def window_slices(n: int, rate_hz: float, length_s: float) -> list[slice]:
    """The start, middle and end windows of ``length_s`` in ``n`` samples."""
    m = int(round(length_s * rate_hz))
    mid = (n - m) // 2
    return [slice(0, m), slice(mid, mid + m), slice(n - m, n)]


def periodic_hann(n: int) -> np.ndarray:
    """The DFT-even (periodic) Hann window, for which Grandke's interpolation is exact."""
    return 0.5 - 0.5 * np.cos(2 * np.pi * np.arange(n) / n)


def hann_line(x: np.ndarray, rate_hz: float, nominal_hz: float) -> Line:
    """The amplitude and frequency of the sine near ``nominal_hz`` in ``x`` (Hann window,
    Grandke's interpolation; see the module docstring)."""
    n = x.size
    w = periodic_hann(n)
    spectrum = np.abs(np.fft.rfft((x - x.mean()) * w))
    df = rate_hz / n
    k0 = nominal_hz / df
    half = max(MIN_SEARCH_BINS, SEARCH_FRACTION * k0)
    lo, hi = max(int(np.floor(k0 - half)), 1), min(int(np.ceil(k0 + half)), spectrum.size - 2)
    k = lo + int(np.argmax(spectrum[lo : hi + 1]))
    left, right = spectrum[k - 1], spectrum[k + 1]
    side = 1 if right >= left else -1
    ratio = max(right, left) / spectrum[k] if spectrum[k] > 0 else 0.0
    d = (2 * ratio - 1) / (ratio + 1)
    d = min(max(d, 0.0), 0.999999)
    factor = 1.0 if d == 0 else np.pi * d * (1 - d**2) / np.sin(np.pi * d)
    amplitude = 2 * spectrum[k] * factor / w.sum()
    noise = float(np.median(spectrum[1:])) or 1e-300
    return Line(float(amplitude), float((k + side * d) * df), float(spectrum[k] / noise))


def strongest_line(
    x: np.ndarray, rate_hz: float, above_hz: float, away_from_hz: float | None = None
) -> tuple[float, float]:
    """The frequency and amplitude of the largest Hann-windowed FFT bin above ``above_hz``
    (and, with ``away_from_hz``, outside the search band around that frequency)."""
    n = x.size
    w = periodic_hann(n)
    spectrum = np.abs(np.fft.rfft((x - x.mean()) * w)) * 2 / w.sum()
    f = np.fft.rfftfreq(n, 1.0 / rate_hz)
    spectrum[f < above_hz] = 0.0
    if away_from_hz is not None:
        half = max(MIN_SEARCH_BINS * rate_hz / n, SEARCH_FRACTION * away_from_hz)
        spectrum[np.abs(f - away_from_hz) <= half] = 0.0
    k = int(np.argmax(spectrum))
    return float(f[k]), float(spectrum[k])


@dataclass(frozen=True)
class RecordingResult:
    """One recording's window amplitudes and sensitivities (arrays over the windows)."""

    file: str
    frequency_hz: float
    level_g: float
    calibration: bool
    accel_g: np.ndarray
    omega_deg_s: np.ndarray
    found_hz: np.ndarray  # the accelerometer's line frequency per window
    other_line_hz: float  # the gyroscope's strongest line away from the excitation
    other_line_deg_s: float  # (whole recording, above 1 Hz): aliases, harmonics, spurious

    @property
    def S_a(self) -> np.ndarray:
        return self.omega_deg_s / self.accel_g

    @property
    def S_j(self) -> np.ndarray:
        """S_a / w at the frequency found (a real shaker's is not exactly the nominal)."""
        return self.S_a / (2 * np.pi * self.found_hz)

    @property
    def jerk_G_s(self) -> np.ndarray:
        return 2 * np.pi * self.found_hz * self.accel_g


def analyse_recording(rec: Recording, window_s: float) -> RecordingResult:
    """The three windows' lines of one recording, checked against its nominal frequency."""
    rate = rec.sampling_hz
    n = rec.time_s.size
    if window_s * rate > n + 0.5:
        raise RecordingError(
            f"{rec.file}: it lasts {rec.duration_s:.6g} s, shorter than one {window_s:g} s "
            "window; record longer or give a shorter --window"
        )
    if window_s * rec.frequency_hz < 4:
        raise RecordingError(
            f"{rec.file}: a {window_s:g} s window holds fewer than 4 periods of "
            f"{rec.frequency_hz:g} Hz; give a longer --window"
        )
    f0 = rec.frequency_hz
    strongest = strongest_line(rec.accel_g, rate, 0.5 * f0)[0]
    tolerance = max(SEARCH_FRACTION * f0, MIN_SEARCH_BINS * rate / n)
    if abs(strongest - f0) > tolerance:
        raise RecordingError(
            f"{rec.file}: the accelerometer's strongest line is at {strongest:.4g} Hz, not at "
            f"the nominal {f0:g} Hz of index.csv; correct the frequency in index.csv"
        )
    accel, omega, found = [], [], []
    for s in window_slices(n, rate, window_s):
        a = hann_line(rec.accel_g[s], rate, f0)
        g = hann_line(rec.gyro_deg_s[s], rate, f0)
        if g.line_to_noise < MIN_LINE_TO_NOISE:
            raise RecordingError(
                f"{rec.file}: the gyroscope shows no line at {f0:g} Hz above its noise (peak "
                f"{g.line_to_noise:.3g} times the spectrum's median); check the channel and "
                "the frequency in index.csv"
            )
        accel.append(a.amplitude)
        omega.append(g.amplitude)
        found.append(a.frequency_hz)
    other_hz, other = strongest_line(rec.gyro_deg_s, rate, OTHER_LINES_ABOVE_HZ, f0)
    return RecordingResult(
        rec.file, f0, rec.level_g, rec.calibration, np.array(accel), np.array(omega),
        np.array(found), other_hz, other,
    )  # fmt: skip


@dataclass(frozen=True)
class CurveFit:
    """The calibration curve V = slope j + intercept (mV against G/s)."""

    slope_mV_per_G_s: float
    intercept_mV: float
    r: float
    r_squared: float
    slope_through_origin_mV_per_G_s: float
    linearity_pct: float
    n_points: int


def calibration_fit(jerk_G_s: np.ndarray, voltage_mV: np.ndarray) -> CurveFit:
    """Least squares line through the calibration points (see the module docstring)."""
    x, y = np.asarray(jerk_G_s, float), np.asarray(voltage_mV, float)
    if x.size < 2 or np.ptp(x) == 0:
        raise RecordingError(
            "the calibration set has fewer than two distinct input jerks; mark more "
            "recordings with calibration = 1 in index.csv"
        )
    fit = stats.linregress(x, y)
    residual = y - (fit.slope * x + fit.intercept)
    return CurveFit(
        float(fit.slope),
        float(fit.intercept),
        float(fit.rvalue),
        float(fit.rvalue**2),
        float(x @ y / (x @ x)),
        float(np.max(np.abs(residual)) / np.max(np.abs(y)) * 100),
        int(x.size),
    )


@dataclass(frozen=True)
class NaturalFrequency:
    frequency_hz: float
    uncertainty_hz: float
    damping_ratio: float
    damping_uncertainty: float | None  # None: fixed (no peak in the plan)
    method: str


def sdof_S_a(f, C, fn, zeta):
    r = f / fn
    return C * f / np.sqrt((1 - r**2) ** 2 + (2 * zeta * r) ** 2)


def natural_frequency_fit(freq_hz: np.ndarray, S_a: np.ndarray) -> NaturalFrequency:
    """The SDOF fit to the S_a curve (see the module docstring)."""
    f, s = np.asarray(freq_hz, float), np.asarray(S_a, float)
    if np.unique(f).size < 3:
        raise RecordingError(
            "the natural frequency fit needs recordings at three or more "
            "frequencies; the index has fewer"
        )
    peak_inside = f[np.argmax(s)] < f.max()
    # 1 / S_j = (1 - f^2 / fn^2) / C' below resonance: a line in f^2
    below = f < (f[np.argmax(s)] if peak_inside else np.inf)
    slope, intercept = np.polyfit(f[below] ** 2, 2 * np.pi * f[below] / s[below], 1)
    guess = np.sqrt(-intercept / slope) if slope < 0 < intercept else 1.5 * f.max()
    C0 = 1.0 / intercept if intercept > 0 else s[0] / f[0]
    if peak_inside:
        guess = f[np.argmax(s)]
        p, cov = optimize.curve_fit(
            sdof_S_a,
            f,
            s,
            p0=(C0, guess, 0.02),
            sigma=s,
            bounds=([0, 0, 1e-5], [np.inf, np.inf, 1.0]),
        )
        err = np.sqrt(np.diag(cov))
        return NaturalFrequency(
            float(p[1]),
            float(err[1]),
            float(p[2]),
            float(err[2]),
            "SDOF fit of C, f_n and the damping ratio to S_a(f)",
        )
    p, cov = optimize.curve_fit(
        lambda x, C, fn: sdof_S_a(x, C, fn, FIXED_DAMPING),
        f,
        s,
        p0=(C0, guess),
        sigma=s,
        bounds=([0, f.max() * 1.0001], [np.inf, np.inf]),
    )
    err = np.sqrt(np.diag(cov))
    return NaturalFrequency(
        float(p[1]),
        float(err[1]),
        FIXED_DAMPING,
        None,
        f"SDOF fit of C and f_n below resonance (no peak up to {f.max():g} Hz; damping ratio "
        f"fixed at {FIXED_DAMPING:g})",
    )


@dataclass(frozen=True)
class Experiment:
    """The calibration of a set of recordings."""

    results: tuple[RecordingResult, ...]
    window_s: float
    gyro_mV_per_deg_s: float
    gyro_mV_source: str
    curve: CurveFit
    S_j_band_mean: float  # (deg/s)/(G/s), over the calibration set
    S_j_band_mean_uncertainty: float  # expanded (95 %), k below
    coverage_factor: float  # k of the expanded uncertainty (Student's t, 97.5 %)
    natural: NaturalFrequency
    peak_frequency_hz: float  # the plan frequency of the largest mean S_a

    @property
    def calibration_set(self) -> tuple[RecordingResult, ...]:
        return tuple(r for r in self.results if r.calibration)


def expanded_uncertainty(spreads: np.ndarray, n_windows: int, n: int) -> tuple[float, float]:
    """The 95 % expanded uncertainty of a mean of ``n`` window means and its coverage
    factor (see the module docstring)."""
    u_i2 = np.asarray(spreads, float) ** 2 / n_windows
    u = float(np.sqrt(u_i2.sum())) / n
    if u == 0:
        return 0.0, 2.0
    dof = u_i2.sum() ** 2 / np.sum(u_i2**2 / (n_windows - 1))
    k = float(stats.t.ppf(0.975, dof))
    return k * u, k


def calibrate(
    recordings: list[Recording], window_s: float = 10.0, gyro_mV_per_deg_s: float | None = None
) -> Experiment:
    """The calibration of ``recordings`` (see the module docstring); ``gyro_mV_per_deg_s``
    is used when the recordings do not state their gyroscope's sensitivity."""
    results = tuple(analyse_recording(r, window_s) for r in recordings)
    stated = {r.gyro_mV_per_deg_s for r in recordings if r.gyro_mV_per_deg_s is not None}
    if len(stated) > 1:
        raise RecordingError(
            "the recordings state different gyro_mV_per_deg_s values "
            f"({', '.join(f'{v:g}' for v in sorted(stated))}); one test has one gyroscope"
        )
    if stated:
        mV, source = stated.pop(), "the recordings' header"
    elif gyro_mV_per_deg_s is not None:
        mV, source = gyro_mV_per_deg_s, "the case's sensor.gyroscope.sensitivity"
    else:
        mV, source = DEFAULT_MV_PER_DEG_S, "the paper's gyroscope (nothing else states one)"
    cal = [r for r in results if r.calibration]
    if not cal:
        raise RecordingError(
            "no recording belongs to the calibration set; mark some with "
            "calibration = 1 in index.csv"
        )
    jerk = np.array([r.jerk_G_s.mean() for r in cal])
    volt = np.array([r.omega_deg_s.mean() * mV for r in cal])
    curve = calibration_fit(jerk, volt)
    s_j = np.array([r.S_j.mean() for r in cal])
    spread = np.array([r.S_j.std(ddof=1) if r.S_j.size > 1 else 0.0 for r in cal])
    uncertainty, k = expanded_uncertainty(spread, len(WINDOW_NAMES), s_j.size)
    freqs = np.array([r.frequency_hz for r in results])
    S_a = np.array([r.S_a.mean() for r in results])
    natural = natural_frequency_fit(freqs, S_a)
    per_f = {f: S_a[freqs == f].mean() for f in np.unique(freqs)}
    peak = max(per_f, key=per_f.get)
    return Experiment(
        results,
        window_s,
        mV,
        source,
        curve,
        float(s_j.mean()),
        uncertainty,
        k,
        natural,
        float(peak),
    )


@dataclass(frozen=True)
class Prediction:
    """The model's values at the recordings' frequencies (``jerkfem calibrate --case``)."""

    case_name: str
    S_a: np.ndarray  # (deg/s)/G per recording
    S_j: np.ndarray  # (deg/s)/(G/s) per recording
    S_j_band_mean: float  # over the calibration set's recordings
    curve: CurveFit  # the model's voltage at the recorded input jerks
    natural_frequency_hz: float  # the modal solve's first mode


def predict(response, experiment: Experiment, case_name: str) -> Prediction:
    """The model's S_a, S_j and calibration at the recordings' frequencies and jerks, for
    a :class:`~fem.experiment.response.GyroResponse`."""
    from fem.sensor import sensitivities

    freqs = np.array([r.frequency_hz for r in experiment.results])
    unique, where = np.unique(freqs, return_inverse=True)
    sens = sensitivities(unique, response.theta_per_accel(unique), experiment.gyro_mV_per_deg_s)
    S_a, S_j = sens.S_a_deg_s_per_G[where], sens.S_j_deg_s_per_G_s[where]
    cal = np.array([r.calibration for r in experiment.results])
    jerk = np.array([r.jerk_G_s.mean() for r in experiment.results])[cal]
    curve = calibration_fit(jerk, S_j[cal] * jerk * experiment.gyro_mV_per_deg_s)
    return Prediction(
        case_name,
        S_a,
        S_j,
        float(S_j[cal].mean()),
        curve,
        float(response.natural_frequencies_hz[0]),
    )
