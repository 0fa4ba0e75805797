"""The case schema: pydantic models of the case file, one per section, as the user writes it.

Every key of a case file is a field here, with its type (:mod:`fem.case.fields`: the unit
it takes and its plausible range) and its default.  The models refuse unknown keys (with
a "did you mean" and the allowed keys), report missing required ones, and treat an
optional key given as ``null`` as omitted.  :func:`validate_case` returns the validated
:class:`CaseFile` or raises one :class:`~fem.errors.CaseError` whose key is the dotted
path the user wrote (``point_mass.position[2]``); :mod:`fem.case.build` turns the result
into the frozen dataclasses the rest of jerkfem reads, and :mod:`fem.case.checks` checks
what relates one key to another.
"""

from __future__ import annotations

import difflib
import math
import re
from typing import Any, ClassVar

from pydantic import BaseModel, ConfigDict, Field, ValidationError, model_validator
from pydantic_core import PydanticCustomError

from fem.case.fields import (
    ERROR_TYPE,
    Checked,
    Choice,
    Count,
    Flag,
    FrequencyPair,
    PositiveFrequencyPair,
    Quantity,
    QuantityList,
    Text,
    damping_ratio,
    fail,
    items_of,
    quantity_value,
    sub_key,
)
from fem.case.model import (
    AXES,
    CELL_ROLES,
    COUPLINGS,
    DEFAULT_ACCELERATIONS,
    DEFAULT_CALIBRATION_HZ,
    DEFAULT_PROBES,
    ELEMENTS,
    METHODS,
    REFERENCES,
    SET_ROLES,
    SURFACES,
    AboveSurface,
    FromTip,
    SetSelector,
)
from fem.case.overrides import join, steps_of
from fem.constants import STANDARD_GRAVITY
from fem.errors import CaseError
from fem.experiment.plan import PAPER_FREQUENCIES_HZ, PAPER_LEVELS
from fem.materials import MATERIALS, unknown_material
from fem.transient.examples import EXAMPLE_PREFIX, EXAMPLES
from fem.transient.presets import ACCELEROMETER_PRESETS, GYRO_PRESETS
from fem.units import shown, ureg

_NAME = re.compile(r"[A-Za-z0-9][A-Za-z0-9._+-]{0,99}")
_MODE_REF = re.compile(r"mode_(\d+)")
_PLANE = re.compile(r"\s*([xyzXYZ])\s*=\s*(\S.*?)\s*")
_NUMBER = re.compile(r"\s*[-+]?\s*(\d|\.\d)")

Length = Quantity("length", "length", "positive")
Frequency = Quantity("frequency", "frequency", "non_negative")
Accelerations = QuantityList(
    "acceleration", "acceleration", "accelerations such as [0.1 G, 1 G]", "positive"
)


class Section(BaseModel):
    """A mapping of the case file: only its declared keys; ``null`` means "omitted"."""

    model_config = ConfigDict(extra="forbid", frozen=True)

    @model_validator(mode="before")
    @classmethod
    def _as_mapping(cls, data: Any) -> Any:
        allowed = tuple(cls.model_fields)
        if not isinstance(data, dict):
            fail(f"expected a mapping with keys {', '.join(allowed)}, got {shown(data)}.")
        for name in data:
            if not isinstance(name, str) or name not in allowed:
                close = difflib.get_close_matches(str(name), allowed, n=1)
                hint = f" (did you mean {close[0]!r}?)" if close else ""
                fail(
                    f"unknown key{hint}; allowed here: {', '.join(allowed)}.",
                    join("", name if isinstance(name, str) else shown(name)),
                )
        for name, info in cls.model_fields.items():
            if info.is_required() and name not in data:
                where = cls.where or "the top level"
                fail(f"required key is missing; add it to {where}.", name)
        return {k: v for k, v in data.items() if v is not None or cls.model_fields[k].is_required()}

    where: ClassVar[str] = ""
    """The section's key path, for "add it to ..." (set on each section)."""


# --------------------------------------------------------------------------- geometry


class Cantilever(Section):
    where: ClassVar[str] = "geometry.cantilever"
    length: Length
    width: Length
    thickness: Length


class Base(Section):
    where: ClassVar[str] = "geometry.base"
    length: Length
    width: Length
    height: Length


class GeometrySection(Section):
    where: ClassVar[str] = "geometry"
    cantilever: Cantilever
    base: Base | None = None


def _poisson_ratio(value: Any) -> float:
    x = quantity_value(value, "dimensionless", None)
    if not -1 < x < 0.5:
        fail(f"must lie strictly between -1 and 0.5, got {shown(value)}.")
    return x


def _material_name(value: Any) -> str:
    if not isinstance(value, str) or value not in MATERIALS:
        fail(unknown_material(value if isinstance(value, str) else shown(value)))
    return value


class MaterialSection(Section):
    """A material: a name of :data:`fem.materials.MATERIALS` (``stainless-304``), its
    values (E, nu, rho and optionally the yield strength), or a name with values that
    replace the named material's, field by field."""

    where: ClassVar[str] = "material"
    name: Checked(_material_name, str) | None = None
    youngs_modulus: Quantity("pressure", "youngs_modulus", "positive") | None = None
    poisson_ratio: Checked(_poisson_ratio, float) | None = None
    density: Quantity("density", "density", "positive") | None = None
    yield_strength: Quantity("pressure", None, "positive") | None = None

    @model_validator(mode="before")
    @classmethod
    def _as_mapping(cls, data: Any) -> Any:
        """A bare name stands for ``{name: NAME}``; without a name, E, nu and rho are
        required."""
        if isinstance(data, str):
            if data not in MATERIALS:
                fail(unknown_material(data))
            data = {"name": data}
        data = Section._as_mapping.__func__(cls, data)
        if data.get("name") is None:
            for name in ("youngs_modulus", "poisson_ratio", "density"):
                if name not in data:
                    fail(
                        "required key is missing; add it, or name a material such as "
                        f"{{name: stainless-304}} ({', '.join(MATERIALS)}).",
                        name,
                    )
        return data


_RELATIVE_COORDINATES = {0: ("from_tip", FromTip), 2: ("above_surface", AboveSurface)}
"""Coordinates of a point mass that may follow the strip: x as a distance from the tip,
z as a height above the surface it couples to (resolved in :mod:`fem.case.build`)."""


def _position(value: Any) -> tuple[float | FromTip | AboveSurface, ...]:
    """[x, y, z] lengths; x may be ``{from_tip: 5 mm}``, z ``{above_surface: 0 mm}``."""
    items = items_of(value, "lengths [x, y, z]", 3)
    position: list[float | FromTip | AboveSurface] = []
    for i, item in enumerate(items):
        sub = sub_key("", i)
        if isinstance(item, dict) and i in _RELATIVE_COORDINATES:
            name, kind = _RELATIVE_COORDINATES[i]
            if list(item) != [name]:
                fail(f"expected a length or {{{name}: LENGTH}} such as {{{name}: 5 mm}}, "
                     f"got a mapping with keys {', '.join(map(str, item))}.", sub)  # fmt: skip
            distance = quantity_value(
                item[name], "length", "coordinate", "non_negative", sub_key(sub, name)
            )
            position.append(kind(distance))
        else:
            position.append(quantity_value(item, "length", "coordinate", sub=sub))
    return tuple(position)


class PointMassSection(Section):
    where: ClassVar[str] = "point_mass"
    mass: Quantity("mass", "mass", "positive")
    position: Checked(_position, tuple)
    inertia: (
        QuantityList("inertia", "inertia", "moments of inertia [Ixx, Iyy, Izz]", "non_negative", 3)
        | None
    ) = None
    pinball_radius: Length
    coupling: Choice(COUPLINGS) = "distributing"
    surface: Choice(SURFACES) = "top"

    @model_validator(mode="after")
    def _height_needs_a_surface(self) -> PointMassSection:
        if isinstance(self.position[2], AboveSurface) and self.surface == "all":
            fail(
                "a height above the surface needs point_mass.surface: top or bottom; give z "
                "as a length instead.",
                "position[2].above_surface",
            )
        return self


# --------------------------------------------------------------------------- mesh


class SelectorSection(Section):
    where: ClassVar[str] = "the selector"
    plane: Any = None
    box: Any = None
    point: Any = None
    tolerance: Quantity("length", "tolerance", "positive") | None = None


def _selector(value: Any, key: str, role: str) -> SetSelector:
    """A set name (string; an integer is a gmsh physical tag) or {plane|box|point: ...};
    ``key`` is the selector's full key path (stored for the mesh layer's messages)."""
    example = (
        "a cell set name such as STRIP or {box: [xmin, ymin, zmin, xmax, ymax, zmax]}"
        if role in CELL_ROLES
        else "a set name such as FIXED, {plane: 'x = 0'}, {box: [...]} or {point: [x, y, z]}"
    )
    if isinstance(value, int) and not isinstance(value, bool):
        value = str(value)
    if isinstance(value, str):
        if not value.strip():
            fail(f"expected {example}, got an empty string.")
        return SetSelector(key=key, kind="name", text=repr(value), name=value)
    if not isinstance(value, dict):
        fail(f"expected {example}, got {shown(value)}.")
    m = below("", SelectorSection.model_validate, value)
    kinds = [k for k in ("plane", "box", "point") if getattr(m, k) is not None]
    if len(kinds) != 1:
        fail(f"give exactly one of plane, box or point, got {', '.join(kinds) or 'none'}.")
    kind = kinds[0]
    if role in CELL_ROLES and kind != "box":
        fail(f"mesh.sets.{role} selects cells, and a {kind} selects nodes; give {example}.", kind)
    raw = getattr(m, kind)
    if kind == "plane":
        match = _PLANE.fullmatch(raw) if isinstance(raw, str) else None
        if match is None:
            fail(f"expected a plane such as 'x = 0' or 'z = -9.75 mm', got {shown(raw)}.", kind)
        axis = "xyz".index(match.group(1).lower())
        rhs = match.group(2)
        try:  # a plain zero needs no unit ('x = 0'); any other number does
            zero = float(rhs) == 0.0
        except ValueError:
            zero = False
        coordinate = 0.0 if zero else quantity_value(rhs, "length", "coordinate", sub=kind)
        return SetSelector(
            key=key, kind="plane", text=f"{{plane: {shown(raw)}}}", axis=axis,
            value=coordinate, tolerance=m.tolerance,
        )  # fmt: skip
    n = 6 if kind == "box" else 3
    what = "lengths [xmin, ymin, zmin, xmax, ymax, zmax]" if n == 6 else "lengths [x, y, z]"
    items = below(kind, items_of, raw, what, n)
    values = tuple(
        quantity_value(x, "length", "coordinate", sub=sub_key(kind, i)) for i, x in enumerate(items)
    )
    text = f"{{{kind}: [{', '.join(str(x) for x in items)}]}}"
    if kind == "point":
        return SetSelector(key=key, kind="point", text=text, point=values, tolerance=m.tolerance)
    for d in range(3):
        if values[d] > values[d + 3]:
            fail(
                f"the {'xyz'[d]} range of the box runs backwards ({shown(items[d])} > "
                f"{shown(items[d + 3])}); give [xmin, ymin, zmin, xmax, ymax, zmax].",
                kind,
            )
    return SetSelector(key=key, kind="box", text=text, box=values, tolerance=m.tolerance)


def below(where: str, function: Any, *args: Any) -> Any:
    """``function(*args)``, with the location of any error it raises moved below ``where``
    (a key path relative to the field being validated)."""
    try:
        return function(*args)
    except ValidationError as err:
        first = err.errors(include_url=False)[0]
        message, sub = _message_of(first), key_of(first)
    except PydanticCustomError as err:
        if err.type != ERROR_TYPE:
            raise
        message, sub = err.context["message"], err.context["sub"]
    fail(message, where + ("" if not sub or sub[0] == "[" else ".") + sub if where else sub)


def _sets(value: Any) -> tuple[tuple[str, tuple[SetSelector, ...]], ...]:
    """mesh.sets: role -> a set name, a selector mapping, or a list of them (united)."""
    m = below("", SetsSection.model_validate, value)
    out: list[tuple[str, tuple[SetSelector, ...]]] = []
    for role in SET_ROLES:
        v = getattr(m, role)
        if v is None:
            continue
        if isinstance(v, list):
            items = below(role, items_of, v, "set names or selectors")
            selectors = []
            for i, item in enumerate(items):
                where = sub_key(role, i)
                selectors.append(below(where, _selector, item, f"mesh.sets.{where}", role))
            out.append((role, tuple(selectors)))
        else:
            out.append((role, (below(role, _selector, v, f"mesh.sets.{role}", role),)))
    return tuple(out)


class SetsSection(Section):
    where: ClassVar[str] = "mesh.sets"
    fixed: Any
    coupling: Any = None
    tip: Any
    strip: Any = None
    base: Any = None

    @model_validator(mode="before")
    @classmethod
    def _not_null(cls, data: Any) -> Any:
        for role in ("fixed", "tip"):
            if isinstance(data, dict) and role in data and data[role] is None:
                fail("must name a set or give a selector, got null.", role)
        return data


def _mesh_unit(value: Any) -> float:
    """mesh.unit: the length of one file coordinate unit (``mm``, ``1 mm``), in m."""
    text = value if not isinstance(value, str) or _NUMBER.match(value) else f"1 {value}"
    return quantity_value(text, "length", "mesh_unit", "positive")


def _mesh_file(value: Any) -> str:
    if not isinstance(value, str) or not value.strip():
        fail(f"expected a mesh file path such as 'meshes/L35.msh', got {shown(value)}.")
    return value


class MeshSection(Section):
    where: ClassVar[str] = "mesh"
    element: Choice(ELEMENTS)
    size: Length | None = None
    size_x: Length | None = None
    size_y: Length | None = None
    thickness_layers: Count(1, "thickness_layers") = 1
    base_size: Length | None = None
    file: Checked(_mesh_file, str) | None = None
    unit: Checked(_mesh_unit, float) = 1.0
    sets: Checked(_sets, tuple) = ()

    @model_validator(mode="before")
    @classmethod
    def _file_only_keys(cls, data: Any) -> Any:
        """unit and sets apply to a mesh file only (refused before they are read)."""
        if isinstance(data, dict) and data.get("file") is None:
            for name in ("unit", "sets"):
                if data.get(name) is not None:
                    fail(
                        "applies to a mesh file only; give mesh.file too, or remove "
                        f"mesh.{name} (the generated mesh is in metres and has its own sets).",
                        name,
                    )
        return data

    @model_validator(mode="after")
    def _file_or_size(self) -> MeshSection:
        given = self.model_fields_set
        if self.file is None:
            if self.element == "tet10":
                fail(
                    "tet10 needs a tetrahedral mesh file (mesh.file); the generated sensor "
                    "mesh is hexahedral: use hex20 or hex8i, or give mesh.file.",
                    "element",
                )
            if self.size is None:
                fail(
                    "required key is missing; give a target element size such as '1 mm', "
                    "or a mesh file as mesh.file.",
                    "size",
                )
        elif self.element != "beam" and "sets" not in given:
            fail(
                "required with mesh.file; name at least the fixed nodes and the tip, such as "
                "{fixed: FIXED, tip: {point: [35 mm, 0 mm, 0.25 mm]}}.",
                "sets",
            )
        return self


# --------------------------------------------------------------------------- analyses


class ModalSection(Section):
    where: ClassVar[str] = "modal"
    modes: Count(1, "modes") = 6
    shift: Frequency | None = None


class StaticSection(Section):
    where: ClassVar[str] = "static"
    acceleration: Quantity("acceleration", "acceleration", "positive") = Field(
        "1 G", validate_default=True
    )


def _ratio_or_ratios(value: Any) -> float | tuple[float, ...]:
    if not isinstance(value, list):
        return damping_ratio(value)
    items = items_of(value, "damping ratios, one per mode")
    return tuple(damping_ratio(v, sub_key("", i)) for i, v in enumerate(items))


def _loss_factor(value: Any) -> float:
    eta = quantity_value(value, "dimensionless", None, "non_negative")
    if eta == 0:
        fail(
            "zero damping makes the response infinite at resonance; give a small loss factor "
            "such as 0.04."
        )
    return quantity_value(value, "dimensionless", "loss_factor")


class RayleighSection(Section):
    where: ClassVar[str] = "harmonic.damping.rayleigh"
    alpha: Quantity("rate", "rayleigh_alpha", "non_negative") | None = None
    beta: Quantity("time", "rayleigh_beta", "non_negative") | None = None
    ratio: Checked(damping_ratio, float) | None = None
    frequencies: PositiveFrequencyPair | None = None

    @model_validator(mode="after")
    def _one_form(self) -> RayleighSection:
        given = {k for k in self.model_fields_set if getattr(self, k) is not None}
        if given & {"ratio", "frequencies"}:
            if given & {"alpha", "beta"}:
                fail("give either alpha and beta, or ratio and frequencies, not both.")
            for name in ("ratio", "frequencies"):
                if name not in given:
                    fail("is required with a fitted Rayleigh damping; add it.", name)
        elif not given:
            fail(
                "give alpha (1/s) and beta (s), or ratio and frequencies such as "
                "{ratio: 0.02, frequencies: [10 Hz, 200 Hz]}."
            )
        elif not (self.alpha or self.beta):
            fail(
                "zero damping (alpha = beta = 0) makes the response infinite at resonance; "
                "give alpha or beta above zero, or {ratio: 0.02, frequencies: [10 Hz, 200 Hz]}."
            )
        return self


class DampingSection(Section):
    where: ClassVar[str] = "harmonic.damping"
    ratio: Checked(_ratio_or_ratios) | None = None
    structural: Checked(_loss_factor, float) | None = None
    rayleigh: RayleighSection | None = None

    @model_validator(mode="after")
    def _exactly_one(self) -> DampingSection:
        given = [k for k in ("ratio", "structural", "rayleigh") if getattr(self, k) is not None]
        if len(given) != 1:
            fail(
                "give exactly one of ratio, structural or rayleigh (such as {ratio: 0.02}), "
                f"got {', '.join(given) or 'none'}."
            )
        return self


def _probes(value: Any) -> tuple[float | str, ...]:
    """Probe points: frequencies (Hz) or 'mode_N' (N checked against modal.modes later:
    ``mode_0`` stands for any malformed reference)."""
    items = items_of(value, "frequencies or mode references such as [40 Hz, mode_1]")
    probes: list[float | str] = []
    for i, item in enumerate(items):
        if isinstance(item, str) and item.strip().startswith("mode"):
            match = _MODE_REF.fullmatch(item.strip())
            probes.append(f"mode_{int(match.group(1)) if match else 0}")
        else:
            probes.append(quantity_value(item, "frequency", "frequency", "non_negative",
                                         sub_key("", i)))  # fmt: skip
    return tuple(probes)


class HarmonicSection(Section):
    where: ClassVar[str] = "harmonic"
    range: FrequencyPair
    points: Count(2, "points") = 301
    cluster: Flag = True
    method: Choice(METHODS) = "modal"
    direction: Choice(AXES) = "z"
    accelerations: Accelerations = DEFAULT_ACCELERATIONS
    damping: DampingSection
    probes: Checked(_probes, tuple) = DEFAULT_PROBES


def _positive_number(value: Any) -> float:
    return quantity_value(value, "dimensionless", None, "positive")


def _seed(value: Any) -> int:
    if isinstance(value, bool) or not isinstance(value, int) or value < 0:
        fail(f"expected a whole number of at least 0 (the noise seed), got {shown(value)}.")
    return value


def _noise_density(si_unit: str, example: str) -> Any:
    """A noise spectral density (``0.01 (deg/s)/sqrt(Hz)``) in SI units per sqrt(Hz)."""

    def validate(value: Any) -> float:
        if isinstance(value, (int, float)) and not isinstance(value, bool):
            x = float(value)
        elif isinstance(value, str):
            try:
                q = ureg.Quantity(value.replace("sqrt(Hz)", "Hz**0.5"))
                x = float(q.to(f"({si_unit})/Hz**0.5").magnitude)
            except Exception:
                fail(f"expected a noise density such as {example!r}, got {shown(value)}.")
        else:
            fail(f"expected a noise density such as {example!r}, got {shown(value)}.")
        if not x >= 0 or x == float("inf"):
            fail(f"must be zero or more, got {shown(value)}.")
        return x

    return validate


class GyroscopeSection(Section):
    where: ClassVar[str] = "sensor.gyroscope"
    sensitivity: Quantity("gyro_sensitivity", "gyro_sensitivity", "positive") = Field(
        "5 mV/(deg/s)", validate_default=True
    )
    range: Quantity("angular_velocity", "angular_velocity", "positive") = Field(
        "250 deg/s", validate_default=True
    )
    axis: Choice(AXES) = "y"
    preset: Choice(tuple(GYRO_PRESETS)) = "ideal"
    lsb_per_deg_s: Checked(_positive_number, float) | None = None
    noise_density: Checked(_noise_density("rad/s", "0.01 (deg/s)/sqrt(Hz)"), float) | None = None
    bandwidth: Quantity("frequency", "frequency", "positive") | None = None
    delay: Quantity("time", None, "non_negative") | None = None
    sampling_rate: Quantity("frequency", "frequency", "positive") | None = None


class AccelerometerSection(Section):
    where: ClassVar[str] = "sensor.accelerometer"
    preset: Choice(tuple(ACCELEROMETER_PRESETS)) = "ideal"
    lsb_per_g: Checked(_positive_number, float) | None = None
    range: Quantity("acceleration", "acceleration", "positive") | None = None
    noise_density: Checked(_noise_density("m/s^2", "300 uG/sqrt(Hz)"), float) | None = None
    bandwidth: Quantity("frequency", "frequency", "positive") | None = None
    delay: Quantity("time", None, "non_negative") | None = None
    sampling_rate: Quantity("frequency", "frequency", "positive") | None = None


class SensorSection(Section):
    where: ClassVar[str] = "sensor"
    gyroscope: GyroscopeSection = Field(default_factory=GyroscopeSection)
    accelerometer: AccelerometerSection = Field(default_factory=AccelerometerSection)
    band: FrequencyPair = (0.1, 40.0)
    seed: Checked(_seed, int) = 0


def _record(value: Any) -> str:
    if not isinstance(value, str) or not value.strip():
        fail(
            "expected a record file path (CSV, PEER .AT2 or a format ObsPy reads) or "
            f"{', '.join(EXAMPLE_PREFIX + n for n in EXAMPLES)}, got {shown(value)}."
        )
    if value.startswith(EXAMPLE_PREFIX) and value[len(EXAMPLE_PREFIX) :] not in EXAMPLES:
        fail(f"no example record {value!r}; the examples are "
             f"{', '.join(EXAMPLE_PREFIX + n for n in EXAMPLES)}.")  # fmt: skip
    return value


def _component(value: Any) -> str:
    if isinstance(value, int) and not isinstance(value, bool):
        return str(value)
    if not isinstance(value, str) or not value.strip():
        fail(f"expected a trace (channel) name such as EW or 0, got {shown(value)}.")
    return value


class TransientSection(Section):
    where: ClassVar[str] = "transient"
    record: Checked(_record, str)
    component: Checked(_component, str) | None = None
    direction: Choice(AXES) | None = None
    scale_to_pga: Quantity("acceleration", "acceleration", "positive") | None = None
    method: Choice(METHODS) = "modal"


class CalibrationSection(Section):
    where: ClassVar[str] = "calibration"
    frequencies: QuantityList(
        "frequency", "frequency", "frequencies such as [10 Hz, 20 Hz]", "positive"
    ) = DEFAULT_CALIBRATION_HZ
    accelerations: Accelerations | None = None
    """None: the harmonic levels (or the paper's, without a harmonic section)."""


def _fraction(value: Any, sub: str = "") -> float:
    x = quantity_value(value, "dimensionless", None, "non_negative", sub)
    if x >= 1:
        fail(f"must be a fraction below 1 (such as 0.03 or '3 %'), got {shown(value)}.", sub)
    return x


def _fractions(value: Any) -> tuple[float, ...]:
    items = items_of(value, "fractions of the fundamental, one per harmonic from the 2nd")
    return tuple(_fraction(v, sub_key("", i)) for i, v in enumerate(items))


class ImperfectionsSection(Section):
    where: ClassVar[str] = "shaker.imperfections"
    harmonics: Checked(_fractions, tuple) = ()
    spurious_frequency: Quantity("frequency", "frequency", "positive") | None = None
    spurious_amplitude: Quantity("angular_velocity", None, "non_negative") = 0.0
    level_scatter: Checked(_fraction, float) = 0.0

    @model_validator(mode="after")
    def _line_needs_frequency(self) -> ImperfectionsSection:
        if self.spurious_amplitude and self.spurious_frequency is None:
            fail("a spurious line needs its frequency too; add it (such as '2.5 Hz').",
                 "spurious_frequency")  # fmt: skip
        return self


def _frequencies_in(values: tuple[float, ...], among: tuple[float, ...], key: str) -> None:
    for i, f in enumerate(values):
        if not any(abs(f - g) <= 1e-9 * max(g, 1.0) for g in among):
            fail(f"{f:g} Hz is not one of shaker.frequencies; the calibration set is a "
                 "subset of the test's frequencies: add it there or remove it here.",
                 sub_key(key, i))  # fmt: skip


class ShakerSection(Section):
    """The virtual shaker test (``jerkfem shaker``); every key defaults to the paper's."""

    where: ClassVar[str] = "shaker"
    frequencies: QuantityList(
        "frequency", "frequency", "frequencies such as [5 Hz, 10 Hz]", "positive"
    ) = PAPER_FREQUENCIES_HZ
    levels: Accelerations = PAPER_LEVELS
    duration: Quantity("time", None, "positive") = 60.0
    sampling: Quantity("frequency", "frequency", "positive") = 250.0
    settling: Quantity("time", None, "non_negative") = 0.0
    calibration_set: (
        QuantityList("frequency", "frequency", "frequencies such as [5 Hz, 10 Hz]", "positive")
        | None
    ) = None
    """None: the test's frequencies up to 40 Hz (the paper's calibration band)."""
    max_frequency: Quantity("frequency", "frequency", "positive") = 120.0
    stroke: Length = 25.4e-3
    imperfections: ImperfectionsSection = Field(default_factory=ImperfectionsSection)
    seed: Checked(_seed, int) = 0

    @model_validator(mode="after")
    def _feasible(self) -> ShakerSection:
        if self.calibration_set is not None:
            _frequencies_in(self.calibration_set, self.frequencies, "calibration_set")
        for i, f in enumerate(self.frequencies):
            if f > self.max_frequency * (1 + 1e-12):
                fail(f"{f:g} Hz is above the shaker's limit shaker.max_frequency = "
                     f"{self.max_frequency:g} Hz; lower it or raise the limit.",
                     sub_key("frequencies", i))  # fmt: skip
            if f >= 0.5 * self.sampling:
                fail(f"{f:g} Hz is not below the Nyquist frequency of the "
                     f"{self.sampling:g} Hz sampling; raise shaker.sampling above "
                     f"{2 * f:g} Hz or drop the frequency.", sub_key("frequencies", i))  # fmt: skip
        f_low = min(self.frequencies)
        for i, level in enumerate(self.levels):
            travel = 2 * level / (2 * math.pi * f_low) ** 2
            if travel > self.stroke * (1 + 1e-12):
                fail(f"{level / STANDARD_GRAVITY:g} G at {f_low:g} Hz needs a "
                     f"{travel * 1e3:.3g} mm stroke (peak to peak), more than the shaker's "
                     f"shaker.stroke = {self.stroke * 1e3:g} mm; lower the level or the "
                     "lowest frequency's.", sub_key("levels", i))  # fmt: skip
        return self


class OutputSection(Section):
    where: ClassVar[str] = "output"
    vtu: Flag = True
    plots: Flag = True
    render: Flag = True
    render_modes: Count(1, "render_modes") = 3
    frequency_axis: Choice(("log", "linear")) = "log"
    """The frequency axis of the figures of S_a, S_j and the levels: log or linear."""


class CaseFile(Section):
    """A whole case file."""

    name: Text(
        _NAME,
        "expected a short name made of letters, digits and . _ + - (such as 'L-35')",
    )
    geometry: GeometrySection
    material: MaterialSection
    base_material: MaterialSection | None = None
    point_mass: PointMassSection | None = None
    mesh: MeshSection
    modal: ModalSection = Field(default_factory=ModalSection)
    static: StaticSection = Field(default_factory=StaticSection)
    harmonic: HarmonicSection | None = None
    sensor: SensorSection = Field(default_factory=SensorSection)
    calibration: CalibrationSection = Field(default_factory=CalibrationSection)
    output: OutputSection = Field(default_factory=OutputSection)
    reference: Choice(REFERENCES) | None = None
    """The published results the outputs compare with (``paper-l35``); None: no comparison."""
    transient: TransientSection | None = None
    """A ground-motion record run after the modal solve (optional)."""
    shaker: ShakerSection | None = None
    """The virtual shaker test's plan (``jerkfem shaker``; None: the paper's)."""


TOP_KEYS = tuple(CaseFile.model_fields)
"""The top-level keys of a case file."""


# --------------------------------------------------------------------------- errors


def _message_of(error: dict) -> str:
    """The sentence of one pydantic error."""
    if error["type"] == ERROR_TYPE:
        return error["ctx"]["message"]
    return f"{error['msg']}."  # pragma: no cover - every field has a jerkfem validator


def key_of(error: dict) -> str:
    """The dotted key path of one pydantic error, as the user wrote it."""
    key = ""
    for step in error["loc"]:
        key = join(key, step)
    sub = (error.get("ctx") or {}).get("sub", "") if error["type"] == ERROR_TYPE else ""
    if sub:
        key = key + sub if sub.startswith("[") or not key else f"{key}.{sub}"
    return key


def validate(model: type[Section], raw: Any) -> Any:
    """``raw`` validated by ``model``, or its first problem as a :class:`CaseError` naming
    the dotted key (the study file's schema uses this too)."""
    try:
        return model.model_validate(raw)
    except ValidationError as err:
        first = err.errors(include_url=False)[0]
        raise CaseError(key_of(first), _message_of(first)) from None


def validate_case(raw: dict) -> CaseFile:
    """The validated case file, or the first problem as a :class:`CaseError`."""
    return validate(CaseFile, raw)


def _section_of(annotation: Any) -> type[Section] | None:
    """The Section a field holds (``X``, ``X | None``), or None for a value."""
    for t in (annotation, *getattr(annotation, "__args__", ())):
        if isinstance(t, type) and issubclass(t, Section):
            return t
    return None


_STRUCTURED_VALUES: dict[tuple[type[Section], str], type[Section]] = {
    (MeshSection, "sets"): SetsSection,
}
"""Fields validated by a function whose value is itself a mapping of declared keys."""


def unknown_key(path: str) -> str | None:
    """Why a dotted key path (``geometry.cantilever.length``) names no key of a case file,
    or None when the schema has it (list items and free-form selectors are not followed)."""
    model: type[Section] | None = CaseFile
    walked = ""
    for step in steps_of(path):
        if isinstance(step, int):
            return None
        if model is None:
            return f"{walked} holds a value, not a mapping, so it has no key {step!r}."
        allowed = tuple(model.model_fields)
        if step not in allowed:
            close = difflib.get_close_matches(step, allowed, n=1)
            hint = f" (did you mean {close[0]!r}?)" if close else ""
            where = f"of {walked}" if walked else "at the top level of a case"
            return f"{step!r} is not a key {where}{hint}; allowed there: {', '.join(allowed)}."
        field = model.model_fields[step]
        if field.annotation is Any:
            return None
        model = _STRUCTURED_VALUES.get((model, step)) or _section_of(field.annotation)
        walked = join(walked, step)
    return None
