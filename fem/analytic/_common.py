"""Shared helpers of the closed forms: scalar-or-array results and root bracketing."""

from __future__ import annotations

from collections.abc import Callable

import numpy as np
from numpy.typing import NDArray
from scipy.optimize import brentq

FloatOrArray = float | NDArray[np.float64]


def as_result(value: NDArray[np.float64]) -> FloatOrArray:
    """Return a 0-d result as a Python float, anything else unchanged."""
    value = np.asarray(value, dtype=float)
    return float(value) if value.ndim == 0 else value


def bracket_roots(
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
