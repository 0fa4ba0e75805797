"""tet10 verification: quadrature, shape functions, patch tests, rigid-body modes, mass,
and a clamped bar on a gmsh tetrahedral mesh against Euler–Bernoulli."""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
import pytest
from conftest import STEEL, STEEL_NU0, fixed_dofs, rigid_translation

from fem.analytic import cantilever_frequencies_hz
from fem.assembly import assemble
from fem.constraints import build_reduction
from fem.elements import tet10
from fem.errors import MeshError
from fem.mesh import Mesh
from fem.mesh.quality import cell_volumes, min_jacobian_ratio
from fem.mesh.read import read_mesh
from fem.mesh.topology import boundary_nodes as surface_nodes
from fem.solve.modal import solve_modal

# --------------------------------------------------------------------------- meshes

#: Kuhn's six tetrahedra of the unit cube along its diagonal 0 -> 7 (lattice corners)
_KUHN = [
    [(0, 0, 0), (1, 0, 0), (1, 1, 0), (1, 1, 1)],
    [(0, 0, 0), (1, 0, 0), (1, 0, 1), (1, 1, 1)],
    [(0, 0, 0), (0, 1, 0), (1, 1, 0), (1, 1, 1)],
    [(0, 0, 0), (0, 1, 0), (0, 1, 1), (1, 1, 1)],
    [(0, 0, 0), (0, 0, 1), (1, 0, 1), (1, 1, 1)],
    [(0, 0, 0), (0, 0, 1), (0, 1, 1), (1, 1, 1)],
]


def kuhn_tet10_box(lx: float, ly: float, lz: float, n: tuple[int, int, int]) -> Mesh:
    """A conforming straight-edged tet10 mesh of a box (6 tetrahedra per grid cell)."""
    nx, ny, nz = n
    axes = [np.linspace(0.0, s, k + 1) for s, k in zip((lx, ly, lz), n, strict=True)]
    X, Y, Z = np.meshgrid(*axes, indexing="ij")
    points = np.column_stack([X.ravel(), Y.ravel(), Z.ravel()])
    shape = (nx + 1, ny + 1, nz + 1)
    ci, cj, ck = (a.ravel() for a in np.meshgrid(*(np.arange(k) for k in n), indexing="ij"))
    corners = []
    for tet in _KUHN:
        corners.append(
            np.column_stack(
                [np.ravel_multi_index((ci + a, cj + b, ck + c), shape) for a, b, c in tet]
            )
        )
    t4 = np.vstack(corners)
    p = points[t4]
    vol = np.einsum("ij,ij->i", np.cross(p[:, 1] - p[:, 0], p[:, 2] - p[:, 0]), p[:, 3] - p[:, 0])
    t4[vol < 0] = t4[vol < 0][:, [0, 2, 1, 3]]  # positive orientation
    ends = t4[:, tet10.EDGES].reshape(-1, 2)
    key = np.sort(ends, axis=1)
    unique, inverse = np.unique(key, axis=0, return_inverse=True)
    mids = len(points) + inverse.reshape(-1, 6)
    points = np.vstack([points, 0.5 * (points[unique[:, 0]] + points[unique[:, 1]])])
    return Mesh(points=points, cells=np.hstack([t4, mids]), cell_type="tetra10")


def distorted(mesh: Mesh, amplitude: float, seed: int) -> Mesh:
    """Move interior corner nodes randomly; midside nodes stay at their edge midpoints."""
    p = mesh.points.copy()
    lo, hi = p.min(axis=0), p.max(axis=0)
    corners = np.unique(mesh.cells[:, :4])
    interior = corners[~np.any(np.isclose(p[corners], lo) | np.isclose(p[corners], hi), axis=1)]
    rng = np.random.default_rng(seed)
    p[interior] += amplitude * rng.uniform(-1.0, 1.0, size=(interior.size, 3))
    ends = mesh.cells[:, tet10.EDGES]
    p[mesh.cells[:, 4:]] = 0.5 * (p[ends[..., 0]] + p[ends[..., 1]])
    return Mesh(points=p, cells=mesh.cells, cell_type="tetra10")


def gmsh_box(path: Path, lx: float, ly: float, lz: float, size: float) -> Path:
    """An unstructured second-order tetrahedral gmsh mesh of a box (mm), physical groups
    ROOT (x = 0), END (x = lx) and SOLID."""
    try:
        import gmsh
    except (ImportError, OSError) as exc:  # the wheel needs libGLU, libXcursor, libXft...
        pytest.skip(f"gmsh cannot be loaded: {exc}")
    gmsh.initialize(["test", "-nopopup"], readConfigFiles=False)
    try:
        gmsh.option.setNumber("General.Terminal", 0)
        gmsh.model.add("box")
        vol = gmsh.model.occ.addBox(0, 0, 0, lx, ly, lz)
        gmsh.model.occ.synchronize()
        faces = {"ROOT": [], "END": []}
        for _, tag in gmsh.model.getEntities(2):
            x0, _, _, x1, _, _ = gmsh.model.getBoundingBox(2, tag)
            if x1 < 1e-6:
                faces["ROOT"].append(tag)
            elif x0 > lx - 1e-6:
                faces["END"].append(tag)
        for name, tags in faces.items():
            gmsh.model.addPhysicalGroup(2, tags, name=name)
        gmsh.model.addPhysicalGroup(3, [vol], name="SOLID")
        gmsh.option.setNumber("Mesh.MeshSizeMin", size)
        gmsh.option.setNumber("Mesh.MeshSizeMax", size)
        gmsh.option.setNumber("Mesh.ElementOrder", 2)
        gmsh.option.setNumber("Mesh.HighOrderOptimize", 0)
        gmsh.model.mesh.generate(3)
        gmsh.write(str(path))
    finally:
        gmsh.finalize()
    return path


# --------------------------------------------------------------------------- reference


def test_quadrature_rules_are_exact_to_their_degree() -> None:
    for degree in range(0, 6):
        xi, w = tet10.quadrature(degree)
        assert np.all(w > 0) and w.sum() == pytest.approx(1 / 6, rel=1e-14)
        for a in range(degree + 1):
            for b in range(degree + 1 - a):
                for c in range(degree + 1 - a - b):
                    exact = math.factorial(a) * math.factorial(b) * math.factorial(c)
                    exact /= math.factorial(a + b + c + 3)
                    num = (w * xi[:, 0] ** a * xi[:, 1] ** b * xi[:, 2] ** c).sum()
                    assert num == pytest.approx(exact, rel=1e-13), (degree, a, b, c)
    with pytest.raises(ValueError):
        tet10.quadrature(6)


def test_shape_functions_kronecker_partition_and_derivatives() -> None:
    n, _ = tet10.shape_functions(tet10.REFERENCE_NODES)
    assert np.allclose(n, np.eye(10), atol=1e-15)
    xi, _ = tet10.quadrature(5)
    n, dn = tet10.shape_functions(xi)
    assert np.allclose(n.sum(axis=1), 1.0, atol=1e-14)
    assert np.allclose(dn.sum(axis=2), 0.0, atol=1e-13)
    # quadratic completeness: sum_a N_a x_a = x for a linear map of the reference nodes
    assert np.allclose(n @ tet10.REFERENCE_NODES, xi, atol=1e-14)
    h = 1e-6
    for d in range(3):
        step = np.zeros(3)
        step[d] = h
        fd = (tet10.shape_functions(xi + step)[0] - tet10.shape_functions(xi - step)[0]) / (2 * h)
        assert np.allclose(dn[:, d, :], fd, atol=1e-8)


def test_midside_nodes_follow_the_vtk_edge_order() -> None:
    ref = tet10.REFERENCE_NODES
    for k, (a, b) in enumerate(tet10.EDGES):
        assert np.allclose(ref[4 + k], 0.5 * (ref[a] + ref[b]))
    assert tet10.EDGES.tolist() == [[0, 1], [1, 2], [0, 2], [0, 3], [1, 3], [2, 3]]


# --------------------------------------------------------------------------- patch tests


def _patch(mesh: Mesh) -> tuple[float, float]:
    """Relative errors of the interior displacements and forces under a linear field."""
    K, _ = assemble(mesh, "tet10", [STEEL])
    A = np.array([[1.0, 0.4, -0.3], [0.2, -0.7, 0.5], [0.6, 0.1, 0.9]]) * 1e-3
    u_exact = (mesh.points @ A.T + np.array([1e-4, -2e-4, 3e-4])).ravel()
    boundary = surface_nodes(mesh)
    interior = np.setdiff1d(np.arange(mesh.n_nodes), boundary)
    assert interior.size > 0
    b, i = fixed_dofs(boundary), fixed_dofs(interior)
    Kc = K.tocsr()
    u_i = np.linalg.solve(Kc[i][:, i].toarray(), -Kc[i][:, b] @ u_exact[b])
    f = K @ u_exact
    return (
        float(np.max(np.abs(u_i - u_exact[i])) / np.max(np.abs(u_exact))),
        float(np.max(np.abs(f[i])) / np.max(np.abs(f[b]))),
    )


@pytest.mark.parametrize("amplitude", [0.0, 0.12])
def test_patch_test_constant_strain(amplitude: float) -> None:
    mesh = kuhn_tet10_box(2.0, 1.5, 1.0, (3, 3, 2))
    if amplitude:
        mesh = distorted(mesh, amplitude, seed=5)
    du, f = _patch(mesh)
    assert du < 1e-10 and f < 1e-9


def test_patch_test_on_an_unstructured_gmsh_mesh(tmp_path: Path) -> None:
    mesh = read_mesh(gmsh_box(tmp_path / "box.msh", 3.0, 2.0, 1.5, 0.6), "tet10")
    assert mesh.n_cells > 100
    du, f = _patch(mesh)
    assert du < 1e-9 and f < 1e-9


# --------------------------------------------------------------------------- free element


def test_free_free_symmetry_rigid_modes_and_mass() -> None:
    mesh = distorted(kuhn_tet10_box(3.0, 1.0, 1.0, (3, 1, 1)), 0.1, seed=3)
    K, M = assemble(mesh, "tet10", [STEEL])
    Kd, Md = K.toarray(), M.toarray()
    assert np.allclose(Kd, Kd.T, rtol=0, atol=1e-12 * np.abs(Kd).max())
    assert np.allclose(Md, Md.T, rtol=0, atol=1e-15 * np.abs(Md).max())
    assert np.linalg.eigvalsh(Md)[0] > 0.0
    k_eig = np.linalg.eigvalsh(Kd)
    assert np.all(np.abs(k_eig[:6]) < 1e-9 * k_eig[-1])  # six zero-energy modes ...
    assert k_eig[6] > 1e-6 * k_eig[-1]  # ... and no more
    volume = cell_volumes(mesh).sum()
    assert volume == pytest.approx(3.0, rel=1e-12)
    for d in range(3):
        r = rigid_translation(K.shape[0], d)
        assert r @ M @ r == pytest.approx(STEEL.density * volume, rel=1e-12)
        assert np.max(np.abs(K @ r)) < 1e-9 * np.abs(Kd).max()


def test_lumped_mass_is_positive_and_keeps_the_total() -> None:
    mesh = kuhn_tet10_box(1.0, 1.0, 1.0, (2, 2, 2))
    _, M = assemble(mesh, "tet10", [STEEL], lumped=True)
    d = M.diagonal()
    assert np.all(d > 0) and M.nnz == d.size
    assert d.sum() == pytest.approx(3 * STEEL.density, rel=1e-12)


def test_inverted_cell_is_a_mesh_error_and_quality_sees_it() -> None:
    mesh = kuhn_tet10_box(1.0, 1.0, 1.0, (1, 1, 1))
    assert min_jacobian_ratio(mesh).min() == pytest.approx(1.0)
    cells = mesh.cells.copy()
    cells[0] = cells[0][[0, 2, 1, 3, 6, 5, 4, 7, 9, 8]]  # mirror: swap corners 1 and 2
    bad = Mesh(points=mesh.points, cells=cells, cell_type="tetra10")
    assert min_jacobian_ratio(bad)[0] < 0
    with pytest.raises(MeshError, match="non-positive Jacobian"):
        assemble(bad, "tet10", [STEEL])


# --------------------------------------------------------------------------- cantilever


def _clamped_bar(tmp_path: Path, size_mm: float) -> tuple[np.ndarray, np.ndarray, int]:
    """100 x 5 x 5 mm steel bar (nu = 0), root clamped: first frequencies, EB, DOFs."""
    lx, w, h = 100.0, 5.0, 5.0
    mesh = read_mesh(gmsh_box(tmp_path / "bar.msh", lx, w, h, size_mm), "tet10", scale=1e-3)
    K, M = assemble(mesh, "tet10", [STEEL_NU0])
    red = build_reduction(mesh.points, fixed_dofs(mesh.node_sets["ROOT"]))
    modes = solve_modal(red.reduce(K), red.reduce(M), 2)
    EI = STEEL_NU0.youngs_modulus * (w * h**3 / 12) * 1e-12
    mu = STEEL_NU0.density * w * h * 1e-6
    return modes.frequencies_hz, cantilever_frequencies_hz(lx * 1e-3, EI, mu, 1), red.n_reduced


def test_clamped_bar_first_frequency_within_one_percent_of_euler_bernoulli(
    tmp_path: Path,
) -> None:
    """Two tetrahedra across a 5 mm square section, L/h = 20 (5400 DOFs): the two first
    modes (equal bending about y and z) within 1 % of Euler–Bernoulli. Measured: -0.16 %,
    which is the 3D limit (shear and rotary inertia, left out of beam theory), not
    discretisation error: see the slow test."""
    f, f_eb, _ = _clamped_bar(tmp_path, 2.5)
    assert f / f_eb[0] == pytest.approx(np.ones(2), abs=0.01)
    assert f / f_eb[0] == pytest.approx(np.ones(2), abs=0.0025)


@pytest.mark.slow
def test_clamped_bar_converges_from_above(tmp_path: Path) -> None:
    """f1 / f_EB - 1 at sizes 5, 2.5, 1.25 mm: -0.148 %, -0.161 %, -0.164 % (0.8 mm:
    -0.1639 %): monotone from above (a conforming displacement element) to the 3D value."""
    errors = [(_clamped_bar(tmp_path, s)[0][0] / _clamped_bar_eb()) - 1 for s in (5.0, 2.5, 1.25)]
    assert errors[0] > errors[1] > errors[2]
    assert errors[2] == pytest.approx(-0.00164, abs=0.0001)


def _clamped_bar_eb() -> float:
    EI = STEEL_NU0.youngs_modulus * (5.0 * 5.0**3 / 12) * 1e-12
    mu = STEEL_NU0.density * 25.0 * 1e-6
    return float(cantilever_frequencies_hz(0.1, EI, mu, 1)[0])
