"""The transient analysis from the command line: ``jerkfem run`` with a transient section
writes transient.csv, transient.png and the summary keys; ``jerkfem transient`` writes one
row per record; a bad record is one sentence, exit 2, nothing written."""

import csv
import json

import numpy as np
import pytest

from fem.cli import main
from fem.transient.examples import example_record
from fem.transient.outputs import SUMMARY_KEYS

COARSE = ["--set", "mesh.size=2.5 mm", "--set", "harmonic.points=61"]


def _sine_csv(path):
    t = np.arange(0, 3.0, 2e-3)
    rows = "\n".join(f"{x:.4f},{0.2 * np.sin(2 * np.pi * 8 * x):.8g}" for x in t)
    path.write_text(f"time_s,accel_g\n{rows}\n")
    return path


def test_run_writes_the_transient_files(tmp_path):
    out = tmp_path / "r"
    args = ["run", "cases/l35-transient.yaml", *COARSE, "--set", "output.render=false"]
    assert main([*args, "--set", "output.vtu=false", "--out", str(out)]) == 0
    summary = json.loads((out / "summary.json").read_text())["transient"]
    assert set(SUMMARY_KEYS) <= set(summary)
    assert summary["peak_ground_acceleration_g"] == pytest.approx(0.5)
    assert summary["saturated"] is False
    assert "AKT013" in summary["record"] and "baseline corrected" in summary["processing"][0]
    with open(out / "transient.csv") as fh:
        header = next(csv.reader(fh))
    assert header[:3] == ["time_s", "ground_acceleration_g", "true_jerk_G_s"]
    assert "jerk_estimate_G_s" in header and "accelerometer_jerk_G_s" in header
    assert (out / "transient.png").stat().st_size > 10_000
    # both reports carry the time-domain section with the summary's numbers
    report = (out / "report.md").read_text()
    assert "## Time domain" in report and "AKT013" in report
    error_pct = summary["jerk_rms_error_pct"]
    rms = f"| gyroscope jerk: RMS error in the band (%) | {error_pct:.5g} |"
    assert rms in report
    page = (out / "report.html").read_text()
    assert 'id="transient"' in page and "minimum detectable jerk" in page
    assert page.count("data:image/png;base64") >= 4  # bode, levels, calibration, transient


def test_transient_command_one_row_per_record(tmp_path, capsys):
    out = tmp_path / "t"
    sine = _sine_csv(tmp_path / "sine.csv")
    args = ["transient", "cases/l35-transient.yaml", str(example_record("knet_akita")), str(sine)]
    assert main([*args, *COARSE, "--out", str(out)]) == 0
    with open(out / "transients.csv") as fh:
        rows = list(csv.DictReader(fh))
    assert [r["record"] for r in rows] == [str(example_record("knet_akita")), str(sine)]
    assert float(rows[1]["peak_ground_acceleration_g"]) == pytest.approx(0.5)
    assert (out / "transient-2.csv").exists()
    assert "peak jerk" in capsys.readouterr().out


def test_a_bad_record_is_one_sentence_and_nothing_is_written(tmp_path, capsys):
    out = tmp_path / "t"  # a new directory: a failed run must not create it
    bad = tmp_path / "bad.csv"
    bad.write_text("time_s,accel_furlong\n0,1\n0.01,2\n")
    args = ["transient", "cases/l35-transient.yaml", str(bad), *COARSE, "--out", str(out)]
    assert main(args) == 2
    err = capsys.readouterr().err.strip().splitlines()[-1]
    assert err.startswith(f"error: record {bad}:") and "accel_g" in err
    assert sorted(p.name for p in tmp_path.iterdir()) == ["bad.csv"]
    run = ["run", "cases/l35-transient.yaml", "--set", f"transient.record={bad}", *COARSE]
    assert main([*run, "--out", str(out)]) == 2
    assert sorted(p.name for p in tmp_path.iterdir()) == ["bad.csv"]
