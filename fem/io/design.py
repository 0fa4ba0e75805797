"""The design a run shows, as a designer reads it: the strip and its base, the materials
(with their names and the source of every value), the gyroscope (mass, position,
coupling, its data and measurement chain), the damping and the method, the mesh.

:func:`design_summary` is the machine form (summary.json key ``design``);
:func:`design_rows` the table at the top of report.md, report.html and ``jerkfem
compare``; :func:`design_lines` the terminal summary's lines. All read the typed
``Analysis``.
"""

from __future__ import annotations

from typing import TYPE_CHECKING

from fem.case.build import CASE_FILE
from fem.constants import RAD_TO_DEG, STANDARD_GRAVITY
from fem.io.numbers import number

if TYPE_CHECKING:
    from fem.case import Case, Material
    from fem.pipeline import Analysis


def _mm(x: float | None) -> float | None:
    return None if x is None else x * 1e3


def _material(m: Material) -> dict:
    return {
        "name": getattr(m, "name", None),
        "youngs_modulus_gpa": m.youngs_modulus / 1e9,
        "poisson_ratio": m.poisson_ratio,
        "density_kg_m3": m.density,
        "yield_strength_mpa": _mpa(getattr(m, "yield_strength", None)),
        "sources": dict(getattr(m, "sources", ())),
    }


def _mpa(x: float | None) -> float | None:
    return None if x is None else x / 1e6


def _damping(case: Case) -> dict | None:
    h = case.harmonic
    if h is None:
        return None
    d = h.damping
    out: dict = {"model": d.kind, "method": h.method}
    if d.kind == "ratio":
        out["ratio"] = list(d.ratio) if isinstance(d.ratio, tuple) else d.ratio
    elif d.kind == "structural":
        out["loss_factor"] = d.structural
    else:
        out |= {"alpha_per_s": d.alpha, "beta_s": d.beta}
        if d.fit_frequencies_hz is not None:
            out |= {"ratio": d.ratio, "fit_frequencies_hz": list(d.fit_frequencies_hz)}
    return out


def design_summary(analysis: Analysis) -> dict:
    """The design in machine form (lengths in mm, masses in g, moduli in GPa, stresses in
    MPa, as the key names say)."""
    case, model = analysis.case, analysis.model
    strip, base = case.geometry.cantilever, case.geometry.base
    sensor = case.sensor
    pm = case.point_mass
    gyro: dict = {
        "sensitivity_mV_per_deg_s": sensor.gyro_sensitivity / RAD_TO_DEG * 1e3,
        "range_deg_s": sensor.gyro_range * RAD_TO_DEG,
        "axis": sensor.axis,
        "chain_preset": sensor.gyro_chain.preset,
    }
    if pm is not None:
        coupled = model.point_mass.coupled_nodes.size if model.point_mass is not None else None
        gyro |= {
            "mass_g": pm.mass * 1e3,
            "position_mm": [x * 1e3 for x in pm.position],
            "distance_from_tip_mm": (strip.length - pm.position[0]) * 1e3,
            "inertia_kg_m2": None if pm.inertia is None else list(pm.inertia),
            "coupling": pm.coupling,
            "pinball_radius_mm": pm.pinball_radius * 1e3,
            "surface": pm.surface,
            "coupled_nodes": None if coupled is None else int(coupled),
        }
    mesh = case.mesh
    h = case.harmonic
    return {
        "name": case.name,
        "strip_mm": {"length": strip.length * 1e3, "width": strip.width * 1e3,
                     "thickness": strip.thickness * 1e3},
        "base_mm": None if base is None else {
            "length": base.length * 1e3, "width": base.width * 1e3, "height": base.height * 1e3,
        },
        "material": _material(case.material),
        "base_material": _material(case.base_material),
        "gyroscope": gyro,
        "excitation": {
            "direction": None if h is None else h.direction,
            "band_hz": list(sensor.band_hz),
            "accelerations_g": None if h is None else [a / STANDARD_GRAVITY
                                                       for a in h.accelerations],
        },
        "damping": _damping(case),
        "mesh": {
            "element": model.element,
            "cell_type": model.mesh.cell_type,
            "file": mesh.file,
            "size_mm": _mm(mesh.size),
            "thickness_layers": mesh.thickness_layers if mesh.file is None else None,
            "base_size_mm": _mm(mesh.base_size) if mesh.file is None else None,
            "n_elements": model.mesh.n_cells,
            "n_nodes": model.mesh.n_nodes,
            "n_dofs": model.n_dofs,
        },
    }  # fmt: skip


def _n(x: float) -> str:
    return number(x, 4)


def _material_text(m: dict) -> str:
    values = (
        f"E {_n(m['youngs_modulus_gpa'])} GPa, nu {_n(m['poisson_ratio'])}, "
        f"rho {_n(m['density_kg_m3'])} kg/m^3, yield strength "
        + ("not given" if m["yield_strength_mpa"] is None
           else f"{_n(m['yield_strength_mpa'])} MPa")
    )  # fmt: skip
    return f"{m['name']}: {values}" if m["name"] else values


def _sources_text(m: dict) -> str:
    """Where the values come from, each distinct source once with the fields it gives."""
    by_source: dict[str, list[str]] = {}
    labels = {"youngs_modulus": "E", "poisson_ratio": "nu", "density": "rho",
              "yield_strength": "yield"}  # fmt: skip
    for field, source in m["sources"].items():
        by_source.setdefault(source, []).append(labels[field])
    if not by_source:
        return CASE_FILE
    if len(by_source) == 1:
        return next(iter(by_source))
    return "; ".join(f"{', '.join(f)}: {s}" for s, f in by_source.items())


def _damping_text(d: dict | None, applied: str | None) -> str:
    if d is None:
        return "no harmonic section"
    if d["model"] == "ratio":
        r = d["ratio"]
        value = (f"modal damping ratio {_n(r)}" if not isinstance(r, list)
                 else "modal damping ratios " + ", ".join(_n(x) for x in r))  # fmt: skip
    elif d["model"] == "structural":
        value = f"structural loss factor {_n(d['loss_factor'])}"
    else:
        value = f"Rayleigh alpha {_n(d['alpha_per_s'])} 1/s, beta {number(d['beta_s'], 4)} s"
        if "fit_frequencies_hz" in d:
            f1, f2 = d["fit_frequencies_hz"]
            value += f" (ratio {_n(d['ratio'])} at {f1:g} and {f2:g} Hz)"
    return value if applied is None else f"{value}; applied as: {applied}"


def design_rows(analysis: Analysis) -> tuple[list[str], list[list]]:
    """The design table: what, value, and where it comes from or what it means."""
    h = analysis.harmonic
    return design_table(design_summary(analysis), None if h is None else h.damping_note)


def design_table(d: dict, damping_note: str | None) -> tuple[list[str], list[list]]:
    """The design table of a :func:`design_summary` (``damping_note``: the damping as the
    sweep applied it, summary.json's ``harmonic.damping``)."""
    s, b = d["strip_mm"], d["base_mm"]
    rows: list[list] = [
        ["strip (length x width x thickness)",
         f"{_n(s['length'])} x {_n(s['width'])} x {_n(s['thickness'])} mm",
         "x from the clamped root to the tip, z through the thickness"],
        ["base (length x width x height)",
         "none: the strip's root is clamped" if b is None
         else f"{_n(b['length'])} x {_n(b['width'])} x {_n(b['height'])} mm",
         "its bottom face is fixed"],
        ["strip material", _material_text(d["material"]), _sources_text(d["material"])],
    ]  # fmt: skip
    if d["base_material"] != d["material"]:
        rows.append(["base material", _material_text(d["base_material"]),
                     _sources_text(d["base_material"])])  # fmt: skip
    else:
        rows.append(["base material", "the strip's", ""])
    g = d["gyroscope"]
    if "mass_g" in g:
        x, y, z = g["position_mm"]
        rows += [
            ["gyroscope mass", f"{_n(g['mass_g'])} g",
             "a point mass" + ("" if g["inertia_kg_m2"] is None else " with rotary inertia "
                               + ", ".join(number(v, 3) for v in g["inertia_kg_m2"])
                               + " kg m^2")],
            ["gyroscope position", f"({_n(x)}, {_n(y)}, {_n(z)}) mm",
             f"{_n(g['distance_from_tip_mm'])} mm from the tip"],
            ["gyroscope coupling",
             f"{g['coupling']}, pinball radius {_n(g['pinball_radius_mm'])} mm, "
             f"{g['surface']} surface",
             "" if g["coupled_nodes"] is None else
             f"{g['coupled_nodes']} node{'s' if g['coupled_nodes'] != 1 else ''} coupled"],
        ]  # fmt: skip
    else:
        rows.append(["gyroscope mass", "none (no point_mass section)", ""])
    rows += [
        ["gyroscope data",
         f"{_n(g['sensitivity_mV_per_deg_s'])} mV/(deg/s), range ±{_n(g['range_deg_s'])} "
         f"deg/s, axis {g['axis']}",
         f"measurement chain preset {g['chain_preset']}"],
    ]  # fmt: skip
    e = d["excitation"]
    if e["direction"] is not None:
        levels = ", ".join(number(a, 3) for a in e["accelerations_g"])
        rows.append(["excitation", f"base acceleration along {e['direction']}: {levels} G",
                     f"measured band {e['band_hz'][0]:g}-{e['band_hz'][1]:g} Hz"])  # fmt: skip
    rows.append(["damping and method", _damping_text(d["damping"], damping_note), ""])
    m = d["mesh"]
    how = (f"file {m['file']}" if m["file"] else
           f"generated, size {_n(m['size_mm'])} mm, {m['thickness_layers']} element layer"
           f"{'s' if m['thickness_layers'] != 1 else ''} through the thickness, base size "
           f"{_n(m['base_size_mm'])} mm")  # fmt: skip
    rows.append(["mesh", f"{m['element']} ({m['cell_type']}), {m['n_elements']} elements, "
                 f"{m['n_nodes']} nodes, {m['n_dofs']} free DOFs", how])  # fmt: skip
    return ["design", "value", "source or meaning"], rows


def design_lines(analysis: Analysis) -> list[str]:
    """The design in a few terminal lines (``what: value``)."""
    _, rows = design_rows(analysis)
    return [f"{what}: {value}" for what, value, _ in rows]
