"""The validated case file (:class:`fem.case.schema.CaseFile`) -> the frozen dataclasses."""

from __future__ import annotations

import copy
import math
from dataclasses import replace

from fem.case.model import (
    DEFAULT_ACCELERATIONS,
    AboveSurface,
    BaseBlock,
    CalibrationSpec,
    Case,
    Damping,
    FromTip,
    Geometry,
    HarmonicSpec,
    Material,
    MeshSpec,
    ModalSpec,
    OutputSpec,
    PointMass,
    SensorSpec,
    StaticSpec,
    Strip,
    TransientSpec,
)
from fem.case.schema import (
    CaseFile,
    DampingSection,
    HarmonicSection,
    MaterialSection,
    MeshSection,
    PointMassSection,
    SensorSection,
    ShakerSection,
    TransientSection,
)
from fem.constants import RAD_TO_DEG
from fem.experiment.plan import CALIBRATION_BAND_TOP_HZ, Imperfections, ShakerPlan
from fem.materials import FIELDS, MATERIALS
from fem.transient.presets import ACCELEROMETER_PRESETS, GYRO_PRESETS
from fem.units import G_ACCEL

CASE_FILE = "the case file"
"""The source of a material value the case gives itself."""


def _material(m: MaterialSection) -> Material:
    """The material: a named one's values with those the case gives replacing them."""
    named = None if m.name is None else MATERIALS[m.name]
    values, sources = {}, []
    for field in FIELDS:
        given = getattr(m, field)
        if given is not None:
            values[field] = given
            same = named is not None and given == getattr(named, field)
            sources.append((field, named.source_of(field) if same else CASE_FILE))
        elif named is not None:
            values[field] = getattr(named, field)
            sources.append((field, named.source_of(field)))
    return Material(**values, name=m.name, sources=tuple(sources))


def _point_mass(m: PointMassSection | None, strip: Strip) -> PointMass | None:
    """The point mass, its position in m (``{from_tip: d}`` is x = L - d, ``{above_surface:
    h}`` is z = +-(t/2 + h) on the coupled surface)."""
    if m is None:
        return None
    x, y, z = m.position
    if isinstance(x, FromTip):
        x = strip.length - x.distance
    if isinstance(z, AboveSurface):
        z = (1.0 if m.surface == "top" else -1.0) * (strip.thickness / 2 + z.height)
    return PointMass(
        mass=m.mass, position=(x, y, z), inertia=m.inertia, pinball_radius=m.pinball_radius,
        coupling=m.coupling, surface=m.surface,
    )  # fmt: skip


def _mesh(m: MeshSection) -> MeshSpec:
    def sized(value: float | None) -> float | None:
        return m.size if value is None else value

    by_file = m.file is not None and m.element != "beam"
    return MeshSpec(
        element=m.element, size=m.size, size_x=sized(m.size_x), size_y=sized(m.size_y),
        thickness_layers=m.thickness_layers, base_size=sized(m.base_size), file=m.file,
        unit=m.unit if by_file else 1.0, sets=m.sets if by_file else (),
    )  # fmt: skip


def _damping(m: DampingSection) -> Damping:
    if m.structural is not None:
        return Damping("structural", structural=m.structural)
    if m.ratio is not None:
        return Damping("ratio", ratio=m.ratio)
    r = m.rayleigh
    if r.ratio is None:
        return Damping("rayleigh", alpha=r.alpha or 0.0, beta=r.beta or 0.0)
    f1, f2 = r.frequencies
    w1, w2 = 2 * math.pi * f1, 2 * math.pi * f2
    return Damping(
        "rayleigh", ratio=r.ratio, alpha=2 * r.ratio * w1 * w2 / (w1 + w2),
        beta=2 * r.ratio / (w1 + w2), fit_frequencies_hz=(f1, f2),
    )  # fmt: skip


def _harmonic(m: HarmonicSection | None) -> HarmonicSpec | None:
    if m is None:
        return None
    return HarmonicSpec(
        range_hz=m.range, points=m.points, cluster=m.cluster, method=m.method,
        direction=m.direction, accelerations=m.accelerations, damping=_damping(m.damping),
        probes=m.probes,
    )  # fmt: skip


def _sensor(m: SensorSection) -> SensorSpec:
    """The sensor; a chain is its preset with the keys the case gives replacing values."""
    gyro, acc = m.gyroscope, m.accelerometer
    given = gyro.model_fields_set
    preset = GYRO_PRESETS[gyro.preset]
    gyro_chain = preset.with_values(
        lsb_per_unit=None if gyro.lsb_per_deg_s is None else gyro.lsb_per_deg_s * RAD_TO_DEG,
        noise_density=gyro.noise_density, bandwidth_hz=gyro.bandwidth, delay_s=gyro.delay,
        sampling_rate_hz=gyro.sampling_rate,
    )  # fmt: skip
    digital = gyro_chain.lsb_per_unit is not None  # else analog, at gyroscope.sensitivity
    gyro_chain = replace(
        gyro_chain,
        analog_scale=None if digital else gyro.sensitivity,
        full_scale=gyro.range if "range" in given or preset.full_scale is None
        else preset.full_scale,
    )  # fmt: skip
    accelerometer_chain = ACCELEROMETER_PRESETS[acc.preset].with_values(
        lsb_per_unit=None if acc.lsb_per_g is None else acc.lsb_per_g / G_ACCEL,
        full_scale=acc.range, noise_density=acc.noise_density, bandwidth_hz=acc.bandwidth,
        delay_s=acc.delay, sampling_rate_hz=acc.sampling_rate,
    )  # fmt: skip
    return SensorSpec(
        gyro.sensitivity, gyro.range, gyro.axis, m.band, gyro_chain, accelerometer_chain, m.seed
    )


def _transient(m: TransientSection | None) -> TransientSpec | None:
    if m is None:
        return None
    return TransientSpec(m.record, m.component, m.direction, m.scale_to_pga, m.method)


def _shaker(m: ShakerSection | None) -> ShakerPlan | None:
    if m is None:
        return None
    imp = m.imperfections
    calibration = m.calibration_set
    if calibration is None:
        calibration = tuple(f for f in m.frequencies if f <= CALIBRATION_BAND_TOP_HZ)
    return ShakerPlan(
        frequencies_hz=m.frequencies, levels=m.levels, duration_s=m.duration,
        sampling_hz=m.sampling, settling_s=m.settling, calibration_hz=calibration,
        max_frequency_hz=m.max_frequency, stroke_m=m.stroke,
        imperfections=Imperfections(
            imp.harmonics, imp.spurious_frequency, imp.spurious_amplitude, imp.level_scatter
        ),
        seed=m.seed,
    )  # fmt: skip


def build_case(m: CaseFile, raw: dict, source: str) -> Case:
    """The :class:`Case` of a validated case file; ``raw`` is kept for echoing."""
    geometry = m.geometry
    c, b = geometry.cantilever, geometry.base
    material = _material(m.material)
    harmonic = _harmonic(m.harmonic)
    calibration_levels = m.calibration.accelerations
    if calibration_levels is None:
        calibration_levels = harmonic.accelerations if harmonic else DEFAULT_ACCELERATIONS
    strip = Strip(c.length, c.width, c.thickness)
    return Case(
        name=m.name,
        geometry=Geometry(strip, None if b is None else BaseBlock(b.length, b.width, b.height)),
        material=material,
        base_material=material if m.base_material is None else _material(m.base_material),
        point_mass=_point_mass(m.point_mass, strip),
        mesh=_mesh(m.mesh),
        modal=ModalSpec(m.modal.modes, m.modal.shift),
        static=StaticSpec(m.static.acceleration),
        harmonic=harmonic,
        sensor=_sensor(m.sensor),
        calibration=CalibrationSpec(m.calibration.frequencies, calibration_levels),
        output=OutputSpec(**m.output.model_dump()),  # the same fields
        reference=m.reference,
        transient=_transient(m.transient),
        shaker=_shaker(m.shaker),
        source=source,
        raw=copy.deepcopy(raw),
    )
