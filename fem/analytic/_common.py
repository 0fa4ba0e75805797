"""Shared helpers of the closed forms: scalar-or-array results, root bracketing and the
roots' refinement by bisection (numpy only: ``scipy.optimize``, whose import alone is
0.15-0.25 s of every run's closed forms, is not needed for a root in a known bracket)."""

from __future__ import annotations

from collections.abc import Callable

import numpy as np
from numpy.typing import NDArray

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
    """The first ``n_roots`` roots of ``func`` (vectorised) at its sign changes on
    ``grid`` (ascending), each refined by :func:`bisect_roots`."""
    vals = func(grid)
    change = np.flatnonzero(np.sign(vals[:-1]) * np.sign(vals[1:]) <= 0)
    # a sign change ending on an exact zero is the same root as the next one's start
    change = change[(vals[change + 1] != 0.0) | (vals[change] == 0.0)][:n_roots]
    exact = vals[change] == 0.0
    roots = grid[change].astype(float)
    inner = change[~exact]
    roots[~exact] = bisect_roots(func, grid[inner], grid[inner + 1], vals[inner])
    return [float(r) for r in roots]


def bisect_roots(
    func: Callable[[NDArray[np.float64]], NDArray[np.float64]],
    lo: NDArray[np.float64],
    hi: NDArray[np.float64],
    f_lo: NDArray[np.float64] | None = None,
) -> NDArray[np.float64]:
    """Roots of ``func`` (vectorised) in the brackets [lo, hi] (a sign change in each),
    all at once by bisection until the bracket is two adjacent floats (at most ~60
    halvings from a bracket of a few units: one call of ``func`` per halving). The
    result is the bracket's end nearer to zero, as accurate as ``func`` can tell."""
    lo = np.array(lo, dtype=float, ndmin=1)
    hi = np.array(hi, dtype=float, ndmin=1)
    f_lo = func(lo) if f_lo is None else np.array(f_lo, dtype=float, ndmin=1)
    f_hi = func(hi)
    for _ in range(1100):  # bounded: the float grid between any two doubles is finite
        mid = 0.5 * (lo + hi)
        open_ = (mid > lo) & (mid < hi)
        if not open_.any():
            break
        f_mid = func(mid)
        same = np.sign(f_mid) == np.sign(f_lo)
        move_lo = open_ & same
        move_hi = open_ & ~same
        lo, f_lo = np.where(move_lo, mid, lo), np.where(move_lo, f_mid, f_lo)
        hi, f_hi = np.where(move_hi, mid, hi), np.where(move_hi, f_mid, f_hi)
    return np.where(np.abs(f_lo) <= np.abs(f_hi), lo, hi)
