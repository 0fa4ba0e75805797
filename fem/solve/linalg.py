"""Sparse factorization backends behind one small interface.

``factorize(A)`` returns an object with ``solve(b)`` for a vector or a 2-D block of
right-hand sides and a ``backend`` name. Backends:

``superlu``  scipy's SuperLU: always there, any matrix, but slow and memory hungry
             (about 10x slower than the others on a 170k-DOF hex20 model, MemoryError
             near 1e6 DOFs; DESIGN.md "Known pitfalls").
``pardiso``  Intel MKL PARDISO through a thin ctypes binding of ``libmkl_rt`` (the
             ``mkl`` wheel, part of the default install on x86-64): real SPD (Cholesky,
             ``mtype 2``), real symmetric indefinite (Bunch-Kaufman, ``-2``), complex
             symmetric (``6``, *not* Hermitian) and unsymmetric (``11``/``13``).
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

import ctypes
import glob
import os
import sys
import weakref
from collections.abc import Callable
from dataclasses import dataclass, field
from functools import lru_cache
from typing import Any, Protocol

import numpy as np
import scipy.sparse as sp
import scipy.sparse.linalg as spla
from numba import njit

from fem.errors import SolverError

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


def _singular(detail: str) -> SolverError:
    return SolverError(
        f"the system matrix is singular ({detail}); the model is not fully constrained or "
        "the shift equals an eigenvalue."
    )


# --------------------------------------------------------------------------- PARDISO

_PARDISO_MTYPE = {
    "spd": 2,
    "real_symmetric": -2,
    "real_general": 11,
    "complex_symmetric": 6,
    "complex_general": 13,
}
_PARDISO_ERRORS = {
    -1: "input inconsistent",
    -2: "not enough memory",
    -3: "reordering problem",
    -4: "zero pivot, numerical factorization or iterative refinement problem",
    -5: "unclassified (internal) error",
    -6: "reordering failed",
    -7: "diagonal matrix is singular",
    -8: "32-bit integer overflow problem",
    -9: "not enough memory for OOC",
    -10: "error opening OOC files",
    -11: "read/write error with OOC files",
}


def _mkl_rt_candidates() -> list[str]:
    """Where ``libmkl_rt`` may live: $JERKFEM_MKL_RT, the environment's lib/, the loader."""
    out = [os.environ.get("JERKFEM_MKL_RT", "")]
    for prefix in dict.fromkeys((sys.prefix, sys.base_prefix, os.path.dirname(sys.executable))):
        for sub in ("lib", "Library/bin", "../lib"):
            out += sorted(glob.glob(os.path.join(prefix, sub, "libmkl_rt.so*")), reverse=True)
            out += sorted(glob.glob(os.path.join(prefix, sub, "mkl_rt*.dll")), reverse=True)
    out += ["libmkl_rt.so.2", "libmkl_rt.so", "libmkl_rt.so.3", "mkl_rt.2.dll", "libmkl_rt.dylib"]
    return [c for c in out if c]


@lru_cache(maxsize=1)
def _mkl() -> Any | None:
    """The loaded MKL runtime with ``pardiso_64`` typed, or None when MKL is absent."""
    for cand in _mkl_rt_candidates():
        try:
            lib = ctypes.CDLL(cand)
            fn = lib.pardiso_64
        except (OSError, AttributeError):
            continue
        p = ctypes.c_void_p
        fn.argtypes = [p] * 16
        fn.restype = None
        lib.MKL_Set_Num_Threads_Local.argtypes = [ctypes.c_int]
        lib.MKL_Set_Num_Threads_Local.restype = ctypes.c_int
        return lib
    return None


def _i64(v: int) -> ctypes.c_int64:
    return ctypes.c_int64(int(v))


class PardisoFactorization:
    """One MKL PARDISO factorization (in-core, METIS ordering, 0-based CSR upper triangle
    for the symmetric types). Memory is released when the object is collected."""

    backend = "pardiso"

    def __init__(self, A: sp.spmatrix, kind: str):
        lib = _mkl()
        if lib is None:  # pragma: no cover - guarded by available_backends
            raise SolverError("MKL PARDISO is not installed; pip install mkl.")
        self._fn = lib.pardiso_64
        self.kind = kind
        self.mtype = _PARDISO_MTYPE[kind]
        self.dtype = np.complex128 if kind.startswith("complex") else np.float64
        symmetric = self.mtype in (2, -2, 6)
        if symmetric and sp.isspmatrix_csc(A) and A.dtype == self.dtype:
            # CSC of a symmetric A is the CSR of A^T = A: no conversion needed
            A_full = sp.csr_matrix((A.data, A.indices, A.indptr), shape=A.shape, copy=False)
        else:
            A_full = sp.csr_matrix(A, dtype=self.dtype)
        n = A_full.shape[0]
        self.n = n
        if symmetric:
            ptr, idx, val = _upper_csr(A_full.indptr, A_full.indices, A_full.data, n)
        else:
            B = A_full.copy()
            B.sort_indices()
            ptr, idx, val = B.indptr.astype(np.int64), B.indices.astype(np.int64), B.data
        self._data = np.ascontiguousarray(val)
        self._indptr = np.ascontiguousarray(ptr)
        self._indices = np.ascontiguousarray(idx)
        self._pt = np.zeros(64, dtype=np.int64)
        self.iparm = np.zeros(64, dtype=np.int64)
        ip = self.iparm
        ip[0] = 1  # not all defaults
        ip[1] = 2  # METIS nested dissection
        ip[7] = 0  # iterative refinement: two steps only when pivots were perturbed
        ip[9] = 8 if self.mtype in (2, -2, 6) else 13  # pivot perturbation 1e-8 / 1e-13
        if self.mtype in (-2, 6, 11, 13):
            ip[10] = 1  # scaling
            ip[12] = 1  # weighted matching (robust for indefinite systems)
        ip[17] = -1  # report nonzeros in the factor
        ip[20] = 1  # Bunch-Kaufman pivoting (symmetric indefinite)
        ip[34] = 1  # zero-based indices
        # variable block rows (VBSR, rows merged at 80 % equal pattern): the DOFs of a node
        # share one pattern, so the analysis orders a ~3x smaller graph. Measured at 165k
        # DOFs (L-35 0.5 mm): SPD analysis 4.7 -> 1.1 s, factor memory 1.90 -> 1.51 GB;
        # complex symmetric numeric factorization 36-45 -> 23 s. Same residuals.
        ip[36] = -80
        self._perm = np.zeros(1, dtype=np.int64)
        self._finalizer = weakref.finalize(
            self, _pardiso_release, self._fn, self._pt, self.mtype, self.iparm
        )
        dummy = np.zeros(1, self.dtype)
        try:
            self._call(11, dummy, dummy, 1)  # ordering and symbolic factorization
            self.factor_nnz = int(ip[17])
            self.peak_memory_kb = int(max(ip[14], ip[15] + ip[16]))
            try:
                self._call(22, dummy, dummy, 1)  # numerical factorization
            except MemoryError:
                raise MemoryError(
                    f"PARDISO needs about {self.peak_memory_kb / 2**20:.1f} GiB for the "
                    f"factor of this {n}-DOF matrix ({self.factor_nnz:.3g} nonzeros) and "
                    "could not get it; use a coarser mesh."
                ) from None
        except BaseException:
            self._finalizer()
            raise
        self.perturbed_pivots = int(ip[13])
        if self.perturbed_pivots:
            # tiny pivots were replaced by +-1e-8 |A|: fine for an ill-conditioned but
            # regular matrix (iterative refinement recovers), garbage for a singular one;
            # a test solve tells the two apart
            rhs = np.random.default_rng(0).standard_normal(n).astype(self.dtype)
            x = self.solve(rhs)
            res = np.linalg.norm(A_full @ x - rhs) / np.linalg.norm(rhs)
            if not np.isfinite(res) or res > 1e-6:
                self._finalizer()
                raise _singular(f"PARDISO replaced {self.perturbed_pivots} zero pivots")

    def _call(self, phase: int, b: np.ndarray, x: np.ndarray, nrhs: int) -> None:
        err = ctypes.c_int64(0)
        self._fn(
            self._pt.ctypes.data, ctypes.byref(_i64(1)), ctypes.byref(_i64(1)),
            ctypes.byref(_i64(self.mtype)), ctypes.byref(_i64(phase)), ctypes.byref(_i64(self.n)),
            self._data.ctypes.data, self._indptr.ctypes.data, self._indices.ctypes.data,
            self._perm.ctypes.data, ctypes.byref(_i64(nrhs)), self.iparm.ctypes.data,
            ctypes.byref(_i64(0)), b.ctypes.data, x.ctypes.data, ctypes.byref(err),
        )  # fmt: skip
        if err.value:
            msg = _PARDISO_ERRORS.get(int(err.value), "unknown error")
            if phase in (12, 22) and err.value in (-4, -7):
                raise _singular(f"PARDISO error {err.value}: {msg}")
            if err.value in (-2, -9):
                raise MemoryError(f"PARDISO: {msg}")
            raise SolverError(f"the sparse solver PARDISO failed (error {err.value}: {msg}).")

    def solve(self, b: np.ndarray) -> np.ndarray:
        b = np.asarray(b)
        if np.iscomplexobj(b) and self.dtype == np.float64:
            return self.solve(b.real) + 1j * self.solve(b.imag)
        shape = b.shape
        if shape[0] != self.n:
            raise ValueError(f"right-hand side has {shape[0]} rows, the matrix {self.n}.")
        nrhs = 1 if b.ndim == 1 else int(np.prod(shape[1:]))
        # PARDISO wants the right-hand sides as columns of a Fortran-ordered block
        bb = np.asfortranarray(b.reshape(self.n, nrhs), dtype=self.dtype)
        x = np.empty_like(bb, order="F")
        # a triangular solve with a few right-hand sides is memory bound: one thread is
        # as fast on an idle machine and much faster on a busy one (measured)
        lib = _mkl()
        previous = lib.MKL_Set_Num_Threads_Local(1) if nrhs < 4 else None
        try:
            self._call(33, bb, x, nrhs)
        finally:
            if previous is not None:
                lib.MKL_Set_Num_Threads_Local(previous)
        return x.reshape(shape)

    def free(self) -> None:
        """Release PARDISO's memory now (also done when the object is collected)."""
        if self._finalizer is not None:
            self._finalizer()


def _pardiso_release(fn: Callable, pt: np.ndarray, mtype: int, iparm: np.ndarray) -> None:
    err = ctypes.c_int64(0)
    dummy = np.zeros(1)
    idx = np.zeros(1, dtype=np.int64)
    fn(
        pt.ctypes.data, ctypes.byref(_i64(1)), ctypes.byref(_i64(1)), ctypes.byref(_i64(mtype)),
        ctypes.byref(_i64(-1)), ctypes.byref(_i64(1)), dummy.ctypes.data, idx.ctypes.data,
        idx.ctypes.data, idx.ctypes.data, ctypes.byref(_i64(1)), iparm.ctypes.data,
        ctypes.byref(_i64(0)), dummy.ctypes.data, dummy.ctypes.data, ctypes.byref(err),
    )  # fmt: skip


@njit(cache=True)
def _upper_csr(indptr, indices, data, n):
    """Upper triangle (with every diagonal entry stored) of a CSR matrix with sorted or
    unsorted rows; returns int64 indptr, indices and the values."""
    counts = np.zeros(n, dtype=np.int64)
    for r in range(n):
        has_diag = False
        for p in range(indptr[r], indptr[r + 1]):
            c = indices[p]
            if c >= r:
                counts[r] += 1
                if c == r:
                    has_diag = True
        if not has_diag:
            counts[r] += 1
    out_ptr = np.zeros(n + 1, dtype=np.int64)
    for r in range(n):
        out_ptr[r + 1] = out_ptr[r] + counts[r]
    out_idx = np.empty(out_ptr[n], dtype=np.int64)
    out_val = np.zeros(out_ptr[n], dtype=data.dtype)
    for r in range(n):
        q = out_ptr[r]
        has_diag = False
        for p in range(indptr[r], indptr[r + 1]):
            c = indices[p]
            if c >= r:
                if c == r:
                    has_diag = True
                out_idx[q] = c
                out_val[q] = data[p]
                q += 1
        if not has_diag:
            out_idx[q] = r
            out_val[q] = 0.0
        # sort the row (insertion sort: rows are short and nearly sorted)
        a = out_ptr[r]
        b = out_ptr[r + 1]
        for i in range(a + 1, b):
            ci = out_idx[i]
            vi = out_val[i]
            j = i - 1
            while j >= a and out_idx[j] > ci:
                out_idx[j + 1] = out_idx[j]
                out_val[j + 1] = out_val[j]
                j -= 1
            out_idx[j + 1] = ci
            out_val[j + 1] = vi
    return out_ptr, out_idx, out_val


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
        "pardiso": _mkl() is not None,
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
    A: sp.spmatrix, backend: str = "auto", symmetric: bool = True, definite: bool = False
) -> Factorization:
    """Factor a square sparse matrix (real or complex).

    ``symmetric``: A = A^T (also complex symmetric: not Hermitian); ``definite``: A is
    real symmetric positive definite (Cholesky allowed). ``backend``: ``auto`` or one of
    :data:`BACKENDS`; a backend that cannot handle the matrix kind is an error, never a
    silent wrong answer.

    Raises SolverError when the matrix is singular (e.g. an unconstrained model with a
    zero shift) or, with ``definite``, not positive definite.
    """
    if not sp.issparse(A):
        A = sp.csc_matrix(A)
    if A.shape[0] != A.shape[1]:
        raise SolverError(f"cannot factor a non-square {A.shape[0]} x {A.shape[1]} matrix.")
    kind = matrix_kind(A, symmetric, definite)
    name = choose_backend(kind, backend)
    out = _FACTORIZERS[name](A, kind)
    STATS.counts[name] = STATS.counts.get(name, 0) + 1
    return out
