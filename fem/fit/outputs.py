"""What ``jerkfem fit`` writes and prints: fit.json (machine form), report.md and the
terminal summary, all from one :class:`~fem.fit.solve.FitResult`."""

from __future__ import annotations

import math
from typing import Any

import numpy as np

from fem import __version__
from fem.fit.identify import bound_of
from fem.fit.solve import FitResult, Stage


def _number(x: float) -> float | None:
    """A float for JSON (None for NaN or infinity)."""
    x = float(x)
    return x if math.isfinite(x) else None


def _matrix(a: np.ndarray) -> list[list[float | None]]:
    return [[_number(v) for v in row] for row in np.asarray(a, float)]


def _stage(stage: Stage | None, result: FitResult) -> dict | None:
    if stage is None:
        return None
    params = result.evaluator.parameters
    return {
        "element": stage.element,
        "parameters": {p.key: _number(p.value_at(x)) for p, x in zip(params, stage.x, strict=True)},
        "targets": {
            t.key: _number(v) for t, v in zip(result.evaluator.targets, stage.values, strict=True)
        },
        "evaluations": stage.evaluations,
        "time_s": stage.seconds,
        "message": stage.message,
    }


def fit_record(result: FitResult, case_name: str, source: str, extra: dict | None = None) -> dict:
    """fit.json: the parameters, targets, sensitivities, identifiability and warnings."""
    ev, final = result.evaluator, result.final
    ident = result.identifiability
    search_values = (
        [p.value_at(x) for p, x in zip(ev.parameters, result.search.x, strict=True)]
        if result.search is not None
        else [None] * len(ev.parameters)
    )
    out: dict[str, Any] = {
        "jerkfem_version": __version__,
        "case": {"name": case_name, "source": source},
        "element": final.element,
        "search_element": None if result.search is None else result.search.element,
        "parameters": [
            {
                "key": p.key,
                "unit": p.unit,
                "lower": p.lower,
                "upper": p.upper,
                "start": float(start),
                "value": float(value),
                "search_value": None if sv is None else float(sv),
                "at_bound": bound_of(float(x)),
                "case_value": p.case_value(float(value)),
            }  # fmt: skip
            for p, start, value, sv, x in zip(
                ev.parameters,
                result.start_values,
                result.values,
                search_values,
                final.x,
                strict=True,
            )
        ],
        "targets": [
            {
                "key": t.key,
                "unit": t.unit,
                "target": t.value,
                "source": t.source,
                "value": _number(v),
                "residual": _number(r),
                "residual_pct": _number(100 * r),
                "search_value": None if result.search is None else _number(result.search.values[i]),
            }  # fmt: skip
            for i, (t, v, r) in enumerate(
                zip(ev.targets, final.values, final.residuals, strict=True)
            )
        ],
        "sensitivity": {
            "rows": [t.key for t in ev.targets],
            "columns": [p.key for p in ev.parameters],
            "derivative": _matrix(result.derivative),
            "derivative_units": [
                [f"{t.unit or '1'} per {p.unit or '1'}" for p in ev.parameters] for t in ev.targets
            ],
            "elasticity": _matrix(result.elasticity),
            "scaled": _matrix(result.scaled_jacobian),
        },
        "identifiability": {
            "rank": ident.rank,
            "n_parameters": len(ev.parameters),
            "condition_number": _number(ident.condition_number),
            "singular_values": [_number(s) for s in ident.singular_values],
            "correlation": _matrix(ident.correlation),
        },
        "stages": {
            "search": _stage(result.search, result),
            "finish": _stage(final, result),
        },
        "evaluations": dict(ev.counts),
        "warnings": list(result.warnings),
    }
    out.update(extra or {})
    return out


def _fmt(x: float | None, digits: int = 6) -> str:
    if x is None or not math.isfinite(x):
        return "-"
    return f"{x:.{digits}g}"


def _source(target) -> str:
    """`` (from DIR:KEY)`` for a target read from a results directory, else ''."""
    return f" (from `{target.source}`)" if ":" in target.source else ""


def report_markdown(result: FitResult, case_name: str, source: str, command: str) -> str:
    """report.md: the answer, how it was found, its sensitivities and identifiability."""
    ev, final, ident = result.evaluator, result.final, result.identifiability
    search = result.search
    lines = [
        f"# Fit of {case_name}",
        "",
        f"Case `{source}`, answer on its own element **{final.element}**"
        + (f" (searched on the {search.element} model first)." if search else "."),
        "",
        "```",
        command,
        "```",
        "",
        "## Fitted parameters",
        "",
        "| key | start | fitted | bounds | at a bound |"
        + (f" {search.element} optimum |" if search else ""),
        "|---|---|---|---|---|" + ("---|" if search else ""),
    ]
    for j, p in enumerate(ev.parameters):
        row = (
            f"| `{p.key}` | {p.text(result.start_values[j])} | **{p.text(result.values[j])}** | "
            f"{p.text(p.lower)} .. {p.text(p.upper)} | {bound_of(float(final.x[j])) or 'no'} |"
        )
        if search:
            row += f" {p.text(p.value_at(float(search.x[j])))} |"
        lines.append(row)
    lines += [
        "",
        "## Targets",
        "",
        "| key | target | achieved | residual |" + (f" {search.element} |" if search else ""),
        "|---|---|---|---|" + ("---|" if search else ""),
    ]
    for i, t in enumerate(ev.targets):
        row = (
            f"| `{t.key}` | {_fmt(t.value)} {t.unit}{_source(t)} | {_fmt(final.values[i])} "
            f"{t.unit} | {100 * final.residuals[i]:+.3g} % |"
        )
        if search:
            row += f" {_fmt(search.values[i])} {t.unit} |"
        lines.append(row)
    lines += [
        "",
        "## Sensitivity",
        "",
        f"Elasticity on {final.element} at the answer: the % change of each target per 1 % "
        "change of each parameter (d ln target / d ln parameter).",
        "",
        "| target | " + " | ".join(f"`{p.key}`" for p in ev.parameters) + " |",
        "|---|" + "---|" * len(ev.parameters),
    ]
    for i, t in enumerate(ev.targets):
        cells = " | ".join(_fmt(v, 4) for v in result.elasticity[i])
        lines.append(f"| `{t.key}` | {cells} |")
    lines += [
        "",
        "Derivatives in the keys' units:",
        "",
    ]
    for i, t in enumerate(ev.targets):
        for j, p in enumerate(ev.parameters):
            lines.append(
                f"- d `{t.key}` / d `{p.key}` = {_fmt(result.derivative[i, j], 5)} "
                f"{t.unit or '1'} per {p.unit or '1'}"
            )
    lines += [
        "",
        "## Identifiability",
        "",
        f"Sensitivity matrix (relative residual per fraction of each range): rank "
        f"{ident.rank} of {len(ev.parameters)}, condition number "
        f"{_fmt(ident.condition_number, 4)}, singular values "
        + ", ".join(_fmt(s, 4) for s in ident.singular_values)
        + ".",
        "",
    ]
    if len(ev.parameters) > 1:
        lines += [
            "Parameter correlation from (J^T J)^-1:",
            "",
            "| | " + " | ".join(f"`{p.key}`" for p in ev.parameters) + " |",
            "|---|" + "---|" * len(ev.parameters),
        ]
        for j, p in enumerate(ev.parameters):
            cells = " | ".join(f"{v:+.3f}" for v in ident.correlation[j])
            lines.append(f"| `{p.key}` | {cells} |")
        lines.append("")
    lines += ["## Warnings", ""]
    lines += [f"- {w}" for w in result.warnings] or ["None: every target reached, every "
                                                     "parameter determined."]  # fmt: skip
    counts = ", ".join(f"{n} {el}" for el, n in ev.counts.items())
    lines += [
        "",
        "## Evaluations",
        "",
        f"{counts} evaluations"
        + (f"; search {search.seconds:.1f} s ({search.message})" if search else "")
        + f"; finish {final.seconds:.1f} s ({final.message}).",
        "",
        "`fitted.yaml` is the case with the fitted values: `jerkfem run fitted.yaml` runs it.",
        "",
    ]
    return "\n".join(lines)


def terminal_summary(result: FitResult) -> str:
    """The lines ``jerkfem fit`` prints when done."""
    ev, final = result.evaluator, result.final
    lines = []
    for j, p in enumerate(ev.parameters):
        side = bound_of(float(final.x[j]))
        where = f", at the {side} bound" if side else ""
        lines.append(
            f"{p.key} = {p.text(result.values[j])}  (start {p.text(result.start_values[j])}, "
            f"bounds {p.text(p.lower)}..{p.text(p.upper)}{where})"
        )
    for i, t in enumerate(ev.targets):
        lines.append(
            f"{t.key} = {_fmt(final.values[i])} {t.unit}  (target {_fmt(t.value)} {t.unit}, "
            f"residual {100 * final.residuals[i]:+.3g} %, on {final.element})"
        )
    for i, t in enumerate(ev.targets):
        parts = ", ".join(
            f"{_fmt(result.elasticity[i, j], 3)} %/% {p.key}" for j, p in enumerate(ev.parameters)
        )
        lines.append(f"sensitivity of {t.key}: {parts}")
    lines += [f"warning: {w}" for w in result.warnings]
    return "\n".join(lines)
