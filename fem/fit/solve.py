"""Bounded least squares on relative residuals: a search on the cheap model, a short finish
on the case's own element, and the sensitivities at the answer.

Parameters are scaled to [0, 1] of their bounds; the residual of target i is
(value_i - target_i) / |target_i|. The search runs :func:`scipy.optimize.least_squares`
(trust-region reflective, bounds) on the beam model with forward-difference Jacobians.
The finish starts from the search's optimum on the case's own element and uses the cheap
model's Jacobian at each step (the two models' sensitivities differ by about their
frequency difference, ~1 %, so each own-element step costs one solve instead of n + 1;
the answer is where the own element's residuals vanish, or the bound that stops them).
The reported sensitivities are forward differences on the own element at the answer.
"""

from __future__ import annotations

import time
from collections.abc import Callable
from dataclasses import dataclass

import numpy as np
from scipy.optimize import least_squares

from fem.fit.evaluate import Evaluator
from fem.fit.identify import Identifiability, identifiability

STEP = 1e-4
"""Forward-difference step in the scaled parameters (a fraction of each range)."""
EXACT = 1e-7
"""A stage stops as soon as every relative residual is below this (far below
:data:`fem.fit.identify.REACHED`): further steps would only polish round-off."""


class _Exact(Exception):
    """Raised inside a stage's residual function when the targets are met exactly."""

    def __init__(self, x: np.ndarray):
        self.x = x


@dataclass(frozen=True)
class Stage:
    """One least-squares run: on ``element``, from ``start`` to ``x`` (scaled), with the
    targets' ``values`` and relative ``residuals`` there."""

    element: str
    start: np.ndarray
    x: np.ndarray
    values: np.ndarray
    residuals: np.ndarray
    evaluations: int
    seconds: float
    message: str


@dataclass(frozen=True)
class FitResult:
    """The answer: the own element's ``final`` stage, the optional cheap ``search`` stage,
    the sensitivities there (``derivative[i, j]`` = d target_i / d parameter_j in their
    units; ``elasticity`` the same as % per %, NaN where a value is zero) and the
    identifiability."""

    evaluator: Evaluator
    start_values: np.ndarray
    search: Stage | None
    final: Stage
    scaled_jacobian: np.ndarray
    derivative: np.ndarray
    elasticity: np.ndarray
    identifiability: Identifiability

    @property
    def values(self) -> np.ndarray:
        """The fitted parameter values, in their bounds' units."""
        return self._values(self.final.x)

    def _values(self, x: np.ndarray) -> np.ndarray:
        return np.array(
            [p.value_at(float(v)) for p, v in zip(self.evaluator.parameters, x, strict=True)]
        )

    @property
    def warnings(self) -> tuple[str, ...]:
        return self.identifiability.warnings


class Problem:
    """The relative residuals of the targets as a function of the scaled parameters."""

    def __init__(self, evaluator: Evaluator, echo: Callable[[str], None] | None = None):
        self.evaluator = evaluator
        self.echo = echo or (lambda text: None)
        self.target = np.array([t.value for t in evaluator.targets])

    def values_at(self, x: np.ndarray) -> np.ndarray:
        return np.array(
            [
                p.value_at(float(v))
                for p, v in zip(self.evaluator.parameters, np.clip(x, 0, 1), strict=True)
            ]
        )

    def residuals(self, x: np.ndarray, element: str, loud: bool = False) -> np.ndarray:
        values = self.values_at(x)
        got = self.evaluator.values(values, element)
        if loud:
            params = ", ".join(
                p.text(v) for p, v in zip(self.evaluator.parameters, values, strict=True)
            )
            aims = ", ".join(f"{g:.6g}" for g in got)
            self.echo(f"  {element}: {params} -> {aims}")
        return (got - self.target) / np.abs(self.target)

    def jacobian(self, x: np.ndarray, element: str) -> np.ndarray:
        """d residual / d scaled parameter by forward differences (backward at the upper
        bound)."""
        x = np.clip(np.asarray(x, float), 0.0, 1.0)
        r0 = self.residuals(x, element)
        J = np.empty((r0.size, x.size))
        for j in range(x.size):
            h = STEP if x[j] + STEP <= 1.0 else -STEP
            xh = x.copy()
            xh[j] += h
            J[:, j] = (self.residuals(xh, element) - r0) / h
        return J


def _stage(
    problem: Problem,
    element: str,
    jacobian_element: str,
    x0: np.ndarray,
    finish: bool,
    short: bool,
) -> Stage:
    """A least-squares run from ``x0`` on ``element``, with the Jacobians of
    ``jacobian_element``, stopped once the targets are met exactly; ``finish`` echoes each
    evaluation; ``short`` allows only a few evaluations (a finish after a search)."""
    counts = problem.evaluator.counts
    before = counts.get(element, 0)
    t0 = time.perf_counter()
    tol = dict(xtol=1e-8, ftol=1e-10, gtol=1e-10, max_nfev=20) if short else dict(
        xtol=1e-8, ftol=1e-12, gtol=1e-12, max_nfev=200
    )  # fmt: skip

    def residuals(x: np.ndarray) -> np.ndarray:
        r = problem.residuals(x, element, loud=finish)
        if np.all(np.abs(r) < EXACT):
            raise _Exact(np.array(x, float))
        return r

    # the exact trust-region solver zig-zags on rank-deficient problems (more parameters than
    # targets: 38 against 8 evaluations on a model problem); scipy's lsmr one needs n > 1
    solver = "lsmr" if x0.size > 1 else "exact"
    # least_squares sees u = x + 1 in [1, 2]: its first trust radius is |u0|, which for a
    # start on the lower bound x0 = 0 would be zero (no step is ever accepted)
    try:
        result = least_squares(
            lambda u: residuals(u - 1), np.asarray(x0, float) + 1,
            jac=lambda u: problem.jacobian(u - 1, jacobian_element),
            bounds=(1.0, 2.0), method="trf", tr_solver=solver, **tol,
        )  # fmt: skip
        x, message = result.x - 1, str(result.message)
    except _Exact as exact:
        x, message = exact.x, f"every target met to {EXACT:g} (relative)"
    x = np.clip(x, 0.0, 1.0)
    final = problem.residuals(x, element)
    values = problem.target * (1 + final)
    return Stage(
        element, np.asarray(x0, float), x, values, final, counts.get(element, 0) - before,
        time.perf_counter() - t0, message,
    )  # fmt: skip


def fit(
    evaluator: Evaluator,
    element: str,
    search_element: str | None,
    echo: Callable[[str], None] | None = None,
) -> FitResult:
    """Fit ``evaluator``'s parameters to its targets: search on ``search_element`` (None:
    none), finish on ``element`` (the case's own), sensitivities on ``element``."""
    echo = echo or (lambda text: None)
    problem = Problem(evaluator, echo)
    parameters = evaluator.parameters
    start = np.array([p.start for p in parameters])
    x0 = np.array([p.scaled(v) for p, v in zip(parameters, start, strict=True)])
    search = None
    if search_element == element:
        search_element = None
    if search_element is not None:
        echo(f"search on the {search_element} model ...")
        search = _stage(problem, search_element, search_element, x0, finish=False, short=False)
        echo(f"search: {search.evaluations} {search_element} evaluations, {search.seconds:.1f} s "
             f"({search.message})")  # fmt: skip
        x0 = search.x
    echo(f"finish on {element} ...")
    final = _stage(
        problem, element, search_element or element, x0, finish=True, short=search is not None
    )
    echo(f"finish: {final.evaluations} {element} evaluations, {final.seconds:.1f} s")
    echo(f"sensitivities on {element} ...")
    J = problem.jacobian(final.x, element)
    spans = np.array([p.upper - p.lower for p in parameters])
    derivative = J * np.abs(problem.target)[:, None] / spans[None, :]
    values = problem.values_at(final.x)
    with np.errstate(divide="ignore", invalid="ignore"):
        elasticity = derivative * values[None, :] / final.values[:, None]
    elasticity = np.where(np.isfinite(elasticity), elasticity, np.nan)
    ident = identifiability(J, parameters, evaluator.targets, final.residuals, final.x)
    return FitResult(
        evaluator=evaluator, start_values=start, search=search, final=final, scaled_jacobian=J,
        derivative=derivative, elasticity=elasticity, identifiability=ident,
    )  # fmt: skip
