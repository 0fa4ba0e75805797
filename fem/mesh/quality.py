"""Element geometry checks: Jacobians at integration points and nodes, volumes, and the
names of cells in messages (the file's element numbers where the mesh has them)."""

from __future__ import annotations

import numpy as np

from fem.elements import hex8, hex20, tet10
from fem.elements.quadrature import gauss_legendre_hex
from fem.mesh.types import Mesh

_SHAPES = {"hexahedron": hex8, "hexahedron20": hex20, "tetra10": tet10}
_CORNERS = {"hexahedron": 8, "hexahedron20": 8, "tetra10": 4}

#: det J below this times the cube of a cell's extent: the cell is degenerate (flat)
DEGENERATE_DET = 1e-10


def name_cells(mesh: Mesh, indices: np.ndarray, limit: int = 8) -> str:
    """``"elements 6, 7 of the file"`` (the file's numbers, ``Mesh.cell_ids``) or, for a
    generated mesh, ``"cell ids 5, 6"`` (0-based), at most ``limit`` of them."""
    indices = np.asarray(indices, dtype=np.int64)
    more = " ..." if indices.size > limit else ""
    shown = indices[:limit]
    if mesh.cell_ids is not None:
        word = "element" if indices.size == 1 else "elements"
        return f"{word} {', '.join(map(str, mesh.cell_ids[shown].tolist()))}{more} of the file"
    return f"cell ids {', '.join(map(str, shown.tolist()))}{more}"


def degenerate_cells(mesh: Mesh, dn: np.ndarray, chunk: int = 8192) -> np.ndarray:
    """Indices of the cells whose det J is not clearly positive (inverted, flat, or not
    finite) at any reference point of ``dn`` (shape-function derivatives, (q, 3, n)).

    One matrix product per chunk of cells (all points at once) and the 3x3 determinant
    written out (about 1 s for 1e5 hex20 cells at 27 points on a busy machine).
    """
    dn = np.unique(np.asarray(dn, dtype=float).reshape(len(dn), -1), axis=0)
    n_points, n_nodes = dn.shape[0], mesh.cells.shape[1]
    dn = dn.reshape(n_points * 3, n_nodes)
    bad = []
    for start in range(0, mesh.n_cells, chunk):
        xe = mesh.points[mesh.cells[start : start + chunk]]  # (e, n, 3)
        with np.errstate(all="ignore"):
            jac = (dn @ xe.transpose(1, 0, 2).reshape(n_nodes, -1)).reshape(n_points, 3, -1, 3)
            (a, b, c), (d, e, f), (g, h, i) = (
                [jac[:, row, :, col] for col in range(3)] for row in range(3)
            )
            det = a * (e * i - f * h) - b * (d * i - f * g) + c * (d * h - e * g)  # (q, e)
            corners = xe[:, : _CORNERS[mesh.cell_type]]
            extent = (corners.max(axis=1) - corners.min(axis=1)).max(axis=1)
            ok = det.min(axis=0) > DEGENERATE_DET * extent**3
        bad.append(start + np.flatnonzero(~ok))
    return np.concatenate(bad) if bad else np.zeros(0, dtype=np.int64)


def _rule(cell_type: str, order: int) -> tuple[np.ndarray, np.ndarray]:
    """Quadrature for a cell type: Gauss order ``order`` on hexahedra; on tetrahedra the
    element's rule of degree ``2 * order - 1`` (the same polynomial exactness)."""
    module = _SHAPES[cell_type]
    if hasattr(module, "quadrature"):
        return module.quadrature(min(2 * order - 1, 5))
    return gauss_legendre_hex(order)


def _jacobian_dets(mesh: Mesh, xi: np.ndarray, chunk: int = 8192) -> np.ndarray:
    """det J of every cell at reference points ``xi`` -> (n_cells, n_points): as
    :func:`degenerate_cells`, one matrix product per chunk of cells and the 3x3
    determinant written out (an einsum and numpy's batched det took 0.1-0.25 s for the
    1800 cells of the 1 mm L-35 on a busy machine; this takes a tenth)."""
    _, dn = _SHAPES[mesh.cell_type].shape_functions(xi)  # (q, 3, n)
    n_points, n_nodes = dn.shape[0], mesh.cells.shape[1]
    dn = np.ascontiguousarray(dn, dtype=float).reshape(n_points * 3, n_nodes)
    out = np.empty((mesh.n_cells, n_points))
    for start in range(0, mesh.n_cells, chunk):
        xe = mesh.points[mesh.cells[start : start + chunk]]  # (e, n, 3)
        jac = (dn @ xe.transpose(1, 0, 2).reshape(n_nodes, -1)).reshape(n_points, 3, -1, 3)
        (a, b, c), (d, e, f), (g, h, i) = (
            [jac[:, row, :, col] for col in range(3)] for row in range(3)
        )
        det = a * (e * i - f * h) - b * (d * i - f * g) + c * (d * h - e * g)  # (q, e)
        out[start : start + xe.shape[0]] = det.T
    return out


def cell_volumes(mesh: Mesh, order: int = 3) -> np.ndarray:
    """Cell volumes by quadrature of det J (exact for straight-edged cells)."""
    xi, w = _rule(mesh.cell_type, order)
    return _jacobian_dets(mesh, xi) @ w


def min_jacobian_ratio(mesh: Mesh) -> np.ndarray:
    """min det J / max det J per cell over Gauss points and nodes (1 for a parallelepiped;
    <= 0 for an inverted or degenerate cell)."""
    xi, _ = _rule(mesh.cell_type, 3)
    ref = _SHAPES[mesh.cell_type].REFERENCE_NODES
    d = _jacobian_dets(mesh, np.vstack([xi, ref]))
    return d.min(axis=1) / np.maximum(np.abs(d).max(axis=1), np.finfo(float).tiny)
