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

Before meshio reads an Abaqus or ASCII gmsh file, :mod:`fem.mesh.file_text` checks its
text (empty, truncated, NUL bytes, undefined or duplicate numbers) and keeps the file's
element numbers, which the mesh carries as ``Mesh.cell_ids`` for every later message.

Node order: meshio already converts gmsh's order to VTK's (gmsh's ``tetra10`` swaps the
last two edge nodes and its ``hexahedron20`` orders the edges differently); Abaqus
C3D10/C3D20 and VTK share one order. :func:`read_mesh` still checks every midside node
against its edge (a wrong order puts it half an edge away) and the assembly checks
the Jacobians, so a file with another order is an error, not wrong results.

Lower-dimensional cells are dropped after their sets are read, and nodes that no volume
cell uses are removed (node indices are renumbered, sets follow). Every failure is a
:class:`~fem.errors.MeshError` of one sentence naming the file; the caller that knows
the case adds the case key (``mesh.file``, or ``mesh.element`` for
:class:`CellTypeError`).
"""

from __future__ import annotations

import contextlib
import io
import os
from pathlib import Path
from typing import Any

import numpy as np

from fem.elements import ELEMENTS, hex20, tet10
from fem.errors import MeshError
from fem.mesh.file_text import FileNumbers, NotThisFormat, scan_file
from fem.mesh.quality import name_cells
from fem.mesh.types import Mesh

__all__ = [
    "ELEMENT_CELL_TYPE",
    "CellTypeError",
    "mesh_from_meshio",
    "read_mesh",
]

#: the largest coordinate (m) a part may have: beyond it the file's numbers or unit are off
MAX_COORDINATE_M = 1e3


class CellTypeError(MeshError):
    """The file's cells do not fit the element the case asks for (``mesh.element``)."""


#: case element -> the meshio volume cell type it needs
ELEMENT_CELL_TYPE: dict[str, str] = {
    name: facts.cell_type for name, facts in ELEMENTS.items() if facts.importable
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

# --------------------------------------------------------------------------- reading


def read_mesh(path: str | os.PathLike, element: str, scale: float = 1.0) -> Mesh:
    """Read a mesh file for ``element`` (hex8, hex8i, hex20 or tet10) with its named sets.

    ``scale`` converts the file's coordinates to metres (0.001 for a file in mm).
    Raises :class:`~fem.errors.MeshError` with one sentence for a missing, unreadable or
    malformed file, a cell type that does not fit ``element`` (:class:`CellTypeError`),
    impossible coordinates or misplaced midside nodes.
    """
    path = Path(path)
    shown = repr(str(path))
    if not path.exists():
        raise MeshError(f"cannot read the mesh file {shown} (no such file); check the path.")
    if path.is_dir():
        raise MeshError(f"cannot read the mesh file {shown} (it is a directory); give a file path.")
    formats = _formats(path, shown)
    try:
        numbers = scan_file(path, formats[0], shown)
    except NotThisFormat as not_first:
        if len(formats) == 1:
            raise
        try:  # e.g. an ANSYS .msh: the extension's other readers decide
            raw = _read_meshio(path, formats[1:], shown)
        except MeshError:
            raise not_first from None
        return mesh_from_meshio(raw, element, scale=scale, source=str(path))
    raw = _read_meshio(path, formats, shown)
    return mesh_from_meshio(raw, element, scale=scale, source=str(path), numbers=numbers)


def _formats(path: Path, shown: str) -> list[str]:
    """meshio's formats for the file's extension, gmsh first for ``.msh`` (meshio would
    try ANSYS first)."""
    import meshio

    formats: list[str] = []
    for k in range(len(path.suffixes)):
        ext = "".join(path.suffixes[k:]).lower()
        formats += meshio.extension_to_filetypes.get(ext, [])
    if not formats:
        raise MeshError(
            f"cannot read the mesh file {shown} (meshio does not know the extension "
            f"{path.suffix!r}); give a file such as NAME.msh (gmsh), NAME.inp (Abaqus) or "
            "NAME.vtu (VTK)."
        )
    return sorted(dict.fromkeys(formats), key=lambda f: f != "gmsh")


def _read_meshio(path: Path, formats: list[str], shown: str):
    """``meshio.read`` in each format in turn, its printing silenced, its failures as one
    MeshError sentence (meshio prints a reader's ReadError and exits when none succeeds)."""
    import meshio

    reasons = []
    for fmt in formats:
        printed = io.StringIO()
        try:
            with contextlib.redirect_stdout(printed), contextlib.redirect_stderr(io.StringIO()):
                return meshio.read(path, file_format=fmt)
        except (Exception, SystemExit) as exc:  # readers fail with many types on bad files
            said = printed.getvalue().splitlines()
            text = (said[0] if said and isinstance(exc, SystemExit) else _one_line(exc)) or (
                "not a valid file of this format"
            )
            reasons.append(f"as {fmt}: {_one_line(text)}")
    raise MeshError(
        f"cannot read the mesh file {shown} ({reasons[0]}); the file looks "
        "malformed: re-export it as gmsh .msh, Abaqus .inp or VTK .vtu."
    )


def mesh_from_meshio(
    raw,
    element: str,
    scale: float = 1.0,
    source: str = "the mesh",
    numbers: FileNumbers | None = None,
) -> Mesh:
    """Convert a ``meshio.Mesh`` to a :class:`Mesh` of ``element`` cells with named sets.

    ``numbers`` (from :func:`fem.mesh.file_text.scan_file`) gives the file's node and
    element numbers for messages and ``Mesh.cell_ids``; without them cells are named by
    their 0-based index.
    """
    if element not in ELEMENT_CELL_TYPE:
        raise CellTypeError(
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
        raise CellTypeError(
            f"{shown} holds {found}, but mesh.element {element} needs {_DESCRIPTION[want]}; {hint}."
        )
    if len(types) > 1:
        extra = ", ".join(f"{n} {_DESCRIPTION.get(t, t)}" for t, n in types.items() if t != want)
        raise CellTypeError(
            f"{shown} mixes {_DESCRIPTION[want]} with {extra}; jerkfem needs one cell type: "
            f"re-mesh with {_DESCRIPTION[want]} only."
        )

    points = np.asarray(raw.points, dtype=float)
    if points.ndim != 2 or points.shape[1] not in (2, 3):
        raise MeshError(f"{shown} has points of shape {points.shape}; expected (n, 3).")
    if points.shape[1] == 2:
        points = np.column_stack([points, np.zeros(len(points))])
    _check_coordinates(points, float(scale), _aligned_nodes(numbers, len(points)), shown)
    points = points * float(scale)

    block_ids = [i for i, b in enumerate(raw.cells) if b.type == want]
    offsets = {}
    start = 0
    for i in block_ids:
        offsets[i] = start
        start += len(raw.cells[i].data)
    cells = np.vstack([np.asarray(raw.cells[i].data, dtype=np.int64) for i in block_ids])
    if cells.min() < 0 or cells.max() >= len(points):
        raise MeshError(
            f"{shown} has cells that refer to nodes the file does not define; fix the file."
        )
    cell_ids = _aligned_cell_ids(numbers, raw, block_ids)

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
        cell_ids=cell_ids,
    )
    _check_midside_nodes(mesh, shown)
    return mesh


def _aligned_cell_ids(numbers: FileNumbers | None, raw, block_ids: list[int]) -> np.ndarray | None:
    """The file's numbers of the volume cells, or None when they cannot be matched to
    meshio's blocks."""
    if numbers is None or len(numbers.cell_ids) != len(raw.cells):
        return None
    if any(len(ids) != len(b.data) for ids, b in zip(numbers.cell_ids, raw.cells, strict=True)):
        return None
    return np.concatenate([numbers.cell_ids[i] for i in block_ids]).astype(np.int64)


def _aligned_nodes(numbers: FileNumbers | None, n_points: int) -> FileNumbers | None:
    return numbers if numbers is not None and numbers.node_ids.size == n_points else None


def _check_coordinates(
    points: np.ndarray, scale: float, numbers: FileNumbers | None, shown: str
) -> None:
    """Finite coordinates within MAX_COORDINATE_M of the origin (in metres)."""
    with np.errstate(over="ignore", invalid="ignore"):
        metres = np.abs(points) * scale
    finite = np.isfinite(points).all(axis=1)
    far = ~(metres <= MAX_COORDINATE_M).all(axis=1)
    bad = np.flatnonzero(~finite | far)
    if not bad.size:
        return
    k = int(bad[0])
    node = (
        f"node {numbers.node_ids[k]} (line {numbers.node_lines[k]} of the mesh file {shown})"
        if numbers is not None
        else f"the node of index {k} in {shown}"
    )
    value = points[k][np.argmax(~np.isfinite(points[k]) | (metres[k] > MAX_COORDINATE_M))]
    if not finite[k]:
        raise MeshError(f"{node} has the coordinate {value}; give every node finite coordinates.")
    raise MeshError(
        f"{node} has the coordinate {value:g}, more than {MAX_COORDINATE_M:g} m from the origin "
        f"with mesh.unit {scale:g} m; check the file's numbers and mesh.unit."
    )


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
    """Midside nodes must sit near the middle of their edge (catches a wrong node order);
    an edge of zero length is a degenerate cell, named as such."""
    edges = _MIDSIDE_EDGES.get(mesh.cell_type)
    if edges is None:
        return
    p = mesh.points
    ends = mesh.cells[:, edges]  # (n, e, 2)
    a, b = p[ends[..., 0]], p[ends[..., 1]]
    mid = p[mesh.cells[:, mesh.cells.shape[1] - len(edges) :]]  # (n, e, 3)
    length = np.linalg.norm(b - a, axis=-1)
    collapsed = np.flatnonzero((length <= 0.0).any(axis=1))
    if collapsed.size:
        raise MeshError(
            f"{shown}: {collapsed.size} of {mesh.n_cells} cells are degenerate (two corners "
            f"at one point; {name_cells(mesh, collapsed)}); remesh them or fix their nodes."
        )
    off = np.linalg.norm(mid - 0.5 * (a + b), axis=-1) / length
    bad = np.flatnonzero((off > 0.35).any(axis=1))
    if bad.size:
        raise MeshError(
            f"{shown}: {bad.size} of {mesh.n_cells} cells have midside nodes away from the "
            f"middle of their edges ({name_cells(mesh, bad)}), so the file's node order is "
            "not VTK's; export it from gmsh or as Abaqus C3D10/C3D20."
        )
