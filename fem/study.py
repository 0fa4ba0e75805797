"""Design studies: many variants of one case, each run by the beam model, a 3D model and
the closed forms, as Dask tasks; results in study.csv, study.md and f1.png.

A study file (YAML; keys are a contract, unknown keys are errors)::

    name: table1                  # optional; default: the file name without .yaml
    base: l35.yaml                # required; the base case, relative to the study file
    methods: [beam, hex20, formulas]  # optional; default [beam, <base's solid element>, formulas]
    vary:                         # either a grid: the cartesian product, first key slowest
      geometry.cantilever.length: [30 mm, 35 mm, 40 mm]
      geometry.cantilever.width: [15 mm, 20 mm]
    designs:                      # or an explicit list (each a mapping of case keys)
      - {geometry.cantilever.length: 30 mm, label: short}   # optional label per design
    overrides:                    # optional; applied to every design, before its own keys
      point_mass.position: ["{geometry.cantilever.length} - 5 mm", 0 mm,
                            "{geometry.cantilever.thickness} / 2"]
    output: results/table1        # optional; default results/<name> (relative to the cwd)

Keys are dotted case paths exactly as ``jerkfem run --set`` takes them
(``point_mass.position[0]`` addresses a list item); each design is the base case with
``KEY=VALUE`` overrides applied by the same code as ``--set``, then validated.

**Placeholders**: a string value may contain ``{dotted.key}``; it is replaced by that
key's value in the design's case (after all plain values are applied), as text, so
``"{geometry.cantilever.length} - 5 mm"`` becomes ``"35 mm - 5 mm"``, which the unit
parser evaluates. That keeps a mass "5 mm from the tip" while the length varies. Give
referenced values with units (a bare SI number would be mixed with "mm").

Per design and method (see :func:`run_design`): ``beam`` / ``hex20`` / ``hex8i`` /
``hex8`` run the whole pipeline (modal, static and the harmonic modal superposition)
with ``mesh.element`` set to that element; ``formulas`` evaluates the closed forms of
``fem.analytic``. A design that fails (bad value, solver error, a crashed worker) gets
its message in the ``error`` column; the other designs still run.
"""

from __future__ import annotations

import copy
import dataclasses
import itertools
import json
import logging
import math
import os
import re
import sys
import time
import uuid
from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from fem import analytic
from fem.case import (  # apply_override is the --set mechanism; load_yaml reads YAML 1.2
    TOP_KEYS,  # floats and refuses duplicate keys
    Case,
    apply_override,
    load_case,
    load_yaml,
    parse_case,
    read_text,
)
from fem.errors import CaseError, JerkfemError
from fem.sensor import G_ACCEL, band_statistics
from fem.solve.threads import single_threaded_blas
from fem.units import shown

SOLID_METHODS = ("hex20", "hex8i", "hex8")
FE_METHODS = ("beam", *SOLID_METHODS)
METHODS = (*FE_METHODS, "formulas")
STUDY_KEYS = ("name", "base", "methods", "vary", "designs", "overrides", "output")
CRITERION = (3.0, 5.0)
"""Paper Sec. 2.3: f1 should lie 3-5 times above the top of the measured band."""

_PATH = re.compile(r"[A-Za-z_][A-Za-z0-9_]*(?:\[\d+\])*(?:\.[A-Za-z_][A-Za-z0-9_]*(?:\[\d+\])*)*")
_STEP = re.compile(r"([A-Za-z_][A-Za-z0-9_]*)|\[(\d+)\]")
_PLACEHOLDER = re.compile(r"\{([^{}]*)\}")
_NAME = re.compile(r"[A-Za-z0-9][A-Za-z0-9._+-]{0,99}")
DEG = 180.0 / math.pi


# --------------------------------------------------------------------------- study file


@dataclass(frozen=True)
class Design:
    """One design point: 1-based ``index``, a ``label`` and its own case settings."""

    index: int
    label: str
    settings: dict[str, Any]
    where: str  # the study key the settings came from (for messages)


@dataclass(frozen=True)
class Study:
    """A validated study file."""

    name: str
    source: str
    base_path: Path
    base_raw: dict
    methods: tuple[str, ...]
    varied_keys: tuple[str, ...]
    designs: tuple[Design, ...]
    common: dict[str, Any]
    output: Path | None


def load_study(path: str | Path) -> Study:
    """Read and validate a study file (the base case must be a valid case by itself)."""
    path = Path(path)
    raw = load_yaml(read_text(path), repr(str(path)))
    stem = re.sub(r"[^A-Za-z0-9._+-]", "_", path.stem) or "study"
    return parse_study(raw, source=str(path), root=path.resolve().parent, default_name=stem)


def parse_study(
    raw: Any, source: str = "<dict>", root: Path | None = None, default_name: str = "study"
) -> Study:
    """Validate a raw study mapping; ``root`` is the directory ``base`` is relative to."""
    if not isinstance(raw, dict):
        raise CaseError("", f"{source}: a study file must be a mapping with keys base and vary.")
    for k in raw:
        if k not in STUDY_KEYS:
            raise CaseError(str(k), f"unknown study key; allowed: {', '.join(STUDY_KEYS)}.")
    name = raw.get("name", default_name)
    if not isinstance(name, str) or not _NAME.fullmatch(name):
        raise CaseError("name", f"expected a short name such as 'table1', got {shown(name)}.")
    if not isinstance(raw.get("base"), str) or not raw["base"].strip():
        raise CaseError("base", "required: the base case file, such as 'l35.yaml'.")
    base_path = (Path(root or ".") / raw["base"]).resolve()
    try:
        base_raw = load_case(base_path).raw
    except CaseError as exc:
        raise CaseError("base", f"the base case {str(base_path)!r} is not valid ({exc})") from None
    base_element = base_raw.get("mesh", {}).get("element")
    default_solid = base_element if base_element in SOLID_METHODS else "hex20"
    methods = raw.get("methods")
    if methods is None:
        methods = ["beam", default_solid, "formulas"]
    if (
        not isinstance(methods, list)
        or not methods
        or any(m not in METHODS for m in methods)
        or len(set(methods)) != len(methods)
    ):
        raise CaseError(
            "methods",
            f"expected a list of distinct methods from {', '.join(METHODS)}, got {shown(methods)}.",
        )
    common = _settings(raw.get("overrides") or {}, "overrides", allow_label=False)
    has_vary, has_designs = raw.get("vary") is not None, raw.get("designs") is not None
    if has_vary == has_designs:
        raise CaseError("vary", "give either vary (a grid) or designs (a list), exactly one.")
    if has_vary:
        grid = _settings(raw["vary"], "vary", allow_label=False)
        for k, values in grid.items():
            if not isinstance(values, list) or not values:
                raise CaseError(f"vary.{k}", f"expected a non-empty list of values, got "
                                f"{shown(values)}.")  # fmt: skip
        keys = tuple(grid)
        designs = tuple(
            Design(i + 1, str(i + 1), dict(zip(keys, combo, strict=True)), "vary")
            for i, combo in enumerate(itertools.product(*(grid[k] for k in keys)))
        )
    else:
        items = raw["designs"]
        if not isinstance(items, list) or not items:
            raise CaseError(
                "designs", f"expected a non-empty list of mappings, got {shown(items)}."
            )
        designs_l, keys_l = [], []
        for i, item in enumerate(items):
            where = f"designs[{i}]"
            s = _settings(item, where, allow_label=True)
            label = s.pop("label", str(i + 1))
            if not isinstance(label, (str, int)):
                raise CaseError(f"{where}.label", f"expected a short text, got {shown(label)}.")
            if not s:
                raise CaseError(where, "a design needs at least one case key to set.")
            designs_l.append(Design(i + 1, str(label), s, where))
            keys_l += [k for k in s if k not in keys_l]
        designs, keys = tuple(designs_l), tuple(keys_l)
    output = raw.get("output")
    if output is not None and (not isinstance(output, str) or not output.strip()):
        raise CaseError("output", f"expected a directory such as 'results/table1', got "
                        f"{shown(output)}.")  # fmt: skip
    return Study(
        name=name, source=source, base_path=base_path, base_raw=base_raw,
        methods=tuple(methods), varied_keys=keys, designs=designs, common=common,
        output=None if output is None else Path(output),
    )  # fmt: skip


def _settings(value: Any, where: str, allow_label: bool) -> dict[str, Any]:
    """A mapping of dotted case keys (checked for syntax and a known top-level key)."""
    if not isinstance(value, dict):
        raise CaseError(where, f"expected a mapping of case keys to values, got {shown(value)}.")
    out: dict[str, Any] = {}
    for k, v in value.items():
        if allow_label and k == "label":
            out[k] = v
            continue
        if not isinstance(k, str) or not _PATH.fullmatch(k):
            raise CaseError(
                f"{where}.{k}", "is not a case key path; write it like "
                "'geometry.cantilever.length' or 'point_mass.position[0]'.",
            )  # fmt: skip
        top = _STEP.match(k).group(1)
        if top not in TOP_KEYS:
            raise CaseError(
                f"{where}.{k}", f"{top!r} is not a case section; use one of {', '.join(TOP_KEYS)}."
            )
        out[k] = v
    return out


# --------------------------------------------------------------------------- overrides


def _yaml_value(value: Any, where: str = "") -> str:
    """A value as YAML flow text (JSON is YAML) for a ``KEY=VALUE`` override."""
    try:
        return json.dumps(value, ensure_ascii=False, allow_nan=False)
    except (TypeError, ValueError):
        raise CaseError(
            where, f"{shown(value)} is not a case value; write a number, text or a list."
        ) from None


def _has_placeholder(value: Any) -> bool:
    if isinstance(value, str):
        return bool(_PLACEHOLDER.search(value))
    if isinstance(value, list):
        return any(_has_placeholder(v) for v in value)
    if isinstance(value, dict):
        return any(_has_placeholder(v) for v in value.values())
    return False


def _lookup(raw: Any, path: str, where: str) -> Any:
    node = raw
    for name, index in _STEP.findall(path):
        if name:
            if not isinstance(node, dict) or name not in node:
                raise CaseError(where, f"the placeholder {{{path}}} names a key the case lacks.")
            node = node[name]
        else:
            i = int(index)
            if not isinstance(node, list) or i >= len(node):
                raise CaseError(where, f"the placeholder {{{path}}} names a missing list item.")
            node = node[i]
    return node


def _substitute(value: Any, raw: dict, where: str) -> Any:
    if isinstance(value, list):
        return [_substitute(v, raw, f"{where}[{i}]") for i, v in enumerate(value)]
    if isinstance(value, dict):
        return {k: _substitute(v, raw, f"{where}.{k}") for k, v in value.items()}
    if not isinstance(value, str):
        return value
    whole = _PLACEHOLDER.fullmatch(value.strip())
    if whole and _PATH.fullmatch(whole.group(1).strip()):
        found = _lookup(raw, whole.group(1).strip(), where)
        if _has_placeholder(found):
            raise CaseError(where, f"the placeholder {value!r} refers to another placeholder.")
        return copy.deepcopy(found)

    def text(match: re.Match) -> str:
        key = match.group(1).strip()
        if not _PATH.fullmatch(key):
            raise CaseError(where, f"{{{key}}} is not a case key path such as "
                            "{geometry.cantilever.length}.")  # fmt: skip
        found = _lookup(raw, key, where)
        if isinstance(found, (dict, list)) or _has_placeholder(found):
            raise CaseError(where, f"the placeholder {{{key}}} must name a single value.")
        return str(found)

    return _PLACEHOLDER.sub(text, value)


def design_overrides(study: Study, design: Design) -> list[str]:
    """The design's ``KEY=VALUE`` overrides (common first, then its own), placeholders
    resolved against the design's case. Raises CaseError naming the study key."""
    items = [(f"overrides.{k}", k, v) for k, v in study.common.items()]
    items += [(f"{design.where}.{k}", k, v) for k, v in design.settings.items()]
    raw = copy.deepcopy(study.base_raw)
    for where, key, value in items:
        if not _has_placeholder(value):
            try:
                apply_override(raw, f"{key}={_yaml_value(value, where)}")
            except CaseError as exc:
                raise CaseError(where, exc.message) from None
    out = []
    for where, key, value in items:
        if _has_placeholder(value):
            value = _substitute(value, raw, where)
        out.append(f"{key}={_yaml_value(value, where)}")
    return out


def case_with(base: str | Path | Mapping, overrides: Sequence[str], source: str = "") -> Case:
    """The base case (a file, or a raw mapping as read from one) with ``--set`` overrides."""
    if not isinstance(base, Mapping):
        return load_case(base, overrides)
    raw = copy.deepcopy(dict(base))
    for text in overrides:
        apply_override(raw, text)
    return parse_case(raw, source=source or "<study>")


# --------------------------------------------------------------------------- one design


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
    """Closed forms (fem.analytic): Eq. 26, exact Euler-Bernoulli, Eq. 23 band S_j."""
    s, mat, pm = case.geometry.cantilever, case.material, case.point_mass
    EI = mat.youngs_modulus * analytic.rectangle_second_moment(s.width, s.thickness)
    mu = mat.density * s.width * s.thickness
    m1 = pm.mass if pm else 0.0
    a = float(np.clip(pm.position[0], 1e-9 * s.length, s.length)) if pm else s.length
    out: dict[str, Any] = {
        "f1_hz_eq26": analytic.eq26_frequency_hz(
            s.length, s.width, s.thickness, mat.youngs_modulus, mat.density, m1
        ),
        "f1_hz_eq26_as_tabulated": (
            analytic.eq26_as_tabulated_hz(
                s.length,
                s.width,
                s.thickness,
                mat.youngs_modulus,
                mat.density,
                m1,
                mass_offset_from_tip=s.length - a,
            )
            if pm and a < s.length
            else None
        ),  # fmt: skip
        "f1_hz_euler_bernoulli": analytic.cantilever_point_mass_frequency_hz(
            s.length, EI, mu, m1, a
        ),
        "f1_hz_euler_bernoulli_mass_at_tip": analytic.cantilever_point_mass_frequency_hz(
            s.length, EI, mu, m1, s.length
        ),
        "f1_hz_euler_bernoulli_plate_modulus": analytic.cantilever_point_mass_frequency_hz(
            s.length, EI / (1 - mat.poisson_ratio**2), mu, m1, a
        ),
    }
    fn = out["f1_hz_euler_bernoulli"]
    theta = abs(analytic.static_slope(a, s.length, EI, mu, m1, a, 1.0))  # rad per m/s^2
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
    an = analyse(c)
    f1 = float(an.modal.frequencies_hz[0])
    out: dict[str, Any] = {f"f1_hz_{method}": f1}
    h = an.harmonic
    if h is not None:
        gyro_mV = case.sensor.gyro_sensitivity * (math.pi / 180.0) * 1e3
        out[f"S_j_band_mean_deg_s_per_G_s_{method}"] = float(h.band.mean)
        out[f"S_j_band_mean_mV_per_G_s_{method}"] = float(h.band.mean * gyro_mV)
        out[f"max_jerk_G_s_{method}"] = float(h.calibration.max_jerk_G_s)
    ratio, ok = _criterion(f1, case.sensor.band_hz[1])
    out[f"f1_over_band_top_{method}"] = ratio
    out[f"meets_criterion_{method}"] = ok
    out[f"n_dofs_{method}"] = int(an.model.n_dofs)
    out[f"time_s_{method}"] = time.perf_counter() - t0
    return out


def paper_columns(case: Case) -> dict[str, Any]:
    """Paper Table 1 values when the design is one of its 18 (5 g, 5 mm from the tip)."""
    s, pm = case.geometry.cantilever, case.point_mass
    if pm is None or abs(pm.mass - 5e-3) > 1e-9 or abs(s.length - pm.position[0] - 5e-3) > 1e-9:
        return {}
    dims = (s.length * 1e3, s.width * 1e3, s.thickness * 1e3)
    for k, d in enumerate(analytic.TABLE1_DESIGNS_MM):
        if all(abs(a - b) < 1e-6 for a, b in zip(dims, d, strict=True)):
            return {
                "paper_model": k + 1,
                "f1_hz_paper_eq26": analytic.TABLE1_EQ26_HZ[k],
                "f1_hz_paper_fea": analytic.TABLE1_FEA_HZ[k],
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


# --------------------------------------------------------------------------- runners


@dataclass(frozen=True)
class Task:
    design: Design
    overrides: tuple[str, ...] | None  # None: the overrides themselves failed
    error: str = ""


def tasks_of(study: Study) -> list[Task]:
    """Resolved overrides per design (a placeholder error fails only that design)."""
    out = []
    for d in study.designs:
        try:
            out.append(Task(d, tuple(design_overrides(study, d))))
        except CaseError as exc:
            out.append(Task(d, None, _message(exc)))
    return out


def _row(study: Study, task: Task, result: dict[str, Any] | None, error: str = "") -> dict:
    row: dict[str, Any] = {"design": task.design.index, "label": task.design.label}
    for k in study.varied_keys:
        v = task.design.settings.get(k)
        row[k] = "" if v is None else v if isinstance(v, str) else json.dumps(v, default=str)
    row.update(result or {})
    if error or task.error:
        row["error"] = error or task.error
    return row


def _progress(total: int, enabled: bool, desc: str):
    from tqdm import tqdm

    return tqdm(total=total, disable=not enabled, file=sys.stderr, desc=desc, unit="design")


def run_serial(study: Study, progress: bool = False) -> list[dict]:
    """All designs one after the other in this process."""
    rows = []
    tasks = tasks_of(study)
    with _progress(len(tasks), progress, study.name) as bar:
        for t in tasks:
            res = None
            if t.overrides is not None:
                res = run_design(study.base_raw, t.overrides, study.methods)
            rows.append(_row(study, t, res))
            bar.update()
    return rows


def local_cluster(n_workers: int | None = None):
    """A LocalCluster of single-threaded worker processes (default: one per core)."""
    from dask.distributed import LocalCluster

    return LocalCluster(
        n_workers=n_workers or os.cpu_count() or 1, threads_per_worker=1, processes=True,
        dashboard_address=None, silence_logs=logging.ERROR,
        env={"NUMBA_NUM_THREADS": "1", "OMP_NUM_THREADS": "1", "OPENBLAS_NUM_THREADS": "1"},
    )  # fmt: skip


def run_dask(
    study: Study,
    scheduler: str | None = None,
    n_workers: int | None = None,
    progress: bool = False,
    client=None,
) -> list[dict]:
    """All designs as Dask tasks: on ``client``, on the cluster at ``scheduler``
    (``tcp://host:port``), or on a new local cluster; rows come back in design order."""
    from dask.distributed import Client, as_completed

    own_cluster = None
    own_client = None
    if client is None:
        if scheduler:
            try:
                own_client = Client(scheduler, timeout="20s")
            except (OSError, TimeoutError) as exc:
                raise JerkfemError(
                    f"cannot reach the Dask scheduler at {scheduler!r} ({exc}); check "
                    "--scheduler (tcp://host:port) and that the scheduler is running."
                ) from None
        else:
            own_cluster = local_cluster(n_workers)
            own_client = Client(own_cluster)
        client = own_client
    try:
        tasks = tasks_of(study)
        todo = [t for t in tasks if t.overrides is not None]
        token = uuid.uuid4().hex[:8]
        futures = client.map(
            run_design, [study.base_raw] * len(todo), [list(t.overrides) for t in todo],
            [list(study.methods)] * len(todo),
            key=[f"jerkfem-design-{t.design.index}-{token}" for t in todo], pure=False,
        )  # fmt: skip
        with _progress(len(tasks), progress, study.name) as bar:
            bar.update(len(tasks) - len(todo))
            for _ in as_completed(futures):
                bar.update()
        by_index = {}
        for t, fut in zip(todo, futures, strict=True):
            try:
                by_index[t.design.index] = (fut.result(), "")
            except Exception as exc:  # noqa: BLE001 - a worker died or the task was lost
                by_index[t.design.index] = (None, _message(exc))
        rows = []
        for t in tasks:
            res, err = by_index.get(t.design.index, (None, ""))
            rows.append(_row(study, t, res, err))
        return rows
    finally:
        if own_client is not None:
            own_client.close()
        if own_cluster is not None:
            own_cluster.close()


# --------------------------------------------------------------------------- outputs


def columns_of(study: Study, rows: Sequence[dict]) -> list[str]:
    """The column order of study.csv: ids, varied keys, inputs, methods, paper, error."""
    cols = ["design", "label", *study.varied_keys]
    cols += ["length_mm", "width_mm", "thickness_mm", "mass_g", "mass_x_mm", "band_top_hz"]
    if any("paper_model" in r for r in rows):
        cols += ["paper_model", "f1_hz_paper_eq26", "f1_hz_paper_fea"]
    for m in study.methods:
        if m == "formulas":
            cols += [
                "f1_hz_eq26", "f1_hz_eq26_as_tabulated", "f1_hz_euler_bernoulli",
                "f1_hz_euler_bernoulli_mass_at_tip", "f1_hz_euler_bernoulli_plate_modulus",
                "S_j_band_mean_deg_s_per_G_s_eq23", "max_jerk_G_s_eq23",
                "f1_over_band_top_euler_bernoulli", "meets_criterion_euler_bernoulli",
            ]  # fmt: skip
        else:
            cols += [
                f"f1_hz_{m}", f"S_j_band_mean_deg_s_per_G_s_{m}", f"S_j_band_mean_mV_per_G_s_{m}",
                f"max_jerk_G_s_{m}", f"f1_over_band_top_{m}", f"meets_criterion_{m}",
                f"n_dofs_{m}", f"time_s_{m}",
            ]  # fmt: skip
    return [*cols, "error"]


def _cell(v: Any) -> str:
    if v is None:
        return ""
    if isinstance(v, bool):
        return "true" if v else "false"
    if isinstance(v, float):
        return f"{v:.10g}" if math.isfinite(v) else ""
    return str(v)


def write_study_csv(path: Path, study: Study, rows: Sequence[dict]) -> None:
    from fem.io.files import write_csv

    cols = columns_of(study, rows)
    write_csv(path, {c: [_cell(r.get(c)) for r in rows] for c in cols})


def _primary(study: Study) -> str | None:
    fe = [m for m in study.methods if m in SOLID_METHODS] or [
        m for m in study.methods if m == "beam"
    ]
    return fe[0] if fe else None


def _fmt(v: Any, digits: int = 5) -> str:
    if v is None or v == "":
        return ""
    if isinstance(v, bool):
        return "yes" if v else "no"
    if isinstance(v, float):
        return f"{v:.{digits}g}"
    return str(v)


def _pct(a: Any, b: Any) -> str:
    if not isinstance(a, float) or not isinstance(b, float) or b == 0:
        return ""
    return f"{(a / b - 1) * 100:+.1f}%"


def study_markdown(study: Study, rows: Sequence[dict], elapsed_s: float | None = None) -> str:
    """study.md: one row per design, every method's f1, S_j, max jerk and the criterion."""
    fe = [m for m in study.methods if m in FE_METHODS]
    formulas = "formulas" in study.methods
    paper = any("paper_model" in r for r in rows)
    prim = _primary(study)
    head = ["#", "L (mm)", "W (mm)", "t (mm)", "m (g) @ x (mm)"]
    head += [f"f1 {m} (Hz)" for m in fe]
    if formulas:
        head += ["f1 EB exact (Hz)", "f1 Eq. 26 (Hz)"]
    if paper:
        head += ["paper Eq. 26 (Hz)", "paper FEA (Hz)"]
        if prim:
            head += [f"{prim} vs paper FEA"]
    sj_methods = [*fe, *(["eq23"] if formulas else [])]
    head += [f"S_j {m}" for m in sj_methods]
    head += [f"max jerk {m} (G/s)" for m in ([prim] if prim else (["eq23"] if formulas else []))]
    crit = prim or ("euler_bernoulli" if formulas else None)
    if crit:
        head += [f"f1/f_band ({crit})", "3-5x?"]
    head += ["error"]
    lines = ["| " + " | ".join(head) + " |", "|" + "---|" * len(head)]
    for r in rows:
        mass = ""
        if "mass_g" in r:
            mass = f"{_fmt(r.get('mass_g'), 3)} @ {_fmt(r.get('mass_x_mm'), 4)}"
        ident = str(r["design"])
        if r["label"] != ident:
            ident += f" ({r['label']})"
        cells = [ident, _fmt(r.get("length_mm"), 4), _fmt(r.get("width_mm"), 4),
                 _fmt(r.get("thickness_mm"), 4), mass]  # fmt: skip
        cells += [_fmt(r.get(f"f1_hz_{m}")) for m in fe]
        if formulas:
            cells += [_fmt(r.get("f1_hz_euler_bernoulli")), _fmt(r.get("f1_hz_eq26"))]
        if paper:
            cells += [_fmt(r.get("f1_hz_paper_eq26")), _fmt(r.get("f1_hz_paper_fea"))]
            if prim:
                cells += [_pct(r.get(f"f1_hz_{prim}"), r.get("f1_hz_paper_fea"))]
        cells += [_fmt(r.get(f"S_j_band_mean_deg_s_per_G_s_{m}"), 4) for m in sj_methods]
        if prim:
            cells += [_fmt(r.get(f"max_jerk_G_s_{prim}"), 4)]
        elif formulas:
            cells += [_fmt(r.get("max_jerk_G_s_eq23"), 4)]
        if crit:
            cells += [_fmt(r.get(f"f1_over_band_top_{crit}"), 3),
                      _fmt(r.get(f"meets_criterion_{crit}"))]  # fmt: skip
        cells += [str(r.get("error") or "").replace("|", "/")]
        lines.append("| " + " | ".join(cells) + " |")
    failed = [r for r in rows if r.get("error")]
    out = [
        f"# jerkfem study: {study.name}",
        "",
        f"Base case `{study.base_path.name}`, {len(rows)} designs, methods "
        f"{', '.join(study.methods)}"
        + (f"; {len(failed)} design(s) reported an error" if failed else "")
        + (f"; {elapsed_s:.1f} s wall time" if elapsed_s is not None else "")
        + ".",
        "",
        "S_j is the mean jerk sensitivity over the sensor band in (deg/s)/(G/s) (FE: harmonic "
        "modal superposition; eq23: paper Eq. 23 with the exact Euler–Bernoulli f1 and the "
        "static slope at the mass). Max jerk = gyroscope range / largest S_j in the band. "
        f"The paper's design criterion (Sec. 2.3) asks for f1 = {CRITERION[0]:g}–"
        f"{CRITERION[1]:g} x the band's upper edge. f1 EB exact: Euler–Bernoulli with the mass "
        "where the case puts it; f1 Eq. 26: the paper's Eq. 26 as printed.",
        "",
        *lines,
        "",
    ]
    return "\n".join(out)


def _numeric(value: Any) -> tuple[float, str] | None:
    """(magnitude, unit text) of a scalar design value, or None (lists, text)."""
    from fem.units import ureg

    if isinstance(value, bool):
        return None
    if isinstance(value, (int, float)):
        return float(value), ""
    if isinstance(value, str):
        try:
            q = ureg.Quantity(value)
        except Exception:  # noqa: BLE001 - not a quantity: not plottable
            return None
        if hasattr(q, "magnitude"):
            return float(q.magnitude), f"{q.units:~}"
        return float(q), ""
    return None


def plot_f1(path: Path, study: Study, rows: Sequence[dict]) -> None:
    """f1 against each varied scalar key (one panel each), every method, criterion band."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    series = [(f"f1_hz_{m}", m) for m in study.methods if m in FE_METHODS]
    if "formulas" in study.methods:
        series += [("f1_hz_euler_bernoulli", "Euler–Bernoulli"), ("f1_hz_eq26", "Eq. 26")]
    if any("paper_model" in r for r in rows):
        series += [("f1_hz_paper_fea", "paper FEA")]
    keys = []
    for k in study.varied_keys:
        vals = [_numeric(r.get(k)) for r in rows]
        if all(v is not None for v in vals) and len({v[1] for v in vals}) == 1:
            keys.append((k, vals))
    if not keys:
        keys = [("design", [(float(r["design"]), "") for r in rows])]
    fig, axes = plt.subplots(1, len(keys), figsize=(4.2 * len(keys), 4.0), squeeze=False)
    markers = "osD^v<>"
    band_top = next((r["band_top_hz"] for r in rows if "band_top_hz" in r), None)
    for ax, (k, vals) in zip(axes[0], keys, strict=True):
        x = np.array([v[0] for v in vals])
        others = [o for o, _ in keys if o != k]
        groups: dict[tuple, list[int]] = {}
        for i, r in enumerate(rows):
            groups.setdefault(tuple(str(r.get(o)) for o in others), []).append(i)
        for j, (col, label) in enumerate(series):
            y = np.array([r.get(col) if isinstance(r.get(col), float) else np.nan for r in rows])
            color = f"C{j}"
            ax.scatter(x, y, marker=markers[j % len(markers)], color=color, label=label, s=22)
            for idx in groups.values():
                idx = sorted(idx, key=lambda i: x[i])
                ax.plot(x[idx], y[idx], color=color, lw=0.7, alpha=0.5)
        if band_top:
            ax.axhspan(CRITERION[0] * band_top, CRITERION[1] * band_top, color="g", alpha=0.12,
                       label=f"{CRITERION[0]:g}–{CRITERION[1]:g} x band top")  # fmt: skip
        unit = vals[0][1]
        ax.set_xlabel(f"{k}" + (f" ({unit})" if unit else ""))
        ax.set_ylabel("first natural frequency f1 (Hz)")
        ax.set_yscale("log")
        ax.grid(True, which="both", alpha=0.3)
    axes[0][0].legend(fontsize=7)
    fig.suptitle(f"{study.name}: f1 by method")
    fig.tight_layout()
    fig.savefig(path, dpi=120)  # into a staging directory
    plt.close(fig)


def write_study(
    directory: Path, study: Study, rows: Sequence[dict], elapsed_s: float | None = None
) -> None:
    """study.csv, study.md and f1.png into ``directory`` (a staging directory)."""
    from fem.io.staging import write_text

    d = Path(directory)
    write_study_csv(d / "study.csv", study, rows)
    write_text(d / "study.md", study_markdown(study, rows, elapsed_s))
    plot_f1(d / "f1.png", study, rows)
