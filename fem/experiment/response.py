"""The model's gyroscope response to a sine base excitation: steady state at any
frequency by the case's own harmonic method (exact for steady state), and the start-up
transient of a sine switched on at rest (modal, closed form).

Steady state: ``theta(f)`` per unit base acceleration from :func:`modal_transfer` (modal
method, with the static residual) or :func:`full_transfer` (full methods: a direct
complex solve per frequency). A base acceleration ``Re(A e^{i w t})`` gives the rotation
rate ``Re(i w theta(f) A e^{i w t})``.

Start-up: switching the sine on at t = 0 with the structure at rest adds, per mode i
(natural frequency w_i, viscous ratio z_i, damped w_d = w_i sqrt(1 - z_i^2)), the free
vibration ``e^{-z_i w_i t} (c1 cos w_d t + c2 sin w_d t)`` that cancels the steady
state's initial displacement and velocity: ``c1 = -Re(P)``, ``c2 = (-Re(i w P) + z_i w_i
c1) / w_d`` with ``P = gamma_i A / (w_i^2 - w^2 + 2 i z_i w_i w)``. The static residual of
the truncated modes follows the excitation instantly. Structural damping has no
time-domain form: its transient uses the equivalent ratio eta/2.
"""

from __future__ import annotations

import numpy as np
import scipy.sparse as sp

from fem.model import AXES
from fem.solve.harmonic import full_transfer, modal_transfer

DECAYED = 30.0  # the start-up transient is computed up to e^-30 of its start


class GyroResponse:
    """The gyroscope rotation of an analysed case (an :class:`fem.pipeline.Analysis` with
    a harmonic section) per unit base acceleration along the harmonic direction."""

    def __init__(self, analysis) -> None:
        case, model, modal = analysis.case, analysis.model, analysis.modal
        self.method = case.harmonic.method
        self.damping = analysis.harmonic.damping
        self._model = model
        self._modal = modal
        self._load = -model.influence[:, AXES[case.harmonic.direction]]
        self._static = analysis.static.q / analysis.static.accel
        self._readout = sp.csr_matrix(model.readouts[f"gyro_r{case.sensor.axis}"])
        self._omega_n = np.asarray(modal.omega, float)
        self._ratios = self.damping.modal_ratios(self._omega_n)
        self._shapes_out = np.asarray(self._readout @ modal.shapes).ravel()
        self._gamma = modal.shapes.T @ self._load

    @property
    def natural_frequencies_hz(self) -> np.ndarray:
        return np.asarray(self._modal.frequencies_hz, float)

    def modal_readout(self) -> tuple[np.ndarray, ...]:
        """The modal model of the readout, as :func:`fem.transient.integrate.modal_response`
        takes it: natural frequencies (rad/s), viscous ratios, ``R phi`` (1, k), ``gamma`` and
        the static residual of the truncated modes ``R (K^-1 f - Phi Lambda^-1 gamma)``."""
        residual = np.atleast_1d(self._readout @ self._static).astype(float) - self._shapes_out @ (
            self._gamma / self._omega_n**2
        )
        return self._omega_n, self._ratios, self._shapes_out[None, :], self._gamma, residual

    def theta_per_accel(self, freqs_hz) -> np.ndarray:
        """Complex rotation (rad) per unit base acceleration (m/s^2) at each frequency."""
        f = np.atleast_1d(np.asarray(freqs_hz, float))
        if self.method == "modal":
            out = modal_transfer(
                self._modal, self._load, self._static, f, self.damping, self._readout
            )
        else:
            out = full_transfer(
                self._model.K, self._model.M, self._load, f, self.damping, self._readout
            )
        return out[:, 0]

    def startup_rate(self, freq_hz: float, amplitude: complex, t: np.ndarray) -> np.ndarray:
        """The start-up transient's rotation rate (rad/s) at times ``t`` (s from the switch-on)
        of the base acceleration ``Re(amplitude e^{i w t})`` (m/s^2)."""
        w = 2 * np.pi * freq_hz
        wn, z = self._omega_n, self._ratios
        wd = wn * np.sqrt(1 - z**2)
        P = self._gamma * amplitude / (wn**2 - w**2 + 2j * z * wn * w)
        c1 = -P.real
        c2 = (-(1j * w * P).real + z * wn * c1) / wd
        # d/dt of e^{-z wn t} (c1 cos wd t + c2 sin wd t), per mode, weighted by R phi_i
        a_cos = (-z * wn * c1 + wd * c2) * self._shapes_out
        a_sin = (-z * wn * c2 - wd * c1) * self._shapes_out
        t = np.asarray(t, float)
        out = np.zeros_like(t)
        for i in range(wn.size):  # a handful of modes, each vectorised over time
            alive = t < DECAYED / (z[i] * wn[i])  # e^-30: the rest is below 1e-13
            ti = t[alive]
            decay = np.exp(-z[i] * wn[i] * ti)
            out[alive] += decay * (a_cos[i] * np.cos(wd[i] * ti) + a_sin[i] * np.sin(wd[i] * ti))
        return out
