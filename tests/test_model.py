"""The sensor model: pinball couplings, mass bookkeeping, and the L-35 against the paper
and beam theory."""

from __future__ import annotations

import numpy as np
import pytest

from fem.builders import build_model
from fem.case import load_case
from fem.constraints import distributing_map, rigid_map, skew
from fem.errors import CaseError, ModelError
from fem.solve.modal import solve_modal
from fem.solve.static import solve_static

G = 9.80665
L35 = "cases/l35.yaml"


def _f1(model) -> float:
    return float(solve_modal(model.K, model.M, 1).frequencies_hz[0])


@pytest.fixture(scope="module")
def l35():
    model = build_model(load_case(L35))
    modal = solve_modal(model.K, model.M, 6, model.influence, model.total_mass)
    u = solve_static(model.K, -model.influence[:, 2] * G)
    return model, modal, u


def test_distributing_map_reproduces_rigid_motion():
    rng = np.random.default_rng(0)
    pts = rng.uniform(-1, 1, size=(12, 3))
    ref = np.array([0.3, -0.2, 0.5])
    G6 = distributing_map(pts, ref, weights=rng.uniform(0.5, 2.0, 12))
    t, phi = rng.normal(size=3), rng.normal(size=3)
    u = (t + np.cross(phi, pts)).ravel()
    assert np.allclose(G6 @ u, np.concatenate([t + np.cross(phi, ref), phi]), atol=1e-12)


def test_rigid_map_moves_nodes_rigidly():
    rng = np.random.default_rng(1)
    pts = rng.uniform(-1, 1, size=(5, 3))
    ref = np.zeros(3)
    q = rng.normal(size=6)
    u = rigid_map(pts, ref) @ q
    assert np.allclose(u.reshape(-1, 3), q[:3] + np.cross(q[3:], pts), atol=1e-12)
    assert np.allclose(skew(q[3:]) @ pts[0], np.cross(q[3:], pts[0]))


def test_collinear_pinball_is_an_error():
    pts = np.column_stack([np.linspace(0, 1, 4), np.zeros(4), np.zeros(4)])
    with pytest.raises(ModelError, match="collinear"):
        distributing_map(pts, np.zeros(3))
    with pytest.raises(ModelError, match="collinear"):
        rigid_map(pts, np.zeros(3))


def test_l35_mass_recovered_from_M_equals_strip_base_and_point_mass(l35):
    model = l35[0]
    strip = 35e-3 * 20e-3 * 0.5e-3 * 7969.0
    base = 5e-3 * 20e-3 * 10e-3 * 7969.0
    assert model.part_masses["strip"] == pytest.approx(strip, rel=1e-12)
    assert model.part_masses["base"] == pytest.approx(base, rel=1e-12)
    assert model.total_mass == pytest.approx(strip + base + 5e-3, rel=1e-12)


def test_l35_first_frequency_against_paper_and_beam_theory(l35):
    """hex20, 1 mm, one layer: 138.17 Hz. Paper FEA 138.95 Hz (-0.56%); exact Euler–Bernoulli
    with the 5 g mass at x = 30 mm 137.24 Hz (+0.68%: the 20 mm wide strip is partly a plate,
    E/(1-nu^2) would give 142.5 Hz, and the root is not a perfect clamp)."""
    from fem.analytic import cantilever_point_mass_frequency_hz

    _, modal, _ = l35
    f1 = modal.frequencies_hz[0]
    eb = cantilever_point_mass_frequency_hz(35e-3, 195e9 * 20e-3 * 0.5e-3**3 / 12,
                                            7969.0 * 20e-3 * 0.5e-3, 5e-3, 30e-3)  # fmt: skip
    assert f1 == pytest.approx(138.95, rel=0.01)
    assert 1.0 < f1 / eb < 1.015
    # the paper's mode ratios: second ~ 10x, sixth ~ 40x the first
    assert 8.5 < modal.frequencies_hz[1] / f1 < 10.5
    assert 35 < modal.frequencies_hz[5] / f1 < 45
    assert modal.effective_mass_fraction[0, 2] > 0.4  # the first mode carries the z response


def test_l35_static_tip_deflection_matches_table3(l35):
    """Table 3: U_tip = 0.017 mm at 1 Hz, 1 G (quasi-static); beam theory with the mass at
    30 mm gives 0.01719 mm, with the mass at the tip 0.02086 mm."""
    model, _, u = l35
    tip = abs(model.read("tip_uz", u)) * 1e3
    assert tip == pytest.approx(0.017, abs=0.0005)
    assert tip == pytest.approx(0.017187, rel=0.02)


def _coarse(overrides):
    base = ["mesh.element=hex8i", "mesh.size=1 mm", "harmonic=null", "geometry.base=null"]
    return build_model(load_case(L35, base + overrides))


def test_rigid_coupling_is_stiffer_than_distributing():
    dist = _f1(_coarse([]))
    rigid = _f1(_coarse(["point_mass.coupling=rigid"]))
    assert rigid > dist
    assert rigid / dist - 1 < 0.01


def test_pinball_radius_matters_for_rigid_not_for_distributing():
    radii = ["3 mm", "5 mm"]
    dist = [_f1(_coarse([f"point_mass.pinball_radius={r}"])) for r in radii]
    rigid = [
        _f1(_coarse([f"point_mass.pinball_radius={r}", "point_mass.coupling=rigid"])) for r in radii
    ]
    assert abs(dist[1] / dist[0] - 1) < 0.005  # the mass only needs a foothold
    assert rigid[1] > rigid[0]  # a larger rigid patch stiffens the strip


def test_point_mass_adds_exactly_its_mass_for_both_couplings():
    bare = _coarse(["point_mass=null"])
    for coupling in ("distributing", "rigid"):
        m = _coarse([f"point_mass.coupling={coupling}"])
        assert m.total_mass - bare.total_mass == pytest.approx(5e-3, rel=1e-10)


def test_empty_pinball_names_the_key():
    with pytest.raises(CaseError, match=r"point_mass\.pinball_radius.*catches no node"):
        _coarse(["point_mass.pinball_radius=0.1 mm", "point_mass.position=[30.5 mm, 0.5 mm, 3 mm]"])


def test_l35_modal_sweep_at_0_and_1_hz_equals_the_static_solve(l35):
    """Mode acceleration: the static residual makes the low-frequency modal result the
    static one, whatever the number of modes kept."""
    from fem.solve.harmonic import DampingModel, modal_transfer

    model, modal, u = l35
    load = -model.influence[:, 2]
    static = u / G
    R = model.readouts["gyro_ry"]
    h = modal_transfer(modal, load, static, np.array([0.0, 1.0]), DampingModel("ratio", 0.02), R)
    theta_static = model.read("gyro_ry", static)
    assert h[0, 0].real == pytest.approx(theta_static, rel=1e-12)
    assert abs(h[1, 0]) == pytest.approx(abs(theta_static), rel=1e-4)  # (1 Hz / 138 Hz)^2


def test_l35_modal_and_full_agree_below_08_f1(l35):
    """Modal superposition (viscous zeta = 0.02, 6 modes + static residual) against direct
    complex solves (eta = 2 zeta) on the full L-35 model, at 0.15, 0.45 and 0.75 f1."""
    from fem.solve.harmonic import DampingModel, full_transfer, modal_transfer

    model, modal, u = l35
    load = -model.influence[:, 2]
    f = modal.frequencies_hz[0] * np.array([0.15, 0.45, 0.75])
    R = model.readouts["gyro_ry"]
    d = DampingModel("ratio", 0.02)
    hm = modal_transfer(modal, load, u / G, f, d, R)[:, 0]
    hf = full_transfer(model.K, model.M, load, f, d, R)[:, 0]
    assert np.allclose(np.abs(hm), np.abs(hf), rtol=0.005)


def test_every_element_has_its_facts_and_a_registered_builder():
    from fem.builders import BUILDERS
    from fem.case import ELEMENTS as CASE_ELEMENTS
    from fem.elements import ELEMENTS

    assert set(BUILDERS) == set(ELEMENTS) == set(CASE_ELEMENTS)
    for name, facts in ELEMENTS.items():
        model_dofs = 6 if name == "beam" else 3
        assert facts.dofs_per_node == model_dofs


def test_the_model_product_does_not_import_its_builders():
    """No circle: fem.model is the product; the builders import it, never the reverse."""
    import subprocess
    import sys

    code = "import sys, fem.model; print('fem.builders' in sys.modules)"
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True)
    assert out.stdout.strip() == "False"


def test_beam_and_solid_models_give_the_dofs_per_node_of_their_facts():
    beam = build_model(load_case(L35, ["mesh.element=beam", "geometry.base=null"]))
    solid = _coarse([])
    assert (beam.dofs_per_node, solid.dofs_per_node) == (6, 3)
    assert beam.reduction.n_full == 6 * beam.mesh.n_nodes + 6
    assert solid.reduction.n_full == 3 * solid.mesh.n_nodes + 6
    assert beam.total_mass == pytest.approx(solid.total_mass, rel=1e-12)


def test_check_refuses_what_run_refuses_before_solving(capsys):
    """A pinball that catches no node: check exits 2 naming the key, as run does."""
    from fem.cli import main

    bad = ["--set", "point_mass.pinball_radius=0.1 mm",
           "--set", "point_mass.position=[30.5 mm, 0.5 mm, 3 mm]",
           "--set", "mesh.size=5 mm"]  # fmt: skip
    assert main(["check", L35, *bad]) == 2
    err = capsys.readouterr().err
    assert "point_mass.pinball_radius" in err and "Traceback" not in err


def test_check_prints_the_model_size_and_the_sweep_cost(capsys):
    from fem.cli import main

    assert main(["check", L35, "--set", "mesh.size=5 mm"]) == 0
    out = capsys.readouterr().out
    model = build_model(load_case(L35, ["mesh.size=5 mm"]))
    assert f"{model.n_dofs} DOFs" in out
    assert "harmonic sweep:" in out


def test_reduction_by_index_selection_equals_the_triple_product():
    """Fixed supports and a distributing pinball leave the mesh rows of T a selection:
    T^T K T is then taken as a principal submatrix, entry for entry and index for index
    the matrix of the sparse triple product; a rigid pinball's rows are not a selection."""
    import scipy.sparse as sp

    from fem.constraints import Coupling, build_reduction, principal_submatrix

    rng = np.random.default_rng(1)
    points = rng.uniform(0.0, 1.0, size=(30, 3))
    A = sp.random(90, 90, density=0.2, random_state=2, format="csr")
    A = (A + A.T).tocsr()
    A.data[::7] = 0.0  # stored zeros, which the product drops
    ring = np.arange(10, 20)
    for kind, selects in (("distributing", True), ("rigid", False)):
        red = build_reduction(
            points, np.arange(6), [Coupling(0, points[ring].mean(0), ring, kind)], 1
        )
        kept = red.kept_mesh_dofs()
        assert (kept is not None) == selects
        T = red.T[: red.n_mesh_dofs]
        product = (T.T.tocsr() @ A @ T).tocsr()
        reduced, _ = red.reduced_matrices(A, A, np.zeros(6))
        assert np.array_equal(reduced.indptr, product.indptr)
        assert np.array_equal(reduced.indices, product.indices)
        assert np.array_equal(reduced.data, product.data)
    sub = principal_submatrix(A, np.array([0, 3, 4, 8]))
    assert np.array_equal(sub.toarray(), A.toarray()[np.ix_([0, 3, 4, 8], [0, 3, 4, 8])])
