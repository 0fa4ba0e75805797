"""One design point: the case, then each method's columns (pipeline or closed forms)."""

from __future__ import annotations

import dataclasses
import math
import time
from collections.abc import Mapping, Sequence
from pathlib import Path
from typing import Any

import numpy as np

from fem import analytic, closed_forms
from fem.case import Case
from fem.constants import RAD_TO_DEG
from fem.errors import JerkfemError
from fem.references import paper_l35, reference_of
from fem.sensor import G_ACCEL, band_statistics
from fem.solve.threads import single_threaded_blas
from fem.study.constants import CRITERION, DEG
from fem.study.placeholders import case_with


def _ratio_at(case: Case, f_hz: float) -> float:
    """The damping ratio the case implies at frequency ``f_hz`` (0.02 without harmonic)."""
    if case.harmonic is None:
        return 0.02
    d = case.harmonic.damping
    if d.kind == "ratio":
        return float(d.ratio[0] if isinstance(d.ratio, tuple) else d.ratio)
    if d.kind == "structural":
        return 0.5 * float(d.structural)
    w = 2 * math.pi * f_hz
    return float((d.alpha or 0.0) / (2 * w) + (d.beta or 0.0) * w / 2)


def inputs_of(case: Case) -> dict[str, Any]:
    """The design's main dimensions, in the units people read."""
    s = case.geometry.cantilever
    pm = case.point_mass
    return {
        "length_mm": s.length * 1e3,
        "width_mm": s.width * 1e3,
        "thickness_mm": s.thickness * 1e3,
        "mass_g": pm.mass * 1e3 if pm else 0.0,
        "mass_x_mm": pm.position[0] * 1e3 if pm else None,
        "band_top_hz": case.sensor.band_hz[1],
    }


def _criterion(f1: float, band_top: float) -> tuple[float, bool]:
    ratio = f1 / band_top
    return ratio, bool(CRITERION[0] <= ratio <= CRITERION[1])


def formula_columns(case: Case) -> dict[str, Any]:
    """Closed forms (fem.closed_forms): Eq. 26, exact Euler-Bernoulli, Eq. 23 band S_j."""
    forms = closed_forms.evaluate(case)
    out: dict[str, Any] = {
        "f1_hz_eq26": forms.f1_hz_eq26_as_printed,
        "f1_hz_eq26_as_tabulated": forms.f1_hz_eq26_as_tabulated,
        "f1_hz_euler_bernoulli": forms.f1_hz_euler_bernoulli,
        "f1_hz_euler_bernoulli_mass_at_tip": forms.f1_hz_euler_bernoulli_mass_at_tip,
        "f1_hz_euler_bernoulli_plate_modulus": forms.f1_hz_euler_bernoulli_plate_modulus,
    }
    fn = forms.f1_hz_euler_bernoulli
    theta = forms.rotation_at_mass_rad_per_accel
    band = case.sensor.band_hz
    grid = np.geomspace(max(band[0], 1e-3), band[1], 400)
    sj = analytic.eq23_sj(grid, fn, _ratio_at(case, fn), theta) * G_ACCEL * DEG
    stats = band_statistics(grid, sj, band)
    out["S_j_band_mean_deg_s_per_G_s_eq23"] = stats.mean
    out["max_jerk_G_s_eq23"] = case.sensor.gyro_range * DEG / stats.maximum
    ratio, ok = _criterion(fn, band[1])
    out["f1_over_band_top_euler_bernoulli"] = ratio
    out["meets_criterion_euler_bernoulli"] = ok
    return {k: (None if v is None else float(v) if not isinstance(v, bool) else v)
            for k, v in out.items()}  # fmt: skip


def fe_columns(case: Case, method: str) -> dict[str, Any]:
    """Run the pipeline for ``case`` with ``mesh.element = method``; f1, S_j, max jerk."""
    from fem.pipeline import analyse

    c = dataclasses.replace(case, mesh=dataclasses.replace(case.mesh, element=method))
    t0 = time.perf_counter()
    analysis = analyse(c)
    f1 = float(analysis.modal.frequencies_hz[0])
    out: dict[str, Any] = {f"f1_hz_{method}": f1}
    h = analysis.harmonic
    if h is not None:
        gyro_mV = case.sensor.gyro_sensitivity / RAD_TO_DEG * 1e3
        out[f"S_j_band_mean_deg_s_per_G_s_{method}"] = float(h.band.mean)
        out[f"S_j_band_mean_mV_per_G_s_{method}"] = float(h.band.mean * gyro_mV)
        out[f"max_jerk_G_s_{method}"] = float(h.calibration.max_jerk_G_s)
    ratio, ok = _criterion(f1, case.sensor.band_hz[1])
    out[f"f1_over_band_top_{method}"] = ratio
    out[f"meets_criterion_{method}"] = ok
    out[f"n_dofs_{method}"] = int(analysis.model.n_dofs)
    out[f"time_s_{method}"] = time.perf_counter() - t0
    return out


def paper_columns(case: Case) -> dict[str, Any]:
    """Paper Table 1 values when the case asks for the paper (``reference: paper-l35``)
    and the design is one of its 18 (5 g, 5 mm from the tip)."""
    s, pm = case.geometry.cantilever, case.point_mass
    offset = s.length - pm.position[0] if pm is not None else None
    if (
        reference_of(case) is not paper_l35
        or pm is None
        or abs(pm.mass - paper_l35.TABLE1_MASS_KG) > 1e-9
        or abs(offset - paper_l35.TABLE1_MASS_OFFSET_FROM_TIP_M) > 1e-9
    ):
        return {}
    dims = (s.length * 1e3, s.width * 1e3, s.thickness * 1e3)
    for k, d in enumerate(paper_l35.TABLE1_DESIGNS_MM):
        if all(abs(a - b) < 1e-6 for a, b in zip(dims, d, strict=True)):
            return {
                "paper_model": k + 1,
                "f1_hz_paper_eq26": paper_l35.TABLE1_EQ26_HZ[k],
                "f1_hz_paper_fea": paper_l35.TABLE1_FEA_HZ[k],
            }
    return {}


def _message(exc: BaseException) -> str:
    if isinstance(exc, JerkfemError):
        return " ".join(str(exc).split())
    return " ".join(f"internal error: {type(exc).__name__}: {exc}".split())


def run_design(
    base: str | Path | Mapping, overrides: Sequence[str], methods: Sequence[str]
) -> dict[str, Any]:
    """One design point as a row: inputs, then every method's columns, then ``error``.

    ``base`` is a case file or its raw mapping; ``overrides`` are ``KEY=VALUE`` strings
    as ``--set`` takes them. Never raises for a bad design: the message goes into the
    ``error`` column (per method, so the other methods' results are kept).
    """
    row: dict[str, Any] = {}
    errors: list[str] = []
    try:
        case = case_with(base, overrides)
    except Exception as exc:  # noqa: BLE001 - reported in the row
        row["error"] = _message(exc)
        return row
    row.update(inputs_of(case))
    row.update(paper_columns(case))
    for m in methods:
        try:
            with single_threaded_blas():
                row.update(formula_columns(case) if m == "formulas" else fe_columns(case, m))
        except Exception as exc:  # noqa: BLE001 - reported in the row
            errors.append(f"{m}: {_message(exc)}")
    row["error"] = "; ".join(errors)
    return row
