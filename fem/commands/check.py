"""``jerkfem check CASE``: validate a case and print the model size it would build."""

from __future__ import annotations

from fem.commands.common import add_case_arguments


def register(sub) -> None:
    p = sub.add_parser(
        "check",
        help="validate a case and print the model size it would build",
        description="Validate a case file (no solve) and print the mesh and model size.",
    )
    add_case_arguments(p)
    p.set_defaults(func=run)


def run(args) -> int:
    from fem.case import load_case
    from fem.model import build_mesh
    from fem.resources import check_mesh_size

    case = load_case(args.case, args.overrides)
    check_mesh_size(case)
    if case.mesh.element == "beam":
        from fem.beam_model import build_beam_model

        model = build_beam_model(case)
        print(
            f"{case.name}: valid; beam model with {model.mesh.n_cells} elements, "
            f"{model.mesh.n_nodes} nodes, {model.n_dofs} DOFs."
        )
        return 0
    mesh = build_mesh(case)
    n_ref = 1 if case.point_mass is not None else 0
    n_dofs = 3 * (mesh.n_nodes - mesh.node_sets["fixed"].size) + 6 * n_ref
    print(
        f"{case.name}: valid; {case.mesh.element} mesh with {mesh.n_cells} elements, "
        f"{mesh.n_nodes} nodes, about {n_dofs} DOFs."
    )
    return 0
