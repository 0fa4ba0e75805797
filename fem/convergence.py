"""Mesh convergence studies: run one case over a sequence of refinements, per element.

Pure functions of plain data: :func:`refine` runs the modal and 1 G static analyses of a
case for each ``(in-plane size, thickness layers)`` step and returns one
:class:`ConvergenceRow` per mesh; :func:`richardson` and :func:`observed_rates` turn a
sequence of results into an extrapolated reference and observed convergence rates.

Rates are measured against the number of free DOFs N, the cost measure that matters:
an error e ~ C N^-s. For uniform 3D refinement by a factor r in h, N grows as r^3, so an
order-p element (e ~ h^p) shows s = p/3; refining only in-plane (fixed layers) N grows
as r^2 and s = p/2 while the in-plane error dominates.
"""

from __future__ import annotations

import copy
import math
import time
from collections.abc import Callable, Sequence
from dataclasses import asdict, dataclass
from pathlib import Path

import numpy as np
from scipy.optimize import brentq

from fem.case import Case, load_case, parse_case
from fem.elements import ELEMENTS

#: the quantities a convergence study tracks: key -> (label, unit)
QUANTITIES: dict[str, tuple[str, str]] = {
    "f1_hz": ("first natural frequency", "Hz"),
    "tip_mm_per_g": ("static tip deflection per G", "mm"),
    "rotation_deg_per_g": ("static gyroscope rotation per G", "deg"),
}

#: the paper's mesh (section 2.4.2): 1 mm quadratic hexahedra, one layer through 0.5 mm
PAPER_MESH = {"element": "hex20", "size_mm": 1.0, "layers": 1}


@dataclass(frozen=True)
class ConvergenceRow:
    """One mesh of a study: its size and the tracked quantities (absolute values)."""

    element: str
    size_mm: float
    layers: int
    n_dofs: int
    n_cells: int
    f1_hz: float
    tip_mm_per_g: float
    rotation_deg_per_g: float
    seconds: float

    def as_dict(self) -> dict:
        return asdict(self)


@dataclass(frozen=True)
class Extrapolation:
    """Richardson extrapolation of q(N) = q_inf + C N^-rate from the last three meshes.

    ``ok`` is False (and ``value`` the finest result) when the three results are not
    monotone, i.e. not yet in the asymptotic range.
    """

    value: float
    rate: float
    ok: bool
    n_used: tuple[int, int, int] | None = None


def case_source_raw(source: str | Path | dict, overrides: Sequence[str] = ()) -> dict:
    """The raw (validated) case mapping from a case file (with overrides) or a mapping."""
    if isinstance(source, dict):
        return copy.deepcopy(parse_case(source).raw)
    return copy.deepcopy(load_case(source, overrides).raw)


def refined_case(raw: dict, element: str, size: float, layers: int) -> Case:
    """``raw`` with the mesh set to ``element``, in-plane ``size`` (m) and ``layers``,
    modal analysis of one mode and no harmonic sweep (the study needs f1 and statics)."""
    r = copy.deepcopy(raw)
    mesh = dict(r.get("mesh") or {})
    mesh.pop("file", None)
    mesh.update(element=element, size=float(size), thickness_layers=int(layers))
    for key in ("size_x", "size_y"):
        mesh.pop(key, None)  # they would pin the in-plane size
    r["mesh"] = mesh
    r["modal"] = {"modes": 1, "shift": (r.get("modal") or {}).get("shift")}
    r["harmonic"] = None
    r.pop("calibration", None)
    return parse_case(r, source=str(raw.get("name", "<dict>")))


def run_one(case: Case) -> ConvergenceRow:
    """Modal (first mode) and 1 G static analysis of one refined case."""
    from fem.pipeline import analyse

    t0 = time.perf_counter()
    analysis = analyse(case)
    seconds = time.perf_counter() - t0
    m = case.mesh
    return ConvergenceRow(
        element=m.element,
        size_mm=float(m.size) * 1e3,
        layers=int(m.thickness_layers),
        n_dofs=int(analysis.model.n_dofs),
        n_cells=int(analysis.model.mesh.n_cells),
        f1_hz=float(analysis.modal.frequencies_hz[0]),
        tip_mm_per_g=float(analysis.static.tip_deflection) * 1e3,
        rotation_deg_per_g=float(np.degrees(analysis.static.gyro_rotation)),
        seconds=seconds,
    )


def refine(
    source: str | Path | dict,
    element: str,
    steps: Sequence[tuple[float, int]],
    overrides: Sequence[str] = (),
    echo: Callable[[str], None] | None = None,
) -> list[ConvergenceRow]:
    """Run ``source`` for each ``(size in m, layers)`` step with ``element``.

    A beam model has no thickness layers: steps that differ only in layers run once.
    """
    raw = case_source_raw(source, overrides)
    rows: list[ConvergenceRow] = []
    seen: set[tuple[float, int]] = set()
    for size, layers in steps:
        layers = 1 if ELEMENTS[element].cell_type == "line" else int(layers)  # no layers
        key = (round(float(size), 12), layers)
        if key in seen:
            continue
        seen.add(key)
        row = run_one(refined_case(raw, element, size, layers))
        rows.append(row)
        if echo:
            echo(
                f"  {element:6s} h={row.size_mm:g} mm layers={row.layers} N={row.n_dofs}: "
                f"f1={row.f1_hz:.4f} Hz tip={row.tip_mm_per_g:.6f} mm "
                f"rot={row.rotation_deg_per_g:.6f} deg ({row.seconds:.1f} s)"
            )
    return rows


def steps_from(sizes_m: Sequence[float], layers: Sequence[int]) -> list[tuple[float, int]]:
    """Pair sizes with layers: equal-length lists pair up, a single value of either
    repeats."""
    sizes = list(sizes_m)
    lay = list(layers)
    if len(lay) == 1:
        lay = lay * len(sizes)
    if len(sizes) == 1:
        sizes = sizes * len(lay)
    if len(sizes) != len(lay):
        raise ValueError(
            f"give as many layer counts as sizes (or one of either): {len(sizes)} sizes, "
            f"{len(lay)} layer counts."
        )
    return list(zip(sizes, lay, strict=True))


# --------------------------------------------------------------------------- analysis


def richardson(n: Sequence[float], q: Sequence[float]) -> Extrapolation:
    """Extrapolate q(N) = q_inf + C N^-s through the last three points (any N ratios).

    s solves (q1 - q2)/(q2 - q3) = (N1^-s - N2^-s)/(N2^-s - N3^-s); it exists (s > 0)
    only for a monotone, contracting sequence of differences.
    """
    n = np.asarray(n, float)
    q = np.asarray(q, float)
    if n.size < 3:
        return Extrapolation(float(q[-1]), math.nan, False)
    order = np.argsort(n)
    n1, n2, n3 = n[order][-3:]
    q1, q2, q3 = q[order][-3:]
    d1, d2 = q1 - q2, q2 - q3
    used = (int(n1), int(n2), int(n3))
    if d2 == 0.0:
        return Extrapolation(float(q3), math.inf, True, used)  # converged to round-off
    ratio = d1 / d2
    if not (n1 < n2 < n3) or ratio <= 0.0:
        return Extrapolation(float(q3), math.nan, False, used)
    a, b = math.log(n2 / n1), math.log(n3 / n2)

    def g(s: float) -> float:
        # (N1^-s - N2^-s)/(N2^-s - N3^-s) - ratio, scaled by N2^s (no overflow)
        return (math.exp(s * a) - 1.0) / (1.0 - math.exp(-s * b)) - ratio

    lo, hi = 1e-8, 1.0
    if g(lo) >= 0.0:  # the ratio is below the s -> 0 limit a/b: no positive rate
        return Extrapolation(float(q3), math.nan, False, used)
    while g(hi) < 0.0 and hi < 1e3:
        hi *= 2.0
    s = brentq(g, lo, hi, xtol=1e-14, rtol=1e-12)
    c = d2 / (n2**-s - n3**-s)
    return Extrapolation(float(q3 - c * n3**-s), float(s), True, used)


def observed_rates(n: Sequence[float], q: Sequence[float], reference: float) -> np.ndarray:
    """Observed rate s between consecutive meshes, -d ln|q - ref| / d ln N (NaN where
    an error is zero)."""
    n = np.asarray(n, float)
    e = np.abs(np.asarray(q, float) - reference)
    with np.errstate(divide="ignore", invalid="ignore"):
        s = -np.diff(np.log(e)) / np.diff(np.log(n))
    return np.where(np.isfinite(s), s, np.nan)


def relative_error(q: float, reference: float) -> float:
    """(q - reference) / |reference|."""
    return (q - reference) / abs(reference)


def summarize(
    rows_by_element: dict[str, list[ConvergenceRow]],
    reference_element: str = "hex20",
    references: dict[str, tuple[float, str]] | None = None,
) -> dict:
    """References and rates: for each quantity, the Richardson value of every element
    and the study's reference (from ``reference_element`` when it extrapolates, else
    the finest result of any element; or given as ``references[key] = (value, how)``,
    e.g. from another refinement family); per element and mesh, the error against the
    reference and the observed rate against DOFs."""
    out: dict = {"quantities": {}, "reference_element": reference_element}
    for key in QUANTITIES:
        per_el = {}
        for el, rows in rows_by_element.items():
            if rows:
                per_el[el] = richardson([r.n_dofs for r in rows], [getattr(r, key) for r in rows])
        ref = per_el.get(reference_element)
        if references and key in references:
            reference, how = references[key]
        elif ref is None or not ref.ok:
            finest = max((r for rows in rows_by_element.values() for r in rows),
                         key=lambda r: r.n_dofs)  # fmt: skip
            reference = float(getattr(finest, key))
            how = f"finest mesh ({finest.element}, N={finest.n_dofs}), no extrapolation"
        else:
            reference = ref.value
            how = f"Richardson on {reference_element}, N={ref.n_used}, rate {ref.rate:.2f}"
        errors = {}
        for el, rows in rows_by_element.items():
            n = [r.n_dofs for r in rows]
            q = [getattr(r, key) for r in rows]
            errors[el] = {
                "relative_error": [relative_error(v, reference) for v in q],
                "rates": observed_rates(n, q, reference).tolist(),
            }
        out["quantities"][key] = {
            "reference": reference,
            "reference_how": how,
            "richardson": {el: asdict(x) for el, x in per_el.items()},
            "errors": errors,
        }
    return out
