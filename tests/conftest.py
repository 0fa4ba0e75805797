"""Shared fixtures: small meshes and materials used across the verification tests."""

from __future__ import annotations

import numpy as np
import pytest

from fem.material import IsotropicMaterial

STEEL = IsotropicMaterial(200e9, 0.3, 7800.0)
STEEL_NU0 = IsotropicMaterial(200e9, 0.0, 7800.0)


#: a small but complete sensor case (hex8i, ~1000 DOFs, a run takes a few seconds)
SMALL_CASE = """\
name: small
geometry:
  cantilever: {length: 20 mm, width: 6 mm, thickness: 0.5 mm}
  base: {length: 2 mm, width: 6 mm, height: 2 mm}
material: {youngs_modulus: 195 GPa, poisson_ratio: 0.27, density: 7969 kg/m^3}
point_mass: {mass: 1 g, position: [17 mm, 0 mm, 0.25 mm], pinball_radius: 2 mm}
mesh: {element: hex8i, size: 1 mm, thickness_layers: 1}
modal: {modes: 4}
harmonic:
  range: [0 Hz, 600 Hz]
  points: 61
  damping: {ratio: 0.02}
  probes: [1 Hz, 40 Hz, mode_1]
calibration: {frequencies: [10 Hz, 40 Hz], accelerations: [0.5 G, 1 G]}
output: {plots: true}
"""


def fixed_dofs(nodes: np.ndarray) -> np.ndarray:
    return (3 * np.asarray(nodes)[:, None] + np.arange(3)).ravel()


def rigid_translation(n_dofs: int, direction: int) -> np.ndarray:
    r = np.zeros(n_dofs)
    r[direction::3] = 1.0
    return r


@pytest.fixture
def steel() -> IsotropicMaterial:
    return STEEL
