"""``jerkfem fit``: bounded least squares recovers known parameters from synthetic targets,
fitted.yaml runs and reproduces them, trade-offs and unreachable targets are named, bad
arguments are one sentence with exit 2; and the point mass's position can follow the
strip ({from_tip: ...}, {above_surface: ...})."""

from __future__ import annotations

import json
import re
from pathlib import Path

import numpy as np
import pytest

from fem.case import load_case
from fem.cli import main
from fem.errors import CaseError
from fem.fit import key_unit, parse_target
from fem.pipeline import analyse
from tests.conftest import SMALL_CASE

L35 = Path("cases/l35.yaml")


def _beam_case(tmp_path: Path, position: str = "[30 mm, 0 mm, 0.25 mm]") -> Path:
    """The L-35 case file on the beam element, its comments kept, no figures."""
    text = L35.read_text()
    text = text.replace("element: hex20", "element: beam")
    text = text.replace("position: [30 mm, 0 mm, 0.25 mm]", f"position: {position}")
    text += "output: {vtu: false, plots: false, render: false}\n"
    path = tmp_path / "l35-beam.yaml"
    path.write_text(text)
    return path


def _f1(path: Path, overrides=()) -> float:
    case = load_case(path, ["harmonic=null", "modal.modes=1", *overrides])
    return float(analyse(case).modal.frequencies_hz[0])


def _fit(args: list[str], out: Path) -> dict:
    assert main(["fit", *args, "--out", str(out)]) == 0
    return json.loads((out / "fit.json").read_text())


def test_fit_recovers_a_known_mass_and_fitted_yaml_reproduces_it(tmp_path, capsys):
    case = _beam_case(tmp_path)
    f_target = _f1(case, ["point_mass.mass=7.3 g"])
    out = tmp_path / "fit"
    target = f"modal.frequencies_hz[0]={f_target!r} Hz"
    # the case's 5 g is the lower bound: the search starts on it
    record = _fit([str(case), "--target", target, "--vary", "point_mass.mass=5 g..10 g"], out)
    (param,) = record["parameters"]
    assert param["start"] == pytest.approx(5.0)
    assert param["value"] == pytest.approx(7.3, rel=1e-5)
    assert param["at_bound"] is None
    (aim,) = record["targets"]
    assert abs(aim["residual"]) < 1e-7
    # f ~ 1 / sqrt(m + m_eff): the elasticity is -m / (2 (m + m_eff)), between -0.5 and 0
    elasticity = record["sensitivity"]["elasticity"][0][0]
    assert -0.5 < elasticity < -0.3
    assert record["identifiability"]["rank"] == 1 and record["warnings"] == []
    assert re.search(r"point_mass.mass = 7\.(29999|30000)\d* g", capsys.readouterr().out)
    # fitted.yaml: the same file with the mass replaced, its comments kept; it runs as is
    fitted = (out / "fitted.yaml").read_text()
    assert "# The paper's L-35 finite-element model" in fitted
    assert re.search(r"\n  mass: 7\.(29999|30000)\d* g\n", fitted) and "mass: 5 g" not in fitted
    run = tmp_path / "run"
    assert main(["run", str(out / "fitted.yaml"), "--set", "harmonic=null", "--out", str(run)]) == 0
    summary = json.loads((run / "summary.json").read_text())
    assert summary["modal"]["frequencies_hz"][0] == pytest.approx(f_target, rel=1e-7)
    assert "# Fit of L-35" in (out / "report.md").read_text()


def test_design_length_for_200_hz_with_the_mass_following_the_tip(tmp_path):
    case = _beam_case(tmp_path, "[{from_tip: 5 mm}, 0 mm, {above_surface: 0 mm}]")
    out = tmp_path / "design"
    args = [str(case), "--target", "modal.frequencies_hz[0]=200 Hz"]
    record = _fit([*args, "--vary", "geometry.cantilever.length=20 mm..40 mm"], out)
    length_mm = record["parameters"][0]["value"]
    assert 20 < length_mm < 35  # stiffer than the 35 mm L-35 (137 Hz on beams)
    assert record["targets"][0]["value"] == pytest.approx(200, rel=1e-6)
    fitted = load_case(out / "fitted.yaml")
    assert fitted.geometry.cantilever.length == pytest.approx(length_mm * 1e-3, rel=1e-8)
    assert fitted.point_mass.position[0] == pytest.approx(length_mm * 1e-3 - 5e-3, rel=1e-8)
    assert _f1(out / "fitted.yaml") == pytest.approx(200, rel=1e-6)


def test_two_parameters_against_one_frequency_trade_off(tmp_path):
    case = _beam_case(tmp_path, "[{from_tip: 5 mm}, 0 mm, 0.25 mm]")
    args = [str(case), "--target", "modal.frequencies_hz[0]=120 Hz"]
    args += [
        "--vary",
        "point_mass.mass=3 g..10 g",
        "--vary",
        "geometry.cantilever.length=30 mm..40 mm",
    ]
    record = _fit(args, tmp_path / "two")
    assert abs(record["targets"][0]["residual"]) < 1e-6
    ident = record["identifiability"]
    assert ident["rank"] == 1
    assert abs(ident["correlation"][0][1]) > 0.99
    (warning,) = record["warnings"]
    assert "point_mass.mass and geometry.cantilever.length trade off" in warning


def test_unreachable_target_names_the_bound(tmp_path):
    case = _beam_case(tmp_path)
    args = [str(case), "--target", "modal.frequencies_hz[0]=60 Hz"]
    record = _fit([*args, "--vary", "point_mass.mass=3 g..10 g"], tmp_path / "far")
    param = record["parameters"][0]
    assert param["at_bound"] == "upper" and param["value"] == pytest.approx(10.0)
    assert record["targets"][0]["value"] > 90  # 10 g on the L-35 strip: about 100 Hz
    (warning,) = record["warnings"]
    assert "cannot be reached inside the bounds" in warning
    assert "point_mass.mass at its upper bound (10 g)" in warning


def test_target_from_a_calibration_results_directory(tmp_path):
    cal = tmp_path / "cal"
    cal.mkdir()
    experimental = {"natural_frequency_hz": 0.12, "S_j_band_mean_deg_s_per_G_s": 0.05}
    (cal / "summary.json").write_text(json.dumps({"experimental": experimental}))
    target = parse_target(f"modal.frequencies_hz[0]={cal}:experimental.natural_frequency_hz")
    assert (target.key, target.value, target.unit) == ("modal.frequencies_hz[0]", 0.12, "Hz")
    sj = parse_target(f"sensitivity.S_j_band_mean_deg_s_per_G_s={cal}/summary.json:"
                      "experimental.S_j_band_mean_deg_s_per_G_s")  # fmt: skip
    assert sj.value == 0.05 and sj.unit == "(deg/s)/(G/s)"
    # mV and deg/s need the gyroscope's sensitivity: not converted
    with pytest.raises(CaseError, match=r"is in \(deg/s\)/\(G/s\) and the target key in mV"):
        parse_target(f"sensitivity.S_j_band_mean_mV_per_G_s={cal}:"
                     "experimental.S_j_band_mean_deg_s_per_G_s")  # fmt: skip


def test_finish_on_the_solid_element_recovers_its_own_parameter(tmp_path):
    """The search runs on beams, the answer on the case's hex8i model: the mass that gives
    hex8i's own frequency (not the beam's) is recovered."""
    case = tmp_path / "small.yaml"
    case.write_text(SMALL_CASE.replace("output: {plots: true}", "output: {plots: false}"))
    f_target = _f1(case, ["point_mass.mass=1.6 g"])
    out = tmp_path / "solid"
    target = f"modal.frequencies_hz[0]={f_target!r} Hz"
    record = _fit([str(case), "--target", target, "--vary", "point_mass.mass=1 g..3 g"], out)
    assert record["element"] == "hex8i" and record["search_element"] == "beam"
    assert record["parameters"][0]["value"] == pytest.approx(1.6, rel=1e-4)
    beam_optimum = record["parameters"][0]["search_value"]
    assert abs(beam_optimum / 1.6 - 1) > 1e-3  # the finish did move the answer
    assert record["evaluations"]["hex8i"] <= 12


def test_sweep_targets_keep_the_sweep(tmp_path):
    """A sensitivity target runs the harmonic sweep; a mass that raises S_j is found."""
    case = _beam_case(tmp_path)
    s_j = load_case(case, ["point_mass.mass=6 g"])
    s_j_target = float(analyse(s_j).harmonic.band.mean)
    target = f"sensitivity.S_j_band_mean_deg_s_per_G_s={s_j_target!r}"
    record = _fit(
        [str(case), "--target", target, "--vary", "point_mass.mass=3 g..10 g"], tmp_path / "s"
    )
    assert record["parameters"][0]["value"] == pytest.approx(6.0, rel=1e-4)


def test_summary_key_units():
    assert key_unit("modal.frequencies_hz[0]") == "Hz"
    assert key_unit("sensitivity.S_j_band_mean_deg_s_per_G_s") == "(deg/s)/(G/s)"
    assert key_unit("calibration.slope_mV_per_G_s") == "mV/(G/s)"
    assert key_unit("static_1g.tip_deflection_mm") == "mm"
    assert key_unit("modal.effective_mass_kg_z[0]") == "kg"
    assert key_unit("calibration.r_squared") == ""
    assert parse_target("modal.frequencies_hz[0]=0.111 kHz").value == pytest.approx(111)
    assert parse_target("static_1g.tip_deflection_mm=2 um").value == pytest.approx(0.002)


def test_position_relative_to_the_strip():
    base = ["point_mass.position=[{from_tip: 5 mm}, 0 mm, {above_surface: 1 mm}]"]
    case = load_case(L35, [*base, "geometry.cantilever.length=30 mm"])
    assert case.point_mass.position == pytest.approx((25e-3, 0.0, 1.25e-3))
    bottom = load_case(L35, [*base, "point_mass.surface=bottom"])
    assert bottom.point_mass.position[2] == pytest.approx(-1.25e-3)
    with pytest.raises(CaseError, match=r"^point_mass.position\[0\]: x = -5 mm lies off"):
        load_case(L35, ["point_mass.position[0]={from_tip: 40 mm}"])
    with pytest.raises(CaseError, match=r"^point_mass.position\[0\]\.from_tip: expected a length"):
        load_case(L35, ["point_mass.position[0]={from_tip: 5 g}"])
    with pytest.raises(CaseError, match=r"^point_mass.position\[2\]: expected a length or \{above"):
        load_case(L35, ["point_mass.position[2]={above: 0 mm}"])
    with pytest.raises(CaseError, match=r"above_surface: a height above the surface needs"):
        load_case(L35, [*base, "point_mass.surface=all"])


BAD_ARGUMENTS = [
    (
        ["--vary", "point_mass.mas=3 g..10 g"],
        "--vary: 'point_mass.mas=3 g..10 g': 'mas' is not a key",
    ),
    (["--vary", "mesh.element=1..2"], "not a numeric quantity"),
    (["--vary", "modal.modes=1..3"], "is a whole number or a switch"),
    (["--vary", "point_mass.mass=10 g..3 g"], "the lower bound must be below the upper one"),
    (["--vary", "point_mass.mass=3..10"], "has no unit"),
    (["--vary", "point_mass.mass=3 mm..10 mm"], "expected a mass"),
    (["--vary", "point_mass.mass=3 g..10 mm"], "not in the same unit"),
    (["--vary", "point_mass.mass"], "is malformed"),
    (["--vary", "geometry.cantilever.length=20 mm..40 mm"], "lies off the strip"),
    (["--target", "modal.frequencies_hz[0]=111 mm"], "does not match modal.frequencies_hz[0]"),
    (["--target", "modal.frequncies_hz[0]=111 Hz"], "did you mean modal.frequencies_hz[0]"),
    (["--target", "modal.frequencies_hz=111 Hz"], "is a list; aim at one item"),
    (["--target", "foo.bar=1"], "'foo' is not a summary section"),
    (["--target", "experimental.natural_frequency_hz=111 Hz"], "come from measurements"),
    (["--target", "modal.frequencies_hz[0]=nowhere:experimental.x_hz"], "cannot read"),
    (
        ["--target", "sensitivity.S_j_band_mean_deg_s_per_G_s=0.05", "--set", "harmonic=null"],
        "has no harmonic section",
    ),  # fmt: skip
]


@pytest.mark.parametrize(("extra", "message"), BAD_ARGUMENTS)
def test_bad_arguments_are_one_sentence_and_exit_2(tmp_path, capsys, extra, message):
    args = ["fit", str(_beam_case(tmp_path)), "--out", str(tmp_path / "out")]
    if not any(a == "--target" for a in extra):
        args += ["--target", "modal.frequencies_hz[0]=111 Hz"]
    if not any(a == "--vary" for a in extra):
        args += ["--vary", "point_mass.mass=3 g..10 g"]
    assert main([*args, *extra]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert message in err[-1]
    assert "Traceback" not in "\n".join(err)
    assert not (tmp_path / "out").exists()


def test_fitted_yaml_keeps_the_file_or_writes_it_anew(tmp_path):
    from fem.case import load_yaml
    from fem.fit.fitted_case import fitted_yaml, relocated_paths

    text = "# a comment\nname: x  # trailing\npoint_mass: {mass: 5 g, position: [1 mm, 0, 0]}\n"
    raw = load_yaml(text, "t")
    kept = fitted_yaml(text, raw, {"point_mass.mass": "7.5 g"}, "fitted\nby test")
    assert kept.startswith("# fitted\n# by test\n# a comment\nname: x  # trailing\n")
    assert "{mass: 7.5 g, position: [1 mm, 0, 0]}" in kept
    moved = fitted_yaml(text, raw, {"point_mass.position[0]": {"from_tip": "5 mm"}}, "h")
    assert 'position: [{"from_tip": "5 mm"}, 0, 0]}' in moved and "# a comment" in moved
    assert load_yaml(moved, "t")["point_mass"]["position"][0] == {"from_tip": "5 mm"}
    # a key the file does not hold: the mapping is written anew, with the change
    anew = fitted_yaml(text, raw, {"point_mass.inertia": "1e-9 kg*m^2"}, "h")
    assert "comments are not kept" in anew and "# a comment" not in anew
    assert load_yaml(anew, "t")["point_mass"] == {
        "mass": "5 g", "position": ["1 mm", 0, 0], "inertia": "1e-9 kg*m^2"
    }  # fmt: skip
    # relative paths are rewritten to hold from the results directory
    (tmp_path / "cases" / "meshes").mkdir(parents=True)
    paths = {"mesh": {"file": "meshes/m.msh"}, "transient": {"record": "obspy-example:x"}}
    moved = relocated_paths(paths, tmp_path / "cases", tmp_path / "results" / "fit")
    assert moved == {"mesh.file": "../../cases/meshes/m.msh"}


def test_identifiability_of_model_jacobians():
    from fem.fit import Parameter, Target, identifiability

    ps = [Parameter(k, "g", 0.0, 1.0, 0.5, "") for k in ("a", "b", "c")]
    ts = [Target(f"t{i}_hz", 1.0, "Hz", "", "") for i in range(3)]
    x = np.array([0.5, 0.5, 1.0])
    # independent columns: full rank, no warning; condition number = ratio of the scales
    well = identifiability(np.diag([1.0, 2.0, 4.0]), ps, ts, np.zeros(3), x)
    assert well.rank == 3 and well.condition_number == pytest.approx(4.0) and not well.warnings
    assert np.allclose(well.correlation, np.eye(3))
    # b has no effect, a and c nearly interchangeable, t2 missed with c at its upper bound
    J = np.array([[1.0, 0.0, 1.0], [1.0, 0.0, 1.05], [0.5, 0.0, 0.5]])
    bad = identifiability(J, ps, ts, np.array([0.0, 0.0, 0.02]), x)
    assert bad.rank == 2
    assert any(w.startswith("no target depends on b") for w in bad.warnings)
    assert any(w.startswith("a and c are nearly interchangeable") for w in bad.warnings)
    missed = [w for w in bad.warnings if "cannot be reached" in w]
    assert missed == [
        "target t2_hz = 1 Hz cannot be reached inside the bounds: the best is 1.02 Hz (+2 %), "
        "with c at its upper bound (1 g); widen the bounds or vary another key."
    ]
