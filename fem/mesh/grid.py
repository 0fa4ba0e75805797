"""Structured hexahedral grids: tensor grids, boxes, and the vertex coordinates of an
interval divided into elements of a target size.

Everything here is plain vectorised numpy: a mesh is built on an index lattice, each
cell addresses its nodes by lattice offsets, and unused lattice nodes are dropped by
one compaction. Loops run only over the 8 or 20 local nodes of a cell or over the
three directions, never over cells or nodes. Node order: :mod:`fem.elements.hex8` and
:mod:`fem.elements.hex20`.
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np

from fem.elements import ELEMENTS, hex8, hex20
from fem.errors import MeshError
from fem.mesh.types import Mesh

__all__ = ["box_mesh", "division_count", "edges", "grid_mesh"]

#: lattice offsets (i, j, k) of the 8 corners in VTK order
_CORNER_OFFSETS = ((hex8.REFERENCE_NODES + 1) // 2).astype(np.int64)

#: element names whose cells a structured grid can make
_GRID_CELL_TYPES = ("hexahedron", "hexahedron20")


def _element_cell_type(element: str) -> str:
    """Map ``hex8``/``hex20`` (or the meshio names) to the meshio cell type."""
    if element in ELEMENTS and ELEMENTS[element].cell_type in _GRID_CELL_TYPES:
        return ELEMENTS[element].cell_type
    if element in _GRID_CELL_TYPES:
        return element
    raise MeshError(f"Unknown element {element!r} for a structured mesh; use 'hex8' or 'hex20'.")


def _lattice_offsets(cell_type: str) -> np.ndarray:
    """Offsets (n_local, 3) of a cell's nodes on the (possibly doubled) lattice."""
    if cell_type == "hexahedron":
        return _CORNER_OFFSETS.copy()
    corners = 2 * _CORNER_OFFSETS
    mids = (corners[hex20.EDGES[:, 0]] + corners[hex20.EDGES[:, 1]]) // 2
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


#: more vertices along one axis than any mesh that fits in memory has
MAX_DIVISIONS = 1e8


def _divisions(
    lo: float, hi: float, target_size: float, fixed: Sequence[float] = ()
) -> tuple[np.ndarray, np.ndarray]:
    """Breakpoints of [lo, hi] and the element count of each sub-interval (see edges),
    the counts as floats: an absurd ratio of length to size stays a (large) number."""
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
    with np.errstate(over="ignore"):
        n = np.maximum(1.0, np.ceil(np.diff(breaks) / target_size - 1e-9))
    return breaks, n


def division_count(lo: float, hi: float, target_size: float, fixed: Sequence[float] = ()) -> float:
    """Number of elements :func:`edges` makes, without making them (for size guards), as
    a float: it may be far beyond any integer an array could have."""
    return float(_divisions(lo, hi, target_size, fixed)[1].sum())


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
    breaks, counts = _divisions(lo, hi, target_size, fixed)
    if not counts.sum() <= MAX_DIVISIONS:
        raise MeshError(
            f"dividing [{lo:g}, {hi:g}] m into elements of {target_size:g} m would make "
            f"{counts.sum():.3g} of them (limit {MAX_DIVISIONS:.0e}); use a larger size."
        )
    n = counts.astype(np.int64)
    lengths = np.diff(breaks)
    # vectorised piecewise linspace: vertex m of sub-interval s at breaks[s] + m*len/n
    seg = np.repeat(np.arange(n.size), n)
    m = np.arange(seg.size) - np.repeat(np.cumsum(n) - n, n)
    out = np.empty(seg.size + 1)
    out[:-1] = breaks[seg] + m * (lengths[seg] / n[seg])
    out[-1] = float(hi)
    return out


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
