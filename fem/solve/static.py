"""Linear static solve K u = f on a reduced system."""

from __future__ import annotations

import numpy as np
import scipy.sparse as sp
import scipy.sparse.linalg as spla

from fem.errors import SolverError
from fem.solve.linalg import Factorization, factorize


def solve_static(
    K: sp.spmatrix, f: np.ndarray, backend: str = "auto", factorization: Factorization | None = None
) -> np.ndarray:
    """Solve K u = f (f may be (n,) or (n, m)); raises SolverError on a singular K."""
    lu = factorization or factorize(K, backend=backend, symmetric=True, definite=True)
    u = lu.solve(f)
    if not np.all(np.isfinite(u)):
        raise SolverError(
            "the static solve produced NaN or Inf; the model is not fully constrained."
        )
    return u


def solve_static_shifted(
    K: sp.spmatrix,
    f: np.ndarray,
    shifted: Factorization,
    rtol: float = 1e-12,
    max_iter: int = 100,
) -> np.ndarray | None:
    """Solve K u = f by conjugate gradients preconditioned with a factorization of
    K - sigma M (sigma < 0, so both are SPD). The preconditioned spectrum lies in
    [1, 1 + |sigma| / lambda_1], so a shift below the first eigenvalue converges in a few
    iterations and saves a second factorization. Returns None when it does not converge
    (the caller then factors K)."""
    n = K.shape[0]
    prec = spla.LinearOperator((n, n), matvec=shifted.solve, dtype=float)
    u, info = spla.cg(K, f, x0=shifted.solve(f), rtol=rtol, atol=0.0, maxiter=max_iter, M=prec)
    return u if info == 0 else None
