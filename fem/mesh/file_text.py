"""A mesh file's text checked before meshio reads it, so that errors use the file's words.

meshio reads a well-formed file quickly but reports a malformed one in its own terms
(``KeyError: np.int64(9999)``, ``cannot reshape array of size 128``), maps a gmsh node tag
the file never defines to some other node, and drops the file's element numbers.
:func:`scan_file` reads an Abaqus ``.inp`` or an ASCII gmsh ``.msh`` once and either
raises :class:`~fem.errors.MeshError` naming the line and the file's own node and element
numbers, or returns those numbers (:class:`FileNumbers`) in the order meshio reads them.
Other formats (VTU, binary gmsh) pass through unchecked; their cells are named by index.
"""

from __future__ import annotations

import math
import warnings
from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from fem.errors import MeshError

__all__ = ["FileNumbers", "NotThisFormat", "scan_file"]

#: nodes per element of the Abaqus element types meshio reads
_ABAQUS_NODES: dict[str, int] = {
    **dict.fromkeys(["T2D2", "T2D2H", "T3D2", "T3D2H", "B21", "B21H", "B31", "B31H"], 2),
    **dict.fromkeys(["T2D3", "T2D3H", "T3D3", "T3D3H", "B22", "B22H", "B32", "B32H"], 3),
    **dict.fromkeys(["B33", "B33H", "CPS3", "STRI3", "S3", "S3R", "S3RS", "R3D3"], 3),
    **dict.fromkeys(["CPS4", "CPS4R", "S4", "S4R", "S4RS", "S4RSW", "S4R5", "CAX4P"], 4),
    **dict.fromkeys(["S8R", "S8R5"], 8),
    "S9R5": 9,
    **dict.fromkeys(["STRI65", "CPE6", "C3D6"], 6),
    **dict.fromkeys(["C3D8", "C3D8H", "C3D8I", "C3D8IH", "C3D8R", "C3D8RH"], 8),
    **dict.fromkeys(["C3D20", "C3D20H", "C3D20R", "C3D20RH"], 20),
    **dict.fromkeys(["C3D4", "C3D4H"], 4),
    **dict.fromkeys(["C3D10", "C3D10H", "C3D10I", "C3D10M", "C3D10MH"], 10),
    "C3D15": 15,
}

#: nodes per element of the gmsh element types (gmsh reference manual, MSH format)
_GMSH_NODES: dict[int, int] = {
    1: 2, 2: 3, 3: 4, 4: 4, 5: 8, 6: 6, 7: 5, 8: 3, 9: 6, 10: 9,
    11: 10, 12: 27, 13: 18, 14: 14, 15: 1, 16: 8, 17: 20, 18: 15, 19: 13,
}  # fmt: skip


class NotThisFormat(MeshError):
    """The file does not start as the format says (another format with the same
    extension may still read it: ``.msh`` is gmsh or ANSYS)."""


@dataclass(frozen=True)
class FileNumbers:
    """The file's own numbers: element ids per cell block (meshio's block order), node
    ids in meshio's point order and the line holding each node's coordinates."""

    cell_ids: list[np.ndarray]
    node_ids: np.ndarray
    node_lines: np.ndarray


def scan_file(path: Path, file_format: str, shown: str) -> FileNumbers | None:
    """Check the text of ``path`` (read as ``file_format``); ``None`` when the format
    is not one checked here. Raises MeshError with the line and the file's numbers."""
    try:
        data = path.read_bytes()
    except OSError as exc:
        reason = exc.strerror or type(exc).__name__
        raise MeshError(
            f"cannot read the mesh file {shown} ({reason}); check the path and its permissions."
        ) from None
    if not data.strip():
        raise MeshError(f"the mesh file {shown} is empty; export the mesh again.")
    if file_format == "gmsh" and _gmsh_is_binary(data):
        return None
    if file_format not in ("abaqus", "gmsh"):
        return None
    lines = _text_lines(data, shown)
    if file_format == "abaqus":
        return _AbaqusScan(lines, shown).run()
    return _scan_gmsh(lines, shown)


def _line_of(data: bytes, offset: int) -> int:
    return data.count(b"\n", 0, offset) + 1


def _text_lines(data: bytes, shown: str) -> list[str]:
    nul = data.find(b"\x00")
    if nul >= 0:
        raise MeshError(
            f"line {_line_of(data, nul)} of the mesh file {shown} holds a NUL byte, so the "
            "file is damaged (or binary); export the mesh again as text."
        )
    try:
        text = data.decode("utf-8")
    except UnicodeDecodeError as exc:
        raise MeshError(
            f"line {_line_of(data, exc.start)} of the mesh file {shown} is not text (byte "
            f"0x{data[exc.start]:02x}), so the file is damaged or binary; export the mesh "
            "again as text."
        ) from None
    return text.splitlines()


def _gmsh_is_binary(data: bytes) -> bool:
    head = data[:200].split(b"\n")
    if len(head) < 2 or head[0].strip() != b"$MeshFormat":
        return False
    fields = head[1].split()
    return len(fields) >= 2 and fields[1] == b"1"


def _cut(text: str) -> str:
    text = text.strip()
    return repr(text if len(text) <= 60 else text[:57] + "...")


def _undefined_node_error(shown: str, element: int, line: int, node: int) -> MeshError:
    return MeshError(
        f"node {node} is referenced but not defined: element {element} (line {line} of the "
        f"mesh file {shown}) uses it; add the node or fix the element's node list."
    )


def _duplicate_error(shown: str, what: str, number: int, first: int, second: int) -> MeshError:
    return MeshError(
        f"{what} {number} is defined twice in the mesh file {shown} (lines {first} and "
        f"{second}); give every {what} its own number."
    )


def _bad_coordinate_error(shown: str, node: int, line: int, value: float) -> MeshError:
    return MeshError(
        f"node {node} (line {line} of the mesh file {shown}) has the coordinate {value}; "
        "give every node finite coordinates."
    )


# --------------------------------------------------------------------------- Abaqus


class _AbaqusScan:
    """One pass over an Abaqus input file, keyword block by keyword block (meshio's rules:
    ``**`` comments, ``*KEYWORD, PARAM=VALUE`` lines, comma-separated data lines). Each
    block is read in bulk first; only a block found wrong is read again line by line, to
    name the line."""

    def __init__(self, lines: Sequence[str], shown: str):
        self.lines = lines
        self.shown = shown
        self.node_ids: list[np.ndarray] = []  # per *NODE block
        self.node_lines: list[np.ndarray] = []  # their line numbers
        self.cell_ids: list[np.ndarray] = []  # per *ELEMENT block
        self.cell_lines: list[np.ndarray] = []
        self.aligned = True  # False once a block meshio reads cannot be numbered here

    def run(self) -> FileNumbers | None:
        keyword_at = [
            i
            for i, line in enumerate(self.lines)
            if line.startswith("*") and not line.startswith("**")
        ]
        bounds = list(zip(keyword_at, [*keyword_at[1:], len(self.lines)], strict=False))
        for start, end in bounds:
            head = self.lines[start]
            keyword = head.partition(",")[0].strip().lstrip("*").strip().upper()
            params = _abaqus_params(head)
            if keyword == "NODE":
                self._nodes(start, end)
            elif keyword == "ELEMENT":
                self._elements(start, end, params.get("TYPE", ""))
            elif keyword == "NSET" and "GENERATE" not in params:
                self._node_set(start, end, params.get("NSET", "?"))
            elif keyword == "INCLUDE":
                self.aligned = False  # meshio merges the included file's blocks
        if not self.node_ids and self.aligned:
            raise MeshError(
                f"the mesh file {self.shown} has no *NODE block, so it is not an Abaqus input "
                "file with a mesh; export the mesh as Abaqus .inp (an orphan mesh), or give "
                "the file its real extension."
            )
        if self.node_ids and not self.cell_ids and self.aligned:
            raise MeshError(
                f"the mesh file {self.shown} defines nodes but no *ELEMENT block (it ends at "
                f"line {len(self.lines)}): it looks truncated; export the mesh again."
            )
        if not self.aligned:
            return None
        return FileNumbers(self.cell_ids, _joined(self.node_ids), _joined(self.node_lines))

    def _data_lines(self, start: int, end: int) -> list[tuple[int, str]]:
        return [
            (i + 1, self.lines[i])
            for i in range(start + 1, end)
            if self.lines[i].strip() and not self.lines[i].startswith("**")
        ]

    def _truncated(self, line_no: int) -> str:
        return f"; the file is truncated at line {line_no}" if line_no == len(self.lines) else ""

    def _seen(self, ids: list[np.ndarray], lines: list[np.ndarray]) -> dict[int, int]:
        return dict(zip(_joined(ids).tolist(), _joined(lines).tolist(), strict=True))

    # ---- *NODE

    def _nodes(self, start: int, end: int) -> None:
        data = self._data_lines(start, end)
        table = _comma_table([line for _, line in data], float, 4)
        if table is not None and np.isfinite(table).all():
            ids = table[:, 0]
            if (ids == np.round(ids)).all():
                every = np.concatenate([*self.node_ids, ids.astype(np.int64)])
                if np.unique(every).size == every.size:
                    self.node_ids.append(ids.astype(np.int64))
                    self.node_lines.append(np.array([n for n, _ in data], dtype=np.int64))
                    return
        self._nodes_line_by_line(data)

    def _nodes_line_by_line(self, data: list[tuple[int, str]]) -> None:
        seen = self._seen(self.node_ids, self.node_lines)
        block: dict[int, int] = {}
        for line_no, line in data:
            fields = line.strip().split(",")
            try:
                node = int(fields[0])
                coords = [float(x) for x in fields[1:]]
            except ValueError:
                raise MeshError(
                    f"line {line_no} of the mesh file {self.shown} is not a node line 'id, x, "
                    f"y, z' ({_cut(line)}){self._truncated(line_no)}; fix or export the file "
                    "again."
                ) from None
            if len(coords) != 3:
                raise MeshError(
                    f"node {node} (line {line_no} of the mesh file {self.shown}) has "
                    f"{len(coords)} coordinates, not 3 (x, y, z){self._truncated(line_no)}; fix "
                    "or export the file again."
                )
            if node in seen or node in block:
                first = seen.get(node, block.get(node))
                raise _duplicate_error(self.shown, "node", node, first, line_no)
            for value in coords:
                if not math.isfinite(value):
                    raise _bad_coordinate_error(self.shown, node, line_no, value)
            block[node] = line_no
        self.node_ids.append(np.fromiter(block, dtype=np.int64, count=len(block)))
        self.node_lines.append(np.fromiter(block.values(), dtype=np.int64, count=len(block)))

    # ---- *ELEMENT

    def _elements(self, start: int, end: int, element_type: str) -> None:
        per_element = _ABAQUS_NODES.get(element_type.upper())
        if per_element is None:
            self.aligned = False  # meshio names the unknown type itself
            return
        width = per_element + 1
        data = self._data_lines(start, end)
        table = _comma_table([line for _, line in data], np.int64, width)
        if table is not None:
            every = np.concatenate([*self.cell_ids, table[:, 0]])
            if (
                np.unique(every).size == every.size
                and np.isin(table[:, 1:], _joined(self.node_ids)).all()
            ):
                self.cell_ids.append(table[:, 0].copy())
                self.cell_lines.append(np.array([n for n, _ in data], dtype=np.int64))
                return
        self._elements_line_by_line(data, element_type, per_element)

    def _elements_line_by_line(
        self, data: list[tuple[int, str]], element_type: str, per_element: int
    ) -> None:
        numbers: list[int] = []
        lines_of: list[int] = []
        rows: list[tuple[int, list[int]]] = []
        for line_no, line in data:
            try:
                values = [int(k) for k in line.split(",") if k.strip()]
            except ValueError:
                raise MeshError(
                    f"line {line_no} of the mesh file {self.shown} is not an element line "
                    f"'id, node, node, ...' ({_cut(line)}){self._truncated(line_no)}; fix or "
                    "export the file again."
                ) from None
            numbers += values
            lines_of += [line_no] * len(values)
            rows.append((line_no, values))
        width = per_element + 1
        counts = {len(values) for _, values in rows}
        if len(counts) == 1 and width % counts.pop():  # one element a line, of another size
            line_no, values = rows[0]
            raise MeshError(
                f"element {values[0]} (line {line_no} of the mesh file {self.shown}) lists "
                f"{len(values) - 1} nodes, but the {per_element} nodes of a {element_type} "
                "(its *ELEMENT TYPE) are expected; fix the TYPE or the node lists."
            )
        if len(numbers) % width:
            one_per_line = rows and len(rows[0][1]) == width
            odd = next((r for r in rows if len(r[1]) != width), None) if one_per_line else None
            start_at = len(numbers) // width * width
            line_no, element = odd if odd else (lines_of[start_at], numbers[start_at:])
            if lines_of[-1] == len(self.lines) and line_no == lines_of[-1]:
                raise MeshError(
                    f"the mesh file {self.shown} is truncated at line {line_no} (element "
                    f"{element[0]} there lists {len(element) - 1} of the {per_element} nodes of "
                    f"a {element_type}); export the mesh again."
                )
            raise MeshError(
                f"element {element[0]} (line {line_no} of the mesh file {self.shown}) does not "
                f"list the {per_element} nodes of a {element_type}; fix the element's node list "
                "or its TYPE."
            )
        table = np.asarray(numbers, dtype=np.int64).reshape(-1, width)
        element_lines = np.asarray(lines_of[::width], dtype=np.int64)
        seen = self._seen(self.cell_ids, self.cell_lines)
        for element, line_no in zip(table[:, 0].tolist(), element_lines.tolist(), strict=True):
            if element in seen:
                raise _duplicate_error(self.shown, "element", element, seen[element], line_no)
            seen[element] = line_no
        missing = ~np.isin(table[:, 1:], _joined(self.node_ids))
        if missing.any():
            row, col = np.argwhere(missing)[0]
            raise _undefined_node_error(
                self.shown, int(table[row, 0]), int(element_lines[row]), int(table[row, 1 + col])
            )
        self.cell_ids.append(table[:, 0].copy())
        self.cell_lines.append(element_lines)

    # ---- *NSET

    def _node_set(self, start: int, end: int, name: str) -> None:
        values: list[int] = []
        lines_of: list[int] = []
        for line_no, line in self._data_lines(start, end):
            try:
                row = [int(k) for k in line.split(",") if k.strip()]
            except ValueError:
                return  # a set of set names: meshio reads those itself
            values += row
            lines_of += [line_no] * len(row)
        missing = np.flatnonzero(~np.isin(np.asarray(values, np.int64), _joined(self.node_ids)))
        if missing.size:
            k = int(missing[0])
            raise MeshError(
                f"node {values[k]} is referenced but not defined: the node set {name} (line "
                f"{lines_of[k]} of the mesh file {self.shown}) lists it; remove it from the "
                "set or add the node."
            )


def _joined(arrays: list[np.ndarray]) -> np.ndarray:
    return np.concatenate(arrays) if arrays else np.zeros(0, dtype=np.int64)


def _comma_table(lines: list[str], dtype, width: int) -> np.ndarray | None:
    """``lines`` of exactly ``width`` comma-separated numbers as an (n, width) array, or
    None if any line is otherwise (then the block is read line by line)."""
    if not lines or any(line.count(",") != width - 1 for line in lines):
        return None
    try:  # int() and float() per field, as meshio reads them (an empty field fails)
        values = np.array(",".join(lines).split(","), dtype=dtype)
    except ValueError:
        return None
    return values.reshape(-1, width) if values.size == width * len(lines) else None


def _abaqus_params(head: str) -> dict[str, str]:
    params = {}
    for part in head.split(",")[1:]:
        key, _, value = part.partition("=")
        params[key.strip().upper()] = value.strip()
    return params


# --------------------------------------------------------------------------- gmsh


def _scan_gmsh(lines: Sequence[str], shown: str) -> FileNumbers | None:
    if not lines or lines[0].strip() != "$MeshFormat":
        raise NotThisFormat(
            f"the mesh file {shown} does not start with $MeshFormat, so it is not a gmsh "
            "mesh; export it from gmsh (File > Export, .msh) or give its real extension."
        )
    sections: dict[str, tuple[int, int]] = {}
    marks = [i for i, line in enumerate(lines) if line.startswith("$")]
    k, i = 0, 0  # the next mark, the first line after the last section
    while k < len(marks):
        outside = next((j for j in range(i, marks[k]) if lines[j].strip()), None)
        if outside is not None:
            raise MeshError(
                f"line {outside + 1} of the mesh file {shown} ({_cut(lines[outside])}) lies "
                "outside any $Section ... $EndSection block; fix or export the file again."
            )
        start, name = marks[k], lines[marks[k]].strip()[1:]
        closing = f"$End{name}"
        k = next((m for m in range(k + 1, len(marks)) if lines[marks[m]].strip() == closing), None)
        if k is None:
            raise MeshError(
                f"the mesh file {shown} is truncated at line {len(lines)}: the ${name} "
                f"section of line {start + 1} has no $End{name}; export the mesh again."
            )
        sections.setdefault(name, (start + 1, marks[k]))
        i, k = marks[k] + 1, k + 1
    trailing = next((j for j in range(i, len(lines)) if lines[j].strip()), None)
    if trailing is not None:
        raise MeshError(
            f"line {trailing + 1} of the mesh file {shown} ({_cut(lines[trailing])}) lies "
            "outside any $Section ... $EndSection block; fix or export the file again."
        )
    version = lines[1].split()[0] if len(lines) > 1 and lines[1].split() else "?"
    if not version.startswith("4") or "Nodes" not in sections or "Elements" not in sections:
        return None  # msh 2.2 and files without nodes: meshio's reading decides
    reader = _GmshBlocks(lines, shown)
    nodes = reader.fast_nodes(*sections["Nodes"])
    if nodes is None:
        nodes = reader.nodes(*sections["Nodes"])  # raises, naming the line
    node_ids, node_lines = nodes
    cell_ids = reader.fast_elements(*sections["Elements"], node_ids)
    if cell_ids is None:
        cell_ids = reader.elements(*sections["Elements"], node_ids)
    return FileNumbers(cell_ids, node_ids, node_lines)


def _header_fits(header: list[int], tags: np.ndarray) -> bool:
    """A msh 4 section header (blocks, count, min tag, max tag) counts its tags (the tag
    range is not compared: gmsh may give the model's range for a partial save)."""
    return header[1] == tags.size


def _array(lines: Sequence[str], dtype) -> np.ndarray | None:
    """All numbers of ``lines`` (whitespace-separated), or None if one is not a number."""
    with warnings.catch_warnings():
        warnings.simplefilter("error")  # numpy warns (and stops) at text that is no number
        try:
            return np.fromstring(" ".join(lines), dtype=dtype, sep=" ")
        except (ValueError, DeprecationWarning):
            return None


class _GmshBlocks:
    """The entity blocks of a msh 4.1 ``$Nodes`` and ``$Elements`` section."""

    def __init__(self, lines: Sequence[str], shown: str):
        self.lines = lines
        self.shown = shown

    def _numbers(
        self, index: int, convert, what: str, count: int | None = None, at_least: int = 1
    ) -> list:
        if index >= self.end:
            raise MeshError(
                f"the {self.section} section of the mesh file {self.shown} ends at line "
                f"{self.end + 1} before {what}: a line is missing; export the mesh again."
            )
        line = self.lines[index]
        try:
            values = [convert(v) for v in line.split()]
        except ValueError:
            values = None
        if values is None or len(values) < at_least or (count is not None and len(values) != count):
            raise MeshError(
                f"line {index + 1} of the mesh file {self.shown} should hold {what} but holds "
                f"{_cut(line)}: a line is missing, extra or damaged; export the mesh again."
            )
        return values

    def _header(self, index: int) -> list[int] | None:
        values = _array([self.lines[index]], np.int64) if index < self.end else None
        return None if values is None or values.size != 4 else values.tolist()

    def _at_end(self, at: int) -> bool:
        return all(not line.strip() for line in self.lines[at : self.end])

    def fast_nodes(self, first: int, end: int) -> tuple[np.ndarray, np.ndarray] | None:
        """The node tags in file order and their coordinate lines, or None if anything is
        off (then :meth:`nodes`)."""
        self.section, self.end = "$Nodes", end
        header = self._header(first)
        if header is None:
            return None
        at, tags, lines = first + 1, [], []
        for _ in range(header[0]):
            block = self._header(at)
            if block is None or at + 1 + 2 * block[3] > end:
                return None
            n = block[3]
            block_tags = _array(self.lines[at + 1 : at + 1 + n], np.int64)
            coords = _array(self.lines[at + 1 + n : at + 1 + 2 * n], float)
            if block_tags is None or block_tags.size != n or coords is None:
                return None
            if n and (coords.size % n or coords.size // n < 3):
                return None
            if not np.isfinite(coords).all():
                return None
            tags.append(block_tags)
            lines.append(np.arange(at + n + 2, at + 2 * n + 2, dtype=np.int64))
            at += 1 + 2 * n
        node_ids = _joined(tags)
        if not self._at_end(at) or np.unique(node_ids).size != node_ids.size:
            return None
        if not _header_fits(header, node_ids):
            return None
        return node_ids, _joined(lines)

    def fast_elements(self, first: int, end: int, node_ids: np.ndarray) -> list | None:
        """The element tags per block, or None if anything is off (then :meth:`elements`)."""
        self.section, self.end = "$Elements", end
        header = self._header(first)
        if header is None:
            return None
        at, cell_ids = first + 1, []
        for _ in range(header[0]):
            block = self._header(at)
            if block is None or block[2] not in _GMSH_NODES or at + 1 + block[3] > end:
                return None
            n, width = block[3], _GMSH_NODES[block[2]] + 1
            rows = self.lines[at + 1 : at + 1 + n]
            table = _array(rows, np.int64)
            if table is None or table.size != n * width:
                return None
            if n and len(rows[0].split()) != width:
                return None
            table = table.reshape(n, width)
            if not np.isin(table[:, 1:], node_ids).all():
                return None
            cell_ids.append(table[:, 0])
            at += 1 + n
        every = np.concatenate(cell_ids) if cell_ids else np.zeros(0, np.int64)
        if not self._at_end(at) or np.unique(every).size != every.size:
            return None
        if not _header_fits(header, every):
            return None
        return cell_ids

    def nodes(self, first: int, end: int) -> tuple[np.ndarray, np.ndarray]:
        """Line by line: raises MeshError naming the first line that is off."""
        self.section, self.end = "$Nodes", end
        header = self._numbers(first, int, "the node header (4 numbers)", 4)
        n_blocks = header[0]
        at = first + 1
        tags: list[int] = []
        lines: list[int] = []
        node_line: dict[int, int] = {}
        for _ in range(n_blocks):
            n = self._numbers(at, int, "a node block header (4 numbers)", 4)[3]
            block = [self._numbers(at + 1 + k, int, "a node tag", 1)[0] for k in range(n)]
            for k, tag in enumerate(block):
                line_no = at + n + 2 + k
                what = f"the coordinates x y z of node {tag}"
                coords = self._numbers(at + n + 1 + k, float, what, at_least=3)
                for value in coords[:3]:
                    if not math.isfinite(value):
                        raise _bad_coordinate_error(self.shown, tag, line_no, value)
                if tag in node_line:
                    raise _duplicate_error(self.shown, "node", tag, node_line[tag], at + 2 + k)
                node_line[tag] = at + 2 + k
            tags += block
            lines += range(at + n + 2, at + 2 * n + 2)
            at += 1 + 2 * n
        self._expect_end(at)
        self._expect_header(first, header, np.asarray(tags, dtype=np.int64), "nodes")
        return np.asarray(tags, dtype=np.int64), np.asarray(lines, dtype=np.int64)

    def elements(self, first: int, end: int, node_ids: np.ndarray) -> list[np.ndarray]:
        """Line by line: raises MeshError naming the first line that is off."""
        self.section, self.end = "$Elements", end
        header = self._numbers(first, int, "the element header (4 numbers)", 4)
        n_blocks = header[0]
        at = first + 1
        cell_ids: list[np.ndarray] = []
        element_line: dict[int, int] = {}
        known = node_ids
        for _ in range(n_blocks):
            _, _, gmsh_type, n = self._numbers(at, int, "an element block header (4 numbers)", 4)
            width = _GMSH_NODES.get(gmsh_type)
            what = "an element line (a tag and its nodes)"
            rows = [self._numbers(at + 1 + k, int, what) for k in range(n)]
            for k, row in enumerate(rows):
                if len(row) != (width + 1 if width is not None else len(rows[0])):
                    expected = f"{width}" if width is not None else f"{len(rows[0]) - 1} (as above)"
                    raise MeshError(
                        f"element {row[0]} (line {at + 2 + k} of the mesh file {self.shown}) "
                        f"lists {len(row) - 1} nodes, but its block (line {at + 1}, gmsh element "
                        f"type {gmsh_type}) has {expected} nodes per element; fix the block's "
                        "element type or the element, or export the mesh again."
                    )
            table = np.asarray(rows, dtype=np.int64).reshape(n, -1)
            for k, tag in enumerate(table[:, 0].tolist()):
                if tag in element_line:
                    raise _duplicate_error(
                        self.shown, "element", tag, element_line[tag], at + 2 + k
                    )
                element_line[tag] = at + 2 + k
            missing = ~np.isin(table[:, 1:], known)
            if missing.any():
                row, col = np.argwhere(missing)[0]
                raise _undefined_node_error(
                    self.shown, int(table[row, 0]), at + 2 + int(row), int(table[row, 1 + col])
                )
            cell_ids.append(table[:, 0].copy())
            at += 1 + n
        self._expect_end(at)
        self._expect_header(first, header, np.concatenate(cell_ids or [[]]), "elements")
        return cell_ids

    def _expect_header(self, first: int, header: list[int], tags: np.ndarray, what: str) -> None:
        if not _header_fits(header, tags):
            raise MeshError(
                f"the {self.section} header (line {first + 1} of the mesh file {self.shown}) "
                f"says {header[1]} {what}, but its blocks hold {tags.size}; export the mesh "
                "again."
            )

    def _expect_end(self, at: int) -> None:
        while at < self.end and not self.lines[at].strip():
            at += 1
        if at != self.end:
            raise MeshError(
                f"line {at + 1} of the mesh file {self.shown} ({_cut(self.lines[at])}) follows "
                f"the last block of the {self.section} section: its header counts do not match "
                "its lines; export the mesh again."
            )
