"""The memory guard's size estimates against the meshes and matrices they predict."""

from __future__ import annotations

import pytest

from fem.case import load_case
from fem.model import build_mesh, build_model
from fem.resources import NNZ_PER_DOF, estimate_cells, estimate_nodes

L35 = "cases/l35.yaml"


@pytest.mark.parametrize(
    "overrides",
    [
        [],
        ["mesh.size=2 mm", "mesh.thickness_layers=2", "mesh.base_size=3 mm"],
        ["mesh.element=hex8i", "mesh.size=1.5 mm"],
        ["geometry.base=null"],
    ],
)
def test_cell_and_node_estimates_match_the_generated_mesh(overrides) -> None:
    case = load_case(L35, overrides)
    mesh = build_mesh(case)
    assert estimate_cells(case) == mesh.n_cells
    nodes = estimate_nodes(case)
    assert mesh.n_nodes <= nodes <= 1.05 * mesh.n_nodes  # the shared face counted twice


def test_stiffness_nonzeros_per_dof_bound_the_l35_hex20_model() -> None:
    model = build_model(load_case(L35))
    per_dof = model.K.nnz / model.n_dofs
    assert 0.85 * NNZ_PER_DOF["hex20"] <= per_dof <= NNZ_PER_DOF["hex20"]  # 132 (2 layers: 145)
