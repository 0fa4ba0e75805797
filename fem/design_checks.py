"""Is the design any good? The checks a designer asks of a jerk sensor, each a verdict
with its number: pass, warn, or skipped (when the run has not computed what it needs).

- ``first_frequency``: f1 against the paper's rule (its Sec. 2.3) that the first
  natural frequency be 3 to 5 times the top of the measured band: below 3 times S_j is
  not flat in the band, above 5 times the strip is stiffer, and less sensitive, than it
  needs to be.
- ``sj_flatness``: the variation of S_j over the band, (max - min) / mean, against the
  variation the 3-times rule allows: a single-mode sensor with f1 = 3 x the band top has
  S_j rising by 1 / (1 - (1/3)^2) - 1 = 12.5 % from the bottom of the band to its top.
- ``gyro_range_in_band``: the largest angular velocity in the band at the largest
  excitation level (at most max S_j x 2 pi f_top x a_max) against the gyroscope's range.
- ``gyro_range_at_resonance``: the peak angular velocity (over the sweep and the probes)
  at the largest level against the range: above it, the gyroscope saturates if the sensor
  is ever driven near f1.
- ``max_stress``: the largest von Mises stress (static 1 G, every probe and level)
  against the material's yield strength.
- ``max_jerk``: the largest measurable jerk (the range over the band's largest S_j)
  against the largest jerk of the excitation levels in the band (2 pi f_top a_max) and,
  with a transient section, the record's peak jerk.
"""

from __future__ import annotations

import math
from dataclasses import asdict, dataclass
from typing import TYPE_CHECKING

from fem.constants import RAD_TO_DEG, STANDARD_GRAVITY

if TYPE_CHECKING:
    from fem.pipeline import Analysis

RULE_LOW, RULE_HIGH = 3.0, 5.0
"""The paper's rule: f1 between 3 and 5 times the top of the band."""

FLATNESS_LIMIT_PCT = (1.0 / (1.0 - (1.0 / RULE_LOW) ** 2) - 1.0) * 100.0
"""The S_j variation a single-mode sensor at the rule's low end has over the band (12.5 %)."""

PASS, WARN, SKIPPED = "pass", "warn", "skipped"


@dataclass(frozen=True)
class Check:
    """One verdict: ``status`` is ``'pass'``, ``'warn'`` or ``'skipped'`` (then ``value``
    and ``limit`` are None and ``sentence`` says why); ``value`` and ``limit`` are in
    ``unit``; ``sentence`` says what was compared, in words."""

    name: str
    status: str
    value: float | None
    limit: float | None
    unit: str
    sentence: str

    def as_dict(self) -> dict:
        """The check as summary.json holds it."""
        return asdict(self)


def _skipped(name: str, unit: str, why: str) -> Check:
    return Check(name, SKIPPED, None, None, unit, why)


def first_frequency(analysis: Analysis) -> Check:
    """f1 against 3-5 times the band top."""
    f1 = float(analysis.modal.frequencies_hz[0])
    top = analysis.case.sensor.band_hz[1]
    ratio = f1 / top
    span = f"{RULE_LOW * top:g}-{RULE_HIGH * top:g} Hz"
    if ratio < RULE_LOW:
        status, verdict = WARN, "below the rule: S_j is not flat in the band"
    elif ratio > RULE_HIGH:
        status, verdict = (
            WARN,
            ("above the rule: the strip is stiffer than it needs to be, and less sensitive"),
        )
    else:
        status, verdict = PASS, "within the rule"
    sentence = (
        f"f1 = {f1:.1f} Hz is {ratio:.2f} times the band top {top:g} Hz; the design rule "
        f"asks 3-5 times ({span}): {verdict}."
    )
    limit = RULE_HIGH if ratio > RULE_HIGH else RULE_LOW  # the bound it is held against
    return Check("first_frequency", status, ratio, limit, "x band top", sentence)


def sj_flatness(analysis: Analysis) -> Check:
    """The variation of S_j over the band against what the 3-times rule allows."""
    h = analysis.harmonic
    if h is None:
        return _skipped("sj_flatness", "%", "no harmonic section: S_j was not computed.")
    band = h.band
    deviation = max(band.maximum / band.mean - 1, 1 - band.minimum / band.mean) * 100
    ok = band.variation_pct <= FLATNESS_LIMIT_PCT
    sentence = (
        f"S_j varies by {band.variation_pct:.2f} % over {band.band_hz[0]:g}-"
        f"{band.band_hz[1]:g} Hz ((max - min) / band mean; within ±{deviation:.2f} % of "
        f"the band mean, stated as ±%); the 3-times rule allows "
        f"{FLATNESS_LIMIT_PCT:.1f} %: {'flat enough' if ok else 'not flat'}."
    )
    return Check(
        "sj_flatness", PASS if ok else WARN, band.variation_pct, FLATNESS_LIMIT_PCT, "%", sentence
    )


def _largest_level_g(analysis: Analysis) -> float:
    return float(max(analysis.harmonic.levels)) / STANDARD_GRAVITY


def _range_deg_s(analysis: Analysis) -> float:
    return analysis.case.sensor.gyro_range * RAD_TO_DEG


def gyro_range_in_band(analysis: Analysis) -> Check:
    """The largest angular velocity in the band at the largest level against the range."""
    h = analysis.harmonic
    if h is None:
        return _skipped("gyro_range_in_band", "deg/s", "no harmonic section.")
    top, a_max = h.band.band_hz[1], _largest_level_g(analysis)
    omega = h.band.maximum * 2 * math.pi * top * a_max
    limit = _range_deg_s(analysis)
    ok = omega <= limit
    sentence = (
        f"At {a_max:g} G, the largest level, the gyroscope turns at most {omega:.3g} deg/s "
        f"in the band (at {top:g} Hz); its range is ±{limit:g} deg/s: "
        f"{'within range' if ok else 'it saturates in the band'}."
    )
    return Check("gyro_range_in_band", PASS if ok else WARN, omega, limit, "deg/s", sentence)


def gyro_range_at_resonance(analysis: Analysis) -> Check:
    """The peak angular velocity (sweep and probes) at the largest level against the range."""
    h = analysis.harmonic
    if h is None:
        return _skipped("gyro_range_at_resonance", "deg/s", "no harmonic section.")
    a_max = _largest_level_g(analysis)
    sweep = float(max(h.sensitivity.S_a_deg_s_per_G)) * a_max
    probes = [p["angular_velocity_deg_s"] for p in h.probes]
    omega = float(max([sweep, *probes]))
    limit = _range_deg_s(analysis)
    ok = omega <= limit
    f1 = float(analysis.modal.frequencies_hz[0])
    sentence = (
        f"At resonance (f1 = {f1:.1f} Hz) and {a_max:g} G the gyroscope would turn at "
        f"{omega:.4g} deg/s, {omega / limit:.3g} times its range ±{limit:g} deg/s: "
        + ("within range." if ok else "it saturates if the sensor is driven near f1.")
    )
    return Check("gyro_range_at_resonance", PASS if ok else WARN, omega, limit, "deg/s", sentence)


def _yield_strength_pa(analysis: Analysis) -> float | None:
    values = [
        getattr(m, "yield_strength", None)
        for m in (analysis.case.material, analysis.case.base_material)
    ]
    values = [v for v in values if v is not None]
    return min(values) if values else None


def _where_largest(analysis: Analysis, stresses) -> str:
    """`` at the mode_1 probe (138.2 Hz), 2 G, x = 1 mm`` (or at the static 1 G load)."""
    cases = [(f"the static {analysis.static.accel / STANDARD_GRAVITY:g} G load", stresses.static)]
    levels = analysis.harmonic.levels if analysis.harmonic is not None else ()
    for probe in getattr(stresses, "probes", ()):
        for level, summary in zip(levels, probe.per_level, strict=False):
            where = f"the {probe.probe} probe ({probe.frequency_hz:.4g} Hz), "
            cases.append((where + f"{level / STANDARD_GRAVITY:g} G", summary))
    label, largest = max(cases, key=lambda c: c[1].max_von_mises_pa)
    x_mm = largest.location_m[0] * 1e3
    return f" at {label}, x = {x_mm:.3g} mm"


def max_stress(analysis: Analysis) -> Check:
    """The largest von Mises stress of the run against the yield strength."""
    stresses = getattr(analysis, "stresses", None)
    if stresses is None:
        return _skipped("max_stress", "MPa", "stresses not computed in this run.")
    yield_pa = _yield_strength_pa(analysis)
    if yield_pa is None:
        return _skipped(
            "max_stress", "MPa",
            "the material has no yield strength; name a material (material: stainless-304) "
            "or give material.yield_strength.",
        )  # fmt: skip
    sigma = float(stresses.max_von_mises_pa)
    ok = sigma <= yield_pa
    sentence = (
        f"The largest von Mises stress (static 1 G, every probe and level) is "
        f"{sigma / 1e6:.4g} MPa{_where_largest(analysis, stresses)}, "
        f"{sigma / yield_pa * 100:.3g} % of the yield strength {yield_pa / 1e6:.4g} MPa: "
        + ("elastic." if ok else "the strip yields.")
    )
    return Check("max_stress", PASS if ok else WARN, sigma / 1e6, yield_pa / 1e6, "MPa", sentence)


def max_jerk(analysis: Analysis) -> Check:
    """The largest measurable jerk against the largest jerk of the levels in the band."""
    h = analysis.harmonic
    if h is None:
        return _skipped("max_jerk", "G/s", "no harmonic section.")
    measurable = h.calibration.max_jerk_G_s
    top, a_max = h.band.band_hz[1], _largest_level_g(analysis)
    largest = 2 * math.pi * top * a_max
    sentence = (
        f"The gyroscope's range lets the sensor measure jerks up to {measurable:.4g} G/s "
        f"({measurable * STANDARD_GRAVITY:.4g} m/s^3); the largest level in the band, "
        f"{a_max:g} G at {top:g} Hz, is a jerk of {largest:.4g} G/s"
    )
    if analysis.transient is not None:  # the record's own peak jerk must be measurable too
        peak = float(analysis.transient.metrics["peak_jerk_G_s"])
        sentence += f", the record's peak jerk {peak:.4g} G/s"
        largest = max(largest, peak)
    ok = measurable >= largest
    sentence += ": " + ("measurable." if ok else "beyond the measurable range.")
    return Check("max_jerk", PASS if ok else WARN, measurable, largest, "G/s", sentence)


CHECKS = (
    first_frequency,
    sj_flatness,
    gyro_range_in_band,
    gyro_range_at_resonance,
    max_stress,
    max_jerk,
)
"""Every check, in the order the reports list them."""


def checks(analysis: Analysis) -> list[Check]:
    """The verdicts of the design of ``analysis``."""
    return [check(analysis) for check in CHECKS]
