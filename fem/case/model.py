"""The validated case: frozen dataclasses in SI units, and the choice lists of the schema.

:mod:`fem.case.schema` validates a case file and produces these; the rest of jerkfem reads
only these dataclasses (m, kg, s, Pa, Hz, rad).
"""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass, field
from typing import Any

from fem.experiment.plan import ShakerPlan
from fem.references import REFERENCES as REFERENCE_MODULES
from fem.transient.presets import InstrumentChain
from fem.units import G_ACCEL

ELEMENTS = ("hex8", "hex8i", "hex20", "beam", "tet10")
FILE_ELEMENTS = ("hex8", "hex8i", "hex20", "tet10")
"""Elements a mesh file can hold (``mesh.file``); tet10 needs one."""
SET_ROLES = ("fixed", "coupling", "tip", "strip", "base")
"""The roles ``mesh.sets`` may name; strip and base select cells, the others nodes."""
CELL_ROLES = ("strip", "base")
COUPLINGS = ("distributing", "rigid")
SURFACES = ("top", "bottom", "all")
METHODS = ("modal", "full", "full-direct")
AXES = ("x", "y", "z")
REFERENCES: tuple[str, ...] = tuple(REFERENCE_MODULES)
"""The registered references a case may compare with (top-level ``reference``): the
names of :data:`fem.references.REFERENCES`."""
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
    """Isotropic linear elastic material: E (Pa), nu, rho (kg/m^3), optionally the yield
    strength (Pa); ``name`` is the named material it starts from (:mod:`fem.materials`)
    or None, and ``sources`` pairs each field with where its value comes from (a named
    material's source, or ``'the case file'``)."""

    youngs_modulus: float
    poisson_ratio: float
    density: float
    yield_strength: float | None = None
    name: str | None = None
    sources: tuple[tuple[str, str], ...] = ()


@dataclass(frozen=True)
class FromTip:
    """A point-mass x written as a distance from the strip's tip (``{from_tip: 5 mm}``):
    x = geometry.cantilever.length - distance (m), so it follows the length."""

    distance: float


@dataclass(frozen=True)
class AboveSurface:
    """A point-mass z written as a height above the surface it couples to
    (``{above_surface: 0 mm}``): z = +-(thickness / 2 + height) (m), so it follows the
    thickness (+ for ``surface: top``, - for ``bottom``)."""

    height: float


@dataclass(frozen=True)
class PointMass:
    """The gyroscope: mass (kg) at ``position`` (m; resolved when the case file gives it
    relative to the strip, see :class:`FromTip`), coupled within ``pinball_radius``."""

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
    """Gyroscope: sensitivity V/(rad/s), full-scale range rad/s, axis; band (Hz); the
    gyroscope's and the accelerometer's measurement chains (transient analyses) and the
    seed of their noise."""

    gyro_sensitivity: float
    gyro_range: float
    axis: str
    band_hz: tuple[float, float]
    gyro_chain: InstrumentChain = InstrumentChain()
    accelerometer_chain: InstrumentChain = InstrumentChain()
    seed: int = 0


@dataclass(frozen=True)
class TransientSpec:
    """A ground-motion record under the model: ``record`` as written (a path relative to
    the case file's folder, or ``obspy-example:NAME``), its trace ``component``, the
    excitation ``direction`` (None: the harmonic direction), ``scale_to_pga`` (m/s^2, None:
    as recorded) and ``method`` (modal | full)."""

    record: str
    component: str | None
    direction: str | None
    scale_to_pga: float | None
    method: str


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
    frequency_axis: str = "log"  # of the figures: "log" or "linear"


@dataclass(frozen=True)
class Case:
    """A validated case, all in SI; ``raw`` is the mapping after overrides (for echoing).

    ``reference`` names the published results the outputs compare with (one of
    :data:`REFERENCES`, such as ``'paper-l35'``; the module is
    ``fem.references.reference_of(case)``), or None for no comparison.
    """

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
    reference: str | None = None
    transient: TransientSpec | None = None
    shaker: ShakerPlan | None = None  # the shaker test's plan (None: the paper's)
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
