"""Sparse factorization backends: every installed backend solves what it claims to, and
"auto" never hands a matrix to a backend that cannot handle its kind."""

from __future__ import annotations

import numpy as np
import pytest
import scipy.sparse as sp

from fem.errors import SolverError
from fem.solve import linalg
from fem.solve.linalg import (
    AUTO_ORDER,
    CAPABILITIES,
    KINDS,
    available_backends,
    choose_backend,
    factorize,
    matrix_kind,
)

AVAILABLE = available_backends()


def _laplacian_3d(n: int) -> sp.csr_matrix:
    """7-point Laplacian on an n^3 grid (SPD, condition number ~ n^2)."""
    one = sp.diags([-1.0, 2.0, -1.0], [-1, 0, 1], shape=(n, n))
    eye = sp.eye(n)
    return (
        sp.kron(sp.kron(one, eye), eye) + sp.kron(sp.kron(eye, one), eye)
        + sp.kron(sp.kron(eye, eye), one)
    ).tocsr()  # fmt: skip


@pytest.fixture(scope="module")
def systems() -> dict[str, tuple[sp.csr_matrix, np.ndarray, bool, bool]]:
    """name -> (A, b, symmetric, definite) for the kinds the tests exercise."""
    rng = np.random.default_rng(7)
    K = _laplacian_3d(8)  # 512 DOFs, eigenvalues in (0.1, 12)
    n = K.shape[0]
    M = sp.diags(rng.uniform(0.5, 1.5, n))
    b = rng.standard_normal(n)
    bc = b + 1j * rng.standard_normal(n)
    return {
        "spd": (K + 0.1 * M, b, True, True),
        # between eigenvalues: real symmetric indefinite (about half the pivots negative)
        "real_symmetric": ((K - 5.3 * M).tocsr(), b, True, False),
        # K (1 + i eta) - w^2 M: complex *symmetric*, not Hermitian
        "complex_symmetric": ((K * (1 + 0.04j) - 5.3 * M).tocsr(), bc, True, False),
        "real_general": ((K + sp.triu(K, 1) * 0.3 + 0.1 * M).tocsr(), b, False, False),
    }


def _residual(A: sp.spmatrix, x: np.ndarray, b: np.ndarray) -> float:
    return float(np.linalg.norm(A @ x - b) / np.linalg.norm(b))


def test_superlu_is_always_available():
    assert AVAILABLE[0] == "superlu"
    assert set(AVAILABLE) <= set(linalg.BACKENDS)


@pytest.mark.parametrize("backend", AVAILABLE)
@pytest.mark.parametrize("kind", ["spd", "real_symmetric", "complex_symmetric", "real_general"])
def test_backend_solves_what_it_claims(systems, backend, kind):
    A, b, symmetric, definite = systems[kind]
    assert matrix_kind(A, symmetric, definite) == kind
    if kind not in CAPABILITIES[backend]:
        with pytest.raises(SolverError, match="cannot factor"):
            factorize(A, backend, symmetric=symmetric, definite=definite)
        return
    f = factorize(A, backend, symmetric=symmetric, definite=definite)
    assert f.backend == backend
    x = f.solve(b)
    assert x.shape == b.shape
    assert _residual(A, x, b) < 1e-10
    # a block of right-hand sides gives the same columns
    B = np.column_stack([b, 2.0 * b, -b])
    X = f.solve(B)
    assert X.shape == B.shape
    np.testing.assert_allclose(X[:, 1], 2.0 * x, rtol=1e-9, atol=1e-12 * np.abs(x).max())
    assert _residual(A, X[:, 2], -b) < 1e-10


@pytest.mark.parametrize("backend", AVAILABLE)
def test_real_factorization_solves_complex_right_hand_side(systems, backend):
    A, b, _, _ = systems["spd"]
    f = factorize(A, backend, symmetric=True, definite=True)
    rhs = b + 2j * b
    x = f.solve(rhs)
    assert _residual(A, x, rhs) < 1e-10


@pytest.mark.parametrize("backend", AVAILABLE)
def test_singular_matrix_is_a_solver_error(backend):
    A = sp.diags(np.r_[np.ones(40), 0.0, np.ones(40)]).tocsr()
    with pytest.raises(SolverError, match="singular"):
        factorize(A, backend, symmetric=True, definite=backend == "cholmod")


@pytest.mark.parametrize("backend", [b for b in AVAILABLE if "spd" in CAPABILITIES[b]])
def test_definite_request_on_indefinite_matrix_is_an_error_or_exact(systems, backend):
    """definite=True on an indefinite matrix must never give a silently wrong answer."""
    A, b, _, _ = systems["real_symmetric"]
    try:
        f = factorize(A, backend, symmetric=True, definite=True)
    except SolverError:
        return
    assert _residual(A, f.solve(b), b) < 1e-10


@pytest.mark.parametrize("kind", KINDS)
def test_auto_picks_a_capable_installed_backend(kind):
    name = choose_backend(kind)
    assert name in AVAILABLE
    assert kind in CAPABILITIES[name]
    assert all(kind in CAPABILITIES[b] for b in AUTO_ORDER[kind])


def test_auto_never_gives_complex_to_cholesky_only_backends(monkeypatch, systems):
    """Even with every backend "installed", complex symmetric goes to one that handles it."""
    monkeypatch.setattr(linalg, "available_backends", lambda: tuple(linalg.BACKENDS))
    for kind in ("complex_symmetric", "complex_general", "real_symmetric"):
        assert choose_backend(kind) != "cholmod"
    A, b, _, _ = systems["complex_symmetric"]
    assert choose_backend(matrix_kind(A, True, False)) in ("pardiso", "mumps", "superlu")


def test_auto_on_the_test_systems_is_accurate(systems):
    for A, b, symmetric, definite in systems.values():
        f = factorize(A, symmetric=symmetric, definite=definite)
        assert _residual(A, f.solve(b), b) < 1e-10


def test_environment_variable_selects_backend(monkeypatch, systems):
    A, b, _, _ = systems["spd"]
    monkeypatch.setenv(linalg.ENV_BACKEND, "superlu")
    assert factorize(A, definite=True).backend == "superlu"
    monkeypatch.setenv(linalg.ENV_BACKEND, "nonsense")
    with pytest.raises(SolverError, match="unknown linear-solver backend"):
        factorize(A)


def test_unknown_or_missing_backend_is_one_clear_error(monkeypatch, systems):
    A, _, _, _ = systems["spd"]
    with pytest.raises(SolverError, match="unknown linear-solver backend 'lapack'"):
        factorize(A, "lapack")
    monkeypatch.setattr(linalg, "available_backends", lambda: ("superlu",))
    with pytest.raises(SolverError, match="not installed"):
        factorize(A, "pardiso")


@pytest.mark.skipif("pardiso" not in AVAILABLE, reason="MKL PARDISO not installed")
def test_pardiso_matches_superlu_on_a_stiff_model():
    """A clamped hex20 strip: the shifted stiffness (condition ~1e9) solved by both."""
    from fem.assembly import assemble
    from fem.material import IsotropicMaterial
    from fem.mesh.grid import box_mesh

    mesh = box_mesh(10e-3, 4e-3, 0.5e-3, 10, 4, 1, "hex20")
    K, M = assemble(mesh, "hex20", [IsotropicMaterial(195e9, 0.27, 7969.0)])
    free = np.setdiff1d(np.arange(K.shape[0]), (3 * mesh.node_sets["xmin"][:, None] + [0, 1, 2]))
    K = K[free][:, free]
    M = M[free][:, free]
    A = (K + 1e3 * M).tocsr()
    b = M @ np.ones(K.shape[0])
    xs = factorize(A, "superlu", definite=True).solve(b)
    xp = factorize(A, "pardiso", definite=True).solve(b)
    np.testing.assert_allclose(xp, xs, rtol=1e-8, atol=1e-10 * np.abs(xs).max())
