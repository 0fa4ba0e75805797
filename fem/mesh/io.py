"""Meshes from files: any format meshio reads, with the file's named sets.

:func:`read_mesh` turns a gmsh ``.msh``, Abaqus ``.inp``, VTK ``.vtu`` (or any other
meshio format) into a :class:`~fem.mesh.types.Mesh` of one volume cell type, with the
file's named sets converted to node and cell sets:

- gmsh physical groups (``$PhysicalNames`` + the ``gmsh:physical`` element tags): a
  volume group becomes a cell set; a surface, curve or point group becomes the node set
  of its facets' nodes (corner and midside nodes). Unnamed groups are named by their
  tag number (``"3"``).
- Abaqus ``*NSET`` -> node set, ``*ELSET`` -> cell set (of volume elements) or, for an
  element set of surface elements, the node set of their nodes.
- VTU point data / cell data: a 0/1 (or boolean) array ``NAME`` becomes the set
  ``NAME``; an integer array with other values (``gmsh:physical``, ``CellEntityIds``,
  ``material``) gives one set per value, named ``NAME=VALUE``.

Node order: meshio already converts gmsh's order to VTK's (gmsh's ``tetra10`` swaps the
last two edge nodes and its ``hexahedron20`` orders the edges differently); Abaqus
C3D10/C3D20 and VTK share one order. :func:`read_mesh` still checks every midside node
against its edge (a wrong order puts it half an edge away) and the assembly checks
the Jacobians, so a file with another order is an error, not wrong results.

Lower-dimensional cells are dropped after their sets are read, and nodes that no volume
cell uses are removed (node indices are renumbered, sets follow).

:func:`resolve_roles` then turns a case's ``mesh.sets`` (set names or geometric
selectors, see ``docs/meshes-and-rendering.md``) into the sets the model uses: node
sets ``fixed``, ``coupling`` and ``tip``, cell sets ``strip`` and ``base``.
"""

from __future__ import annotations

import contextlib
import io
import os
from collections.abc import Mapping, Sequence
from pathlib import Path
from typing import Any

import numpy as np

from fem.elements import hex20, tet10
from fem.errors import CaseError, MeshError
from fem.mesh.types import Mesh

__all__ = [
    "ELEMENT_CELL_TYPE",
    "ROLES",
    "mesh_from_meshio",
    "read_mesh",
    "resolve_roles",
    "surface_nodes",
]

#: case element -> the meshio volume cell type it needs
ELEMENT_CELL_TYPE: dict[str, str] = {
    "hex8": "hexahedron",
    "hex8i": "hexahedron",
    "hex20": "hexahedron20",
    "tet10": "tetra10",
}

_DESCRIPTION = {
    "hexahedron": "8-node hexahedra",
    "hexahedron20": "20-node hexahedra",
    "hexahedron27": "27-node hexahedra",
    "tetra": "4-node tetrahedra",
    "tetra10": "10-node tetrahedra",
    "wedge": "6-node wedges",
    "wedge15": "15-node wedges",
    "pyramid": "5-node pyramids",
    "pyramid13": "13-node pyramids",
}

_ELEMENTS_FOR = {
    "hexahedron": "hex8 or hex8i",
    "hexahedron20": "hex20",
    "tetra10": "tet10",
}

_FIX_FOR = {
    "hexahedron20": (
        "mesh second order with serendipity elements (gmsh: Mesh.ElementOrder = 2 with "
        "Mesh.SecondOrderIncomplete = 1; Abaqus: C3D20)"
    ),
    "tetra10": "mesh second order (gmsh: Mesh.ElementOrder = 2; Abaqus: C3D10)",
    "hexahedron": "mesh first-order hexahedra (gmsh: recombine; Abaqus: C3D8)",
}

#: corner pairs of the edges behind each midside node, by cell type (VTK order)
_MIDSIDE_EDGES = {"hexahedron20": hex20.EDGES, "tetra10": tet10.EDGES}

#: the faces of each volume cell type: (corner nodes, all face nodes), VTK order
_FACES = {
    "hexahedron": np.array(
        [[0, 3, 2, 1], [4, 5, 6, 7], [0, 1, 5, 4], [2, 3, 7, 6], [0, 4, 7, 3], [1, 2, 6, 5]]
    ),
    "hexahedron20": np.array(
        [
            [0, 3, 2, 1, 11, 10, 9, 8],
            [4, 5, 6, 7, 12, 13, 14, 15],
            [0, 1, 5, 4, 8, 17, 12, 16],
            [2, 3, 7, 6, 10, 19, 14, 18],
            [0, 4, 7, 3, 16, 15, 19, 11],
            [1, 2, 6, 5, 9, 18, 13, 17],
        ]
    ),
    "tetra10": np.array(
        [[0, 2, 1, 6, 5, 4], [0, 1, 3, 4, 8, 7], [1, 2, 3, 5, 9, 8], [0, 3, 2, 7, 9, 6]]
    ),
}
_FACE_CORNERS = {"hexahedron": 4, "hexahedron20": 4, "tetra10": 3}

#: case roles -> what they select
ROLES: dict[str, str] = {
    "fixed": "nodes",
    "coupling": "nodes",
    "tip": "nodes",
    "strip": "cells",
    "base": "cells",
}


# --------------------------------------------------------------------------- reading


def read_mesh(path: str | os.PathLike, element: str, scale: float = 1.0) -> Mesh:
    """Read a mesh file for ``element`` (hex8, hex8i, hex20 or tet10) with its named sets.

    ``scale`` converts the file's coordinates to metres (0.001 for a file in mm).
    Raises :class:`~fem.errors.MeshError` with one sentence for a missing or unreadable
    file, a cell type that does not fit ``element``, or misplaced midside nodes.
    """
    path = Path(path)
    shown = repr(str(path))
    if not path.exists():
        raise MeshError(f"cannot read the mesh file {shown} (no such file); check the path.")
    if path.is_dir():
        raise MeshError(f"cannot read the mesh file {shown} (it is a directory); give a file path.")
    raw = _read_meshio(path, shown)
    return mesh_from_meshio(raw, element, scale=scale, source=str(path))


def _read_meshio(path: Path, shown: str):
    """``meshio`` read without its side effects, failures as one MeshError sentence.

    ``meshio.read`` prints each failed reader's message and calls ``sys.exit`` when no
    reader succeeds (and tries ANSYS before gmsh for ``.msh``), so the readers are
    called one by one here, gmsh first.
    """
    import meshio
    from meshio import _helpers

    formats: list[str] = []
    for k in range(len(path.suffixes)):
        ext = "".join(path.suffixes[k:]).lower()
        formats += meshio.extension_to_filetypes.get(ext, [])
    formats = sorted(dict.fromkeys(formats), key=lambda f: f != "gmsh")
    readers = getattr(_helpers, "reader_map", {})
    formats = [f for f in formats if f in readers]
    if not formats:
        raise MeshError(
            f"cannot read the mesh file {shown} (meshio does not know the extension "
            f"{path.suffix!r}); give a file such as NAME.msh (gmsh), NAME.inp (Abaqus) or "
            "NAME.vtu (VTK)."
        )
    reasons = []
    for fmt in formats:
        try:
            with (
                contextlib.redirect_stdout(io.StringIO()),
                contextlib.redirect_stderr(io.StringIO()),
            ):
                return readers[fmt](str(path))
        except (Exception, SystemExit) as exc:  # readers fail with many types on bad files
            text = _one_line(exc) or "not a valid file of this format"
            reasons.append(f"as {fmt}: {type(exc).__name__}: {text}")
    raise MeshError(
        f"cannot read the mesh file {shown} ({reasons[0]}); the file looks "
        "malformed: re-export it as gmsh .msh, Abaqus .inp or VTK .vtu."
    )


def mesh_from_meshio(raw, element: str, scale: float = 1.0, source: str = "the mesh") -> Mesh:
    """Convert a ``meshio.Mesh`` to a :class:`Mesh` of ``element`` cells with named sets."""
    if element not in ELEMENT_CELL_TYPE:
        raise MeshError(
            f"element {element!r} cannot be read from a mesh file; use one of "
            f"{', '.join(ELEMENT_CELL_TYPE)}."
        )
    want = ELEMENT_CELL_TYPE[element]
    shown = repr(source)
    volume_blocks = [b for b in raw.cells if b.dim == 3 and len(b.data)]
    types = {}
    for b in volume_blocks:
        types[b.type] = types.get(b.type, 0) + len(b.data)
    if not types:
        raise MeshError(
            f"{shown} holds no volume cells (only points, lines or surfaces); mesh the "
            "volume, or export the 3D elements too."
        )
    if want not in types:
        found = ", ".join(f"{n} {_DESCRIPTION.get(t, t)}" for t, n in types.items())
        others = [_ELEMENTS_FOR[t] for t in types if t in _ELEMENTS_FOR]
        hint = (
            f"set mesh.element to {others[0]}"
            if others
            else f"re-mesh with {_DESCRIPTION[want]}: {_FIX_FOR[want]}"
        )
        raise MeshError(
            f"{shown} holds {found}, but mesh.element {element} needs {_DESCRIPTION[want]}; {hint}."
        )
    if len(types) > 1:
        extra = ", ".join(f"{n} {_DESCRIPTION.get(t, t)}" for t, n in types.items() if t != want)
        raise MeshError(
            f"{shown} mixes {_DESCRIPTION[want]} with {extra}; jerkfem needs one cell type: "
            f"re-mesh with {_DESCRIPTION[want]} only."
        )

    points = np.asarray(raw.points, dtype=float)
    if points.ndim != 2 or points.shape[1] not in (2, 3):
        raise MeshError(f"{shown} has points of shape {points.shape}; expected (n, 3).")
    if points.shape[1] == 2:
        points = np.column_stack([points, np.zeros(len(points))])
    points = points * float(scale)
    if not np.all(np.isfinite(points)):
        raise MeshError(f"{shown} has NaN or infinite coordinates; fix the file.")

    block_ids = [i for i, b in enumerate(raw.cells) if b.type == want]
    offsets = {}
    start = 0
    for i in block_ids:
        offsets[i] = start
        start += len(raw.cells[i].data)
    cells = np.vstack([np.asarray(raw.cells[i].data, dtype=np.int64) for i in block_ids])
    if cells.min() < 0 or cells.max() >= len(points):
        raise MeshError(f"{shown} has cells that refer to missing nodes; fix the file.")

    node_members, cell_members = _named_members(raw)
    node_sets_full: dict[str, np.ndarray] = {}
    cell_sets: dict[str, np.ndarray] = {}
    for name, parts in cell_members.items():
        vol = [offsets[b] + np.asarray(idx, np.int64) for b, idx in parts if b in offsets]
        low = [
            np.asarray(raw.cells[b].data, np.int64)[np.asarray(idx, np.int64)].ravel()
            for b, idx in parts
            if b not in offsets and raw.cells[b].dim < 3
        ]
        if vol:
            cell_sets[name] = np.unique(np.concatenate(vol))
        if low:
            node_sets_full[name] = np.unique(np.concatenate(low))
    for name, nodes in node_members.items():
        nodes = np.unique(np.asarray(nodes, np.int64))
        if name in node_sets_full:
            nodes = np.union1d(nodes, node_sets_full[name])
        node_sets_full[name] = nodes

    # keep only the nodes the volume cells use, renumbered in their original order
    used = np.zeros(len(points), dtype=bool)
    used[cells.ravel()] = True
    new_index = np.cumsum(used, dtype=np.int64) - 1
    node_sets = {}
    for name, nodes in node_sets_full.items():
        nodes = nodes[(nodes >= 0) & (nodes < len(points))]
        node_sets[name] = new_index[nodes[used[nodes]]]
    mesh = Mesh(
        points=points[used],
        cells=new_index[cells],
        cell_type=want,
        node_sets=node_sets,
        cell_sets=cell_sets,
    )
    _check_midside_nodes(mesh, shown)
    return mesh


def _one_line(exc: Any) -> str:
    text = " ".join(str(exc).split())
    return text if len(text) <= 160 else text[:157] + "..."


def _named_members(raw) -> tuple[dict[str, Any], dict[str, list[tuple[int, np.ndarray]]]]:
    """Named node sets (name -> node ids) and cell sets (name -> [(block, local ids)])."""
    cell_members: dict[str, list[tuple[int, np.ndarray]]] = {}
    node_members: dict[str, Any] = {}
    for name, per_block in (raw.cell_sets or {}).items():
        if str(name).startswith("gmsh:"):
            continue
        for b, idx in enumerate(per_block):
            if idx is not None and b < len(raw.cells) and len(idx):
                cell_members.setdefault(str(name), []).append((b, np.asarray(idx, np.int64)))
    for name, nodes in (raw.point_sets or {}).items():
        node_members[str(name)] = np.asarray(nodes, np.int64)

    # gmsh physical tags (msh 2.2 has no cell_sets; 4.1 entities may lack names)
    phys = (raw.cell_data or {}).get("gmsh:physical")
    if phys is not None:
        names = {}
        for name, value in (raw.field_data or {}).items():
            value = np.asarray(value).ravel()
            if value.size >= 2:
                names[(int(value[1]), int(value[0]))] = str(name)
        from_gmsh: dict[str, list[tuple[int, np.ndarray]]] = {}
        for b, tags in enumerate(phys):
            tags = np.asarray(tags).ravel()
            if b >= len(raw.cells) or tags.size != len(raw.cells[b].data):
                continue
            dim = raw.cells[b].dim
            for tag in np.unique(tags):
                if tag <= 0:
                    continue
                name = names.get((dim, int(tag)), str(int(tag)))
                from_gmsh.setdefault(name, []).append((b, np.flatnonzero(tags == tag)))
        for name, parts in from_gmsh.items():
            if name not in cell_members:  # meshio's cell_sets know multi-group entities
                cell_members[name] = parts

    # VTU-style data arrays
    for name, data in (raw.point_data or {}).items():
        for set_name, mask in _indicator_sets(str(name), np.asarray(data)):
            if set_name not in node_members:
                node_members[set_name] = np.flatnonzero(mask)
    for name, per_block in (raw.cell_data or {}).items():
        if str(name).startswith("gmsh:") and phys is not None:
            continue
        arrays = [np.asarray(a) for a in per_block]
        if len(arrays) != len(raw.cells):
            continue
        parts_by_set: dict[str, list[tuple[int, np.ndarray]]] = {}
        for b, data in enumerate(arrays):
            for set_name, mask in _indicator_sets(str(name), data):
                parts_by_set.setdefault(set_name, []).append((b, np.flatnonzero(mask)))
        for set_name, parts in parts_by_set.items():
            parts = [(b, idx) for b, idx in parts if idx.size]
            if parts and set_name not in cell_members:
                cell_members[set_name] = parts
    return node_members, cell_members


def _indicator_sets(name: str, data: np.ndarray):
    """Sets from an integer/boolean data array: 0/1 -> NAME; other integers -> NAME=VALUE."""
    data = np.asarray(data)
    if data.ndim == 2 and data.shape[1] == 1:
        data = data[:, 0]
    if data.ndim != 1 or data.size == 0:
        return []
    if data.dtype.kind == "b":
        return [(name, data)]
    if data.dtype.kind not in "iu":
        return []
    values = np.unique(data)
    if values.size <= 2 and set(values.tolist()) <= {0, 1}:
        return [(name, data == 1)]
    if values.size > 256:  # ids of every cell or node, not a set label
        return []
    return [(f"{name}={int(v)}", data == v) for v in values]


def _check_midside_nodes(mesh: Mesh, shown: str) -> None:
    """Midside nodes must sit near the middle of their edge (catches a wrong node order)."""
    edges = _MIDSIDE_EDGES.get(mesh.cell_type)
    if edges is None:
        return
    p = mesh.points
    ends = mesh.cells[:, edges]  # (n, e, 2)
    a, b = p[ends[..., 0]], p[ends[..., 1]]
    mid = p[mesh.cells[:, mesh.cells.shape[1] - len(edges) :]]  # (n, e, 3)
    length = np.linalg.norm(b - a, axis=-1)
    off = np.linalg.norm(mid - 0.5 * (a + b), axis=-1) / np.maximum(length, 1e-300)
    bad = np.flatnonzero((off > 0.35).any(axis=1) | (length <= 0.0).any(axis=1))
    if bad.size:
        raise MeshError(
            f"{shown}: {bad.size} of {mesh.n_cells} cells have midside nodes away from the "
            f"middle of their edges (cell ids {', '.join(map(str, bad[:5].tolist()))}"
            f"{' ...' if bad.size > 5 else ''}), so the file's node order is not VTK's; "
            "export it from gmsh or as Abaqus C3D10/C3D20."
        )


# --------------------------------------------------------------------------- surfaces


def surface_nodes(mesh: Mesh) -> np.ndarray:
    """Sorted indices of the nodes on the boundary (faces used by one cell only),
    including the midside nodes of quadratic cells."""
    faces = _FACES[mesh.cell_type]
    nc = _FACE_CORNERS[mesh.cell_type]
    all_faces = mesh.cells[:, faces].reshape(-1, faces.shape[1])
    key = np.sort(all_faces[:, :nc], axis=1)
    _, inverse, counts = np.unique(key, axis=0, return_inverse=True, return_counts=True)
    outer = counts[inverse.ravel()] == 1
    return np.unique(all_faces[outer].ravel()).astype(np.int64)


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
    ``strip`` to every cell not in ``base``. Raises :class:`~fem.errors.CaseError`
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
        node_sets["coupling"] = surface_nodes(mesh)
    if "strip" in cell_sets and "base" in cell_sets:
        both = np.intersect1d(cell_sets["strip"], cell_sets["base"])
        if both.size:
            raise CaseError(
                "mesh.sets.base",
                f"{both.size} cells are in both mesh.sets.strip and mesh.sets.base; "
                "give each cell one material.",
            )
    elif "strip" not in cell_sets:
        base = cell_sets.get("base", np.zeros(0, np.int64))
        cell_sets["strip"] = np.setdiff1d(np.arange(mesh.n_cells, dtype=np.int64), base)
    return Mesh(
        points=mesh.points,
        cells=mesh.cells,
        cell_type=mesh.cell_type,
        node_sets=node_sets,
        cell_sets=cell_sets,
    )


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
            raise CaseError(
                sel.key,
                f"there is no set {sel.name!r} in {source} ({_available(mesh)}); use one of "
                "those names or a selector such as {plane: 'x = 0'}.",
            )
        if nodes.size == 0:
            raise CaseError(sel.key, f"the set {sel.name!r} in {source} has no nodes.")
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
            raise CaseError(
                sel.key,
                f"the nearest node to {sel.text} is {_mm(d[k])} mm away, more than a tenth "
                f"of the model (which spans {_extent(mesh)} mm); check the point and its units.",
            )
        nodes = np.array([k])
    else:  # pragma: no cover - the case parser only makes the kinds above
        raise CaseError(sel.key, f"unknown selector kind {sel.kind!r}.")
    if nodes.size == 0:
        raise CaseError(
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
                raise CaseError(sel.key, f"the cell set {sel.name!r} in {source} is empty.")
            return np.asarray(cells, np.int64)
        if sel.name in mesh.node_sets:
            raise CaseError(
                sel.key,
                f"{sel.name!r} in {source} is a set of nodes (a surface or node set); "
                f"materials need a set of cells ({_available(mesh)}).",
            )
        raise CaseError(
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
            raise CaseError(
                sel.key,
                f"the selector {sel.text} holds no cell centre; the model spans "
                f"{_extent(mesh)} mm: check the coordinates and their units.",
            )
        return cells.astype(np.int64)
    raise CaseError(
        sel.key,
        f"a {sel.kind} selector picks nodes, but this role needs cells; give a cell set "
        "name or a {box: [xmin, ymin, zmin, xmax, ymax, zmax]} selector.",
    )
