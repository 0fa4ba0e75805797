"""jerkfem compare: two or more results directories side by side."""

from __future__ import annotations

import html
import json
from pathlib import Path

import pytest

from fem.cli import main

CASES = Path(__file__).resolve().parents[1] / "cases"
QUICK = ["--set", "mesh.element=beam", "--set", "output.render=false", "--set",
         "output.plots=false", "--set", "output.vtu=false"]  # fmt: skip


@pytest.fixture(scope="module")
def runs(tmp_path_factory) -> list[Path]:
    root = tmp_path_factory.mktemp("compare")
    out = []
    for name in ("l35", "l35-aluminium"):
        d = root / name
        assert main(["run", str(CASES / f"{name}.yaml"), "--out", str(d), *QUICK]) == 0
        out.append(d)
    return out


def test_the_terminal_shows_the_runs_side_by_side(runs, capsys) -> None:
    capsys.readouterr()
    assert main(["compare", *map(str, runs)]) == 0
    out = capsys.readouterr().out
    for heading in ("Design:", "Modes and static 1 G:", "Sensitivities:", "Design checks:"):
        assert heading in out
    summaries = [json.loads((d / "summary.json").read_text()) for d in runs]
    f1 = [s["modal"]["frequencies_hz"][0] for s in summaries]
    row = next(line for line in out.splitlines() if line.startswith("mode 1 (Hz)"))
    assert row.split()[3:] == [f"{f:.5g}" for f in f1]
    material = next(line for line in out.splitlines() if line.startswith("strip material"))
    assert "stainless-304" in material and "aluminium-6061-t6" in material
    if "max_von_mises_mpa" in summaries[0]["static_1g"]:  # runs that recover stresses
        stress = next(x for x in out.splitlines() if x.startswith("static 1 G largest von"))
        assert stress.split()[-2:] == [
            f"{s['static_1g']['max_von_mises_mpa']:.5g}" for s in summaries
        ]
    first = next(line for line in out.splitlines() if line.startswith("first_frequency"))
    assert first.split()[1:2] == ["pass:"] and "warn:" in first  # steel passes, aluminium not


def test_out_writes_one_self_contained_page(runs, tmp_path, capsys) -> None:
    out = tmp_path / "cmp"
    assert main(["compare", *map(str, runs), "--out", str(out)]) == 0
    page = (out / "compare.html").read_text()
    assert page.count("<table>") == 4 == page.count("<table>\n<tr><th>")
    text = html.unescape(page)
    assert "L-35-aluminium" in text and "jerk = gyroscope reading / S_j" in text
    assert 'src="http' not in page and "README" not in page
    assert sorted(p.name for p in out.iterdir()) == [".jerkfem-results.json", "compare.html"]


def test_a_directory_that_is_not_a_results_directory_is_refused(runs, tmp_path, capsys):
    foreign = tmp_path / "photos"
    foreign.mkdir()
    (foreign / "summary.json").write_text("{}")
    out = tmp_path / "cmp"
    capsys.readouterr()
    assert main(["compare", str(runs[0]), str(foreign), "--out", str(out)]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert err == [
        f"error: {str(foreign)!r} is not a jerkfem results directory (it has no summary.json "
        "and manifest of a run); give a directory that jerkfem run wrote."
    ]
    assert not out.exists()  # nothing written
    assert main(["compare", str(runs[0]), str(tmp_path / "nowhere")]) == 2
    assert "is not a directory" in capsys.readouterr().err
    assert main(["compare", str(runs[0])]) == 2
    assert "two or more results directories" in capsys.readouterr().err
