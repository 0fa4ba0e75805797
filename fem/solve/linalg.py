"""Sparse factorization backends behind one small interface.

``factorize(A)`` returns an object with ``solve(b)`` for a vector or a 2-D block of
right-hand sides and a ``backend`` name. Backends:

``superlu``  scipy's SuperLU: always there, any matrix, but slow and memory hungry
             (about 10x slower than the others on a 170k-DOF hex20 model, MemoryError
             near 1e6 DOFs; benchmarks/README.md).
``pardiso``  Intel MKL PARDISO (:mod:`fem.solve.pardiso`, a ctypes binding of the ``mkl``
             wheel's ``libmkl_rt``, part of the default install on x86-64): real SPD,
             real symmetric indefinite, complex symmetric (*not* Hermitian), unsymmetric.
``mumps``    MUMPS (``python-mumps`` on Debian's ``libmumps-seq-dev``): real and complex,
             symmetric (LDL^T) or not. Optional: needs apt and a source build.
``cholmod``  CHOLMOD (``scikit-sparse`` on ``libsuitesparse-dev``): real SPD only.
             Optional. CHOLMOD silently gives wrong answers for complex *symmetric*
             matrices (it factors Hermitian ones), so it is never offered one.

``backend="auto"`` takes the first backend of :data:`AUTO_ORDER` that is installed and
handles the matrix kind (see :func:`matrix_kind`); the environment variable
``JERKFEM_LINEAR_SOLVER`` (a backend name) replaces ``auto`` everywhere, which is how
benchmarks run the whole pipeline with one backend. The order comes from the
measurements in ``benchmarks/RESULTS-convergence-peers.md`` (L-35 meshes, 2 cores).
"""

from __future__ import annotations

import os
from collections.abc import Callable
from dataclasses import dataclass, field
from functools import lru_cache
from typing import Any, Protocol

import numpy as np
import scipy.sparse as sp
import scipy.sparse.linalg as spla

from fem.errors import SolverError
from fem.solve.pardiso import PardisoFactorization, mkl_runtime
from fem.solve.singular import singular_matrix_error as _singular

#: matrix kinds a backend may handle
KINDS = ("spd", "real_symmetric", "real_general", "complex_symmetric", "complex_general")

#: which matrix kinds each backend handles correctly
CAPABILITIES: dict[str, frozenset[str]] = {
    "superlu": frozenset(KINDS),
    "pardiso": frozenset(KINDS),
    "mumps": frozenset(KINDS),
    "cholmod": frozenset({"spd"}),
}

#: "auto" preference per matrix kind, fastest first (measured: RESULTS-convergence-peers.md)
AUTO_ORDER: dict[str, tuple[str, ...]] = {
    "spd": ("pardiso", "cholmod", "mumps", "superlu"),
    "real_symmetric": ("pardiso", "mumps", "superlu"),
    "real_general": ("pardiso", "mumps", "superlu"),
    "complex_symmetric": ("pardiso", "mumps", "superlu"),
    "complex_general": ("pardiso", "mumps", "superlu"),
}

BACKENDS = ("superlu", "pardiso", "mumps", "cholmod")
ENV_BACKEND = "JERKFEM_LINEAR_SOLVER"


class Factorization(Protocol):
    backend: str

    def solve(self, b: np.ndarray) -> np.ndarray: ...


def matrix_kind(A: sp.spmatrix, symmetric: bool = True, definite: bool = False) -> str:
    """The kind of ``A`` as the caller declares it: ``spd`` needs real, symmetric and
    ``definite``; complex matrices are never ``spd`` (complex *symmetric* is not
    Hermitian)."""
    if np.issubdtype(A.dtype, np.complexfloating):
        return "complex_symmetric" if symmetric else "complex_general"
    if not symmetric:
        return "real_general"
    return "spd" if definite else "real_symmetric"


# --------------------------------------------------------------------------- SuperLU


@dataclass
class SuperLUFactorization:
    """scipy's SuperLU with a symmetric ordering (minimum degree on A^T + A)."""

    lu: spla.SuperLU
    complex_: bool = False
    backend: str = "superlu"

    def solve(self, b: np.ndarray) -> np.ndarray:
        b = np.asarray(b)
        if np.iscomplexobj(b) and not self.complex_:
            return self.lu.solve(np.ascontiguousarray(b.real)) + 1j * self.lu.solve(
                np.ascontiguousarray(b.imag)
            )
        return self.lu.solve(b)


def _superlu(A: sp.csc_matrix, kind: str) -> SuperLUFactorization:
    symmetric = kind in ("spd", "real_symmetric", "complex_symmetric")
    options = {"SymmetricMode": True} if symmetric else {}
    try:
        lu = spla.splu(
            A,
            permc_spec="MMD_AT_PLUS_A" if symmetric else "COLAMD",
            diag_pivot_thresh=(0.0 if kind == "spd" else 0.01) if symmetric else 1.0,
            options=options,
        )
    except RuntimeError as exc:  # "Factor is exactly singular"
        raise _singular(str(exc)) from None
    return SuperLUFactorization(lu, np.iscomplexobj(A.data))


# --------------------------------------------------------------------------- MUMPS


@dataclass
class MumpsFactorization:
    """MUMPS (sequential) via python-mumps; LDL^T for symmetric matrices."""

    ctx: Any
    n: int
    complex_: bool
    backend: str = "mumps"

    def solve(self, b: np.ndarray) -> np.ndarray:
        b = np.asarray(b)
        if np.iscomplexobj(b) and not self.complex_:
            return self.solve(b.real) + 1j * self.solve(b.imag)
        dtype = np.complex128 if self.complex_ else np.float64
        return self.ctx.solve(np.asarray(b, dtype=dtype))


def _mumps(A: sp.spmatrix, kind: str) -> MumpsFactorization:
    import mumps

    cplx = kind.startswith("complex")
    dtype = np.complex128 if cplx else np.float64
    A = sp.coo_matrix(A, dtype=dtype)
    symmetric = kind in ("spd", "real_symmetric", "complex_symmetric")
    ctx = mumps.Context()
    ctx.set_matrix(A, symmetric=symmetric)
    try:
        ctx.factor(ordering=_mumps_ordering())
    except RuntimeError as exc:
        text = str(exc)
        if "-10" in text or "singular" in text.lower():
            raise _singular(f"MUMPS: {text}") from None
        if "-9" in text or "-13" in text:
            raise MemoryError(f"MUMPS: {text}") from None
        raise SolverError(f"the sparse solver MUMPS failed ({text}).") from None
    return MumpsFactorization(ctx, A.shape[0], cplx)


@lru_cache(maxsize=1)
def _mumps_ordering() -> str:
    """METIS if this MUMPS build has it (Debian's sequential one has SCOTCH), else auto."""
    import mumps

    have = mumps.possible_orderings()
    return next((o for o in ("metis", "scotch") if o in have), "auto")


# --------------------------------------------------------------------------- CHOLMOD


@dataclass
class CholmodFactorization:
    """CHOLMOD supernodal Cholesky (scikit-sparse); real SPD only."""

    factor: Any
    backend: str = "cholmod"

    def solve(self, b: np.ndarray) -> np.ndarray:
        b = np.asarray(b)
        if np.iscomplexobj(b):
            return self.solve(b.real) + 1j * self.solve(b.imag)
        return np.asarray(self.factor(b))


def _cholmod(A: sp.spmatrix, kind: str) -> CholmodFactorization:
    from sksparse import cholmod

    try:
        f = cholmod.cholesky(sp.csc_matrix(A, dtype=np.float64))
    except cholmod.CholmodNotPositiveDefiniteError as exc:
        raise _singular(f"CHOLMOD: {exc}") from None
    return CholmodFactorization(f)


# --------------------------------------------------------------------------- registry


def _importable(module: str) -> bool:
    try:
        __import__(module)
    except Exception:  # noqa: BLE001 - a broken optional install counts as absent
        return False
    return True


@lru_cache(maxsize=1)
def available_backends() -> tuple[str, ...]:
    """Installed backends, in :data:`BACKENDS` order (``superlu`` always first)."""
    present = {
        "superlu": True,
        "pardiso": mkl_runtime() is not None,
        "mumps": _importable("mumps"),
        "cholmod": _importable("sksparse.cholmod"),
    }
    return tuple(b for b in BACKENDS if present[b])


def choose_backend(kind: str, backend: str = "auto") -> str:
    """The backend ``factorize`` uses for a matrix of ``kind`` (see :data:`AUTO_ORDER`)."""
    if backend == "auto":
        backend = os.environ.get(ENV_BACKEND, "").strip().lower() or "auto"
    avail = available_backends()
    if backend == "auto":
        for name in AUTO_ORDER[kind]:
            if name in avail:
                return name
        return "superlu"  # pragma: no cover - superlu is always available
    if backend not in BACKENDS:
        raise SolverError(
            f"unknown linear-solver backend {backend!r}; choose one of auto, "
            f"{', '.join(BACKENDS)} (installed: {', '.join(avail)})."
        )
    if backend not in avail:
        raise SolverError(
            f"the linear-solver backend {backend!r} is not installed (installed: "
            f"{', '.join(avail)}); see the README for how to install it."
        )
    if kind not in CAPABILITIES[backend]:
        raise SolverError(
            f"the linear-solver backend {backend!r} cannot factor a {kind.replace('_', ' ')} "
            "matrix; use backend 'auto'."
        )
    return backend


_FACTORIZERS: dict[str, Callable[[sp.spmatrix, str], Factorization]] = {
    "superlu": lambda A, kind: _superlu(sp.csc_matrix(A), kind),
    "pardiso": PardisoFactorization,
    "mumps": _mumps,
    "cholmod": _cholmod,
}


@dataclass
class FactorStats:
    """Counters for benchmarks: how many factorizations each backend did."""

    counts: dict[str, int] = field(default_factory=dict)


STATS = FactorStats()


def factorize(
    A: sp.spmatrix,
    backend: str = "auto",
    symmetric: bool = True,
    definite: bool = False,
    reuse: Factorization | None = None,
) -> Factorization:
    """Factor a square sparse matrix (real or complex).

    ``symmetric``: A = A^T (also complex symmetric: not Hermitian); ``definite``: A is
    real symmetric positive definite (Cholesky allowed). ``backend``: ``auto`` or one of
    :data:`BACKENDS`; a backend that cannot handle the matrix kind is an error, never a
    silent wrong answer.

    ``reuse``: a factorization the caller no longer needs, of a matrix with the same
    sparsity pattern (a design study's designs of one mesh topology): when its backend
    can (PARDISO), the ordering and symbolic factorization are kept and only the
    numerical factorization runs, *in place*: ``reuse`` then holds the new factor and is
    returned. Otherwise a new factorization is made and ``reuse`` is left alone.

    Raises SolverError when the matrix is singular (e.g. an unconstrained model with a
    zero shift) or, with ``definite``, not positive definite.
    """
    if not sp.issparse(A):
        A = sp.csc_matrix(A)
    if A.shape[0] != A.shape[1]:
        raise SolverError(f"cannot factor a non-square {A.shape[0]} x {A.shape[1]} matrix.")
    kind = matrix_kind(A, symmetric, definite)
    name = choose_backend(kind, backend)
    refactor = getattr(reuse, "refactor", None)
    if (
        refactor is not None
        and reuse.backend == name
        and getattr(reuse, "kind", None) == kind
        and refactor(A)
    ):
        STATS.counts[f"{name} numeric only"] = STATS.counts.get(f"{name} numeric only", 0) + 1
        return reuse
    out = _FACTORIZERS[name](A, kind)
    STATS.counts[name] = STATS.counts.get(name, 0) + 1
    return out
