"""Time integration of the base-excited model ``M q'' + C q' + K q = f a_g(t)``.

- :func:`modal_response`: modal superposition. Each mode ``eta'' + 2 zeta w eta' + w^2 eta
  = gamma p(t)`` is integrated by the exact recurrence for an excitation linear between
  samples (Nigam & Jennings 1969; the first-order-hold discretisation of the mode's state
  equation, from one matrix exponential per mode): no stability limit on the step, exact
  for the piecewise-linear input. The recurrence is a second-order IIR filter per mode,
  run by ``scipy.signal.lfilter`` over all steps. The truncated modes add their static
  residual ``(K^-1 f - Phi Lambda^-1 Phi^T f) a_g(t)``.
- :func:`newmark_response`: direct integration of the reduced FE model by Newmark's
  average acceleration (gamma = 1/2, beta = 1/4; unconditionally stable, no numerical
  damping), with C = alpha M + beta K and one factorisation of ``K + 4/dt^2 M + 2/dt C``
  reused every step.

Both return the outputs ``R q`` and ``R q'`` for readout rows ``R`` (n_out, n_red).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import scipy.sparse as sp
from scipy import linalg, signal

from fem.solve.lowrank import factorize_sum, split


@dataclass(frozen=True)
class Response:
    """Readout displacements and velocities at each step: (n_out, n_steps)."""

    displacement: np.ndarray
    velocity: np.ndarray


def foh_filters(omega: np.ndarray, zeta: np.ndarray, dt: float) -> tuple[np.ndarray, ...]:
    """Per mode, the IIR coefficients of the exact first-order-hold recurrence of
    ``x'' + 2 zeta omega x' + omega^2 x = p(t)`` from rest at t = 0: returns ``(b_disp,
    b_vel, a, zi_disp, zi_vel)``; ``lfilter(b_disp[i], a[i], p, zi=zi_disp[i] * p[0])[0]``
    is x_i at the samples of p (the initial state ``zi`` cancels the ramp from zero before
    the first sample that a plain filter would assume)."""
    omega = np.asarray(omega, float)
    zeta = np.asarray(zeta, float)
    k = omega.size
    aug = np.zeros((k, 4, 4))
    aug[:, 0, 1] = 1.0
    aug[:, 1, 0] = -(omega**2)
    aug[:, 1, 1] = -2 * zeta * omega
    aug[:, :2, :2] *= dt
    aug[:, 1, 2] = dt  # B = [0, 1]
    aug[:, 2, 3] = 1.0
    expo = linalg.expm(aug)
    F = expo[:, :2, :2]
    Q0 = expo[:, :2, 2]  # int_0^dt e^{A s} ds B
    Q1 = expo[:, :2, 3]  # int_0^dt e^{A (dt - s)} B s/dt ds
    D = Q0 - Q1
    # x_{k+1} = F x_k + D p_k + Q1 p_{k+1}; X(z) = (zI - F)^-1 (Q1 z + D) P(z)
    N = np.empty_like(F)
    N[:, 0, 0], N[:, 0, 1] = -F[:, 1, 1], F[:, 0, 1]
    N[:, 1, 0], N[:, 1, 1] = F[:, 1, 0], -F[:, 0, 0]
    b = np.stack([Q1, D + np.einsum("kij,kj->ki", N, Q1), np.einsum("kij,kj->ki", N, D)], -1)
    a = np.stack(
        [np.ones(k), -(F[:, 0, 0] + F[:, 1, 1]), F[:, 0, 0] * F[:, 1, 1] - F[:, 0, 1] * F[:, 1, 0]],
        -1,
    )
    # zero-input part -p0 F^n Q1 of the response, as the filters' initial state
    FQ1 = np.einsum("kij,kj->ki", F, Q1)
    zi = np.stack([-Q1, -FQ1 - a[:, 1:2] * Q1], -1)  # (k, 2 outputs, 2)
    return b[:, 0, :], b[:, 1, :], a, zi[:, 0, :], zi[:, 1, :]


def sdof_response(
    omega: float, zeta: float, excitation: np.ndarray, dt: float
) -> tuple[np.ndarray, np.ndarray]:
    """Displacement and velocity of ``x'' + 2 zeta omega x' + omega^2 x = p(t)`` from rest,
    ``p`` linear between its samples (spacing ``dt``)."""
    b_x, b_v, a, zi_x, zi_v = foh_filters(np.array([omega]), np.array([zeta]), dt)
    p0 = excitation[0]
    x = signal.lfilter(b_x[0], a[0], excitation, zi=zi_x[0] * p0)[0]
    v = signal.lfilter(b_v[0], a[0], excitation, zi=zi_v[0] * p0)[0]
    return x, v


def modal_response(
    omega: np.ndarray,
    zeta: np.ndarray,
    shapes_out: np.ndarray,
    gamma: np.ndarray,
    residual_out: np.ndarray,
    accel: np.ndarray,
    dt: float,
) -> Response:
    """Readouts of the base-excited model by modal superposition plus static residual.

    ``shapes_out`` = R Phi (n_out, k), ``gamma`` = Phi^T f (k,), ``residual_out`` =
    R (K^-1 f - Phi Lambda^-1 gamma) (n_out,), ``accel`` the base acceleration samples."""
    b_x, b_v, a, zi_x, zi_v = foh_filters(omega, zeta, dt)
    k = omega.size
    p0 = accel[0]
    eta = np.empty((k, accel.size))
    eta_dot = np.empty((k, accel.size))
    for i in range(k):  # one IIR filter per mode, vectorised over the steps
        g = gamma[i]
        eta[i] = signal.lfilter(b_x[i] * g, a[i], accel, zi=zi_x[i] * g * p0)[0]
        eta_dot[i] = signal.lfilter(b_v[i] * g, a[i], accel, zi=zi_v[i] * g * p0)[0]
    jerk = np.gradient(accel, dt)
    displacement = shapes_out @ eta + np.outer(residual_out, accel)
    velocity = shapes_out @ eta_dot + np.outer(residual_out, jerk)
    return Response(displacement, velocity)


def newmark_response(
    K: sp.spmatrix,
    M: sp.spmatrix,
    alpha: float,
    beta: float,
    load: np.ndarray,
    readout: sp.spmatrix | np.ndarray,
    accel: np.ndarray,
    dt: float,
) -> Response:
    """Readouts of ``M q'' + C q' + K q = load a_g(t)``, C = alpha M + beta K, from rest,
    by Newmark average acceleration with one factorisation of the effective matrix."""
    K = sp.csr_matrix(K)
    S, U, d = split(M)  # M = S + U diag(d) U^T with a distributing point mass
    a0, a1, a2 = 4.0 / dt**2, 2.0 / dt, 4.0 / dt
    m_coef = a0 + a1 * alpha
    effective = K * (1.0 + a1 * beta) + S * m_coef
    lu = factorize_sum(effective, U, None if U is None else d * m_coef, definite=True)
    n = K.shape[0]
    q = np.zeros(n)
    v = np.zeros(n)
    # initial acceleration from M a = f a_g(0) (at rest)
    acc = factorize_sum(S, U, d, definite=True).solve(load * accel[0]) if accel[0] else q
    R = sp.csr_matrix(readout)
    disp = np.empty((R.shape[0], accel.size))
    vel = np.empty_like(disp)
    disp[:, 0], vel[:, 0] = 0.0, 0.0
    for step in range(1, accel.size):
        # M (a0 q + a2 v + a) + C (a1 q + v), with C = alpha M + beta K
        m_part = a0 * q + a2 * v + acc + alpha * (a1 * q + v)
        k_part = beta * (a1 * q + v)
        rhs = load * accel[step] + M @ m_part + K @ k_part
        q_new = lu.solve(rhs)
        acc_new = a0 * (q_new - q) - a2 * v - acc
        v = v + 0.5 * dt * (acc + acc_new)
        q, acc = q_new, acc_new
        disp[:, step] = R @ q
        vel[:, step] = R @ v
    return Response(disp, vel)
