"""The registry of model builders: one per element family, keyed by element name.

A builder turns a case into a mesh and the mesh into a :class:`fem.model.Model`; it
also says, before anything is built, how large the generated mesh would be (for the
size guards in :mod:`fem.resources`) and which mesh warnings apply. Builders register
with :func:`register` when :mod:`fem.builders` imports them.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass
from typing import Protocol

from fem.mesh import Mesh
from fem.model import Model


@dataclass(frozen=True, order=True)
class Division:
    """One length of the part divided into elements, as the case keys name them."""

    count: float  # elements along it (a float: it may be absurdly large)
    size_key: str  # the case key of the element size, e.g. "mesh.size_x"
    size: float  # m
    length_key: str  # the case key of the length, e.g. "geometry.cantilever.length"
    length: float  # m


@dataclass(frozen=True)
class MeshExtent:
    """The size a generated mesh would have, counted in floating point (no arrays)."""

    cells: float
    nodes: float
    divisions: tuple[Division, ...]  # largest count first
    #: the divisions an element size must not exceed (the strip's length and width)
    spans: tuple[Division, ...] = ()


def size_key(mesh_spec, name: str) -> str:
    """The case key of element size ``name`` (``size_x``, ``size_y``, ``base_size``):
    ``mesh.size`` when it has that value (the default it falls back to)."""
    value = getattr(mesh_spec, name)
    return "mesh.size" if value is None or value == mesh_spec.size else f"mesh.{name}"


class ModelBuilder(Protocol):
    """What the pipeline, ``jerkfem check`` and the resource guards ask of a builder."""

    def estimate_mesh(self, case) -> MeshExtent | None:
        """The generated mesh's size before it is made; None for a mesh file."""
        ...

    def build_mesh(self, case) -> Mesh:
        """The mesh the case describes (generated, or read from ``mesh.file``)."""
        ...

    def build_model(self, case, mesh: Mesh | None = None, lumped: bool = False) -> Model:
        """Assemble and constrain the model on ``mesh`` (default: :meth:`build_mesh`)."""
        ...

    def mesh_warnings(self, case, mesh: Mesh) -> list[str]:
        """Warnings (one sentence each) about elements that will give poor answers."""
        ...


#: element name (the case's mesh.element) -> its builder
BUILDERS: dict[str, ModelBuilder] = {}


def register(*elements: str) -> Callable[[type], type]:
    """Class decorator: an instance of the class builds models of ``elements``."""

    def decorate(cls: type) -> type:
        builder = cls()
        for name in elements:
            if name in BUILDERS:
                raise RuntimeError(f"two model builders registered for element {name!r}")
            BUILDERS[name] = builder
        return cls

    return decorate
