"""Tensor-product Gauss–Legendre rules on the reference cube [-1, 1]^3."""

from __future__ import annotations

import numpy as np


def gauss_legendre_hex(order: int) -> tuple[np.ndarray, np.ndarray]:
    """Return ``(points (order**3, 3), weights (order**3,))`` of the order-n product rule.

    The n-point rule integrates polynomials up to degree 2n - 1 exactly in each direction.
    Points are ordered with xi varying fastest.
    """
    if order < 1:
        raise ValueError("quadrature order must be >= 1")
    g, w = np.polynomial.legendre.leggauss(order)
    zeta, eta, xi = np.meshgrid(g, g, g, indexing="ij")
    wz, wy, wx = np.meshgrid(w, w, w, indexing="ij")
    points = np.column_stack([xi.ravel(), eta.ravel(), zeta.ravel()])
    weights = (wx * wy * wz).ravel()
    return points, weights
