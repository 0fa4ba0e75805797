"""Meshes made only for tests: randomly distorted grids (patch tests) and hex8 -> hex20
conversion (element comparisons)."""

from __future__ import annotations

import numpy as np

from fem.elements.hex20 import EDGES as HEX20_EDGES
from fem.errors import MeshError
from fem.mesh.topology import boundary_nodes
from fem.mesh.types import Mesh

__all__ = ["distort", "hex8_to_hex20"]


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
    shortest_edge = np.full(mesh.n_nodes, np.inf)
    np.minimum.at(shortest_edge, edge_nodes[:, 0], edge_len)
    np.minimum.at(shortest_edge, edge_nodes[:, 1], edge_len)

    movable = np.zeros(mesh.n_nodes, dtype=bool)
    movable[corners.ravel()] = True
    movable[boundary_nodes(mesh)] = False
    idx = np.flatnonzero(movable)

    rng = np.random.default_rng(seed)
    direction = rng.normal(size=(idx.size, 3))
    direction /= np.linalg.norm(direction, axis=1, keepdims=True)
    radius = rng.random(idx.size) ** (1.0 / 3.0)
    delta = np.zeros_like(p)
    delta[idx] = direction * (amplitude * shortest_edge[idx] * radius)[:, None]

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
