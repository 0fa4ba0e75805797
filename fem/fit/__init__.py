"""Model updating and design targets: ``jerkfem fit CASE --target KEY=VALUE --vary KEY=LO..HI``.

Numeric case keys (``--vary``, bounds in the key's units) are varied until summary keys
(``--target``: a value with a unit, or ``DIR:KEY`` read from another results directory's
summary.json, such as one ``jerkfem calibrate`` wrote) reach their values, by bounded least
squares on relative residuals with the parameters scaled to [0, 1] of their bounds:

- :mod:`~fem.fit.spec` reads ``--vary`` and ``--target`` (the case schema checks the bounds);
- :mod:`~fem.fit.evaluate` evaluates the targets at the least cost they allow (fewer modes,
  no sweep when no target needs it);
- :mod:`~fem.fit.solve` searches on the beam model and finishes on the case's own element,
  then takes the sensitivities there;
- :mod:`~fem.fit.identify` judges identifiability (rank, condition, correlations) and says
  which parameters trade off and which targets cannot be reached;
- :mod:`~fem.fit.fitted_case` writes ``fitted.yaml`` (the case file with the fitted values
  in place, comments kept) and :mod:`~fem.fit.outputs` fit.json, report.md and the
  terminal summary.
"""

from fem.fit.evaluate import Evaluator, plan_overrides
from fem.fit.identify import CORRELATED, REACHED, Identifiability, identifiability
from fem.fit.solve import FitResult, Stage, fit
from fem.fit.spec import Parameter, Target, key_unit, parse_target, parse_vary

__all__ = [
    "CORRELATED", "REACHED", "Evaluator", "FitResult", "Identifiability", "Parameter", "Stage",
    "Target", "fit", "identifiability", "key_unit", "parse_target", "parse_vary",
    "plan_overrides",
]  # fmt: skip
