"""The mesh data type shared by every stage.

Cells list their nodes in VTK/meshio order; each element module draws its cell's order
(``fem.elements.hex8``, ``fem.elements.hex20``, ``fem.elements.tet10``; see
:data:`fem.elements.ELEMENTS`).
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from fem.elements import CELL_NODES

__all__ = ["CELL_NODES", "Mesh"]


@dataclass(frozen=True)
class Mesh:
    """Points in metres, cells as node indices (VTK order), named sets as index arrays.

    ``node_sets`` map a name to sorted unique node indices; ``cell_sets`` map a name to
    sorted unique cell indices (e.g. ``strip`` and ``base`` for material assignment).
    ``cell_ids`` holds the file's own number of each cell (Abaqus element ids, gmsh
    element tags) for messages; ``None`` for a generated mesh (cells are named by index).
    """

    points: np.ndarray  # (n_nodes, 3) float64
    cells: np.ndarray  # (n_cells, nodes_per_cell) int64
    cell_type: str  # meshio name: "hexahedron" | "hexahedron20" | "tetra10" | "line"
    node_sets: dict[str, np.ndarray] = field(default_factory=dict)
    cell_sets: dict[str, np.ndarray] = field(default_factory=dict)
    cell_ids: np.ndarray | None = None  # (n_cells,) int64, the file's element numbers

    @property
    def n_nodes(self) -> int:
        return int(self.points.shape[0])

    @property
    def n_cells(self) -> int:
        return int(self.cells.shape[0])
