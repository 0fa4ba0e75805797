"""Hardening: mutated case files, absurd sizes, unconstrained models, singular shifts,
NaN results, interrupted runs and reproducibility."""

from __future__ import annotations

import copy
import json
import math
import signal
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pytest
import scipy.sparse as sp
import yaml
from conftest import SMALL_CASE
from hypothesis import HealthCheck, assume, given, settings
from hypothesis import strategies as st

from fem.assembly import assemble
from fem.case import load_case
from fem.cli import main
from fem.errors import CaseError, SolverError
from fem.io.files import write_csv, write_json
from fem.material import IsotropicMaterial
from fem.mesh.grid import box_mesh
from fem.resources import rigid_body_modes
from fem.solve.modal import factor_shifted, solve_modal

ROOT = Path(__file__).resolve().parents[1]
#: the shipped case files (not the study files: those have a ``base:`` case)
SHIPPED = sorted(p for p in (ROOT / "cases").glob("*.yaml")
                 if "base" not in yaml.safe_load(p.read_text()))  # fmt: skip


def _paths(node, prefix=""):
    """Every key path of a nested mapping/list (dotted, list items as [i])."""
    out = []
    if isinstance(node, dict):
        for k, v in node.items():
            p = f"{prefix}.{k}" if prefix else str(k)
            out.append(p)
            out += _paths(v, p)
    elif isinstance(node, list):
        for i, v in enumerate(node):
            p = f"{prefix}[{i}]"
            out.append(p)
            out += _paths(v, p)
    return out


def _split(path):
    parts = []
    for tok in path.split("."):
        while "[" in tok:
            head, rest = tok.split("[", 1)
            if head:
                parts.append(head)
            idx, tok = rest.split("]", 1)
            parts.append(int(idx))
        if tok:
            parts.append(tok)
    return parts


def _parent(raw, path):
    parts = _split(path)
    node = raw
    for p in parts[:-1]:
        node = node[p]
    return node, parts[-1]


WRONG = st.sampled_from(
    [-1, 0, -0.5, "abc", "5 GPa", "3 kg", "12", float("nan"), float("inf"), 1e300, [], {},
     True, None, "1e400 mm", [1, 2, 3], "-3 mm", "mode_99"]
)  # fmt: skip


@settings(max_examples=60, deadline=None, suppress_health_check=[HealthCheck.too_slow,
          HealthCheck.function_scoped_fixture])  # fmt: skip
@given(
    case_file=st.sampled_from(SHIPPED),
    action=st.sampled_from(["delete", "replace", "unknown"]),
    pick=st.integers(min_value=0, max_value=10_000),
    value=WRONG,
)
def test_mutated_case_fails_cleanly_and_writes_nothing(tmp_path_factory, capsys, case_file,
                                                       action, pick, value):  # fmt: skip
    raw = yaml.safe_load(case_file.read_text())
    paths = _paths(raw)
    path = paths[pick % len(paths)]
    mutated = copy.deepcopy(raw)
    parent, key = _parent(mutated, path)
    if action == "delete":
        del parent[key]
    elif action == "replace":
        parent[key] = value
    else:
        if not isinstance(parent[key], dict):
            parent, key = _parent(mutated, path.rsplit(".", 1)[0] if "." in path else path)
            assume(isinstance(parent, dict))
        target = parent[key] if isinstance(parent[key], dict) else parent
        target["not_a_key"] = 1
    d = tmp_path_factory.mktemp("mut")
    f = d / "case.yaml"
    f.write_text(yaml.safe_dump(mutated))
    try:
        load_case(f)
    except CaseError:
        pass
    else:
        assume(False)  # still a valid case (e.g. an optional key deleted): nothing to check
    out = d / "out"
    capsys.readouterr()
    code = main(["run", str(f), "--out", str(out)])
    err = capsys.readouterr().err
    assert code == 2, err
    lines = [ln for ln in err.splitlines() if ln.strip()]
    assert len(lines) == 1 and lines[0].startswith("error: "), err
    assert "Traceback" not in err
    top = path.split(".")[0].split("[")[0]
    assert top in lines[0] or "case.yaml" in lines[0], (path, lines[0])
    assert not out.exists()


def test_yaml_garbage_is_one_sentence(tmp_path, capsys):
    f = tmp_path / "g.yaml"
    f.write_bytes(b"name: x\n\tgeometry: [\x00\xff")
    assert main(["run", str(f), "--out", str(tmp_path / "o")]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "g.yaml" in err[0]
    assert not (tmp_path / "o").exists()


@pytest.mark.parametrize(
    ("override", "needle"),
    [("mesh.size=1e-6", "mesh.size"), ("geometry.cantilever.length=35", "cantilever.length")],
)
def test_absurd_model_sizes_are_refused_before_meshing(tmp_path, capsys, override, needle):
    """A bare number is SI: 'length: 35' is 35 m. The estimate stops it in milliseconds."""
    t0 = time.perf_counter()
    code = main(["run", str(ROOT / "cases/l35.yaml"), "--set", override,
                 "--out", str(tmp_path / "o")])  # fmt: skip
    err = capsys.readouterr().err
    assert code == 2 and needle in err and "Traceback" not in err
    assert time.perf_counter() - t0 < 20
    assert not (tmp_path / "o").exists()


def _free_bar():
    mesh = box_mesh(0.1, 0.01, 0.002, 10, 2, 1, "hexahedron")
    return assemble(mesh, "hex8i", [IsotropicMaterial(200e9, 0.3, 7800.0)])


def test_rigid_body_modes_are_detected():
    K, M = _free_bar()
    modal = solve_modal(K, M, 8)
    assert rigid_body_modes(modal.eigenvalues, K, M).tolist() == [0, 1, 2, 3, 4, 5]
    fixed = np.arange(12)  # clamp four nodes at one end
    free = np.setdiff1d(np.arange(K.shape[0]), fixed)
    Kc, Mc = K[free][:, free], M[free][:, free]
    modal = solve_modal(Kc, Mc, 4)
    assert rigid_body_modes(modal.eigenvalues, Kc, Mc).size == 0


def test_single_node_pinball_is_reported(tmp_path, capsys):
    """A pinball that catches one node leaves the mass's rotation undefined (a mechanism):
    it is refused with the key to change, before any solve."""
    code = main(["run", str(ROOT / "cases/l35.yaml"), "--out", str(tmp_path / "o"),
                 "--set", "point_mass.pinball_radius=0.26 mm",
                 "--set", "point_mass.position=[35 mm, 0 mm, 0.25 mm]",
                 "--set", "mesh.element=hex8i", "--set", "harmonic=null"])  # fmt: skip
    err = capsys.readouterr().err
    assert code == 2 and "pinball" in err and "Traceback" not in err


def test_shift_on_an_eigenvalue_is_moved():
    K = sp.diags([1.0, 2.0, 3.0, 4.0]).tocsr()
    M = sp.identity(4, format="csr")
    lu, sigma = factor_shifted(K, M, 2.0)
    assert sigma != 2.0 and abs(sigma - 2.0) < 0.1
    modal = solve_modal(K, M, 2, shift=sigma, factorization=lu)
    assert np.allclose(np.sort(modal.eigenvalues), [2.0, 3.0] if sigma > 2 else [1.0, 2.0])


def test_nan_is_an_error_never_a_file(tmp_path):
    with pytest.raises(SolverError):
        write_json(tmp_path / "s.json", {"a": [1.0, math.nan]})
    with pytest.raises(SolverError):
        write_csv(tmp_path / "t.csv", {"x": np.array([1.0, np.inf])})
    assert list(tmp_path.iterdir()) == []


SMALL = SMALL_CASE.replace("points: 61", "points: POINTS")


def _run(case: Path, out: Path, **kw):
    return subprocess.Popen(
        [sys.executable, "-m", "fem.cli", "run", str(case), "--out", str(out)],
        stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL, cwd=case.parent, **kw,
    )  # fmt: skip


def _state(out: Path):
    s = json.loads((out / "summary.json").read_text())
    rows = len((out / "frf.csv").read_text().splitlines()) - 1
    assert rows == s["harmonic"]["n_frequencies"]  # files belong to one run
    return s["case"]["sha256"], sorted(p.name for p in out.iterdir())


@pytest.mark.parametrize("sig", [signal.SIGINT, signal.SIGKILL], ids=["SIGINT", "SIGKILL"])
def test_interrupted_run_leaves_previous_results_complete(tmp_path, sig):
    old, new = tmp_path / "old.yaml", tmp_path / "new.yaml"
    old.write_text(SMALL.replace("POINTS", "31"))
    new.write_text(SMALL.replace("POINTS", "91"))
    out = tmp_path / "res"
    assert _run(old, out).wait(timeout=300) == 0
    before = _state(out)
    for delay in (0.3, 1.5, None):  # early, mid-run, and the moment staging appears
        p = _run(new, out)
        t0 = time.time()
        if delay is None:
            while not list(tmp_path.glob(".jerkfem-staging-*")) and p.poll() is None:
                if time.time() - t0 > 120:
                    break
                time.sleep(0.01)
        else:
            time.sleep(delay)
        p.send_signal(sig)
        p.wait(timeout=120)
        after = _state(out)
        assert after == before or after[0] != before[0]  # the old run, or the complete new one
        if after != before:
            before = after
    # the next complete run cleans any staging directory a killed run left behind
    assert _run(old, out).wait(timeout=300) == 0
    assert not list(tmp_path.glob(".jerkfem-*"))


def test_two_runs_give_identical_summaries(tmp_path):
    case = tmp_path / "c.yaml"
    case.write_text(SMALL.replace("POINTS", "31"))
    outs = [tmp_path / "a", tmp_path / "b"]
    for o in outs:
        assert main(["run", str(case), "--out", str(o)]) == 0
    a, b = (json.loads((o / "summary.json").read_text()) for o in outs)
    assert a == b
    assert a["jerkfem_version"] and len(a["case"]["sha256"]) == 64


def test_under_constrained_imported_model_is_reported(tmp_path, capsys):
    """Fixing a single node of an imported mesh leaves three rigid rotations: found by the
    eigen solve and reported as such, not returned as 'modes'."""
    code = main(["run", str(ROOT / "cases/l35-gmsh-hex.yaml"), "--out", str(tmp_path / "o"),
                 "--set", "mesh.sets.fixed={point: [-5 mm, 0 mm, -9.75 mm]}",
                 "--set", "harmonic=null"])  # fmt: skip
    err = capsys.readouterr().err
    assert code == 2, err
    assert "not fully constrained" in err and "Traceback" not in err
    assert not (tmp_path / "o").exists()
