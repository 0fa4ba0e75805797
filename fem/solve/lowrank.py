"""A sparse matrix plus a low-rank term, and the Woodbury solve that goes with it.

A point mass on a *distributing* coupling adds ``U diag(d) U^T`` to the reduced mass
matrix, where the r = 6 columns of ``U`` are the rows of the coupling map
(``G^T``, one column per reference DOF) and ``d`` holds (m, m, m, Ixx, Iyy, Izz). Each
column touches all 3 n DOFs of the n coupled nodes, so the term is a dense
(3 n) x (3 n) block: 0.5 M entries for the paper's 1 mm pinball (237 nodes), but 0.6 G
entries (4.6 GB) for the ~8000 nodes of a 0.15 mm one, more than the whole stiffness
matrix. :class:`SparsePlusLowRank` keeps the term factored instead: products and the
diagonal cost O(nnz(S) + r nnz(U)), and a matrix ``A_s + U diag(c) U^T`` is solved by
factoring only the sparse ``A_s`` and correcting with the Sherman-Morrison-Woodbury
identity (:class:`WoodburyFactorization`)::

    (A + U C U^T)^-1 = A^-1 - Z (I + C U^T Z)^-1 C U^T A^-1,    Z = A^-1 U,

which needs no inverse of C (a point mass without rotary inertia has zeros in d).
"""

from __future__ import annotations

import warnings

import numpy as np
import scipy.linalg as sla
import scipy.sparse as sp
import scipy.sparse.linalg as spla

from fem.errors import SolverError
from fem.solve.linalg import Factorization, factorize


class SparsePlusLowRank(spla.LinearOperator):
    """The symmetric matrix ``S + U diag(d) U^T`` with S sparse (n x n), U sparse (n x r).

    Behaves like the sparse matrices it stands in for where the solvers need it
    (``@`` with vectors and blocks, ``diagonal()``, ``toarray()``, ``tocsr()``); sums
    with other matrices are formed by :func:`split`, never densely.
    """

    def __init__(self, sparse: sp.spmatrix, U: sp.spmatrix, d: np.ndarray):
        self.sparse = sp.csr_matrix(sparse)
        self.U = sp.csc_matrix(U)
        self.d = np.asarray(d, dtype=float)
        n = self.sparse.shape[0]
        if self.U.shape != (n, self.d.size):
            raise ValueError(f"U is {self.U.shape}, expected ({n}, {self.d.size}).")
        super().__init__(dtype=np.result_type(self.sparse.dtype, float), shape=(n, n))

    def _matvec(self, x: np.ndarray) -> np.ndarray:
        x = np.asarray(x).reshape(-1)
        return self.sparse @ x + self.U @ (self.d * (self.U.T @ x))

    def _matmat(self, X: np.ndarray) -> np.ndarray:
        return self.sparse @ X + self.U @ (self.d[:, None] * (self.U.T @ X))

    def _adjoint(self) -> SparsePlusLowRank:
        return self  # real symmetric

    def diagonal(self) -> np.ndarray:
        return self.sparse.diagonal() + np.asarray(self.U.multiply(self.U) @ self.d).ravel()

    def tocsr(self) -> sp.csr_matrix:
        """The assembled matrix (dense in the coupled block: for small models and tests)."""
        return (self.sparse + self.U @ sp.diags(self.d) @ self.U.T).tocsr()

    def toarray(self) -> np.ndarray:
        return self.tocsr().toarray()


def split(M) -> tuple[sp.csr_matrix, sp.csc_matrix | None, np.ndarray | None]:
    """(S, U, d) of ``M = S + U diag(d) U^T``; (M, None, None) for a plain sparse M."""
    if isinstance(M, SparsePlusLowRank):
        return M.sparse, M.U, M.d
    return sp.csr_matrix(M), None, None


class WoodburyFactorization:
    """Solves with ``A + U diag(c) U^T`` from a factorization of A (see module docstring).

    Setup: one block solve with the r columns of U and an r x r LU of the capacitance
    matrix ``I + diag(c) U^T A^-1 U``; each solve: one solve with A plus O(n r).
    """

    def __init__(self, base: Factorization, U: sp.spmatrix, c: np.ndarray):
        self.base = base
        self.backend = base.backend
        self.U = sp.csc_matrix(U)
        self.c = np.asarray(c)
        self.Z = np.asarray(base.solve(self.U.toarray()))  # (n, r) = A^-1 U
        r = self.c.size
        capacitance = np.eye(r) + self.c[:, None] * np.asarray(self.U.T @ self.Z)
        with warnings.catch_warnings():  # singular: reported below, in our words
            warnings.simplefilter("ignore", sla.LinAlgWarning)
            self._lu = sla.lu_factor(capacitance, check_finite=False)
        rcond = np.abs(np.diag(self._lu[0])).min() / max(np.abs(np.diag(self._lu[0])).max(), 1e-300)
        if not np.isfinite(rcond) or rcond < 1e-13:
            raise SolverError(
                "the matrix with the point mass's coupling term is singular (the Woodbury "
                "capacitance matrix has no inverse); the model is singular at this shift."
            )

    def solve(self, b: np.ndarray) -> np.ndarray:
        y = np.asarray(self.base.solve(b))
        t = self.U.T @ y
        ct = self.c[:, None] * t if t.ndim == 2 else self.c * t
        return y - self.Z @ sla.lu_solve(self._lu, ct, check_finite=False)

    def free(self) -> None:
        free = getattr(self.base, "free", None)
        if free is not None:
            free()


def factorize_sum(
    A_sparse: sp.spmatrix,
    U: sp.spmatrix | None,
    c: np.ndarray | None,
    backend: str = "auto",
    symmetric: bool = True,
    definite: bool = False,
) -> Factorization:
    """Factor ``A_sparse + U diag(c) U^T``: only the sparse part goes to the backend.

    ``definite`` refers to the sparse part (the term is added after factoring)."""
    base = factorize(A_sparse, backend=backend, symmetric=symmetric, definite=definite)
    if U is None:
        return base
    return WoodburyFactorization(base, U, c)
