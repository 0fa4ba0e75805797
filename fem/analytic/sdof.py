"""Single-degree-of-freedom oscillator under harmonic base excitation (Rao ch. 3)."""

from __future__ import annotations

import numpy as np
from numpy.typing import ArrayLike, NDArray


def sdof_base_excitation(
    freq_hz: ArrayLike,
    fn_hz: float,
    zeta: float | None = None,
    eta: float | None = None,
) -> complex | NDArray[np.complex128]:
    """Complex relative displacement per unit base acceleration of an SDOF oscillator.

    ``u'' + 2 zeta wn u' + wn^2 u = -a``  ->  ``H = -1 / (wn^2 - w^2 + 2i zeta wn w)``
    (viscous / modal ratio zeta), or with structural (hysteretic) damping eta
    ``H = -1 / (wn^2 (1 + i eta) - w^2)``.  Give at most one of zeta and eta (neither:
    undamped).  At resonance ``|H| = 1 / (2 zeta wn^2)`` resp. ``1 / (eta wn^2)``.
    Source: Rao ch. 3 (harmonic base excitation; hysteretic damping).
    """
    if zeta is not None and eta is not None:
        raise ValueError("Give either zeta (viscous) or eta (structural) damping, not both.")
    w = 2.0 * np.pi * np.asarray(freq_hz, dtype=float)
    wn = 2.0 * np.pi * fn_hz
    if eta is not None:
        h = -1.0 / (wn**2 * (1.0 + 1j * eta) - w**2)
    else:
        z = 0.0 if zeta is None else zeta
        h = -1.0 / (wn**2 - w**2 + 2j * z * wn * w)
    h = np.asarray(h, dtype=complex)
    return complex(h) if h.ndim == 0 else h
