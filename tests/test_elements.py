"""Element-level verification: patch tests, rigid-body modes, symmetry, definiteness, mass."""

from __future__ import annotations

import numpy as np
import pytest
from conftest import STEEL, fixed_dofs, rigid_translation

from fem.assembly import assemble
from fem.elements import hex8, hex20
from fem.elements.quadrature import gauss_legendre_hex
from fem.errors import MeshError
from fem.mesh import Mesh
from fem.mesh.grid import box_mesh
from fem.mesh.testing import distort
from fem.solve.modal import solve_modal

ELEMENTS = [("hex8", "hex8"), ("hex8i", "hex8"), ("hex20", "hex20")]


@pytest.mark.parametrize("module", [hex8, hex20])
def test_shape_functions_partition_of_unity_and_kronecker(module):
    xi, _ = gauss_legendre_hex(3)
    n, dn = module.shape_functions(xi)
    assert np.allclose(n.sum(axis=1), 1.0, atol=1e-14)
    assert np.allclose(dn.sum(axis=2), 0.0, atol=1e-13)
    n_nodes, _ = module.shape_functions(module.REFERENCE_NODES)
    assert np.allclose(n_nodes, np.eye(module.N_NODES), atol=1e-14)


@pytest.mark.parametrize("module", [hex8, hex20])
def test_shape_function_derivatives_match_finite_differences(module):
    rng = np.random.default_rng(1)
    xi = rng.uniform(-0.9, 0.9, size=(5, 3))
    _, dn = module.shape_functions(xi)
    h = 1e-6
    for d in range(3):
        step = np.zeros(3)
        step[d] = h
        fd = (module.shape_functions(xi + step)[0] - module.shape_functions(xi - step)[0]) / (2 * h)
        assert np.allclose(dn[:, d, :], fd, atol=1e-8)


def _patch_mesh(cell: str, distorted: bool) -> Mesh:
    mesh = box_mesh(2.0, 1.5, 1.0, 3, 3, 3, cell)
    return distort(mesh, 0.2, seed=7) if distorted else mesh


@pytest.mark.parametrize("distorted", [False, True])
@pytest.mark.parametrize(("element", "cell"), ELEMENTS)
def test_patch_test_constant_strain(element, cell, distorted):
    """Boundary nodes follow a linear field; interior nodes must reproduce it exactly."""
    mesh = _patch_mesh(cell, distorted)
    K, _ = assemble(mesh, element, [STEEL])
    A = np.array([[1.0, 0.4, -0.3], [0.2, -0.7, 0.5], [0.6, 0.1, 0.9]]) * 1e-3
    u_exact = (mesh.points @ A.T + np.array([1e-4, -2e-4, 3e-4])).ravel()
    x = mesh.points
    on_boundary = np.zeros(mesh.n_nodes, dtype=bool)
    lo, hi = x.min(axis=0), x.max(axis=0)
    on_boundary |= np.any(np.isclose(x, lo) | np.isclose(x, hi), axis=1)
    assert (~on_boundary).sum() > 0
    b = fixed_dofs(np.flatnonzero(on_boundary))
    i = fixed_dofs(np.flatnonzero(~on_boundary))
    Kc = K.tocsr()
    u_i = np.linalg.solve(Kc[i][:, i].toarray(), -Kc[i][:, b] @ u_exact[b])
    assert np.max(np.abs(u_i - u_exact[i])) < 1e-12 * np.max(np.abs(u_exact)) * 1e3
    # the constant stress state is in equilibrium: interior forces vanish
    f = K @ u_exact
    assert np.max(np.abs(f[i])) < 1e-9 * np.max(np.abs(f[b]))


@pytest.mark.parametrize(("element", "cell"), ELEMENTS)
def test_free_free_symmetry_definiteness_and_rigid_modes(element, cell):
    mesh = distort(box_mesh(3.0, 1.0, 1.0, 3, 1, 1, cell), 0.15, seed=3)
    K, M = assemble(mesh, element, [STEEL])
    Kd, Md = K.toarray(), M.toarray()
    assert np.allclose(Kd, Kd.T, rtol=0, atol=1e-12 * np.abs(Kd).max())
    assert np.allclose(Md, Md.T, rtol=0, atol=1e-15 * np.abs(Md).max())
    assert np.linalg.eigvalsh(Md)[0] > 0.0
    k_eig = np.linalg.eigvalsh(Kd)
    assert np.all(k_eig[:6] < 1e-9 * k_eig[-1])  # six zero-energy modes ...
    assert k_eig[6] > 1e-6 * k_eig[-1]  # ... and only six
    assert k_eig[0] > -1e-9 * k_eig[-1]  # positive semi-definite
    # rigid-body motions lie in the null space
    x = mesh.points
    for rot in np.eye(3):
        u = np.cross(rot, x).ravel()
        assert np.linalg.norm(Kd @ u) < 1e-9 * np.abs(Kd).max() * np.linalg.norm(u)


@pytest.mark.parametrize(("element", "cell"), ELEMENTS)
def test_free_free_modal_solve_finds_exactly_six_zero_modes(element, cell):
    mesh = box_mesh(0.1, 0.01, 0.002, 10, 2, 1, cell)
    K, M = assemble(mesh, element, [STEEL])
    res = solve_modal(K, M, 8)
    f = res.frequencies_hz
    assert np.all(f[:6] < 1e-4 * f[6])
    assert f[6] > 500.0  # first flexural mode of a 100 x 10 x 2 mm steel bar is ~1040 Hz


@pytest.mark.parametrize("lumped", [False, True])
@pytest.mark.parametrize(("element", "cell"), ELEMENTS)
def test_total_mass_equals_density_times_volume(element, cell, lumped):
    mesh = distort(box_mesh(0.02, 0.01, 0.005, 4, 2, 2, cell), 0.2, seed=11)
    _, M = assemble(mesh, element, [STEEL], lumped=lumped)
    volume = 0.02 * 0.01 * 0.005
    for d in range(3):
        r = rigid_translation(M.shape[0], d)
        assert r @ (M @ r) == pytest.approx(STEEL.density * volume, rel=1e-12)
    if lumped:
        assert M.nnz == M.shape[0] and M.diagonal().min() > 0


def test_inverted_cell_is_rejected_naming_it():
    mesh = box_mesh(1.0, 1.0, 1.0, 2, 1, 1, "hexahedron")
    cells = mesh.cells.copy()
    cells[1] = cells[1][[4, 5, 6, 7, 0, 1, 2, 3]]  # upside down
    bad = Mesh(mesh.points, cells, mesh.cell_type)
    with pytest.raises(MeshError, match=r"cell ids 1"):
        assemble(bad, "hex8", [STEEL])


def test_two_materials_are_assigned_per_cell():
    mesh = box_mesh(2.0, 1.0, 1.0, 2, 1, 1, "hexahedron")
    soft = type(STEEL)(STEEL.youngs_modulus / 10, 0.3, 1000.0)
    _, M = assemble(mesh, "hex8", [STEEL, soft], material_id=np.array([0, 1]))
    r = rigid_translation(M.shape[0], 2)
    assert r @ (M @ r) == pytest.approx(7800.0 + 1000.0, rel=1e-12)


def test_mass_has_its_own_block_diagonal_pattern():
    """M stores only the u_i-u_i couplings (a third of K's entries) in index arrays of its
    own, so changing one matrix's structure can never corrupt the other."""
    mesh = box_mesh(2.0, 1.0, 1.0, 2, 2, 1, "hexahedron20")
    K, M = assemble(mesh, "hex20", [STEEL])
    assert M.nnz * 3 == K.nnz
    assert not np.shares_memory(K.indices, M.indices)
    dense = M.toarray()
    M.eliminate_zeros()
    assert np.array_equal(M.toarray(), dense)
    rows, cols = M.nonzero()
    assert np.all(rows % 3 == cols % 3)
