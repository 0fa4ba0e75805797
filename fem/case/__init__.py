"""Case files: read a YAML case, validate all of it, return frozen dataclasses in SI units.

A case file describes one sensor design and what to compute for it.  Its keys are a
contract declared by the schema in :mod:`fem.case.schema` (unknown keys are errors)::

    name: L-35                      # required; a file-name-safe string
    reference: paper-l35            # optional; compare the outputs with a publication
    geometry:                       # required
      cantilever: {length: 35 mm, width: 20 mm, thickness: 0.5 mm}
      base: {length: 5 mm, width: 20 mm, height: 10 mm}    # optional; null = clamped root
    material: {youngs_modulus: 195 GPa, poisson_ratio: 0.27, density: 7969 kg/m^3,
               yield_strength: 252.1 MPa}   # yield_strength optional
    # or a named material (fem/materials.py): material: stainless-304, or one with some
    # values replaced: material: {name: stainless-304, youngs_modulus: 200 GPa}
    base_material: null             # optional; defaults to material (same forms)
    point_mass:                     # optional; null = none
      mass: 5 g
      position: [30 mm, 0 mm, 0.25 mm]   # on the surface it couples to (z = +-thickness/2)
      inertia: null                 # optional [Ixx, Iyy, Izz] in kg m^2
      pinball_radius: 5 mm
      coupling: distributing        # distributing | rigid
      surface: top                  # top | bottom | all
    mesh: {element: hex20, size: 1 mm, thickness_layers: 1}  # or a mesh file:
    # mesh: {file: meshes/NAME.msh, element: tet10, unit: mm,
    #        sets: {fixed: FIXED, coupling: TOP, tip: {point: [35 mm, 0, 0.25 mm]}}}
    modal: {modes: 6, shift: null}
    static: {acceleration: 1 G}
    harmonic:                       # optional; range and damping are required inside
      range: [0 Hz, 300 Hz]
      points: 301
      cluster: true
      method: modal                 # modal | full (Krylov) | full-direct
      direction: z                  # x | y | z
      accelerations: [0.1 G, 0.25 G, 0.5 G, 0.75 G, 1.0 G, 1.25 G, 1.5 G, 1.75 G, 2.0 G]
      damping: {ratio: 0.02}        # or {structural: 0.04}, {rayleigh: {alpha: .., beta: ..}}
                                    # or {rayleigh: {ratio: 0.02, frequencies: [10 Hz, 200 Hz]}}
      probes: [1 Hz, 40 Hz, mode_1]
    sensor:
      gyroscope: {sensitivity: 5 mV/(deg/s), range: 250 deg/s, axis: y}
      band: [0.1 Hz, 40 Hz]
    calibration: {frequencies: [10 Hz, 20 Hz, 30 Hz, 40 Hz], accelerations: [0.1 G, ...]}
    output: {vtu: true, plots: true, render: true, render_modes: 3}

Quantities are strings with units or bare SI numbers (see :mod:`fem.units`), each within
a plausible range (:mod:`fem.case.ranges`).  An optional key given as ``null`` takes its
default.  Every error is a :class:`CaseError` whose key is the dotted path of the
offending value (``point_mass.position[2]``).

Modules: :mod:`~fem.case.model` (the dataclasses), :mod:`~fem.case.reading` (files and
YAML), :mod:`~fem.case.overrides` (key paths and ``--set``), :mod:`~fem.case.schema`
(the declared schema) with :mod:`~fem.case.fields` (value types) and
:mod:`~fem.case.ranges` (plausible ranges), :mod:`~fem.case.build` (schema -> dataclasses),
:mod:`~fem.case.checks` (keys against each other), :mod:`~fem.case.plausibility`
(warnings).
"""

from __future__ import annotations

import copy
import hashlib
from collections.abc import Sequence
from pathlib import Path

from fem.case.build import build_case
from fem.case.checks import check_case
from fem.case.model import (
    AXES,
    CELL_ROLES,
    COUPLINGS,
    DEFAULT_ACCELERATIONS,
    DEFAULT_CALIBRATION_HZ,
    DEFAULT_PROBES,
    ELEMENTS,
    FILE_ELEMENTS,
    METHODS,
    REFERENCES,
    SET_ROLES,
    SURFACES,
    BaseBlock,
    CalibrationSpec,
    Case,
    Damping,
    Geometry,
    HarmonicSpec,
    Material,
    MeshSpec,
    ModalSpec,
    OutputSpec,
    PointMass,
    SensorSpec,
    SetSelector,
    StaticSpec,
    Strip,
)
from fem.case.overrides import KEY_PATH, STEP, apply_override, join, lookup, steps_of
from fem.case.plausibility import case_warnings, response_warnings
from fem.case.reading import load_yaml, one_line, quoted, read_bytes, read_text
from fem.case.schema import TOP_KEYS, validate_case
from fem.errors import CaseError
from fem.units import shown

__all__ = [
    "AXES", "CELL_ROLES", "COUPLINGS", "DEFAULT_ACCELERATIONS", "DEFAULT_CALIBRATION_HZ",
    "DEFAULT_PROBES", "ELEMENTS", "FILE_ELEMENTS", "KEY_PATH", "METHODS", "REFERENCES",
    "SET_ROLES", "STEP", "SURFACES", "TOP_KEYS", "BaseBlock", "CalibrationSpec", "Case",
    "CaseError", "Damping", "Geometry", "HarmonicSpec", "Material", "MeshSpec", "ModalSpec",
    "OutputSpec", "PointMass", "SensorSpec", "SetSelector", "StaticSpec", "Strip",
    "apply_override", "case_hash", "case_warnings", "join", "load_case", "load_yaml",
    "lookup", "parse_case", "read_text", "response_warnings", "steps_of",
]  # fmt: skip


def load_case(path: str | Path, overrides: Sequence[str] = ()) -> Case:
    """Read, override and validate a YAML case file.

    ``overrides`` are ``KEY.PATH=VALUE`` strings (``mesh.size=0.5 mm``); the value is
    read as YAML and replaces (or creates) that key before validation.
    """
    source = str(path)
    data = load_yaml(read_text(path), quoted(source))
    if data is None:
        raise CaseError("", f"the case file {quoted(source)} is empty; start it with 'name:'.")
    _check_top_level(data, source)
    data = copy.deepcopy(data)
    for text in overrides:
        apply_override(data, text)
    return parse_case(data, source=source)


def parse_case(raw: dict, source: str = "<dict>") -> Case:
    """Validate a raw case mapping (as read from YAML) and convert it to SI dataclasses."""
    _check_top_level(raw, source)
    case = build_case(validate_case(raw), raw, source)
    check_case(case, raw)
    return case


def case_hash(path: str | Path, overrides: Sequence[str] = ()) -> str:
    """sha256 hex digest of the case file's bytes plus the overrides (in order)."""
    digest = hashlib.sha256(read_bytes(path))
    for text in overrides:
        digest.update(b"\0" + text.encode("utf-8", "surrogatepass"))
    return digest.hexdigest()


def _check_top_level(data: object, source: str) -> None:
    """The document must be a mapping."""
    if not isinstance(data, dict):
        raise CaseError(
            "",
            f"{one_line(source)}: the top level must be a mapping with keys such as name, "
            f"geometry, material and mesh, got {shown(data)}.",
        )
