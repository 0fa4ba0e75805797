"""Off-screen rendering and the HTML report: a small run renders its first modes into
non-blank PNGs (in a worker process, so a missing OpenGL cannot crash the tests),
``jerkfem render`` re-renders from the saved files and never replaces a file it did not
write, a crashing worker is a warning, and report.html is one self-contained file."""

from __future__ import annotations

import faulthandler
import re
from pathlib import Path

import numpy as np
import pytest
from conftest import SMALL_CASE

from fem.cli import main
from fem.io.html_report import SECTIONS
from fem.io.render_pool import RenderPool, render_once
from fem.render import headless_environment

SMALL = (
    SMALL_CASE.replace("name: small", "name: small-render")
    .replace("points: 61", "points: 41")
    .replace("output: {plots: true}", "output: {render_modes: 2}")
)


def image_stats(png: Path) -> tuple[float, int]:
    """(fraction of pixels unlike the top-left background pixel, distinct colours)."""
    from PIL import Image

    with Image.open(png) as im:
        a = np.asarray(im.convert("RGB"), dtype=np.int16)
    differs = np.abs(a - a[0, 0]).sum(axis=2) > 30
    q = a.reshape(-1, 3) // 8
    colours = np.unique(q[:, 0] * 1024 + q[:, 1] * 32 + q[:, 2]).size
    return float(differs.mean()), int(colours)


def assert_not_blank(png: Path) -> None:
    assert png.is_file() and png.stat().st_size > 5000, png
    frac, colours = image_stats(png)
    assert frac > 0.02, f"{png.name}: only {frac:.1%} of the pixels differ from the background"
    assert colours > 20, f"{png.name}: only {colours} distinct colours"


@pytest.fixture(scope="module")
def small_run(tmp_path_factory):
    d = tmp_path_factory.mktemp("render")
    case = d / "small.yaml"
    case.write_text(SMALL)
    out = d / "out"
    code = main(["run", str(case), "--out", str(out)])
    assert code == 0
    return out


def test_run_renders_the_first_modes_into_non_blank_pngs(small_run: Path) -> None:
    for k in (1, 2):
        assert_not_blank(small_run / f"mode_{k}.png")
    assert not (small_run / "mode_3.png").exists()  # output.render_modes: 2


def test_mode_pictures_mark_the_gyroscope(small_run: Path) -> None:
    """The gyroscope is a red sphere with its label: red pixels (no other colour of the
    picture is red: viridis, greys and black text)."""
    assert _red_fraction(small_run / "mode_1.png") > 5e-4


def _red_fraction(png: Path) -> float:
    from PIL import Image

    with Image.open(png) as im:
        a = np.asarray(im.convert("RGB"), dtype=np.int16)
    return float(((a[..., 0] > 150) & (a[..., 1] < 90) & (a[..., 2] < 90)).mean())


def test_render_command_re_renders_a_mode_and_a_probe(small_run: Path, tmp_path: Path, capsys):
    png = tmp_path / "m3.png"
    assert main(["render", str(small_run), "--mode", "3", "--camera", "xz", "--out", str(png)]) == 0
    assert_not_blank(png)
    assert _red_fraction(png) > 5e-4  # the gyroscope, from modes.vtu's field data
    assert main(["render", str(small_run), "--probe", "40 Hz", "--scale", "50"]) == 0
    assert_not_blank(small_run / "probe_40Hz.png")
    assert "probe_40Hz.png" in capsys.readouterr().out


def test_render_probe_takes_the_nearest_saved_probe_and_mode_names(small_run, tmp_path, capsys):
    """--probe 35 renders the 40 Hz probe (the nearest, and says so); --probe mode_1 the
    probe at the first natural frequency, as a case file's ``mode_1`` probe."""
    import csv

    png = tmp_path / "near.png"
    assert main(["render", str(small_run), "--probe", "35", "--out", str(png)]) == 0
    err = capsys.readouterr().err
    assert "no probe at 35 Hz: the nearest saved probe is 40 Hz" in err
    assert_not_blank(png)
    with (small_run / "modes.csv").open() as fh:
        f1 = float(next(csv.DictReader(fh))["frequency_hz"])
    assert main(["render", str(small_run), "--probe", "mode_1", "--debug"]) == 0
    out = capsys.readouterr()
    assert f"probe_{float(f'{f1:.6g}'):g}Hz.png" in out.out and "no probe at" not in out.err
    assert_not_blank(small_run / f"probe_{float(f'{f1:.6g}'):g}Hz.png")


@pytest.mark.parametrize(
    ("argv", "fragment"),
    [
        (["--mode", "9"], "--mode: "),
        (["--probe", "mode_9"], "--probe: 'mode_9': the run's modes.csv holds no mode 9"),
        (["--probe", "fast"], "--probe: "),
        (["--scale", "0"], "--scale: "),
    ],
)
def test_render_command_bad_input_is_one_sentence(small_run: Path, capsys, argv, fragment):
    assert main(["render", str(small_run), *argv]) == 2
    err = capsys.readouterr().err.strip()
    assert err.startswith("error: ") and fragment in err and "\n" not in err


def test_render_command_without_results(tmp_path: Path, capsys) -> None:
    assert main(["render", str(tmp_path / "none")]) == 2
    assert "not a directory" in capsys.readouterr().err
    assert main(["render", str(tmp_path)]) == 2
    assert "no modes.vtu" in capsys.readouterr().err


def test_render_command_never_replaces_a_file_it_did_not_write(small_run, tmp_path, capsys):
    mine = tmp_path / "mine.png"
    mine.write_bytes(b"not jerkfem's")
    assert main(["render", str(small_run), "--out", str(mine)]) == 73
    assert "did not write" in capsys.readouterr().err
    assert mine.read_bytes() == b"not jerkfem's"
    foreign = tmp_path / "foreign"  # a results directory copied by hand: no manifest
    foreign.mkdir()
    (foreign / "modes.vtu").write_bytes((small_run / "modes.vtu").read_bytes())
    assert main(["render", str(foreign)]) == 73
    assert "not a results directory jerkfem wrote" in capsys.readouterr().err
    assert sorted(p.name for p in foreign.iterdir()) == ["modes.vtu"]
    # into a results directory: its own PNG is replaced and a new one is listed
    assert main(["render", str(small_run), "--mode", "1"]) == 0
    assert main(["render", str(small_run), "--mode", "4"]) == 0
    manifest = (small_run / ".jerkfem-results.json").read_text()
    assert '"mode_4.png"' in manifest
    assert not [p for p in small_run.parent.iterdir() if p.name.startswith(".jerkfem")]


class Segfault:
    """Unpickled in the worker, it crashes it (a real SIGSEGV, as VTK without OpenGL)."""

    def __reduce__(self):
        return (faulthandler._sigsegv, ())


def test_a_crashing_worker_is_a_warning_not_an_error(small_run, tmp_path, monkeypatch, capsys):
    warnings: list[str] = []
    job = {"kind": "mode", "vtu": small_run / "modes.vtu", "mode": 1, "png": tmp_path / "x.png",
           "crash": Segfault()}  # fmt: skip
    assert render_once([job], warn=warnings.append) is None
    assert len(warnings) == 1 and "crashed" in warnings[0] and "libegl1" in warnings[0]
    assert not (tmp_path / "x.png").exists()
    # jerkfem run carries on without the PNGs, and says so once
    render = RenderPool.render
    monkeypatch.setattr(
        RenderPool,
        "render",
        lambda pool, jobs: render(pool, [dict(j, crash=Segfault()) for j in jobs]),
    )
    out = tmp_path / "out"
    (tmp_path / "c.yaml").write_text(SMALL.replace("points: 41", "points: 11"))
    capsys.readouterr()
    assert main(["run", str(tmp_path / "c.yaml"), "--out", str(out)]) == 0
    assert capsys.readouterr().err.count("the renderer crashed") == 1
    assert (out / "report.html").is_file() and not list(out.glob("mode_*.png"))
    assert not [p for p in out.rglob("*") if p.name.startswith(".jerkfem-thumb")]


def test_headless_environment_asks_for_egl_only_without_a_display() -> None:
    assert headless_environment({})["VTK_DEFAULT_OPENGL_WINDOW"] == "vtkEGLRenderWindow"
    assert "VTK_DEFAULT_OPENGL_WINDOW" not in headless_environment({"DISPLAY": ":0"})
    keep = {"VTK_DEFAULT_OPENGL_WINDOW": "vtkOSOpenGLRenderWindow"}
    assert headless_environment(keep)["VTK_DEFAULT_OPENGL_WINDOW"] == "vtkOSOpenGLRenderWindow"


def test_render_off_writes_no_pngs_but_the_html_report(tmp_path: Path) -> None:
    case = tmp_path / "c.yaml"
    case.write_text(SMALL.replace("output: {render_modes: 2}", "output: {render: false}"))
    out = tmp_path / "out"
    assert main(["run", str(case), "--out", str(out), "--set", "harmonic=null"]) == 0
    assert not list(out.glob("mode_*.png"))
    text = (out / "report.html").read_text(encoding="utf-8")
    assert 'id="modes"' in text and 'id="harmonic"' not in text


def test_html_report_is_self_contained_with_every_section(small_run: Path) -> None:
    import json

    text = (small_run / "report.html").read_text(encoding="utf-8")
    assert text.startswith("<!DOCTYPE html>") and text.rstrip().endswith("</html>")
    # every src/href is a data: URI or an in-page anchor; no external stylesheet or script
    for attr, value in re.findall(r'\b(src|href)\s*=\s*"([^"]*)"', text):
        assert value.startswith("data:image/png;base64,") or value.startswith("#"), (attr, value)
        if value.startswith("#"):
            assert f'id="{value[1:]}"' in text, value
    assert "<link" not in text and "<script" not in text and "url(" not in text
    for anchor, heading in SECTIONS:
        assert f'<h2 id="{anchor}">{heading}</h2>' in text
    summary = json.loads((small_run / "summary.json").read_text())
    f1 = summary["modal"]["frequencies_hz"][0]
    assert f"{f1:.5g}" in text
    assert text.count('<td class="thumb"><a href="#mode-') == 2
    assert len(re.findall(r'src="data:image/png;base64,', text)) >= 2 + 2 + 3  # thumbs, modes,
    # Bode, levels, calibration; and the Table 3 layout's column headings
    assert "U_tip (mm) @ 40 Hz" in text and "Omega (deg/s) @ 1 Hz" in text


def test_swept_sections_show_a_twist_as_a_twist() -> None:
    """A beam along x with a W x t section: a rotation about the axis moves the two edges
    of the section up and down by theta W/2 (a torsion), a rotation about y moves the top
    and bottom faces along x (a tilt of the section), a translation moves all corners."""
    from fem.render import swept_sections

    points = np.array([[0.0, 0, 0], [0.01, 0, 0], [0.02, 0, 0]])
    cells = np.array([[0, 1], [1, 2]])
    half = np.tile([0.01, 0.0005], (2, 1))  # W = 20 mm, t = 1 mm
    zero = np.zeros((3, 3))
    twist = zero.copy()
    twist[2, 0] = 0.1  # rad about x at the tip node
    shift = zero + [0.0, 0.0, 0.002]
    corners, hexahedra, moved = swept_sections(
        points, cells, [0.0, 1.0, 0.0], half, {"twist": (zero, twist), "shift": (shift, zero)}
    )
    assert corners.shape == (12, 3) and hexahedra.tolist() == [
        [0, 1, 2, 3, 4, 5, 6, 7], [4, 5, 6, 7, 8, 9, 10, 11]
    ]  # fmt: skip
    tip = corners[8:]
    assert sorted(set(np.round(tip[:, 1], 9))) == [-0.01, 0.01]  # the section's width
    u = moved["twist"][8:]
    assert u[:, 2] == pytest.approx(0.1 * tip[:, 1])  # u_z = theta_x y: one edge up, one down
    assert u[:, 1] == pytest.approx(-0.1 * tip[:, 2])
    assert np.all(moved["twist"][:8] == 0)
    assert moved["shift"] == pytest.approx(np.tile([0.0, 0.0, 0.002], (12, 1)))


def test_beam_pictures_are_the_swept_solid_with_the_base_and_the_gyroscope() -> None:
    from fem.case import load_case
    from fem.io.renders import picture_mesh
    from fem.pipeline import analyse

    case = load_case("cases/l35.yaml", ["mesh.element=beam", "harmonic=null"])
    a = analyse(case)
    mesh, marker = picture_mesh(case, a.model, a.modal, 3)
    assert mesh["cell_type"] == "hexahedron" and mesh["cells"].shape == (a.model.mesh.n_cells, 8)
    p = mesh["points"]
    # the base block x in [-5, 0] mm, z in [0.25 - 10, 0.25] mm; the strip from x = 0
    assert p[:, 0].min() == pytest.approx(-0.005) and p[:, 2].min() == pytest.approx(-0.00975)
    assert p[:, 0].max() == pytest.approx(0.035) and np.ptp(p[:, 1]) == pytest.approx(0.020)
    for i in range(3):
        assert np.abs(mesh["point_data"][f"mode_{i + 1}"]).max() == pytest.approx(1.0)
    # the gyroscope moves with the strip: in mode 1 (bending) as the section under it
    assert marker["label"] == "gyroscope (5 g)"
    node = int(a.model.mesh.node_sets["mass"][0])
    under = mesh["point_data"]["mode_1"][4 * node : 4 * node + 4, 2]
    assert marker["displacements"]["mode_1"][2] == pytest.approx(under.mean(), rel=1e-6)
    solid = load_case("cases/l35.yaml", ["mesh.size=2.5 mm", "harmonic=null"])
    b = analyse(solid)
    mesh, marker = picture_mesh(solid, b.model, b.modal, 1)
    assert mesh["cell_type"] == b.model.mesh.cell_type and marker is not None


def test_render_command_draws_a_beam_run_as_its_swept_sections(tmp_path: Path) -> None:
    """modes.vtu of a beam run holds the rotations and the sections: the re-rendered
    torsion mode (mode 2 of the L-35 beam model) twists the strip's section, one edge up
    and the other down at the tip."""
    import pyvista as pv

    from fem.render import _swept_beam

    out = tmp_path / "beam"
    argv = ["cases/l35.yaml", "--set", "mesh.element=beam", "--set", "harmonic=null"]
    assert main(["run", *argv, "--set", "output.render=false", "--out", str(out)]) == 0
    grid = pv.read(out / "modes.vtu")
    assert {"rotation_1", "rotation_2"} <= set(grid.point_data)
    u = np.asarray(grid.point_data["mode_2"])
    solid = _swept_beam(grid, 2, u)
    assert solid is not None and solid.n_cells == grid.n_cells
    assert set(np.unique(solid.celltypes)) == {pv.CellType.HEXAHEDRON}
    p, d = np.asarray(solid.points), np.asarray(solid.point_data["mode_2"])
    tip = np.isclose(p[:, 0], 0.035)
    left, right = tip & (p[:, 1] < 0), tip & (p[:, 1] > 0)
    assert np.sign(d[left, 2].mean()) == -np.sign(d[right, 2].mean())
    assert abs(d[left, 2].mean() + d[right, 2].mean()) < 0.05 * abs(d[left, 2].mean())
    assert main(["render", str(out), "--mode", "2"]) == 0
    assert_not_blank(out / "mode_2.png")


def test_render_command_draws_a_beam_probe_as_its_swept_sections(tmp_path: Path) -> None:
    """harmonic.vtu of a beam run holds the probes' rotations and the sections: the probe
    response is drawn as the swept solid, whose corners move by u + theta x r (at the
    40 Hz probe of the L-35 beam model the strip bends: the tip's top corners move along
    x by theta_y t more than its bottom corners, theta_y the tip node's rotation)."""
    import pyvista as pv

    from fem.render import _swept_beam_probe, probe_fields

    out = tmp_path / "beam"
    argv = ["cases/l35.yaml", "--set", "mesh.element=beam", "--set", "output.plots=false"]
    assert main(["run", *argv, "--set", "output.render=false", "--out", str(out)]) == 0
    grid = pv.read(out / "harmonic.vtu")
    tag = probe_fields(list(grid.point_data))[40.0]
    assert "rot_per_G_40Hz_real" in grid.point_data
    u = np.asarray(grid.point_data[f"{tag}_real"]) + 1j * np.asarray(grid.point_data[f"{tag}_imag"])
    solid, corners = _swept_beam_probe(grid, tag, u)
    assert solid.n_cells == grid.n_cells and corners.shape == (solid.n_points, 3)
    p = np.asarray(solid.points)
    tip = np.isclose(p[:, 0], 0.035)
    top, bottom = tip & (p[:, 2] > 0), tip & (p[:, 2] < 0)
    nodes = np.asarray(grid.points)
    tip_node = int(np.argmin(np.linalg.norm(nodes - np.array([0.035, 0.0, 0.0]), axis=1)))
    theta_y = (np.asarray(grid.point_data["rot_per_G_40Hz_real"])[tip_node, 1]
               + 1j * np.asarray(grid.point_data["rot_per_G_40Hz_imag"])[tip_node, 1])  # fmt: skip
    thickness = p[top, 2].max() - p[bottom, 2].min()
    spread = corners[top, 0].mean() - corners[bottom, 0].mean()  # (theta x r)_x = theta_y z
    assert abs(theta_y) > 0
    assert abs(spread - theta_y * thickness) < 1e-9 * abs(theta_y * thickness)
    assert main(["render", str(out), "--probe", "40 Hz"]) == 0
    assert_not_blank(out / "probe_40Hz.png")
