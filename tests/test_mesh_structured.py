"""Structured hexahedral meshes: counts, orientation, volume, conformity, named sets."""

from __future__ import annotations

import itertools
import math

import meshio
import numpy as np
import pytest

from fem.elements import hex8, hex20
from fem.elements.hex20 import EDGES as HEX20_EDGES
from fem.errors import MeshError
from fem.mesh.grid import box_mesh, edges, grid_mesh
from fem.mesh.sensor_mesh import sensor_mesh
from fem.mesh.testing import distort, hex8_to_hex20
from fem.mesh.topology import boundary_nodes
from fem.mesh.types import CELL_NODES, Mesh

MM = 1e-3
# the paper's L-35: 35 x 20 x 0.5 mm strip, 5 x 20 x 10 mm base, 1 mm elements
L35 = dict(length=35 * MM, width=20 * MM, thickness=0.5 * MM, base=(5 * MM, 20 * MM, 10 * MM))

# --------------------------------------------------------------------------- helpers
# reference coordinates of the VTK hexahedron corners and hex20 edge midpoints
XI8 = hex8.REFERENCE_NODES
XI20 = hex20.REFERENCE_NODES


def shape8(xi: np.ndarray) -> np.ndarray:
    """Trilinear shape functions at points xi (q, 3) -> (q, 8)."""
    return np.prod(1.0 + xi[:, None, :] * XI8[None, :, :], axis=2) / 8.0


def shape20(xi: np.ndarray) -> np.ndarray:
    """20-node serendipity shape functions at points xi (q, 3) -> (q, 20)."""
    t = xi[:, None, :] * XI20[None, :, :]  # (q, 20, 3)
    n = np.empty(t.shape[:2])
    corner = np.prod(1.0 + t[:, :8], axis=2) * (t[:, :8].sum(axis=2) - 2.0) / 8.0
    n[:, :8] = corner
    for a in range(8, 20):
        zero = np.flatnonzero(XI20[a] == 0.0)[0]
        others = [d for d in range(3) if d != zero]
        n[:, a] = (1.0 - xi[:, zero] ** 2) * np.prod(1.0 + t[:, a, others], axis=1) / 4.0
    return n


def dshape(shape, xi: np.ndarray, h: float = 1e-3) -> np.ndarray:
    """Derivatives (q, 3, n) by central differences: exact here, as every shape
    function is at most quadratic in each reference coordinate."""
    out = []
    for d in range(3):
        e = np.zeros(3)
        e[d] = h
        out.append((shape(xi + e) - shape(xi - e)) / (2.0 * h))
    return np.stack(out, axis=1)


def gauss(n: int) -> tuple[np.ndarray, np.ndarray]:
    g, w = np.polynomial.legendre.leggauss(n)
    pts = np.array(list(itertools.product(g, g, g)))
    wts = np.array([np.prod(c) for c in itertools.product(w, w, w)])
    return pts, wts


def jacobians(mesh: Mesh, xi: np.ndarray) -> np.ndarray:
    """det J (n_cells, q) of the element geometry at reference points xi."""
    shape = shape8 if mesh.cell_type == "hexahedron" else shape20
    dn = dshape(shape, xi)  # (q, 3, n)
    x = mesh.points[mesh.cells]  # (c, n, 3)
    jac = np.einsum("qdn,cne->cqde", dn, x)
    return np.linalg.det(jac)


def corner_jacobians(mesh: Mesh) -> np.ndarray:
    """det J of the trilinear map of the corners, at the 8 corners: (n_cells, 8)."""
    corners = Mesh(mesh.points, mesh.cells[:, :8], "hexahedron")
    return jacobians(corners, XI8)


def cell_volumes(mesh: Mesh) -> np.ndarray:
    """Cell volumes by 2x2x2 Gauss of the trilinear det J (exact for trilinear cells)."""
    pts, wts = gauss(2)
    corners = Mesh(mesh.points, mesh.cells[:, :8], "hexahedron")
    return jacobians(corners, pts) @ wts


def boundary_area(mesh: Mesh) -> float:
    """Total area of the faces used by exactly one cell (planar quads only)."""
    faces = np.array(
        [[0, 3, 2, 1], [4, 5, 6, 7], [0, 1, 5, 4], [2, 3, 7, 6], [0, 4, 7, 3], [1, 2, 6, 5]]
    )
    f = mesh.cells[:, :8][:, faces].reshape(-1, 4)
    _, inv, cnt = np.unique(np.sort(f, axis=1), axis=0, return_inverse=True, return_counts=True)
    assert set(np.unique(cnt)) <= {1, 2}, "a face is shared by more than two cells"
    outer = f[cnt[inv.ravel()] == 1]
    p = mesh.points
    d1 = p[outer[:, 2]] - p[outer[:, 0]]
    d2 = p[outer[:, 3]] - p[outer[:, 1]]
    return float(0.5 * np.linalg.norm(np.cross(d1, d2), axis=1).sum())


def box_area(a: float, b: float, c: float) -> float:
    return 2.0 * (a * b + b * c + a * c)


def hex20_count(nx: int, ny: int, nz: int) -> int:
    corners = (nx + 1) * (ny + 1) * (nz + 1)
    mids = nx * (ny + 1) * (nz + 1) + (nx + 1) * ny * (nz + 1) + (nx + 1) * (ny + 1) * nz
    return corners + mids


def quad8_count(n1: int, n2: int) -> int:
    """Nodes of an n1 x n2 face of hex20 cells: corners plus edge midpoints."""
    return (n1 + 1) * (n2 + 1) + n1 * (n2 + 1) + (n1 + 1) * n2


def assert_valid(mesh: Mesh) -> None:
    """Shape, index range, unique points, no unused nodes, positive Jacobians."""
    assert mesh.cells.dtype == np.int64
    assert mesh.points.dtype == np.float64
    assert mesh.cells.shape[1] == CELL_NODES[mesh.cell_type]
    assert mesh.cells.min() == 0 and mesh.cells.max() == mesh.n_nodes - 1
    assert np.unique(mesh.cells).size == mesh.n_nodes  # every node used
    assert np.all([np.unique(c).size == c.size for c in mesh.cells[:5]])
    scale = np.ptp(mesh.points, axis=0).max()
    rounded = np.round(mesh.points / (1e-7 * scale)).astype(np.int64)
    assert np.unique(rounded, axis=0).shape[0] == mesh.n_nodes  # no duplicate points
    assert np.all(corner_jacobians(mesh) > 0.0)
    if mesh.cell_type == "hexahedron20":
        pts, _ = gauss(3)
        assert np.all(jacobians(mesh, np.vstack([pts, XI20])) > 0.0)
    for name, s in mesh.node_sets.items():
        assert s.dtype == np.int64, name
        assert np.all(np.diff(s) > 0), name  # sorted unique
    for name, s in mesh.cell_sets.items():
        assert s.dtype == np.int64, name
        assert np.all(np.diff(s) > 0), name


# --------------------------------------------------------------------------- edges
def test_edges_uniform_and_breakpoints() -> None:
    np.testing.assert_allclose(edges(0.0, 1.0, 0.25), [0, 0.25, 0.5, 0.75, 1.0], atol=1e-15)
    np.testing.assert_allclose(edges(0.0, 1.0, 0.3), np.linspace(0, 1, 5), atol=1e-15)
    v = edges(-5.0, 35.0, 1.0, fixed=(0.0,))
    assert v.size == 41 and np.any(v == 0.0)
    np.testing.assert_allclose(np.diff(v), 1.0, rtol=1e-12)
    # breakpoints become vertices, each sub-interval divided uniformly
    v = edges(0.0, 1.0, 0.4, fixed=(0.7, 0.1, 0.1, 0.0, 1.0))
    np.testing.assert_allclose(v, [0.0, 0.1, 0.4, 0.7, 1.0], atol=1e-15)
    # a length that is an exact multiple of the target must not gain an element
    v = edges(0.5e-3, 10e-3, 0.95e-3)
    assert v.size == 11


@pytest.mark.parametrize("target", [0.07, 0.1, 0.13, 1.0 / 3.0, 2.0])
def test_edges_never_longer_than_target(target: float) -> None:
    v = edges(-0.3, 1.1, target, fixed=(0.0, 0.25))
    assert v[0] == -0.3 and v[-1] == 1.1
    assert np.all(np.diff(v) > 0)
    assert np.diff(v).max() <= 1.0001 * target
    assert np.isin([0.0, 0.25], v).all()


def test_edges_rejects_bad_input() -> None:
    with pytest.raises(MeshError):
        edges(1.0, 0.0, 0.1)
    with pytest.raises(MeshError):
        edges(0.0, 1.0, 0.0)
    with pytest.raises(MeshError):
        edges(0.0, 1.0, 0.1, fixed=(1.5,))


def test_division_count_stays_a_float_for_absurd_ratios() -> None:
    """1e21 elements: counted in floating point, refused before any array is made."""
    from fem.mesh.grid import division_count

    assert division_count(0.0, 1.0, 0.25) == 4.0
    assert division_count(0.0, 1.0, 0.25, (0.1,)) == 5.0
    assert division_count(0.0, 1e18, 1e-3) == pytest.approx(1e21)
    with pytest.raises(MeshError, match="would make 1e\\+21 of them"):
        edges(0.0, 1e18, 1e-3)


def test_boundary_nodes_are_every_node_of_a_single_cell_and_none_inside() -> None:
    one = box_mesh(1.0, 1.0, 1.0, 1, 1, 1, "hex20")
    assert boundary_nodes(one).size == one.n_nodes
    grid = box_mesh(1.0, 1.0, 1.0, 3, 3, 3, "hex8")
    inner = np.flatnonzero(np.all((grid.points > 0.1) & (grid.points < 0.9), axis=1))
    assert inner.size == 8 and not np.isin(inner, boundary_nodes(grid)).any()
    assert boundary_nodes(grid).size == grid.n_nodes - 8


# --------------------------------------------------------------------------- grids and boxes
@pytest.mark.parametrize("element", ["hex8", "hex20"])
def test_box_counts_sets_and_volume(element: str) -> None:
    m = box_mesh(2.0, 3.0, 4.0, 2, 3, 4, element, origin=(1.0, -1.0, 0.5))
    assert_valid(m)
    assert m.n_cells == 24
    if element == "hex8":
        assert m.cell_type == "hexahedron" and m.n_nodes == 60
        face = {"x": 4 * 5, "y": 3 * 5, "z": 3 * 4}
    else:
        assert m.cell_type == "hexahedron20" and m.n_nodes == hex20_count(2, 3, 4) == 193
        face = {"x": quad8_count(3, 4), "y": quad8_count(2, 4), "z": quad8_count(2, 3)}
    lo = np.array([1.0, -1.0, 0.5])
    hi = lo + [2.0, 3.0, 4.0]
    for d, axis in enumerate("xyz"):
        for end, value in (("min", lo[d]), ("max", hi[d])):
            s = m.node_sets[f"{axis}{end}"]
            assert s.size == face[axis]
            np.testing.assert_allclose(m.points[s, d], value)
            on_plane = np.flatnonzero(np.isclose(m.points[:, d], value))
            np.testing.assert_array_equal(s, on_plane)
    np.testing.assert_allclose(cell_volumes(m), 1.0, rtol=1e-12)
    assert boundary_area(m) == pytest.approx(box_area(2.0, 3.0, 4.0), rel=1e-12)
    np.testing.assert_array_equal(m.cell_sets["all"], np.arange(24))
    b = boundary_nodes(m)
    interior = (m.points > lo + 1e-9).all(axis=1) & (m.points < hi - 1e-9).all(axis=1)
    np.testing.assert_array_equal(b, np.flatnonzero(~interior))


def test_single_cell_vtk_order() -> None:
    """One unit cube: node positions are exactly the VTK reference ordering."""
    for element, xi in (("hex8", XI8), ("hex20", XI20)):
        m = box_mesh(2.0, 2.0, 2.0, 1, 1, 1, element, origin=(-1.0, -1.0, -1.0))
        np.testing.assert_array_equal(m.points[m.cells[0]], xi)


def test_hex20_midside_nodes_at_edge_midpoints() -> None:
    x = np.array([0.0, 0.1, 0.35, 1.0])
    y = np.array([-1.0, 0.0, 0.2])
    z = np.array([0.0, 0.01, 0.05, 0.3])
    m = grid_mesh(x, y, z, "hex20")
    p = m.points[m.cells]  # (c, 20, 3)
    expected = 0.5 * (p[:, HEX20_EDGES[:, 0]] + p[:, HEX20_EDGES[:, 1]])
    np.testing.assert_allclose(p[:, 8:], expected, atol=1e-15)
    assert_valid(m)


def test_grid_keep_mask_drops_and_compacts_nodes() -> None:
    x = y = np.array([0.0, 1.0, 2.0])
    z = np.array([0.0, 1.0])
    keep = np.ones((2, 2, 1), dtype=bool)
    keep[1, 1, 0] = False  # an L-shaped plate of three cells
    m8 = grid_mesh(x, y, z, "hex8", keep)
    assert (m8.n_cells, m8.n_nodes) == (3, 18 - 2)
    assert not np.any(np.all(m8.points[:, :2] == [2.0, 2.0], axis=1))
    # deterministic numbering: lattice C order (x slowest, z fastest)
    order = np.lexsort((m8.points[:, 2], m8.points[:, 1], m8.points[:, 0]))
    np.testing.assert_array_equal(order, np.arange(m8.n_nodes))
    assert_valid(m8)
    m20 = grid_mesh(x, y, z, "hex20", keep)
    # the full 2x2x1 grid minus the removed cell's own 2 corners and 5 edge midpoints
    # (4 on its outer x-y edges at z = 0 and 1, 1 on its vertical edge at x = y = 2)
    assert m20.n_nodes == hex20_count(2, 2, 1) - 7
    assert_valid(m20)
    np.testing.assert_allclose(cell_volumes(m20).sum(), 3.0, rtol=1e-12)


def test_grid_rejects_bad_input() -> None:
    x = np.array([0.0, 1.0])
    with pytest.raises(MeshError):
        grid_mesh(x, x, x, "tet4")
    with pytest.raises(MeshError):
        grid_mesh(np.array([0.0, 1.0, 1.0]), x, x, "hex8")
    with pytest.raises(MeshError):
        grid_mesh(x, x, x, "hex8", keep=np.ones((2, 1, 1), dtype=bool))
    with pytest.raises(MeshError):
        grid_mesh(x, x, x, "hex8", keep=np.zeros((1, 1, 1), dtype=bool))


# --------------------------------------------------------------------------- sensor mesh
# (element, layers) -> (nodes, cells, strip cells, base cells) of the L-35 at 1 mm
L35_COUNTS = {
    ("hex8", 1): (2982, 1800, 700, 1100),
    ("hex8", 2): (3843, 2600, 1400, 1200),
    ("hex20", 1): (10673, 1800, 700, 1100),
    ("hex20", 2): (14055, 2600, 1400, 1200),
}


def l35_expected_counts(element: str, layers: int) -> tuple[int, int, int, int]:
    """The same numbers from the grid rule: x 5 + 35, y 20, base z 10 + layers below/in."""
    nxb, nxs, ny, nzb = 5, 35, 20, math.ceil(9.5 / 1.0)
    strip = nxs * ny * layers
    base = nxb * ny * (nzb + layers)
    if element == "hex8":
        nodes = (nxb + 1) * (ny + 1) * (nzb + layers + 1) + nxs * (ny + 1) * (layers + 1)
    else:
        # base block (interface face included) plus the strip minus its root face
        nodes = hex20_count(nxb, ny, nzb + layers) + hex20_count(nxs, ny, layers)
        nodes -= quad8_count(ny, layers)
    return nodes, strip + base, strip, base


@pytest.mark.parametrize(("element", "layers"), sorted(L35_COUNTS))
def test_l35_counts_volume_and_conformity(element: str, layers: int) -> None:
    m = sensor_mesh(**L35, element=element, size=1 * MM, thickness_layers=layers)
    assert_valid(m)
    nodes, cells, strip, base = L35_COUNTS[element, layers]
    assert (m.n_nodes, m.n_cells) == (nodes, cells)
    assert (m.cell_sets["strip"].size, m.cell_sets["base"].size) == (strip, base)
    assert (nodes, cells, strip, base) == l35_expected_counts(element, layers)
    np.testing.assert_array_equal(
        np.sort(np.concatenate([m.cell_sets["strip"], m.cell_sets["base"]])),
        np.arange(m.n_cells),
    )

    L, W, t = 35 * MM, 20 * MM, 0.5 * MM
    Lb, Wb, H = L35["base"]
    vol = cell_volumes(m)
    assert vol.sum() == pytest.approx(L * W * t + Lb * Wb * H, rel=1e-12)
    assert vol[m.cell_sets["strip"]].sum() == pytest.approx(L * W * t, rel=1e-12)
    assert vol[m.cell_sets["base"]].sum() == pytest.approx(Lb * Wb * H, rel=1e-12)
    # conforming: the only surface is the outer one (no internal cracks at x = 0)
    area = box_area(L, W, t) + box_area(Lb, Wb, H) - 2.0 * W * t
    assert boundary_area(m) == pytest.approx(area, rel=1e-12)
    # every strip root node is a node of a base cell
    base_nodes = np.unique(m.cells[m.cell_sets["base"]])
    assert np.isin(m.node_sets["root"], base_nodes).all()
    # element lengths: 1 mm in x and y, 0.95 mm in the base below the strip, t/layers
    h = np.ptp(m.points[m.cells[:, :8]], axis=1)  # (c, 3) cell extents
    np.testing.assert_allclose(h[:, :2], 1 * MM, rtol=1e-9)
    hz_strip = h[m.cell_sets["strip"], 2]
    np.testing.assert_allclose(hz_strip, t / layers, rtol=1e-9)


@pytest.mark.parametrize("element", ["hex8", "hex20"])
def test_l35_named_sets(element: str) -> None:
    m = sensor_mesh(**L35, element=element, size=1 * MM, thickness_layers=2)
    p = m.points
    L, W, t = 35 * MM, 20 * MM, 0.5 * MM
    H = L35["base"][2]
    tol = 1e-9 * L

    def plane(d: int, value: float) -> np.ndarray:
        return np.abs(p[:, d] - value) <= tol

    in_strip_region = (p[:, 0] >= -tol) & (np.abs(p[:, 1]) <= W / 2 + tol)
    in_strip_region &= p[:, 2] >= -t / 2 - tol
    q = element == "hex20"
    nx_tip, ny = 35, 20

    expected = {
        "fixed": plane(2, t / 2 - H),
        "strip_top": plane(2, t / 2) & in_strip_region,
        "strip_bottom": plane(2, -t / 2) & in_strip_region,
        "strip_all": in_strip_region,
        "tip": plane(0, L),
        "tip_edge": plane(0, L) & plane(2, t / 2),
        "tip_centre": plane(0, L) & plane(1, 0.0) & plane(2, t / 2),
        "root": plane(0, 0.0) & in_strip_region,
    }
    for name, mask in expected.items():
        np.testing.assert_array_equal(m.node_sets[name], np.flatnonzero(mask), err_msg=name)

    sizes = {k: v.size for k, v in m.node_sets.items()}
    if q:
        assert sizes["fixed"] == quad8_count(5, ny)
        assert sizes["strip_top"] == quad8_count(nx_tip, ny)
        assert sizes["tip"] == sizes["root"] == quad8_count(ny, 2)
        assert sizes["tip_edge"] == 2 * ny + 1
    else:
        assert sizes["fixed"] == 6 * 21
        assert sizes["strip_top"] == sizes["strip_bottom"] == 36 * 21
        assert sizes["tip"] == sizes["root"] == 21 * 3
        assert sizes["tip_edge"] == 21
    assert sizes["tip_centre"] == 1
    np.testing.assert_allclose(p[m.node_sets["tip_centre"][0]], [L, 0.0, t / 2], atol=tol)
    # strip nodes are exactly the nodes of strip cells
    np.testing.assert_array_equal(
        m.node_sets["strip_all"], np.unique(m.cells[m.cell_sets["strip"]])
    )


@pytest.mark.parametrize("element", ["hex8", "hex20"])
def test_sensor_wide_base_and_options(element: str) -> None:
    """A base wider than the strip, odd sizes, separate base size: still conforming."""
    L, W, t = 30 * MM, 7 * MM, 0.8 * MM
    Lb, Wb, H = 4 * MM, 12 * MM, 6 * MM
    m = sensor_mesh(
        L,
        W,
        t,
        (Lb, Wb, H),
        element,
        size=1.3 * MM,
        thickness_layers=3,
        size_x=2.1 * MM,
        size_y=0.9 * MM,
        base_size=2.5 * MM,
    )
    assert_valid(m)
    vol = cell_volumes(m)
    assert vol.sum() == pytest.approx(L * W * t + Lb * Wb * H, rel=1e-12)
    area = box_area(L, W, t) + box_area(Lb, Wb, H) - 2.0 * W * t
    assert boundary_area(m) == pytest.approx(area, rel=1e-12)
    h = np.ptp(m.points[m.cells[:, :8]], axis=1)
    assert h[:, 0].max() <= 2.1 * MM * 1.0001
    assert h[:, 1].max() <= 0.9 * MM * 1.0001
    assert h[:, 2].max() <= 2.5 * MM * 1.0001
    np.testing.assert_allclose(h[m.cell_sets["strip"], 2], t / 3, rtol=1e-9)
    assert m.node_sets["tip_centre"].size == 1
    # the strip stays within |y| <= W/2 while the base reaches Wb/2
    ps = m.points[m.node_sets["strip_all"]]
    assert np.abs(ps[:, 1]).max() == pytest.approx(W / 2)
    assert np.abs(m.points[:, 1]).max() == pytest.approx(Wb / 2)
    # the base top is flush with the strip top, its bottom is fixed
    assert m.points[:, 2].max() == pytest.approx(t / 2)
    np.testing.assert_allclose(m.points[m.node_sets["fixed"], 2], t / 2 - H, atol=1e-15)


def test_sensor_base_as_thick_as_strip() -> None:
    m = sensor_mesh(10 * MM, 4 * MM, 1 * MM, (2 * MM, 4 * MM, 1 * MM), "hex8", 1 * MM)
    assert_valid(m)
    assert (m.cell_sets["strip"].size, m.cell_sets["base"].size) == (40, 8)
    np.testing.assert_allclose(m.points[m.node_sets["fixed"], 2], -0.5 * MM)


@pytest.mark.parametrize("element", ["hex8", "hex20"])
def test_sensor_without_base(element: str) -> None:
    L, W, t = 35 * MM, 20 * MM, 0.5 * MM
    m = sensor_mesh(L, W, t, None, element, 1 * MM, thickness_layers=2)
    assert_valid(m)
    assert m.n_cells == 35 * 20 * 2
    assert m.cell_sets["base"].size == 0
    np.testing.assert_array_equal(m.cell_sets["strip"], np.arange(m.n_cells))
    np.testing.assert_array_equal(m.node_sets["fixed"], m.node_sets["root"])
    np.testing.assert_allclose(m.points[m.node_sets["fixed"], 0], 0.0)
    np.testing.assert_array_equal(m.node_sets["strip_all"], np.arange(m.n_nodes))
    assert cell_volumes(m).sum() == pytest.approx(L * W * t, rel=1e-12)
    expected = 36 * 21 * 3 if element == "hex8" else hex20_count(35, 20, 2)
    assert m.n_nodes == expected


def test_sensor_odd_width_division_still_has_centre_node() -> None:
    m = sensor_mesh(10 * MM, 3 * MM, 0.5 * MM, None, "hex8", 1 * MM)
    assert m.node_sets["tip_centre"].size == 1
    assert np.isclose(m.points[:, 1], 0.0).any()


def test_sensor_rejects_bad_geometry() -> None:
    with pytest.raises(MeshError, match="width"):
        sensor_mesh(35 * MM, 20 * MM, 0.5 * MM, (5 * MM, 10 * MM, 10 * MM), "hex8", 1 * MM)
    with pytest.raises(MeshError, match="height"):
        sensor_mesh(35 * MM, 20 * MM, 0.5 * MM, (5 * MM, 20 * MM, 0.2 * MM), "hex8", 1 * MM)
    with pytest.raises(MeshError, match="thickness_layers"):
        sensor_mesh(35 * MM, 20 * MM, 0.5 * MM, None, "hex8", 1 * MM, thickness_layers=0)
    with pytest.raises(MeshError, match="thickness"):
        sensor_mesh(35 * MM, 20 * MM, -0.5 * MM, None, "hex8", 1 * MM)


# --------------------------------------------------------------------------- distortion
@pytest.mark.parametrize("element", ["hex8", "hex20"])
def test_distort_box(element: str) -> None:
    m = box_mesh(1.0, 2.0, 3.0, 4, 4, 4, element)
    d = distort(m, 0.25, seed=7)
    assert_valid(d)
    b = boundary_nodes(m)
    np.testing.assert_array_equal(d.points[b], m.points[b])
    corners = np.unique(m.cells[:, :8])
    interior = np.setdiff1d(corners, b)
    assert interior.size == 27
    move = np.linalg.norm(d.points - m.points, axis=1)
    assert np.all(move[interior] > 0.0)
    assert move.max() <= 0.25 * 0.25 + 1e-15  # shortest edge is 1/4
    # boundary fixed and planar: total volume unchanged, cells genuinely distorted
    vol = cell_volumes(d)
    assert vol.sum() == pytest.approx(6.0, rel=1e-12)
    assert np.ptp(vol) > 1e-3
    # deterministic in the seed
    np.testing.assert_array_equal(distort(m, 0.25, seed=7).points, d.points)
    assert not np.array_equal(distort(m, 0.25, seed=8).points, d.points)
    if element == "hex20":
        p = d.points[d.cells]
        mid = 0.5 * (p[:, HEX20_EDGES[:, 0]] + p[:, HEX20_EDGES[:, 1]])
        np.testing.assert_allclose(p[:, 8:], mid, atol=1e-15)
    assert d.node_sets.keys() == m.node_sets.keys()


def test_distort_sensor_and_limits() -> None:
    m = sensor_mesh(**L35, element="hex20", size=2 * MM, thickness_layers=2)
    d = distort(m, 0.2, seed=1)
    assert_valid(d)
    assert cell_volumes(d).sum() == pytest.approx(cell_volumes(m).sum(), rel=1e-12)
    np.testing.assert_array_equal(d.points[m.node_sets["fixed"]], m.points[m.node_sets["fixed"]])
    np.testing.assert_array_equal(distort(m, 0.0, seed=1).points, m.points)
    with pytest.raises(MeshError):
        distort(m, 0.6, seed=1)


# --------------------------------------------------------------------------- hex8 -> hex20
def test_hex8_to_hex20_matches_direct_hex20() -> None:
    kw = dict(L35, size=2.5 * MM, thickness_layers=2)
    m8 = sensor_mesh(**kw, element="hex8")
    m20 = sensor_mesh(**kw, element="hex20")
    c = hex8_to_hex20(m8)
    assert c.cell_type == "hexahedron20"
    assert (c.n_nodes, c.n_cells) == (m20.n_nodes, m20.n_cells)
    assert_valid(c)
    # map converted node numbers to direct ones by coordinates
    key = np.round(m20.points / 1e-9).astype(np.int64)
    ckey = np.round(c.points / 1e-9).astype(np.int64)
    both = np.vstack([key, ckey])
    _, inv = np.unique(both, axis=0, return_inverse=True)
    inv = inv.ravel()
    to_direct = np.empty(inv.max() + 1, dtype=np.int64)
    to_direct[inv[: m20.n_nodes]] = np.arange(m20.n_nodes)
    mapping = to_direct[inv[m20.n_nodes :]]
    np.testing.assert_array_equal(mapping[c.cells], m20.cells)
    for name in m20.node_sets:
        np.testing.assert_array_equal(
            np.sort(mapping[c.node_sets[name]]), m20.node_sets[name], err_msg=name
        )


# --------------------------------------------------------------------------- meshio
@pytest.mark.parametrize("element", ["hex8", "hex20"])
def test_meshio_round_trip(element: str, tmp_path) -> None:
    m = sensor_mesh(**L35, element=element, size=2 * MM)
    path = tmp_path / f"sensor_{element}.vtu"
    meshio.Mesh(m.points, [(m.cell_type, m.cells)]).write(path)
    back = meshio.read(path)
    np.testing.assert_array_equal(back.points, m.points)
    assert len(back.cells) == 1
    assert back.cells[0].type == m.cell_type
    np.testing.assert_array_equal(back.cells[0].data, m.cells)
