"""Shared fixtures: small meshes and materials used across the verification tests."""

from __future__ import annotations

import numpy as np
import pytest

from fem.material import IsotropicMaterial

STEEL = IsotropicMaterial(200e9, 0.3, 7800.0)
STEEL_NU0 = IsotropicMaterial(200e9, 0.0, 7800.0)


def fixed_dofs(nodes: np.ndarray) -> np.ndarray:
    return (3 * np.asarray(nodes)[:, None] + np.arange(3)).ravel()


def rigid_translation(n_dofs: int, direction: int) -> np.ndarray:
    r = np.zeros(n_dofs)
    r[direction::3] = 1.0
    return r


@pytest.fixture
def steel() -> IsotropicMaterial:
    return STEEL
