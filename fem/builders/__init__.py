"""Model builders, one per element family, registered under their element names.

Importing this package registers every builder (:mod:`fem.builders.solid` for the
solid elements, :mod:`fem.builders.beam` for the beam); :func:`builder_for` looks one
up. Adding an element family is one module with a registered builder, and its facts in
:data:`fem.elements.ELEMENTS`.
"""

from __future__ import annotations

from fem.builders import beam, solid  # noqa: F401 - importing them registers them
from fem.builders.registry import BUILDERS, Division, MeshExtent, ModelBuilder, register
from fem.mesh import Mesh
from fem.model import Model

__all__ = [
    "BUILDERS",
    "Division",
    "MeshExtent",
    "ModelBuilder",
    "build_mesh",
    "build_model",
    "builder_for",
    "register",
]


def builder_for(element: str) -> ModelBuilder:
    """The builder registered for ``element`` (the case schema admits no other names)."""
    return BUILDERS[element]


def build_mesh(case) -> Mesh:
    """The mesh ``case`` describes, by its element's builder."""
    return builder_for(case.mesh.element).build_mesh(case)


def build_model(case, mesh: Mesh | None = None, lumped: bool = False) -> Model:
    """Assemble and constrain the model ``case`` describes, by its element's builder."""
    return builder_for(case.mesh.element).build_model(case, mesh, lumped)
