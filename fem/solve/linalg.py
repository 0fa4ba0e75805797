"""Sparse factorization backends behind one small interface.

``factorize(A)`` returns an object with ``solve(b)`` for a vector or a 2-D block of
right-hand sides. SuperLU (scipy) is always there; faster backends plug in here.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Protocol

import numpy as np
import scipy.sparse as sp
import scipy.sparse.linalg as spla

from fem.errors import SolverError


class Factorization(Protocol):
    backend: str

    def solve(self, b: np.ndarray) -> np.ndarray: ...


@dataclass
class SuperLUFactorization:
    """scipy's SuperLU with a symmetric ordering (minimum degree on A^T + A)."""

    lu: spla.SuperLU
    backend: str = "superlu"

    def solve(self, b: np.ndarray) -> np.ndarray:
        return self.lu.solve(np.asarray(b))


BACKENDS = ("superlu",)


def available_backends() -> tuple[str, ...]:
    return BACKENDS


def factorize(
    A: sp.spmatrix, backend: str = "auto", symmetric: bool = True, definite: bool = False
) -> Factorization:
    """Factor a square sparse matrix (real or complex).

    ``symmetric``: A = A^T (also complex symmetric); ``definite``: no pivoting needed.

    Raises SolverError when the matrix is exactly singular (e.g. an unconstrained model
    with a zero shift).
    """
    if backend not in ("auto", *BACKENDS):
        raise SolverError(
            f"unknown linear-solver backend {backend!r}; available: {', '.join(BACKENDS)}."
        )
    A = sp.csc_matrix(A)
    options = {"SymmetricMode": True} if symmetric else {}
    try:
        lu = spla.splu(
            A,
            permc_spec="MMD_AT_PLUS_A" if symmetric else "COLAMD",
            diag_pivot_thresh=(0.0 if definite else 0.01) if symmetric else 1.0,
            options=options,
        )
    except RuntimeError as exc:  # "Factor is exactly singular"
        raise SolverError(
            f"the system matrix is singular ({exc}); the model is not fully constrained or "
            "the shift equals an eigenvalue."
        ) from None
    return SuperLUFactorization(lu)
