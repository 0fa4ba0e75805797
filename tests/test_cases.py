"""Every file in cases/ runs end to end, and its numbers stay what they were.

Each shipped case (the slow ones on a coarser mesh, as listed in ``RUNS``) is run through
the command line into a temporary directory, and every number of its ``summary.json``
(and of the study's ``study.csv``) is compared, to the solver's accuracy (``RUN_RTOL``,
``STUDY_RTOL``: far below any change of physics), with the copy in
``tests/data/baseline/`` that was made before the redesign of the package (issue 13) by
``python tests/test_cases.py --write-baseline`` at commit cdd1fa9. A number that changes
is a change of physics and must be explained, not re-baselined.

Keys that the redesign removed on purpose are listed in ``REMOVED``: the paper's numbers
appear only in cases that ask for the comparison with ``reference: paper-l35``.
"""

from __future__ import annotations

import csv
import json
import math
import sys
from pathlib import Path

import pytest
import yaml

ROOT = Path(__file__).resolve().parents[1]
BASELINE = ROOT / "tests" / "data" / "baseline"
NO_RENDER = ["--set", "output.render=false"]

#: name -> (case file, extra command-line arguments); every cases/*.yaml appears here
RUNS: dict[str, tuple[str, list[str]]] = {
    "l35": ("cases/l35.yaml", []),
    "l35-fabricated": ("cases/l35-fabricated.yaml", ["--set", "mesh.base_size=6 mm"]),
    "l35-aluminium": ("cases/l35-aluminium.yaml", []),
    "l35-abaqus": ("cases/l35-abaqus.yaml", []),
    "l35-gmsh-hex": ("cases/l35-gmsh-hex.yaml", []),
    "l35-gmsh-tet": ("cases/l35-gmsh-tet.yaml", []),
    "l35-beam": ("cases/l35.yaml", ["--set", "mesh.element=beam"]),
    "l35-structural": ("cases/l35.yaml", ["--set", "harmonic.damping={structural: 0.04}"]),
    "l35-transient": ("cases/l35-transient.yaml", ["--set", "name=L-35"]),
    "l35-shaker": ("cases/l35-shaker.yaml", ["--set", "mesh.element=beam"]),
}
#: runs compared with another run's baseline (the same design plus a new section: every
#: number the baseline has must be unchanged)
BASELINE_OF = {"l35-transient": "l35", "l35-shaker": "l35-beam"}
STUDIES = {"table1": "cases/table1.yaml"}
#: studies too large for the default tests: the first few designs of their grid run (no
#: baseline: each row must be error-free and its f1 near the exact Euler-Bernoulli one)
STUDY_SLICES = {"sweep-1000": ("cases/sweep-1000.yaml", 3)}
#: the study runs on a 2.5 mm hex20 mesh instead of 1 mm (same designs, same columns)
STUDY_OVERRIDES = {"mesh": {"element": "hex20", "size": "2.5 mm", "thickness_layers": 1}}

#: summary.json numbers are compared to 1e-7 relative: the eigen solve's numbers are as
#: accurate as the factorization's backward error allows (K's Cholesky: relative residual
#: 2e-11 on the L-35, i.e. f1 to ~1e-8 whatever ARPACK's tolerance), so a change of the
#: linear algebra moves them in the last digits without any change of the model. Measured
#: when the modal shift became 0 (session 5, the shift-invert factor of K itself, which
#: then gives the static solve directly instead of CG to 1e-9): f1 by 5.9e-9, the mode-1
#: probes by 1.4e-8, the band variation and the calibration intercept (differences of
#: nearby numbers) by up to 3.1e-8, the static numbers by 9e-10 (CG's own error: they
#: are exact to round-off now), the band S_j and the slopes by 1e-9 to 4e-9.
RUN_RTOL = 1e-7
#: an entry of a list (``modal.participation_factor_z[3]``) is round-off when it is this
#: small against the list's largest entry (a mode that does not move along z has a
#: participation of 1e-13 of the bending mode's, any digits): compared absolutely
LIST_NOISE = 1e-9
#: summary keys whose value changed on purpose (key -> why), not compared
CHANGED = {
    "modal.shift_rad2_s2": "the default modal shift is 0 since session 5 (was -1e-10 of the "
    "element frequency scale): a supported model factors K itself",
}
#: solver diagnostics: compared as below a bound, not as numbers
DIAGNOSTICS = {"modal.max_relative_residual": 1e-6}
#: summary keys (dotted prefixes) the redesign dropped on purpose, per case (or "*")
REMOVED: dict[str, tuple[str, ...]] = {
    "*": ("case.sha256", "case.source", "jerkfem_version"),
    "l35-fabricated": ("paper",),  # not the paper's design: no reference: key
}
#: study.csv columns that are not results (wall times)
STUDY_SKIP = ("time_s",)
#: study.csv is compared to 1e-8: its hex20 S_j comes from eigenvectors that ARPACK
#: converges to about 1e-10, and the BLAS thread count during the Lanczos iterations
#: (one thread since threadpoolctl also limits MKL) moves them by up to 1e-9
STUDY_RTOL = 1e-8
#: the FE methods' S_j and max-jerk columns come from one mode plus the static residual
#: since issue 17 (the study asks only for what its columns need; six modes before): within
#: 1e-5 of the six-mode numbers (measured 2e-7 .. 2e-6), as tests/test_study.py holds the
#: lean evaluation to the whole run. Their f1 comes from a Cholesky of K (no shift) and
#: a Lanczos run started at the static deflection: on the thin designs of this coarse
#: mesh (0.5 mm strip, 2.5 mm elements) ARPACK's relative residual is 5e-8 either way, so
#: f1 moves by up to 1.1e-8 (design 13; the Rayleigh quotients of the old and new modes
#: agree to 1e-9)
STUDY_RTOL_ONE_MODE = {"S_j_band_mean_": 1e-5, "max_jerk_G_s_beam": 1e-5,
                       "max_jerk_G_s_hex": 1e-5, "f1_hz_hex": 5e-8,
                       "f1_over_band_top_hex": 5e-8}  # fmt: skip


def _leaves(obj, prefix=""):
    if isinstance(obj, dict):
        for k, v in obj.items():
            yield from _leaves(v, f"{prefix}.{k}" if prefix else str(k))
    elif isinstance(obj, list):
        for i, v in enumerate(obj):
            yield from _leaves(v, f"{prefix}[{i}]")
    else:
        yield prefix, obj


def _same(a, b, rtol: float = 1e-10) -> bool:
    if isinstance(a, bool) or isinstance(b, bool) or not isinstance(a, (int, float)):
        return a == b
    if not isinstance(b, (int, float)):
        return False
    if math.isnan(a) and math.isnan(b):
        return True
    return math.isclose(a, b, rel_tol=rtol, abs_tol=1e-300)


def _list_scales(leaves: dict) -> dict[str, float]:
    """The largest magnitude of each list of numbers (by its key without ``[i]``)."""
    out: dict[str, float] = {}
    for k, v in leaves.items():
        head, bracket, _ = k.rpartition("[")
        if bracket and isinstance(v, (int, float)) and not isinstance(v, bool):
            out[head] = max(out.get(head, 0.0), abs(float(v)))
    return out


def _same_result(key: str, a, b, scales: dict[str, float]) -> bool:
    """``a`` (the baseline) and ``b`` agree as results: see RUN_RTOL, LIST_NOISE,
    CHANGED and DIAGNOSTICS."""
    if key in CHANGED:
        return True
    if key in DIAGNOSTICS:
        return isinstance(b, (int, float)) and 0.0 <= b <= DIAGNOSTICS[key]
    if _same(a, b, RUN_RTOL):
        return True
    head, bracket, _ = key.rpartition("[")
    numbers = all(isinstance(v, (int, float)) and not isinstance(v, bool) for v in (a, b))
    if bracket and numbers and head in scales:
        return abs(a - b) <= LIST_NOISE * scales[head]
    return False


def _removed(name: str, key: str) -> bool:
    prefixes = REMOVED["*"] + REMOVED.get(name, ())
    return any(key == p or key.startswith(p + ".") or key.startswith(p + "[") for p in prefixes)


def _run_case(name: str, out: Path) -> None:
    from fem.cli import main

    case, extra = RUNS[name]
    code = main(["run", str(ROOT / case), "--out", str(out), *NO_RENDER, *extra])
    assert code == 0, f"{case} {extra} exited {code}"


def _study_file(name: str, tmp: Path) -> Path:
    study = yaml.safe_load((ROOT / STUDIES[name]).read_text())
    study["base"] = str((ROOT / STUDIES[name]).parent / study["base"])
    study.setdefault("overrides", {}).update(STUDY_OVERRIDES)
    path = tmp / f"{name}.yaml"
    path.write_text(yaml.safe_dump(study, sort_keys=False))
    return path


def _run_study(name: str, tmp: Path, out: Path) -> None:
    from fem.cli import main

    code = main(["study", str(_study_file(name, tmp)), "--out", str(out), "--serial",
                 "--no-progress"])  # fmt: skip
    assert code == 0, f"{STUDIES[name]} exited {code}"


def test_every_case_file_is_covered():
    covered = {c for c, _ in RUNS.values()} | set(STUDIES.values())
    covered |= {c for c, _ in STUDY_SLICES.values()}
    shipped = {f"cases/{p.name}" for p in (ROOT / "cases").glob("*.yaml")}
    assert shipped <= covered, f"cases without an end-to-end run: {sorted(shipped - covered)}"


def test_the_baseline_comparison_can_fail():
    """The tolerances of :func:`_same_result` catch what they must: a relative change of
    3e-7, a list entry that is not round-off, a residual that is no longer small."""
    assert _same_result("f", 1.0, 1.0 + 5e-8, {})
    assert not _same_result("f", 1.0, 1.0 + 3e-7, {})
    scales = {"p": 0.08}
    assert _same_result("p[1]", 1e-14, -3e-14, scales)  # round-off of a 0.08 list
    assert not _same_result("p[1]", 1e-3, 1.1e-3, scales)
    assert not _same_result("modal.max_relative_residual", 4e-8, 1e-3, {})
    assert not _same_result("name", "L-35", "L-36", {})


@pytest.mark.parametrize("name", sorted(RUNS))
def test_case_summary_matches_baseline(name, tmp_path):
    _run_case(name, tmp_path / "out")
    new = dict(_leaves(json.loads((tmp_path / "out" / "summary.json").read_text())))
    old = dict(_leaves(json.loads((BASELINE / BASELINE_OF.get(name, name) / "summary.json")
                                  .read_text())))  # fmt: skip
    missing = [k for k in old if k not in new and not _removed(name, k)]
    assert not missing, f"{name}: keys lost since the baseline: {missing[:10]}"
    scales = _list_scales(old)
    changed = [(k, old[k], new[k]) for k in old if k in new and not _removed(name, k)
               and not _same_result(k, old[k], new[k], scales)]  # fmt: skip
    assert not changed, f"{name}: values changed since the baseline: {changed[:10]}"
    back = [k for k in new if _removed(name, k) and not _removed("*", k)]
    assert not back, f"{name}: keys that should be gone are back: {back[:10]}"


@pytest.mark.parametrize("name", sorted(STUDIES))
def test_study_matches_baseline(name, tmp_path):
    _run_study(name, tmp_path, tmp_path / "out")
    with open(tmp_path / "out" / "study.csv", newline="") as fh:
        new = list(csv.DictReader(fh))
    with open(BASELINE / name / "study.csv", newline="") as fh:
        old = list(csv.DictReader(fh))
    assert len(new) == len(old)
    for row_old, row_new in zip(old, new, strict=True):
        for col, value in row_old.items():
            if col.startswith(STUDY_SKIP):
                continue
            assert col in row_new, f"{name}: column {col} lost"
            a, b = value, row_new[col]
            try:
                rtol = next((t for p, t in STUDY_RTOL_ONE_MODE.items() if col.startswith(p)
                             and not col.endswith("_eq23")), STUDY_RTOL)  # fmt: skip
                same = _same(float(a), float(b), rtol)
            except ValueError:
                same = a == b
            assert same, f"{name} design {row_old['design']}: {col} {a} -> {b}"


@pytest.mark.parametrize("name", sorted(STUDY_SLICES))
def test_study_slice_runs(name, tmp_path):
    from fem.cli import main
    from fem.study import load_study

    source, n = STUDY_SLICES[name]
    full = load_study(ROOT / source)
    study = yaml.safe_load((ROOT / source).read_text())
    study["base"] = str((ROOT / source).parent / study["base"])
    study.pop("vary")
    study["designs"] = [d.settings for d in full.designs[:n]]
    study["overrides"].update(STUDY_OVERRIDES)
    path = tmp_path / f"{name}.yaml"
    path.write_text(yaml.safe_dump(study, sort_keys=False))
    out = tmp_path / "out"
    assert main(["study", str(path), "--out", str(out), "--serial", "--no-progress"]) == 0
    with open(out / "study.csv", newline="") as fh:
        rows = list(csv.DictReader(fh))
    assert len(rows) == n and not any(r["error"] for r in rows)
    element = next(m for m in full.methods if m != "formulas")
    for r in rows:
        assert float(r[f"f1_hz_{element}"]) == pytest.approx(
            float(r["f1_hz_euler_bernoulli"]), rel=0.08
        )  # fmt: skip


def _write_baseline() -> None:  # pragma: no cover - run by hand, once, before a redesign
    import shutil
    import tempfile

    for name in RUNS:
        with tempfile.TemporaryDirectory() as tmp:
            _run_case(name, Path(tmp) / "out")
            (BASELINE / name).mkdir(parents=True, exist_ok=True)
            shutil.copy(Path(tmp) / "out" / "summary.json", BASELINE / name / "summary.json")
    for name in STUDIES:
        with tempfile.TemporaryDirectory() as tmp:
            _run_study(name, Path(tmp), Path(tmp) / "out")
            (BASELINE / name).mkdir(parents=True, exist_ok=True)
            shutil.copy(Path(tmp) / "out" / "study.csv", BASELINE / name / "study.csv")


if __name__ == "__main__":  # pragma: no cover
    if sys.argv[1:] == ["--write-baseline"]:
        sys.path.insert(0, str(ROOT))
        _write_baseline()
    else:
        sys.exit("usage: python tests/test_cases.py --write-baseline")
