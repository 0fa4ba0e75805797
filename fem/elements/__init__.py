"""Element formulations: each module has its node diagram, shape functions and kernel.

The facts the rest of the program needs about an element (which cells its mesh holds,
whether a mesh file may supply them, how many DOFs a node carries, how dense its
stiffness is) are declared once, here, in :data:`ELEMENTS`. The node order of each cell
type is drawn once, in the module named by ``node_diagram`` (VTK/meshio order
everywhere).
"""

from __future__ import annotations

from dataclasses import dataclass


@dataclass(frozen=True)
class ElementFacts:
    """What the model builders, resource guards and writers need to know of an element."""

    name: str  # the case's mesh.element
    cell_type: str  # meshio cell type of its mesh
    vtk_cell_type: int  # VTK cell type id (pyvista.CellType) of that cell type
    nodes_per_cell: int
    dofs_per_node: int  # 3 translations (solids) or 3 translations + 3 rotations (beams)
    importable: bool  # may come from a mesh file (mesh.file)
    nnz_per_dof: float  # stiffness nonzeros per free DOF, an upper bound (memory estimates)
    node_diagram: str  # the module whose docstring draws the node order


#: every element a case may name, by mesh.element. nnz_per_dof: the L-35 hex20 meshes
#: have 132 (one layer) and 145 (two layers); a beam node couples to two neighbours.
ELEMENTS: dict[str, ElementFacts] = {
    facts.name: facts
    for facts in (
        ElementFacts("hex8", "hexahedron", 12, 8, 3, True, 75.0, "fem.elements.hex8"),
        ElementFacts("hex8i", "hexahedron", 12, 8, 3, True, 75.0, "fem.elements.hex8"),
        ElementFacts("hex20", "hexahedron20", 25, 20, 3, True, 150.0, "fem.elements.hex20"),
        ElementFacts("tet10", "tetra10", 24, 10, 3, True, 150.0, "fem.elements.tet10"),
        ElementFacts("beam", "line", 3, 2, 6, False, 18.0, "fem.elements.beam"),
    )
}

#: meshio cell type -> nodes per cell
CELL_NODES: dict[str, int] = {f.cell_type: f.nodes_per_cell for f in ELEMENTS.values()}

#: meshio cell type -> VTK cell type id
VTK_CELL_TYPES: dict[str, int] = {f.cell_type: f.vtk_cell_type for f in ELEMENTS.values()}


def element_facts(name: str) -> ElementFacts:
    """The facts of element ``name`` (KeyError for a name the case schema would refuse)."""
    return ELEMENTS[name]
