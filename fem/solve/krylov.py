"""The full harmonic method by an adaptive Krylov (moment-matching) reduced model.

Every damping model of the full method keeps the dynamic stiffness in the pencil of K
and M: with structural eta (eta = 2 zeta for a modal ratio) and Rayleigh C = alpha M +
beta K,

    A(w) = K (1 + i eta) + i w C - w^2 M = a(w) K + m(w) M,
    a(w) = 1 + i eta + i w beta,   m(w) = -w^2 + i w alpha.

So the response x(w) = A(w)^-1 b is a rational function of w that a rational Krylov
space of the pencil reproduces. The basis V (real, orthonormal) collects, for each
expansion point s (a real shift, (2 pi f)^2 of a frequency in the range):

    (K - s M)^-1 B,  [(K - s M)^-1 M] (K - s M)^-1 B,  ...       (block Arnoldi, CGS2)

with B the load vectors (here the base-excitation load; the readouts are applied to the
solution afterwards). Each point costs one real sparse factorization (M's low-rank point
mass term goes in as a Woodbury correction, :func:`fem.solve.lowrank.factorize_sum`) and
one solve per vector. The projected system ``(a Kr + m Mr) y = V^T B`` with ``Kr = V^T K
V``, ``Mr = V^T M V`` is solved at every frequency at once (batched dense LU); the
projection keeps K, C and M separately, so all three damping models are exact in it.

The answer is checked, not trusted: at every frequency the true residual
``||B - A(w) V y|| / ||B||`` of the full system is formed with sparse products
(``K V`` and ``M V`` are kept, so it costs two dense products per frequency). Where it
exceeds the tolerance, a new expansion point is placed at the worst frequency (or the
nearest point's sequence is extended when it is already there), until every frequency
passes; a frequency that still fails after :data:`MAX_POINTS` points is solved directly
and its solution added to the basis (the Galerkin solution is then exact there). The
result is therefore the direct solve's to the stated relative residual.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass, field

import numpy as np
import scipy.sparse as sp

from fem.errors import SolverError
from fem.solve.linalg import Factorization
from fem.solve.lowrank import factorize_sum, split

#: default relative residual ||b - A x|| / ||b|| every frequency must reach
TOLERANCE = 1e-8
#: Krylov vectors (block steps) generated per expansion point before each check
STEPS_PER_POINT = 8
#: expansion points before the remaining failures are solved directly
MAX_POINTS = 12
#: basis size at which the remaining failures are solved directly
MAX_VECTORS = 400
#: a residual passes when below TOLERANCE or this many times its rounding floor
FLOOR_FACTOR = 4.0
#: frequencies per batch of projected solves and residual products (bounds memory)
CHUNK = 64


@dataclass(frozen=True)
class PencilDamping:
    """The coefficients a(w), m(w) of A(w) = a K + m M for one damping model."""

    eta: float = 0.0
    alpha: float = 0.0
    beta: float = 0.0

    def coefficients(self, omega: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        w = np.asarray(omega, float)
        return 1 + 1j * self.eta + 1j * w * self.beta, -(w**2) + 1j * w * self.alpha


def pencil_damping(damping) -> PencilDamping:
    """The pencil coefficients of a :class:`fem.solve.harmonic.DampingModel` (the full
    method's reading: a modal ratio enters as eta = 2 zeta)."""
    if damping.kind == "rayleigh":
        return PencilDamping(alpha=float(damping.alpha), beta=float(damping.beta))
    return PencilDamping(eta=damping.full_eta())


@dataclass
class _Point:
    """One expansion point: its shift, factorization and the last block generated."""

    shift: float
    lu: Factorization
    last: np.ndarray
    steps: int = 0


@dataclass
class KrylovSolution:
    """The reduced model's answer on a frequency list.

    ``basis`` V (n, k) and ``coefficients`` Y (n_freq, k): the response at frequency i is
    ``V @ Y[i]`` (per load column when the load is a block: Y is (n_freq, k, n_load)).
    """

    freqs_hz: np.ndarray
    basis: np.ndarray
    coefficients: np.ndarray
    residuals: np.ndarray  # (n_freq,) relative residual of the full system
    limits: np.ndarray | None = None  # (n_freq,) what each residual had to reach
    shifts_hz: list[float] = field(default_factory=list)  # expansion points, as frequencies
    direct: list[float] = field(default_factory=list)  # frequencies solved directly
    factorizations: int = 0
    solves: int = 0  # block solves with a factorization

    def responses(self, project: sp.spmatrix | np.ndarray | None = None) -> np.ndarray:
        """(n_freq, n_out) readouts ``project @ x`` or (n_freq, n) full vectors."""
        left = self.basis if project is None else np.asarray(project @ self.basis)
        left = np.atleast_2d(left)
        return self.coefficients @ left.T


def _orthonormalise(block: np.ndarray, V: np.ndarray | None) -> np.ndarray:
    """Columns of ``block`` orthogonalised against ``V`` and each other (classical
    Gram-Schmidt twice, i.e. full re-orthogonalisation); nearly dependent ones dropped."""
    out = []
    for col in block.T:
        norm0 = np.linalg.norm(col)
        if norm0 == 0.0:
            continue
        v = col / norm0
        for _ in range(2):
            if V is not None and V.shape[1]:
                v = v - V @ (V.T @ v)
            if out:
                Q = np.column_stack(out)
                v = v - Q @ (Q.T @ v)
        norm = np.linalg.norm(v)
        if norm > 1e-10:
            out.append(v / norm)
    n = block.shape[0]
    return np.column_stack(out) if out else np.zeros((n, 0))


class _Basis:
    """V with K V and M V kept up to date (each new column costs two products)."""

    def __init__(self, K, M, n: int):
        self.K, self.M = K, M
        self.V = np.zeros((n, 0))
        self.KV = np.zeros((n, 0))
        self.MV = np.zeros((n, 0))

    def add(self, block: np.ndarray) -> np.ndarray:
        new = _orthonormalise(np.atleast_2d(block.T).T, self.V)
        if new.shape[1]:
            self.V = np.hstack([self.V, new])
            self.KV = np.hstack([self.KV, np.asarray(self.K @ new)])
            self.MV = np.hstack([self.MV, np.asarray(self.M @ new)])
        return new


class _RoundingFloor:
    """The relative residual below which ``b - A x`` cannot be evaluated in floating point:
    ``u || |a| |K| |x| + |m| |M| |x| || / ||b||`` with u the unit roundoff (the direct
    solve's own residual sits at this floor: about 1e-6 at the L-35's resonance, 2e-8 at
    0 Hz). A residual passes below ``max(tol, FLOOR_FACTOR * floor)``; the floor is only
    formed where the residual exceeds ``tol``."""

    def __init__(self, K, M, B: np.ndarray):
        S, U, d = split(M)
        self.absK = abs(sp.csr_matrix(K))
        self.absS = abs(S)
        self.absU = None if U is None else abs(sp.csc_matrix(U))
        self.absd = None if d is None else np.abs(d)
        self.b_norm = np.linalg.norm(B, axis=0)

    def _absM(self, X: np.ndarray) -> np.ndarray:
        out = self.absS @ X
        if self.absU is not None:
            out = out + self.absU @ (self.absd[:, None] * (self.absU.T @ X))
        return out

    def limits(self, V, Y, a, m, residuals, tol: float) -> np.ndarray:
        out = np.full(residuals.shape, tol)
        failing = np.flatnonzero(residuals > tol)
        u = np.finfo(float).eps / 2
        for lo in range(0, failing.size, CHUNK):
            idx = failing[lo : lo + CHUNK]
            nb = Y.shape[2]
            X = np.abs(np.einsum("nk,fkb->nfb", V, Y[idx])).reshape(V.shape[0], -1)
            bound = (self.absK @ X).reshape(-1, idx.size, nb) * np.abs(a[idx])[None, :, None]
            bound += self._absM(X).reshape(-1, idx.size, nb) * np.abs(m[idx])[None, :, None]
            floor = (u * np.linalg.norm(bound, axis=0) / self.b_norm).max(axis=1)
            out[idx] = np.maximum(tol, FLOOR_FACTOR * floor)
        return out


def _factor_point(K, M, shift: float, backend: str) -> Factorization:
    S, U, d = split(M)
    A = sp.csr_matrix(K - shift * S) if shift else sp.csr_matrix(K)
    c = None if U is None else -shift * d
    return factorize_sum(A, U, c, backend=backend, symmetric=True, definite=shift == 0.0)


def _solve_projected(
    basis: _Basis, B: np.ndarray, a: np.ndarray, m: np.ndarray
) -> tuple[np.ndarray, np.ndarray]:
    """Coefficients Y (nf, k, nb) of the Galerkin solution and the relative residuals."""
    V = basis.V
    Kr = V.T @ basis.KV
    Mr = V.T @ basis.MV
    Kr, Mr = 0.5 * (Kr + Kr.T), 0.5 * (Mr + Mr.T)
    rhs = V.T @ B  # (k, nb)
    b_norm = np.linalg.norm(B, axis=0)
    Y = np.empty((a.size, V.shape[1], B.shape[1]), complex)
    residuals = np.empty(a.size)
    W = np.hstack([basis.KV, basis.MV])  # (n, 2k)
    k = V.shape[1]
    for lo in range(0, a.size, CHUNK):
        sl = slice(lo, lo + CHUNK)
        Ar = a[sl, None, None] * Kr + m[sl, None, None] * Mr
        y = np.linalg.solve(Ar, np.broadcast_to(rhs, (Ar.shape[0], *rhs.shape)).astype(complex))
        Y[sl] = y
        # true residual B - a K V y - m M V y, all frequencies of the chunk in one product
        z = np.concatenate([a[sl, None, None] * y, m[sl, None, None] * y], axis=1)
        z = z.transpose(1, 0, 2).reshape(2 * k, -1)  # (2k, nc * nb)
        AVy = W @ z.real + 1j * (W @ z.imag)
        R = B[:, None, :] - AVy.reshape(B.shape[0], -1, B.shape[1])
        residuals[sl] = (np.linalg.norm(R, axis=0) / b_norm).max(axis=1)
    return Y, residuals


def krylov_solve(
    K: sp.spmatrix,
    M,
    load: np.ndarray,
    freqs_hz: np.ndarray,
    damping,
    *,
    tol: float = TOLERANCE,
    steps: int = STEPS_PER_POINT,
    max_points: int = MAX_POINTS,
    backend: str = "auto",
    seed: np.ndarray | None = None,
    factorization: tuple[Factorization, float] | None = None,
    echo: Callable[[str], None] | None = None,
) -> KrylovSolution:
    """The full system's response at every frequency of ``freqs_hz`` to the load (a
    vector or an (n, nb) block), to relative residual ``tol`` (module docstring).

    ``seed`` (n, j): vectors the basis starts from (the computed modes: the reduced model
    then holds the modal method's answer and corrects it); ``factorization``: ``(lu,
    s)`` of K - s M already at hand (the modal solve's), used as the first expansion point
    instead of factoring one at the middle of the range."""
    freqs = np.asarray(freqs_hz, float)
    if freqs.size == 0:
        raise SolverError("the harmonic sweep has no frequencies.")
    B = np.asarray(load, float)
    B = B[:, None] if B.ndim == 1 else B
    if not np.all(np.linalg.norm(B, axis=0) > 0):
        raise SolverError("the harmonic load vector is zero; nothing excites the model.")
    K = sp.csr_matrix(K)
    omega = 2 * np.pi * freqs
    a, m = pencil_damping(damping).coefficients(omega)
    sigma = -m / a  # x(w) = (K - sigma M)^-1 b / a
    basis = _Basis(K, M, K.shape[0])
    points: list[_Point] = []
    solution = KrylovSolution(freqs, basis.V, np.zeros((freqs.size, 0, B.shape[1])),
                              np.full(freqs.size, np.inf))  # fmt: skip

    def extend(point: _Point) -> None:
        block = point.last
        for _ in range(steps):
            if point.steps:
                block = np.asarray(M @ block)
            x = np.asarray(point.lu.solve(block if block.shape[1] > 1 else block[:, 0]))
            solution.solves += 1
            new = basis.add(x.reshape(block.shape[0], -1))
            point.steps += 1
            if not new.shape[1]:
                break  # the space is invariant: nothing new from this point
            block = new
        point.last = block

    def add_point(shift: float, lu: Factorization | None = None) -> None:
        for _attempt in range(4):
            try:
                lu = lu or _factor_point(K, M, shift, backend)
                break
            except SolverError:  # on an eigenvalue: step off it
                shift = shift * 1.01 + 1e-3 * (abs(shift) + 1.0)
        else:
            raise SolverError("could not factor K - s M at any expansion point tried.")
        solution.factorizations += lu is not reuse
        solution.shifts_hz.append(float(np.sqrt(max(shift, 0.0)) / (2 * np.pi)))
        point = _Point(shift, lu, B.copy())
        points.append(point)
        extend(point)

    if seed is not None:
        basis.add(np.asarray(seed, float).reshape(K.shape[0], -1))
    reuse = None if factorization is None else factorization[0]
    if factorization is not None:
        add_point(float(factorization[1]), reuse)
    else:  # the middle of the range in w^2 (the pencil's own variable)
        add_point(float(0.5 * (sigma.real.min() + sigma.real.max())))
    floor = _RoundingFloor(K, M, B)
    last_ratio = np.inf
    while True:
        Y, res = _solve_projected(basis, B, a, m)
        solution.coefficients, solution.residuals, solution.basis = Y, res, basis.V
        limit = floor.limits(basis.V, Y, a, m, res, tol)
        ratio = res / limit
        worst = int(np.argmax(ratio))
        if echo is not None:
            echo(f"krylov: {basis.V.shape[1]} vectors, {len(points)} points, worst residual "
                 f"{res[worst]:.2e} (limit {limit[worst]:.2e}) at {freqs[worst]:g} Hz")  # fmt: skip
        if ratio[worst] <= 1.0:
            solution.limits = limit
            return solution
        if len(points) >= max_points or basis.V.shape[1] >= MAX_VECTORS:
            break
        target = float(sigma[worst].real)
        near = min(points, key=lambda p: abs(p.shift - target))
        if abs(near.shift - target) <= 0.05 * max(abs(target), abs(near.shift), 1.0):
            if ratio[worst] > 0.5 * last_ratio:
                break  # extending that point no longer pays: go direct
            before = basis.V.shape[1]
            extend(near)
            if basis.V.shape[1] == before:
                break  # invariant there and still failing: go direct
        else:
            add_point(target)
        last_ratio = ratio[worst]
    # still failing: the direct solution at each failing frequency joins the basis (the
    # Galerkin solution is then that solution; its residual is the direct solve's)
    solved = np.zeros(freqs.size, bool)
    while True:
        limit = floor.limits(basis.V, solution.coefficients, a, m, solution.residuals, tol)
        open_ratio = np.where(solved, 0.0, solution.residuals / limit)
        worst = int(np.argmax(open_ratio))
        if open_ratio[worst] <= 1.0:
            solution.limits = limit
            return solution
        lu = factorize_sum(
            *_dynamic_stiffness(K, M, a[worst], m[worst]), backend=backend, symmetric=True
        )
        solution.factorizations += 1
        x = np.asarray(lu.solve(B.astype(complex))).reshape(B.shape)
        solved[worst] = True
        solution.direct.append(float(freqs[worst]))
        basis.add(np.hstack([x.real, x.imag]))
        Y, res = _solve_projected(basis, B, a, m)
        solution.coefficients, solution.residuals, solution.basis = Y, res, basis.V


def _dynamic_stiffness(K, M, a: complex, m: complex):
    """(sparse part, U, c) of a K + m M for :func:`factorize_sum`."""
    S, U, d = split(M)
    A = (a * K + m * S).tocsr()
    return A, U, (None if U is None else m * d)


def krylov_transfer(
    K: sp.spmatrix,
    M,
    load: np.ndarray,
    freqs_hz: np.ndarray,
    damping,
    project: sp.spmatrix | np.ndarray | None = None,
    backend: str = "auto",
    tol: float = TOLERANCE,
    **options,
) -> np.ndarray:
    """Like :func:`fem.solve.harmonic.full_transfer`: (n_freq, n_out) readouts, or
    (n_freq, n) full vectors when ``project`` is None (one load vector)."""
    solution = krylov_solve(K, M, load, freqs_hz, damping, tol=tol, backend=backend, **options)
    solution.coefficients = solution.coefficients[:, :, 0]
    return solution.responses(project)
