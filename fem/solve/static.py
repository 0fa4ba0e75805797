"""Linear static solve K u = f on a reduced system."""

from __future__ import annotations

import numpy as np
import scipy.sparse as sp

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
