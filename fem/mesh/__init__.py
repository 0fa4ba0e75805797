"""Meshes: plain arrays of points and cells plus named node and cell sets."""

from fem.mesh.types import CELL_NODES, Mesh

__all__ = ["CELL_NODES", "Mesh"]
