"""The 3D Timoshenko beam element and the beam model of the sensor.

Element: symmetric matrices, total mass, six rigid-body modes, rotation invariance,
exact static stiffness, the closed-form mass checked against the exact shape functions,
Euler-Bernoulli and Timoshenko frequencies. Model: the L-35 as beams against the exact
beam solution and against hex20, with the hex20 - beam difference taken apart.
"""

from __future__ import annotations

import numpy as np
import pytest
import scipy.linalg as sla

from fem import analytic
from fem.builders import build_model
from fem.case import load_case
from fem.elements.beam import (
    BeamSection,
    assemble_beam,
    cowper_rectangle,
    local_matrices,
    rectangle_section,
    rectangle_torsion_constant,
)
from fem.errors import MeshError
from fem.pipeline import analyse
from fem.solve.modal import solve_modal

E, NU, RHO = 195e9, 0.27, 7969.0
G = E / (2 * (1 + NU))
L35 = "cases/l35.yaml"


def line(n: int, length: float, direction=(1.0, 0.0, 0.0)) -> tuple[np.ndarray, np.ndarray]:
    d = np.asarray(direction, float) / np.linalg.norm(direction)
    s = np.linspace(0.0, length, n + 1)
    return s[:, None] * d, np.column_stack([np.arange(n), np.arange(1, n + 1)])


def clamped(K, M, node=0):
    keep = np.setdiff1d(np.arange(K.shape[0]), 6 * node + np.arange(6))
    return K[keep][:, keep].toarray(), M[keep][:, keep].toarray(), keep


def frequencies(K, M, n=6):
    w2 = sla.eigh(K, M, eigvals_only=True, subset_by_index=[0, n - 1])
    return np.sqrt(np.maximum(w2, 0.0)) / (2 * np.pi)


def random_rotation(seed: int) -> np.ndarray:
    q, r = np.linalg.qr(np.random.default_rng(seed).normal(size=(3, 3)))
    q = q * np.sign(np.diag(r))
    return q if np.linalg.det(q) > 0 else -q


def _z_participation(M, vecs, keep):
    """Effective mass fraction along z of mass-normalised clamped modes."""
    r = np.zeros(M.shape[0])
    r[2::6] = 1.0
    mr = (M @ r)[keep]
    return (vecs.T @ mr) ** 2 / (r @ M @ r)


STRIP = rectangle_section(0.02, 0.0005, NU)


# --------------------------------------------------------------------------- element


def test_section_constants():
    assert cowper_rectangle(0.3) == pytest.approx(0.8497, abs=1e-4)  # Cowper: 10(1.3)/15.3
    # square: exact Saint-Venant J = 0.1406 a^4 (Timoshenko & Goodier)
    assert rectangle_torsion_constant(1.0, 1.0) == pytest.approx(0.1406, rel=2e-3)
    # 10:1 rectangle: exact 0.312 a b^3 (Timoshenko & Goodier table, b/a = 10)
    assert rectangle_torsion_constant(10.0, 1.0) == pytest.approx(3.12, rel=3e-3)
    assert STRIP.iy == pytest.approx(0.02 * 0.0005**3 / 12)
    assert STRIP.iz == pytest.approx(0.0005 * 0.02**3 / 12)


def test_matrices_symmetric_and_mass_is_rho_a_l():
    pts, cells = line(7, 0.05, (1.0, 2.0, -0.5))
    K, M = assemble_beam(pts, cells, (0.3, -1.0, 0.2), E, G, RHO, STRIP)
    for A in (K, M):
        assert abs(A - A.T).max() <= 1e-14 * abs(A).max()
    for d in range(3):
        r = np.zeros(K.shape[0])
        r[d::6] = 1.0
        assert r @ M @ r == pytest.approx(RHO * STRIP.area * 0.05, rel=1e-12)
        assert np.abs(K @ r).max() <= 1e-6 * abs(K).max()  # rigid translation: no force
    assert np.all(np.linalg.eigvalsh(M.toarray()) > 0)


def test_free_beam_has_six_rigid_body_modes():
    pts, cells = line(10, 0.035, (0.2, 0.7, 0.4))
    K, M = assemble_beam(pts, cells, (1.0, 0.0, 0.0), E, G, RHO, STRIP)
    w2 = sla.eigh(K.toarray(), M.toarray(), eigvals_only=True)
    scale = w2[6]
    assert np.all(np.abs(w2[:6]) < 1e-8 * scale)
    assert w2[6] > 0
    f7 = np.sqrt(w2[6]) / (2 * np.pi)
    # the first elastic mode of a free-free strip: (4.7300)^2 / (2 pi L^2) sqrt(EI / rho A)
    f_ff = 4.730041**2 / (2 * np.pi * 0.035**2) * np.sqrt(E * STRIP.iy / (RHO * STRIP.area))
    assert f7 == pytest.approx(f_ff, rel=2e-3)


@pytest.mark.parametrize("seed", [0, 1, 2])
def test_rotated_copies_give_the_same_frequencies(seed):
    pts, cells = line(12, 0.035)
    K, M = assemble_beam(pts, cells, (0.0, 1.0, 0.0), E, G, RHO, STRIP)
    f0 = frequencies(*clamped(K, M)[:2], 8)
    R = random_rotation(seed)
    Kr, Mr = assemble_beam(pts @ R.T, cells, R @ [0.0, 1.0, 0.0], E, G, RHO, STRIP)
    f1 = frequencies(*clamped(Kr, Mr)[:2], 8)
    np.testing.assert_allclose(f1, f0, rtol=1e-9)
    # any vector in the same local x'-y' plane gives the same element
    K2, M2 = assemble_beam(pts @ R.T, cells, R @ [3.0, 2.0, 0.0], E, G, RHO, STRIP)
    assert abs(K2 - Kr).max() <= 1e-9 * abs(Kr).max()
    assert abs(M2 - Mr).max() <= 1e-12 * abs(Mr).max()


def test_orientation_parallel_to_axis_is_an_error():
    pts, cells = line(2, 0.01)
    with pytest.raises(MeshError, match="parallel"):
        assemble_beam(pts, cells, (2.0, 0.0, 0.0), E, G, RHO, STRIP)


@pytest.mark.parametrize("n_el", [1, 5])
def test_static_cantilever_is_exact(n_el):
    """Tip loads on a stubby cantilever (L/t = 4): Timoshenko tip deflection to 1e-10."""
    length, w, t = 0.02, 0.01, 0.005
    sec = rectangle_section(w, t, NU)
    R = random_rotation(7)
    pts, cells = line(n_el, length)
    K, _ = assemble_beam(pts @ R.T, cells, R @ [0.0, 1.0, 0.0], E, G, RHO, sec)
    Kc, _, keep = clamped(K, K)
    tip = 6 * n_el
    A = sec.area
    cases = [
        (2, length**3 / (3 * E * sec.iy) + length / (sec.kz * G * A)),  # force along z'
        (1, length**3 / (3 * E * sec.iz) + length / (sec.ky * G * A)),  # force along y'
        (0, length / (E * A)),  # axial
    ]
    for axis, expected in cases:
        f = np.zeros(K.shape[0])
        f[tip : tip + 3] = R[:, axis]  # unit force along local axis, in global components
        u = np.zeros(K.shape[0])
        u[keep] = np.linalg.solve(Kc, f[keep])
        assert R[:, axis] @ u[tip : tip + 3] == pytest.approx(expected, rel=1e-10)
    f = np.zeros(K.shape[0])
    f[tip + 3 : tip + 6] = R[:, 0]  # unit torque about the axis
    u = np.zeros(K.shape[0])
    u[keep] = np.linalg.solve(Kc, f[keep])
    assert R[:, 0] @ u[tip + 3 : tip + 6] == pytest.approx(length / (G * sec.j), rel=1e-10)


def _iie_matrices(length, ei, kga, rho_a, rho_i):
    """K and M of one bending plane (v1, rz1, v2, rz2) integrated from the exact
    interdependent-interpolation shape functions (Friedman & Kosmatka 1993)."""
    L = length
    P = 12 * ei / (kga * L**2)
    c = 1 / (1 + P)
    xg, wg = np.polynomial.legendre.leggauss(6)
    K = np.zeros((4, 4))
    M = np.zeros((4, 4))
    for x, w in zip((xg + 1) / 2, wg * L / 2, strict=True):
        nv = c * np.array(
            [2 * x**3 - 3 * x**2 - P * x + 1 + P,
             L * (x**3 - (2 + P / 2) * x**2 + (1 + P / 2) * x),
             -(2 * x**3 - 3 * x**2 - P * x),
             L * (x**3 - (1 - P / 2) * x**2 - P / 2 * x)]
        )  # fmt: skip
        dnv = c / L * np.array(
            [6 * x**2 - 6 * x - P,
             L * (3 * x**2 - (4 + P) * x + 1 + P / 2),
             -(6 * x**2 - 6 * x - P),
             L * (3 * x**2 - (2 - P) * x - P / 2)]
        )  # fmt: skip
        npsi = c * np.array(
            [6 / L * (x**2 - x), 3 * x**2 - (4 + P) * x + 1 + P,
             -6 / L * (x**2 - x), 3 * x**2 - (2 - P) * x]
        )  # fmt: skip
        dnpsi = c / L * np.array([6 / L * (2 * x - 1), 6 * x - 4 - P, -6 / L * (2 * x - 1),
                                  6 * x - 2 + P])  # fmt: skip
        K += w * (ei * np.outer(dnpsi, dnpsi) + kga * np.outer(dnv - npsi, dnv - npsi))
        M += w * (rho_a * np.outer(nv, nv) + rho_i * np.outer(npsi, npsi))
    return K, M


@pytest.mark.parametrize("slenderness", [2.0, 10.0, 100.0])
def test_closed_form_matrices_equal_the_exact_shape_function_integrals(slenderness):
    t = 0.002
    length = slenderness * t
    sec = BeamSection(area=0.01 * t, iy=0.01 * t**3 / 12, iz=t * 0.01**3 / 12, j=1e-12,
                      ky=0.8, kz=0.85)  # fmt: skip
    K = np.empty((12, 12))
    M = np.empty((12, 12))
    local_matrices(length, E, G, RHO, sec.area, sec.iy, sec.iz, sec.j, sec.ky, sec.kz, K, M)
    for idx, inertia, k, sign in (
        ([1, 5, 7, 11], sec.iz, sec.ky, np.array([1, 1, 1, 1])),
        ([2, 4, 8, 10], sec.iy, sec.kz, np.array([1, -1, 1, -1])),
    ):
        Ki, Mi = _iie_matrices(length, E * inertia, k * G * sec.area, RHO * sec.area,
                               RHO * inertia)  # fmt: skip
        S = np.outer(sign, sign)
        np.testing.assert_allclose(
            K[np.ix_(idx, idx)], S * Ki, rtol=1e-11, atol=1e-12 * abs(Ki).max()
        )
        np.testing.assert_allclose(
            M[np.ix_(idx, idx)], S * Mi, rtol=1e-11, atol=1e-12 * abs(Mi).max()
        )


def test_slender_clamped_beam_matches_euler_bernoulli():
    """L-35 strip without mass (L/t = 70): modes 1 and 2 of bending through the thickness."""
    pts, cells = line(30, 0.035)
    K, M = assemble_beam(pts, cells, (0.0, 1.0, 0.0), E, G, RHO, STRIP)
    Kc, Mc, keep = clamped(K, M)
    w2, vecs = sla.eigh(Kc, Mc, subset_by_index=[0, 7])
    z_modes = np.flatnonzero(_z_participation(M, vecs, keep) > 0.05)  # bending about y
    f = np.sqrt(w2[z_modes[:2]]) / (2 * np.pi)
    eb = analytic.cantilever_frequencies_hz(0.035, E * STRIP.iy, RHO * STRIP.area, 2)
    np.testing.assert_allclose(f, eb, rtol=5e-3)
    np.testing.assert_allclose(f[0], eb[0], rtol=2e-4)  # 326.11 vs 326.16 Hz


@pytest.mark.parametrize("slenderness", [3.0, 5.0, 10.0])
def test_stubby_clamped_beam_matches_timoshenko(slenderness):
    """Thick square-ish beams, where shear and rotary inertia lower f1 by 3-20 %."""
    t, w = 0.004, 0.006
    length = slenderness * t
    sec = rectangle_section(w, t, NU)
    pts, cells = line(40, length)
    K, M = assemble_beam(pts, cells, (0.0, 1.0, 0.0), E, G, RHO, sec)
    Kc, Mc, keep = clamped(K, M)
    w2, vecs = sla.eigh(Kc, Mc, subset_by_index=[0, 5])
    first_z = np.flatnonzero(_z_participation(M, vecs, keep) > 0.05)[0]
    f = np.sqrt(w2[first_z]) / (2 * np.pi)
    timo = analytic.timoshenko_cantilever_frequency_hz(length, E, G, sec.area, sec.iy, RHO, sec.kz)
    eb = analytic.cantilever_frequencies_hz(length, E * sec.iy, RHO * sec.area, 1)[0]
    assert f == pytest.approx(timo, rel=5e-3)
    assert f == pytest.approx(timo, rel=1e-4)  # measured: 8e-6 at L/t = 3
    assert eb / timo - 1 > 0.005  # the shear correction is really exercised


# --------------------------------------------------------------------------- sensor model


def test_l35_beam_model_clamped_matches_exact_euler_bernoulli():
    case = load_case(L35, ["mesh.element=beam", "geometry.base=null"])
    model = build_model(case)
    assert model.dofs_per_node == 6
    assert model.mesh.cell_type == "line"
    modal = solve_modal(model.K, model.M, 3, model.influence, model.total_mass)
    s = case.geometry.cantilever
    EI = E * s.width * s.thickness**3 / 12
    mu = RHO * s.width * s.thickness
    eb = analytic.cantilever_point_mass_frequency_hz(s.length, EI, mu, 5e-3, 0.030)
    assert modal.frequencies_hz[0] == pytest.approx(eb, rel=5e-4)  # 137.21 vs 137.24 Hz
    assert model.total_mass == pytest.approx(5e-3 + mu * s.length, rel=1e-12)
    assert model.part_masses == pytest.approx({"strip": mu * s.length, "point_mass": 5e-3})
    assert modal.effective_mass_fraction[0, 2] == pytest.approx(0.852, abs=2e-3)


def test_l35_beam_pipeline_static_and_sensitivity_match_beam_theory():
    case = load_case(L35, ["mesh.element=beam", "geometry.base=null"])
    an = analyse(case)
    s = case.geometry.cantilever
    EI = E * s.width * s.thickness**3 / 12
    mu = RHO * s.width * s.thickness
    slope = abs(analytic.static_slope(0.030, s.length, EI, mu, 5e-3, 0.030, 9.80665))
    tip = abs(analytic.static_deflection(s.length, s.length, EI, mu, 5e-3, 0.030, 9.80665))
    assert an.static.gyro_rotation == pytest.approx(slope, rel=2e-3)  # Timoshenko shear: +0.03 %
    assert an.static.tip_deflection == pytest.approx(tip, rel=2e-3)
    # S_j at low frequency is the static rotation per G (paper Eq. 23)
    sj0 = an.harmonic.sensitivity.S_j_deg_s_per_G_s[1]
    assert sj0 == pytest.approx(an.static.gyro_rotation * 180 / np.pi, rel=1e-3)
    shapes = an.model.node_displacements(an.modal.shapes)
    assert shapes.shape == (an.model.mesh.n_nodes, 3, an.modal.frequencies_hz.size)


def test_l35_beam_model_with_base_column():
    case = load_case(L35, ["mesh.element=beam"])
    model = build_model(case)
    b = case.geometry.base
    assert model.part_masses["base"] == pytest.approx(RHO * b.length * b.width * b.height)
    assert model.total_mass == pytest.approx(sum(model.part_masses.values()), rel=1e-12)
    f_base = solve_modal(model.K, model.M, 1).frequencies_hz[0]
    clamp = build_model(load_case(L35, ["mesh.element=beam", "geometry.base=null"]))
    f_clamp = solve_modal(clamp.K, clamp.M, 1).frequencies_hz[0]
    # the 5 x 20 x 10 mm block as a column is ~1000x stiffer than the strip: -0.06 %
    assert -2e-3 < f_base / f_clamp - 1 < 0


def _hex20_f1(overrides):
    m = build_model(load_case(L35, overrides))
    return solve_modal(m.K, m.M, 1).frequencies_hz[0]


def _beam_f1(overrides):
    m = build_model(load_case(L35, ["mesh.element=beam", *overrides]))
    return solve_modal(m.K, m.M, 1).frequencies_hz[0]


@pytest.mark.parametrize("size", ["2 mm", pytest.param("1 mm", marks=pytest.mark.slow)])
def test_l35_beam_against_hex20_and_why_they_differ(size):
    """hex20 is ~1 % above the beam; taking it apart: with nu = 0 and a clamped root face
    the two agree to 0.1 %; the plate effect (nu = 0.27, W/t = 40) stiffens the clamped
    strip by ~2 %; the flexible 3D joint with the base softens it by ~1 %.

    Measured, hex20 at 1 mm (2 mm): base 138.17 (138.64), clamped 139.98 (140.33),
    clamped nu=0 137.10 (137.13), base nu=0 135.57 (135.94); beam 137.13 / 137.21 Hz.
    """
    mesh = [f"mesh.size={size}"]
    beam = _beam_f1([])
    beam_clamped = _beam_f1(["geometry.base=null"])
    hex_base = _hex20_f1(mesh)
    assert 0.0 < hex_base / beam - 1 < 0.02  # the "within a few %"
    hex_clamped_nu0 = _hex20_f1([*mesh, "geometry.base=null", "material.poisson_ratio=0"])
    beam_clamped_nu0 = _beam_f1(["geometry.base=null", "material.poisson_ratio=0"])
    assert hex_clamped_nu0 == pytest.approx(beam_clamped_nu0, rel=1.5e-3)
    hex_clamped = _hex20_f1([*mesh, "geometry.base=null"])
    plate = 1 / np.sqrt(1 - NU**2)  # EB with E/(1 - nu^2): the fully restrained plate
    assert 1.01 < hex_clamped / beam_clamped < plate
    hex_base_nu0 = _hex20_f1([*mesh, "material.poisson_ratio=0"])
    assert -0.015 < hex_base_nu0 / hex_clamped_nu0 - 1 < -0.005  # root flexibility of the joint
