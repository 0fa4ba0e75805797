"""The one evaluator of the closed forms for a case: every formula of :mod:`fem.analytic`
that jerkfem compares the finite-element results with, for the case's own strip,
material and point mass.

``jerkfem run`` (through :func:`fem.pipeline.analyse`), ``jerkfem convergence`` and the
design study's ``formulas`` method all read :func:`evaluate`; ``summary.json`` holds
:meth:`ClosedForms.as_summary` under ``references``. The generic beam solutions (exact
Euler-Bernoulli with the mass where the case puts it, Rayleigh) apply to any design; the
paper's formulas (Eq. 9, 10, 23, 26, the mass at the tip) are evaluated for the same
strip, and the reports show them only when the case asks for the paper
(:mod:`fem.references`).
"""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass
from typing import TYPE_CHECKING

import numpy as np

from fem.constants import RAD_TO_DEG, STANDARD_GRAVITY

if TYPE_CHECKING:
    from fem.case import Case


@dataclass(frozen=True)
class ClosedForms:
    """Closed-form values for a case (units in the names; "per_G" is per 1 G of base
    acceleration). Field order is the order of ``references`` in summary.json."""

    EI_N_m2: float
    """Bending stiffness E I of the strip."""
    strip_mass_kg: float
    """Mass of the free strip, rho W t L."""
    mass_position_mm: float
    """Distance of the point mass from the clamp (L without a point mass)."""
    f1_hz_eq26_as_printed: float
    """Paper Eq. (26) as printed (k1 at the tip)."""
    f1_hz_eq26_as_tabulated: float | None
    """Paper Eq. (26) with k1 at the mass, as its Table 1 was evaluated (None with the
    mass at the tip or no mass, where it equals the printed one)."""
    f1_hz_euler_bernoulli: float
    """Exact Euler-Bernoulli first frequency, mass where the case puts it."""
    f1_hz_euler_bernoulli_mass_at_tip: float
    """The same with the mass moved to the tip (the paper's assumption)."""
    f1_hz_euler_bernoulli_plate_modulus: float
    """Exact Euler-Bernoulli with the plate modulus E / (1 - nu^2)."""
    f1_hz_rayleigh: float
    """Rayleigh's estimate with the static deflection shape (an upper bound)."""
    eq9_tip_rotation_deg_per_G: float
    """Paper Eq. (9): static tip rotation, mass at the tip."""
    eq10_tip_deflection_mm_per_G: float
    """Paper Eq. (10): static tip deflection, mass at the tip."""
    beam_tip_deflection_mm_per_G: float
    """Beam theory: static tip deflection, mass where the case puts it."""
    beam_rotation_at_mass_deg_per_G: float
    """Beam theory: static rotation at the mass (what the gyroscope reads)."""

    @property
    def eq23_S_j_deg_s_per_G_s_mass_at_tip(self) -> float:
        """Paper Eq. (23) at low frequency, mass at the tip: the Eq. (9) rotation per G
        is the sensitivity in (deg/s)/(G/s)."""
        return self.eq9_tip_rotation_deg_per_G

    @property
    def eq23_S_j_deg_s_per_G_s_mass_at_position(self) -> float:
        """Eq. (23) at low frequency with the beam rotation at the mass's position."""
        return self.beam_rotation_at_mass_deg_per_G

    @property
    def rotation_at_mass_rad_per_accel(self) -> float:
        """Static rotation at the mass per unit base acceleration (rad per m/s^2)."""
        return self.beam_rotation_at_mass_deg_per_G / (RAD_TO_DEG * STANDARD_GRAVITY)

    def as_summary(self) -> dict[str, float]:
        """The ``references`` mapping of summary.json (its keys are a contract)."""
        out = {k: v for k, v in dataclasses.asdict(self).items() if v is not None}
        out["eq23_S_j_deg_s_per_G_s_mass_at_tip"] = self.eq23_S_j_deg_s_per_G_s_mass_at_tip
        out["eq23_S_j_deg_s_per_G_s_mass_at_position"] = (
            self.eq23_S_j_deg_s_per_G_s_mass_at_position
        )
        return out


def evaluate(case: Case) -> ClosedForms:
    """The closed forms for the case's strip (``geometry.cantilever``), material and
    point mass (its x position, clipped to the strip)."""
    from fem import analytic  # scipy.optimize: 0.15 s to import, needed only here

    strip, mat, point_mass = case.geometry.cantilever, case.material, case.point_mass
    length = strip.length
    EI = mat.youngs_modulus * analytic.rectangle_second_moment(strip.width, strip.thickness)
    mass_per_length = mat.density * strip.width * strip.thickness
    mass = point_mass.mass if point_mass else 0.0
    position = (
        float(np.clip(point_mass.position[0], 1e-9 * length, length)) if point_mass else length
    )
    strip_mass = mass_per_length * length
    g = STANDARD_GRAVITY
    tabulated = None
    if point_mass and position < length:
        tabulated = analytic.eq26_as_tabulated_hz(
            length, strip.width, strip.thickness, mat.youngs_modulus, mat.density, mass,
            mass_offset_from_tip=length - position,
        )  # fmt: skip
    return ClosedForms(
        EI_N_m2=EI,
        strip_mass_kg=strip_mass,
        mass_position_mm=position * 1e3,
        f1_hz_eq26_as_printed=analytic.eq26_frequency_hz(
            length, strip.width, strip.thickness, mat.youngs_modulus, mat.density, mass
        ),
        f1_hz_eq26_as_tabulated=tabulated,
        f1_hz_euler_bernoulli=analytic.cantilever_point_mass_frequency_hz(
            length, EI, mass_per_length, mass, position
        ),
        f1_hz_euler_bernoulli_mass_at_tip=analytic.cantilever_point_mass_frequency_hz(
            length, EI, mass_per_length, mass, length
        ),
        f1_hz_euler_bernoulli_plate_modulus=analytic.cantilever_point_mass_frequency_hz(
            length, EI / (1 - mat.poisson_ratio**2), mass_per_length, mass, position
        ),
        f1_hz_rayleigh=analytic.rayleigh_point_mass_frequency_hz(
            length, EI, mass_per_length, mass, position
        ),
        eq9_tip_rotation_deg_per_G=abs(analytic.eq9_tip_rotation(length, EI, mass, strip_mass, g))
        * RAD_TO_DEG,
        eq10_tip_deflection_mm_per_G=abs(
            analytic.eq10_tip_deflection(length, EI, mass, strip_mass, g)
        )
        * 1e3,
        beam_tip_deflection_mm_per_G=abs(
            analytic.static_deflection(length, length, EI, mass_per_length, mass, position, g)
        )
        * 1e3,
        beam_rotation_at_mass_deg_per_G=abs(
            analytic.static_slope(position, length, EI, mass_per_length, mass, position, g)
        )
        * RAD_TO_DEG,
    )
