"""``jerkfem fit CASE --target KEY=VALUE --vary KEY=LOW..HIGH``: model updating and design
targets by bounded least squares (:mod:`fem.fit`)."""

from __future__ import annotations

import shlex
import time
from pathlib import Path

from fem.commands.common import add_case_arguments, echo


def register(sub) -> None:
    p = sub.add_parser(
        "fit",
        help="fit case keys to target results (model updating, design targets)",
        description="Vary numeric case keys within bounds until summary keys reach their "
        "targets (bounded least squares on relative residuals): searched on the beam model, "
        "finished on the case's own element. Writes fit.json, fitted.yaml (the updated case) "
        "and report.md.",
    )
    add_case_arguments(p)
    p.add_argument(
        "--target", action="append", default=[], metavar="KEY=VALUE", required=True,
        help="a summary key and its target, e.g. 'modal.frequencies_hz[0]=111 Hz', or "
        "KEY=DIR:KEY2 to aim at key KEY2 of DIR/summary.json (repeatable)",
    )  # fmt: skip
    p.add_argument(
        "--vary", action="append", default=[], metavar="KEY=LOW..HIGH", required=True,
        help="a numeric case key and its bounds in its units, e.g. "
        "'point_mass.mass=3 g..10 g' (repeatable)",
    )  # fmt: skip
    p.add_argument(
        "--out", type=Path, default=None, help="results directory (default: results/<name>-fit/)"
    )
    p.add_argument(
        "--no-search", action="store_true",
        help="skip the search on the beam model; fit on the case's own element only",
    )  # fmt: skip
    p.set_defaults(func=run)


def run(args) -> int:
    t0 = time.perf_counter()
    from fem.case import load_case, load_yaml, lookup, read_text
    from fem.case.reading import quoted
    from fem.errors import CaseError
    from fem.fit import Evaluator, fit, parse_target, parse_vary, plan_overrides
    from fem.fit.fitted_case import fitted_yaml, relocated_paths
    from fem.fit.outputs import fit_record, report_markdown, terminal_summary
    from fem.io.files import write_json
    from fem.io.staging import staged_directory, write_text, writing

    case = load_case(args.case, args.overrides)
    raw = case.raw
    parameters = tuple(parse_vary(text, raw) for text in args.vary)
    targets = tuple(parse_target(text) for text in args.target)
    for kind, keys in (
        ("--vary", [p.key for p in parameters]),
        ("--target", [t.key for t in targets]),
    ):
        twice = sorted({k for k in keys if keys.count(k) > 1})
        if twice:
            raise CaseError(kind, f"{twice[0]} is given twice; give each key once.")
    out = args.out if args.out is not None else Path("results") / f"{case.name}-fit"
    element = case.mesh.element
    search = None if args.no_search or case.mesh.file is not None else "beam"
    command = shlex.join(["jerkfem", "fit", str(args.case)]
                         + [a for t in args.target for a in ("--target", t)]
                         + [a for v in args.vary for a in ("--vary", v)]
                         + [a for s in args.overrides for a in ("--set", s)]
                         + ["--out", str(out)])  # fmt: skip
    with staged_directory(out, "fit") as stage:
        echo(
            f"jerkfem fit: {case.name}, {len(parameters)} parameter(s), {len(targets)} "
            f"target(s), {'search on beam, ' if search else ''}answer on {element} -> {out}/"
        )
        evaluator = Evaluator(
            raw, str(case.source), parameters, targets, tuple(plan_overrides(case, targets))
        )
        evaluator.values([p.start for p in parameters], search or element)  # keys exist?
        result = fit(evaluator, element, search, echo=echo)
        changes = {
            p.key: p.case_value(float(v)) for p, v in zip(parameters, result.values, strict=True)
        }
        for text in args.overrides:
            key = text.partition("=")[0].strip()
            changes.setdefault(key, lookup(raw, key))
        changes.update(relocated_paths(raw, Path(args.case).parent, out))
        rows = zip(parameters, result.values, result.start_values, strict=True)
        header = f"Fitted by jerkfem fit from {args.case}:\n"
        header += "".join(f"  {p.key}: {p.text(v)} (was {p.text(s)})\n" for p, v, s in rows)
        header += "".join(
            f"  {t.key} -> {v:.6g} {t.unit} (target {t.value:.6g} {t.unit})\n"
            for t, v in zip(targets, result.final.values, strict=True)
        )
        text = fitted_yaml(read_text(args.case), raw, changes, header)
        load_yaml(text, quoted(stage / "fitted.yaml"))  # reads back (the run checks the rest)
        record = fit_record(result, case.name, str(case.source), {"command": command})
        record["model_warnings"] = list(evaluator.warnings_at(result.values, element))
        with writing(out):
            write_text(stage / "fitted.yaml", text)
            write_json(stage / "fit.json", record)
            write_text(
                stage / "report.md", report_markdown(result, case.name, str(case.source), command)
            )
    print(terminal_summary(result))
    print(f"results in {out}/ (fit.json, fitted.yaml, report.md; {time.perf_counter() - t0:.1f} s)")
    return 0
