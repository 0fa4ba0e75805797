"""Mesh import: the shipped gmsh and Abaqus L-35 meshes, named sets and geometric
selectors, the imported hex20 L-35 against the generated one, and one clear sentence
(exit status 2) for a bad file, set name, selector or element."""

from __future__ import annotations

import copy
import shutil
from pathlib import Path

import meshio
import numpy as np
import pytest
import yaml
from scipy.spatial import cKDTree

from fem.builders import build_mesh, build_model
from fem.case import load_case, parse_case
from fem.cli import main
from fem.errors import CaseError, MeshError
from fem.mesh import Mesh
from fem.mesh.quality import cell_volumes, min_jacobian_ratio
from fem.mesh.read import read_mesh
from fem.mesh.roles import SelectionError, resolve_roles
from fem.mesh.topology import boundary_nodes as surface_nodes
from fem.solve.modal import factor_shifted, solve_modal

ROOT = Path(__file__).resolve().parents[1]
MESHES = ROOT / "meshes"
CASES = ROOT / "cases"
L35_VOLUME = 35e-3 * 20e-3 * 0.5e-3 + 5e-3 * 20e-3 * 10e-3


def _frequencies(model, k: int = 6) -> np.ndarray:
    lu, sigma = factor_shifted(model.K, model.M, None)
    return solve_modal(
        model.K, model.M, k, model.influence, model.total_mass, sigma, "auto", 1e-12, lu
    ).frequencies_hz


# --------------------------------------------------------------------------- the files


@pytest.mark.parametrize("name", ["l35-hex20.msh", "l35-hex20.inp", "l35-tet10.msh"])
def test_shipped_meshes_read_with_their_sets(name: str) -> None:
    element = "tet10" if "tet" in name else "hex20"
    mesh = read_mesh(MESHES / name, element, scale=1e-3)
    assert mesh.cell_type == ("tetra10" if element == "tet10" else "hexahedron20")
    assert {"FIXED", "TOP", "TIP"} <= set(mesh.node_sets)
    assert {"STRIP", "BASE"} <= set(mesh.cell_sets)
    assert np.intersect1d(mesh.cell_sets["STRIP"], mesh.cell_sets["BASE"]).size == 0
    assert mesh.cell_sets["STRIP"].size + mesh.cell_sets["BASE"].size == mesh.n_cells
    p = mesh.points
    assert np.allclose(p[mesh.node_sets["FIXED"], 2], -9.75e-3)
    assert np.allclose(p[mesh.node_sets["TOP"], 2], 0.25e-3)
    assert np.allclose(p[mesh.node_sets["TIP"], 0], 35e-3)
    # every node is used; VTK order: positive Jacobians, midside nodes mid-edge
    assert np.unique(mesh.cells).size == mesh.n_nodes
    assert min_jacobian_ratio(mesh).min() > 0.99  # straight-edged, undistorted cells
    assert cell_volumes(mesh).sum() == pytest.approx(L35_VOLUME, rel=1e-12)
    strip_volume = cell_volumes(mesh)[mesh.cell_sets["STRIP"]].sum()
    assert strip_volume == pytest.approx(35e-3 * 20e-3 * 0.5e-3, rel=1e-12)


def test_shipped_meshes_are_small_enough_to_commit() -> None:
    for p in MESHES.glob("l35-*"):
        assert p.stat().st_size < 3_000_000, p.name


def test_abaqus_file_is_the_gmsh_mesh_node_for_node() -> None:
    msh = read_mesh(MESHES / "l35-hex20.msh", "hex20", scale=1e-3)
    inp = read_mesh(MESHES / "l35-hex20.inp", "hex20", scale=1e-3)
    assert np.allclose(inp.points, msh.points, rtol=0, atol=1e-12)
    assert np.array_equal(inp.cells, msh.cells)
    for name in ("FIXED", "TOP", "TIP"):
        assert np.array_equal(inp.node_sets[name], msh.node_sets[name])
    for name in ("STRIP", "BASE"):
        assert np.array_equal(inp.cell_sets[name], msh.cell_sets[name])
    text = (MESHES / "l35-hex20.inp").read_text()
    assert "*ELEMENT, TYPE=C3D20\n" in text and "*NSET, NSET=FIXED" in text


def test_gmsh_hex_mesh_is_the_generated_mesh_node_for_node() -> None:
    generated = build_mesh(load_case(CASES / "l35.yaml"))
    imported = read_mesh(MESHES / "l35-hex20.msh", "hex20", scale=1e-3)
    dist, index = cKDTree(generated.points).query(imported.points)
    assert dist.max() < 1e-12 and np.unique(index).size == generated.n_nodes
    g = {tuple(sorted(c)) for c in generated.cells.tolist()}
    assert g == {tuple(sorted(c)) for c in index[imported.cells].tolist()}
    assert set(index[imported.node_sets["FIXED"]]) == set(generated.node_sets["fixed"])
    assert set(index[imported.node_sets["TOP"]]) == set(generated.node_sets["strip_top"])


# --------------------------------------------------------------------------- the models


@pytest.fixture(scope="module")
def l35_models():
    return {
        name: build_model(load_case(CASES / f"{name}.yaml"))
        for name in ("l35", "l35-gmsh-hex", "l35-abaqus")
    }


def test_imported_hex20_l35_gives_the_generated_frequencies(l35_models) -> None:
    """Node for node the same mesh: the six frequencies agree to round-off (measured
    3e-9 relative: the eigensolver's tolerance, not the mesh)."""
    gen, imp = l35_models["l35"], l35_models["l35-gmsh-hex"]
    assert imp.n_dofs == gen.n_dofs
    assert imp.point_mass.coupled_nodes.size == gen.point_mass.coupled_nodes.size
    assert imp.total_mass == pytest.approx(gen.total_mass, rel=1e-12)
    for part in ("strip", "base", "point_mass"):
        assert imp.part_masses[part] == pytest.approx(gen.part_masses[part], rel=1e-12)
    f_gen, f_imp = _frequencies(gen), _frequencies(imp)
    assert f_imp == pytest.approx(f_gen, rel=1e-6)
    assert f_gen[0] == pytest.approx(138.17, abs=0.01)


def test_abaqus_case_with_selectors_builds_the_same_model_as_the_gmsh_case(l35_models) -> None:
    """The .inp case picks its fixed face by a plane and the base by a box; its reduced K
    and M are those of the .msh case (same numbering), so its frequencies are too."""
    a, b = l35_models["l35-abaqus"], l35_models["l35-gmsh-hex"]
    assert a.n_dofs == b.n_dofs
    for x, y in ((a.K, b.K), (a.M.tocsr(), b.M.tocsr())):
        assert abs(x - y).max() <= 1e-9 * abs(y).max()
    assert np.array_equal(a.mesh.node_sets["fixed"], b.mesh.node_sets["fixed"])
    assert np.array_equal(a.mesh.cell_sets["base"], b.mesh.cell_sets["base"])
    assert np.array_equal(a.point_mass.coupled_nodes, b.point_mass.coupled_nodes)
    tip = a.mesh.points[a.mesh.node_sets["tip"]]
    assert tip.shape == (1, 3) and np.allclose(tip, [35e-3, 0, 0.25e-3], atol=1e-12)


@pytest.mark.slow
def test_tet10_l35_is_within_half_a_percent_of_hex20(l35_models) -> None:
    """Measured: f1 138.080 Hz (tet10, 1 mm on the strip) against 138.168 Hz (hex20),
    -0.06 %; the first six within 0.21 %."""
    tet = build_model(load_case(CASES / "l35-gmsh-tet.yaml"))
    f_tet, f_hex = _frequencies(tet), _frequencies(l35_models["l35"])
    assert f_tet[0] == pytest.approx(f_hex[0], rel=0.005)
    assert f_tet == pytest.approx(f_hex, rel=0.01)


# --------------------------------------------------------------------------- selectors


def _raw(mesh_spec: dict) -> dict:
    raw = yaml.safe_load((CASES / "l35-gmsh-hex.yaml").read_text())
    raw["mesh"] = mesh_spec
    return raw


def _sets(**sets) -> dict:
    return {"file": "x.msh", "element": "hex20", "unit": "mm", "sets": sets}


@pytest.fixture(scope="module")
def l35_file_mesh() -> Mesh:
    return read_mesh(MESHES / "l35-hex20.msh", "hex20", scale=1e-3)


def _resolve(mesh: Mesh, **sets) -> Mesh:
    case = parse_case(_raw(_sets(**sets)))
    return resolve_roles(mesh, dict(case.mesh.sets), source="'x.msh'")


def test_selectors_pick_the_same_nodes_and_cells_as_the_named_sets(l35_file_mesh) -> None:
    m = l35_file_mesh
    by_name = _resolve(m, fixed="FIXED", tip="TIP", coupling="TOP", base="BASE")
    by_geometry = _resolve(
        m,
        fixed={"plane": "z = -9.75 mm"},
        tip={"plane": "x=35 mm"},
        coupling={"box": ["0 mm", "-10 mm", "0.25 mm", "35 mm", "10 mm", "0.25 mm"]},
        base={"box": ["-5 mm", "-10 mm", "-9.75 mm", "0 mm", "10 mm", "0.25 mm"]},
    )
    for key in ("fixed", "tip", "coupling"):
        assert np.array_equal(by_name.node_sets[key], by_geometry.node_sets[key]), key
    assert np.array_equal(by_name.cell_sets["base"], by_geometry.cell_sets["base"])
    # strip defaults to the cells not in base; coupling to the whole boundary
    assert np.array_equal(by_name.cell_sets["strip"], m.cell_sets["STRIP"])
    default = _resolve(m, fixed="FIXED", tip={"point": ["35 mm", "0 mm", "0.25 mm"]})
    assert np.array_equal(default.node_sets["coupling"], surface_nodes(m))
    assert default.node_sets["tip"].size == 1 and set(default.node_sets) == {
        "fixed", "coupling", "tip"
    }  # fmt: skip
    assert np.array_equal(default.cell_sets["strip"], np.arange(m.n_cells))


def test_a_list_unites_selectors_and_tolerance_widens_a_plane(l35_file_mesh) -> None:
    m = l35_file_mesh
    both = _resolve(m, fixed=["FIXED", {"plane": "x = -5 mm"}], tip="TIP")
    fixed = both.node_sets["fixed"]
    assert np.array_equal(
        fixed, np.union1d(m.node_sets["FIXED"], fixed[m.points[fixed, 0] < -4.9e-3])
    )
    assert fixed.size > m.node_sets["FIXED"].size
    thin = _resolve(m, fixed={"plane": "z = 0"}, tip="TIP")  # no vertex plane at z = 0 ...
    thick = _resolve(m, fixed={"plane": "z = 0", "tolerance": "0.3 mm"}, tip="TIP")
    assert thick.node_sets["fixed"].size > thin.node_sets["fixed"].size  # ... only mid-edge


@pytest.mark.parametrize(
    ("sets", "key", "fragment"),
    [
        ({"fixed": "FIXD", "tip": "TIP"}, "mesh.sets.fixed", "node sets: FIXED, TIP, TOP"),
        ({"fixed": "FIXED", "tip": "TIP", "base": "BAS"}, "mesh.sets.base", "STRIP"),
        ({"fixed": "FIXED", "tip": "TIP", "base": "TOP"}, "mesh.sets.base", "set of nodes"),
        ({"fixed": {"plane": "x = 1 m"}, "tip": "TIP"}, "mesh.sets.fixed", "catches no node"),
        ({"fixed": "FIXED", "tip": {"point": ["1 m", "0 m", "0 m"]}}, "mesh.sets.tip", "units"),
        ({"fixed": "FIXED", "tip": "TIP", "strip": "BASE", "base": "BASE"}, "mesh.sets.base",
         "both"),
    ],
)  # fmt: skip
def test_bad_set_names_and_empty_selections(l35_file_mesh, sets, key, fragment) -> None:
    with pytest.raises(SelectionError) as info:
        _resolve(l35_file_mesh, **sets)
    assert info.value.key == key and fragment in info.value.message


@pytest.mark.parametrize(
    ("mesh", "key", "fragment"),
    [
        (_sets(fixed="FIXED"), "mesh.sets.tip", "missing"),
        (_sets(fixed={"plane": "w = 0"}, tip="T"), "mesh.sets.fixed.plane", "'x = 0'"),
        (_sets(fixed={"plane": "x = 3 kg"}, tip="T"), "mesh.sets.fixed.plane", "length"),
        (_sets(fixed={"plane": "x = 0", "box": [0] * 6}, tip="T"), "mesh.sets.fixed", "exactly"),
        (_sets(fixed={"box": [0, 0, 0, 1]}, tip="T"), "mesh.sets.fixed.box", "exactly 6"),
        (_sets(fixed={"box": [1, 0, 0, 0, 1, 1]}, tip="T"), "mesh.sets.fixed.box", "backwards"),
        (_sets(fixed="F", tip="T", strip={"plane": "x = 0"}), "mesh.sets.strip.plane", "cells"),
        (_sets(fixed="F", tip="T", edge="E"), "mesh.sets.edge", "allowed here"),
        (_sets(fixed=3.5, tip="T"), "mesh.sets.fixed", "set name"),
        (_sets(fixed=[], tip="T"), "mesh.sets.fixed", "non-empty"),
        ({**_sets(fixed="F", tip="T"), "unit": "kg"}, "mesh.unit", "length"),
        ({"element": "hex20", "size": "1 mm", "sets": {"fixed": "F"}}, "mesh.sets", "mesh.file"),
        ({"element": "tet10", "size": "1 mm"}, "mesh.element", "mesh.file"),
        ({"element": "hex20", "file": "x.msh"}, "mesh.sets", "required"),
    ],
)  # fmt: skip
def test_case_validation_of_mesh_sets(mesh, key, fragment) -> None:
    with pytest.raises(CaseError) as info:
        parse_case(_raw(mesh))
    assert info.value.key == key and fragment in info.value.message, info.value


def test_valid_mesh_sets_parse_to_si() -> None:
    case = parse_case(
        _raw(_sets(fixed=["FIXED", 7], tip={"point": ["35 mm", 0, "0.25 mm"]},
                   base={"box": ["-5 mm", "-10 mm", "-9.75 mm", 0, "10 mm", "0.25 mm"],
                         "tolerance": "1 um"}))
    )  # fmt: skip
    sets = dict(case.mesh.sets)
    assert case.mesh.unit == pytest.approx(1e-3)
    assert [s.name for s in sets["fixed"]] == ["FIXED", "7"]  # 7: an unnamed gmsh group
    assert sets["tip"][0].point == pytest.approx((35e-3, 0.0, 0.25e-3))
    assert sets["base"][0].box[2] == pytest.approx(-9.75e-3) and sets["base"][0].tolerance == 1e-6
    assert hash(case)  # still hashable


# --------------------------------------------------------------------------- formats


def _small_hex20(tmp_path: Path) -> Path:
    """A 2 x 1 x 1 box of hex20 cells as VTU with 0/1 point data and integer cell tags."""
    from fem.mesh.grid import box_mesh

    m = box_mesh(2.0, 1.0, 1.0, 2, 1, 1, "hex20")
    clamp = np.zeros(m.n_nodes, dtype=np.int32)
    clamp[m.node_sets["xmin"]] = 1
    path = tmp_path / "box.vtu"
    meshio.write(
        path,
        meshio.Mesh(
            m.points,
            [("hexahedron20", m.cells)],
            point_data={"clamp": clamp},
            cell_data={"material": [np.array([3, 4], dtype=np.int32)]},
        ),
    )
    return path


def test_vtu_data_arrays_become_sets(tmp_path: Path) -> None:
    mesh = read_mesh(_small_hex20(tmp_path), "hex20")
    assert np.allclose(mesh.points[mesh.node_sets["clamp"], 0], 0.0)
    assert mesh.cell_sets["material=3"].tolist() == [0]
    assert mesh.cell_sets["material=4"].tolist() == [1]


def test_gmsh22_physical_tags_without_cell_sets(tmp_path: Path) -> None:
    raw = meshio.read(MESHES / "l35-hex20.msh")
    raw.cell_sets = {}
    path = tmp_path / "old.msh"
    meshio.write(path, raw, file_format="gmsh22", binary=False)
    old = read_mesh(path, "hex20", scale=1e-3)
    new = read_mesh(MESHES / "l35-hex20.msh", "hex20", scale=1e-3)
    for name in ("FIXED", "TOP", "TIP"):
        assert np.array_equal(old.node_sets[name], new.node_sets[name])
    for name in ("STRIP", "BASE"):
        assert np.array_equal(old.cell_sets[name], new.cell_sets[name])


def test_wrong_node_order_is_detected(tmp_path: Path) -> None:
    raw = meshio.read(_small_hex20(tmp_path))
    cells = raw.cells[0].data.copy()
    cells[:, 8:] = cells[:, [9, 10, 11, 8, 13, 14, 15, 12, 16, 17, 18, 19]]  # rotated edges
    path = tmp_path / "bad.vtu"
    meshio.write(path, meshio.Mesh(raw.points, [("hexahedron20", cells)]))
    with pytest.raises(MeshError, match="node order"):
        read_mesh(path, "hex20")


def test_mixed_and_missing_volume_cells_are_errors(tmp_path: Path) -> None:
    pts = np.array([[0, 0, 0], [1, 0, 0], [0, 1, 0], [0, 0, 1], [1, 1, 1.0]])
    mixed = tmp_path / "mixed.vtu"
    meshio.write(mixed, meshio.Mesh(pts, [("tetra", [[0, 1, 2, 3]]), ("tetra", [[1, 2, 3, 4]])]))
    with pytest.raises(MeshError, match="4-node tetrahedra.*needs 10-node tetrahedra"):
        read_mesh(mixed, "tet10")
    flat = tmp_path / "flat.vtu"
    meshio.write(flat, meshio.Mesh(pts, [("triangle", [[0, 1, 2]])]))
    with pytest.raises(MeshError, match="no volume cells"):
        read_mesh(flat, "hex8")


# --------------------------------------------------------------------------- CLI


def _case_dir(tmp_path: Path, mesh_updates: dict | None = None, copy_mesh: bool = True) -> Path:
    """A copy of cases/l35-gmsh-hex.yaml in tmp_path with its mesh next to it."""
    raw = yaml.safe_load((CASES / "l35-gmsh-hex.yaml").read_text())
    raw["mesh"]["file"] = "mesh/l35.msh"
    raw["mesh"].update(mesh_updates or {})
    if copy_mesh:
        (tmp_path / "mesh").mkdir(exist_ok=True)
        shutil.copy(MESHES / "l35-hex20.msh", tmp_path / "mesh" / "l35.msh")
    case = tmp_path / "case.yaml"
    case.write_text(yaml.safe_dump(raw))
    return case


def test_relative_mesh_paths_resolve_against_the_case_folder(tmp_path, monkeypatch, capsys):
    case = _case_dir(tmp_path)
    monkeypatch.chdir(ROOT)  # not the case's folder
    assert main(["check", str(case)]) == 0
    assert "1800 elements" in capsys.readouterr().out
    assert main(["check", str(CASES / "l35-abaqus.yaml")]) == 0


def _sets_with(**changes) -> dict:
    sets = copy.deepcopy(yaml.safe_load((CASES / "l35-gmsh-hex.yaml").read_text())["mesh"]["sets"])
    sets.update(changes)
    return {"sets": sets}


@pytest.mark.parametrize(
    ("updates", "copy_mesh", "fragments"),
    [
        ({}, False, ["error: mesh.file: cannot read the mesh file", "no such file"]),
        ({"file": "mesh/garbage.msh"}, True, ["mesh.file: ", "truncated at line 2"]),
        ({"file": "mesh/l35.obj2"}, True, ["mesh.file: ", "does not know the extension"]),
        ({"element": "tet10"}, True, ["mesh.element: ", "needs 10-node tetrahedra",
                                      "set mesh.element to hex20"]),
        (_sets_with(fixed="BOTTOM"), True, ["mesh.sets.fixed: there is no set 'BOTTOM'",
                                            "FIXED, TIP, TOP", "BASE, STRIP"]),
        (_sets_with(fixed={"plane": "q = 0"}), True, ["mesh.sets.fixed.plane: "]),
        (_sets_with(tip={"box": ["1 m", "1 m", "1 m", "2 m", "2 m", "2 m"]}), True,
         ["mesh.sets.tip: ", "catches no node"]),
    ],
)  # fmt: skip
def test_cli_bad_mesh_input_is_one_sentence_and_exit_2(tmp_path, capsys, updates, copy_mesh,
                                                        fragments):  # fmt: skip
    case = _case_dir(tmp_path, updates, copy_mesh)
    (tmp_path / "mesh").mkdir(exist_ok=True)
    (tmp_path / "mesh" / "garbage.msh").write_text("$MeshFormat\nnot a mesh\n")
    (tmp_path / "mesh" / "l35.obj2").write_text("x")
    out = tmp_path / "out"
    assert main(["run", str(case), "--out", str(out)]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) >= 1
    last = err[-1]
    assert "Traceback" not in last
    for fragment in fragments:
        assert fragment in last, (fragment, last)
    assert not out.exists()


def test_make_l35_script_rebuilds_the_shipped_hex_meshes(tmp_path: Path) -> None:
    try:
        import gmsh  # noqa: F401
    except (ImportError, OSError) as exc:  # the wheel needs libGLU, libXcursor, libXft...
        pytest.skip(f"gmsh cannot be loaded: {exc}")
    import importlib.util

    spec = importlib.util.spec_from_file_location("make_l35", MESHES / "make_l35.py")
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    assert module.main(["--hex", "--out", str(tmp_path)]) == 0
    # the .inp is written from the .msh as jerkfem reads it: the shipped file, byte for byte
    module.msh_to_inp(MESHES / "l35-hex20.msh", tmp_path / "again.inp")
    assert (tmp_path / "again.inp").read_bytes() == (MESHES / "l35-hex20.inp").read_bytes()
    for name in ("l35-hex20.msh", "l35-hex20.inp"):
        new = read_mesh(tmp_path / name, "hex20", scale=1e-3)
        old = read_mesh(MESHES / name, "hex20", scale=1e-3)
        assert np.allclose(new.points, old.points, rtol=0, atol=1e-12)
        assert np.array_equal(new.cells, old.cells)
        assert {k: v.size for k, v in new.node_sets.items()} == {
            k: v.size for k, v in old.node_sets.items()
        }


def test_hex8_abaqus_file_reads_for_hex8_and_hex8i(tmp_path: Path) -> None:
    from fem.mesh.grid import box_mesh

    m = box_mesh(4.0, 1.0, 1.0, 4, 1, 1, "hex8")
    path = tmp_path / "bar.inp"
    meshio.write(
        path,
        meshio.Mesh(
            m.points, [("hexahedron", m.cells)], point_sets={"ROOT": m.node_sets["xmin"]},
            cell_sets={"ALL": [np.arange(m.n_cells)]},
        ),
        file_format="abaqus",
    )  # fmt: skip
    for element in ("hex8", "hex8i"):
        mesh = read_mesh(path, element)
        assert mesh.cell_type == "hexahedron" and mesh.n_cells == 4
        assert np.array_equal(mesh.node_sets["ROOT"], m.node_sets["xmin"])
        assert mesh.cell_sets["ALL"].tolist() == [0, 1, 2, 3]
        assert surface_nodes(mesh).size == mesh.n_nodes  # one cell across: all on the surface
    with pytest.raises(MeshError, match="set mesh.element to hex8 or hex8i"):
        read_mesh(path, "hex20")
