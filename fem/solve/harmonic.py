"""Harmonic base excitation: steady-state response to a unit base acceleration.

The relative displacement u of a model whose supports move with acceleration
``a e^{i w t}`` along direction d satisfies (docs/conventions.md)

    (K (1 + i eta) + i w C - w^2 M) u = -M r_d a.

Two methods, both per unit acceleration (the response is linear: levels only scale it):

``modal``  superposition over the computed modes plus the static residual of the
           truncated ones (mode acceleration), so that w -> 0 returns the static solve:
           u = K^-1 f + sum_i phi_i (phi_i^T f) [1 / (lam_i - w^2 + i D_i(w)) - 1 / lam_i]
           with D_i = 2 zeta_i w_i w (modal ratio), eta lam_i (structural) or
           (alpha + beta lam_i) w (Rayleigh).
``full``   the full system K(1 + i eta) + i w C - w^2 M by an adaptive Krylov reduced
           model checked by its true residual at every frequency (:mod:`fem.solve.krylov`).
``full-direct``  a complex sparse solve per frequency (:func:`full_transfer`), the
           reference. In both full methods a modal ratio, which has no matrix form,
           enters as its structural equivalent eta = 2 zeta (exact at resonance).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import scipy.sparse as sp

from fem.errors import SolverError
from fem.solve.linalg import Factorization, factorize
from fem.solve.lowrank import factorize_sum, split
from fem.solve.modal import ModalResult


@dataclass(frozen=True)
class DampingModel:
    """One damping model: ``ratio`` (float or per-mode array), ``structural`` eta, or
    Rayleigh ``alpha`` (1/s), ``beta`` (s)."""

    kind: str  # "ratio" | "structural" | "rayleigh"
    ratio: float | np.ndarray | None = None
    structural: float | None = None
    alpha: float = 0.0
    beta: float = 0.0

    @staticmethod
    def rayleigh_fit(ratio: float, f1_hz: float, f2_hz: float) -> DampingModel:
        """alpha, beta giving damping ratio ``ratio`` exactly at f1 and f2."""
        w1, w2 = 2 * np.pi * f1_hz, 2 * np.pi * f2_hz
        alpha = 2 * ratio * w1 * w2 / (w1 + w2)
        beta = 2 * ratio / (w1 + w2)
        return DampingModel("rayleigh", alpha=alpha, beta=beta)

    def modal_ratios(self, omega: np.ndarray) -> np.ndarray:
        """Equivalent viscous ratio of each mode at its own frequency."""
        omega = np.asarray(omega, float)
        if self.kind == "ratio":
            z = np.broadcast_to(np.asarray(self.ratio, float), omega.shape)
            return np.array(z, dtype=float)
        if self.kind == "structural":
            return np.full(omega.shape, 0.5 * float(self.structural))
        return self.alpha / (2 * omega) + self.beta * omega / 2

    def full_eta(self) -> float:
        """Loss factor used in a full solve (eta = 2 zeta for a constant modal ratio)."""
        if self.kind == "structural":
            return float(self.structural)
        if self.kind == "ratio":
            r = np.asarray(self.ratio, float)
            if r.ndim and not np.allclose(r, r.flat[0]):
                raise SolverError(
                    "a per-mode damping ratio list has no full-solve equivalent; use "
                    "harmonic.method: modal, or a single ratio."
                )
            return 2.0 * float(r.flat[0]) if r.ndim else 2.0 * float(r)
        return 0.0

    def describe(self) -> str:
        if self.kind == "ratio":
            return f"constant modal damping ratio {np.asarray(self.ratio).tolist()}"
        if self.kind == "structural":
            return f"structural (hysteretic) loss factor eta = {self.structural}"
        return f"Rayleigh C = {self.alpha:.6g} M + {self.beta:.6g} K"


def frequency_grid(
    lo_hz: float,
    hi_hz: float,
    points: int,
    modes_hz: np.ndarray,
    ratios: np.ndarray,
    cluster: bool = True,
) -> np.ndarray:
    """Evenly spaced frequencies plus, with ``cluster``, points packed around each natural
    frequency in range: f_i (1 + s zeta_i) for s in +-{0, 1/4, 1/2, 1, 2, 4, 8}, so that
    the half-power band (width 2 zeta f_i) holds at least five points."""
    grid = np.linspace(lo_hz, hi_hz, points)
    if cluster:
        s = np.array([0.0, 0.25, 0.5, 1.0, 2.0, 4.0, 8.0])
        s = np.concatenate([-s[1:], s])
        extra = [f * (1 + s * max(float(z), 1e-4)) for f, z in zip(modes_hz, ratios, strict=True)]
        if extra:
            grid = np.concatenate([grid, *extra])
    grid = grid[(grid >= lo_hz) & (grid <= hi_hz)]
    grid = np.unique(np.round(grid, 12))
    return grid


def modal_transfer(
    modal: ModalResult,
    load: np.ndarray,
    static: np.ndarray,
    freqs_hz: np.ndarray,
    damping: DampingModel,
    project: sp.spmatrix | np.ndarray | None = None,
) -> np.ndarray:
    """Response per unit base acceleration at each frequency by modal superposition with
    the static residual; ``load`` is f = -M r, ``static`` = K^-1 f.

    Returns (n_freq, n_out) for a projection ``project`` (n_out, n_red) (the readouts), or
    (n_freq, n_red) full vectors when ``project`` is None.
    """
    w = 2 * np.pi * np.asarray(freqs_hz, float)[:, None]  # (nf, 1)
    lam = modal.eigenvalues[None, :]  # (1, k)
    omega_n = np.sqrt(lam)
    gamma = modal.shapes.T @ load  # (k,)
    if damping.kind == "ratio":
        z = damping.modal_ratios(modal.omega)[None, :]
        denom = lam - w**2 + 2j * z * omega_n * w
        residual_factor = np.ones_like(w)
    elif damping.kind == "structural":
        eta = float(damping.structural)
        denom = lam * (1 + 1j * eta) - w**2
        residual_factor = np.full_like(w, 1 / (1 + 1j * eta), dtype=complex)
    else:
        denom = lam - w**2 + 1j * (damping.alpha + damping.beta * lam) * w
        residual_factor = 1 / (1 + 1j * damping.beta * w)
    coef = gamma[None, :] * (1.0 / denom)  # (nf, k)
    static_modal = gamma / modal.eigenvalues  # (k,)
    shapes = modal.shapes if project is None else np.asarray(project @ modal.shapes)
    stat = static if project is None else np.asarray(project @ static).ravel()
    residual = stat - shapes @ static_modal  # (n_out,)
    return coef @ shapes.T + residual_factor * residual[None, :]


def full_transfer(
    K: sp.spmatrix,
    M: sp.spmatrix,
    load: np.ndarray,
    freqs_hz: np.ndarray,
    damping: DampingModel,
    project: sp.spmatrix | None = None,
    backend: str = "auto",
    progress=None,
    static_factorization: Factorization | None = None,
) -> np.ndarray:
    """Direct complex solve per frequency; returns (n_freq, n_out) or (n_freq, n_red)."""
    eta = damping.full_eta()
    K = sp.csr_matrix(K)
    S, U, d = split(M)  # M = S + U diag(d) U^T (a distributing point mass) or just S
    rayleigh = damping.kind == "rayleigh"
    alpha = damping.alpha if rayleigh else 0.0
    C = alpha * S + damping.beta * K if rayleigh else None
    out = []
    for f in np.asarray(freqs_hz, float):
        w = 2 * np.pi * f
        if w == 0.0:
            lu = static_factorization or factorize(K, backend=backend, symmetric=True)
            u = lu.solve(load)
            u = u / (1 + 1j * eta) if eta else u.astype(complex)
        else:
            A = K * (1 + 1j * eta) - w**2 * S
            if C is not None:
                A = A + 1j * w * C
            c = None if U is None else (-(w**2) + 1j * w * alpha) * d
            lu = factorize_sum(A.tocsr(), U, c, backend=backend, symmetric=True)
            u = lu.solve(load.astype(complex))
        if not np.all(np.isfinite(u)):
            raise SolverError(f"the full harmonic solve at {f:g} Hz produced NaN or Inf.")
        out.append(u if project is None else np.asarray(project @ u).ravel())
        if progress is not None:
            progress()
    return np.array(out)
