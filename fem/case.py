"""Case files: read a YAML case, validate all of it, return frozen dataclasses in SI units.

A case file describes one sensor design and what to compute for it.  Its keys are a
contract (unknown keys are errors)::

    name: L-35                      # required; a file-name-safe string
    geometry:                       # required
      cantilever: {length: 35 mm, width: 20 mm, thickness: 0.5 mm}
      base: {length: 5 mm, width: 20 mm, height: 10 mm}    # optional; null = clamped root
    material: {youngs_modulus: 195 GPa, poisson_ratio: 0.27, density: 7969 kg/m^3}
    base_material: null             # optional; defaults to material
    point_mass:                     # optional; null = none
      mass: 5 g
      position: [30 mm, 0 mm, 0.25 mm]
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
      method: modal                 # modal | full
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

Quantities are strings with units or bare SI numbers (see :mod:`fem.units`).  An
optional key given as ``null`` takes its default.  Every error is a :class:`CaseError`
whose key is the dotted path of the offending value (``point_mass.position[2]``).
"""

from __future__ import annotations

import copy
import dataclasses
import difflib
import hashlib
import math
import re
from collections.abc import Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import yaml

from fem.errors import CaseError
from fem.units import G_ACCEL, parse_quantity, shown, to_mm

ELEMENTS = ("hex8", "hex8i", "hex20", "beam", "tet10")
FILE_ELEMENTS = ("hex8", "hex8i", "hex20", "tet10")
"""Elements a mesh file can hold (``mesh.file``); tet10 needs one."""
SET_ROLES = ("fixed", "coupling", "tip", "strip", "base")
"""The roles ``mesh.sets`` may name; strip and base select cells, the others nodes."""
CELL_ROLES = ("strip", "base")
COUPLINGS = ("distributing", "rigid")
SURFACES = ("top", "bottom", "all")
METHODS = ("modal", "full")
AXES = ("x", "y", "z")
DEFAULT_ACCELERATIONS = tuple(
    g * G_ACCEL for g in (0.1, 0.25, 0.5, 0.75, 1.0, 1.25, 1.5, 1.75, 2.0)
)
"""The paper's excitation levels (0.1 G to 2 G) in m/s^2."""
DEFAULT_PROBES: tuple[float | str, ...] = (1.0, 40.0, "mode_1")
DEFAULT_CALIBRATION_HZ = (10.0, 20.0, 30.0, 40.0)


# --------------------------------------------------------------------------- dataclasses


@dataclass(frozen=True)
class Strip:
    """The cantilever strip (m): root at x = 0, tip at x = length, mid-plane z = 0."""

    length: float
    width: float
    thickness: float


@dataclass(frozen=True)
class BaseBlock:
    """The clamping base (m): x in [-length, 0], top flush with the strip's top face."""

    length: float
    width: float
    height: float


@dataclass(frozen=True)
class Geometry:
    """Strip plus optional base (``None``: the strip's root face is clamped)."""

    cantilever: Strip
    base: BaseBlock | None


@dataclass(frozen=True)
class Material:
    """Isotropic linear elastic material: E (Pa), nu, rho (kg/m^3)."""

    youngs_modulus: float
    poisson_ratio: float
    density: float


@dataclass(frozen=True)
class PointMass:
    """The gyroscope: mass (kg) at ``position`` (m), coupled within ``pinball_radius``."""

    mass: float
    position: tuple[float, float, float]
    inertia: tuple[float, float, float] | None
    pinball_radius: float
    coupling: str
    surface: str


@dataclass(frozen=True)
class SetSelector:
    """One entry of ``mesh.sets``: a set name in the mesh file or a geometric selector.

    ``kind`` is ``'name'`` (``name``), ``'plane'`` (nodes with coordinate ``axis``
    (0, 1, 2) equal to ``value``), ``'box'`` (``box`` = (xmin, ymin, zmin, xmax, ymax,
    zmax); nodes inside, or cells whose centre is inside) or ``'point'`` (the node
    nearest ``point``). Lengths in m; ``tolerance`` None means 1e-5 of the model's
    bounding-box diagonal. ``key`` is the case key path and ``text`` the selector as
    written, both for messages.
    """

    key: str
    kind: str
    text: str
    name: str | None = None
    axis: int | None = None
    value: float | None = None
    box: tuple[float, float, float, float, float, float] | None = None
    point: tuple[float, float, float] | None = None
    tolerance: float | None = None


@dataclass(frozen=True)
class MeshSpec:
    """How to mesh: generated (``size`` etc. in m, all resolved) or read from ``file``.

    ``size_x``, ``size_y`` and ``base_size`` default to ``size``; with a ``file`` and no
    ``size`` all four are ``None``.  ``file`` is stored exactly as written (a relative
    path is relative to the case file's folder).  With a file, ``unit`` is the length of
    one file coordinate unit in m (0.001 for a file in mm) and ``sets`` pairs each role
    in :data:`SET_ROLES` with its selectors (united); ``dict(sets)`` is the mapping (a
    tuple keeps the case hashable).
    """

    element: str
    size: float | None
    size_x: float | None
    size_y: float | None
    thickness_layers: int
    base_size: float | None
    file: str | None
    unit: float = 1.0
    sets: tuple[tuple[str, tuple[SetSelector, ...]], ...] = ()


@dataclass(frozen=True)
class ModalSpec:
    """Number of modes and optional shift-invert shift (Hz)."""

    modes: int
    shift_hz: float | None


@dataclass(frozen=True)
class StaticSpec:
    """Static load case: base acceleration along the excitation axis (m/s^2)."""

    acceleration: float


@dataclass(frozen=True)
class Damping:
    """Damping model.

    ``kind`` is ``'ratio'`` (``ratio``: one float or a per-mode tuple), ``'structural'``
    (``structural``: loss factor eta) or ``'rayleigh'`` (``alpha`` in 1/s, ``beta`` in s;
    when fitted, ``ratio`` and ``fit_frequencies_hz`` record the fit and ``alpha``,
    ``beta`` are already computed from them).
    """

    kind: str
    ratio: float | tuple[float, ...] | None = None
    structural: float | None = None
    alpha: float | None = None
    beta: float | None = None
    fit_frequencies_hz: tuple[float, float] | None = None


@dataclass(frozen=True)
class HarmonicSpec:
    """Frequency sweep: range (Hz), levels (m/s^2), damping and probe points."""

    range_hz: tuple[float, float]
    points: int
    cluster: bool
    method: str
    direction: str
    accelerations: tuple[float, ...]
    damping: Damping
    probes: tuple[float | str, ...]


@dataclass(frozen=True)
class SensorSpec:
    """Gyroscope: sensitivity V/(rad/s), full-scale range rad/s, axis; band (Hz)."""

    gyro_sensitivity: float
    gyro_range: float
    axis: str
    band_hz: tuple[float, float]


@dataclass(frozen=True)
class CalibrationSpec:
    """Calibration points: frequencies (Hz) times acceleration levels (m/s^2)."""

    frequencies_hz: tuple[float, ...]
    accelerations: tuple[float, ...]


@dataclass(frozen=True)
class OutputSpec:
    """Which optional output files to write (``render``: PNG renderings of the first
    ``render_modes`` mode shapes, made when ``plots`` is on too)."""

    vtu: bool
    plots: bool
    render: bool = True
    render_modes: int = 3


@dataclass(frozen=True)
class Case:
    """A validated case, all in SI; ``raw`` is the mapping after overrides (for echoing)."""

    name: str
    geometry: Geometry
    material: Material
    base_material: Material
    point_mass: PointMass | None
    mesh: MeshSpec
    modal: ModalSpec
    static: StaticSpec
    harmonic: HarmonicSpec | None
    sensor: SensorSpec
    calibration: CalibrationSpec
    output: OutputSpec
    reference: str | None = None  # published results to compare with (fem.references)
    source: str = field(default="<dict>", compare=False)
    raw: dict = field(default_factory=dict, compare=False, repr=False)

    def to_dict(self) -> dict[str, Any]:
        """The parsed case (SI values) as plain dicts/tuples, without ``raw``."""
        return {
            f.name: dataclasses.asdict(v) if dataclasses.is_dataclass(v) else v
            for f in dataclasses.fields(self)
            if f.name != "raw"
            for v in [getattr(self, f.name)]
        }


# --------------------------------------------------------------------------- public API


def load_case(path: str | Path, overrides: Sequence[str] = ()) -> Case:
    """Read, override and validate a YAML case file.

    ``overrides`` are ``KEY.PATH=VALUE`` strings (``mesh.size=0.5 mm``); the value is
    read as YAML and replaces (or creates) that key before validation.
    """
    source = str(path)
    data = load_yaml(read_text(path), _quoted(source))
    if data is None:
        raise CaseError("", f"the case file {_quoted(source)} is empty; start it with 'name:'.")
    _check_top_level(data, source)
    data = copy.deepcopy(data)
    for text in overrides:
        apply_override(data, text)
    return parse_case(data, source=source)


def parse_case(raw: dict, source: str = "<dict>") -> Case:
    """Validate a raw case mapping (as read from YAML) and convert it to SI dataclasses."""
    _check_top_level(raw, source)
    m = _mapping(raw, "", TOP_KEYS, required=("name", "geometry", "material", "mesh"))
    name = _parse_name(m["name"])
    geometry = _parse_geometry(m["geometry"])
    material = _parse_material(m["material"], "material")
    base_material = material
    if m.get("base_material") is not None:
        base_material = _parse_material(m["base_material"], "base_material")
    modal = _parse_modal(m.get("modal"))
    harmonic = _parse_harmonic(m.get("harmonic"), modal)
    return Case(
        name=name,
        geometry=geometry,
        material=material,
        base_material=base_material,
        point_mass=_parse_point_mass(m.get("point_mass"), geometry.cantilever),
        mesh=_parse_mesh(m["mesh"]),
        modal=modal,
        static=_parse_static(m.get("static")),
        harmonic=harmonic,
        sensor=_parse_sensor(m.get("sensor")),
        calibration=_parse_calibration(m.get("calibration"), harmonic),
        output=_parse_output(m.get("output")),
        reference=_parse_reference(m.get("reference")),
        source=source,
        raw=copy.deepcopy(raw),
    )


def case_hash(path: str | Path, overrides: Sequence[str] = ()) -> str:
    """sha256 hex digest of the case file's bytes plus the overrides (in order)."""
    digest = hashlib.sha256(_read_bytes(path))
    for text in overrides:
        digest.update(b"\0" + text.encode("utf-8", "surrogatepass"))
    return digest.hexdigest()


# --------------------------------------------------------------------------- YAML


class _CaseLoader(yaml.SafeLoader):
    """SafeLoader that reads ``1e-9`` as a float (YAML 1.2) and rejects duplicate keys."""

    def construct_mapping(self, node: yaml.MappingNode, deep: bool = False) -> dict:
        seen: set = set()
        for key_node, _ in node.value:
            if key_node.tag == "tag:yaml.org,2002:merge":
                continue
            key = self.construct_object(key_node, deep=deep)
            try:
                duplicate = key in seen
                seen.add(key)
            except TypeError:  # unhashable; the base class reports it
                continue
            if duplicate:
                raise yaml.constructor.ConstructorError(
                    None, None, f"the key {shown(key)} appears twice", key_node.start_mark
                )
        return super().construct_mapping(node, deep=deep)


_CaseLoader.add_implicit_resolver(
    "tag:yaml.org,2002:float",
    re.compile(r"^[-+]?(?:[0-9][0-9_]*(?:\.[0-9_]*)?|\.[0-9_]+)[eE][-+]?[0-9]+$"),
    list("-+0123456789."),
)


def _read_bytes(path: str | Path) -> bytes:
    """File bytes, or a CaseError saying why the file cannot be read."""
    try:
        return Path(path).read_bytes()
    except FileNotFoundError:
        reason = "no such file"
    except IsADirectoryError:
        reason = "it is a directory"
    except PermissionError:
        reason = "permission denied"
    except OSError as err:
        reason = _one_line(err.strerror or type(err).__name__)
    raise CaseError("", f"cannot read the case file {_quoted(path)} ({reason}); check the path.")


def read_text(path: str | Path) -> str:
    """File text as UTF-8."""
    try:
        return _read_bytes(path).decode("utf-8")
    except UnicodeDecodeError:
        raise CaseError(
            "", f"the case file {_quoted(path)} is not UTF-8 text; save it as UTF-8."
        ) from None


def load_yaml(text: str, source: str, key: str = "") -> Any:
    """Parse YAML text; syntax errors become one-sentence CaseErrors naming the line."""
    try:
        return yaml.load(text, Loader=_CaseLoader)  # a SafeLoader subclass: no code runs
    except yaml.MarkedYAMLError as err:
        mark = err.problem_mark or err.context_mark
        where = f" line {mark.line + 1}, column {mark.column + 1}" if mark else ""
        problem = _one_line(err.problem or err.context or "invalid YAML")
        raise CaseError(key, f"{source}{where}: {problem}; fix the YAML syntax there.") from None
    except yaml.YAMLError as err:
        raise CaseError(
            key, f"{source}: invalid YAML ({_one_line(str(err))}); fix the syntax."
        ) from None


def _quoted(path: str | Path) -> str:
    """A file name quoted for a message, in full (control characters escaped)."""
    return repr(str(path))


def _one_line(text: str) -> str:
    """Collapse whitespace (including newlines) so a message stays on one line."""
    return " ".join(str(text).split())


# --------------------------------------------------------------------------- overrides

_OVERRIDE_PATH = re.compile(
    r"[A-Za-z_][A-Za-z0-9_]*(?:\[\d+\])*(?:\.[A-Za-z_][A-Za-z0-9_]*(?:\[\d+\])*)*"
)
_STEP = re.compile(r"([A-Za-z_][A-Za-z0-9_]*)|\[(\d+)\]")


def apply_override(data: dict, text: str) -> None:
    """Apply one ``KEY.PATH=VALUE`` override to ``data`` in place."""
    path, sep, value_text = str(text).partition("=")
    path = path.strip()
    if not sep or not _OVERRIDE_PATH.fullmatch(path):
        raise CaseError(
            "",
            f"override {shown(text)} is malformed; write it as KEY.PATH=VALUE, "
            "such as 'mesh.size=0.5 mm'.",
        )
    value = load_yaml(value_text, f"the value of override {shown(text)}", key=path)
    steps: list[str | int] = [name if name else int(index) for name, index in _STEP.findall(path)]
    container: Any = data
    walked = ""
    for i, step in enumerate(steps):
        last = i == len(steps) - 1
        if isinstance(step, str):
            if not isinstance(container, dict):
                raise CaseError(
                    walked,
                    f"override {shown(text)} needs a mapping here, "
                    f"but the case has {shown(container)}.",
                )
            if last:
                container[step] = value
                return
            if container.get(step) is None and not isinstance(steps[i + 1], int):
                container[step] = {}
        else:
            if not isinstance(container, list) or step >= len(container):
                found = (
                    f"only {len(container)} items"
                    if isinstance(container, list)
                    else shown(container)
                )
                raise CaseError(
                    walked,
                    f"override {shown(text)} refers to item [{step}], "
                    f"but the case has {found} here.",
                )
            if last:
                container[step] = value
                return
        walked = _join(walked, step)
        container = container.get(step) if isinstance(container, dict) else container[step]


# --------------------------------------------------------------------------- helpers

TOP_KEYS = (
    "name",
    "geometry",
    "material",
    "base_material",
    "point_mass",
    "mesh",
    "modal",
    "static",
    "harmonic",
    "sensor",
    "calibration",
    "output",
    "reference",
)
_IDENT = re.compile(r"[A-Za-z_][A-Za-z0-9_]*")
_NAME = re.compile(r"[A-Za-z0-9][A-Za-z0-9._+-]{0,99}")
_MODE_REF = re.compile(r"mode_(\d+)")


def _join(parent: str, child: Any) -> str:
    """Dotted key path: ``_join('a', 'b') == 'a.b'``, ``_join('a', 2) == 'a[2]'``."""
    if isinstance(child, int) and not isinstance(child, bool):
        return f"{parent}[{child}]"
    name = child if isinstance(child, str) and _IDENT.fullmatch(child) else shown(child)
    return f"{parent}.{name}" if parent else name


def _check_top_level(data: Any, source: str) -> None:
    """The document must be a mapping."""
    if not isinstance(data, dict):
        raise CaseError(
            "",
            f"{_one_line(source)}: the top level must be a mapping with keys such as name, "
            f"geometry, material and mesh, got {shown(data)}.",
        )


def _mapping(value: Any, key: str, allowed: Sequence[str], required: Sequence[str] = ()) -> dict:
    """Check that ``value`` is a mapping with only ``allowed`` keys and all ``required``."""
    if not isinstance(value, dict):
        raise CaseError(
            key, f"expected a mapping with keys {', '.join(allowed)}, got {shown(value)}."
        )
    for name in value:
        if not isinstance(name, str) or name not in allowed:
            close = difflib.get_close_matches(str(name), allowed, n=1)
            hint = f" (did you mean {close[0]!r}?)" if close else ""
            shown_name = name if isinstance(name, str) else shown(name)
            raise CaseError(
                _join(key, shown_name), f"unknown key{hint}; allowed here: {', '.join(allowed)}."
            )
    for name in required:
        if name not in value:
            where = key or "the top level"
            raise CaseError(_join(key, name), f"required key is missing; add it to {where}.")
    return value


def _optional_mapping(value: Any, key: str, allowed: Sequence[str]) -> dict:
    """Like :func:`_mapping`, but ``None`` (omitted or null) gives an empty mapping."""
    return {} if value is None else _mapping(value, key, allowed)


def _list(value: Any, key: str, what: str, length: int | None = None) -> list:
    """Check that ``value`` is a list (of exactly ``length`` items, else non-empty)."""
    count = f"{length} " if length else ""
    if not isinstance(value, list):
        raise CaseError(key, f"expected a list of {count}{what}, got {shown(value)}.")
    if length is not None and len(value) != length:
        raise CaseError(key, f"expected a list of exactly {length} {what}, got {len(value)} items.")
    if not value:
        raise CaseError(key, f"expected a non-empty list of {what}, got an empty list.")
    return value


def _positive(value: Any, key: str, dimension: str) -> float:
    """A quantity > 0, in SI."""
    x = parse_quantity(value, dimension, key)
    if x <= 0:
        raise CaseError(key, f"must be greater than zero, got {shown(value)}.")
    return x


def _non_negative(value: Any, key: str, dimension: str) -> float:
    """A quantity >= 0, in SI."""
    x = parse_quantity(value, dimension, key)
    if x < 0:
        raise CaseError(key, f"must be zero or more, got {shown(value)}.")
    return x


def _ratio(value: Any, key: str) -> float:
    """A damping ratio in [0, 1)."""
    x = parse_quantity(value, "dimensionless", key)
    if not 0 <= x < 1:
        raise CaseError(
            key,
            f"a damping ratio must be at least 0 and below 1 (0.02 is 2 %), got {shown(value)}.",
        )
    return x


def _int(value: Any, key: str, minimum: int) -> int:
    """A whole number >= ``minimum`` (booleans and floats are rejected)."""
    if isinstance(value, bool) or not isinstance(value, int):
        raise CaseError(key, f"expected a whole number of at least {minimum}, got {shown(value)}.")
    if value < minimum:
        raise CaseError(key, f"must be at least {minimum}, got {shown(value)}.")
    return value


def _bool(value: Any, key: str, default: bool) -> bool:
    """``true``/``false`` (``None`` gives the default)."""
    if value is None:
        return default
    if not isinstance(value, bool):
        raise CaseError(key, f"expected true or false, got {shown(value)}.")
    return value


def _choice(value: Any, key: str, choices: Sequence[str], default: str | None = None) -> str:
    """One of ``choices`` (``None`` gives the default, if there is one)."""
    if value is None and default is not None:
        return default
    if not isinstance(value, str) or value not in choices:
        raise CaseError(key, f"expected one of {', '.join(choices)}, got {shown(value)}.")
    return value


def _frequency_pair(value: Any, key: str, positive: bool = False) -> tuple[float, float]:
    """Two frequencies ``lo < hi`` in Hz (both >= 0, or > 0 if ``positive``)."""
    items = _list(value, key, "frequencies such as [0 Hz, 300 Hz]", length=2)
    check = _positive if positive else _non_negative
    lo, hi = (check(v, _join(key, i), "frequency") for i, v in enumerate(items))
    if lo >= hi:
        raise CaseError(
            key,
            f"the first frequency must be below the second, got [{shown(items[0])}, "
            f"{shown(items[1])}].",
        )
    return lo, hi


def _accelerations(value: Any, key: str) -> tuple[float, ...]:
    """A non-empty list of accelerations > 0, in m/s^2."""
    items = _list(value, key, "accelerations such as [0.1 G, 1 G]")
    return tuple(_positive(v, _join(key, i), "acceleration") for i, v in enumerate(items))


# --------------------------------------------------------------------------- sections


def _parse_name(value: Any) -> str:
    """The case name, safe to use as a directory name."""
    if not isinstance(value, str) or not _NAME.fullmatch(value):
        raise CaseError(
            "name",
            "expected a short name made of letters, digits and . _ + - (such as 'L-35'), "
            f"got {shown(value)}.",
        )
    return value


def _parse_reference(value: Any) -> str | None:
    """reference: the name of registered published results (bridge until the schema)."""
    from fem.references import REFERENCES

    if value is None or value in REFERENCES:
        return value
    raise CaseError(
        "reference", f"expected one of {', '.join(REFERENCES)} (or no key), got {shown(value)}."
    )


def _parse_geometry(value: Any) -> Geometry:
    """geometry.cantilever and optional geometry.base."""
    m = _mapping(value, "geometry", ("cantilever", "base"), required=("cantilever",))
    key = "geometry.cantilever"
    c = _mapping(
        m["cantilever"],
        key,
        ("length", "width", "thickness"),
        required=("length", "width", "thickness"),
    )
    strip = Strip(**{n: _positive(c[n], _join(key, n), "length") for n in c})
    if m.get("base") is None:
        return Geometry(strip, None)
    key = "geometry.base"
    b = _mapping(
        m["base"], key, ("length", "width", "height"), required=("length", "width", "height")
    )
    base = BaseBlock(**{n: _positive(b[n], _join(key, n), "length") for n in b})
    if base.width < strip.width:
        raise CaseError(
            "geometry.base.width",
            f"must be at least the cantilever width ({to_mm(strip.width):g} mm), "
            f"got {shown(b['width'])}.",
        )
    if base.height < strip.thickness:
        raise CaseError(
            "geometry.base.height",
            f"must be at least the cantilever thickness ({to_mm(strip.thickness):g} mm), "
            f"got {shown(b['height'])}.",
        )
    return Geometry(strip, base)


def _parse_material(value: Any, key: str) -> Material:
    """material / base_material."""
    names = ("youngs_modulus", "poisson_ratio", "density")
    m = _mapping(value, key, names, required=names)
    youngs = _positive(m["youngs_modulus"], _join(key, "youngs_modulus"), "pressure")
    nu = parse_quantity(m["poisson_ratio"], "dimensionless", _join(key, "poisson_ratio"))
    if not -1 < nu < 0.5:
        raise CaseError(
            _join(key, "poisson_ratio"),
            f"must lie strictly between -1 and 0.5, got {shown(m['poisson_ratio'])}.",
        )
    density = _positive(m["density"], _join(key, "density"), "density")
    return Material(youngs_modulus=youngs, poisson_ratio=nu, density=density)


def _parse_point_mass(value: Any, strip: Strip) -> PointMass | None:
    """point_mass (``None`` if omitted or null)."""
    if value is None:
        return None
    key = "point_mass"
    names = ("mass", "position", "inertia", "pinball_radius", "coupling", "surface")
    m = _mapping(value, key, names, required=("mass", "position", "pinball_radius"))
    pkey = _join(key, "position")
    items = _list(m["position"], pkey, "lengths [x, y, z]", length=3)
    x, y, z = (parse_quantity(v, "length", _join(pkey, i)) for i, v in enumerate(items))
    tol = 1e-9 * strip.length
    if not -tol <= x <= strip.length + tol:
        raise CaseError(
            _join(pkey, 0),
            f"x = {to_mm(x):g} mm lies off the strip, which runs from x = 0 to "
            f"x = {to_mm(strip.length):g} mm (geometry.cantilever.length); move it onto the strip.",
        )
    if abs(y) > strip.width / 2 + tol:
        raise CaseError(
            _join(pkey, 1),
            f"y = {to_mm(y):g} mm lies off the strip, which spans |y| <= "
            f"{to_mm(strip.width / 2):g} mm (half of geometry.cantilever.width); move it inwards.",
        )
    inertia = None
    if m.get("inertia") is not None:
        ikey = _join(key, "inertia")
        vals = _list(m["inertia"], ikey, "moments of inertia [Ixx, Iyy, Izz]", length=3)
        ixx, iyy, izz = (_non_negative(v, _join(ikey, i), "inertia") for i, v in enumerate(vals))
        inertia = (ixx, iyy, izz)
    return PointMass(
        mass=_positive(m["mass"], _join(key, "mass"), "mass"),
        position=(x, y, z),
        inertia=inertia,
        pinball_radius=_positive(m["pinball_radius"], _join(key, "pinball_radius"), "length"),
        coupling=_choice(m.get("coupling"), _join(key, "coupling"), COUPLINGS, "distributing"),
        surface=_choice(m.get("surface"), _join(key, "surface"), SURFACES, "top"),
    )


def _parse_mesh(value: Any) -> MeshSpec:
    """mesh: element plus either a size (generated mesh) or a file."""
    key = "mesh"
    names = (
        "element", "size", "size_x", "size_y", "thickness_layers", "base_size", "file",
        "unit", "sets",
    )  # fmt: skip
    m = _mapping(value, key, names, required=("element",))
    element = _choice(m["element"], _join(key, "element"), ELEMENTS)
    file = m.get("file")
    if file is not None and (not isinstance(file, str) or not file.strip()):
        raise CaseError(
            "mesh.file", f"expected a mesh file path such as 'meshes/L35.msh', got {shown(file)}."
        )
    unit: float = 1.0
    sets: tuple[tuple[str, tuple[SetSelector, ...]], ...] = ()
    if file is None:
        for name in ("unit", "sets"):
            if m.get(name) is not None:
                raise CaseError(
                    _join(key, name),
                    "applies to a mesh file only; give mesh.file too, or remove "
                    f"mesh.{name} (the generated mesh is in metres and has its own sets).",
                )
        if element == "tet10":
            raise CaseError(
                "mesh.element",
                "tet10 needs a tetrahedral mesh file (mesh.file); the generated sensor mesh "
                "is hexahedral: use hex20 or hex8i, or give mesh.file.",
            )
    elif element in FILE_ELEMENTS:
        unit = _parse_mesh_unit(m.get("unit"))
        if m.get("sets") is None:
            raise CaseError(
                "mesh.sets",
                "required with mesh.file; name at least the fixed nodes and the tip, such as "
                "{fixed: FIXED, tip: {point: [35 mm, 0 mm, 0.25 mm]}}.",
            )
        sets = tuple(_parse_sets(m["sets"], "mesh.sets").items())
    size = None
    if m.get("size") is not None:
        size = _positive(m["size"], "mesh.size", "length")
    elif file is None:
        raise CaseError(
            "mesh.size",
            "required key is missing; give a target element size such as '1 mm', "
            "or a mesh file as mesh.file.",
        )

    def sized(name: str) -> float | None:
        if m.get(name) is None:
            return size
        return _positive(m[name], _join(key, name), "length")

    layers = m.get("thickness_layers")
    return MeshSpec(
        element=element,
        size=size,
        size_x=sized("size_x"),
        size_y=sized("size_y"),
        thickness_layers=1 if layers is None else _int(layers, "mesh.thickness_layers", 1),
        base_size=sized("base_size"),
        file=file,
        unit=unit,
        sets=sets,
    )


_PLANE = re.compile(r"\s*([xyzXYZ])\s*=\s*(\S.*?)\s*")
_NUMBER = re.compile(r"\s*[-+]?\s*(\d|\.\d)")


def _parse_mesh_unit(value: Any) -> float:
    """mesh.unit: the length of one file coordinate unit (``mm``, ``1 mm``), in m."""
    if value is None:
        return 1.0
    text = value if not isinstance(value, str) or _NUMBER.match(value) else f"1 {value}"
    return _positive(text, "mesh.unit", "length")


def _parse_sets(value: Any, key: str) -> dict[str, tuple[SetSelector, ...]]:
    """mesh.sets: role -> a set name, a selector mapping, or a list of them (united)."""
    m = _mapping(value, key, SET_ROLES, required=("fixed", "tip"))
    out: dict[str, tuple[SetSelector, ...]] = {}
    for role in SET_ROLES:
        v = m.get(role)
        rkey = _join(key, role)
        if v is None:
            if role in ("fixed", "tip"):
                raise CaseError(rkey, "must name a set or give a selector, got null.")
            continue
        if isinstance(v, list):
            items = _list(v, rkey, "set names or selectors")
            out[role] = tuple(_parse_selector(x, _join(rkey, i), role) for i, x in enumerate(items))
        else:
            out[role] = (_parse_selector(v, rkey, role),)
    return out


def _parse_selector(value: Any, key: str, role: str) -> SetSelector:
    """A set name (string; an integer is a gmsh physical tag) or {plane|box|point: ...}."""
    example = (
        "a cell set name such as STRIP or {box: [xmin, ymin, zmin, xmax, ymax, zmax]}"
        if role in CELL_ROLES
        else "a set name such as FIXED, {plane: 'x = 0'}, {box: [...]} or {point: [x, y, z]}"
    )
    if isinstance(value, int) and not isinstance(value, bool):
        value = str(value)
    if isinstance(value, str):
        if not value.strip():
            raise CaseError(key, f"expected {example}, got an empty string.")
        return SetSelector(key=key, kind="name", text=repr(value), name=value)
    if not isinstance(value, dict):
        raise CaseError(key, f"expected {example}, got {shown(value)}.")
    m = _mapping(value, key, ("plane", "box", "point", "tolerance"))
    kinds = [k for k in ("plane", "box", "point") if m.get(k) is not None]
    if len(kinds) != 1:
        raise CaseError(
            key,
            f"give exactly one of plane, box or point, got {', '.join(kinds) or 'none'}.",
        )
    kind = kinds[0]
    skey = _join(key, kind)
    if role in CELL_ROLES and kind != "box":
        raise CaseError(
            skey,
            f"mesh.sets.{role} selects cells, and a {kind} selects nodes; give {example}.",
        )
    tol = m.get("tolerance")
    tolerance = None if tol is None else _positive(tol, _join(key, "tolerance"), "length")
    raw = m[kind]
    if kind == "plane":
        match = _PLANE.fullmatch(raw) if isinstance(raw, str) else None
        if match is None:
            raise CaseError(
                skey, f"expected a plane such as 'x = 0' or 'z = -9.75 mm', got {shown(raw)}."
            )
        axis = "xyz".index(match.group(1).lower())
        rhs = match.group(2)
        try:  # a plain zero needs no unit ('x = 0'); any other number does
            coordinate = 0.0 if float(rhs) == 0.0 else parse_quantity(rhs, "length", skey)
        except ValueError:
            coordinate = parse_quantity(rhs, "length", skey)
        return SetSelector(
            key=key, kind="plane", text=f"{{plane: {shown(raw)}}}", axis=axis,
            value=coordinate, tolerance=tolerance,
        )  # fmt: skip
    n = 6 if kind == "box" else 3
    what = "lengths [xmin, ymin, zmin, xmax, ymax, zmax]" if n == 6 else "lengths [x, y, z]"
    items = _list(raw, skey, what, length=n)
    values = tuple(parse_quantity(x, "length", _join(skey, i)) for i, x in enumerate(items))
    text = f"{{{kind}: [{', '.join(str(x) for x in items)}]}}"
    if kind == "point":
        return SetSelector(key=key, kind="point", text=text, point=values, tolerance=tolerance)
    for d in range(3):
        if values[d] > values[d + 3]:
            raise CaseError(
                skey,
                f"the {'xyz'[d]} range of the box runs backwards ({shown(items[d])} > "
                f"{shown(items[d + 3])}); give [xmin, ymin, zmin, xmax, ymax, zmax].",
            )
    return SetSelector(key=key, kind="box", text=text, box=values, tolerance=tolerance)


def _parse_modal(value: Any) -> ModalSpec:
    """modal (defaults: 6 modes, no shift)."""
    m = _optional_mapping(value, "modal", ("modes", "shift"))
    modes = 6 if m.get("modes") is None else _int(m["modes"], "modal.modes", 1)
    shift = m.get("shift")
    return ModalSpec(
        modes=modes,
        shift_hz=None if shift is None else _non_negative(shift, "modal.shift", "frequency"),
    )


def _parse_static(value: Any) -> StaticSpec:
    """static (default: 1 G)."""
    m = _optional_mapping(value, "static", ("acceleration",))
    acc = m.get("acceleration")
    return StaticSpec(
        G_ACCEL if acc is None else _positive(acc, "static.acceleration", "acceleration")
    )


def _parse_harmonic(value: Any, modal: ModalSpec) -> HarmonicSpec | None:
    """harmonic (``None`` if omitted or null); range and damping are required."""
    if value is None:
        return None
    key = "harmonic"
    names = (
        "range",
        "points",
        "cluster",
        "method",
        "direction",
        "accelerations",
        "damping",
        "probes",
    )
    m = _mapping(value, key, names, required=("range", "damping"))
    method = _choice(m.get("method"), "harmonic.method", METHODS, "modal")
    points = m.get("points")
    acc = m.get("accelerations")
    probes = m.get("probes")
    return HarmonicSpec(
        range_hz=_frequency_pair(m["range"], "harmonic.range"),
        points=301 if points is None else _int(points, "harmonic.points", 2),
        cluster=_bool(m.get("cluster"), "harmonic.cluster", True),
        method=method,
        direction=_choice(m.get("direction"), "harmonic.direction", AXES, "z"),
        accelerations=(
            DEFAULT_ACCELERATIONS if acc is None else _accelerations(acc, "harmonic.accelerations")
        ),
        damping=_parse_damping(m["damping"], "harmonic.damping", modal.modes, method),
        probes=DEFAULT_PROBES if probes is None else _parse_probes(probes, modal.modes),
    )


def _parse_damping(value: Any, key: str, modes: int, method: str) -> Damping:
    """Exactly one of ratio, structural or rayleigh."""
    kinds = ("ratio", "structural", "rayleigh")
    m = _mapping(value, key, kinds)
    given = [k for k in kinds if m.get(k) is not None]
    if len(given) != 1:
        raise CaseError(
            key,
            "give exactly one of ratio, structural or rayleigh (such as {ratio: 0.02}), "
            f"got {', '.join(given) or 'none'}.",
        )
    kind = given[0]
    sub = _join(key, kind)
    if kind == "structural":
        return Damping("structural", structural=_non_negative(m[kind], sub, "dimensionless"))
    if kind == "rayleigh":
        return _parse_rayleigh(m[kind], sub)
    if not isinstance(m[kind], list):
        return Damping("ratio", ratio=_ratio(m[kind], sub))
    items = _list(m[kind], sub, "damping ratios, one per mode")
    if len(items) != modes:
        raise CaseError(
            sub,
            f"gives {len(items)} per-mode ratios but modal.modes is {modes}; "
            "give one ratio per mode.",
        )
    if method != "modal":
        raise CaseError(
            sub, "per-mode damping ratios need harmonic.method: modal; give one ratio instead."
        )
    return Damping("ratio", ratio=tuple(_ratio(v, _join(sub, i)) for i, v in enumerate(items)))


def _parse_rayleigh(value: Any, key: str) -> Damping:
    """Rayleigh damping, given as alpha/beta or fitted to a ratio at two frequencies."""
    m = _mapping(value, key, ("alpha", "beta", "ratio", "frequencies"))
    given = {k for k, v in m.items() if v is not None}
    if given & {"ratio", "frequencies"}:
        if given & {"alpha", "beta"}:
            raise CaseError(key, "give either alpha and beta, or ratio and frequencies, not both.")
        for name in ("ratio", "frequencies"):
            if name not in given:
                raise CaseError(
                    _join(key, name), "is required with a fitted Rayleigh damping; add it."
                )
        zeta = _ratio(m["ratio"], _join(key, "ratio"))
        f1, f2 = _frequency_pair(m["frequencies"], _join(key, "frequencies"), positive=True)
        w1, w2 = 2 * math.pi * f1, 2 * math.pi * f2
        return Damping(
            "rayleigh",
            ratio=zeta,
            alpha=2 * zeta * w1 * w2 / (w1 + w2),
            beta=2 * zeta / (w1 + w2),
            fit_frequencies_hz=(f1, f2),
        )
    if not given:
        raise CaseError(
            key,
            "give alpha (1/s) and beta (s), or ratio and frequencies such as "
            "{ratio: 0.02, frequencies: [10 Hz, 200 Hz]}.",
        )
    alpha = _non_negative(m["alpha"], _join(key, "alpha"), "rate") if "alpha" in given else 0.0
    beta = _non_negative(m["beta"], _join(key, "beta"), "time") if "beta" in given else 0.0
    return Damping("rayleigh", alpha=alpha, beta=beta)


def _parse_probes(value: Any, modes: int) -> tuple[float | str, ...]:
    """Probe points: frequencies (Hz) or 'mode_N' references."""
    key = "harmonic.probes"
    items = _list(value, key, "frequencies or mode references such as [40 Hz, mode_1]")
    probes: list[float | str] = []
    for i, item in enumerate(items):
        ikey = _join(key, i)
        if isinstance(item, str) and item.strip().startswith("mode"):
            match = _MODE_REF.fullmatch(item.strip())
            number = int(match.group(1)) if match else 0
            if not 1 <= number <= modes:
                raise CaseError(
                    ikey,
                    f"expected a mode reference mode_1 to mode_{modes} (modal.modes is "
                    f"{modes}), got {shown(item)}.",
                )
            probes.append(f"mode_{number}")
        else:
            probes.append(_non_negative(item, ikey, "frequency"))
    return tuple(probes)


def _parse_sensor(value: Any) -> SensorSpec:
    """sensor (defaults: MPU9250, 5 mV/(deg/s), +/-250 deg/s, axis y, band 0.1-40 Hz)."""
    m = _optional_mapping(value, "sensor", ("gyroscope", "band"))
    key = "sensor.gyroscope"
    g = _optional_mapping(m.get("gyroscope"), key, ("sensitivity", "range", "axis"))
    sens = g.get("sensitivity")
    sens = "5 mV/(deg/s)" if sens is None else sens
    rng = g.get("range")
    rng = "250 deg/s" if rng is None else rng
    band = m.get("band")
    return SensorSpec(
        gyro_sensitivity=_positive(sens, _join(key, "sensitivity"), "gyro_sensitivity"),
        gyro_range=_positive(rng, _join(key, "range"), "angular_velocity"),
        axis=_choice(g.get("axis"), _join(key, "axis"), AXES, "y"),
        band_hz=(0.1, 40.0) if band is None else _frequency_pair(band, "sensor.band"),
    )


def _parse_calibration(value: Any, harmonic: HarmonicSpec | None) -> CalibrationSpec:
    """calibration (defaults: 10-40 Hz and the harmonic levels)."""
    m = _optional_mapping(value, "calibration", ("frequencies", "accelerations"))
    freqs = DEFAULT_CALIBRATION_HZ
    if m.get("frequencies") is not None:
        key = "calibration.frequencies"
        items = _list(m["frequencies"], key, "frequencies such as [10 Hz, 20 Hz]")
        freqs = tuple(_positive(v, _join(key, i), "frequency") for i, v in enumerate(items))
    acc = harmonic.accelerations if harmonic else DEFAULT_ACCELERATIONS
    if m.get("accelerations") is not None:
        acc = _accelerations(m["accelerations"], "calibration.accelerations")
    return CalibrationSpec(frequencies_hz=freqs, accelerations=acc)


def _parse_output(value: Any) -> OutputSpec:
    """output (defaults: everything on)."""
    m = _optional_mapping(value, "output", ("vtu", "plots", "render", "render_modes"))
    modes = m.get("render_modes")
    return OutputSpec(
        vtu=_bool(m.get("vtu"), "output.vtu", True),
        plots=_bool(m.get("plots"), "output.plots", True),
        render=_bool(m.get("render"), "output.render", True),
        render_modes=3 if modes is None else _int(modes, "output.render_modes", 1),
    )
