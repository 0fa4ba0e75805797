"""The supported model's eigen solve: block shift-invert Lanczos on K's Cholesky factor
(fem/solve/modal.py), checked against dense LAPACK and ARPACK, on a clamped bar of square
cross-section whose bending modes come in exact pairs (y and z)."""

from __future__ import annotations

import numpy as np
import pytest
import scipy.linalg as sla
import scipy.sparse.linalg as spla
from conftest import STEEL, fixed_dofs

from fem.assembly import assemble
from fem.mesh.grid import box_mesh
from fem.solve import modal
from fem.solve.modal import factor_shifted, solve_modal


@pytest.fixture(scope="module")
def square_bar():
    """A 60 x 4 x 4 mm steel bar of hex8 cells clamped at x = 0 (675 free DOFs)."""
    mesh = box_mesh(0.06, 0.004, 0.004, 24, 2, 2, "hexahedron")
    K, M = assemble(mesh, "hex8", [STEEL])
    fixed = fixed_dofs(np.flatnonzero(mesh.points[:, 0] == 0.0))
    free = np.setdiff1d(np.arange(K.shape[0]), fixed)
    return K[free][:, free].tocsr(), M[free][:, free].tocsr()


def test_block_lanczos_finds_both_modes_of_each_pair_as_lapack(square_bar):
    K, M = square_bar
    assert K.shape[0] > modal.DENSE_LIMIT  # the sparse path
    lu, sigma = factor_shifted(K, M)
    assert sigma == 0.0 and lu.cholesky_halves is not None  # the block Lanczos path
    result = solve_modal(K, M, 6, factorization=lu, shift=sigma)
    # dense LAPACK is the less accurate here (it splits the pairs by 5e-9, the factor's
    # solves by 1e-11), ARPACK's generalized shift-invert mode agrees with the block
    dense = sla.eigh(K.toarray(), M.toarray(), eigvals_only=True)[:6]
    arpack = np.sort(spla.eigsh(K, k=6, M=M, sigma=0.0, which="LM", tol=1e-12)[0])
    assert result.eigenvalues == pytest.approx(dense, rel=1e-8)
    assert result.eigenvalues == pytest.approx(arpack, rel=1e-11)
    f = result.frequencies_hz
    assert f[1] == pytest.approx(f[0], rel=1e-9) and f[3] == pytest.approx(f[2], rel=1e-9)
    assert f[2] > 5 * f[0]  # pairs of the first two bending modes, then torsion/axial
    assert np.max(result.residuals) < 1e-8
    gram = result.shapes.T @ (M @ result.shapes)
    assert np.abs(gram - np.eye(6)).max() < 1e-10  # M-orthonormal, also within each pair


def _counted(half, widths: list[int]):
    """``half`` that records the number of right-hand sides of each call in ``widths``."""

    def counted(b):
        widths.append(1 if b.ndim == 1 else b.shape[1])
        return half(b)

    return counted


def test_block_lanczos_stops_as_soon_as_arpacks_test_holds(square_bar):
    """Fewer solves than ARPACK's 21 for six modes, the same frequencies."""
    K, M = square_bar
    lu, sigma = factor_shifted(K, M)
    lower, upper = lu.cholesky_halves
    calls: list[int] = []
    block = modal._block_shift_invert(M, 0.0, 6, (_counted(lower, calls), upper), 1e-12, 40)
    arpack = modal._symmetric_shift_invert(M, 0.0, 6, (lower, upper), 1e-12, 20)
    assert block is not None
    assert block[0] == pytest.approx(np.sort(arpack[0]), rel=1e-12)
    # the first block is the start; one more block (two vectors) per step
    assert len(calls) * modal.LANCZOS_BLOCK == sum(calls) < 2 * 20


def test_block_lanczos_modes_come_from_the_steps_own_backward_halves(square_bar):
    """Every backward half the solve calls is a step's block of LANCZOS_BLOCK columns:
    the modes are U s from the halves kept (no solve of n_modes right-hand sides at the
    end, whose PARDISO work space cost 4.7 s to fault in at 0.5 mm)."""
    K, M = square_bar
    lu, _ = factor_shifted(K, M)
    lower, upper = lu.cholesky_halves
    widths: list[int] = []
    vals, vecs = modal._block_shift_invert(M, 0.0, 6, (lower, _counted(upper, widths)), 1e-12, 40)
    assert set(widths) == {modal.LANCZOS_BLOCK}
    # and they are the eigenvectors: K phi = lambda M phi to round-off
    residual = K @ vecs - (M @ vecs) * vals
    assert np.linalg.norm(residual, axis=0).max() < 1e-8 * np.linalg.norm(K @ vecs, axis=0).min()


def test_a_basis_too_small_falls_back_to_arpack(square_bar, monkeypatch):
    K, M = square_bar
    lu, sigma = factor_shifted(K, M)
    assert modal._block_shift_invert(M, 0.0, 6, lu.cholesky_halves, 1e-12, 8) is None
    reference = solve_modal(K, M, 6, factorization=lu, shift=sigma)
    original = modal._block_shift_invert
    monkeypatch.setattr(
        modal, "_block_shift_invert", lambda M, s, k, h, tol, dim: original(M, s, k, h, tol, 8)
    )
    fallback = solve_modal(K, M, 6, factorization=lu, shift=sigma)
    assert fallback.frequencies_hz == pytest.approx(reference.frequencies_hz, rel=1e-12)
