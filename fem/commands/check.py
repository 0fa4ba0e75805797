"""``jerkfem check CASE``: everything ``run`` would refuse before solving, and the model
size it would build."""

from __future__ import annotations

from fem.commands.common import add_case_arguments


def register(sub) -> None:
    p = sub.add_parser(
        "check",
        help="validate a case and print the model size it would build",
        description=(
            "Validate a case file without solving: the same checks as run (sizes, memory, "
            "mesh, point-mass pinball, harmonic sweep cost), then the model size."
        ),
    )
    add_case_arguments(p)
    p.add_argument(
        "--force", action="store_true", help="skip the memory and sweep-cost guards, as run does"
    )
    p.set_defaults(func=run)


def run(args) -> int:
    import sys

    from fem.case import load_case
    from fem.pipeline import prepare

    case = load_case(args.case, args.overrides)
    prepared = prepare(
        case,
        force=args.force,
        warn=lambda message: print(f"warning: {message}", file=sys.stderr),
    )
    model = prepared.model
    print(
        f"{case.name}: valid; {model.element} model with {model.mesh.n_cells} elements, "
        f"{model.mesh.n_nodes} nodes, {model.n_dofs} DOFs."
    )
    if prepared.sweep is not None:
        print(f"harmonic sweep: {prepared.sweep.describe()}.")
    if prepared.transient is not None:
        print(f"transient: {prepared.transient.describe()}.")
    return 0
