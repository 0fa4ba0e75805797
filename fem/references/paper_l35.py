"""Every number of the paper that jerkfem compares with, stated once.

The paper: "A Developed Jerk Sensor for Seismic Vibration Measurements: Modeling,
Simulation and Experimental Verification" (MDPI, 2023; open access under CC BY 4.0).
Its L-35 sensor is a 35 x 20 x 0.5 mm stainless steel 304 strip (E = 195 GPa,
rho = 7969 kg/m^3) carrying a 5 g gyroscope 5 mm from the tip (``cases/l35.yaml``).

These numbers are a *reference*, not a default: the reports and ``summary.json`` show
them only for a case that asks for them with ``reference: paper-l35`` (the L-35 cases).
"""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass
from typing import TYPE_CHECKING

if TYPE_CHECKING:
    from fem.case import Case

NAME = "paper-l35"
"""The value of a case's ``reference:`` key that selects this comparison."""

CITATION = (
    '"A Developed Jerk Sensor for Seismic Vibration Measurements: Modeling, Simulation '
    'and Experimental Verification" (MDPI, 2023; CC BY 4.0)'
)
"""How reports cite the paper: by its title."""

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

TABLE1_MASS_KG = 5e-3
"""The gyroscope mass of every Table 1 model (kg)."""

TABLE1_MASS_OFFSET_FROM_TIP_M = 5e-3
"""Where every Table 1 model carries its mass: this far from the tip (m)."""

L35_MODEL = 10
"""The L-35 is Table 1 model 10 (35 x 20 x 0.5 mm)."""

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

_AT_1G = TABLE3_LEVELS_G.index(1.0)


@dataclass(frozen=True)
class PaperValues:
    """The paper's headline results for the L-35 (the ``paper`` key of summary.json)."""

    f1_hz_fea: float
    """First frequency by the paper's FEA (ANSYS), Table 1 model 10."""
    f1_hz_eq26: float
    """First frequency by Eq. (26) as Table 1 prints it, model 10."""
    f1_hz_experiment: float
    """First frequency measured on the fabricated sensor (Sec. 3)."""
    S_j_deg_s_per_G_s: float
    """Jerk sensitivity in the 0.1-40 Hz band (Sec. 3)."""
    S_j_mV_per_G_s: float
    """The same through the gyroscope's 5 mV/(deg/s)."""
    max_jerk_G_s: float
    """Largest measurable jerk: the gyroscope's range over S_j."""
    tip_deflection_mm_1g_1hz: float
    """Table 3: tip deflection at 1 G, 1 Hz."""
    angular_velocity_deg_s_1g_1hz: float
    """Table 3: tip angular velocity at 1 G, 1 Hz."""
    angular_velocity_deg_s_1g_40hz: float
    """Table 3: tip angular velocity at 1 G, 40 Hz."""
    angular_velocity_deg_s_1g_139hz: float
    """Table 3: tip angular velocity at 1 G, 139 Hz (resonance)."""
    calibration_r_squared: float
    """R^2 of the theoretical calibration line."""

    def as_dict(self) -> dict[str, float]:
        """The values under their summary.json names."""
        return dataclasses.asdict(self)


VALUES = PaperValues(
    f1_hz_fea=TABLE1_FEA_HZ[L35_MODEL - 1],
    f1_hz_eq26=TABLE1_EQ26_HZ[L35_MODEL - 1],
    f1_hz_experiment=111.0,
    S_j_deg_s_per_G_s=0.0516,
    S_j_mV_per_G_s=0.258,
    max_jerk_G_s=4844.0,
    tip_deflection_mm_1g_1hz=TABLE3_U_TIP_MM[1.0][_AT_1G],
    angular_velocity_deg_s_1g_1hz=TABLE3_OMEGA_DEG_S[1.0][_AT_1G],
    angular_velocity_deg_s_1g_40hz=TABLE3_OMEGA_DEG_S[40.0][_AT_1G],
    angular_velocity_deg_s_1g_139hz=TABLE3_OMEGA_DEG_S[139.0][_AT_1G],
    calibration_r_squared=0.99,
)
"""The L-35 results the paper reports."""

S_J_VARIATION_CLAIM = "±2"
"""The paper's claimed S_j variation over 0.1-40 Hz (%), as it states it."""

LINEARITY_CLAIM = "±1"
"""The paper's calibration linearity (% of full scale), as it states it."""


# (dotted case key, the paper's value in SI, unit shown, factor SI -> shown unit)
_DESIGN: tuple[tuple[str, float, str, float], ...] = (
    ("geometry.cantilever.length", 35e-3, "mm", 1e3),
    ("geometry.cantilever.width", 20e-3, "mm", 1e3),
    ("geometry.cantilever.thickness", 0.5e-3, "mm", 1e3),
    ("material.youngs_modulus", 195e9, "GPa", 1e-9),
    ("material.density", 7969.0, "kg/m^3", 1.0),
    ("point_mass.mass", TABLE1_MASS_KG, "g", 1e3),
    ("point_mass.position[0]", 35e-3 - TABLE1_MASS_OFFSET_FROM_TIP_M, "mm", 1e3),
)
"""The L-35 design the paper's numbers belong to (its Sec. 2.4)."""


def _case_value(case: Case, key: str) -> float | None:
    strip = case.geometry.cantilever
    point_mass = case.point_mass
    values = {
        "geometry.cantilever.length": strip.length,
        "geometry.cantilever.width": strip.width,
        "geometry.cantilever.thickness": strip.thickness,
        "material.youngs_modulus": case.material.youngs_modulus,
        "material.density": case.material.density,
        "point_mass.mass": None if point_mass is None else point_mass.mass,
        "point_mass.position[0]": None if point_mass is None else point_mass.position[0],
    }
    return values[key]


def design_differences(case: Case) -> list[str]:
    """Where the case's design differs from the paper's L-35 (empty: it is the L-35),
    as "key value (the paper: value)" phrases."""
    out = []
    for key, paper_value, unit, factor in _DESIGN:
        value = _case_value(case, key)
        if value is None:
            out.append(f"{key} absent (the paper: {paper_value * factor:g} {unit})")
        elif abs(value - paper_value) > 1e-6 * abs(paper_value):
            out.append(
                f"{key} {value * factor:g} {unit} (the paper: {paper_value * factor:g} {unit})"
            )
    return out
