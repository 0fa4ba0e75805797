"""Closed-form and semi-analytic references for cantilever jerk sensors (all SI).

Everything here is independent of the finite-element pipeline: the FE tests and the
report compare against these functions.  Each function cites its source:

* the paper ("A Developed Jerk Sensor for Seismic Vibration Measurements", 2023),
  cited as ``paper Eq. (n)``;
* Blevins, *Formulas for Natural Frequency and Mode Shape* (1979), ch. 8 (straight
  beams: single-span beams, Table 8-1; beams carrying masses);
* Timoshenko & Gere, *Mechanics of Materials* (cantilever deflection formulas) and
  Timoshenko, Young & Weaver, *Vibration Problems in Engineering* (Rayleigh's method,
  beams with attached masses, shear and rotary inertia);
* Rao, *Mechanical Vibrations* (6th ed.), ch. 3 (harmonic base excitation, hysteretic
  damping) and ch. 8 (continuous systems: transverse beam vibration, Rayleigh's
  method, the Timoshenko beam);
* Han, Benaroya & Wei (1999), "Dynamics of transversely vibrating beams using four
  engineering theories", J. Sound Vib. 225(5), 935-988 (Timoshenko frequency equation).

Textbook citations name the chapter/method, not equation numbers, which differ between
editions.

Conventions
-----------
* x runs from the clamp (x = 0) to the free end (x = L); w(x) is the transverse
  displacement along +z.
* ``accel`` is the base acceleration along +z.  In the base frame the strip carries
  the inertial load ``-m * accel``, so a positive ``accel`` gives a *negative*
  deflection and slope, exactly as the paper's Eqs. (9)-(10) print them
  (``y_tip = -delta_tip * a``) and as DESIGN.md's ``K u = -M r a`` gives at omega = 0.
* "mass_per_length" is the strip's mass per unit length (rho * W * t), the paper's
  ``m-bar_2``; "beam_mass" is the whole strip's mass ``m-bar_2 * L``.
* Frequencies in and out are in Hz (cyclic); angular frequencies are named omega.

Paper notation, as read here (see docs/paper-formulas.md): in Eqs. (5)-(12) and
(20)-(23) the symbol ``m_2`` is used for the *mass per unit length* (Eq. 6 only
integrates to Eq. 9 if it is), so ``m_2 L`` (Eqs. 12, 20-23) and ``m-bar_2 L``
(Eqs. 9, 10, 26) both denote the strip's total mass.
"""

from __future__ import annotations

from collections.abc import Callable
from typing import Literal

import numpy as np
from numpy.typing import ArrayLike, NDArray
from scipy.optimize import brentq

__all__ = [
    "STANDARD_GRAVITY",
    "TABLE1_DESIGNS_MM",
    "TABLE1_EQ26_HZ",
    "TABLE1_FEA_HZ",
    "TABLE3_LEVELS_G",
    "TABLE3_OMEGA_DEG_S",
    "TABLE3_U_TIP_MM",
    "cantilever_beta_l",
    "cantilever_frequencies_hz",
    "cantilever_point_mass_beta_l",
    "cantilever_point_mass_frequencies_hz",
    "cantilever_point_mass_frequency_hz",
    "cantilever_uniform_load_tip_deflection",
    "eq7_slope",
    "eq8_deflection",
    "eq9_tip_rotation",
    "eq10_tip_deflection",
    "eq12_tip_flexibility",
    "eq15_magnification",
    "eq15_phase",
    "eq21_sa",
    "eq23_sj",
    "eq26_as_tabulated_hz",
    "eq26_frequency_hz",
    "rayleigh_point_mass_frequency_hz",
    "rectangle_second_moment",
    "sdof_base_excitation",
    "static_curvature",
    "static_deflection",
    "static_slope",
    "timoshenko_cantilever_frequency_hz",
    "tip_mass_effective_mass_frequency_hz",
    "tip_mass_frequency_equation",
]

STANDARD_GRAVITY = 9.80665
"""1 G in m/s^2 (the conversion factor; unit conversion proper lives at the edges)."""

TABLE1_DESIGNS_MM: tuple[tuple[float, float, float], ...] = tuple(
    (length, width, thickness)
    for length in (30.0, 35.0, 40.0)
    for width in (15.0, 20.0)
    for thickness in (0.5, 1.0, 1.5)
)
"""Paper Table 1 models 1-18 as (length, width, thickness) in mm, in table order."""

TABLE1_EQ26_HZ: tuple[float, ...] = (
    166.55, 419.01, 700.13, 184.37, 453.30, 746.52,
    127.27, 316.34, 524.49, 140.23, 340.35, 556.22,
    100.90, 248.06, 408.52, 110.69, 265.61, 431.27,
)  # fmt: skip
"""Paper Table 1, column "Equation (26)" (Hz), models 1-18."""

TABLE1_FEA_HZ: tuple[float, ...] = (
    162.21, 425.81, 724.35, 183.61, 474.7, 798.0,
    122.82, 321.95, 548.05, 138.95, 358.44, 602.68,
    96.932, 253.52, 431.38, 109.56, 281.76, 473.34,
)  # fmt: skip
"""Paper Table 1, column "FEA" (Hz), models 1-18 (ANSYS, 5 g point mass 5 mm from tip)."""

TABLE3_LEVELS_G: tuple[float, ...] = (0.10, 0.25, 0.50, 0.75, 1.00, 1.25, 1.50, 1.75, 2.00)
"""Paper Table 3 input acceleration levels (G)."""

TABLE3_U_TIP_MM: dict[float, tuple[float, ...]] = {
    1.0: (0.002, 0.004, 0.008, 0.013, 0.017, 0.021, 0.025, 0.029, 0.034),
    40.0: (0.002, 0.005, 0.009, 0.014, 0.018, 0.023, 0.027, 0.032, 0.037),
    139.0: (0.039, 0.098, 0.196, 0.295, 0.393, 0.491, 0.589, 0.687, 0.789),
}
"""Paper Table 3 tip deflection amplitude (mm) per excitation frequency (Hz), L-35."""

TABLE3_OMEGA_DEG_S: dict[float, tuple[float, ...]] = {
    1.0: (0.03, 0.08, 0.16, 0.24, 0.32, 0.39, 0.47, 0.55, 0.63),
    40.0: (1.38, 3.44, 6.88, 10.32, 13.76, 17.21, 20.65, 24.09, 27.53),
    139.0: (102.61, 256.53, 513.05, 769.58, 1026.11, 1282.63, 1539.6, 1795.69, 2052.21),
}
"""Paper Table 3 tip angular velocity amplitude (deg/s) per excitation frequency (Hz)."""

FloatOrArray = float | NDArray[np.float64]


def _out(value: NDArray[np.float64]) -> FloatOrArray:
    """Return a 0-d result as a Python float, anything else unchanged."""
    value = np.asarray(value, dtype=float)
    return float(value) if value.ndim == 0 else value


def rectangle_second_moment(width: ArrayLike, thickness: ArrayLike) -> FloatOrArray:
    """Second moment of area of a W x t rectangle about its in-plane (width) axis, W t^3 / 12.

    Source: any strength-of-materials text (Timoshenko & Gere); paper text after Eq. (26).
    """
    return _out(np.asarray(width, dtype=float) * np.asarray(thickness, dtype=float) ** 3 / 12.0)


# --------------------------------------------------------------------------------------
# Paper Eq. (26) and the variant that reproduces its Table 1
# --------------------------------------------------------------------------------------


def eq26_frequency_hz(
    length: ArrayLike,
    width: ArrayLike,
    thickness: ArrayLike,
    youngs_modulus: ArrayLike,
    density: ArrayLike,
    tip_mass: ArrayLike,
) -> FloatOrArray:
    """First natural frequency by paper Eq. (26) exactly as printed.

    ``2 pi f = sqrt(((k1 + k2) / 2) / (m1 + m-bar_2 L))`` with ``k1 = 3 EI / L^3``,
    ``k2 = 8 EI / L^3``, ``I = W t^3 / 12`` and ``m-bar_2 = rho W t`` (mass per length),
    so the denominator is the gyroscope mass plus the *whole* strip mass.

    This does **not** reproduce the paper's own Table 1 "Equation (26)" column (it is
    7 % low on average, 8.7 % at worst; 130.18 Hz instead of 140.23 Hz for the L-35);
    :func:`eq26_as_tabulated_hz` does.  As a physical estimate it is crude: the
    average of two stiffnesses over the full mass has no derivation behind it.
    """
    length = np.asarray(length, dtype=float)
    ei = np.asarray(youngs_modulus, dtype=float) * rectangle_second_moment(width, thickness)
    k1 = 3.0 * ei / length**3
    k2 = 8.0 * ei / length**3
    mass = (
        np.asarray(tip_mass, dtype=float)
        + np.asarray(density, dtype=float)
        * np.asarray(width, dtype=float)
        * np.asarray(thickness, dtype=float)
        * length
    )
    return _out(np.sqrt(0.5 * (k1 + k2) / mass) / (2.0 * np.pi))


def eq26_as_tabulated_hz(
    length: ArrayLike,
    width: ArrayLike,
    thickness: ArrayLike,
    youngs_modulus: ArrayLike,
    density: ArrayLike,
    tip_mass: ArrayLike,
    mass_offset_from_tip: ArrayLike = 5.0e-3,
) -> FloatOrArray:
    """Paper Eq. (26) the way the Table 1 "Equation (26)" column was evaluated.

    Identical to :func:`eq26_frequency_hz` except that the point-mass stiffness is
    taken at the gyroscope position ``a = L - mass_offset_from_tip`` (the FE model puts
    the 5 g mass 5 mm from the tip, paper Sec. 2.4.3)::

        k1 = 3 EI / a^3,   k2 = 8 EI / L^3,   2 pi f = sqrt(((k1 + k2)/2) / (m1 + rho W t L))

    With E = 195 GPa, rho = 7969 kg/m^3 and m1 = 5 g this reproduces all 18 tabulated
    values to within 0.004 % (i.e. to the printed rounding); a 4 or 6 mm offset already
    misses by 1.5-2.5 %.  None of the other variants tried (effective masses m1 + 0.25 or
    33/140 of the strip, or m1 alone; plate modulus E/(1 - nu^2); k1, k2, (k1+k2)/2 or
    k1 + k2 at L; the Eq. (12) flexibility) gets closer than 5.1 % in its worst row; see
    docs/paper-formulas.md and tests/test_analytic.py.
    """
    length = np.asarray(length, dtype=float)
    a = length - np.asarray(mass_offset_from_tip, dtype=float)
    ei = np.asarray(youngs_modulus, dtype=float) * rectangle_second_moment(width, thickness)
    k1 = 3.0 * ei / a**3
    k2 = 8.0 * ei / length**3
    mass = (
        np.asarray(tip_mass, dtype=float)
        + np.asarray(density, dtype=float)
        * np.asarray(width, dtype=float)
        * np.asarray(thickness, dtype=float)
        * length
    )
    return _out(np.sqrt(0.5 * (k1 + k2) / mass) / (2.0 * np.pi))


# --------------------------------------------------------------------------------------
# Bare Euler-Bernoulli cantilever
# --------------------------------------------------------------------------------------


def cantilever_beta_l(n_modes: int) -> NDArray[np.float64]:
    """Roots beta_n L of the clamped-free frequency equation ``1 + cos(x) cosh(x) = 0``.

    Solved as ``cos(x) + 1/cosh(x) = 0`` (no overflow) by brentq on the bracket
    [(n-1) pi, n pi], which holds exactly one root for every n >= 1.
    Source: Blevins Table 8-1, case "clamped-free" (1.87510, 4.69409, 7.85476, ...);
    Rao ch. 8 (cantilever frequency equation).
    """
    if n_modes < 1:
        raise ValueError(f"n_modes must be at least 1, got {n_modes}.")

    def f(x: float) -> float:
        return float(np.cos(x) + 1.0 / np.cosh(x))

    roots = [
        brentq(f, (n - 1) * np.pi, n * np.pi, xtol=1e-14, rtol=1e-15) for n in range(1, n_modes + 1)
    ]
    return np.array(roots)


def cantilever_frequencies_hz(
    length: float, EI: float, mass_per_length: float, n_modes: int
) -> NDArray[np.float64]:
    """First ``n_modes`` bending frequencies (Hz) of a uniform Euler-Bernoulli cantilever.

    ``f_n = (beta_n L)^2 / (2 pi L^2) * sqrt(EI / (rho A))``.
    Source: Blevins Table 8-1; Rao ch. 8.
    """
    lam = cantilever_beta_l(n_modes)
    return lam**2 / (2.0 * np.pi * length**2) * np.sqrt(EI / mass_per_length)


def cantilever_uniform_load_tip_deflection(
    length: ArrayLike, EI: ArrayLike, q: ArrayLike
) -> FloatOrArray:
    """Tip deflection ``q L^4 / (8 EI)`` of a cantilever under a uniform load q (N/m).

    Positive in the direction of q.  Source: Timoshenko & Gere, Mechanics of Materials,
    Table of beam deflections (cantilever, uniform load); paper Eq. (10) with m1 = 0.
    """
    length = np.asarray(length, dtype=float)
    return _out(np.asarray(q, dtype=float) * length**4 / (8.0 * np.asarray(EI, dtype=float)))


# --------------------------------------------------------------------------------------
# Exact Euler-Bernoulli cantilever with a point mass (and rotary inertia) at x = a
# --------------------------------------------------------------------------------------


def tip_mass_frequency_equation(beta_l: ArrayLike, mass_ratio: ArrayLike) -> FloatOrArray:
    """Classical tip-mass frequency function, zero at the natural frequencies.

    ``1 + cos(bL) cosh(bL) + (m / (rho A L)) bL (cos(bL) sinh(bL) - sin(bL) cosh(bL))``.
    Source: Blevins ch. 8 (cantilever carrying an end mass, no rotary inertia);
    Timoshenko, Young & Weaver (beam with a mass at the end).
    """
    x = np.asarray(beta_l, dtype=float)
    r = np.asarray(mass_ratio, dtype=float)
    return _out(
        1.0 + np.cos(x) * np.cosh(x) + r * x * (np.cos(x) * np.sinh(x) - np.sin(x) * np.cosh(x))
    )


def _segment_basis(z: NDArray[np.float64], z_end: NDArray[np.float64]) -> NDArray[np.float64]:
    """Derivatives 0..3 (w.r.t. z) of the bounded beam basis on a segment [0, z_end].

    Basis ``cos z, sin z, exp(-z), exp(z - z_end)``: it spans the same space as
    cos, sin, cosh, sinh, but every entry stays within [-1, 1] on the segment, so the
    characteristic determinant neither overflows nor loses digits to cancellation.
    ``z`` and ``z_end`` broadcast together; returns shape ``z.shape + (4, 4)``
    (derivative order, function).
    """
    c, s = np.cos(z), np.sin(z)
    em, ep = np.exp(-z), np.exp(z - z_end)
    out = np.empty(z.shape + (4, 4))
    out[..., 0, :] = np.stack([c, s, em, ep], axis=-1)
    out[..., 1, :] = np.stack([-s, c, -em, ep], axis=-1)
    out[..., 2, :] = np.stack([-c, -s, em, ep], axis=-1)
    out[..., 3, :] = np.stack([s, -c, -em, ep], axis=-1)
    return out


def _point_mass_matrix(
    lam: NDArray[np.float64], alpha: float, mu: float, jr: float
) -> NDArray[np.float64]:
    """8 x 8 characteristic matrices (stacked over ``lam``) of the two-segment cantilever.

    Unknowns: the 4 basis coefficients of segment 1 (x in [0, a], local z = beta x) and
    of segment 2 (x in [a, L], local z = beta (x - a)).  Rows: clamp w = w' = 0; at x = a
    continuity of w and w', then the moment and shear jumps derived from Hamilton's
    principle (jump [f] = f(a+) - f(a-)):

        EI [w'']  = -J omega^2 w'(a)        (rotary inertia J)
        EI [w'''] = +m omega^2 w(a)         (point mass m)

    and the free end w'' = w''' = 0.  In terms of z these read
    ``[W_zz] = -j lam^3 W_z`` and ``[W_zzz] = mu lam W`` with mu = m / (rho A L),
    j = J / (rho A L^3), lam = beta L.  At a = L the last two give the classical tip
    conditions EI w''(L) = J omega^2 w'(L), EI w'''(L) = -m omega^2 w(L).
    """
    lam = np.atleast_1d(np.asarray(lam, dtype=float))
    z1e, z2e = lam * alpha, lam * (1.0 - alpha)
    n = lam.size
    mat = np.zeros((n, 8, 8))
    zero = np.zeros(n)
    b1_0, b1_a = _segment_basis(zero, z1e), _segment_basis(z1e, z1e)
    b2_0, b2_e = _segment_basis(zero, z2e), _segment_basis(z2e, z2e)
    mat[:, 0, :4] = b1_0[:, 0]
    mat[:, 1, :4] = b1_0[:, 1]
    mat[:, 2, :4], mat[:, 2, 4:] = -b1_a[:, 0], b2_0[:, 0]
    mat[:, 3, :4], mat[:, 3, 4:] = -b1_a[:, 1], b2_0[:, 1]
    mat[:, 4, :4] = -b1_a[:, 2] + (jr * lam**3)[:, None] * b1_a[:, 1]
    mat[:, 4, 4:] = b2_0[:, 2]
    mat[:, 5, :4] = -b1_a[:, 3] - (mu * lam)[:, None] * b1_a[:, 0]
    mat[:, 5, 4:] = b2_0[:, 3]
    mat[:, 6, 4:] = b2_e[:, 2]
    mat[:, 7, 4:] = b2_e[:, 3]
    return mat


def _bracket_roots(
    func: Callable[[NDArray[np.float64]], NDArray[np.float64]],
    grid: NDArray[np.float64],
    n_roots: int,
) -> list[float]:
    """Roots of ``func`` at its sign changes on ``grid`` (ascending), refined by brentq."""
    vals = func(grid)
    roots: list[float] = []
    for i in np.flatnonzero(np.sign(vals[:-1]) * np.sign(vals[1:]) <= 0):
        lo, hi = grid[i], grid[i + 1]
        if vals[i] == 0.0:
            roots.append(float(lo))
        elif vals[i + 1] != 0.0:
            roots.append(
                brentq(lambda t: float(func(np.array([t]))[0]), lo, hi, xtol=1e-13, rtol=1e-14)
            )
        if len(roots) == n_roots:
            break
    return roots


def cantilever_point_mass_beta_l(
    mass_ratio: float, position_ratio: float, inertia_ratio: float = 0.0, n_modes: int = 1
) -> NDArray[np.float64]:
    """Exact dimensionless roots beta_n L of a cantilever with a point mass at x = a.

    Parameters are ``mass_ratio = m / (rho A L)``, ``position_ratio = a / L`` in [0, 1]
    and ``inertia_ratio = J / (rho A L^3)``.  The 8 x 8 characteristic determinant of
    :func:`_point_mass_matrix` is scanned from a Dunkerley lower bound of the first
    root (so no root is skipped) and each sign change refined with brentq.
    Reliable for mass ratios up to ~1e4.  Source: the segment-matching (transfer)
    method for beams with attached masses (Blevins ch. 8; Timoshenko, Young & Weaver),
    here for a mass anywhere along the span.
    """
    if not 0.0 <= position_ratio <= 1.0:
        raise ValueError(f"position_ratio must lie in [0, 1], got {position_ratio}.")
    if mass_ratio < 0.0 or inertia_ratio < 0.0:
        raise ValueError("mass_ratio and inertia_ratio must be non-negative.")
    if n_modes < 1:
        raise ValueError(f"n_modes must be at least 1, got {n_modes}.")
    alpha, mu, jr = float(position_ratio), float(mass_ratio), float(inertia_ratio)
    # Dunkerley: 1/w^2 <= 1/w_beam^2 + 1/w_mass^2 + 1/w_J^2, in lam^4 units.
    lam_low = (1.0 / (1.875104068711961**-4 + mu * alpha**3 / 3.0 + jr * alpha)) ** 0.25

    def det(lam: NDArray[np.float64]) -> NDArray[np.float64]:
        return np.linalg.det(_point_mass_matrix(lam, alpha, mu, jr))

    start = 0.9 * lam_low
    head = np.geomspace(start, 1.0, 60) if start < 1.0 else np.array([start])
    top = (n_modes + 1) * np.pi + 1.0
    while True:
        grid = np.concatenate([head, np.arange(max(start, 1.0) + 0.01, top, 0.01)])
        roots = _bracket_roots(det, grid, n_modes)
        if len(roots) >= n_modes:
            return np.array(roots[:n_modes])
        top *= 2.0  # pragma: no cover - the roots interlace with the bare beam's


def cantilever_point_mass_frequencies_hz(
    length: float,
    EI: float,
    mass_per_length: float,
    point_mass: float,
    mass_position: float,
    rotary_inertia: float = 0.0,
    n_modes: int = 1,
) -> NDArray[np.float64]:
    """First ``n_modes`` exact Euler-Bernoulli frequencies (Hz), point mass at x = a.

    ``mass_position`` is the distance a from the clamp (0 <= a <= L; a = L is the tip
    mass case), ``rotary_inertia`` J (kg m^2) about the bending axis.  See
    :func:`cantilever_point_mass_beta_l`; ``f = (beta L)^2 / (2 pi L^2) sqrt(EI/(rho A))``.
    """
    if not 0.0 <= mass_position <= length:
        raise ValueError(
            f"mass_position must lie between 0 and the length {length} m, got {mass_position}."
        )
    mu_l = mass_per_length * length
    lam = cantilever_point_mass_beta_l(
        point_mass / mu_l, mass_position / length, rotary_inertia / (mu_l * length**2), n_modes
    )
    return lam**2 / (2.0 * np.pi * length**2) * np.sqrt(EI / mass_per_length)


def cantilever_point_mass_frequency_hz(
    length: float,
    EI: float,
    mass_per_length: float,
    point_mass: float,
    mass_position: float,
    rotary_inertia: float = 0.0,
    mode: int = 1,
) -> float:
    """Exact Euler-Bernoulli frequency (Hz) of bending mode ``mode`` (1-based) of a
    uniform clamped-free beam with a point mass m (rotary inertia J) at x = a.

    Two beam segments [0, a] and [a, L], each ``A cos + B sin + C cosh + D sinh`` of
    beta x (in a bounded equivalent basis), clamp at 0, free at L, and at x = a
    continuity of w, w' with ``EI [w''] = -J omega^2 w'`` and ``EI [w'''] = m omega^2 w``.
    For a = L, J = 0 it solves :func:`tip_mass_frequency_equation` (Blevins ch. 8, end
    mass); for m = J = 0 it gives Blevins Table 8-1.
    """
    return float(
        cantilever_point_mass_frequencies_hz(
            length, EI, mass_per_length, point_mass, mass_position, rotary_inertia, mode
        )[mode - 1]
    )


# --------------------------------------------------------------------------------------
# Static solution: point mass at x = a plus self weight, base acceleration `accel`
# --------------------------------------------------------------------------------------


def static_deflection(
    x: ArrayLike,
    length: float,
    EI: float,
    mass_per_length: float,
    point_mass: float,
    mass_position: float,
    accel: float,
) -> FloatOrArray:
    """Static deflection w(x) of a cantilever under base acceleration ``accel`` (+z).

    Superposition of a point load P = -m accel at x = a and a uniform load
    q = -rho A accel (Timoshenko & Gere, cantilever deflection table)::

        point load, x <= a:  w = -P' x^2 (3a - x) / (6 EI)
                    x >= a:  w = -P' a^2 (3x - a) / (6 EI)         (P' = m accel)
        uniform:             w = -q' x^2 (6L^2 - 4Lx + x^2) / (24 EI)   (q' = rho A accel)

    With a = L it equals paper Eq. (8) and at x = L paper Eq. (10).
    """
    x = np.asarray(x, dtype=float)
    a = float(mass_position)
    p = point_mass * accel
    q = mass_per_length * accel
    w_p = np.where(x <= a, x**2 * (3.0 * a - x), a**2 * (3.0 * x - a)) * p / (6.0 * EI)
    w_q = q * x**2 * (6.0 * length**2 - 4.0 * length * x + x**2) / (24.0 * EI)
    return _out(-(w_p + w_q))


def static_slope(
    x: ArrayLike,
    length: float,
    EI: float,
    mass_per_length: float,
    point_mass: float,
    mass_position: float,
    accel: float,
) -> FloatOrArray:
    """Static slope w'(x) (rad) for the loading of :func:`static_deflection`.

    ``x <= a: -P' x (2a - x) / (2 EI)``, ``x >= a: -P' a^2 / (2 EI)`` plus the uniform part
    ``-q' x (3L^2 - 3Lx + x^2) / (6 EI)``.  With a = L it is paper Eq. (7), and at x = L
    paper Eq. (9).  The gyroscope at x = a reads this slope (times i omega).
    """
    x = np.asarray(x, dtype=float)
    a = float(mass_position)
    p = point_mass * accel
    q = mass_per_length * accel
    t_p = np.where(x <= a, x * (2.0 * a - x), a**2) * p / (2.0 * EI)
    t_q = q * x * (3.0 * length**2 - 3.0 * length * x + x**2) / (6.0 * EI)
    return _out(-(t_p + t_q))


def static_curvature(
    x: ArrayLike,
    length: float,
    EI: float,
    mass_per_length: float,
    point_mass: float,
    mass_position: float,
    accel: float,
) -> FloatOrArray:
    """Static curvature w''(x) = M(x) / EI for the loading of :func:`static_deflection`.

    ``M(x) = -P' (a - x)_+ - q' (L - x)^2 / 2`` (paper Eq. (2) and the moments above
    Eqs. (5) and (6), there for a = L).
    """
    x = np.asarray(x, dtype=float)
    a = float(mass_position)
    moment = (
        -point_mass * accel * np.clip(a - x, 0.0, None)
        - 0.5 * mass_per_length * accel * (length - x) ** 2
    )
    return _out(moment / EI)


# --------------------------------------------------------------------------------------
# Paper Eqs. (7)-(12): static tip response, mass at the tip
# --------------------------------------------------------------------------------------


def eq7_slope(
    x: ArrayLike, length: float, EI: float, tip_mass: float, beam_mass: float, accel: float
) -> FloatOrArray:
    """Paper Eq. (7): ``theta(x) = a/EI (m1 (x^2/2 - Lx) - m2/2 (x^3/3 - L x^2 + L^2 x))``.

    ``m2`` there is the mass per length, here ``beam_mass / length`` (see module notes).
    """
    x = np.asarray(x, dtype=float)
    m2 = beam_mass / length
    return _out(
        accel
        / EI
        * (tip_mass * (x**2 / 2 - length * x) - m2 / 2 * (x**3 / 3 - length * x**2 + length**2 * x))
    )


def eq8_deflection(
    x: ArrayLike, length: float, EI: float, tip_mass: float, beam_mass: float, accel: float
) -> FloatOrArray:
    """Paper Eq. (8): ``y(x) = a/EI (m1 (x^3/6 - L x^2/2) - m2/2 (x^4/12 - L x^3/3 + L^2 x^2/2))``.

    ``m2`` = ``beam_mass / length`` (mass per length).
    """
    x = np.asarray(x, dtype=float)
    m2 = beam_mass / length
    return _out(
        accel
        / EI
        * (
            tip_mass * (x**3 / 6 - length * x**2 / 2)
            - m2 / 2 * (x**4 / 12 - length * x**3 / 3 + length**2 * x**2 / 2)
        )
    )


def eq9_tip_rotation(
    length: ArrayLike, EI: ArrayLike, tip_mass: ArrayLike, beam_mass: ArrayLike, accel: ArrayLike
) -> FloatOrArray:
    """Paper Eq. (9): ``theta_tip = -L^2/EI (m1/2 + m-bar_2 L/6) a`` (rad).

    ``beam_mass`` is the strip's total mass m-bar_2 L; the point mass m1 is at the tip.
    Equals :func:`static_slope` at x = a = L.
    """
    length = np.asarray(length, dtype=float)
    return _out(
        -(length**2)
        / np.asarray(EI, dtype=float)
        * (np.asarray(tip_mass, dtype=float) / 2 + np.asarray(beam_mass, dtype=float) / 6)
        * np.asarray(accel, dtype=float)
    )


def eq10_tip_deflection(
    length: ArrayLike, EI: ArrayLike, tip_mass: ArrayLike, beam_mass: ArrayLike, accel: ArrayLike
) -> FloatOrArray:
    """Paper Eq. (10): ``y_tip = -L^3/EI (m1/3 + m-bar_2 L/8) a`` (m).

    ``beam_mass`` = m-bar_2 L (total strip mass), point mass at the tip.  Equals
    :func:`static_deflection` at x = a = L.
    """
    length = np.asarray(length, dtype=float)
    return _out(
        -(length**3)
        / np.asarray(EI, dtype=float)
        * (np.asarray(tip_mass, dtype=float) / 3 + np.asarray(beam_mass, dtype=float) / 8)
        * np.asarray(accel, dtype=float)
    )


def eq12_tip_flexibility(
    length: ArrayLike, EI: ArrayLike, tip_mass: ArrayLike, beam_mass: ArrayLike
) -> FloatOrArray:
    """Paper Eq. (12): ``delta_tip = m1 / (3EI/L^3) + m2 L / (8EI/L^3)`` (m per m/s^2).

    The tip deflection per unit acceleration, ``-y_tip / a`` of Eq. (10).  Note that
    ``1 / sqrt(delta_tip)`` would be the natural frequency a consistent SDOF reading
    of Eq. (12) implies; Eq. (26) does not use it.
    """
    length = np.asarray(length, dtype=float)
    ei = np.asarray(EI, dtype=float)
    return _out(
        np.asarray(tip_mass, dtype=float) / (3 * ei / length**3)
        + np.asarray(beam_mass, dtype=float) / (8 * ei / length**3)
    )


# --------------------------------------------------------------------------------------
# Rayleigh estimates
# --------------------------------------------------------------------------------------

_GL_X, _GL_W = np.polynomial.legendre.leggauss(10)


def _gauss(lo: float, hi: float) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
    half = 0.5 * (hi - lo)
    return lo + half * (_GL_X + 1.0), half * _GL_W


def rayleigh_point_mass_frequency_hz(
    length: float,
    EI: float,
    mass_per_length: float,
    point_mass: float,
    mass_position: float,
    rotary_inertia: float = 0.0,
    shape: Literal["static", "point_load", "tip_load"] = "static",
) -> float:
    """Rayleigh's upper-bound estimate of the first frequency (Hz), point mass at x = a.

    ``omega^2 = int EI w''^2 dx / (int rho A w^2 dx + m w(a)^2 + J w'(a)^2)`` with the
    trial shape ``shape``:

    * ``"static"``: the static deflection under the system's own inertial loads (point
      mass at a plus self weight), the classical choice (Rao ch. 8, Rayleigh's method
      with the static deflection curve; Timoshenko, Young & Weaver).
    * ``"point_load"``: the static shape of a point load at a (cubic up to a, straight
      beyond).  For a = L this gives exactly the textbook effective-mass formula
      ``omega^2 = (3EI/L^3) / (m + 33/140 rho A L)`` (:func:`tip_mass_effective_mass_frequency_hz`).
    * ``"tip_load"``: the static shape of a tip load whatever a is.

    Integrals by 10-point Gauss-Legendre on [0, a] and [a, L], exact for these
    piecewise polynomials.  Always >= the exact value for the same model.
    """
    a = float(mass_position)
    if shape == "static":
        params = (length, EI, mass_per_length, point_mass, a, 1.0)
    elif shape == "point_load":
        params = (length, EI, 0.0, 1.0, a, 1.0)
    elif shape == "tip_load":
        params = (length, EI, 0.0, 1.0, length, 1.0)
    else:
        raise ValueError(f"shape must be 'static', 'point_load' or 'tip_load', got {shape!r}.")
    strain = 0.0
    kinetic = 0.0
    for lo, hi in ((0.0, a), (a, length)):
        if hi <= lo:
            continue
        xg, wg = _gauss(lo, hi)
        strain += float(np.sum(wg * EI * np.asarray(static_curvature(xg, *params)) ** 2))
        kinetic += float(
            np.sum(wg * mass_per_length * np.asarray(static_deflection(xg, *params)) ** 2)
        )
    kinetic += point_mass * float(static_deflection(a, *params)) ** 2
    kinetic += rotary_inertia * float(static_slope(a, *params)) ** 2
    return float(np.sqrt(strain / kinetic) / (2.0 * np.pi))


def tip_mass_effective_mass_frequency_hz(
    length: ArrayLike, EI: ArrayLike, mass_per_length: ArrayLike, tip_mass: ArrayLike
) -> FloatOrArray:
    """``f = sqrt((3EI/L^3) / (m + (33/140) rho A L)) / (2 pi)``, tip mass m.

    Rayleigh's method with the static tip-load shape; 33/140 = 0.2357 is the classical
    effective beam-mass fraction (Rao, Rayleigh's method for a beam with an end mass;
    Blevins ch. 8 approximate formula for a cantilever with end mass).
    """
    length = np.asarray(length, dtype=float)
    k = 3.0 * np.asarray(EI, dtype=float) / length**3
    m = (
        np.asarray(tip_mass, dtype=float)
        + 33.0 / 140.0 * np.asarray(mass_per_length, dtype=float) * length
    )
    return _out(np.sqrt(k / m) / (2.0 * np.pi))


# --------------------------------------------------------------------------------------
# SDOF dynamics, paper Eqs. (15)-(23)
# --------------------------------------------------------------------------------------


def eq15_magnification(beta: ArrayLike, zeta: ArrayLike) -> FloatOrArray:
    """Paper Eq. (15)/(17): ``1 / sqrt((2 zeta beta)^2 + (1 - beta^2)^2)``, beta = w / wn.

    Source: Rao ch. 3 (magnification factor of a viscously damped SDOF system).
    """
    beta = np.asarray(beta, dtype=float)
    zeta = np.asarray(zeta, dtype=float)
    return _out(1.0 / np.sqrt((2.0 * zeta * beta) ** 2 + (1.0 - beta**2) ** 2))


def eq15_phase(beta: ArrayLike, zeta: ArrayLike) -> FloatOrArray:
    """Paper phase below Eq. (15): ``phi = atan(2 zeta beta / (1 - beta^2))`` in [0, pi].

    Evaluated with ``arctan2`` so the phase passes pi/2 at resonance (Rao ch. 3).
    """
    beta = np.asarray(beta, dtype=float)
    zeta = np.asarray(zeta, dtype=float)
    return _out(np.arctan2(2.0 * zeta * beta, 1.0 - beta**2))


def eq21_sa(
    frequency_hz: ArrayLike,
    natural_frequency_hz: float,
    zeta: float,
    static_rotation_per_accel: float,
) -> FloatOrArray:
    """Paper Eq. (21): acceleration sensitivity ``S_a = |theta_s| omega_i M(beta, zeta)``.

    ``static_rotation_per_accel`` is the static rotation per unit acceleration (rad per
    m/s^2; Eq. (9) gives ``L^2/EI (m1/2 + m2 L/6)``), M is :func:`eq15_magnification`.
    Returns (rad/s) per (m/s^2).
    """
    omega = 2.0 * np.pi * np.asarray(frequency_hz, dtype=float)
    beta = np.asarray(frequency_hz, dtype=float) / natural_frequency_hz
    return _out(abs(static_rotation_per_accel) * omega * eq15_magnification(beta, zeta))


def eq23_sj(
    frequency_hz: ArrayLike,
    natural_frequency_hz: float,
    zeta: float,
    static_rotation_per_accel: float,
) -> FloatOrArray:
    """Paper Eq. (23): jerk sensitivity ``S_j = |theta_s| M(beta, zeta)`` = S_a / omega_i.

    Returns (rad/s) per (m/s^3); at low frequency it tends to ``|theta_s|`` itself.
    Multiply by ``STANDARD_GRAVITY * 180 / pi`` for (deg/s)/(G/s).
    """
    beta = np.asarray(frequency_hz, dtype=float) / natural_frequency_hz
    return _out(abs(static_rotation_per_accel) * eq15_magnification(beta, zeta))


def sdof_base_excitation(
    freq_hz: ArrayLike,
    fn_hz: float,
    zeta: float | None = None,
    eta: float | None = None,
) -> complex | NDArray[np.complex128]:
    """Complex relative displacement per unit base acceleration of an SDOF oscillator.

    ``u'' + 2 zeta wn u' + wn^2 u = -a``  ->  ``H = -1 / (wn^2 - w^2 + 2i zeta wn w)``
    (viscous / modal ratio zeta), or with structural (hysteretic) damping eta
    ``H = -1 / (wn^2 (1 + i eta) - w^2)``.  Give at most one of zeta and eta (neither:
    undamped).  At resonance ``|H| = 1 / (2 zeta wn^2)`` resp. ``1 / (eta wn^2)``.
    Source: Rao ch. 3 (harmonic base excitation; hysteretic damping); DESIGN.md.
    """
    if zeta is not None and eta is not None:
        raise ValueError("Give either zeta (viscous) or eta (structural) damping, not both.")
    w = 2.0 * np.pi * np.asarray(freq_hz, dtype=float)
    wn = 2.0 * np.pi * fn_hz
    if eta is not None:
        h = -1.0 / (wn**2 * (1.0 + 1j * eta) - w**2)
    else:
        z = 0.0 if zeta is None else zeta
        h = -1.0 / (wn**2 - w**2 + 2j * z * wn * w)
    h = np.asarray(h, dtype=complex)
    return complex(h) if h.ndim == 0 else h


# --------------------------------------------------------------------------------------
# Timoshenko cantilever
# --------------------------------------------------------------------------------------


def _timoshenko_det(
    omega: float,
    length: float,
    E: float,
    G: float,
    area: float,
    inertia: float,
    density: float,
    kappa: float,
) -> float:
    """Clamped-free Timoshenko characteristic determinant (4 x 4) at angular frequency omega.

    Equations (Rao ch. 8, Timoshenko beam; Han, Benaroya & Wei 1999):
    ``kGA (w'' - psi') + rho A w^2 w = 0``, ``EI psi'' + kGA (w' - psi) + rho I w^2 psi = 0``.
    With ``w ~ e^{sx}``: ``kGA EI s^4 + w^2 (kGA rho I + rho A EI) s^2
    + rho A w^2 (rho I w^2 - kGA) = 0`` and ``psi = (s + c/s) w``, c = rho A w^2 / kGA.
    Each root s^2 = r gives (cosh, sinh) if r > 0 or (cos, sin) if r < 0, columns scaled
    by positive factors only.  BCs: w = psi = 0 at x = 0; EI psi' = 0 and
    kGA (w' - psi) = 0 at x = L.
    """
    kga = kappa * G * area
    ei = E * inertia
    c = density * area * omega**2 / kga
    qa = kga * ei
    qb = omega**2 * (kga * density * inertia + density * area * ei)
    qc = density * area * omega**2 * (density * inertia * omega**2 - kga)
    disc = np.sqrt(qb**2 - 4.0 * qa * qc)
    cols = []
    for r in ((-qb + disc) / (2.0 * qa), (-qb - disc) / (2.0 * qa)):
        if r > 0.0:
            p = np.sqrt(r)
            g = p + c / p
            # w = cosh px, psi = g sinh px ; w = sinh px, psi = g cosh px (scaled by e^-pL).
            sc = np.exp(-p * length)
            ch, sh = np.cosh(p * length) * sc, np.sinh(p * length) * sc
            cols.append([1.0 * sc, 0.0, g * p * ch, p * sh - g * sh])
            cols.append([0.0, g * sc, g * p * sh, p * ch - g * ch])
        else:
            k = np.sqrt(-r)
            g = (c - k**2) / k
            # w = cos kx, psi = g sin kx ; w = sin kx, psi = -g cos kx.
            co, si = np.cos(k * length), np.sin(k * length)
            cols.append([1.0, 0.0, g * k * co, -k * si - g * si])
            cols.append([0.0, -g, g * k * si, k * co + g * co])
    mat = np.array(cols).T
    mat /= np.max(np.abs(mat), axis=0)
    return float(np.linalg.det(mat))


def timoshenko_cantilever_frequency_hz(
    length: float,
    E: float,
    G: float,
    area: float,
    I: float,
    density: float,
    kappa: float,
    mode: int = 1,
) -> float:
    """Bending frequency (Hz) of mode ``mode`` of a uniform clamped-free Timoshenko beam.

    Shear deformation (kappa G A) and rotary inertia (rho I) included; the frequency
    equation is solved numerically (no approximate formula): the 4 x 4 determinant of
    :func:`_timoshenko_det` is scanned in frequency starting below the Euler-Bernoulli
    value of mode 1 (Timoshenko is always lower), splitting the scan at the cut-off
    ``omega_c = sqrt(kGA / (rho I))`` where the basis changes, and refined by brentq.
    Source: Rao ch. 8; Han, Benaroya & Wei (1999); Huang (1961), J. Appl. Mech. 28,
    579-584.
    For kappa -> infinity and I/(A L^2) -> 0 it tends to :func:`cantilever_frequencies_hz`.
    """
    if mode < 1:
        raise ValueError(f"mode must be at least 1, got {mode}.")
    scale = np.sqrt(E * I / (density * area)) / length**2  # omega = lam^2 * scale
    omega_c = np.sqrt(kappa * G * area / (density * I))

    def det(omegas: NDArray[np.float64]) -> NDArray[np.float64]:
        return np.array(
            [_timoshenko_det(float(w), length, E, G, area, I, density, kappa) for w in omegas]
        )

    lam_max = (mode + 1) * np.pi + 1.0
    while True:
        lams = np.arange(0.5, lam_max, 0.01)
        omegas = lams**2 * scale
        roots: list[float] = []
        for part in (omegas[omegas < omega_c * (1 - 1e-9)], omegas[omegas > omega_c * (1 + 1e-9)]):
            if part.size >= 2:
                roots.extend(_bracket_roots(det, part, mode))
        roots.sort()
        if len(roots) >= mode:
            return float(roots[mode - 1] / (2.0 * np.pi))
        lam_max *= 1.5  # pragma: no cover
