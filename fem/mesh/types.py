"""The mesh data type shared by every stage.

Node ordering is VTK/meshio everywhere:

hexahedron (8)::

        7-------6          z
       /|      /|          |  y
      4-------5 |          | /
      | 3-----|-2          |/
      |/      |/           +----x
      0-------1

hexahedron20 (20): corners 0-7 as above, then the edge midpoints
8:(0,1) 9:(1,2) 10:(2,3) 11:(3,0) 12:(4,5) 13:(5,6) 14:(6,7) 15:(7,4)
16:(0,4) 17:(1,5) 18:(2,6) 19:(3,7).
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

CELL_NODES = {"hexahedron": 8, "hexahedron20": 20, "tetra10": 10}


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
    cell_type: str  # meshio name: "hexahedron" | "hexahedron20" | "tetra10"
    node_sets: dict[str, np.ndarray] = field(default_factory=dict)
    cell_sets: dict[str, np.ndarray] = field(default_factory=dict)
    cell_ids: np.ndarray | None = None  # (n_cells,) int64, the file's element numbers

    @property
    def n_nodes(self) -> int:
        return int(self.points.shape[0])

    @property
    def n_cells(self) -> int:
        return int(self.cells.shape[0])
