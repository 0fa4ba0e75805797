"""Stress recovery (fem.stress): patch tests, the harmonic phase maximum, beam theory on
cantilevers (hex20 and the beam model), the pipeline's outputs, CalculiX on the L-35."""

from __future__ import annotations

import json
import shutil
from pathlib import Path

import meshio
import numpy as np
import pytest
from test_tet10 import distorted as distorted_tet10
from test_tet10 import kuhn_tet10_box

from fem.case import load_case
from fem.constants import STANDARD_GRAVITY
from fem.material import IsotropicMaterial
from fem.mesh.grid import box_mesh
from fem.mesh.testing import distort
from fem.pipeline import analyse
from fem.stress.measures import von_mises, von_mises_phase_max
from fem.stress.solid import solid_stress_points

ROOT = Path(__file__).resolve().parents[1]
SOFT = IsotropicMaterial(70e9, 0.33, 2700.0)
HARD = IsotropicMaterial(200e9, 0.3, 7800.0)
GRADIENT = np.array([[1.0, 0.4, -0.3], [0.2, -0.7, 0.5], [0.6, 0.1, 0.9]]) * 1e-4


def _voigt(material: IsotropicMaterial, grad: np.ndarray) -> np.ndarray:
    eps = 0.5 * (grad + grad.T)
    lam, mu = material.lame
    s = lam * np.trace(eps) * np.eye(3) + 2 * mu * eps
    return np.array([s[0, 0], s[1, 1], s[2, 2], s[1, 2], s[0, 2], s[0, 1]])


def _patch_mesh(element: str):
    if element == "tet10":
        return distorted_tet10(kuhn_tet10_box(2.0, 1.5, 1.0, (3, 3, 2)), 0.08, seed=3)
    cell = "hex20" if element == "hex20" else "hex8"
    return distort(box_mesh(2.0, 1.5, 1.0, 3, 3, 3, cell), 0.2, seed=7)


@pytest.mark.parametrize("element", ["hex8", "hex8i", "hex20", "tet10"])
def test_patch_test_uniform_strain_gives_the_exact_stress_at_every_node(element):
    """A linear displacement field on a distorted mesh of two materials: every node of
    each material carries that material's D eps exactly (hex8i: its recovered bubbles
    vanish), and the nodes of the interface x = 1 carry both, unsmeared."""
    mesh = _patch_mesh(element)
    centroid_x = mesh.points[mesh.cells[:, :4]].mean(axis=1)[:, 0]
    material_id = (centroid_x > 1.0).astype(np.int64)
    u = (mesh.points @ GRADIENT.T + np.array([1e-5, -2e-5, 3e-5]))[:, :, None]
    points = solid_stress_points(
        mesh, element, [SOFT, HARD], material_id, u, np.flatnonzero(material_id == 0),
        np.arange(mesh.n_nodes),
    )  # fmt: skip
    soft, hard = _voigt(SOFT, GRADIENT), _voigt(HARD, GRADIENT)
    got = points.voigt[:, :, 0]
    scale = np.abs(hard).max()
    is_soft = np.max(np.abs(got - soft), axis=1) < 1e-9 * scale
    is_hard = np.max(np.abs(got - hard), axis=1) < 1e-9 * scale
    assert np.all(is_soft | is_hard)
    # each node carries the stress of each material it touches, once
    soft_nodes = np.unique(mesh.cells[material_id == 0])
    hard_nodes = np.unique(mesh.cells[material_id == 1])
    assert np.array_equal(np.sort(points.node[is_soft]), soft_nodes)
    assert np.array_equal(np.sort(points.node[is_hard]), hard_nodes)
    assert np.intersect1d(soft_nodes, hard_nodes).size > 0


def test_phase_maximum_of_von_mises_matches_a_sampled_phase_sweep():
    rng = np.random.default_rng(5)
    re, im = rng.normal(size=(50, 6, 1)), rng.normal(size=(50, 6, 1))
    phi = np.linspace(0.0, np.pi, 7201)
    swept = von_mises(re * np.cos(phi) - im * np.sin(phi)).max(axis=1)
    exact = von_mises_phase_max(re, im)[:, 0]
    assert np.all(exact >= swept - 1e-12) and np.allclose(exact, swept, rtol=1e-6)
    # a real field (im = 0) gives its own von Mises; uniaxial: the amplitude |sigma|
    assert np.allclose(von_mises_phase_max(re, 0 * re), von_mises(re))
    uni = np.zeros((1, 6, 1))
    uni[0, 0, 0] = 3.0
    assert np.isclose(von_mises_phase_max(uni, 4.0 * uni / 3.0)[0, 0], 5.0)


CANTILEVER = """\
name: clamped-strip
geometry:
  cantilever: {length: 20 mm, width: 4 mm, thickness: 0.5 mm}
material: {youngs_modulus: 195 GPa, poisson_ratio: 0.27, density: 7969 kg/m^3}
mesh: {element: hex20, size: 0.5 mm, thickness_layers: 1}
modal: {modes: 1}
"""


@pytest.fixture(scope="module")
def clamped_strip(tmp_path_factory):
    path = tmp_path_factory.mktemp("strip") / "strip.yaml"
    path.write_text(CANTILEVER)
    return path


@pytest.mark.parametrize("element", ["hex20", "hex8i", "beam"])
def test_cantilever_under_gravity_has_the_beam_theory_bending_stress(clamped_strip, element):
    """A strip clamped at x = 0 under its own weight (the 1 G static load): the top face's
    sigma_xx = 6 M / (b t^2) with M = rho g b t (L - x)^2 / 2, within 2 % from 0.2 L to
    0.8 L (away from the clamp's corner and from the free end, where M -> 0). hex8i has
    one element through the thickness: its bending stress is that of the recovered
    bubble modes (without them the strain would be constant through the thickness)."""
    a = analyse(load_case(clamped_strip, [f"mesh.element={element}"]))
    length, width, t, rho = 20e-3, 4e-3, 0.5e-3, 7969.0
    along = a.stresses.along_strip
    x = along.x_m
    moment = rho * STANDARD_GRAVITY * width * t * (length - x) ** 2 / 2
    theory = 6 * moment / (width * t**2)
    away = (x >= 0.2 * length) & (x <= 0.8 * length)
    assert away.sum() >= 7
    error = np.abs(along.sigma_xx_pa[away] / theory[away] - 1)
    assert error.max() < 0.02, error.max()
    # sagging under the -z inertial load: the top face is in tension
    assert np.all(along.sigma_xx_pa[away] > 0)
    root = 6 * rho * STANDARD_GRAVITY * width * t * length**2 / 2 / (width * t**2)
    assert a.stresses.static.max_bending_stress_pa == pytest.approx(root, rel=0.05)
    if element == "beam":  # exact end forces: beam theory to rounding at every node
        assert np.allclose(along.sigma_xx_pa, theory, rtol=1e-6, atol=1e-9 * root)
        assert a.stresses.static.max_von_mises_pa == pytest.approx(root, rel=1e-6)


def _compare_with_calculix(tmp_path, overrides: list[str]) -> dict:
    from ccx_static import run_static

    case = load_case(ROOT / "cases" / "l35.yaml", ["harmonic=null", *overrides])
    a = analyse(case)
    disp, ccx_voigt = run_static(case, a.model, tmp_path)
    u = a.model.node_displacements(a.static.q)
    points = a.model.mesh.points
    ours = a.stresses.static_von_mises_pa
    theirs = von_mises(ccx_voigt[:, :, None])[:, 0]
    away = points[:, 0] >= 2e-3  # 2 mm from the root's singular corner
    k = int(np.argmax(np.where(away, ours, 0.0)))
    top = a.model.mesh.node_sets["strip_top"]
    top = top[points[top, 0] >= 5e-3]
    return {
        "u": np.abs(disp - u).max() / np.abs(u).max(),
        "max_away": ours[k] / theirs[k] - 1,
        "max_away_is_theirs": abs(theirs[k] / theirs[away].max() - 1),
        "top_xx": np.abs(a.stresses.static_tensor_pa[top, 0, 0] - ccx_voigt[top, 0]).max()
        / np.abs(ccx_voigt[top, 0]).max(),
        "max": a.stresses.static.max_von_mises_pa / theirs.max() - 1,
    }


@pytest.mark.skipif(shutil.which("ccx") is None, reason="CalculiX (ccx) is not installed")
@pytest.mark.parametrize(
    "overrides",
    [
        pytest.param(["mesh.size=2.5 mm"], id="2.5mm"),
        pytest.param([], id="1mm", marks=pytest.mark.slow),
    ],
)
def test_l35_static_stresses_match_calculix(tmp_path, overrides):
    """The L-35 at 1 G against CalculiX C3D20 on the identical mesh and load: the same
    displacements (to the 5 digits of the .frd file); the largest von Mises stress 2 mm or
    more from the root within 1 % (and at CalculiX's own maximum there), the top face's
    sigma_xx from x = 5 mm on within 1 % of its maximum, and the maximum everywhere (at
    the root, where the two extrapolations differ most) within 3 %."""
    got = _compare_with_calculix(tmp_path, overrides)
    assert got["u"] < 1e-4
    assert abs(got["max_away"]) < 0.01, got
    assert got["max_away_is_theirs"] < 0.01, got
    assert got["top_xx"] < 0.01, got
    assert abs(got["max"]) < 0.03, got


@pytest.mark.parametrize("element", ["hex8i", "beam"])
def test_run_writes_the_stress_keys_static_vtu_and_the_probe_stresses(tmp_path, element):
    """summary.json's stress keys agree with static.vtu, stress_along_strip.csv and
    harmonic.vtu; a 1 Hz probe is quasi-static (its von Mises per G is the static one),
    levels scale linearly, and harmonic.vtu holds the probes' von Mises per G."""
    from conftest import SMALL_CASE

    from fem.cli import main

    case = tmp_path / "small.yaml"
    case.write_text(SMALL_CASE.replace("output: {plots: true}", "output: {plots: false}"))
    out = tmp_path / "out"
    assert main(["run", str(case), "--out", str(out), "--set", "output.render=false",
                 "--set", f"mesh.element={element}"]) == 0  # fmt: skip
    s = json.loads((out / "summary.json").read_text())
    static = s["static_1g"]
    vtu = meshio.read(out / "static.vtu")
    vm = vtu.point_data["von_mises"]
    assert vtu.point_data["stress"].shape == (vtu.points.shape[0], 9)
    assert vtu.point_data["displacement"].shape == (vtu.points.shape[0], 3)
    tensor = vtu.point_data["stress"].reshape(-1, 3, 3)
    assert np.allclose(tensor, tensor.transpose(0, 2, 1))
    voigt = tensor.reshape(-1, 9)[:, [0, 4, 8, 5, 2, 1], None]  # the tensor's own von Mises
    assert np.allclose(von_mises(voigt)[:, 0], vm, rtol=1e-9, atol=1e-9 * vm.max())
    assert static["max_von_mises_mpa"] == pytest.approx(vm.max() * 1e-6, rel=1e-12)
    assert len(static["max_von_mises_location_mm"]) == 3
    along = np.genfromtxt(out / "stress_along_strip.csv", delimiter=",", names=True)
    assert along["x_mm"][0] == pytest.approx(0.0) and along["x_mm"][-1] == pytest.approx(20.0)
    assert static["max_bending_stress_mpa"] == pytest.approx(
        np.abs(along["sigma_xx_mpa"]).max(), rel=1e-9
    )
    rows = s["harmonic"]["probes"]
    levels = s["harmonic"]["accelerations_g"]
    assert all("max_von_mises_mpa" in r for r in rows)
    at_1hz = [r for r in rows if r["frequency_hz"] == 1.0]
    assert len(at_1hz) == len(levels)
    for r in at_1hz:  # 1 Hz is quasi-static, and the response is linear in the level
        per_g = r["max_von_mises_mpa"] / r["acceleration_g"]
        assert per_g == pytest.approx(static["max_von_mises_mpa"], rel=1e-3)
    harmonic = meshio.read(out / "harmonic.vtu").point_data
    resonance = max(rows, key=lambda r: r["max_von_mises_mpa"] / r["acceleration_g"])
    field = harmonic[f"von_mises_pa_per_G_{resonance['frequency_hz']:.6g}Hz"]
    assert resonance["max_von_mises_mpa"] == pytest.approx(
        field.max() * resonance["acceleration_g"] * 1e-6, rel=1e-9
    )
    assert (
        resonance["max_von_mises_mpa"] / resonance["acceleration_g"]
        > 10 * static["max_von_mises_mpa"]
    )


@pytest.fixture(scope="module")
def small_case(tmp_path_factory):
    from conftest import SMALL_CASE

    path = tmp_path_factory.mktemp("small") / "small.yaml"
    path.write_text(SMALL_CASE)
    return path


def test_resonant_amplification_of_the_bending_stress_agrees_between_hex20_and_beam(small_case):
    """Cross-check of the two recoveries in the dynamic case (the beam's end forces carry
    the elements' inertia): the root bending stress at mode_1 over the static one, per G,
    is the same for hex20 and the beam model within 1 % (their absolute values differ by
    the models' 3 % stiffness difference), and about 1 / (2 zeta) = 25 for zeta = 0.02."""
    ratios = []
    for element in ("hex20", "beam"):
        a = analyse(load_case(small_case, [f"mesh.element={element}"]))
        resonance = next(p for p in a.stresses.probes if p.probe == "mode_1")
        level_g = a.harmonic.levels[-1] / STANDARD_GRAVITY
        per_g = resonance.per_level[-1].max_bending_stress_pa / level_g
        ratios.append(per_g / a.stresses.static.max_bending_stress_pa)
    assert ratios[0] == pytest.approx(ratios[1], rel=0.01)
    assert 20 < ratios[0] < 30


def test_top_face_of_an_unstructured_mesh_is_binned_along_x():
    """Every node of a tetrahedral mesh has its own x: the top face is binned by its mean
    node spacing, and a row's sigma_xx (the mean of its points) belongs to its mean x."""
    from fem.stress import _row_mean, _top_rows
    from fem.stress.points import StressPoints

    rng = np.random.default_rng(2)
    n = 2000
    position = np.column_stack(
        [rng.uniform(0, 35e-3, n), rng.uniform(-10e-3, 10e-3, n), np.full(n, 0.25e-3)]
    )
    sigma_xx = 2e6 * (1 - position[:, 0] / 35e-3)
    voigt = np.zeros((n, 6, 1))
    voigt[:, 0, 0] = sigma_xx
    points = StressPoints(np.arange(n), position, voigt, np.arange(n))
    x, row_of = _top_rows(points)
    spacing = np.sqrt(35e-3 * 20e-3 / n)
    assert abs(x.size - 35e-3 / spacing) <= 2 and np.all(np.diff(x) > 0)
    mean = _row_mean(row_of, x.size, sigma_xx)
    assert np.allclose(mean, 2e6 * (1 - x / 35e-3), rtol=1e-9, atol=1.0)  # x rounded to 1 nm


def test_the_static_load_case_is_run_at_static_acceleration(tmp_path):
    """``static.acceleration`` sets the static load case: static.vtu and summary.json's
    ``static_load`` hold the state at that acceleration (twice the 1 G one at 2 G, the
    model being linear), while ``static_1g`` stays per 1 G."""
    from conftest import SMALL_CASE

    from fem.cli import main

    case = tmp_path / "small.yaml"
    case.write_text(SMALL_CASE.replace("output: {plots: true}", "output: {plots: false}"))
    runs = {}
    for accel in ("1 G", "2 G"):
        out = tmp_path / accel.replace(" ", "")
        assert main(["run", str(case), "--out", str(out), "--set", "output.render=false",
                     "--set", f"static.acceleration={accel}"]) == 0  # fmt: skip
        runs[accel] = (json.loads((out / "summary.json").read_text()),
                       meshio.read(out / "static.vtu").point_data)  # fmt: skip
    (one, vtu_one), (two, vtu_two) = runs["1 G"], runs["2 G"]
    assert two["static_load"]["acceleration_g"] == pytest.approx(2.0)
    for key in ("tip_deflection_mm", "gyro_rotation_deg", "max_von_mises_mpa",
                "max_bending_stress_mpa"):  # fmt: skip
        assert two["static_load"][key] == pytest.approx(2 * one["static_load"][key], rel=1e-9)
        assert one["static_load"][key] == pytest.approx(one["static_1g"][key], rel=1e-12)
    for key in ("tip_deflection_mm", "gyro_rotation_rad", "max_von_mises_mpa"):
        assert two["static_1g"][key] == pytest.approx(one["static_1g"][key], rel=1e-9)
    for field in ("displacement", "stress", "von_mises"):
        assert np.allclose(vtu_two[field], 2 * vtu_one[field], rtol=1e-9,
                           atol=1e-12 * np.abs(vtu_one[field]).max())  # fmt: skip
    assert two["static_load"]["max_von_mises_mpa"] == pytest.approx(
        vtu_two["von_mises"].max() * 1e-6, rel=1e-12
    )
