"""Whether the targets determine the parameters: the scaled Jacobian's rank and condition,
the parameter correlations of (J^T J)^-1, and a sentence for each problem found."""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np

from fem.fit.spec import Parameter, Target

CORRELATED = 0.95
"""|correlation| at or above which two parameters are said to trade off."""
RANK_TOLERANCE = 1e-6
"""Singular values below this fraction of the largest count as zero."""
REACHED = 1e-3
"""A target counts as reached when its relative residual is below this (0.1 %)."""
AT_BOUND = 1e-6
"""A parameter within this fraction of its range of a bound sits at that bound."""


@dataclass(frozen=True)
class Identifiability:
    """``singular_values`` of the scaled Jacobian (d relative residual / d parameter as a
    fraction of its range), its ``rank`` and ``condition_number``, the parameters'
    ``correlation`` matrix from (J^T J)^-1 (a pseudo-inverse when J is rank-deficient),
    and the ``warnings`` these and the residuals give."""

    singular_values: tuple[float, ...]
    rank: int
    condition_number: float
    correlation: np.ndarray
    warnings: tuple[str, ...]


def bound_of(x: float) -> str | None:
    """'lower' or 'upper' when a scaled parameter sits at a bound, else None."""
    if x <= AT_BOUND:
        return "lower"
    if x >= 1 - AT_BOUND:
        return "upper"
    return None


def identifiability(
    scaled_jacobian: np.ndarray,
    parameters: Sequence[Parameter],
    targets: Sequence[Target],
    residuals: np.ndarray,
    x: np.ndarray,
) -> Identifiability:
    """The identifiability of ``parameters`` from ``targets`` at the scaled point ``x``
    where the relative residuals are ``residuals``."""
    J = np.asarray(scaled_jacobian, float)
    n = J.shape[1]
    s = np.linalg.svd(J, compute_uv=False)
    largest = float(s.max()) if s.size else 0.0
    rank = int(np.sum(s > RANK_TOLERANCE * largest)) if largest > 0 else 0
    condition = float(largest / s[-1]) if s.size == n and s[-1] > 0 else float("inf")
    covariance = np.linalg.pinv(J.T @ J, rcond=RANK_TOLERANCE**2)
    scale = np.sqrt(np.clip(np.diag(covariance), 1e-300, None))
    correlation = np.clip(covariance / np.outer(scale, scale), -1.0, 1.0)
    warnings: list[str] = []
    columns = np.linalg.norm(J, axis=0)
    dead = columns <= RANK_TOLERANCE * max(largest, 1e-300)
    for j in np.flatnonzero(dead):
        warnings.append(
            f"no target depends on {parameters[j].key} (its sensitivity is zero), so the fit "
            "cannot determine it; drop it from --vary or add a target that depends on it."
        )
    pairs = []
    for j in range(n):
        for k in range(j + 1, n):
            if not (dead[j] or dead[k]) and abs(correlation[j, k]) >= CORRELATED:
                pairs.append((j, k))
                names = f"{parameters[j].key} and {parameters[k].key}"
                how = f"correlation {correlation[j, k]:+.3f}"
                warnings.append(
                    f"{names} trade off ({how}): the targets fix a combination of them, not "
                    "each; fix one of them, or add a target that depends on them differently."
                    if rank < n - int(dead.sum())
                    else f"{names} are nearly interchangeable ({how}, condition number "
                    f"{condition:.3g}): the targets determine them only weakly, so a small "
                    "error in a target moves both a lot; treat them with care."
                )
    if rank < n - int(dead.sum()) and not pairs:
        warnings.append(
            f"the {n} parameters are not all determined by the {len(targets)} target(s) (the "
            f"sensitivity matrix has rank {rank}); fix some parameters or add targets."
        )
    warnings += unreached(parameters, targets, residuals, x)
    return Identifiability(
        tuple(float(v) for v in s), rank, condition, correlation, tuple(warnings)
    )


def unreached(
    parameters: Sequence[Parameter], targets: Sequence[Target], residuals: np.ndarray, x: np.ndarray
) -> list[str]:
    """A sentence for each target the fit could not reach, naming the parameters at a bound."""
    out = []
    at_bounds = [
        f"{p.key} at its {side} bound ({p.text(p.lower if side == 'lower' else p.upper)})"
        for p, xj in zip(parameters, x, strict=True)
        for side in [bound_of(float(xj))]
        if side is not None
    ]
    for t, r in zip(targets, residuals, strict=True):
        if abs(r) < REACHED:
            continue
        unit = f" {t.unit}" if t.unit else ""
        achieved = t.value * (1 + r)
        why = (
            "with " + " and ".join(at_bounds) + "; widen the bounds or vary another key"
            if at_bounds
            else "the targets pull against each other (this is the least-squares compromise); "
            "check the targets or vary more keys"
        )
        out.append(
            f"target {t.key} = {t.value:.6g}{unit} cannot be reached inside the bounds: the "
            f"best is {achieved:.6g}{unit} ({100 * r:+.3g} %), {why}."
        )
    return out
