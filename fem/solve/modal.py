"""Modal solve: shift-invert Lanczos (ARPACK via scipy ``eigsh``) on K phi = w^2 M phi."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import scipy.linalg as sla
import scipy.sparse as sp
import scipy.sparse.linalg as spla

from fem.errors import ModelError, SolverError
from fem.solve.linalg import Factorization
from fem.solve.lowrank import factorize_sum, split
from fem.solve.threads import single_threaded_blas


@dataclass(frozen=True)
class ModalResult:
    """Mass-normalised modes of a reduced system.

    ``participation[i, d] = phi_i^T (M r_d)`` for the influence vectors r_d (unit rigid
    translations along x, y, z); ``effective_mass = participation**2`` (kg) and
    ``effective_mass_fraction`` divides by ``total_mass``.
    """

    frequencies_hz: np.ndarray  # (k,)
    eigenvalues: np.ndarray  # (k,) omega^2, rad^2/s^2
    shapes: np.ndarray  # (n_reduced, k), phi^T M phi = 1
    participation: np.ndarray  # (k, 3) kg^0.5
    effective_mass: np.ndarray  # (k, 3) kg
    effective_mass_fraction: np.ndarray  # (k, 3)
    total_mass: float
    shift: float  # sigma used, rad^2/s^2
    residuals: np.ndarray  # |K phi - lambda M phi| / |K phi|

    @property
    def omega(self) -> np.ndarray:
        return np.sqrt(np.maximum(self.eigenvalues, 0.0))


def default_shift(K: sp.spmatrix, M: sp.spmatrix) -> float:
    """A small negative shift, for a singular K (see :func:`factor_shifted`): safely below
    zero so free-free systems factor, but large enough to keep K - sigma M well
    conditioned (1e-10 of the typical element frequency squared, estimated from the
    diagonals)."""
    kd = K.diagonal()
    md = M.diagonal()
    ok = md > 0
    scale = float(np.median(kd[ok] / md[ok])) if ok.any() else 1.0
    return -max(1e-10 * scale, (2 * np.pi * 0.1) ** 2)


DENSE_LIMIT = 300  # below this many DOFs a dense generalized eigen solve is used


def _dense_modes(K, M, sigma: float, n_modes: int) -> tuple[np.ndarray, np.ndarray]:
    """All modes of a small system by LAPACK; the ``n_modes`` nearest sigma."""
    vals, vecs = sla.eigh(K.toarray(), M.toarray())
    pick = np.sort(np.argsort(np.abs(vals - sigma))[:n_modes])
    return vals[pick], vecs[:, pick]


def _regular(
    K, M, lu: Factorization, load: np.ndarray | None = None
) -> tuple[bool, np.ndarray | None]:
    """Whether K's factor solves K x = M 1 (a load on every rigid-body translation) to a
    small residual: a free K that PARDISO factored without a perturbed pivot (tiny
    positive pivots, it happens with two threads) leaves that load's rigid part as
    residual. A ``load`` is solved in the same block (both right-hand sides in one pass
    over the factor) and its solution returned when the factor passes."""
    probe = M @ np.ones(K.shape[0])
    B = probe[:, None] if load is None else np.column_stack([probe, load])
    X = np.asarray(lu.solve(B)).reshape(B.shape)
    if not np.all(np.isfinite(X)):
        return False, None
    residual = np.linalg.norm(K @ X - B, axis=0)
    if np.any(residual > 1e-6 * np.linalg.norm(B, axis=0)):
        return False, None
    return True, (None if load is None else X[:, 1])


def factor_shifted(
    K: sp.spmatrix, M: sp.spmatrix, shift: float | None = None, backend: str = "auto"
) -> tuple[Factorization, float]:
    """Factor K - sigma M, moving sigma off an eigenvalue if it lands on one.

    Without a ``shift``, sigma = 0 is tried first: a supported model's K is positive
    definite, and its Cholesky factor (PARDISO's, made without a perturbed pivot) then
    serves the static solve directly (one triangular solve, exact) as well as the
    shift-invert eigen solve, whose lowest modes converge as fast as with a shift just
    below zero. A singular K (a free or under-constrained model) or another backend
    takes :func:`default_shift` (the eigen solve then finds the rigid-body modes, which
    the pipeline reports).

    A mass matrix with a low-rank term (:class:`fem.solve.lowrank.SparsePlusLowRank`)
    is factored as its sparse part plus a Woodbury correction (none at sigma = 0)."""
    lu, sigma, _ = factor_with_static(K, M, None, shift, backend)
    return lu, sigma


def factor_with_static(
    K: sp.spmatrix,
    M: sp.spmatrix,
    load: np.ndarray | None,
    shift: float | None = None,
    backend: str = "auto",
) -> tuple[Factorization, float, np.ndarray | None]:
    """:func:`factor_shifted`, and when sigma = 0 comes out also the static solution
    K^-1 ``load``: the check that K's factor is regular solves a probe load, and
    ``load`` rides along in the same block solve (at 0.5 mm two right-hand sides cost
    1.2 solves; separately they were two). The third value is None for any other sigma
    (the caller solves the static load its own way)."""
    S, U, d = split(M)
    if shift is None:
        sigma = default_shift(K, M)
        try:
            lu = factorize_sum(sp.csr_matrix(K), None, None, backend=backend, definite=True)
        except SolverError:
            lu = None
        # only a factor that PARDISO made without perturbing a pivot proves K regular: a
        # free or under-constrained K factors with perturbed pivots into garbage (and the
        # other backends do not say), so those take the negative shift
        if lu is not None and getattr(lu, "perturbed_pivots", None) == 0:
            regular, static = _regular(K, M, lu, load)
            if regular:
                return lu, 0.0, static
        if lu is not None and hasattr(lu, "free"):
            lu.free()
    else:
        sigma = float(shift)
    for _attempt in range(4):
        try:
            if sigma == 0.0:
                return factorize_sum(sp.csr_matrix(K), None, None, backend=backend,
                                     definite=True), sigma, None  # fmt: skip
            A = (K - sigma * S).tocsr()  # each backend converts only if it must
            c = None if U is None else -sigma * d
            return factorize_sum(A, U, c, backend=backend, definite=sigma < 0), sigma, None
        except SolverError:
            sigma = sigma * 1.01 - 1e-3 * (abs(sigma) + 1.0)
    raise SolverError(
        "could not factor K - sigma M at any shift tried; the model is singular "
        "(check supports and couplings)."
    )


def _symmetric_shift_invert(
    M, sigma: float, n_modes: int, halves, tol: float, ncv: int, v0: np.ndarray | None = None
) -> tuple[np.ndarray, np.ndarray]:
    """The ``n_modes`` eigenpairs nearest above ``sigma`` from the Cholesky factor of
    K - sigma M = P^T L L^T P by ARPACK's standard symmetric mode on
    C = L^-1 P M P^T L^-T (eigenvalues 1 / (lambda - sigma), eigenvectors L^T P phi):
    the fallback of :func:`_block_shift_invert` (ARPACK restarts where a fixed basis
    falls short, and the solve from a given start ``v0``, a vector of C's space)."""
    lower, upper = halves
    n = M.shape[0]
    op = spla.LinearOperator((n, n), matvec=lambda y: lower(M @ upper(y)), dtype=float)
    v0 = np.random.default_rng(0).standard_normal(n) if v0 is None else v0
    theta, Y = spla.eigsh(op, k=n_modes, which="LA", tol=tol, ncv=ncv, v0=v0)
    return sigma + 1.0 / theta, upper(Y)


LANCZOS_BLOCK = 2
"""Vectors per block Lanczos step: a triangular solve with two right-hand sides reads the
factor once for both (0.258 s against 0.215 s for one at 0.5 mm), and six modes then take
14 block steps (28 vectors) where single-vector Lanczos takes 20 and ARPACK 21 solves.
Wider blocks lose: PARDISO's 4 and 6 columns cost 1.9x and 2.3x one (measured once at
0.5 mm), and 3 vectors still need 12 steps. The block against ARPACK is a row of
``benchmarks/peers.py --whole-run``."""


def _block_shift_invert(
    M, sigma: float, n_modes: int, halves, tol: float, max_dim: int
) -> tuple[np.ndarray, np.ndarray] | None:
    """The ``n_modes`` eigenpairs nearest above ``sigma`` by block Lanczos on
    C = L^-1 P M P^T L^-T (K - sigma M = P^T L L^T P; eigenvalues 1 / (lambda - sigma),
    eigenvectors L^T P phi), the block method of commercial shift-invert solvers.

    Each step applies C to a block of :data:`LANCZOS_BLOCK` orthonormal vectors (one
    forward and one backward substitution with both right-hand sides, one M product),
    orthogonalizes the result against the whole basis twice (classical Gram-Schmidt:
    full reorthogonalization, the basis stays orthonormal to round-off, so no spurious
    copies of converged modes) and extends the block tridiagonal projection T. The Ritz
    pairs (theta, V s) of T have residuals ``|C V s - theta V s| = |B s_last|`` (B: the
    next block's QR factor, s_last: the last block's rows of s); the solve stops at the
    first step where the ``n_modes`` largest theta all satisfy ARPACK's test
    ``residual <= tol |theta|``. Returns None when ``max_dim`` basis vectors do not
    reach it (or the Krylov space closes early): the caller falls back to ARPACK."""
    lower, upper = halves
    n, b = M.shape[0], LANCZOS_BLOCK
    max_dim = min(max_dim, n - b)
    V = np.empty((n, max_dim + b), order="F")
    # U = P^T L^-T V, the backward halves of the steps' own solves, kept: the modes are
    # then U s (the half is linear), with no solve of n_modes right-hand sides at the end
    # (that one took 4.7 s the first time at 0.5 mm, 4.2 s of it the system faulting in
    # 618 MB of PARDISO work space for six columns; 0.19 s once warm)
    U = np.empty((n, max_dim + b), order="F")
    V[:, :b] = np.linalg.qr(np.random.default_rng(0).standard_normal((n, b)))[0]
    T = np.zeros((max_dim + b, max_dim + b))
    m = 0  # vectors before the current block
    while True:
        end = m + b
        U[:, m:end] = upper(V[:, m:end])
        W = lower(M @ U[:, m:end])
        basis = V[:, :end]
        for _ in range(2):
            h = basis.T @ W
            W -= basis @ h
            T[:end, m:end] += h
        Q, B = np.linalg.qr(W)
        upper_T = np.triu(T[:end, :end])
        theta, S = sla.eigh(upper_T + np.triu(upper_T, 1).T)
        theta, S = theta[::-1][:n_modes], S[:, ::-1][:, :n_modes]
        if end >= n_modes:
            residual = np.linalg.norm(B @ S[m:end], axis=0)
            if np.all(residual <= tol * np.abs(theta)):
                return sigma + 1.0 / theta, U[:, :end] @ S
        scale = max(float(np.abs(theta[0])), np.finfo(float).tiny)
        if end + b > max_dim or np.min(np.abs(np.diag(B))) <= 1e-10 * scale:
            return None
        V[:, end : end + b] = Q
        m = end


def solve_modal(
    K: sp.spmatrix,
    M: sp.spmatrix,
    n_modes: int = 6,
    influence: np.ndarray | None = None,
    total_mass: float | None = None,
    shift: float | None = None,
    backend: str = "auto",
    tol: float = 1e-12,
    factorization: Factorization | None = None,
    start: np.ndarray | None = None,
    ncv: int | None = None,
) -> ModalResult:
    """The ``n_modes`` modes nearest ``shift`` (default: zero, i.e. the lowest).

    ``influence`` (n_reduced, 3) holds ``T^T M_full r_d``; ``total_mass`` the model mass.
    A shift that lands on an eigenvalue is moved by 1% of its size and retried. A
    ``factorization`` of K - shift M from :func:`factor_shifted` may be passed in.
    ``start`` (the Lanczos start vector; default a fixed random one) and ``ncv`` (the
    Lanczos basis size; default max(2 n_modes + 1, 20)) let a caller that wants one or
    two modes pay for those only: the static deflection under the base acceleration is
    almost the first mode, so ``start=static, ncv=3`` converges f1 in about 4 solves.

    On K's own Cholesky factor (sigma = 0) the eigen solve works in C = L^-1 P M P^T L^-T
    (no M products of ARPACK's own): block Lanczos without a ``start``, ARPACK's standard
    mode from ``start`` mapped into C's space (L^T P x = L^-1 P K x) with one.
    """
    n = K.shape[0]
    if n_modes > n:
        raise ModelError(
            f"modal.modes = {n_modes} is too many for a model with {n} free DOFs; ask for fewer."
        )
    if factorization is None:
        factorization, sigma = factor_shifted(K, M, shift, backend)
    else:
        sigma = float(shift)
    halves = getattr(factorization, "cholesky_halves", None)
    ncv = min(n - 1, ncv or max(2 * n_modes + 1, 20))  # 21 solves for 6 modes
    if n <= DENSE_LIMIT:
        vals, vecs = _dense_modes(K, M, sigma, n_modes)
    else:
        try:
            with single_threaded_blas():
                # K's own factor (sigma = 0: a supported model); a free model's K - sigma M
                # keeps the generalized mode, whose run finds all six rigid-body modes
                # (the standard mode missed one of the six-fold 0 Hz in 2 of ~5 runs)
                if halves is not None and start is not None and sigma == 0.0:
                    # the start x in C's space: L^T P x = L^-1 P K x (a forward half)
                    v0 = halves[0](K @ start)
                    vals, vecs = _symmetric_shift_invert(M, sigma, n_modes, halves, tol, ncv, v0)
                elif halves is not None and sigma == 0.0:
                    found = _block_shift_invert(M, sigma, n_modes, halves, tol, 2 * ncv)
                    if found is None:
                        found = _symmetric_shift_invert(M, sigma, n_modes, halves, tol, ncv)
                    vals, vecs = found
                else:
                    op = spla.LinearOperator((n, n), matvec=factorization.solve, dtype=float)
                    v0 = np.random.default_rng(0).standard_normal(n) if start is None else start
                    vals, vecs = spla.eigsh(
                        K, k=n_modes, M=M, sigma=sigma, which="LM", OPinv=op, tol=tol,
                        ncv=ncv, v0=v0,
                    )  # fmt: skip
        except spla.ArpackNoConvergence as exc:
            raise SolverError(
                f"the eigen solver did not converge ({len(exc.eigenvalues)} of {n_modes} "
                "modes); ask for fewer modes or set modal.shift near the frequencies of "
                "interest."
            ) from None
    order = np.argsort(vals)
    vals, vecs = vals[order], vecs[:, order]
    norms = np.sqrt(np.einsum("ik,ik->k", vecs, M @ vecs))
    vecs = vecs / norms
    # a deterministic sign: the largest component of each mode is positive
    idx = np.argmax(np.abs(vecs), axis=0)
    vecs = vecs * np.sign(vecs[idx, np.arange(vecs.shape[1])])
    Kphi = K @ vecs
    res = np.linalg.norm(Kphi - (M @ vecs) * vals, axis=0) / np.maximum(
        np.linalg.norm(Kphi, axis=0), np.finfo(float).tiny
    )
    if not np.all(np.isfinite(vals)) or not np.all(np.isfinite(vecs)):
        raise SolverError("the eigen solve produced NaN or Inf; the model is ill-posed.")
    if influence is None:
        influence = np.zeros((n, 3))
    gamma = vecs.T @ influence
    meff = gamma**2
    mtot = float(total_mass) if total_mass else float("nan")
    freqs = np.sqrt(np.maximum(vals, 0.0)) / (2 * np.pi)
    return ModalResult(
        frequencies_hz=freqs, eigenvalues=vals, shapes=vecs, participation=gamma,
        effective_mass=meff, effective_mass_fraction=meff / mtot, total_mass=mtot,
        shift=sigma, residuals=res,
    )  # fmt: skip
