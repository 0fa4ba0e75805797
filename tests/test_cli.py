"""The command line end to end: files and keys of a run, and one clear sentence with exit
status 2 for each class of bad input, leaving earlier results untouched."""

from __future__ import annotations

import json
import os
import subprocess
import sys
from pathlib import Path

import meshio
import numpy as np
import pytest
from conftest import SMALL_CASE

from fem.cli import main

SMALL = SMALL_CASE


@pytest.fixture(scope="module")
def small_run(tmp_path_factory):
    d = tmp_path_factory.mktemp("cli")
    case = d / "small.yaml"
    case.write_text(SMALL)
    out = d / "out"
    code = main(["run", str(case), "--out", str(out)])
    return code, case, out


def test_run_writes_the_contracted_files_and_keys(small_run):
    code, _, out = small_run
    assert code == 0
    for name in ["summary.json", "modes.csv", "modes.vtu", "frf.csv", "probes.csv",
                 "calibration.csv", "harmonic.vtu", "bode.png", "levels.png", "electrical.png",
                 "calibration.png", "report.md"]:  # fmt: skip
        assert (out / name).is_file(), name
    s = json.loads((out / "summary.json").read_text())
    assert {"n_nodes", "n_elements", "n_dofs", "element"} <= set(s["model"])
    f = s["modal"]["frequencies_hz"]
    assert len(f) == 4 and f == sorted(f)
    assert len(s["modal"]["effective_mass_fraction_z"]) == 4
    assert s["static_1g"]["tip_deflection_mm"] > 0 and s["static_1g"]["gyro_rotation_rad"] > 0
    probes = s["harmonic"]["probes"]
    assert len(probes) == 3 * 9  # three probes x the nine default levels
    assert {"frequency_hz", "acceleration_g", "tip_deflection_mm",
            "angular_velocity_deg_s"} <= set(probes[0])  # fmt: skip
    for k in ["S_j_band_mean_deg_s_per_G_s", "S_j_band_mean_mV_per_G_s",
              "S_j_band_variation_pct"]:  # fmt: skip
        assert k in s["sensitivity"]
    for k in ["slope_mV_per_G_s", "r_squared", "linearity_pct", "max_jerk_G_s", "n_points"]:
        assert k in s["calibration"]
    assert s["calibration"]["n_points"] == 4
    # mV per (deg/s) of the default MPU9250: 5
    ratio = (
        s["sensitivity"]["S_j_band_mean_mV_per_G_s"]
        / s["sensitivity"]["S_j_band_mean_deg_s_per_G_s"]
    )
    assert ratio == pytest.approx(5.0, rel=1e-12)


def test_modes_vtu_holds_one_vector_per_mode(small_run):
    _, _, out = small_run
    m = meshio.read(out / "modes.vtu")
    assert [k for k in m.point_data] == [f"mode_{i}" for i in range(1, 5)]
    assert m.point_data["mode_1"].shape == (m.points.shape[0], 3)
    assert np.abs(m.point_data["mode_1"]).max() == pytest.approx(1.0)


def test_vtu_files_carry_mode_frequencies_and_units_in_their_field_data(small_run):
    """Read back with meshio: the mode frequencies (as summary.json), the probe
    frequencies, and a unit for every point array (JSON text in UTF-8 bytes)."""
    _, _, out = small_run
    s = json.loads((out / "summary.json").read_text())
    modes = meshio.read(out / "modes.vtu")
    assert modes.field_data["frequencies_hz"] == pytest.approx(s["modal"]["frequencies_hz"])
    units = json.loads(bytes(modes.field_data["units"]).decode("utf-8"))
    assert set(units) == set(modes.point_data) and units["mode_1"].startswith("1 (")
    assert modes.field_data["gyroscope_position_m"] == pytest.approx([0.017, 0.0, 0.00025])
    assert modes.field_data["gyroscope_mass_kg"] == pytest.approx([0.001])
    moved = modes.field_data["gyroscope_displacements"].reshape(-1, 3)
    assert moved.shape == (4, 3) and 0.3 < np.abs(moved[0, 2]) <= 1.0  # mode 1: bending
    harmonic = meshio.read(out / "harmonic.vtu")
    probes = sorted({r["frequency_hz"] for r in s["harmonic"]["probes"]})
    assert sorted(harmonic.field_data["probe_frequencies_hz"]) == pytest.approx(probes)
    assert harmonic.field_data["frequencies_hz"] == pytest.approx(s["modal"]["frequencies_hz"])
    units = json.loads(bytes(harmonic.field_data["units"]).decode("utf-8"))
    assert set(units) == set(harmonic.point_data)
    assert units["u_per_G_40Hz_phase_deg"] == "deg"
    assert units["u_per_G_40Hz_amplitude"].startswith("m per G")


def test_probe_table_scales_linearly_with_level(small_run):
    _, _, out = small_run
    s = json.loads((out / "summary.json").read_text())
    rows = [r for r in s["harmonic"]["probes"] if r["frequency_hz"] == 40.0]
    ratio = [r["angular_velocity_deg_s"] / r["acceleration_g"] for r in rows]
    assert np.allclose(ratio, ratio[0], rtol=1e-12)


def test_version_and_check(capsys, small_run):
    with pytest.raises(SystemExit) as exc:
        main(["--version"])
    assert exc.value.code == 0
    assert "jerkfem" in capsys.readouterr().out
    assert main(["check", str(small_run[1])]) == 0
    assert "valid" in capsys.readouterr().out


BAD = [
    ("unknown key", "mesh: {element: hex8i, size: 1 mm, thickness_layers: 1}",
     "mesh: {element: hex8i, size: 1 mm, layers: 1}", "mesh.layers"),
    ("missing unit", "length: 20 mm", "length: '20'", "geometry.cantilever.length"),
    ("wrong dimension", "youngs_modulus: 195 GPa", "youngs_modulus: 195 mm",
     "material.youngs_modulus"),
    ("negative thickness", "thickness: 0.5 mm", "thickness: -0.5 mm",
     "geometry.cantilever.thickness"),
    ("empty pinball", "pinball_radius: 2 mm}", "pinball_radius: 0.01 mm}",
     "point_mass.pinball_radius"),
    ("poisson", "poisson_ratio: 0.27", "poisson_ratio: 0.6", "material.poisson_ratio"),
    ("mass outside strip", "position: [17 mm, 0 mm, 0.25 mm]",
     "position: [27 mm, 0 mm, 0.25 mm]", "point_mass.position"),
    ("yaml syntax", "name: small", "name: [small", "bad.yaml"),
]  # fmt: skip


@pytest.mark.parametrize(("what", "old", "new", "key"), BAD, ids=[b[0] for b in BAD])
def test_bad_input_gives_one_sentence_and_exit_2(tmp_path, capsys, what, old, new, key):
    assert old in SMALL
    case = tmp_path / "bad.yaml"
    case.write_text(SMALL.replace(old, new))
    out = tmp_path / "out"
    out.mkdir()
    (out / "summary.json").write_text('{"previous": true}')  # earlier results of jerkfem's
    (out / ".jerkfem-results.json").write_text('{"command": "run", "files": ["summary.json"]}')
    code = main(["run", str(case), "--out", str(out)])
    err = capsys.readouterr().err
    assert code == 2, err
    lines = [ln for ln in err.strip().splitlines() if ln.startswith("error:")]
    assert len(lines) == 1 and key in lines[0], err
    assert "Traceback" not in err
    assert (out / "summary.json").read_text() == '{"previous": true}'  # nothing lost
    assert sorted(p.name for p in out.iterdir()) == [".jerkfem-results.json", "summary.json"]
    assert sorted(p.name for p in tmp_path.iterdir()) == ["bad.yaml", "out"]


def test_unreadable_case_file(tmp_path, capsys):
    code = main(["run", str(tmp_path / "nope.yaml"), "--out", str(tmp_path / "o")])
    err = capsys.readouterr().err
    assert code == 2 and "nope.yaml" in err and "Traceback" not in err
    assert not (tmp_path / "o").exists()


def test_rerun_replaces_results_completely(small_run, tmp_path):
    _, case, _ = small_run
    out = tmp_path / "res"
    assert main(["run", str(case), "--out", str(out)]) == 0
    assert (out / "frf.csv").is_file()
    assert main(["run", str(case), "--out", str(out), "--set", "harmonic=null"]) == 0
    names = {p.name for p in out.iterdir()}
    assert "summary.json" in names and "frf.csv" not in names
    manifest = json.loads((out / ".jerkfem-results.json").read_text())
    assert names == {*manifest["files"], ".jerkfem-results.json"} and manifest["command"] == "run"
    assert not [p for p in Path(tmp_path).iterdir() if p.name.startswith(".jerkfem")]


def test_a_directory_with_a_users_file_is_refused_untouched(small_run, tmp_path, capsys):
    _, case, _ = small_run
    out = tmp_path / "res"
    out.mkdir()
    (out / "stale.txt").write_text("mine")
    assert main(["run", str(case), "--out", str(out), "--set", "harmonic=null"]) == 73
    err = capsys.readouterr().err.strip()
    assert err.startswith("error: --out") and "stale.txt" in err and "\n" not in err
    assert [p.name for p in out.iterdir()] == ["stale.txt"]


def test_debug_is_accepted_after_the_sub_command(tmp_path, capsys):
    """`jerkfem check CASE --debug` shows the traceback as `jerkfem --debug check CASE`
    does: the error is raised instead of becoming one line."""
    from fem.errors import JerkfemError

    missing = str(tmp_path / "none.yaml")
    assert main(["check", missing]) == 2
    assert capsys.readouterr().err.startswith("error: ")
    for argv in (["--debug", "check", missing], ["check", missing, "--debug"]):
        with pytest.raises(JerkfemError):
            main(argv)


HUGEPAGE_PROBE = """
import os, sys
sys.argv = ["jerkfem", "--version"]
import fem.cli
import numpy._core.multiarray as multiarray
print(os.environ["NUMPY_MADVISE_HUGEPAGE"], multiarray._get_madvise_hugepage())
"""


@pytest.mark.parametrize(("users", "expected"), [(None, "0 False"), ("1", "1 True")])
def test_the_program_turns_numpys_huge_page_advice_off_unless_the_user_set_it(users, expected):
    """fem/cli.py's HUGEPAGE_ADVICE (benchmarks/fresh_memory.py): the jerkfem process, and
    the workers it spawns, which inherit the environment, allocate without the advice."""
    env = {k: v for k, v in os.environ.items() if k != "NUMPY_MADVISE_HUGEPAGE"}
    if users is not None:
        env["NUMPY_MADVISE_HUGEPAGE"] = users
    out = subprocess.run([sys.executable, "-c", HUGEPAGE_PROBE], env=env, check=True,
                         capture_output=True, text=True).stdout  # fmt: skip
    assert out.split() == expected.split()


_SWALLOWED = """
import signal
from fem import cli
from fem.errors import Terminated
cli._install_handlers()
class Swallowing:
    def __del__(self):
        signal.raise_signal(signal.SIGTERM)
        for _ in range(100):  # the handler runs here, where its exception is "ignored"
            pass
try:
    Swallowing()
    for _ in range(10**7):
        pass
    print("ran on")
except Terminated:
    print("terminated")
"""


def test_a_signal_whose_exception_python_swallows_is_raised_again():
    """A SIGTERM handled inside a ``__del__`` or a gc callback raises Terminated where
    Python ignores exceptions (a study ran to its end ignoring SIGTERM that way, in
    Dask's gc callback); it is sent again and ends the command."""
    done = subprocess.run([sys.executable, "-c", _SWALLOWED], capture_output=True, text=True,
                          timeout=60)  # fmt: skip
    assert done.stdout.strip() == "terminated", done.stdout + done.stderr
    assert "Exception ignored" not in done.stderr, done.stderr
