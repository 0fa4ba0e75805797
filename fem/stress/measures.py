"""Von Mises stress of real and of harmonic (complex) stress tensors, in Voigt order
(xx, yy, zz, yz, xz, xy)."""

from __future__ import annotations

import numpy as np


def von_mises_form(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """The symmetric bilinear form q with q(s, s) = sigma_vm(s)^2, over axis -2 of
    Voigt arrays ``a`` and ``b`` (..., 6, m):

    q(a, b) = [(a0 - a1)(b0 - b1) + (a1 - a2)(b1 - b2) + (a2 - a0)(b2 - b0)] / 2
              + 3 (a3 b3 + a4 b4 + a5 b5).
    """
    form = 3.0 * (a[..., 3, :] * b[..., 3, :] + a[..., 4, :] * b[..., 4, :])
    form += 3.0 * a[..., 5, :] * b[..., 5, :]
    for i, j in ((0, 1), (1, 2), (2, 0)):
        form += 0.5 * (a[..., i, :] - a[..., j, :]) * (b[..., i, :] - b[..., j, :])
    return form


def von_mises(s: np.ndarray) -> np.ndarray:
    """Von Mises stress of real Voigt tensors ``s`` (..., 6, m) -> (..., m)."""
    return np.sqrt(np.maximum(von_mises_form(s, s), 0.0))


def von_mises_phase_max(re: np.ndarray, im: np.ndarray) -> np.ndarray:
    """The largest von Mises stress over the phase cycle of a harmonic stress
    sigma(t) = Re[(re + i im) e^{i phi}], phi = omega t (ANSYS's "SEQV" maximum over a
    phase sweep, in closed form instead of sampled).

    sigma(phi) = re cos(phi) - im sin(phi), so q(phi) = A cos^2 + B sin^2 - 2 C sin cos
    with A = q(re, re), B = q(im, im), C = q(re, im), whose maximum over phi is
    (A + B) / 2 + sqrt(((A - B) / 2)^2 + C^2).
    """
    a, b, c = von_mises_form(re, re), von_mises_form(im, im), von_mises_form(re, im)
    return np.sqrt(np.maximum(0.5 * (a + b) + np.hypot(0.5 * (a - b), c), 0.0))
