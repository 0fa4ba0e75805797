"""Named materials a case file may use (``material: stainless-304``), with the source of
every value.

A case names a material instead of (or as well as) giving its values: ``material:
stainless-304`` takes all of them from here; ``material: {name: stainless-304,
youngs_modulus: 200 GPa}`` replaces the values it gives, field by field. The values are
SI (Pa, kg/m^3); each one's source is stated beside it so that a report can say where a
number came from. ``yield_strength`` is the tensile yield (0.2 % offset) the design
check of the largest stress compares with.
"""

from __future__ import annotations

import difflib
from dataclasses import dataclass

#: the fields of a material, in the order a report lists them
FIELDS = ("youngs_modulus", "poisson_ratio", "density", "yield_strength")


@dataclass(frozen=True)
class NamedMaterial:
    """One library entry: values in SI and, per field, where the value comes from."""

    name: str
    description: str
    youngs_modulus: float
    poisson_ratio: float
    density: float
    yield_strength: float
    sources: dict[str, str]

    def source_of(self, field: str) -> str:
        """Where the value of ``field`` comes from."""
        return self.sources[field]


_PAPER_TABLE2 = (
    'Table 2 of "A Developed Jerk Sensor for Seismic Vibration Measurements" (MDPI, 2023)'
)
_ASM_6061 = "ASM Handbook Vol. 2 (1990), typical values of 6061-T6"
_ASM_TI64 = "ASM Handbook Vol. 2 (1990), typical values of Ti-6Al-4V (grade 5), annealed"

MATERIALS: dict[str, NamedMaterial] = {
    m.name: m
    for m in (
        NamedMaterial(
            name="stainless-304",
            description="austenitic stainless steel 304, the paper's L-35 strip (its Table 2); "
            "ASTM A240 specifies at least 205 MPa yield for annealed 304 sheet",
            youngs_modulus=195e9,
            poisson_ratio=0.27,
            density=7969.0,
            yield_strength=252.1e6,
            sources={field: _PAPER_TABLE2 for field in FIELDS},
        ),
        NamedMaterial(
            name="structural-steel",
            description="carbon structural steel ASTM A36, for bases and fixtures",
            youngs_modulus=200e9,
            poisson_ratio=0.26,
            density=7850.0,
            yield_strength=250e6,
            sources={
                "youngs_modulus": "ASTM A36 data sheet (ASM Handbook Vol. 1), typical",
                "poisson_ratio": "ASTM A36 data sheet (ASM Handbook Vol. 1), typical",
                "density": "ASTM A36 data sheet (ASM Handbook Vol. 1), typical",
                "yield_strength": "ASTM A36/A36M, specified minimum (36 ksi)",
            },
        ),
        NamedMaterial(
            name="aluminium-6061-t6",
            description="wrought aluminium alloy 6061 in the T6 temper; ASTM B209 specifies at "
            "least 240 MPa yield for T6 sheet",
            youngs_modulus=68.9e9,
            poisson_ratio=0.33,
            density=2700.0,
            yield_strength=276e6,
            sources={field: _ASM_6061 for field in FIELDS},
        ),
        NamedMaterial(
            name="titanium-ti6al4v",
            description="titanium alloy Ti-6Al-4V (grade 5), annealed",
            youngs_modulus=113.8e9,
            poisson_ratio=0.342,
            density=4430.0,
            yield_strength=880e6,
            sources={field: _ASM_TI64 for field in FIELDS},
        ),
        NamedMaterial(
            name="brass-c26000",
            description="cartridge brass C26000 (70/30), half hard (H02)",
            youngs_modulus=110e9,
            poisson_ratio=0.375,
            density=8530.0,
            yield_strength=360e6,
            sources={
                "youngs_modulus": "ASM Handbook Vol. 2 (1990), C26000, typical",
                "poisson_ratio": "ASM Handbook Vol. 2 (1990), C26000, typical",
                "density": "ASM Handbook Vol. 2 (1990), C26000, typical",
                "yield_strength": "ASM Handbook Vol. 2 (1990), C26000 H02 (half hard), typical",
            },
        ),
    )
}
"""Material name -> its values and their sources."""


def unknown_material(name: object) -> str:
    """The sentence for a name that is not in :data:`MATERIALS` (with a "did you mean")."""
    text = str(name).lower()
    close = difflib.get_close_matches(text, list(MATERIALS), n=1, cutoff=0.5)
    close = close or [m for m in MATERIALS if text and (text in m or m.split("-")[0] in text)]
    hint = f" (did you mean {close[0]!r}?)" if close else ""
    return (
        f"{str(name)!r} is not a named material{hint}; the named materials are "
        f"{', '.join(MATERIALS)}, or give youngs_modulus, poisson_ratio and density."
    )
