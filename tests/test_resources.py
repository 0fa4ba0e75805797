"""The resource guards: size estimates against the meshes and matrices they predict, and
the refusals of absurd sizes and sweeps (in floating point, before anything is built:
the tests bound the memory a refusal allocates, not its time, which a loaded CI machine
would make flaky; prepare of the shipped case allocates ~90 MB, a refusal under 1 MB)."""

from __future__ import annotations

import tracemalloc

import pytest

from fem.builders import build_mesh, build_model
from fem.case import load_case
from fem.elements import ELEMENTS
from fem.errors import CaseError
from fem.pipeline import prepare
from fem.resources import MAX_SWEEP_SECONDS, estimate_cells, estimate_nodes

L35 = "cases/l35.yaml"


@pytest.mark.parametrize(
    "overrides",
    [
        [],
        ["mesh.size=2 mm", "mesh.thickness_layers=2", "mesh.base_size=3 mm"],
        ["mesh.element=hex8i", "mesh.size=1.5 mm"],
        ["geometry.base=null"],
        ["mesh.element=beam"],
        ["mesh.element=beam", "geometry.base=null"],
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
    bound = ELEMENTS["hex20"].nnz_per_dof
    assert 0.85 * bound <= per_dof <= bound  # 132 (2 layers: 145)


#: the most a refusal may allocate (Python and numpy, by tracemalloc): nothing was built
NOTHING_BUILT_MB = 5.0


def _refusal(overrides: list[str], **kwargs) -> tuple[CaseError, float]:
    """The refusal of the case layer (a value outside its plausible range) or prepare's,
    and the peak memory it allocated, in MB."""
    tracemalloc.start()
    try:
        with pytest.raises(CaseError) as info:
            prepare(load_case(L35, overrides), **kwargs)
        peak_mb = tracemalloc.get_traced_memory()[1] / 1e6
    finally:
        tracemalloc.stop()
    return info.value, peak_mb


@pytest.mark.parametrize("length", ["1e30 mm", "1e300 m"])
def test_an_absurd_length_is_refused_before_anything_is_built_naming_it(length) -> None:
    error, peak_mb = _refusal([f"geometry.cantilever.length={length}"])
    assert error.key == "geometry.cantilever.length"
    assert "unit" in str(error)
    assert peak_mb < NOTHING_BUILT_MB


def test_an_absurd_length_is_refused_for_the_beam_too() -> None:
    error, _ = _refusal(["geometry.cantilever.length=1e30 mm", "mesh.element=beam"])
    assert error.key == "geometry.cantilever.length"


def test_a_tiny_mesh_size_is_refused_naming_the_size_key() -> None:
    error, peak_mb = _refusal(["mesh.size_x=1e-9 mm"])
    assert error.key == "mesh.size_x"
    assert peak_mb < NOTHING_BUILT_MB


def test_an_element_larger_than_the_strip_blames_the_mesh_size() -> None:
    error, _ = _refusal(["mesh.size=40 mm"])  # the strip is 35 mm long
    assert error.key == "mesh.size"
    assert "geometry.cantilever.length" in str(error)


def test_a_pinball_between_elements_wider_than_the_strip_blames_the_mesh_size() -> None:
    error, _ = _refusal(["mesh.size=25 mm", "point_mass.pinball_radius=1 mm"])  # 20 mm wide
    assert error.key == "mesh.size"
    assert "wider than the 20 mm strip" in str(error)


def test_a_tiny_pinball_on_a_fine_mesh_still_blames_the_radius() -> None:
    error, _ = _refusal(["mesh.size=2 mm", "point_mass.pinball_radius=0.01 mm"])
    assert error.key == "point_mass.pinball_radius"


def test_a_ten_million_point_sweep_is_refused_before_anything_is_built() -> None:
    error, peak_mb = _refusal(["harmonic.points=10000000"])
    assert error.key == "harmonic.points"
    assert "1e+07 points" in str(error) and "--force" in str(error)
    assert peak_mb < NOTHING_BUILT_MB


def test_a_full_sweep_that_would_take_hours_is_refused() -> None:
    error, _ = _refusal(["harmonic.method=full-direct", "harmonic.points=20000"])
    assert error.key == "harmonic.points"
    assert "full complex solves" in str(error) and "harmonic.method: modal" in str(error)


def test_prepare_estimates_the_sweep_of_the_shipped_case() -> None:
    prepared = prepare(load_case(L35, ["harmonic.method=full-direct"]))
    assert prepared.sweep is not None and prepared.sweep.solves > 301
    assert 0 < prepared.sweep.seconds < MAX_SWEEP_SECONDS
    assert "full complex solves" in prepared.sweep.describe()
