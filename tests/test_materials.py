"""Named materials: the library's values and sources, names in case files, overrides."""

from __future__ import annotations

from pathlib import Path

import pytest

from fem.case import load_case
from fem.case.build import CASE_FILE
from fem.errors import CaseError
from fem.materials import FIELDS, MATERIALS

CASES = Path(__file__).resolve().parents[1] / "cases"
L35 = CASES / "l35.yaml"


def test_the_stainless_entry_holds_the_papers_table2() -> None:
    ss = MATERIALS["stainless-304"]
    assert (ss.youngs_modulus, ss.poisson_ratio, ss.density) == (195e9, 0.27, 7969.0)
    assert ss.yield_strength == pytest.approx(252.1e6)
    assert "Table 2" in ss.source_of("yield_strength")


@pytest.mark.parametrize("name", sorted(MATERIALS))
def test_every_entry_states_a_source_for_every_value(name: str) -> None:
    m = MATERIALS[name]
    assert set(m.sources) == set(FIELDS)
    assert all(len(text) > 10 for text in m.sources.values())
    assert 1e9 < m.youngs_modulus < 5e11 and 0 < m.poisson_ratio < 0.5
    assert 1000 < m.density < 20000 and 1e7 < m.yield_strength < 2e9


def test_a_bare_name_takes_every_value_from_the_library() -> None:
    case = load_case(L35, ["material=aluminium-6061-t6"])
    al = MATERIALS["aluminium-6061-t6"]
    m = case.material
    assert (m.youngs_modulus, m.poisson_ratio, m.density) == (68.9e9, 0.33, 2700.0)
    assert m.yield_strength == 276e6 and m.name == "aluminium-6061-t6"
    assert dict(m.sources) == al.sources
    assert case.base_material == m  # base_material defaults to material


def test_values_given_beside_a_name_replace_it_field_by_field() -> None:
    case = load_case(L35, ["material={name: stainless-304, youngs_modulus: 200 GPa}"])
    m = case.material
    assert m.youngs_modulus == 200e9 and m.density == 7969.0
    sources = dict(m.sources)
    assert sources["youngs_modulus"] == CASE_FILE
    assert "Table 2" in sources["density"]


def test_set_replaces_one_value_of_a_named_material() -> None:
    case = load_case(L35, ["material.youngs_modulus=190 GPa", "material.yield_strength=205 MPa"])
    assert case.material.youngs_modulus == 190e9
    assert case.material.yield_strength == 205e6
    assert case.material.name == "stainless-304"


def test_the_shipped_l35_keeps_its_values_and_gains_a_yield_strength() -> None:
    m = load_case(L35).material
    assert (m.youngs_modulus, m.poisson_ratio, m.density) == (195e9, 0.27, 7969.0)
    assert m.yield_strength == pytest.approx(252.1e6)


def test_a_material_without_name_or_yield_has_no_yield() -> None:
    case = load_case(
        L35, ["material={youngs_modulus: 195 GPa, poisson_ratio: 0.27, density: 7969 kg/m^3}"]
    )
    assert case.material.yield_strength is None and case.material.name is None


@pytest.mark.parametrize(
    ("override", "key", "hint"),
    [
        ("material=stainless-316", "material", "did you mean 'stainless-304'?"),
        ("material={name: aluminum-6061-t6}", "material.name", "'aluminium-6061-t6'"),
        ("material={name: titanium}", "material.name", "'titanium-ti6al4v'"),
        ("base_material=steel", "base_material", "structural-steel"),
    ],
)
def test_an_unknown_name_is_one_sentence_with_the_names(override, key, hint) -> None:
    with pytest.raises(CaseError) as info:
        load_case(L35, [override])
    assert info.value.key == key
    text = str(info.value)
    assert hint in text and "stainless-304, structural-steel, aluminium-6061-t6" in text
    assert text.count(". ") == 0 and text.endswith(".")


def test_without_a_name_the_three_values_are_required() -> None:
    with pytest.raises(CaseError) as info:
        load_case(L35, ["material={poisson_ratio: 0.3, density: 2700 kg/m^3}"])
    assert info.value.key == "material.youngs_modulus"
    assert "name a material" in str(info.value)


def test_a_yield_strength_needs_a_pressure() -> None:
    with pytest.raises(CaseError) as info:
        load_case(L35, ["material.yield_strength=250 mm"])
    assert info.value.key == "material.yield_strength"


def test_set_overrides_one_value_of_a_material_given_by_name() -> None:
    case = load_case(CASES / "l35-aluminium.yaml", ["material.youngs_modulus=70 GPa"])
    assert case.material.name == "aluminium-6061-t6"
    assert case.material.youngs_modulus == 70e9 and case.material.density == 2700.0
    assert dict(case.material.sources)["youngs_modulus"] == CASE_FILE
