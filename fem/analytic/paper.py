"""The paper's own formulas, numbered as it prints them (all SI).

The paper: "A Developed Jerk Sensor for Seismic Vibration Measurements: Modeling,
Simulation and Experimental Verification" (MDPI, 2023; CC BY 4.0), cited as
``paper Eq. (n)``. Eqs. (7)-(12): static response with the mass at the tip; Eqs. (15)-(23):
the SDOF reading of the sensor; Eq. (26): the first-frequency estimate of its Table 1.
Notation: in Eqs. (5)-(12) and (20)-(23) ``m_2`` is the strip's *mass per unit length*
(Eq. 6 only integrates to Eq. 9 if it is), so ``m_2 L`` and ``m-bar_2 L`` both denote
the strip's total mass (``beam_mass`` here).
"""

from __future__ import annotations

import numpy as np
from numpy.typing import ArrayLike

from fem.analytic._common import FloatOrArray, as_result
from fem.analytic.beam import rectangle_second_moment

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
    mass_offset_from_tip: ArrayLike = 0.0,
) -> FloatOrArray:
    """First natural frequency by paper Eq. (26); with the default offset, exactly as printed.

    ``2 pi f = sqrt(((k1 + k2) / 2) / (m1 + m-bar_2 L))`` with ``k1 = 3 EI / a^3``,
    ``k2 = 8 EI / L^3``, ``I = W t^3 / 12`` and ``m-bar_2 = rho W t`` (mass per length),
    so the denominator is the gyroscope mass plus the *whole* strip mass. The paper
    prints ``a = L``; ``mass_offset_from_tip`` puts the point-mass stiffness k1 at the
    gyroscope, ``a = L - mass_offset_from_tip`` (see :func:`eq26_as_tabulated_hz`).

    As printed it does **not** reproduce the paper's own Table 1 "Equation (26)" column
    (it is 7 % low on average, 8.7 % at worst; 130.18 Hz instead of 140.23 Hz for the
    L-35). As a physical estimate it is crude: the average of two stiffnesses over the
    full mass has no derivation behind it.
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
    return as_result(np.sqrt(0.5 * (k1 + k2) / mass) / (2.0 * np.pi))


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

    :func:`eq26_frequency_hz` with the point-mass stiffness k1 taken at the gyroscope,
    5 mm from the tip by default (where the paper's FE model puts the 5 g mass, its
    Sec. 2.4.3)::

        k1 = 3 EI / a^3,   k2 = 8 EI / L^3,   2 pi f = sqrt(((k1 + k2)/2) / (m1 + rho W t L))

    With E = 195 GPa, rho = 7969 kg/m^3 and m1 = 5 g this reproduces all 18 tabulated
    values to within 0.004 % (i.e. to the printed rounding); a 4 or 6 mm offset already
    misses by 1.5-2.5 %.  None of the other variants tried (effective masses m1 + 0.25 or
    33/140 of the strip, or m1 alone; plate modulus E/(1 - nu^2); k1, k2, (k1+k2)/2 or
    k1 + k2 at L; the Eq. (12) flexibility) gets closer than 5.1 % in its worst row
    (tests/test_analytic.py).
    """
    return eq26_frequency_hz(
        length, width, thickness, youngs_modulus, density, tip_mass, mass_offset_from_tip
    )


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
    return as_result(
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
    return as_result(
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
    return as_result(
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
    return as_result(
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
    return as_result(
        np.asarray(tip_mass, dtype=float) / (3 * ei / length**3)
        + np.asarray(beam_mass, dtype=float) / (8 * ei / length**3)
    )


# --------------------------------------------------------------------------------------
# SDOF dynamics, paper Eqs. (15)-(23)
# --------------------------------------------------------------------------------------


def eq15_magnification(beta: ArrayLike, zeta: ArrayLike) -> FloatOrArray:
    """Paper Eq. (15)/(17): ``1 / sqrt((2 zeta beta)^2 + (1 - beta^2)^2)``, beta = w / wn.

    Source: Rao ch. 3 (magnification factor of a viscously damped SDOF system).
    """
    beta = np.asarray(beta, dtype=float)
    zeta = np.asarray(zeta, dtype=float)
    return as_result(1.0 / np.sqrt((2.0 * zeta * beta) ** 2 + (1.0 - beta**2) ** 2))


def eq15_phase(beta: ArrayLike, zeta: ArrayLike) -> FloatOrArray:
    """Paper phase below Eq. (15): ``phi = atan(2 zeta beta / (1 - beta^2))`` in [0, pi].

    Evaluated with ``arctan2`` so the phase passes pi/2 at resonance (Rao ch. 3).
    """
    beta = np.asarray(beta, dtype=float)
    zeta = np.asarray(zeta, dtype=float)
    return as_result(np.arctan2(2.0 * zeta * beta, 1.0 - beta**2))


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
    return as_result(abs(static_rotation_per_accel) * omega * eq15_magnification(beta, zeta))


def eq23_sj(
    frequency_hz: ArrayLike,
    natural_frequency_hz: float,
    zeta: float,
    static_rotation_per_accel: float,
) -> FloatOrArray:
    """Paper Eq. (23): jerk sensitivity ``S_j = |theta_s| M(beta, zeta)`` = S_a / omega_i.

    Returns (rad/s) per (m/s^3); at low frequency it tends to ``|theta_s|`` itself.
    Multiply by ``STANDARD_GRAVITY * RAD_TO_DEG`` (:mod:`fem.constants`) for (deg/s)/(G/s).
    """
    beta = np.asarray(frequency_hz, dtype=float) / natural_frequency_hz
    return as_result(abs(static_rotation_per_accel) * eq15_magnification(beta, zeta))
