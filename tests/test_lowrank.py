"""The distributing point mass's term kept factored: S + U diag(d) U^T and its Woodbury
solves against the assembled matrix, and the models built with it."""

from __future__ import annotations

import numpy as np
import pytest
import scipy.sparse as sp
from conftest import SMALL_CASE

from fem.builders import build_model
from fem.case import load_case
from fem.errors import SolverError
from fem.solve.harmonic import DampingModel, full_transfer
from fem.solve.linalg import factorize
from fem.solve.lowrank import SparsePlusLowRank, WoodburyFactorization, factorize_sum, split
from fem.solve.modal import factor_shifted, solve_modal


def _random_parts(n: int = 400, r: int = 6, seed: int = 1):
    rng = np.random.default_rng(seed)
    lap = sp.diags([-1.0, 2.2, -1.0], [-1, 0, 1], shape=(n, n))
    S = sp.diags(rng.uniform(0.5, 1.5, n)) + 0.1 * lap
    rows = rng.choice(n, 60, replace=False)
    U = sp.csc_matrix((rng.standard_normal((60, r)).ravel(), (np.repeat(rows, r),
                       np.tile(np.arange(r), 60))), shape=(n, r))  # fmt: skip
    d = np.array([2.0, 2.0, 2.0, 0.0, 0.3, 0.0])  # zeros: a mass without rotary inertia
    return (lap * 50).tocsr(), S.tocsr(), U, d


def test_products_and_diagonal_equal_the_assembled_matrix() -> None:
    _, S, U, d = _random_parts()
    M = SparsePlusLowRank(S, U, d)
    dense = S.toarray() + U.toarray() @ np.diag(d) @ U.toarray().T
    x = np.random.default_rng(2).standard_normal((S.shape[0], 3))
    np.testing.assert_allclose(M @ x[:, 0], dense @ x[:, 0], rtol=1e-13, atol=1e-13)
    np.testing.assert_allclose(M @ x, dense @ x, rtol=1e-13, atol=1e-13)
    np.testing.assert_allclose(M.diagonal(), np.diag(dense), rtol=1e-14)
    np.testing.assert_allclose(M.toarray(), dense, rtol=1e-14, atol=1e-15)


@pytest.mark.parametrize("kind", ["spd", "complex_symmetric"])
def test_woodbury_solves_equal_dense_solves(kind: str) -> None:
    K, S, U, d = _random_parts()
    if kind == "spd":
        A, c, definite = (K + 3.0 * S).tocsc(), 3.0 * d, True
    else:
        A, c, definite = (K * (1 + 0.04j) - 0.7 * S).tocsc(), -0.7 * d, False
    f = factorize_sum(A, U, c, symmetric=True, definite=definite)
    assert isinstance(f, WoodburyFactorization)
    dense = A.toarray() + U.toarray() @ np.diag(c) @ U.toarray().T
    b = np.random.default_rng(3).standard_normal((A.shape[0], 2)).astype(A.dtype)
    np.testing.assert_allclose(f.solve(b), np.linalg.solve(dense, b), rtol=1e-10, atol=1e-12)
    np.testing.assert_allclose(f.solve(b[:, 0]), np.linalg.solve(dense, b[:, 0]), rtol=1e-10)


def test_a_singular_sum_is_a_solver_error() -> None:
    """A regular A whose low-rank update cancels a direction: A + u c u^T singular."""
    n = 50
    A = sp.identity(n, format="csc")
    u = np.zeros((n, 1))
    u[7] = 1.0
    with pytest.raises(SolverError, match="singular"):
        WoodburyFactorization(factorize(A, definite=True), sp.csc_matrix(u), np.array([-1.0]))


@pytest.fixture(scope="module")
def small(tmp_path_factory):
    path = tmp_path_factory.mktemp("lowrank") / "small.yaml"
    path.write_text(SMALL_CASE)
    return path


def test_distributing_mass_is_kept_factored_and_gives_the_assembled_answers(small) -> None:
    """Modes, participation and full harmonic responses with the factored term are those
    of the same model with the term assembled into one sparse matrix."""
    model = build_model(load_case(small))
    assert isinstance(model.M, SparsePlusLowRank)
    S, U, d = split(model.M)
    assert U.shape[1] == 3 and np.allclose(d, 1e-3)  # no rotary inertia: rank 3
    assembled = model.M.tocsr()
    stored = S.nnz + U.nnz
    assert 0 < assembled.nnz - S.nnz <= np.unique(U.indices).size ** 2  # the coupled block
    assert stored < assembled.nnz
    a = solve_modal(model.K, model.M, 4, model.influence, model.total_mass)
    b = solve_modal(model.K, assembled, 4, model.influence, model.total_mass)
    np.testing.assert_allclose(a.frequencies_hz, b.frequencies_hz, rtol=1e-10)
    np.testing.assert_allclose(a.effective_mass, b.effective_mass, rtol=1e-8, atol=1e-14)
    assert a.residuals.max() < 1e-8
    load = -model.influence[:, 2]
    freqs = np.array([0.0, 40.0, 0.9 * a.frequencies_hz[0]])
    R = model.readouts["gyro_ry"]
    for damping in (DampingModel("ratio", 0.02), DampingModel("rayleigh", alpha=3.0, beta=1e-6)):
        ha = full_transfer(model.K, model.M, load, freqs, damping, R)
        hb = full_transfer(model.K, assembled, load, freqs, damping, R)
        # both are direct solves with relative residuals ~2e-9 near the resonance
        np.testing.assert_allclose(ha, hb, rtol=1e-8)


def test_rotary_inertia_enters_the_factored_term(small) -> None:
    base = build_model(load_case(small))
    spun = build_model(
        load_case(small, ["point_mass.inertia=[1e-7 kg*m^2, 1e-7 kg*m^2, 1e-7 kg*m^2]"])
    )
    assert split(spun.M)[1].shape[1] == 6
    lu, sigma = factor_shifted(spun.K, spun.M)
    f_spun = solve_modal(spun.K, spun.M, 1, shift=sigma, factorization=lu).frequencies_hz[0]
    f_base = solve_modal(base.K, base.M, 1).frequencies_hz[0]
    f_ref = solve_modal(spun.K, spun.M.tocsr(), 1).frequencies_hz[0]
    assert f_spun == pytest.approx(f_ref, rel=1e-10)
    assert f_spun < f_base  # rotary inertia lowers the bending frequency


def test_rigid_coupling_keeps_one_sparse_matrix(small) -> None:
    model = build_model(load_case(small, ["point_mass.coupling=rigid"]))
    assert sp.issparse(model.M)
    assert model.total_mass == pytest.approx(sum(model.part_masses.values()), rel=1e-12)
