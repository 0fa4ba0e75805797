"""The model's sets of an imported mesh: roles selected by set name or by geometry.

:func:`resolve_roles` turns a case's ``mesh.sets`` (set names or geometric selectors,
see ``docs/meshes-and-rendering.md``) into the sets the model uses: node sets
``fixed``, ``coupling`` and ``tip``, cell sets ``strip`` and ``base``. A selector that
names no set of the file or catches nothing raises :class:`SelectionError`, a
:class:`~fem.errors.MeshError` that carries the selector's case key for the caller.
"""

from __future__ import annotations

import dataclasses
from collections.abc import Mapping, Sequence
from typing import Any

import numpy as np

from fem.errors import MeshError
from fem.mesh.quality import name_cells
from fem.mesh.topology import boundary_nodes
from fem.mesh.types import Mesh

__all__ = ["ROLES", "SelectionError", "resolve_roles"]

#: case roles -> what they select
ROLES: dict[str, str] = {
    "fixed": "nodes",
    "coupling": "nodes",
    "tip": "nodes",
    "strip": "cells",
    "base": "cells",
}


class SelectionError(MeshError):
    """A ``mesh.sets`` selector selects nothing usable; ``key`` is the selector's case key
    (``mesh.sets.fixed``), ``message`` the sentence without it."""

    def __init__(self, key: str, message: str):
        self.key = key
        self.message = message
        super().__init__(f"{key}: {message}")


# --------------------------------------------------------------------------- surfaces


# --------------------------------------------------------------------------- roles


def resolve_roles(
    mesh: Mesh,
    sets: Mapping[str, Sequence[Any]],
    source: str = "the mesh file",
) -> Mesh:
    """The model mesh of an imported file: only the role sets, selected as the case says.

    ``sets`` maps a role (``fixed``, ``coupling``, ``tip``, ``strip``, ``base``) to a
    sequence of selectors (objects with ``key``, ``kind`` = ``name`` | ``plane`` |
    ``box`` | ``point`` and the fields of :class:`fem.case.SetSelector`); several
    selectors of one role are united. ``coupling`` defaults to every boundary node;
    ``strip`` to every cell not in ``base``. Raises :class:`SelectionError`
    naming the ``mesh.sets`` key of a set name not in the file or an empty selection.
    """
    node_sets: dict[str, np.ndarray] = {}
    cell_sets: dict[str, np.ndarray] = {}
    size = _model_size(mesh)
    for role, selectors in sets.items():
        if role not in ROLES:
            continue
        if ROLES[role] == "nodes":
            parts = [_select_nodes(mesh, s, size, source) for s in selectors]
            node_sets[role] = np.unique(np.concatenate(parts)).astype(np.int64)
        else:
            parts = [_select_cells(mesh, s, source) for s in selectors]
            cell_sets[role] = np.unique(np.concatenate(parts)).astype(np.int64)
    if "coupling" not in node_sets:
        node_sets["coupling"] = boundary_nodes(mesh)
    if "strip" in cell_sets and "base" in cell_sets:
        both = np.intersect1d(cell_sets["strip"], cell_sets["base"])
        if both.size:
            raise SelectionError(
                "mesh.sets.base",
                f"{both.size} cells are in both mesh.sets.strip and mesh.sets.base "
                f"({name_cells(mesh, both)}); give each cell one material.",
            )
    elif "strip" not in cell_sets:
        base = cell_sets.get("base", np.zeros(0, np.int64))
        cell_sets["strip"] = np.setdiff1d(np.arange(mesh.n_cells, dtype=np.int64), base)
    return dataclasses.replace(mesh, node_sets=node_sets, cell_sets=cell_sets)


def _model_size(mesh: Mesh) -> float:
    lo, hi = mesh.points.min(axis=0), mesh.points.max(axis=0)
    return float(np.linalg.norm(hi - lo)) or 1.0


def _mm(x: float) -> str:
    return f"{x * 1e3:.6g}"


def _extent(mesh: Mesh) -> str:
    lo, hi = mesh.points.min(axis=0), mesh.points.max(axis=0)
    return ", ".join(f"{ax} {_mm(a)} to {_mm(b)}" for ax, a, b in zip("xyz", lo, hi, strict=True))


def _available(mesh: Mesh) -> str:
    nodes = ", ".join(sorted(mesh.node_sets)) or "none"
    cells = ", ".join(sorted(mesh.cell_sets)) or "none"
    return f"node sets: {nodes}; cell sets: {cells}"


def _tolerance(sel: Any, size: float) -> float:
    tol = getattr(sel, "tolerance", None)
    return float(tol) if tol is not None else 1e-5 * size


def _select_nodes(mesh: Mesh, sel: Any, size: float, source: str) -> np.ndarray:
    p = mesh.points
    if sel.kind == "name":
        if sel.name in mesh.node_sets:
            nodes = mesh.node_sets[sel.name]
        elif sel.name in mesh.cell_sets:
            nodes = np.unique(mesh.cells[mesh.cell_sets[sel.name]].ravel())
        else:
            raise SelectionError(
                sel.key,
                f"there is no set {sel.name!r} in {source} ({_available(mesh)}); use one of "
                "those names or a selector such as {plane: 'x = 0'}.",
            )
        if nodes.size == 0:
            raise SelectionError(sel.key, f"the set {sel.name!r} in {source} has no nodes.")
        return np.asarray(nodes, np.int64)
    tol = _tolerance(sel, size)
    if sel.kind == "plane":
        nodes = np.flatnonzero(np.abs(p[:, sel.axis] - sel.value) <= tol)
    elif sel.kind == "box":
        lo, hi = np.asarray(sel.box[:3]), np.asarray(sel.box[3:])
        nodes = np.flatnonzero(np.all((p >= lo - tol) & (p <= hi + tol), axis=1))
    elif sel.kind == "point":
        d = np.linalg.norm(p - np.asarray(sel.point), axis=1)
        k = int(np.argmin(d))
        if d[k] > 0.1 * size:
            raise SelectionError(
                sel.key,
                f"the nearest node to {sel.text} is {_mm(d[k])} mm away, more than a tenth "
                f"of the model (which spans {_extent(mesh)} mm); check the point and its units.",
            )
        nodes = np.array([k])
    else:  # pragma: no cover - the case parser only makes the kinds above
        raise SelectionError(sel.key, f"unknown selector kind {sel.kind!r}.")
    if nodes.size == 0:
        raise SelectionError(
            sel.key,
            f"the selector {sel.text} catches no node (tolerance {tol * 1e3:.3g} mm); the model "
            f"spans {_extent(mesh)} mm: check the coordinates and their units.",
        )
    return nodes.astype(np.int64)


def _select_cells(mesh: Mesh, sel: Any, source: str) -> np.ndarray:
    if sel.kind == "name":
        if sel.name in mesh.cell_sets:
            cells = mesh.cell_sets[sel.name]
            if cells.size == 0:
                raise SelectionError(sel.key, f"the cell set {sel.name!r} in {source} is empty.")
            return np.asarray(cells, np.int64)
        if sel.name in mesh.node_sets:
            raise SelectionError(
                sel.key,
                f"{sel.name!r} in {source} is a set of nodes (a surface or node set); "
                f"materials need a set of cells ({_available(mesh)}).",
            )
        raise SelectionError(
            sel.key,
            f"there is no set {sel.name!r} in {source} ({_available(mesh)}); use one of "
            "those names or a {box: [...]} selector.",
        )
    if sel.kind == "box":
        n_corner = {"hexahedron": 8, "hexahedron20": 8, "tetra10": 4}[mesh.cell_type]
        centre = mesh.points[mesh.cells[:, :n_corner]].mean(axis=1)
        lo, hi = np.asarray(sel.box[:3]), np.asarray(sel.box[3:])
        tol = _tolerance(sel, _model_size(mesh))
        cells = np.flatnonzero(np.all((centre >= lo - tol) & (centre <= hi + tol), axis=1))
        if cells.size == 0:
            raise SelectionError(
                sel.key,
                f"the selector {sel.text} holds no cell centre; the model spans "
                f"{_extent(mesh)} mm: check the coordinates and their units.",
            )
        return cells.astype(np.int64)
    raise SelectionError(
        sel.key,
        f"a {sel.kind} selector picks nodes, but this role needs cells; give a cell set "
        "name or a {box: [xmin, ymin, zmin, xmax, ymax, zmax]} selector.",
    )
