"""Tests of the closed-form references in fem.analytic (and the paper findings they pin)."""

from __future__ import annotations

import numpy as np
import pytest
import scipy.linalg as sla
from scipy.integrate import quad, solve_ivp
from scipy.optimize import brentq

from fem import analytic as an
from fem.constants import RAD_TO_DEG as DEG
from fem.constants import STANDARD_GRAVITY as G
from fem.references import paper_l35 as paper

# L-35 (paper Sec. 2.4): 35 x 20 x 0.5 mm, E = 195 GPa, rho = 7969 kg/m^3, 5 g at x = 30 mm.
L35 = 35e-3
W35 = 20e-3
T35 = 0.5e-3
E_SS = 195e9
RHO_SS = 7969.0
NU_SS = 0.27
M_GYRO = 5e-3
A_GYRO = 30e-3
EI35 = E_SS * W35 * T35**3 / 12.0
MU35 = RHO_SS * W35 * T35
MB35 = MU35 * L35


def _table1_arrays() -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    dims = np.array(paper.TABLE1_DESIGNS_MM) * 1e-3
    return dims[:, 0], dims[:, 1], dims[:, 2]


def _hermite_cantilever(
    length: float, EI: float, mu: float, m: float, a: float, J: float = 0.0, ne: int = 60
) -> tuple[np.ndarray, np.ndarray]:
    """Independent check: cubic Hermite beam FE (consistent mass), point mass/inertia at a."""
    n1 = int(round(ne * a / length))
    xs = np.unique(
        np.concatenate([np.linspace(0.0, a, n1 + 1), np.linspace(a, length, ne - n1 + 1)])
    )
    nn = xs.size
    K = np.zeros((2 * nn, 2 * nn))
    M = np.zeros_like(K)
    for e in range(nn - 1):
        h = xs[e + 1] - xs[e]
        k = (
            EI
            / h**3
            * np.array(
                [
                    [12, 6 * h, -12, 6 * h],
                    [6 * h, 4 * h * h, -6 * h, 2 * h * h],
                    [-12, -6 * h, 12, -6 * h],
                    [6 * h, 2 * h * h, -6 * h, 4 * h * h],
                ]
            )
        )
        me = (
            mu
            * h
            / 420
            * np.array(
                [
                    [156, 22 * h, 54, -13 * h],
                    [22 * h, 4 * h * h, 13 * h, -3 * h * h],
                    [54, 13 * h, 156, -22 * h],
                    [-13 * h, -3 * h * h, -22 * h, 4 * h * h],
                ]
            )
        )
        sl = slice(2 * e, 2 * e + 4)
        K[sl, sl] += k
        M[sl, sl] += me
    ia = int(np.argmin(np.abs(xs - a)))
    M[2 * ia, 2 * ia] += m
    M[2 * ia + 1, 2 * ia + 1] += J
    w2 = sla.eigh(K[2:, 2:], M[2:, 2:], eigvals_only=True)
    return np.sqrt(w2) / (2 * np.pi), xs


# ----------------------------------------------------------------------------- bare beam


def test_bare_cantilever_roots() -> None:
    lam = an.cantilever_beta_l(5)
    np.testing.assert_allclose(lam[:3], [1.875104069, 4.694091133, 7.854757438], rtol=1e-9)
    # Higher roots approach (2n - 1) pi / 2.
    assert 0.0 < lam[4] - 4.5 * np.pi < 2e-6
    np.testing.assert_allclose(1 + np.cos(lam) * np.cosh(lam), 0.0, atol=1e-7 * np.cosh(lam[-1]))


def test_bare_cantilever_frequency_and_uniform_load() -> None:
    f = an.cantilever_frequencies_hz(L35, EI35, MU35, 2)
    expected = 1.875104069**2 / (2 * np.pi * L35**2) * np.sqrt(EI35 / MU35)
    assert f[0] == pytest.approx(expected, rel=1e-9)
    assert f[1] / f[0] == pytest.approx((4.694091133 / 1.875104069) ** 2, rel=1e-9)
    assert an.cantilever_uniform_load_tip_deflection(2.0, 3.0, 5.0) == pytest.approx(
        5.0 * 16 / 24.0
    )


# --------------------------------------------------------------------------- point mass


def test_point_mass_zero_mass_gives_bare_beam() -> None:
    for alpha in (0.0, 0.3, 0.857, 1.0):
        lam = an.cantilever_point_mass_beta_l(0.0, alpha, 0.0, 3)
        np.testing.assert_allclose(lam, an.cantilever_beta_l(3), rtol=1e-10)


@pytest.mark.parametrize("mass_ratio", [0.1, 1.0, 1.7926, 10.0, 1000.0])
def test_tip_mass_matches_transcendental_equation(mass_ratio: float) -> None:
    lam = an.cantilever_point_mass_beta_l(mass_ratio, 1.0, 0.0, 3)
    # Independent root of Blevins' tip-mass equation near each value.
    for x in lam:
        ref = brentq(lambda t: an.tip_mass_frequency_equation(t, mass_ratio), x - 0.05, x + 0.05)
        assert x == pytest.approx(ref, rel=1e-10)
    # Blevins Table 8-8: m / (rho A L) = 1 -> lambda_1 = 1.2479.
    if mass_ratio == 1.0:
        assert lam[0] == pytest.approx(1.24792, abs=1e-5)


def test_mass_at_clamp_gives_bare_beam() -> None:
    bare = an.cantilever_frequencies_hz(L35, EI35, MU35, 3)
    for a in (0.0, 1e-7):
        f = an.cantilever_point_mass_frequencies_hz(L35, EI35, MU35, M_GYRO, a, 0.0, 3)
        np.testing.assert_allclose(f, bare, rtol=1e-6)


def test_mass_position_continuity_to_tip() -> None:
    tip = an.cantilever_point_mass_frequency_hz(L35, EI35, MU35, M_GYRO, L35)
    near = an.cantilever_point_mass_frequency_hz(L35, EI35, MU35, M_GYRO, L35 * (1 - 1e-7))
    assert near == pytest.approx(tip, rel=1e-6)
    # The frequency falls monotonically as the mass moves towards the tip.
    fs = [
        an.cantilever_point_mass_frequency_hz(L35, EI35, MU35, M_GYRO, a)
        for a in np.linspace(5e-3, L35, 8)
    ]
    assert np.all(np.diff(fs) < 0)


@pytest.mark.parametrize("J", [0.0, 2.7e-7])
def test_point_mass_interior_matches_hermite_fe(J: float) -> None:
    exact = an.cantilever_point_mass_frequencies_hz(L35, EI35, MU35, M_GYRO, A_GYRO, J, 3)
    fe, _ = _hermite_cantilever(L35, EI35, MU35, M_GYRO, A_GYRO, J, ne=70)
    np.testing.assert_allclose(fe[:3], exact, rtol=2e-6)


def test_rotary_inertia_lowers_frequency() -> None:
    f0 = an.cantilever_point_mass_frequency_hz(L35, EI35, MU35, M_GYRO, A_GYRO)
    J = M_GYRO * 25.5e-3**2 / 12.0  # the 25.5 mm PCB lying along the strip
    fj = an.cantilever_point_mass_frequency_hz(L35, EI35, MU35, M_GYRO, A_GYRO, J)
    assert fj < f0 * 0.96
    assert fj == pytest.approx(130.0, abs=0.1)
    # Tip case with rotary inertia against the Hermite FE too.
    exact = an.cantilever_point_mass_frequency_hz(L35, EI35, MU35, M_GYRO, L35, J)
    fe, _ = _hermite_cantilever(L35, EI35, MU35, M_GYRO, L35, J)
    assert fe[0] == pytest.approx(exact, rel=2e-6)


def test_point_mass_rejects_bad_position() -> None:
    with pytest.raises(ValueError, match="mass_position"):
        an.cantilever_point_mass_frequency_hz(L35, EI35, MU35, M_GYRO, 1.1 * L35)


# ----------------------------------------------------------------------------- Rayleigh


@pytest.mark.parametrize("shape", ["static", "point_load", "tip_load"])
def test_rayleigh_is_an_upper_bound_within_two_percent_for_l35(shape: str) -> None:
    exact = an.cantilever_point_mass_frequency_hz(L35, EI35, MU35, M_GYRO, A_GYRO)
    ray = an.rayleigh_point_mass_frequency_hz(L35, EI35, MU35, M_GYRO, A_GYRO, shape=shape)
    assert 0.0 < ray / exact - 1.0 < 0.02


def test_rayleigh_tip_point_load_is_33_over_140_formula() -> None:
    ray = an.rayleigh_point_mass_frequency_hz(L35, EI35, MU35, M_GYRO, L35, shape="point_load")
    eff = an.tip_mass_effective_mass_frequency_hz(L35, EI35, MU35, M_GYRO)
    assert ray == pytest.approx(eff, rel=1e-12)
    exact = an.cantilever_point_mass_frequency_hz(L35, EI35, MU35, M_GYRO, L35)
    assert 0.0 < eff / exact - 1.0 < 1e-3


def test_rayleigh_with_rotary_inertia_bounds_exact() -> None:
    J = 2.7e-7
    exact = an.cantilever_point_mass_frequency_hz(L35, EI35, MU35, M_GYRO, A_GYRO, J)
    ray = an.rayleigh_point_mass_frequency_hz(L35, EI35, MU35, M_GYRO, A_GYRO, J)
    assert 0.0 < ray / exact - 1.0 < 0.01


# ------------------------------------------------------------------------------- statics


def test_static_solution_matches_numerical_integration_of_moment() -> None:
    args = (L35, EI35, MU35, M_GYRO, A_GYRO, G)

    def curvature(x: float) -> float:
        return float(an.static_curvature(x, *args))

    def slope(x: float) -> float:
        return quad(curvature, 0.0, x, points=[A_GYRO] if x > A_GYRO else None)[0]

    for x in (0.01, A_GYRO, 0.033, L35):
        assert an.static_slope(x, *args) == pytest.approx(slope(x), rel=1e-10)
        defl = quad(slope, 0.0, x, points=[A_GYRO] if x > A_GYRO else None)[0]
        assert an.static_deflection(x, *args) == pytest.approx(defl, rel=1e-8)
    # Moment by statics: at the root it balances the point load arm and the self weight.
    m_root = -(M_GYRO * A_GYRO + MB35 * L35 / 2) * G
    assert curvature(0.0) * EI35 == pytest.approx(m_root, rel=1e-12)


def test_eq9_eq10_equal_general_static_solution_at_tip() -> None:
    theta9 = an.eq9_tip_rotation(L35, EI35, M_GYRO, MB35, G)
    y10 = an.eq10_tip_deflection(L35, EI35, M_GYRO, MB35, G)
    assert theta9 == pytest.approx(an.static_slope(L35, L35, EI35, MU35, M_GYRO, L35, G), rel=1e-12)
    assert y10 == pytest.approx(
        an.static_deflection(L35, L35, EI35, MU35, M_GYRO, L35, G), rel=1e-12
    )
    x = np.linspace(0.0, L35, 7)
    np.testing.assert_allclose(
        an.eq7_slope(x, L35, EI35, M_GYRO, MB35, G),
        an.static_slope(x, L35, EI35, MU35, M_GYRO, L35, G),
        rtol=1e-12,
    )
    np.testing.assert_allclose(
        an.eq8_deflection(x, L35, EI35, M_GYRO, MB35, G),
        an.static_deflection(x, L35, EI35, MU35, M_GYRO, L35, G),
        rtol=1e-12,
        atol=1e-20,
    )
    assert an.eq12_tip_flexibility(L35, EI35, M_GYRO, MB35) == pytest.approx(-y10 / G, rel=1e-12)
    # L-35 numbers (docs/paper-formulas.md): per G, mass at the tip.
    assert theta9 * DEG == pytest.approx(-0.05023, abs=5e-6)
    assert y10 * 1e3 == pytest.approx(-0.020858, abs=5e-7)


def test_l35_static_mass_at_30mm() -> None:
    u_tip = an.static_deflection(L35, L35, EI35, MU35, M_GYRO, A_GYRO, G)
    th_a = an.static_slope(A_GYRO, L35, EI35, MU35, M_GYRO, A_GYRO, G)
    assert u_tip * 1e3 == pytest.approx(-0.017187, abs=5e-7)
    assert th_a * DEG == pytest.approx(-0.038973, abs=5e-6)


# ------------------------------------------------------------------------------ dynamics


def test_sdof_transfer_at_resonance_and_static() -> None:
    fn, zeta, eta = 138.95, 0.02, 0.04
    wn = 2 * np.pi * fn
    h = an.sdof_base_excitation(fn, fn, zeta=zeta)
    assert abs(h) == pytest.approx(1 / (2 * zeta * wn**2), rel=1e-12)
    assert np.angle(h) == pytest.approx(np.pi / 2, abs=1e-12)  # -1/(i x): +90 deg
    hs = an.sdof_base_excitation(fn, fn, eta=eta)
    assert abs(hs) == pytest.approx(1 / (eta * wn**2), rel=1e-12)
    assert an.sdof_base_excitation(0.0, fn, zeta=zeta) == pytest.approx(-1 / wn**2)
    f = np.linspace(0.0, 300.0, 31)
    np.testing.assert_allclose(
        np.abs(an.sdof_base_excitation(f, fn, zeta=zeta)) * wn**2,
        an.eq15_magnification(f / fn, zeta),
        rtol=1e-12,
    )
    with pytest.raises(ValueError):
        an.sdof_base_excitation(f, fn, zeta=zeta, eta=eta)


def test_eq21_eq23_relations() -> None:
    theta = abs(an.eq9_tip_rotation(L35, EI35, M_GYRO, MB35, 1.0))
    f = np.array([0.1, 1.0, 10.0, 40.0])
    sa = an.eq21_sa(f, 138.95, 0.02, theta)
    sj = an.eq23_sj(f, 138.95, 0.02, theta)
    np.testing.assert_allclose(sa / (2 * np.pi * f), sj, rtol=1e-12)  # Eq. (24)
    assert sj[0] == pytest.approx(theta, rel=1e-6)
    assert an.eq15_phase(1.0, 0.02) == pytest.approx(np.pi / 2)
    # Eq. (23) with the mass at the tip: 0.0502 (deg/s)/(G/s) at low frequency.
    assert sj[0] * G * DEG == pytest.approx(0.05023, abs=5e-5)
    assert sj[3] * G * DEG == pytest.approx(0.05477, abs=5e-5)
    # The paper's "constant within +/-2 % up to 40 Hz" does not follow from Eq. (23):
    # at beta = 40/138.95 it has risen by 9 %; +2 % needs fn >= 40 Hz / 0.14 = 286 Hz.
    assert sj[3] / sj[0] == pytest.approx(1.0903, abs=1e-4)
    assert an.eq15_magnification(40.0 / 286.0, 0.02) == pytest.approx(1.02, abs=1e-3)


# ---------------------------------------------------------------------------- Timoshenko


def _timoshenko_shooting(
    length: float, E: float, Gs: float, A: float, I: float, rho: float, kappa: float, f_guess: float
) -> float:
    """Independent check: shoot the Timoshenko ODEs from the clamp, root of the free-end det."""
    kga, ei = kappa * Gs * A, E * I

    def det(w: float) -> float:
        def rhs(_x: float, y: np.ndarray) -> list[float]:
            return [
                y[1],
                y[3] - rho * A * w**2 / kga * y[0],
                y[3],
                (-kga * (y[1] - y[2]) - rho * I * w**2 * y[2]) / ei,
            ]

        cols = []
        for y0 in ([0.0, 1.0, 0.0, 0.0], [0.0, 0.0, 0.0, 1.0]):
            s = solve_ivp(rhs, (0.0, length), y0, method="DOP853", rtol=1e-11, atol=1e-14)
            y = s.y[:, -1]
            cols.append([y[3], y[1] - y[2]])
        return float(np.linalg.det(np.array(cols)))

    w0 = 2 * np.pi * f_guess
    return brentq(det, 0.97 * w0, 1.03 * w0, xtol=1e-10) / (2 * np.pi)


@pytest.mark.parametrize("slenderness", [2.0, 10.0])
def test_timoshenko_matches_shooting(slenderness: float) -> None:
    E, nu, rho, b, length = 200e9, 0.3, 7800.0, 0.01, 0.1
    h = length / slenderness
    A, I = b * h, b * h**3 / 12
    Gs = E / (2 * (1 + nu))
    f = an.timoshenko_cantilever_frequency_hz(length, E, Gs, A, I, rho, 5 / 6)
    assert f == pytest.approx(_timoshenko_shooting(length, E, Gs, A, I, rho, 5 / 6, f), rel=1e-8)


def test_timoshenko_tends_to_euler_bernoulli_and_is_below() -> None:
    E, nu, rho, b, length = 200e9, 0.3, 7800.0, 0.01, 0.1
    Gs = E / (2 * (1 + nu))
    ratios = []
    for slenderness in (2.0, 5.0, 10.0, 30.0, 100.0, 300.0):
        h = length / slenderness
        A, I = b * h, b * h**3 / 12
        eb = an.cantilever_frequencies_hz(length, E * I, rho * A, 1)[0]
        ratios.append(an.timoshenko_cantilever_frequency_hz(length, E, Gs, A, I, rho, 5 / 6) / eb)
    ratios = np.array(ratios)
    assert np.all(ratios < 1.0)
    assert np.all(np.diff(ratios) > 0)
    assert ratios[0] == pytest.approx(0.8505, abs=1e-3)  # stubby L/h = 2
    assert ratios[2] == pytest.approx(0.99213, abs=1e-4)  # L/h = 10
    assert 1.0 - ratios[-1] < 1e-5
    # Higher mode, L/h = 10: also below EB, by more.
    h = length / 10
    A, I = b * h, b * h**3 / 12
    eb2 = an.cantilever_frequencies_hz(length, E * I, rho * A, 2)[1]
    f2 = an.timoshenko_cantilever_frequency_hz(length, E, Gs, A, I, rho, 5 / 6, mode=2)
    assert 0.9 < f2 / eb2 < ratios[2]


def test_timoshenko_l35_is_essentially_euler_bernoulli() -> None:
    Gs = E_SS / (2 * (1 + NU_SS))
    f = an.timoshenko_cantilever_frequency_hz(
        L35, E_SS, Gs, W35 * T35, W35 * T35**3 / 12, RHO_SS, 5 / 6
    )
    eb = an.cantilever_frequencies_hz(L35, EI35, MU35, 1)[0]
    assert 1.0 - f / eb == pytest.approx(1.6e-4, abs=0.2e-4)  # shear + rotary, L/t = 70


# ------------------------------------------------------------------ paper findings (pinned)


def test_eq26_as_printed_does_not_reproduce_table1() -> None:
    length, width, thick = _table1_arrays()
    tab = np.array(paper.TABLE1_EQ26_HZ)
    rel = an.eq26_frequency_hz(length, width, thick, E_SS, RHO_SS, M_GYRO) / tab - 1.0
    assert rel.mean() == pytest.approx(-0.0731, abs=5e-4)
    assert np.abs(rel).max() == pytest.approx(0.0866, abs=5e-4)
    assert an.eq26_frequency_hz(L35, W35, T35, E_SS, RHO_SS, M_GYRO) == pytest.approx(
        130.18, abs=0.01
    )


def test_eq26_as_tabulated_reproduces_all_18_rows() -> None:
    length, width, thick = _table1_arrays()
    tab = np.array(paper.TABLE1_EQ26_HZ)
    f = an.eq26_as_tabulated_hz(length, width, thick, E_SS, RHO_SS, M_GYRO)
    np.testing.assert_allclose(f, tab, rtol=5e-5)  # printed to 2 decimals
    # ... and only with the mass 5 mm from the tip: 4 or 6 mm miss by > 1.4 %.
    for offset in (4e-3, 6e-3):
        g = an.eq26_as_tabulated_hz(length, width, thick, E_SS, RHO_SS, M_GYRO, offset)
        assert np.abs(g / tab - 1).min() > 0.014


def test_other_eq26_variants_do_not_reproduce_table1() -> None:
    length, width, thick = _table1_arrays()
    tab = np.array(paper.TABLE1_EQ26_HZ)
    inertia = width * thick**3 / 12
    mb = RHO_SS * width * thick * length
    variants = {}
    for e_name, e_mod in (("E", E_SS), ("E/(1-nu^2)", E_SS / (1 - NU_SS**2))):
        k1 = 3 * e_mod * inertia / length**3
        k2 = 8 * e_mod * inertia / length**3
        for k_name, k in (("k1", k1), ("k2", k2), ("(k1+k2)/2", (k1 + k2) / 2), ("k1+k2", k1 + k2)):
            for m_name, frac in (
                ("m1+mb", 1.0),
                ("m1+0.25mb", 0.25),
                ("m1+33/140mb", 33 / 140),
                ("m1", 0.0),
            ):
                variants[k_name, m_name, e_name] = np.sqrt(k / (M_GYRO + frac * mb)) / (2 * np.pi)
        variants["Eq12", "1/sqrt(delta)", e_name] = (
            1 / np.sqrt(an.eq12_tip_flexibility(length, e_mod * inertia, M_GYRO, mb)) / (2 * np.pi)
        )
    worst = {key: float(np.abs(v / tab - 1).max()) for key, v in variants.items()}
    assert min(worst.values()) > 0.05, min(worst, key=worst.get)


def test_table1_fea_vs_exact_euler_bernoulli() -> None:
    """The FEA column is within -2.5/+1.3 % of exact EB with the mass at L - 5 mm (the
    thick strips lower: shear/3-D effects), whereas the Eq. (26) column scatters -10/+5 %."""
    length, width, thick = _table1_arrays()
    fea = np.array(paper.TABLE1_FEA_HZ)
    exact = np.array(
        [
            an.cantilever_point_mass_frequency_hz(
                L, E_SS * w * t**3 / 12, RHO_SS * w * t, M_GYRO, L - 5e-3
            )
            for L, w, t in zip(length, width, thick, strict=True)
        ]
    )
    rel = fea / exact - 1
    assert exact[9] == pytest.approx(137.24, abs=0.01)
    assert rel[9] == pytest.approx(0.0125, abs=5e-4)
    assert -0.026 < rel.min() and rel.max() < 0.0135
    rel26 = np.array(paper.TABLE1_EQ26_HZ) / exact - 1
    assert rel26.min() < -0.10 and rel26.max() > 0.05


def test_table3_omega_at_1_and_40_hz_is_eq21_with_tip_mass() -> None:
    """Table 3's Omega columns at 1 and 40 Hz are Eq. (21) with m1 at the tip (Eq. 9),
    fn = 138.95 Hz, zeta = 0.02, to every printed digit; the 139 Hz column is not."""
    theta = abs(an.eq9_tip_rotation(L35, EI35, M_GYRO, MB35, 1.0))
    levels = np.array(paper.TABLE3_LEVELS_G)
    for freq in (1.0, 40.0):
        omega = an.eq21_sa(freq, 138.95, 0.02, theta) * G * DEG * levels
        np.testing.assert_array_equal(np.round(omega, 2), paper.TABLE3_OMEGA_DEG_S[freq])
    # With the mass at x = 30 mm the same formula gives 22 % less.
    th30 = abs(an.static_slope(A_GYRO, L35, EI35, MU35, M_GYRO, A_GYRO, 1.0))
    assert an.eq21_sa(1.0, 138.95, 0.02, th30) * G * DEG == pytest.approx(0.2449, abs=1e-4)
    # 139 Hz: the table implies a peak magnification of 23.39, not 1/(2 zeta) = 25.
    mag = paper.TABLE3_OMEGA_DEG_S[139.0][4] / (theta * G * DEG * 2 * np.pi * 139.0)
    assert mag == pytest.approx(23.39, abs=0.01)


def test_table3_u_tip_is_static_with_mass_at_30mm() -> None:
    """U_tip at 1 Hz fits 0.0168 mm/G: mass at 30 mm (EB 0.0172), not at the tip (0.0209)."""
    levels = np.array(paper.TABLE3_LEVELS_G)
    u1 = np.array(paper.TABLE3_U_TIP_MM[1.0])
    per_g = 0.0168
    np.testing.assert_array_equal(np.round(per_g * levels, 3), u1)
    mag40 = an.eq15_magnification(40.0 / 138.95, 0.02)
    np.testing.assert_array_equal(np.round(per_g * mag40 * levels, 3), paper.TABLE3_U_TIP_MM[40.0])
    eb30 = abs(an.static_deflection(L35, L35, EI35, MU35, M_GYRO, A_GYRO, G)) * 1e3
    tip = abs(an.eq10_tip_deflection(L35, EI35, M_GYRO, MB35, G)) * 1e3
    assert abs(eb30 / per_g - 1) < 0.025
    assert tip / per_g - 1 > 0.2


def test_fe_sj_equals_band_average_of_eq23_with_tip_mass() -> None:
    """0.258 mV/(G/s) = 0.0516 (deg/s)/(G/s) is Eq. (23)'s mean over 0.1-40 Hz (tip mass)."""
    theta = abs(an.eq9_tip_rotation(L35, EI35, M_GYRO, MB35, 1.0))
    mean = quad(lambda f: an.eq23_sj(f, 138.95, 0.02, theta), 0.1, 40.0)[0] / 39.9
    assert mean * G * DEG * 5.0 == pytest.approx(0.258, abs=1e-3)


def test_max_jerk_with_eq23s_own_sj_at_40_hz() -> None:
    """The paper's 4844 G/s is 1250 mV / 0.258 mV/(G/s) (its band S_j); with Eq. (23)'s own
    S_j at 40 Hz (mass at the tip) the 250 deg/s gyroscope would reach 4565 G/s."""
    theta = abs(an.eq9_tip_rotation(L35, EI35, M_GYRO, MB35, 1.0))
    sj40 = an.eq23_sj(40.0, 138.95, 0.02, theta) * G * DEG
    assert 250.0 / sj40 == pytest.approx(4565, abs=2)
