"""Mesh warnings: elements that will give poor answers without being wrong outright.

Inverted or degenerate cells (det J <= 0) are errors, raised by ``fem.assembly``; these
are the warnings: strongly distorted cells and plain hex8 on thin parts (shear locking).
"""

from __future__ import annotations

import numpy as np

from fem.mesh.quality import min_jacobian_ratio, name_cells
from fem.mesh.types import Mesh

DISTORTED_RATIO = 0.2  # min/max det J inside a cell below this: strongly distorted


def mesh_warnings(mesh: Mesh, element: str, thickness_layers: int | None = None) -> list[str]:
    """One sentence per problem, each saying what to use instead."""
    out = []
    if element == "hex8":
        where = (
            f"with {thickness_layers} layer(s) through the strip thickness"
            if thickness_layers is not None
            else "on thin parts"
        )
        if thickness_layers is None or thickness_layers < 4:
            out.append(
                f"plain hex8 locks in bending {where}: the strip comes out far too stiff "
                "(about 25% high f1 with one layer); use mesh.element hex8i or hex20."
            )
    if mesh.cell_type in ("hexahedron", "hexahedron20"):
        ratio = min_jacobian_ratio(mesh)
        bad = np.flatnonzero((ratio > 0) & (ratio < DISTORTED_RATIO))
        if bad.size:
            out.append(
                f"{bad.size} element(s) are strongly distorted (det J varies more than "
                f"{1 / DISTORTED_RATIO:g}x inside them; {name_cells(mesh, bad)}); their stresses "
                "and stiffness are inaccurate: remesh them with straighter, squarer cells."
            )
    return out
