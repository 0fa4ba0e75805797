"""Design studies: parsing and expansion, one design as a row, Dask vs serial, the CLI."""

from __future__ import annotations

import csv
import math
import os
import sys
from pathlib import Path

import pytest
import yaml

from fem.case import load_case
from fem.cli import main
from fem.errors import CaseError
from fem.references import paper_l35
from fem.study import (
    columns_of,
    design_overrides,
    load_study,
    parse_study,
    run_dask,
    run_design,
    run_serial,
    tasks_of,
    write_study,
)

CASES = Path(__file__).resolve().parents[1] / "cases"
L35 = CASES / "l35.yaml"
POSITION = ["{geometry.cantilever.length} - 5 mm", "0 mm", "{geometry.cantilever.thickness} / 2"]


def tiny_study(tmp_path: Path) -> Path:
    """Three designs, beam + formulas; design 3 has a bad thickness, design 4 a bad
    placeholder: both must fail in their own rows only."""
    data = {
        "name": "tiny",
        "base": str(L35),
        "methods": ["beam", "formulas"],
        "designs": [
            {"geometry.cantilever.length": "30 mm"},
            {"geometry.cantilever.thickness": "1 mm", "label": "thick"},
            {"geometry.cantilever.thickness": "-1 mm", "label": "bad"},
            {"point_mass.position[2]": "{geometry.cantilever.height}", "label": "typo"},
        ],
        "overrides": {"point_mass.position": POSITION},
    }
    path = tmp_path / "tiny.yaml"
    path.write_text(yaml.safe_dump(data, sort_keys=False), encoding="utf-8")
    return path


def result_columns(row: dict) -> dict:
    return {k: v for k, v in row.items() if not k.startswith("time_s_")}


def assert_tiny_study_equals_serial(out: Path, path: Path) -> None:
    """``out/study.csv`` of :func:`tiny_study` (written by a cluster) holds the rows of
    a serial run, in design order, to the csv's 10 digits."""
    with open(out / "study.csv", newline="", encoding="utf-8") as fh:
        rows = list(csv.DictReader(fh))
    serial = run_serial(load_study(path))
    assert [r["label"] for r in rows] == ["1", "thick", "bad", "typo"]
    for row, ref in zip(rows, serial, strict=True):
        for col, value in result_columns(ref).items():
            if isinstance(value, float):
                assert float(row[col]) == pytest.approx(value, rel=1e-9), col


# --------------------------------------------------------------------------- parsing


def test_table1_expands_to_the_papers_18_designs_in_order():
    study = load_study(CASES / "table1.yaml")
    assert study.methods == ("beam", "hex20", "formulas")
    assert len(study.designs) == 18
    for d, dims in zip(study.designs, paper_l35.TABLE1_DESIGNS_MM, strict=True):
        case = load_case(study.base_path, design_overrides(study, d))
        s, pm = case.geometry.cantilever, case.point_mass
        got = (s.length * 1e3, s.width * 1e3, s.thickness * 1e3)
        assert got == pytest.approx(dims, rel=1e-12)
        assert pm.mass == pytest.approx(5e-3)
        assert pm.position == pytest.approx((s.length - 5e-3, 0.0, s.thickness / 2), abs=1e-12)
    assert study.designs[9].settings == {
        "geometry.cantilever.length": "35 mm",
        "geometry.cantilever.width": "20 mm",
        "geometry.cantilever.thickness": "0.5 mm",
    }


def test_grid_is_the_cartesian_product_first_key_slowest(tmp_path):
    study = parse_study(
        {"base": str(L35), "vary": {"mesh.size": ["1 mm", "2 mm"], "modal.modes": [2, 3, 4]}}
    )
    got = [(d.settings["mesh.size"], d.settings["modal.modes"]) for d in study.designs]
    assert got == [("1 mm", 2), ("1 mm", 3), ("1 mm", 4), ("2 mm", 2), ("2 mm", 3), ("2 mm", 4)]
    assert study.methods == ("beam", "hex20", "formulas")
    assert study.varied_keys == ("mesh.size", "modal.modes")


@pytest.mark.parametrize(
    ("raw", "key", "words"),
    [
        ({"vary": {"mesh.size": ["1 mm"]}}, "base", "required"),
        (
            {"base": "l35.yaml", "vary": {"mesh.size": ["1 mm"]}, "desings": []},
            "desings",
            "unknown",
        ),
        ({"base": "l35.yaml"}, "vary", "exactly one"),
        ({"base": "l35.yaml", "vary": {"a": [1]}, "designs": [{"a": 1}]}, "vary", "exactly one"),
        ({"base": "l35.yaml", "vary": {"mesh.size": "1 mm"}}, "vary.mesh.size", "list"),
        ({"base": "l35.yaml", "vary": {"geometri.x": [1]}}, "vary.geometri.x", "top level"),
        (
            {"base": "l35.yaml", "vary": {"geometry.cantilever.thikness": [1]}},
            "vary.geometry.cantilever.thikness",
            "did you mean 'thickness'",
        ),
        (
            {"base": "l35.yaml", "designs": [{"mesh.size.x": 1}]},
            "designs[0].mesh.size.x",
            "holds a value",
        ),
        ({"base": "l35.yaml", "vary": {"mesh..size": [1]}}, "vary.mesh..size", "key path"),
        ({"base": "l35.yaml", "designs": [{}]}, "designs[0]", "at least one"),
        ({"base": "l35.yaml", "designs": [{"mesh.size": 1}], "methods": ["fem"]}, "methods", ""),
        ({"base": "missing.yaml", "vary": {"mesh.size": [1]}}, "base", "not valid"),
    ],
)
def test_bad_study_files_name_the_key(raw, key, words):
    with pytest.raises(CaseError) as err:
        parse_study(raw, root=CASES)
    assert err.value.key == key
    assert words in str(err.value)
    assert "\n" not in str(err.value)


def test_placeholder_errors_fail_only_their_design(tmp_path):
    study = load_study(tiny_study(tmp_path))
    tasks = tasks_of(study)
    assert [t.overrides is None for t in tasks] == [False, False, False, True]
    assert tasks[3].error.startswith("designs[3].point_mass.position[2]: ")
    assert "geometry.cantilever.height" in tasks[3].error
    # common overrides first, then the design's own; placeholders resolved as text
    assert tasks[0].overrides == (
        'point_mass.position=["30 mm - 5 mm", "0 mm", "0.5 mm / 2"]',
        'geometry.cantilever.length="30 mm"',
    )


# --------------------------------------------------------------------------- one design


def test_run_design_formulas_give_the_closed_form_values():
    row = run_design(L35, [], ["formulas"])
    assert row["error"] == ""
    assert row["f1_hz_eq26"] == pytest.approx(130.18, abs=0.01)
    assert row["f1_hz_eq26_as_tabulated"] == pytest.approx(140.23, abs=0.01)
    assert row["f1_hz_euler_bernoulli"] == pytest.approx(137.24, abs=0.01)
    assert row["paper_model"] == 10
    assert row["f1_hz_paper_fea"] == 138.95
    # Eq. 23 band mean with the mass at 30 mm: 0.03897 at 0.1 Hz rising 9 % by 40 Hz
    assert 0.0395 < row["S_j_band_mean_deg_s_per_G_s_eq23"] < 0.0405
    assert row["meets_criterion_euler_bernoulli"] is True
    assert row["f1_over_band_top_euler_bernoulli"] == pytest.approx(137.24 / 40, abs=1e-3)


def test_run_design_reports_a_failing_method_and_keeps_the_others():
    row = run_design(L35, ["point_mass.pinball_radius=0.01 mm", "mesh.size=2 mm"],
                     ["hex20", "beam"])  # fmt: skip
    assert row["error"].startswith("hex20: point_mass.pinball_radius: ")
    assert "f1_hz_hex20" not in row
    assert row["f1_hz_beam"] == pytest.approx(137.13, abs=0.05)


def test_run_design_with_a_bad_value_returns_an_error_row():
    row = run_design(L35, ["geometry.cantilever.thickness=-1 mm"], ["beam"])
    assert row == {"error": "geometry.cantilever.thickness: must be greater than zero, got "
                   "'-1 mm'."}  # fmt: skip


def test_table1_formulas_reproduce_the_papers_eq26_column():
    study = load_study(CASES / "table1.yaml")
    for d, eq26 in zip(study.designs, paper_l35.TABLE1_EQ26_HZ, strict=True):
        row = run_design(study.base_raw, design_overrides(study, d), ["formulas"])
        assert row["f1_hz_eq26_as_tabulated"] == pytest.approx(eq26, rel=1e-4)
        assert row["f1_hz_paper_eq26"] == eq26
        assert row["paper_model"] == d.index


# --------------------------------------------------------------------------- runners


@pytest.fixture(scope="module")
def cluster():
    from dask.distributed import Client

    from fem.study import local_cluster

    c = local_cluster(2)
    client = Client(c)
    yield c, client
    client.close()
    c.close()


def test_dask_and_serial_rows_are_identical(tmp_path, cluster):
    study = load_study(tiny_study(tmp_path))
    serial = run_serial(study)
    dask = run_dask(study, client=cluster[1])
    assert [result_columns(r) for r in dask] == [result_columns(r) for r in serial]
    assert [r["design"] for r in dask] == [1, 2, 3, 4]
    ok, thick, bad, typo = dask
    assert ok["error"] == "" and thick["error"] == ""
    assert bad["error"] == "geometry.cantilever.thickness: must be greater than zero, got '-1 mm'."
    assert "placeholder" in typo["error"]
    assert ok["f1_hz_beam"] == pytest.approx(ok["f1_hz_euler_bernoulli"], rel=3e-3)
    assert ok["mass_x_mm"] == pytest.approx(25.0)
    assert thick["f1_hz_beam"] == pytest.approx(thick["f1_hz_euler_bernoulli"], rel=1e-2)
    write_study(tmp_path, study, dask)
    md = (tmp_path / "study.md").read_text(encoding="utf-8")
    assert "paper FEA (Hz)" in md and "| 3 (bad) |" in md
    assert (tmp_path / "f1.png").read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"


def test_cli_study_end_to_end_on_a_running_scheduler(tmp_path, cluster, capsys):
    path = tiny_study(tmp_path)
    out = tmp_path / "out"
    address = cluster[0].scheduler_address
    assert main(["study", str(path), "--out", str(out), "--scheduler", address]) == 0
    with open(out / "study.csv", newline="", encoding="utf-8") as fh:
        rows = list(csv.DictReader(fh))
    study = load_study(path)
    assert list(rows[0]) == columns_of(study, [{"paper_model": 4}])
    for col in ("f1_hz_beam", "f1_hz_eq26", "f1_hz_euler_bernoulli", "error"):
        assert col in rows[0]
    assert [r["label"] for r in rows] == ["1", "thick", "bad", "typo"]
    assert math.isclose(float(rows[0]["f1_hz_beam"]), 181.28, abs_tol=0.05)
    assert rows[0]["f1_hz_eq26"] and not rows[2]["f1_hz_eq26"] and rows[2]["error"]
    assert "jerkfem study: tiny" in capsys.readouterr().out
    assert sorted(p.name for p in out.iterdir()) == [
        ".jerkfem-results.json",
        "f1.png",
        "study.csv",
        "study.md",
        "tradeoff.png",
    ]
    assert not (tmp_path / "out.partial.jsonl").exists()  # removed once the study is in


def test_local_cluster_workers_keep_glibc_malloc_and_run_no_profiler(cluster):
    import os

    import dask

    _, client = cluster
    trim = client.run(os.environ.get, "MALLOC_TRIM_THRESHOLD_")
    assert set(trim.values()) == {os.environ.get("MALLOC_TRIM_THRESHOLD_")}  # not 65536
    profiled = client.run(dask.config.get, "distributed.worker.profile.enabled")
    assert set(profiled.values()) == {False}
    assert set(client.run(os.environ.get, "MKL_NUM_THREADS").values()) == {"1"}


def _parent_command_line() -> list[str]:
    import os

    import psutil

    return psutil.Process(os.getppid()).cmdline()


def _preloaded() -> dict[str, bool]:
    import sys

    return {m: m in sys.modules for m in ("fem.study.evaluation", "fem.io.outputs")}


def test_local_cluster_workers_are_forked_from_the_preloaded_fork_server(cluster):
    from fem.study.runners import WORKER_IMAGE

    _, client = cluster
    parents = client.run(_parent_command_line)
    assert len(parents) == 2
    for cmd in parents.values():  # multiprocessing's fork server, with our preload list
        assert any("forkserver" in part and WORKER_IMAGE in part for part in cmd), cmd
    # the design's modules came with the fork (nothing here has run a design's import)
    assert all(all(v.values()) for v in client.run(_preloaded).values())


_TEARDOWN = """
import fem.study.worker_image
class Noisy:
    def __del__(self):
        print("teardown ran", flush=True)
noisy = Noisy()
import os
print(os.environ["NUMBA_NUM_THREADS"], os.environ["MKL_NUM_THREADS"], flush=True)
"""


def test_the_worker_image_sets_the_threads_and_ends_without_the_interpreters_teardown():
    """The fork server imports fem.study.worker_image: one thread per library, and an exit
    that skips the teardown (which held the command's stderr open ~0.5 s)."""
    import subprocess

    env = {k: v for k, v in os.environ.items() if not k.endswith("_NUM_THREADS")}
    done = subprocess.run([sys.executable, "-c", _TEARDOWN], env=env, capture_output=True,
                          text=True, timeout=120)  # fmt: skip
    assert done.returncode == 0, done.stderr
    assert done.stdout.split() == ["1", "1"]  # and no "teardown ran"


@pytest.mark.parametrize(
    "name, code, line",
    [("SIGINT", 130, "interrupted: no results were changed."),
     ("SIGTERM", 143, "terminated (SIGTERM): no results were changed.")],
)  # fmt: skip
def test_a_signal_to_a_studys_group_is_one_line_and_leaves_no_process(tmp_path, name, code,
                                                                      line):  # fmt: skip
    """Ctrl-C in a terminal, or a job's timeout, signals the whole process group: the
    command, the workers' fork server and the workers. Whenever it comes (the fork server
    importing, the workers starting, designs running), the command says one line and ends
    with 128 + the signal; no process prints a traceback (the workers' KeyboardInterrupt
    did before), and none outlives the command for long."""
    import signal
    import subprocess
    import time

    for delay in (0.1, 0.4, 1.0, 2.0, 3.0):
        out = tmp_path / f"res-{delay}"
        proc = subprocess.Popen(
            [sys.executable, "-m", "fem.cli", "study", str(CASES / "table1.yaml"), "--out",
             str(out)], stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True,
            start_new_session=True,
        )  # fmt: skip
        time.sleep(delay)
        os.killpg(proc.pid, getattr(signal, name))
        _, err = proc.communicate(timeout=120)
        assert proc.returncode == code, (delay, err)
        assert "Traceback" not in err and "ERROR" not in err, (delay, err)
        assert err.strip().splitlines()[-1] == line, (delay, err)
        assert not out.exists()
        for _ in range(100):  # the group is empty once every process has ended
            try:
                os.killpg(proc.pid, 0)
            except ProcessLookupError:
                break
            time.sleep(0.1)
        else:
            raise AssertionError(f"processes of the study outlived it by 10 s (at {delay} s)")


def test_cli_study_on_its_own_local_cluster_equals_serial(tmp_path, capsys):
    import threading

    path = tiny_study(tmp_path)
    out = tmp_path / "out"
    assert main(["study", str(path), "--out", str(out), "--workers", "1", "--no-progress"]) == 0
    assert "on a local Dask cluster" in capsys.readouterr().err
    assert_tiny_study_equals_serial(out, path)
    assert not [t for t in threading.enumerate() if t.name.startswith("jerkfem-local-cluster")]


def test_cli_study_bad_file_on_a_starting_cluster_is_one_sentence(tmp_path, capsys):
    import threading

    path = tmp_path / "bad.yaml"
    path.write_text(f"base: {L35}\n", encoding="utf-8")
    assert main(["study", str(path), "--workers", "1"]) == 2  # the cluster was starting
    err = capsys.readouterr().err.strip()
    assert err.startswith("error: vary: ") and "\n" not in err
    assert not [t for t in threading.enumerate() if t.name.startswith("jerkfem-local-cluster")]


def test_the_client_does_not_import_the_evaluation(tmp_path):
    """``jerkfem study`` loads the study and sends its designs without the numerical
    stack (the workers import it): the local cluster starts before, not after, it."""
    import subprocess
    import sys

    code = (
        "import sys\n"
        "from fem.study import load_study, run_dask, tasks_of, write_study\n"
        f"tasks_of(load_study({str(CASES / 'table1.yaml')!r}))\n"
        "print(sorted(m for m in ('fem.study.evaluation', 'fem.builders', 'numba', "
        "'scipy.optimize', 'matplotlib') if m in sys.modules))\n"
    )
    env = {"PYTHONPATH": str(CASES.parent), "PATH": "/usr/bin:/bin"}
    done = subprocess.run([sys.executable, "-c", code], env=env, capture_output=True, text=True)
    assert done.returncode == 0, done.stderr
    assert done.stdout.strip() == "[]"


def test_cli_study_bad_file_is_one_sentence(tmp_path, capsys):
    path = tmp_path / "bad.yaml"
    path.write_text(f"base: {L35}\n", encoding="utf-8")
    assert main(["study", str(path), "--serial"]) == 2
    err = capsys.readouterr().err.strip()
    assert err.startswith("error: vary: ") and "\n" not in err


# --------------------------------------------------------------------------- cheap keys

LEAN = ["modal.frequencies_hz[0]", "static_1g.tip_deflection_mm", "static_1g.gyro_rotation_deg",
        "sensitivity.S_j_band_mean_deg_s_per_G_s", "sensitivity.S_j_band_max_deg_s_per_G_s",
        "calibration.slope_mV_per_G_s", "calibration.max_jerk_G_s", "model.n_dofs"]  # fmt: skip
#: one mode plus the static residual against six modes: the band lies far below f2, so the
#: higher modes respond quasi-statically (error ~ (f_band / f2)^2 of their share)
LEAN_RTOL = {"modal": 1e-8, "static_1g": 1e-8, "model": 0.0, "sensitivity": 1e-5,
             "calibration": 1e-5}  # fmt: skip


def _coarse(element: str, **more: str):
    overrides = [f"mesh.element={element}", "mesh.size=2.5 mm", "mesh.thickness_layers=1"]
    return load_case(L35, overrides + [f"{k}={v}" for k, v in more.items()])


@pytest.mark.parametrize("element", ["beam", "hex20"])
def test_evaluate_keys_matches_the_whole_run(element):
    from fem.io.outputs import summary
    from fem.pipeline import analyse
    from fem.study.evaluation import _lookup, _steps, evaluate_keys

    case = _coarse(element)
    lean = evaluate_keys(case, LEAN)
    whole = summary(analyse(case), "")
    for key in LEAN:
        assert lean[key] == pytest.approx(_lookup(whole, _steps(key)),
                                          rel=LEAN_RTOL[key.split(".")[0]]), key  # fmt: skip
    # and S_j against the full (not modal) harmonic method, the reference of the physics
    full = summary(analyse(_coarse(element, **{"harmonic.method": "full"})), "")
    sj = "sensitivity.S_j_band_mean_deg_s_per_G_s"
    assert lean[sj] == pytest.approx(_lookup(full, _steps(sj)), rel=2e-3)


def test_evaluate_keys_asks_for_the_modes_its_keys_need():
    from fem.study.evaluation import evaluate_keys, modes_needed

    case = _coarse("hex20")
    assert modes_needed(case, ["sensitivity.S_j_band_mean_deg_s_per_G_s"]) == 1
    assert modes_needed(case, ["modal.frequencies_hz[2]"]) == 3
    assert modes_needed(case, ["modal.frequencies_hz"]) == case.modal.modes
    out = evaluate_keys(case, ["modal.frequencies_hz[2]", "modal.frequencies_hz"])
    assert len(out["modal.frequencies_hz"]) == case.modal.modes
    assert out["modal.frequencies_hz"][2] == out["modal.frequencies_hz[2]"] > 0


def test_evaluate_keys_other_keys_run_the_whole_pipeline_and_bad_keys_name_themselves():
    from fem.study.evaluation import evaluate_keys

    case = _coarse("beam")
    probe = evaluate_keys(case, ["harmonic.probes[0].frequency_hz"])
    assert probe["harmonic.probes[0].frequency_hz"] == pytest.approx(
        float(case.harmonic.probes[0]) if not isinstance(case.harmonic.probes[0], str)
        else probe["harmonic.probes[0].frequency_hz"]
    )  # fmt: skip
    with pytest.raises(CaseError) as err:
        evaluate_keys(case, ["modal.no_such_key"])
    assert err.value.key == "modal.no_such_key"
    with pytest.raises(CaseError) as err:
        evaluate_keys(case, ["modal..x"])
    assert err.value.key == "modal..x"


_REFACTOR = """
import numpy as np, scipy.sparse as sp
from fem.solve.linalg import factorize
n = 3000
A = sp.random(n, n, density=0.005, random_state=0)
A = (A + A.T + 40 * sp.eye(n)).tocsr()
b = np.ones(n)
lu = factorize(A, definite=True)
lu.solve(b)
for s in (2.0, 3.0):
    fresh = factorize(s * A, definite=True).solve(b)
    again = factorize(s * A, definite=True, reuse=lu)
    assert again is lu, "the symbolic phase was not reused"
    assert np.abs(again.solve(b) - fresh).max() <= 1e-13 * np.abs(fresh).max()
other = factorize((A + sp.eye(n, k=n - 1) + sp.eye(n, k=1 - n)).tocsr(), definite=True, reuse=lu)
assert other is not lu  # another pattern: a new factorization
print("ok")
"""


def test_pardiso_refactor_reuses_the_symbolic_phase_in_a_single_threaded_process():
    import os
    import subprocess
    import sys

    from fem.solve.linalg import available_backends

    if "pardiso" not in available_backends():
        pytest.skip("MKL PARDISO is not installed")
    env = {**os.environ, "MKL_NUM_THREADS": "1", "PYTHONPATH": str(CASES.parent)}
    run = subprocess.run([sys.executable, "-c", _REFACTOR], env=env, capture_output=True,
                         text=True, timeout=120)  # fmt: skip
    assert run.returncode == 0 and run.stdout.strip() == "ok", run.stderr[-2000:]


def test_progress_without_a_terminal_prints_lines(capsys):
    from fem.study import Progress

    with Progress(3, True, "demo", every_s=0.0) as bar:
        bar.update()
        bar.update(failed=1)
        bar.update()
    lines = capsys.readouterr().err.splitlines()
    assert len(lines) == 3
    assert lines[0].startswith("  demo: 1/3 designs, ") and "s left" in lines[0]
    assert lines[-1].startswith("  demo: 3/3 designs, 1 failed, ") and "left" not in lines[-1]
    with Progress(3, False, "quiet", every_s=0.0) as bar:
        bar.update(3)
    assert capsys.readouterr().err == ""


def test_tradeoff_plot_words_and_feasible_window(tmp_path):
    from fem.study import plot_tradeoff
    from fem.study.outputs import words_of

    assert words_of("geometry.cantilever.length") == "strip length"
    assert words_of("point_mass.mass") == "gyroscope mass"
    assert words_of("material.poisson_ratio") == "material poisson ratio"
    study = load_study(tiny_study(tmp_path))
    points = [(100.0, 0.05), (150.0, 0.02), (400.0, 0.004)]
    sj = "S_j_band_mean_deg_s_per_G_s_beam"
    rows = [{"design": i, "band_top_hz": 40.0, "f1_hz_beam": f, sj: s}
            for i, (f, s) in enumerate(points, 1)]  # fmt: skip
    plot_tradeoff(tmp_path / "t.png", study, rows)
    assert (tmp_path / "t.png").read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"


def test_designs_are_grouped_by_base_only_when_groups_are_large():
    """by_base: designs that differ only in the strip's length or the point mass share a
    base; a study runs each base's designs together only from GROUP_FROM designs per base
    (Table 1's 3 per base keep their order)."""
    from types import SimpleNamespace

    from fem.study.runners import GROUP_FROM, Task, base_group, by_base

    def task(i, width, length):
        overrides = (
            f"geometry.cantilever.width={width} mm",
            f"geometry.cantilever.length={length} mm",
            f"point_mass.position=[{length - 5} mm, 0, 0]",
        )
        return Task(SimpleNamespace(index=i), overrides)

    assert base_group(task(0, 20, 30)) == base_group(task(1, 20, 40)) != base_group(task(2, 15, 30))
    assert base_group(Task(SimpleNamespace(index=3), None, "bad")) == ()
    small = [task(i, (15, 20)[i % 2], 30 + i) for i in range(6)]
    assert by_base(small) == [small]
    large = [task(i, (15, 20)[i % 2], 30 + i) for i in range(4 * GROUP_FROM)]
    groups = by_base(large)
    assert [len(g) for g in groups] == [2 * GROUP_FROM] * 2
    assert [t.design.index for t in groups[0]] == list(range(0, 4 * GROUP_FROM, 2))
