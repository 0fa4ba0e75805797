"""Isotropic linear elastic material."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np


@dataclass(frozen=True)
class IsotropicMaterial:
    """Young's modulus (Pa), Poisson's ratio (-), density (kg/m^3)."""

    youngs_modulus: float
    poisson_ratio: float
    density: float

    @property
    def lame(self) -> tuple[float, float]:
        """Lamé parameters ``(lambda, mu)`` in Pa."""
        e, nu = self.youngs_modulus, self.poisson_ratio
        lam = e * nu / ((1.0 + nu) * (1.0 - 2.0 * nu))
        mu = e / (2.0 * (1.0 + nu))
        return lam, mu

    @property
    def shear_modulus(self) -> float:
        return self.lame[1]

    def elasticity_matrix(self) -> np.ndarray:
        """6x6 Voigt matrix for strains ordered (xx, yy, zz, yz, xz, xy), engineering shear."""
        lam, mu = self.lame
        d = np.zeros((6, 6))
        d[:3, :3] = lam
        d[np.arange(3), np.arange(3)] += 2.0 * mu
        d[np.arange(3, 6), np.arange(3, 6)] = mu
        return d
