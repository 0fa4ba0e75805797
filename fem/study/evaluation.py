"""One design point: the case, then each method's columns (pipeline or closed forms)."""

from __future__ import annotations

import dataclasses
import math
import re
import time
from collections.abc import Mapping, Sequence
from pathlib import Path
from typing import TYPE_CHECKING, Any

import numpy as np

from fem import analytic, closed_forms
from fem.case import Case
from fem.errors import CaseError, JerkfemError
from fem.references import paper_l35, reference_of
from fem.sensor import G_ACCEL, band_statistics
from fem.solve.threads import single_threaded_blas
from fem.study.constants import CRITERION, DEG
from fem.study.placeholders import case_with

if TYPE_CHECKING:
    from fem.pipeline import Analysis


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


#: the summary keys behind a finite-element method's study columns
FE_KEYS = {
    "f1_hz": "modal.frequencies_hz[0]",
    "S_j_band_mean_deg_s_per_G_s": "sensitivity.S_j_band_mean_deg_s_per_G_s",
    "S_j_band_mean_mV_per_G_s": "sensitivity.S_j_band_mean_mV_per_G_s",
    "max_jerk_G_s": "calibration.max_jerk_G_s",
    "n_dofs": "model.n_dofs",
}


def fe_columns(case: Case, method: str) -> dict[str, Any]:
    """f1, band S_j, max jerk and the criterion of ``case`` with ``mesh.element =
    method``, by :func:`evaluate_keys` (one mode, one factorization, no sweep)."""
    c = dataclasses.replace(case, mesh=dataclasses.replace(case.mesh, element=method))
    t0 = time.perf_counter()
    wanted = FE_KEYS if case.harmonic is not None else ("f1_hz", "n_dofs")
    keys = [FE_KEYS[col] for col in wanted]
    values = evaluate_keys(c, keys)
    out: dict[str, Any] = {
        f"{col}_{method}": values[k] for col, k in FE_KEYS.items() if k in values
    }
    f1 = out[f"f1_hz_{method}"]
    ratio, ok = _criterion(f1, case.sensor.band_hz[1])
    out[f"f1_over_band_top_{method}"] = ratio
    out[f"meets_criterion_{method}"] = ok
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


def design_base_key(base: str | Path | Mapping, overrides: Sequence[str] | None) -> str:
    """The :func:`fem.solve.substructure.base_key` of a design given as
    :func:`run_design` takes it (``""`` when its case does not load: that design fails
    in its row anyway). Runners sort designs by it (stably) so that designs sharing a
    clamping base run one after another in one worker, which then factors the base once
    (:mod:`fem.solve.substructure`)."""
    from fem.solve.substructure import base_key

    if overrides is None:
        return ""
    try:
        return base_key(case_with(base, overrides))
    except Exception:  # noqa: BLE001 - reported by run_design in the row
        return ""


# --------------------------------------------------------------------------- summary keys

#: summary sections (dotted prefixes) :func:`fem.study.lean.lean_analysis` answers exactly
#: as the whole run would (S_j and the calibration within 1e-6: one mode plus the static
#: residual); any other key runs the whole pipeline
LEAN_KEYS = (
    "case", "model", "modal", "static_1g.tip_deflection_mm", "static_1g.gyro_rotation_rad",
    "static_1g.gyro_rotation_deg", "sensitivity", "calibration", "references", "paper",
)  # fmt: skip
_STEP = re.compile(r"([A-Za-z_][A-Za-z0-9_]*)((?:\[\d+\])*)")


def _steps(key: str) -> list[str | int]:
    """``modal.frequencies_hz[0]`` -> ['modal', 'frequencies_hz', 0]."""
    out: list[str | int] = []
    for part in key.split("."):
        m = _STEP.fullmatch(part)
        if m is None:
            raise CaseError(
                key, "is not a summary key; write it as in summary.json, such as "
                "'modal.frequencies_hz[0]' or 'sensitivity.S_j_band_mean_deg_s_per_G_s'."
            )  # fmt: skip
        out.append(m.group(1))
        out += [int(i) for i in re.findall(r"\d+", m.group(2))]
    return out


def _lookup(data: Any, steps: Sequence[str | int]) -> Any:
    """The value at ``steps`` in a summary mapping, or KeyError."""
    for s in steps:
        if isinstance(s, int):
            if not isinstance(data, (list, tuple, np.ndarray)) or s >= len(data):
                raise KeyError(s)
            data = data[s]
        elif isinstance(data, dict) and s in data:
            data = data[s]
        else:
            raise KeyError(s)
    if isinstance(data, np.ndarray):
        return data.tolist()
    return data.item() if isinstance(data, np.generic) else data


def _is_lean(key: str) -> bool:
    return any(key == p or key.startswith((p + ".", p + "[")) for p in LEAN_KEYS)


def modes_needed(case: Case, keys: Sequence[str]) -> int:
    """The modes ``keys`` need: one (f1, S_j), mode k's index + 1 for a ``modal.*[k]``
    key, every mode of the case for a whole ``modal.*`` list."""
    need = 1
    for key in keys:
        steps = _steps(key)
        if steps[0] == "modal" and len(steps) >= 2 and steps[1] not in (
            "shift_rad2_s2", "max_relative_residual"
        ):  # fmt: skip
            need = max(need, steps[2] + 1 if len(steps) > 2 else case.modal.modes)
    return need


def cheapest_analysis(case: Case, keys: Sequence[str]) -> Analysis:
    """The least :class:`~fem.pipeline.Analysis` whose summary holds ``keys``: the lean
    analysis (:func:`fem.study.lean.lean_analysis`, the modes the keys need) when every
    key is one of :data:`LEAN_KEYS`, else the whole pipeline. ``jerkfem study`` and
    ``jerkfem fit`` both evaluate designs through it."""
    if all(_is_lean(k) for k in keys):
        from fem.study.lean import lean_analysis

        with single_threaded_blas():
            return lean_analysis(case, modes_needed(case, keys))
    from fem.pipeline import analyse

    return analyse(case)


def evaluate_keys(case: Case, keys: Sequence[str]) -> dict[str, Any]:
    """The values of summary.json ``keys`` (dotted, as in summary.json:
    ``modal.frequencies_hz[0]``, ``sensitivity.S_j_band_mean_deg_s_per_G_s``,
    ``calibration.max_jerk_G_s``, ``static_1g.tip_deflection_mm``, ...) for ``case``, at
    the least cost: keys of :data:`LEAN_KEYS` come from
    :func:`fem.study.lean.lean_analysis` (the modes they need, one factorization, one
    static solve, the band by one mode plus the static residual; the symbolic
    factorization reused across calls with the same mesh topology), any other key from
    the whole pipeline (:func:`fem.pipeline.analyse`). Values are plain Python (float,
    int, str, list). Raises CaseError(key, ...) for a key the case's summary does not
    have, and the pipeline's errors (CaseError, ModelError, SolverError) for a bad case.
    """
    from fem.io.outputs import summary

    keys = list(keys)
    steps = {k: _steps(k) for k in keys}
    data = summary(cheapest_analysis(case, keys), "")
    out: dict[str, Any] = {}
    for k in keys:
        try:
            out[k] = _lookup(data, steps[k])
        except KeyError:
            raise CaseError(
                k, "is not in this case's summary.json (see the README's list of summary "
                "keys; harmonic and calibration keys need a harmonic section)."
            ) from None  # fmt: skip
    return out
