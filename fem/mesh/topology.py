"""Mesh topology: which nodes lie on the boundary."""

from __future__ import annotations

import numpy as np

from fem.elements import hex8, hex20, tet10
from fem.mesh.types import Mesh

#: the faces of each volume cell type (all face nodes, corners first) and the number of
#: corners that identify a face
_FACES: dict[str, tuple[np.ndarray, int]] = {
    "hexahedron": (hex8.FACES, 4),
    "hexahedron20": (hex20.FACES, 4),
    "tetra10": (tet10.FACES, 3),
}


def boundary_nodes(mesh: Mesh) -> np.ndarray:
    """Sorted indices of the nodes on the boundary (on faces used by one cell only),
    including the midside nodes of quadratic cells."""
    faces, n_corners = _FACES[mesh.cell_type]
    all_faces = mesh.cells[:, faces].reshape(-1, faces.shape[1])
    key = np.sort(all_faces[:, :n_corners], axis=1)
    _, inverse, counts = np.unique(key, axis=0, return_inverse=True, return_counts=True)
    outer = counts[inverse.ravel()] == 1
    return np.unique(all_faces[outer].ravel()).astype(np.int64)
