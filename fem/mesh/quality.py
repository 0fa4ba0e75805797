"""Element geometry checks: Jacobians at integration points and nodes, volumes."""

from __future__ import annotations

import numpy as np

from fem.elements import hex8, hex20, tet10
from fem.elements.quadrature import gauss_legendre_hex
from fem.mesh.types import Mesh

_SHAPES = {"hexahedron": hex8, "hexahedron20": hex20, "tetra10": tet10}


def _rule(cell_type: str, order: int) -> tuple[np.ndarray, np.ndarray]:
    """Quadrature for a cell type: Gauss order ``order`` on hexahedra; on tetrahedra the
    element's rule of degree ``2 * order - 1`` (the same polynomial exactness)."""
    module = _SHAPES[cell_type]
    if hasattr(module, "quadrature"):
        return module.quadrature(min(2 * order - 1, 5))
    return gauss_legendre_hex(order)


def _jacobian_dets(mesh: Mesh, xi: np.ndarray) -> np.ndarray:
    """det J of every cell at reference points ``xi`` -> (n_cells, n_points)."""
    _, dn = _SHAPES[mesh.cell_type].shape_functions(xi)  # (q, 3, n)
    xe = mesh.points[mesh.cells]  # (e, n, 3)
    J = np.einsum("qin,enj->eqij", dn, xe)
    return np.linalg.det(J)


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
