"""Broken mesh files get one sentence in the user's words: exit 2, one line, the file's own
line, node and element numbers, no traceback and no numpy RuntimeWarning.

The corpus is made from the shipped meshes (meshes/l35-hex20.inp, l35-hex20.msh,
l35-tet10.msh) by one corruption each: truncated, a node line deleted, an undefined or
duplicate number, a NUL byte, empty, binary garbage, a wrong element type, a scrambled
node order, a zero-volume or inverted cell, huge or NaN coordinates.
"""

from __future__ import annotations

import re
from collections.abc import Callable
from pathlib import Path

import numpy as np
import pytest
import yaml

from fem.assembly import assemble
from fem.cli import main
from fem.errors import MeshError
from fem.material import IsotropicMaterial
from fem.mesh import Mesh
from fem.mesh.read import read_mesh

ROOT = Path(__file__).resolve().parents[1]
MESHES = ROOT / "meshes"
CASES = ROOT / "cases"
SOURCES = {
    "inp": ("l35-hex20.inp", "l35-abaqus.yaml"),
    "msh": ("l35-hex20.msh", "l35-gmsh-hex.yaml"),
    "tet": ("l35-tet10.msh", "l35-gmsh-tet.yaml"),
}

#: node positions of an inverted (mirrored) cell, in each file's own node order
MIRROR = {
    "inp": [4, 5, 6, 7, 0, 1, 2, 3, 12, 13, 14, 15, 8, 9, 10, 11, 16, 17, 18, 19],  # VTK
    "msh": [4, 5, 6, 7, 0, 1, 2, 3, 16, 17, 10, 18, 12, 19, 14, 15, 8, 9, 11, 13],  # gmsh
    "tet": [0, 2, 1, 3, 6, 5, 4, 7, 9, 8],  # gmsh tetra10
}


# --------------------------------------------------------------------------- locating


def _first_element(kind: str, lines: list[str]) -> int:
    """Index of the first volume element line."""
    if kind == "inp":
        return next(i for i, line in enumerate(lines) if line.startswith("*ELEMENT")) + 1
    gmsh_type = "11" if kind == "tet" else "17"
    start = lines.index("$Elements")
    return next(
        i + 1
        for i in range(start, len(lines))
        if lines[i].split()[:1] == ["3"] and lines[i].split()[2:3] == [gmsh_type]
    )


def _first_node(kind: str, lines: list[str]) -> int:
    """Index of the first node line holding coordinates."""
    if kind == "inp":
        return lines.index("*NODE") + 1
    header = lines.index("$Nodes") + 2
    return header + 1 + int(lines[header].split()[3])


def _fields(kind: str, line: str) -> list[str]:
    return line.split(",") if kind == "inp" else line.split()


def _join(kind: str, fields: list[str]) -> str:
    return ",".join(fields) if kind == "inp" else " ".join(fields)


def _edit_element(kind: str, lines: list[str], change: Callable[[list[str]], list[str]]):
    i = _first_element(kind, lines)
    fields = _fields(kind, lines[i])
    lines[i] = _join(kind, [fields[0], *change(fields[1:])])
    return lines, i


def _edit_node(kind: str, lines: list[str], value: str):
    i = _first_node(kind, lines)
    fields = _fields(kind, lines[i])
    column = 1 if kind == "inp" else 0
    fields[column] = value
    lines[i] = _join(kind, fields)
    return lines, i


def _element_id(kind: str, lines: list[str]) -> str:
    return _fields(kind, lines[_first_element(kind, lines)])[0].strip()


# --------------------------------------------------------------------------- corpus


def _corrupt(kind: str, corruption: str) -> tuple[bytes, list[str]]:
    """The corrupted file's bytes and the fragments its message must hold."""
    text = (MESHES / SOURCES[kind][0]).read_text()
    lines = text.splitlines()
    element = _element_id(kind, lines)
    first = _first_element(kind, lines)
    if corruption == "truncated":
        cut = len(text) * 2 // 3
        cut = text.index("\n", cut) + 5  # a few characters into the next line
        n_lines = text[:cut].count("\n") + 1
        return text[:cut].encode(), [f"truncated at line {n_lines}"]
    if corruption == "node line deleted":
        i = _first_node(kind, lines)
        if kind == "inp":  # delete the line of the first element's first node
            used = lines[first].split(",")[1]
            k = next(j for j, line in enumerate(lines) if line.startswith(f"{used},"))
            del lines[k]
            return _text(lines), [
                f"node {used} is referenced but not defined",
                f"element {element}",
            ]
        del lines[i - 1]  # the last tag line of the first block: its first coordinate follows
        return _text(lines), [f"line {i}", "a line is missing"]
    if corruption == "undefined node":
        lines, i = _edit_element(kind, lines, lambda nodes: ["99999", *nodes[1:]])
        return _text(lines), [
            "node 99999 is referenced but not defined",
            f"element {element} (line {i + 1}",
        ]
    if corruption == "duplicate node":
        i = _first_node(kind, lines)
        if kind == "inp":
            lines.insert(i + 1, lines[i])
            node = lines[i].split(",")[0]
            return _text(lines), [f"node {node} is defined twice", f"lines {i + 1} and {i + 2}"]
        header = lines.index("$Nodes") + 2  # the first node block with two nodes or more
        while int(lines[header].split()[3]) < 2:
            header += 1 + 2 * int(lines[header].split()[3])
        lines[header + 2] = lines[header + 1]
        node = lines[header + 1]
        return _text(lines), [
            f"node {node} is defined twice",
            f"lines {header + 2} and {header + 3}",
        ]
    if corruption == "duplicate element":
        second = _fields(kind, lines[first + 1])
        lines[first + 1] = _join(kind, [_fields(kind, lines[first])[0], *second[1:]])
        return _text(lines), [f"element {element} is defined twice", f"lines {first + 1} and"]
    if corruption == "NUL byte":
        lines[first] = lines[first][:5] + "\0" + lines[first][5:]
        return _text(lines), [f"line {first + 1}", "NUL byte"]
    if corruption == "empty":
        return b"", ["is empty"]
    if corruption == "binary garbage":
        return np.random.default_rng(7).bytes(4096), ["line ", "damaged"]
    if corruption == "wrong element type":
        if kind == "inp":
            lines[first - 1] = "*ELEMENT, TYPE=C3D8"
            return _text(lines), [f"element {element} (line {first + 1}", "8 nodes of a C3D8"]
        header = lines[first - 1].split()
        lines[first - 1] = " ".join([*header[:2], "5", header[3]])  # 8-node hexahedra
        return _text(lines), [f"element {element} (line {first + 1}", "type 5) has 8 nodes"]
    if corruption == "scrambled node order":
        mid = 8 if kind != "tet" else 4
        swap = [mid + 1, mid] if kind != "tet" else [mid + 2, mid + 1, mid]
        lines, _ = _edit_element(
            kind, lines, lambda n: [*n[:mid], *[n[k] for k in swap], *n[mid + len(swap) :]]
        )
        return _text(lines), ["midside nodes", f"element {element} of the file"]
    if corruption == "zero-volume cell":
        lines, _ = _edit_element(kind, lines, lambda n: [n[0], n[0], *n[2:]])
        return _text(lines), ["degenerate", f"element {element} of the file"]
    if corruption == "inverted cell":
        lines, _ = _edit_element(kind, lines, lambda n: [n[k] for k in MIRROR[kind]])
        return _text(lines), ["non-positive Jacobian", f"element {element} of the file"]
    if corruption == "huge coordinates":
        lines, i = _edit_node(kind, lines, "1e30")
        return _text(lines), ["coordinate 1e+30", f"(line {i + 1} of the mesh file", "mesh.unit"]
    if corruption == "NaN coordinates":
        lines, i = _edit_node(kind, lines, "nan")
        return _text(lines), ["coordinate nan", f"line {i + 1}"]
    raise AssertionError(corruption)


def _text(lines: list[str]) -> bytes:
    return ("\n".join(lines) + "\n").encode()


CORRUPTIONS = [
    "truncated", "node line deleted", "undefined node", "duplicate node",
    "duplicate element", "NUL byte", "empty", "binary garbage", "wrong element type",
    "scrambled node order", "zero-volume cell", "inverted cell", "huge coordinates",
    "NaN coordinates",
]  # fmt: skip


def _case(tmp_path: Path, kind: str, mesh_bytes: bytes, **mesh_changes) -> Path:
    name, case_name = SOURCES[kind]
    mesh_file = tmp_path / f"broken{Path(name).suffix}"
    mesh_file.write_bytes(mesh_bytes)
    raw = yaml.safe_load((CASES / case_name).read_text())
    raw["mesh"]["file"] = str(mesh_file)
    raw["mesh"].update(mesh_changes)
    case = tmp_path / "case.yaml"
    case.write_text(yaml.safe_dump(raw))
    return case


def _one_sentence(capsys, argv: list[str]) -> str:
    assert main(argv) == 2
    captured = capsys.readouterr()
    lines = captured.err.strip().splitlines()  # run's progress lines, then the error
    errors = [line for line in lines if not line.startswith(("jerkfem ", "  "))]
    assert len(errors) == 1 and errors[0] == lines[-1], captured.err
    assert "Traceback" not in captured.err and "Warning" not in captured.err
    return lines[-1]


@pytest.mark.filterwarnings("error::RuntimeWarning")
@pytest.mark.parametrize("corruption", CORRUPTIONS)
@pytest.mark.parametrize("kind", list(SOURCES))
def test_a_broken_mesh_file_is_one_sentence_in_the_files_words(
    tmp_path, capsys, kind, corruption
) -> None:
    data, fragments = _corrupt(kind, corruption)
    case = _case(tmp_path, kind, data)
    line = _one_sentence(capsys, ["run", str(case), "--out", str(tmp_path / "out")])
    assert line.startswith("error: mesh.file: "), line
    assert "broken." in line  # the file is named
    for fragment in fragments:
        assert fragment in line, (fragment, line)
    assert not re.search(r"np\.int64|reshape|KeyError|byte offset", line), line


@pytest.mark.parametrize("kind", list(SOURCES))
def test_a_cell_type_that_does_not_fit_mesh_element_names_mesh_element(
    tmp_path, capsys, kind
) -> None:
    element = "hex20" if kind == "tet" else "tet10"
    case = _case(tmp_path, kind, (MESHES / SOURCES[kind][0]).read_bytes(), element=element)
    line = _one_sentence(capsys, ["check", str(case)])
    assert line.startswith("error: mesh.element: ") and "set mesh.element to" in line, line


def test_a_missing_set_lists_the_sets_the_file_has(tmp_path, capsys) -> None:
    raw = (MESHES / SOURCES["inp"][0]).read_bytes()
    case = _case(tmp_path, "inp", raw, sets={"fixed": "BOTTOM", "tip": "TIP"})
    line = _one_sentence(capsys, ["check", str(case)])
    assert line.startswith("error: mesh.sets.fixed: there is no set 'BOTTOM'"), line
    assert "FIXED, TIP, TOP" in line and "BASE, STRIP" in line and "broken.inp" in line


def test_an_unknown_extension_is_one_sentence(tmp_path, capsys) -> None:
    case = _case(tmp_path, "inp", b"x")
    raw = yaml.safe_load(case.read_text())
    raw["mesh"]["file"] = str(tmp_path / "mesh.obj2")
    (tmp_path / "mesh.obj2").write_text("x")
    case.write_text(yaml.safe_dump(raw))
    line = _one_sentence(capsys, ["check", str(case)])
    assert "does not know the extension '.obj2'" in line, line


# --------------------------------------------------------------------------- hex8i


def _hex8_inp(tmp_path: Path) -> Path:
    """The shipped C3D20 file as C3D8 (corners only)."""
    lines = (MESHES / "l35-hex20.inp").read_text().splitlines()
    first = lines.index("*ELEMENT, TYPE=C3D20")
    lines[first] = "*ELEMENT, TYPE=C3D8"
    end = next(i for i in range(first + 1, len(lines)) if lines[i].startswith("*"))
    for i in range(first + 1, end):
        lines[i] = ",".join(lines[i].split(",")[:9])
    path = tmp_path / "hex8.inp"
    path.write_text("\n".join(lines) + "\n")
    return path


@pytest.mark.filterwarnings("error::RuntimeWarning")
@pytest.mark.parametrize("collapse", ["flat", "point", "line"])
@pytest.mark.parametrize("element", ["hex8", "hex8i"])
def test_a_degenerate_cell_is_refused_before_any_element_kernel(
    tmp_path, element, collapse
) -> None:
    """On main, a cell collapsed to a point or a line made the hex8i kernel fail inside
    numba (SystemError); the det J check runs before every kernel now."""
    steel = IsotropicMaterial(195e9, 0.27, 7969.0)
    good = read_mesh(_hex8_inp(tmp_path), element, scale=1e-3)
    assert good.cell_ids is not None and good.cell_ids[:3].tolist() == [1, 2, 3]
    K, _ = assemble(good, element, [steel])
    assert K.nnz > 0
    cells = good.cells.copy()
    corners = cells[2].copy()  # element 3
    cells[2] = {
        "flat": [*corners[:4], *corners[:4]],  # its top face on its bottom face
        "point": [corners[0]] * 8,
        "line": [corners[0], corners[1], corners[1], corners[0]] * 2,
    }[collapse]
    flat = Mesh(points=good.points, cells=cells, cell_type=good.cell_type, cell_ids=good.cell_ids)
    with pytest.raises(MeshError, match=r"1 cell\(s\) have a non-positive Jacobian.*element 3 of"):
        assemble(flat, element, [steel])


def test_a_flat_cell_of_a_hex8i_file_is_one_sentence_naming_the_file(tmp_path, capsys) -> None:
    lines = _hex8_inp(tmp_path).read_text().splitlines()
    k = lines.index("*ELEMENT, TYPE=C3D8") + 400
    fields = lines[k].split(",")
    lines[k] = ",".join([*fields[:5], *fields[1:5]])  # its top face on its bottom face
    data = ("\n".join(lines) + "\n").encode()
    case = _case(tmp_path, "inp", data, element="hex8i")
    line = _one_sentence(capsys, ["run", str(case), "--out", str(tmp_path / "out")])
    assert line.startswith("error: mesh.file: ") and "broken.inp" in line, line
    assert "non-positive Jacobian" in line and f"element {fields[0]} of the file" in line, line


def test_a_generated_mesh_names_cells_by_index() -> None:
    from fem.mesh.grid import box_mesh

    mesh = box_mesh(2.0, 1.0, 1.0, 2, 1, 1, "hexahedron")
    points = mesh.points.copy()
    points[mesh.cells[1]] = points[mesh.cells[1, 0]]  # cell 1 collapsed to a point
    flat = type(mesh)(points=points, cells=mesh.cells, cell_type=mesh.cell_type)
    with pytest.raises(MeshError, match=r"1 cell\(s\) have a non-positive Jacobian.*cell ids 1;"):
        assemble(flat, "hex8i", [IsotropicMaterial(1.0, 0.3, 1.0)])


def _inp_lines() -> list[str]:
    return (MESHES / "l35-hex20.inp").read_text().splitlines()


def _nset_with_undefined_node() -> str:
    lines = _inp_lines()
    k = lines.index("*NSET, NSET=TOP") + 1
    lines[k] = "99999," + lines[k]
    return "\n".join(lines) + "\n"


@pytest.mark.filterwarnings("error::RuntimeWarning")
@pytest.mark.parametrize(
    ("text", "fragments"),
    [
        ((MESHES / "l35-hex20.inp").read_text()[:3000],
         ["line 167", "is not a node line 'id, x, y, z'", "truncated at line 167"]),
        ("\n".join(_inp_lines()[:2000]) + "\n", ["defines nodes but no *ELEMENT block",
                                                  "line 2000", "truncated"]),
        (_nset_with_undefined_node(), ["node 99999 is referenced but not defined",
                                       "the node set TOP (line 12753"]),
        ("*HEADING\n\n  \n", ["has no *NODE block", "not an Abaqus input file"]),
        ((MESHES / "l35-hex20.msh").read_text(), ["has no *NODE block"]),
        ("\n\n   \n", ["is empty"]),
    ],
)  # fmt: skip
def test_more_broken_abaqus_files(tmp_path, text, fragments) -> None:
    path = tmp_path / "broken.inp"
    path.write_text(text)
    with pytest.raises(MeshError) as info:
        read_mesh(path, "hex20", scale=1e-3)
    message = str(info.value)
    assert "broken.inp" in message and "\n" not in message
    for fragment in fragments:
        assert fragment in message, (fragment, message)


def test_cell_ids_are_the_files_element_numbers() -> None:
    inp = read_mesh(MESHES / "l35-hex20.inp", "hex20", scale=1e-3)
    msh = read_mesh(MESHES / "l35-hex20.msh", "hex20", scale=1e-3)
    assert inp.cell_ids.tolist() == list(range(1, 1801))
    lines = (MESHES / "l35-hex20.msh").read_text().splitlines()
    first = _first_element("msh", lines)
    assert msh.cell_ids[0] == int(lines[first].split()[0]) == 821
    assert np.unique(msh.cell_ids).size == msh.n_cells


def test_abaqus_elements_continued_on_a_second_line_read_the_same(tmp_path) -> None:
    """Abaqus writes at most 16 numbers a line: C3D20 elements continue on the next."""
    lines = _inp_lines()
    first = lines.index("*ELEMENT, TYPE=C3D20") + 1
    end = next(i for i in range(first, len(lines)) if lines[i].startswith("*"))
    split = []
    for line in lines[first:end]:
        fields = line.split(",")
        split += [",".join(fields[:16]) + ",", ",".join(fields[16:])]
    path = tmp_path / "continued.inp"
    path.write_text("\n".join([*lines[:first], *split, *lines[end:]]) + "\n")
    continued = read_mesh(path, "hex20", scale=1e-3)
    shipped = read_mesh(MESHES / "l35-hex20.inp", "hex20", scale=1e-3)
    assert np.array_equal(continued.cells, shipped.cells)
    assert np.array_equal(continued.cell_ids, shipped.cell_ids)
    lines_of_element_3 = split[4:6]
    split[5] = lines_of_element_3[1].replace(split[5].split(",")[-1], "99999")
    path.write_text("\n".join([*lines[:first], *split, *lines[end:]]) + "\n")
    with pytest.raises(MeshError, match=rf"node 99999 .* element 3 \(line {first + 5}"):
        read_mesh(path, "hex20", scale=1e-3)


@pytest.mark.parametrize("cell_type", ["hexahedron", "hexahedron20"])
def test_degenerate_cells_agrees_with_numpy_determinants(cell_type) -> None:
    from fem.elements import hex8, hex20
    from fem.elements.quadrature import gauss_legendre_hex
    from fem.mesh.grid import box_mesh
    from fem.mesh.quality import degenerate_cells

    module = hex20 if cell_type == "hexahedron20" else hex8
    grid = box_mesh(1.0, 1.0, 1.0, 5, 5, 5, cell_type)
    points = grid.points + np.random.default_rng(3).normal(scale=0.01, size=grid.points.shape)
    cells = grid.cells.copy()
    mirror = MIRROR["inp"] if cell_type == "hexahedron20" else [4, 5, 6, 7, 0, 1, 2, 3]
    cells[[3, 50, 51]] = cells[[3, 50, 51]][:, mirror]  # three inverted cells
    cells[90, 4:8] = cells[90, :4]  # and a flat one (hex8; a collapsed one for hex20)
    mesh = Mesh(points=points, cells=cells, cell_type=cell_type)
    xi, _ = gauss_legendre_hex(3)
    _, dn = module.shape_functions(xi)
    jac = np.einsum("qin,enj->eqij", dn, points[mesh.cells])
    expected = np.flatnonzero(np.linalg.det(jac).min(axis=1) <= 1e-12)
    found = degenerate_cells(mesh, dn, chunk=7)  # several chunks
    assert expected.tolist() == [3, 50, 51, 90]
    assert np.array_equal(found, expected)


def _msh_lines() -> list[str]:
    return (MESHES / "l35-hex20.msh").read_text().splitlines()


def _edited_msh(edit: Callable[[list[str]], None]) -> str:
    lines = _msh_lines()
    edit(lines)
    return "\n".join(lines) + "\n"


def _set(index_of: Callable[[list[str]], int], text: str) -> Callable[[list[str]], None]:
    def edit(lines: list[str]) -> None:
        lines[index_of(lines)] = text

    return edit


def _nodes_header(lines: list[str]) -> int:
    return lines.index("$Nodes") + 1


def _first_coordinates(lines: list[str]) -> int:
    return _first_node("msh", lines)


@pytest.mark.filterwarnings("error::RuntimeWarning")
@pytest.mark.parametrize(
    ("edit", "fragments"),
    [
        (_set(_nodes_header, "63 10674 1 10674"),
         ["the $Nodes header (line 79", "says 10674 nodes, but its blocks hold 10673"]),
        (_set(_first_coordinates, "0 -10"),
         ["line 82", "should hold the coordinates x y z of node 1 but holds '0 -10'"]),
        (lambda lines: lines.insert(lines.index("$EndNodes"), "1 2 3"),
         ["('1 2 3') follows the last block of the $Nodes section"]),
        (lambda lines: lines.insert(lines.index("$EndElements") + 1, "stray text"),
         ["('stray text') lies outside any $Section"]),
        (_set(lambda lines: 0, "$MeshFormt"), ["does not start with $MeshFormat"]),
    ],
)  # fmt: skip
def test_more_broken_gmsh_files(tmp_path, edit, fragments) -> None:
    path = tmp_path / "broken.msh"
    path.write_text(_edited_msh(edit))
    with pytest.raises(MeshError) as info:
        read_mesh(path, "hex20", scale=1e-3)
    message = str(info.value)
    assert "broken.msh" in message and "\n" not in message
    for fragment in fragments:
        assert fragment in message, (fragment, message)


def test_a_vtu_file_names_nodes_and_cells_by_index(tmp_path) -> None:
    import meshio

    shipped = read_mesh(MESHES / "l35-hex20.msh", "hex20")
    points = shipped.points.copy()
    path = tmp_path / "broken.vtu"
    meshio.write(path, meshio.Mesh(points, [("hexahedron20", shipped.cells)]))
    mesh = read_mesh(path, "hex20", scale=1e-3)
    assert mesh.cell_ids is None and mesh.n_cells == shipped.n_cells
    points[7, 2] = np.inf
    meshio.write(path, meshio.Mesh(points, [("hexahedron20", shipped.cells)]))
    with pytest.raises(MeshError, match=r"the node of index 7 in '.*broken.vtu' has the coord"):
        read_mesh(path, "hex20", scale=1e-3)
