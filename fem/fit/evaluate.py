"""The targets' values for one set of parameter values, at the least cost the targets allow.

The case with the parameters set, with what no target needs left out (the harmonic sweep
and the transient when no target reads them), is evaluated by the design studies' own
:func:`fem.study.evaluation.cheapest_analysis`: the lean analysis (the modes the keys
need, one factorization of K, one static solve, the band by one mode plus the static
residual) when every target is one of its keys, else the whole pipeline. The keys are read
from :func:`fem.io.outputs.summary`, the same numbers ``jerkfem run`` writes.
"""

from __future__ import annotations

import copy
import math
from collections.abc import Sequence
from dataclasses import dataclass, field

import numpy as np

from fem.case import Case, apply_override, lookup, parse_case
from fem.errors import CaseError
from fem.fit.spec import SWEEP_SECTIONS, TRANSIENT_SECTIONS, Parameter, Target


def plan_overrides(case: Case, targets: Sequence[Target]) -> list[str]:
    """The overrides that leave out what no target needs (fewer modes, no sweep, no
    transient). The static load runs along the sweep's direction, so the sweep stays when a
    static key is asked for a case whose sweep is not along z."""
    sections = {t.section for t in targets}
    needs_transient = bool(sections & set(TRANSIENT_SECTIONS))
    needs_sweep = needs_transient or bool(sections & set(SWEEP_SECTIONS))
    if case.harmonic is not None and case.harmonic.direction != "z" and "static_1g" in sections:
        needs_sweep = True
    out = []
    if not needs_transient and case.transient is not None:
        out.append("transient=null")
    modes = max(t.mode_count for t in targets)
    if not needs_sweep and case.harmonic is not None:
        out.append("harmonic=null")
    if needs_sweep:
        modes = max(modes, case.modal.modes)  # the sweep's superposition keeps its modes
    if modes != case.modal.modes:
        out.append(f"modal.modes={modes}")
    return out


@dataclass
class Evaluator:
    """Evaluates the targets for parameter values (in their bounds' units) on an element,
    remembering every evaluation (the optimiser and the Jacobian ask for some twice)."""

    raw: dict
    source: str
    parameters: tuple[Parameter, ...]
    targets: tuple[Target, ...]
    plan: tuple[str, ...]
    counts: dict[str, int] = field(default_factory=dict)
    _memo: dict = field(default_factory=dict, repr=False)

    def case_at(self, values: Sequence[float], element: str | None = None) -> Case:
        """The case with the parameters at ``values`` (and ``mesh.element`` = element)."""
        data = copy.deepcopy(self.raw)
        overrides = [p.override(v) for p, v in zip(self.parameters, values, strict=True)]
        overrides += list(self.plan)
        if element is not None:
            overrides.append(f"mesh.element={element}")
        for text in overrides:
            apply_override(data, text)
        try:
            return parse_case(data, source=self.source)
        except CaseError as err:
            at = ", ".join(
                f"{p.key} = {p.text(v)}" for p, v in zip(self.parameters, values, strict=True)
            )
            raise CaseError("--vary", f"the case is invalid at {at}: {err}") from None

    def summary_at(self, values: Sequence[float], element: str) -> dict:
        """The summary (as summary.json holds it) of the case at ``values`` on ``element``."""
        from fem.io.outputs import summary
        from fem.study.evaluation import cheapest_analysis

        memo_key = (element, tuple(float(v) for v in values))
        if memo_key not in self._memo:
            keys = [t.key for t in self.targets]
            analysis = cheapest_analysis(self.case_at(values, element), keys)
            self.counts[element] = self.counts.get(element, 0) + 1
            self._memo[memo_key] = (_plain(summary(analysis, "")), analysis.warnings)
        return self._memo[memo_key][0]

    def warnings_at(self, values: Sequence[float], element: str) -> tuple[str, ...]:
        self.summary_at(values, element)
        return self._memo[(element, tuple(float(v) for v in values))][1]

    def values(self, values: Sequence[float], element: str) -> np.ndarray:
        """The targets' keys evaluated at ``values`` on ``element`` (in the keys' units)."""
        data = self.summary_at(values, element)
        out = []
        for t in self.targets:
            found = lookup(data, t.key)
            if isinstance(found, bool) or not isinstance(found, (int, float)):
                raise CaseError("--target", _not_produced(t, found, data))
            out.append(float(found))
        result = np.asarray(out)
        if not np.all(np.isfinite(result)):
            bad = [t.key for t, v in zip(self.targets, result, strict=True) if not math.isfinite(v)]
            raise CaseError("--target", f"{', '.join(bad)} is not a finite number for this case "
                            "(the model does not compute it); aim at another key.")  # fmt: skip
        return result


def _plain(value):
    """A summary with numpy arrays and scalars as lists and floats (as summary.json reads)."""
    if isinstance(value, dict):
        return {k: _plain(v) for k, v in value.items()}
    if isinstance(value, (list, tuple)):
        return [_plain(v) for v in value]
    if isinstance(value, np.ndarray):
        return _plain(value.tolist())
    if isinstance(value, np.generic):
        return value.item()
    return value


def _numeric_keys(data, prefix: str = "") -> list[str]:
    """Every key path of a summary that holds one number (for "did you mean")."""
    from fem.case import join

    if isinstance(data, dict):
        return [k for name, v in data.items() for k in _numeric_keys(v, join(prefix, name))]
    if isinstance(data, list):
        return [k for i, v in enumerate(data[:3]) for k in _numeric_keys(v, join(prefix, i))]
    if isinstance(data, (int, float)) and not isinstance(data, bool):
        return [prefix]
    return []


def _not_produced(target: Target, found, data: dict) -> str:
    import difflib

    if isinstance(found, list):
        return (f"{target.argument!r}: {target.key} is a list; aim at one item of it, such as "
                f"{target.key}[0].")  # fmt: skip
    keys = _numeric_keys(data)
    close = difflib.get_close_matches(target.key, keys, n=3, cutoff=0.5)
    hint = f" (did you mean {', '.join(close)}?)" if close else ""
    section = target.section
    if section in SWEEP_SECTIONS and section not in data:
        return (f"{target.argument!r}: {target.key} comes from the harmonic sweep, and the case "
                "has no harmonic section; add one to the case, or aim at another key.")  # fmt: skip
    if section in TRANSIENT_SECTIONS and section not in data:
        return (f"{target.argument!r}: {target.key} comes from a transient analysis, and the "
                "case has no transient section; aim at another key.")  # fmt: skip
    return (f"{target.argument!r}: no evaluation of this case produces {target.key}{hint}; "
            "aim at a numeric key of summary.json.")  # fmt: skip
