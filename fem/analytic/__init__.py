"""Closed-form and semi-analytic references for cantilever jerk sensors (all SI).

Everything here is independent of the finite-element pipeline: the FE tests and the
report compare against these functions. One module per concern:

* :mod:`fem.analytic.paper`: the paper's own formulas ("A Developed Jerk Sensor for
  Seismic Vibration Measurements: Modeling, Simulation and Experimental Verification",
  MDPI, 2023), cited as ``paper Eq. (n)``; its tables are in
  :mod:`fem.references.paper_l35`;
* :mod:`fem.analytic.beam`: textbook Euler-Bernoulli cantilever theory (Blevins,
  *Formulas for Natural Frequency and Mode Shape* (1979) ch. 8; Timoshenko & Gere,
  *Mechanics of Materials*; Timoshenko, Young & Weaver, *Vibration Problems in
  Engineering*; Rao, *Mechanical Vibrations* (6th ed.) ch. 8): bare and point-mass
  frequencies, statics, Rayleigh;
* :mod:`fem.analytic.timoshenko`: the Timoshenko beam (Han, Benaroya & Wei 1999);
* :mod:`fem.analytic.sdof`: the SDOF oscillator under base excitation (Rao ch. 3).

Textbook citations name the chapter/method, not equation numbers, which differ between
editions. Every name is importable from ``fem.analytic`` itself.

Conventions
-----------
* x runs from the clamp (x = 0) to the free end (x = L); w(x) is the transverse
  displacement along +z.
* ``accel`` is the base acceleration along +z.  In the base frame the strip carries
  the inertial load ``-m * accel``, so a positive ``accel`` gives a *negative*
  deflection and slope, exactly as the paper's Eqs. (9)-(10) print them
  (``y_tip = -delta_tip * a``) and as ``K u = -M r a`` gives at omega = 0.
* "mass_per_length" is the strip's mass per unit length (rho * W * t), the paper's
  ``m-bar_2``; "beam_mass" is the whole strip's mass ``m-bar_2 * L``.
* Frequencies in and out are in Hz (cyclic); angular frequencies are named omega.
"""

from __future__ import annotations

from fem.analytic.beam import (
    cantilever_beta_l,
    cantilever_frequencies_hz,
    cantilever_point_mass_beta_l,
    cantilever_point_mass_frequencies_hz,
    cantilever_point_mass_frequency_hz,
    cantilever_uniform_load_tip_deflection,
    rayleigh_point_mass_frequency_hz,
    rectangle_second_moment,
    static_curvature,
    static_deflection,
    static_slope,
    tip_mass_effective_mass_frequency_hz,
    tip_mass_frequency_equation,
)
from fem.analytic.paper import (
    eq7_slope,
    eq8_deflection,
    eq9_tip_rotation,
    eq10_tip_deflection,
    eq12_tip_flexibility,
    eq15_magnification,
    eq15_phase,
    eq21_sa,
    eq23_sj,
    eq26_as_tabulated_hz,
    eq26_frequency_hz,
)
from fem.analytic.sdof import sdof_base_excitation
from fem.analytic.timoshenko import timoshenko_cantilever_frequency_hz

__all__ = [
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
