"""Time integrators against closed forms: the exact first-order-hold recurrence of one
mode (step and sine responses) and Newmark average acceleration on a two-DOF system."""

import numpy as np
import scipy.sparse as sp

from fem.transient.integrate import modal_response, newmark_response, sdof_response

OMEGA = 2 * np.pi * 10.0
ZETA = 0.05


def _step_closed_form(t):
    wd = OMEGA * np.sqrt(1 - ZETA**2)
    decay = np.exp(-ZETA * OMEGA * t)
    x = (1 - decay * (np.cos(wd * t) + ZETA / np.sqrt(1 - ZETA**2) * np.sin(wd * t))) / OMEGA**2
    v = decay * np.sin(wd * t) / wd
    return x, v


def test_step_response_is_exact_at_any_step():
    for dt in (1e-4, 7e-3, 0.05):  # 0.05 s is half the period: no stability limit
        t = np.arange(0, 1.0, dt)
        x, v = sdof_response(OMEGA, ZETA, np.ones_like(t), dt)
        x_ref, v_ref = _step_closed_form(t)
        peak = 2 / OMEGA**2
        assert np.max(np.abs(x - x_ref)) < 1e-6 * peak
        assert np.max(np.abs(v - v_ref)) < 1e-6 * peak * OMEGA


def test_sine_response_matches_closed_form():
    w = 2 * np.pi * 3.0
    dt = 1e-5
    t = np.arange(0, 2.0, dt)
    x, v = sdof_response(OMEGA, ZETA, np.sin(w * t), dt)
    # closed form from rest: particular + homogeneous solution
    denom = (OMEGA**2 - w**2) ** 2 + (2 * ZETA * OMEGA * w) ** 2
    A = (OMEGA**2 - w**2) / denom
    B = -2 * ZETA * OMEGA * w / denom
    wd = OMEGA * np.sqrt(1 - ZETA**2)
    s = ZETA * OMEGA
    c1 = -B
    c2 = (-A * w + s * c1) / wd
    x_ref = (
        A * np.sin(w * t)
        + B * np.cos(w * t)
        + np.exp(-s * t) * (c1 * np.cos(wd * t) + c2 * np.sin(wd * t))
    )
    peak = np.max(np.abs(x_ref))
    assert np.max(np.abs(x - x_ref)) < 1e-6 * peak


def test_newmark_agrees_with_modal_on_two_dofs():
    K = sp.csr_matrix(np.array([[2.0, -1.0], [-1.0, 1.0]]) * 4e4)
    M = sp.csr_matrix(np.diag([1.0, 0.5]))
    load = -M @ np.ones(2)
    from scipy.linalg import eigh

    lam, phi = eigh(K.toarray(), M.toarray())
    omega = np.sqrt(lam)
    alpha, beta = 0.5, 1e-4
    zeta = alpha / (2 * omega) + beta * omega / 2
    dt = 2e-4
    t = np.arange(0, 1.0, dt)
    accel = np.sin(2 * np.pi * 4 * t) * np.exp(-t)
    R = np.eye(2)
    gamma = phi.T @ load
    modal = modal_response(omega, zeta, phi, gamma, np.zeros(2), accel, dt)
    full = newmark_response(K, M, alpha, beta, load, R, accel, dt)
    scale = np.max(np.abs(modal.displacement))
    assert np.max(np.abs(full.displacement - modal.displacement)) < 2e-3 * scale
    vscale = np.max(np.abs(modal.velocity))
    assert np.max(np.abs(full.velocity - modal.velocity)) < 5e-3 * vscale


def test_time_domain_damping_equivalents():
    from fem.solve.harmonic import DampingModel
    from fem.transient.analysis import time_damping

    omega = 2 * np.pi * np.array([138.0, 1275.0, 1893.0])
    ratios, alpha, beta, note = time_damping(DampingModel("structural", structural=0.04), omega)
    np.testing.assert_allclose(ratios, 0.02)
    # the full method's Rayleigh damping has the same ratio at modes 1 and 2
    rayleigh = alpha / (2 * omega[:2]) + beta * omega[:2] / 2
    np.testing.assert_allclose(rayleigh, 0.02, rtol=1e-12)
    assert "no time-domain form" in note and "eta/2 = 0.02" in note
    given = DampingModel("rayleigh", alpha=3.0, beta=1e-6)
    ratios, alpha, beta, note = time_damping(given, omega)
    assert (alpha, beta) == (3.0, 1e-6) and "as given" in note
    np.testing.assert_allclose(ratios, 3.0 / (2 * omega) + 1e-6 * omega / 2)
