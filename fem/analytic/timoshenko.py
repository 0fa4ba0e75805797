"""Clamped-free Timoshenko beam (shear deformation and rotary inertia), all SI.

Sources: Rao, *Mechanical Vibrations* ch. 8 (the Timoshenko beam); Han, Benaroya & Wei
(1999), "Dynamics of transversely vibrating beams using four engineering theories",
J. Sound Vib. 225(5), 935-988; Huang (1961), J. Appl. Mech. 28, 579-584.
"""

from __future__ import annotations

import numpy as np
from numpy.typing import NDArray

from fem.analytic._common import bracket_roots

# --------------------------------------------------------------------------------------
# Timoshenko cantilever
# --------------------------------------------------------------------------------------


def _timoshenko_det(
    omega: float,
    length: float,
    E: float,
    G: float,
    area: float,
    inertia: float,
    density: float,
    kappa: float,
) -> float:
    """Clamped-free Timoshenko characteristic determinant (4 x 4) at angular frequency omega.

    Equations (Rao ch. 8, Timoshenko beam; Han, Benaroya & Wei 1999):
    ``kGA (w'' - psi') + rho A w^2 w = 0``, ``EI psi'' + kGA (w' - psi) + rho I w^2 psi = 0``.
    With ``w ~ e^{sx}``: ``kGA EI s^4 + w^2 (kGA rho I + rho A EI) s^2
    + rho A w^2 (rho I w^2 - kGA) = 0`` and ``psi = (s + c/s) w``, c = rho A w^2 / kGA.
    Each root s^2 = r gives (cosh, sinh) if r > 0 or (cos, sin) if r < 0, columns scaled
    by positive factors only.  BCs: w = psi = 0 at x = 0; EI psi' = 0 and
    kGA (w' - psi) = 0 at x = L.
    """
    kga = kappa * G * area
    ei = E * inertia
    c = density * area * omega**2 / kga
    qa = kga * ei
    qb = omega**2 * (kga * density * inertia + density * area * ei)
    qc = density * area * omega**2 * (density * inertia * omega**2 - kga)
    disc = np.sqrt(qb**2 - 4.0 * qa * qc)
    cols = []
    for r in ((-qb + disc) / (2.0 * qa), (-qb - disc) / (2.0 * qa)):
        if r > 0.0:
            p = np.sqrt(r)
            g = p + c / p
            # w = cosh px, psi = g sinh px ; w = sinh px, psi = g cosh px (scaled by e^-pL).
            sc = np.exp(-p * length)
            ch, sh = np.cosh(p * length) * sc, np.sinh(p * length) * sc
            cols.append([1.0 * sc, 0.0, g * p * ch, p * sh - g * sh])
            cols.append([0.0, g * sc, g * p * sh, p * ch - g * ch])
        else:
            k = np.sqrt(-r)
            g = (c - k**2) / k
            # w = cos kx, psi = g sin kx ; w = sin kx, psi = -g cos kx.
            co, si = np.cos(k * length), np.sin(k * length)
            cols.append([1.0, 0.0, g * k * co, -k * si - g * si])
            cols.append([0.0, -g, g * k * si, k * co + g * co])
    mat = np.array(cols).T
    mat /= np.max(np.abs(mat), axis=0)
    return float(np.linalg.det(mat))


def timoshenko_cantilever_frequency_hz(
    length: float,
    E: float,
    G: float,
    area: float,
    I: float,
    density: float,
    kappa: float,
    mode: int = 1,
) -> float:
    """Bending frequency (Hz) of mode ``mode`` of a uniform clamped-free Timoshenko beam.

    Shear deformation (kappa G A) and rotary inertia (rho I) included; the frequency
    equation is solved numerically (no approximate formula): the 4 x 4 determinant of
    :func:`_timoshenko_det` is scanned in frequency starting below the Euler-Bernoulli
    value of mode 1 (Timoshenko is always lower), splitting the scan at the cut-off
    ``omega_c = sqrt(kGA / (rho I))`` where the basis changes, and refined by bisection.
    Source: Rao ch. 8; Han, Benaroya & Wei (1999); Huang (1961), J. Appl. Mech. 28,
    579-584.
    For kappa -> infinity and I/(A L^2) -> 0 it tends to :func:`cantilever_frequencies_hz`.
    """
    if mode < 1:
        raise ValueError(f"mode must be at least 1, got {mode}.")
    scale = np.sqrt(E * I / (density * area)) / length**2  # omega = lam^2 * scale
    omega_c = np.sqrt(kappa * G * area / (density * I))

    def det(omegas: NDArray[np.float64]) -> NDArray[np.float64]:
        return np.array(
            [_timoshenko_det(float(w), length, E, G, area, I, density, kappa) for w in omegas]
        )

    lam_max = (mode + 1) * np.pi + 1.0
    while True:
        lams = np.arange(0.5, lam_max, 0.01)
        omegas = lams**2 * scale
        roots: list[float] = []
        for part in (omegas[omegas < omega_c * (1 - 1e-9)], omegas[omegas > omega_c * (1 + 1e-9)]):
            if part.size >= 2:
                roots.extend(bracket_roots(det, part, mode))
        roots.sort()
        if len(roots) >= mode:
            return float(roots[mode - 1] / (2.0 * np.pi))
        lam_max *= 1.5  # pragma: no cover
