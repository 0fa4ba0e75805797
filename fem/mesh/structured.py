"""Structured hexahedral meshes: tensor grids, boxes and the cantilever sensor.

Everything here is plain vectorised numpy: a mesh is built on an index lattice, each
cell addresses its nodes by lattice offsets, and unused lattice nodes are dropped by
one compaction. Loops run only over the 8 or 20 local nodes of a cell or over the
three directions, never over cells or nodes.

Node ordering is VTK/meshio (see :mod:`fem.mesh.types`)::

        7-------6          z
       /|      /|          |  y
      4-------5 |          | /
      | 3-----|-2          |/
      |/      |/           +----x
      0-------1

``hex20`` adds the edge midpoints 8:(0,1) 9:(1,2) 10:(2,3) 11:(3,0) 12:(4,5) 13:(5,6)
14:(6,7) 15:(7,4) 16:(0,4) 17:(1,5) 18:(2,6) 19:(3,7) (serendipity: no face or body
centres).
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np

from fem.elements import hex20
from fem.errors import MeshError
from fem.mesh.types import Mesh

__all__ = [
    "ELEMENT_CELL_TYPES",
    "HEX8_CORNER_OFFSETS",
    "HEX20_EDGES",
    "boundary_nodes",
    "box_mesh",
    "distort",
    "edges",
    "grid_mesh",
    "hex8_to_hex20",
    "sensor_mesh",
]

#: element name -> meshio cell type
ELEMENT_CELL_TYPES: dict[str, str] = {"hex8": "hexahedron", "hex20": "hexahedron20"}

#: lattice offsets (i, j, k) of the 8 corners in VTK order
HEX8_CORNER_OFFSETS = np.array(
    [
        [0, 0, 0],
        [1, 0, 0],
        [1, 1, 0],
        [0, 1, 0],
        [0, 0, 1],
        [1, 0, 1],
        [1, 1, 1],
        [0, 1, 1],
    ],
    dtype=np.int64,
)

#: corner pairs of the 12 edges; row e is the edge of hex20 local node 8 + e
HEX20_EDGES = hex20.EDGES

#: the 6 faces of a hexahedron as corner quadruples (outward normal, right-handed)
_HEX_FACES = np.array(
    [
        [0, 3, 2, 1],  # z-min
        [4, 5, 6, 7],  # z-max
        [0, 1, 5, 4],  # y-min
        [2, 3, 7, 6],  # y-max
        [0, 4, 7, 3],  # x-min
        [1, 2, 6, 5],  # x-max
    ],
    dtype=np.int64,
)


def _element_cell_type(element: str) -> str:
    """Map ``hex8``/``hex20`` (or the meshio names) to the meshio cell type."""
    if element in ELEMENT_CELL_TYPES:
        return ELEMENT_CELL_TYPES[element]
    if element in ELEMENT_CELL_TYPES.values():
        return element
    raise MeshError(f"Unknown element {element!r} for a structured mesh; use 'hex8' or 'hex20'.")


def _lattice_offsets(cell_type: str) -> np.ndarray:
    """Offsets (n_local, 3) of a cell's nodes on the (possibly doubled) lattice."""
    if cell_type == "hexahedron":
        return HEX8_CORNER_OFFSETS.copy()
    corners = 2 * HEX8_CORNER_OFFSETS
    mids = (corners[HEX20_EDGES[:, 0]] + corners[HEX20_EDGES[:, 1]]) // 2
    return np.vstack([corners, mids])


def _check_axis(name: str, v: np.ndarray) -> np.ndarray:
    v = np.asarray(v, dtype=np.float64)
    if v.ndim != 1 or v.size < 2:
        raise MeshError(f"Grid coordinates {name} must be a 1-D array of at least 2 values.")
    if not np.all(np.isfinite(v)) or np.any(np.diff(v) <= 0.0):
        raise MeshError(f"Grid coordinates {name} must be finite and strictly increasing.")
    return v


def _with_midpoints(v: np.ndarray) -> np.ndarray:
    """Interleave vertex coordinates with their midpoints: (n+1,) -> (2n+1,)."""
    out = np.empty(2 * v.size - 1)
    out[0::2] = v
    out[1::2] = 0.5 * (v[:-1] + v[1:])
    return out


def grid_mesh(
    x: np.ndarray,
    y: np.ndarray,
    z: np.ndarray,
    element: str,
    keep: np.ndarray | None = None,
) -> Mesh:
    """Tensor-product grid of hexahedra, optionally with some cells removed.

    Parameters
    ----------
    x, y, z
        Vertex coordinates along each axis, shapes (nx+1,), (ny+1,), (nz+1,), strictly
        increasing.
    element
        ``"hex8"`` (meshio ``hexahedron``) or ``"hex20"`` (meshio ``hexahedron20``,
        corners plus edge midpoints).
    keep
        Optional boolean mask of shape (nx, ny, nz) selecting the cells that exist.

    Returns
    -------
    Mesh
        Cells are numbered in C order of their grid index (i slowest, k fastest); nodes
        in C order of their lattice index, with nodes used by no kept cell dropped. Every
        cell has the VTK orientation (positive Jacobian). No named sets are attached.
    """
    cell_type = _element_cell_type(element)
    x = _check_axis("x", x)
    y = _check_axis("y", y)
    z = _check_axis("z", z)
    ncell = (x.size - 1, y.size - 1, z.size - 1)
    if keep is None:
        keep = np.ones(ncell, dtype=bool)
    keep = np.asarray(keep, dtype=bool)
    if keep.shape != ncell:
        raise MeshError(f"The keep mask has shape {keep.shape}; the grid has {ncell} cells.")
    if not keep.any():
        raise MeshError("The keep mask selects no cells; keep at least one.")

    if cell_type == "hexahedron":
        step, axes = 1, (x, y, z)
    else:
        step, axes = 2, (_with_midpoints(x), _with_midpoints(y), _with_midpoints(z))
    shape = tuple(a.size for a in axes)

    ci, cj, ck = (step * c.astype(np.int64) for c in np.nonzero(keep))
    offsets = _lattice_offsets(cell_type)
    lattice_cells = np.empty((ci.size, offsets.shape[0]), dtype=np.int64)
    for a, (di, dj, dk) in enumerate(offsets):
        lattice_cells[:, a] = np.ravel_multi_index((ci + di, cj + dj, ck + dk), shape)

    used = np.zeros(int(np.prod(shape)), dtype=bool)
    used[lattice_cells.ravel()] = True
    new_index = np.cumsum(used, dtype=np.int64) - 1
    ii, jj, kk = np.unravel_index(np.flatnonzero(used), shape)
    points = np.column_stack([axes[0][ii], axes[1][jj], axes[2][kk]])
    cells = new_index[lattice_cells]
    return Mesh(points=points, cells=cells, cell_type=cell_type)


def _divisions(
    lo: float, hi: float, target_size: float, fixed: Sequence[float] = ()
) -> tuple[np.ndarray, np.ndarray]:
    """Breakpoints of [lo, hi] and the element count of each sub-interval (see edges)."""
    lo, hi, target_size = float(lo), float(hi), float(target_size)
    if not (np.isfinite(lo) and np.isfinite(hi) and hi > lo):
        raise MeshError(f"Mesh interval [{lo}, {hi}] must be finite with hi > lo.")
    if not (np.isfinite(target_size) and target_size > 0.0):
        raise MeshError(f"Element size {target_size} must be a positive length.")
    tol = 1e-9 * (hi - lo)
    f = np.asarray(fixed, dtype=np.float64).ravel()
    if np.any((f < lo - tol) | (f > hi + tol)):
        raise MeshError(f"Breakpoints {f.tolist()} must lie within [{lo}, {hi}].")
    f = np.sort(f[(f > lo + tol) & (f < hi - tol)])
    if f.size:
        f = f[np.concatenate([[True], np.diff(f) > tol])]
    breaks = np.concatenate([[lo], f, [hi]])
    n = np.maximum(1, np.ceil(np.diff(breaks) / target_size - 1e-9)).astype(np.int64)
    return breaks, n


def division_count(lo: float, hi: float, target_size: float, fixed: Sequence[float] = ()) -> int:
    """Number of elements :func:`edges` makes, without making them (for size guards)."""
    return int(_divisions(lo, hi, target_size, fixed)[1].sum())


def edges(
    lo: float,
    hi: float,
    target_size: float,
    fixed: Sequence[float] = (),
) -> np.ndarray:
    """Vertex coordinates from ``lo`` to ``hi`` with element lengths close to a target.

    The interval is split at the breakpoints ``fixed`` (which become vertices; values at
    ``lo`` or ``hi`` are ignored) and each sub-interval of length ``l`` is divided
    uniformly into ``ceil(l / target_size - 1e-9)`` (at least one) elements, so no
    element is longer than the target (to 1e-9 relative).
    """
    breaks, n = _divisions(lo, hi, target_size, fixed)
    lengths = np.diff(breaks)
    # vectorised piecewise linspace: vertex m of sub-interval s at breaks[s] + m*len/n
    seg = np.repeat(np.arange(n.size), n)
    m = np.arange(seg.size) - np.repeat(np.cumsum(n) - n, n)
    out = np.empty(seg.size + 1)
    out[:-1] = breaks[seg] + m * (lengths[seg] / n[seg])
    out[-1] = float(hi)
    return out


def _cell_sets_from_mask(keep: np.ndarray, selected: np.ndarray) -> np.ndarray:
    """Indices (in the compacted cell numbering of ``keep``) of kept cells in ``selected``."""
    return np.flatnonzero(selected[keep]).astype(np.int64)


def _nodes_of(cells: np.ndarray) -> np.ndarray:
    return np.unique(cells.ravel()).astype(np.int64)


def sensor_mesh(
    length: float,
    width: float,
    thickness: float,
    base: tuple[float, float, float] | None,
    element: str,
    size: float,
    thickness_layers: int = 1,
    size_x: float | None = None,
    size_y: float | None = None,
    base_size: float | None = None,
) -> Mesh:
    """Mesh of the cantilever strip and its clamping base in the sensor frame.

    Side view (y out of the page) and top view, dimensions in the sensor frame::

                 z                       base               strip
                 ^            +--------------+-----------------------------+ z = +t/2
                 |            |              |                             | z = -t/2
                 +--> x       |              +-----------------------------+
                              |   base       |                             ^
                              |   H          |                             x = L
                              +--------------+ z = t/2 - H  (fixed)
                           x = -Lb          x = 0  (root)

                 y            +--------------+
                 ^            |              +-----------------------------+ y = +W/2
                 |            |   Wb         |           strip  W          |
                 +--> x       |              +-----------------------------+ y = -W/2
                              +--------------+

    The strip is x in [0, L], |y| <= W/2, z in [-t/2, t/2] with ``thickness_layers``
    elements through z. The base ``(Lb, Wb, H)`` (Wb >= W, H >= t) is x in [-Lb, 0],
    |y| <= Wb/2, z in [t/2 - H, t/2]. Both come from one tensor grid over the bounding
    box with breakpoints x = 0, y = 0, +-W/2, z = +-t/2 and a cell mask, so they share
    the nodes of the interface x = 0, |y| <= W/2, |z| <= t/2 (conforming).

    Sizes: ``size_x`` (default ``size``) along x in both parts, ``size_y`` (default
    ``size``) along y, ``base_size`` (default ``size``) for the z-division of the base
    below the strip. y = 0 is always a vertex plane, so ``tip_centre`` exists.

    Node sets (sorted unique int64): ``fixed`` (the base bottom face, or the strip root
    face x = 0 when ``base`` is None), ``strip_top`` (z = +t/2 on the strip, x >= 0),
    ``strip_bottom`` (z = -t/2 on the strip), ``strip_all``, ``root`` (x = 0 on the
    strip), ``tip`` (the face x = L), ``tip_edge`` (x = L, z = +t/2), ``tip_centre`` (one
    node: x = L, y = 0, z = +t/2). Cell sets: ``strip``, ``base`` (empty without base).
    All inputs and coordinates are in metres.
    """
    L, W, t = float(length), float(width), float(thickness)
    for name, v in (("length", L), ("width", W), ("thickness", t), ("size", size)):
        if not (np.isfinite(v) and v > 0.0):
            raise MeshError(f"Sensor mesh {name} must be a positive length, got {v}.")
    layers = int(thickness_layers)
    if layers != thickness_layers or layers < 1:
        raise MeshError(f"thickness_layers must be a positive integer, got {thickness_layers!r}.")
    hx = float(size if size_x is None else size_x)
    hy = float(size if size_y is None else size_y)
    hb = float(size if base_size is None else base_size)

    z_strip = np.linspace(-t / 2, t / 2, layers + 1)
    if base is None:
        x = edges(0.0, L, hx)
        y = edges(-W / 2, W / 2, hy, fixed=(0.0,))
        z = z_strip
    else:
        Lb, Wb, H = (float(v) for v in base)
        for name, v in (("length", Lb), ("width", Wb), ("height", H)):
            if not (np.isfinite(v) and v > 0.0):
                raise MeshError(f"Sensor mesh base {name} must be a positive length, got {v}.")
        scale = max(L + Lb, Wb, H)
        if Wb < W - 1e-9 * scale:
            raise MeshError(f"Base width {Wb} must be at least the strip width {W}.")
        if H < t - 1e-9 * scale:
            raise MeshError(f"Base height {H} must be at least the strip thickness {t}.")
        x = edges(-Lb, L, hx, fixed=(0.0,))
        y = edges(-Wb / 2, Wb / 2, hy, fixed=(-W / 2, 0.0, W / 2))
        if H - t > 1e-9 * scale:
            z = np.concatenate([edges(t / 2 - H, -t / 2, hb)[:-1], z_strip])
        else:
            z = z_strip

    tol = 1e-9 * max(x[-1] - x[0], y[-1] - y[0], z[-1] - z[0])
    xc = 0.5 * (x[:-1] + x[1:])
    yc = 0.5 * (y[:-1] + y[1:])
    zc = 0.5 * (z[:-1] + z[1:])
    X, Y, Z = np.meshgrid(xc, yc, zc, indexing="ij")
    in_strip = (X > 0.0) & (np.abs(Y) < W / 2) & (Z > -t / 2)
    in_base = X < 0.0
    keep = in_strip | in_base

    mesh = grid_mesh(x, y, z, element, keep)
    p = mesh.points
    strip_cells = _cell_sets_from_mask(keep, in_strip)
    base_cells = _cell_sets_from_mask(keep, in_base)

    strip_all = _nodes_of(mesh.cells[strip_cells])
    ps = p[strip_all]
    on_top = np.abs(ps[:, 2] - t / 2) <= tol
    on_bottom = np.abs(ps[:, 2] + t / 2) <= tol
    on_root = np.abs(ps[:, 0]) <= tol
    on_tip = np.abs(ps[:, 0] - L) <= tol
    on_centre = np.abs(ps[:, 1]) <= tol
    root = strip_all[on_root]
    if base is None:
        fixed = root
    else:
        fixed = np.flatnonzero(np.abs(p[:, 2] - (t / 2 - base[2])) <= tol).astype(np.int64)

    node_sets = {
        "fixed": fixed,
        "strip_top": strip_all[on_top],
        "strip_bottom": strip_all[on_bottom],
        "strip_all": strip_all,
        "tip": strip_all[on_tip],
        "tip_edge": strip_all[on_tip & on_top],
        "tip_centre": strip_all[on_tip & on_top & on_centre],
        "root": root,
    }
    cell_sets = {"strip": strip_cells, "base": base_cells}
    return Mesh(
        points=mesh.points,
        cells=mesh.cells,
        cell_type=mesh.cell_type,
        node_sets=node_sets,
        cell_sets=cell_sets,
    )


def box_mesh(
    lx: float,
    ly: float,
    lz: float,
    nx: int,
    ny: int,
    nz: int,
    element: str,
    origin: tuple[float, float, float] = (0.0, 0.0, 0.0),
) -> Mesh:
    """Box ``[ox, ox+lx] x [oy, oy+ly] x [oz, oz+lz]`` of ``nx x ny x nz`` equal hexahedra.

    Node sets ``xmin``, ``xmax``, ``ymin``, ``ymax``, ``zmin``, ``zmax`` hold the nodes of
    each face; the cell set ``all`` holds every cell.
    """
    lengths = (float(lx), float(ly), float(lz))
    counts = (nx, ny, nz)
    for name, v in zip(("lx", "ly", "lz"), lengths, strict=True):
        if not (np.isfinite(v) and v > 0.0):
            raise MeshError(f"Box side {name} must be a positive length, got {v}.")
    for name, n in zip(("nx", "ny", "nz"), counts, strict=True):
        if int(n) != n or n < 1:
            raise MeshError(f"Box division {name} must be a positive integer, got {n!r}.")
    axes = [
        o + np.linspace(0.0, length, int(n) + 1)
        for o, length, n in zip(origin, lengths, counts, strict=True)
    ]
    mesh = grid_mesh(axes[0], axes[1], axes[2], element)
    tol = 1e-9 * max(lengths)
    node_sets: dict[str, np.ndarray] = {}
    for d, name in enumerate("xyz"):
        c = mesh.points[:, d]
        node_sets[f"{name}min"] = np.flatnonzero(np.abs(c - axes[d][0]) <= tol).astype(np.int64)
        node_sets[f"{name}max"] = np.flatnonzero(np.abs(c - axes[d][-1]) <= tol).astype(np.int64)
    return Mesh(
        points=mesh.points,
        cells=mesh.cells,
        cell_type=mesh.cell_type,
        node_sets=node_sets,
        cell_sets={"all": np.arange(mesh.n_cells, dtype=np.int64)},
    )


def boundary_nodes(mesh: Mesh) -> np.ndarray:
    """Sorted indices of the nodes on the mesh boundary (faces used by one cell only)."""
    corners = mesh.cells[:, :8]
    faces = corners[:, _HEX_FACES].reshape(-1, 4)  # (6 n_cells, 4)
    key = np.sort(faces, axis=1)
    _, inverse, counts = np.unique(key, axis=0, return_inverse=True, return_counts=True)
    outer = counts[inverse.ravel()] == 1
    on_boundary = np.zeros(mesh.n_nodes, dtype=bool)
    on_boundary[faces[outer].ravel()] = True
    if mesh.cell_type == "hexahedron20":
        # midside nodes of boundary edges: both end corners on the boundary is not enough
        # (an interior edge can join two boundary corners), so use the boundary faces.
        face_edges = np.stack([_HEX_FACES, np.roll(_HEX_FACES, -1, axis=1)], axis=-1)
        edge_lookup = {tuple(sorted(e)): 8 + i for i, e in enumerate(HEX20_EDGES.tolist())}
        local_mid = np.array(
            [[edge_lookup[tuple(sorted(e))] for e in fe] for fe in face_edges.tolist()],
            dtype=np.int64,
        )  # (6, 4) local midside node of each face edge
        mids = mesh.cells[:, local_mid].reshape(-1, 4)
        on_boundary[mids[outer].ravel()] = True
    return np.flatnonzero(on_boundary).astype(np.int64)


def distort(mesh: Mesh, amplitude: float, seed: int) -> Mesh:
    """Randomly move the interior corner nodes of a hexahedral mesh (for patch tests).

    Each interior corner node moves by a random vector, uniform in a ball of radius
    ``amplitude`` times the shortest cell edge meeting at that node; boundary nodes stay
    where they are. For ``hexahedron20`` every midside node moves by the mean of its two
    corners' displacements, so straight edges stay straight with the node at their
    midpoint. Amplitudes up to about 0.25 keep all Jacobians positive on regular grids;
    larger ones raise :class:`~fem.errors.MeshError` when a cell inverts.
    Named sets are carried over unchanged.
    """
    amplitude = float(amplitude)
    if not (np.isfinite(amplitude) and 0.0 <= amplitude < 0.5):
        raise MeshError(f"Distortion amplitude {amplitude} must be in [0, 0.5).")
    if mesh.cell_type not in ("hexahedron", "hexahedron20"):
        raise MeshError(f"distort() needs hexahedra, got {mesh.cell_type!r} cells.")
    p = np.asarray(mesh.points, dtype=np.float64)
    corners = mesh.cells[:, :8]
    edge_nodes = corners[:, HEX20_EDGES].reshape(-1, 2)
    edge_len = np.linalg.norm(p[edge_nodes[:, 0]] - p[edge_nodes[:, 1]], axis=1)
    h = np.full(mesh.n_nodes, np.inf)
    np.minimum.at(h, edge_nodes[:, 0], edge_len)
    np.minimum.at(h, edge_nodes[:, 1], edge_len)

    movable = np.zeros(mesh.n_nodes, dtype=bool)
    movable[corners.ravel()] = True
    movable[boundary_nodes(mesh)] = False
    idx = np.flatnonzero(movable)

    rng = np.random.default_rng(seed)
    direction = rng.normal(size=(idx.size, 3))
    direction /= np.linalg.norm(direction, axis=1, keepdims=True)
    radius = rng.random(idx.size) ** (1.0 / 3.0)
    delta = np.zeros_like(p)
    delta[idx] = direction * (amplitude * h[idx] * radius)[:, None]

    new = p + delta
    if mesh.cell_type == "hexahedron20":
        mid = mesh.cells[:, 8:20]
        ends = corners[:, HEX20_EDGES]  # (n_cells, 12, 2)
        new[mid] = p[mid] + 0.5 * (delta[ends[..., 0]] + delta[ends[..., 1]])
    out = Mesh(
        points=new,
        cells=mesh.cells,
        cell_type=mesh.cell_type,
        node_sets=dict(mesh.node_sets),
        cell_sets=dict(mesh.cell_sets),
    )
    if np.any(_corner_jacobians(out.points, corners) <= 0.0):
        raise MeshError(
            f"Distortion amplitude {amplitude} inverts a cell; use a smaller amplitude."
        )
    return out


def _corner_jacobians(points: np.ndarray, corners: np.ndarray) -> np.ndarray:
    """Trilinear Jacobian determinants at the 8 corners of each cell, (n_cells, 8)."""
    p = points[corners]  # (n, 8, 3)
    # neighbours of each corner along +xi, +eta, +zeta in the reference cube (VTK order)
    nxt = np.array(
        [[1, 3, 4], [0, 2, 5], [3, 1, 6], [2, 0, 7], [5, 7, 0], [4, 6, 1], [7, 5, 2], [6, 4, 3]]
    )
    sign = np.array(
        [
            [1, 1, 1],
            [-1, 1, 1],
            [-1, -1, 1],
            [1, -1, 1],
            [1, 1, -1],
            [-1, 1, -1],
            [-1, -1, -1],
            [1, -1, -1],
        ],
        dtype=np.float64,
    )
    dets = np.empty(p.shape[:2])
    for a in range(8):
        cols = (p[:, nxt[a]] - p[:, [a]]) * sign[a][None, :, None]  # (n, 3 dirs, 3)
        dets[:, a] = np.linalg.det(cols)
    return dets


def hex8_to_hex20(mesh: Mesh) -> Mesh:
    """Add straight-edge midside nodes to a ``hexahedron`` mesh, giving ``hexahedron20``.

    New nodes are numbered after the existing ones, in sorted order of their edge's
    (smaller, larger) corner pair. A node set gains the midside nodes of the edges whose
    two ends are both in the set (right for sets of nodes on a plane or a cell set's
    nodes); cell sets are unchanged.
    """
    if mesh.cell_type != "hexahedron":
        raise MeshError(f"hex8_to_hex20() needs 'hexahedron' cells, got {mesh.cell_type!r}.")
    ends = mesh.cells[:, HEX20_EDGES]  # (n_cells, 12, 2)
    key = np.sort(ends.reshape(-1, 2), axis=1)
    unique_edges, inverse = np.unique(key, axis=0, return_inverse=True)
    mid_points = 0.5 * (mesh.points[unique_edges[:, 0]] + mesh.points[unique_edges[:, 1]])
    mids = mesh.n_nodes + inverse.reshape(mesh.n_cells, 12)
    cells = np.hstack([mesh.cells, mids]).astype(np.int64)
    node_sets: dict[str, np.ndarray] = {}
    for name, nodes in mesh.node_sets.items():
        member = np.zeros(mesh.n_nodes, dtype=bool)
        member[nodes] = True
        both = member[unique_edges[:, 0]] & member[unique_edges[:, 1]]
        node_sets[name] = np.concatenate(
            [np.asarray(nodes, dtype=np.int64), mesh.n_nodes + np.flatnonzero(both)]
        )
    return Mesh(
        points=np.vstack([mesh.points, mid_points]),
        cells=cells,
        cell_type="hexahedron20",
        node_sets=node_sets,
        cell_sets=dict(mesh.cell_sets),
    )
