"""``jerkfem convergence CASE``: a mesh convergence study of a case, per element.

For each element and each refinement step it runs the modal (first mode) and 1 G static
analyses and writes ``convergence.csv``, ``convergence.json``, ``convergence.md`` (the
table, the Richardson references, observed rates, and what lies within 1 % of what) and
``convergence.png`` (relative error against DOFs, log-log, with the paper's 1 mm mesh
marked) into ``--out``.
"""

from __future__ import annotations

import argparse
import csv
import json
import math
from collections.abc import Callable, Sequence
from pathlib import Path

from fem.commands.common import add_case_arguments, echo

DEFAULT_ELEMENTS = ("hex8", "hex8i", "hex20", "beam")
DEFAULT_SIZES_MM = (4.0, 2.0, 1.0, 0.5)


def register(sub) -> None:
    p = sub.add_parser(
        "convergence",
        help="mesh convergence study: f1, 1 G tip deflection and rotation vs DOFs",
        description="Run the case's modal and 1 G static analyses over a sequence of "
        "meshes for each element and report errors against a Richardson-extrapolated "
        "reference and the closed-form solutions, with observed convergence rates.",
    )
    add_case_arguments(p)
    p.add_argument(
        "--elements", nargs="+", default=list(DEFAULT_ELEMENTS), metavar="EL",
        help="elements to study (default: hex8 hex8i hex20 beam)",
    )  # fmt: skip
    p.add_argument(
        "--sizes", nargs="+", type=float, default=list(DEFAULT_SIZES_MM), metavar="MM",
        help="in-plane element sizes in mm, coarse to fine (default: 4 2 1 0.5)",
    )  # fmt: skip
    p.add_argument(
        "--layers", nargs="+", type=int, default=[1], metavar="N",
        help="thickness layers: one per size, or one for all (default: 1)",
    )  # fmt: skip
    p.add_argument(
        "--out", type=Path, default=None,
        help="output directory (default: results/<case name>-convergence/)",
    )  # fmt: skip
    p.set_defaults(func=run)


def run(args: argparse.Namespace) -> int:
    from fem.case import load_case
    from fem.convergence import refine, steps_from, summarize
    from fem.errors import CaseError
    from fem.io.staging import staged_directory, writing

    case = load_case(args.case, args.overrides)
    try:
        steps = steps_from([s * 1e-3 for s in args.sizes], args.layers)
    except ValueError as exc:
        raise CaseError("--layers", str(exc)) from None
    out = args.out if args.out is not None else Path("results") / f"{case.name}-convergence"
    with staged_directory(out, "convergence") as stage:  # the destination is checked first
        rows = {}
        notes = []
        for el in args.elements:
            rows[el] = refine(args.case, el, steps, args.overrides, echo=echo)
        summary = summarize(rows)
        refs = closed_form(case)
        with writing(out):
            text = write_report(case.name, rows, summary, refs, stage, notes, shown=out)
    print(text)
    return 0


# --------------------------------------------------------------------------- references


def closed_form(case) -> dict[str, list[tuple[str, float]]]:
    """Closed-form values per tracked quantity, as (label, value) pairs.

    A bare clamped strip (no base, no point mass) gets the exact Euler-Bernoulli and
    Timoshenko answers; a sensor the exact beam solutions of
    :func:`fem.closed_forms.evaluate`; a case with ``reference: paper-l35`` also the
    paper's formulas for its strip and, if it is the paper's design, the paper's FEA and
    Table 3 values.
    """
    from fem import analytic, closed_forms
    from fem.references import reference_of
    from fem.sensor import G_ACCEL

    s = case.geometry.cantilever
    mat = case.material
    if case.point_mass is None and case.geometry.base is None:
        area = s.width * s.thickness
        inertia = analytic.rectangle_second_moment(s.width, s.thickness)
        EI = mat.youngs_modulus * inertia
        mu = mat.density * area
        shear = mat.youngs_modulus / (2 * (1 + mat.poisson_ratio))
        kappa = 10 * (1 + mat.poisson_ratio) / (12 + 11 * mat.poisson_ratio)  # rectangle
        q = mu * G_ACCEL
        tip_eb = analytic.cantilever_uniform_load_tip_deflection(s.length, EI, q)
        tip_shear = q * s.length**2 / (2 * kappa * shear * area)
        rot = q * s.length**3 / (6 * EI)
        f_eb = float(analytic.cantilever_frequencies_hz(s.length, EI, mu, 1)[0])
        f_t = analytic.timoshenko_cantilever_frequency_hz(
            s.length, mat.youngs_modulus, shear, area, inertia, mat.density, kappa
        )
        return {
            "f1_hz": [("Euler-Bernoulli", f_eb), ("Timoshenko", f_t)],
            "tip_mm_per_g": [
                ("Euler-Bernoulli qL^4/8EI", tip_eb * 1e3),
                ("Timoshenko (+ qL^2/2kGA)", (tip_eb + tip_shear) * 1e3),
            ],
            "rotation_deg_per_g": [("beam qL^3/6EI", math.degrees(rot))],
        }  # fmt: skip
    forms = closed_forms.evaluate(case)
    out: dict[str, list[tuple[str, float]]] = {
        "f1_hz": [
            ("exact EB, mass at its position", forms.f1_hz_euler_bernoulli),
            ("exact EB, plate modulus E/(1-nu^2)", forms.f1_hz_euler_bernoulli_plate_modulus),
        ],
        "tip_mm_per_g": [("EB, mass at its position", forms.beam_tip_deflection_mm_per_G)],
        "rotation_deg_per_g": [("EB slope at the mass", forms.beam_rotation_at_mass_deg_per_G)],
    }
    paper = reference_of(case)
    if paper is None:
        return out
    out["f1_hz"] += [
        ("exact EB, mass at the tip", forms.f1_hz_euler_bernoulli_mass_at_tip),
        ("paper Eq. 26 as printed", forms.f1_hz_eq26_as_printed),
    ]
    if forms.f1_hz_eq26_as_tabulated is not None:
        out["f1_hz"].append(("paper Eq. 26 as tabulated", forms.f1_hz_eq26_as_tabulated))
    out["tip_mm_per_g"].append(
        ("paper Eq. 10 = Eq. 17 at 0 Hz (mass at tip)", forms.eq10_tip_deflection_mm_per_G)
    )
    out["rotation_deg_per_g"].append(
        ("paper Eq. 9 (mass at tip)", forms.eq9_tip_rotation_deg_per_G)
    )
    if not paper.design_differences(case):  # the paper's results belong to its design
        tip = paper.VALUES.tip_deflection_mm_1g_1hz
        out["f1_hz"].append(("paper Table 1 FEA (ANSYS)", paper.VALUES.f1_hz_fea))
        out["tip_mm_per_g"].append((f"paper Table 3, 1 Hz, 1 G ({tip:g} printed)", tip))
    return out


# --------------------------------------------------------------------------- report


def _fmt(v: float, digits: int = 6) -> str:
    return "nan" if not math.isfinite(v) else f"{v:.{digits}g}"


def _pct(v: float) -> str:
    return "nan" if not math.isfinite(v) else f"{100 * v:+.3f} %"


def markdown(name: str, rows, summary: dict, refs: dict, notes: Sequence[str] = ()) -> str:
    """The study as Markdown: table, references, rates and the 1 % statements."""
    from fem.convergence import PAPER_MESH, QUANTITIES

    lines = [f"# Mesh convergence: {name}", ""]
    lines += [f"- {n}" for n in notes]
    lines += [
        "| element | h (mm) | layers | DOFs | f1 (Hz) | err f1 | tip (mm/G) | err tip | "
        "rotation (deg/G) | err rot | time (s) |",
        "|---|---|---|---|---|---|---|---|---|---|---|",
    ]
    q = summary["quantities"]
    for el, rs in rows.items():
        errs = {k: q[k]["errors"][el]["relative_error"] for k in QUANTITIES}
        for i, r in enumerate(rs):
            mark = (
                " **(paper mesh)**"
                if (el, r.size_mm, r.layers) == tuple(PAPER_MESH.values())
                else ""
            )
            lines.append(
                f"| {el}{mark} | {r.size_mm:g} | {r.layers} | {r.n_dofs} | {r.f1_hz:.4f} | "
                f"{_pct(errs['f1_hz'][i])} | {r.tip_mm_per_g:.6f} | "
                f"{_pct(errs['tip_mm_per_g'][i])} | {r.rotation_deg_per_g:.6f} | "
                f"{_pct(errs['rotation_deg_per_g'][i])} | {r.seconds:.1f} |"
            )
    lines += ["", "Errors are relative to the reference of each quantity:", ""]
    for key, (label, unit) in QUANTITIES.items():
        d = q[key]
        lines.append(f"- {label}: **{_fmt(d['reference'], 8)} {unit}** ({d['reference_how']})")
        for el, x in d["richardson"].items():
            lines.append(
                f"  - {el}: Richardson {_fmt(x['value'], 8)} {unit}, rate "
                f"{_fmt(x['rate'], 3)} per DOF{'' if x['ok'] else ' (not asymptotic)'}; "
                "observed rates " + ", ".join(_fmt(v, 3) for v in d["errors"][el]["rates"])
            )
    lines += ["", "## Against the closed-form solutions", ""]
    lines += ["| quantity | closed form | value | reference - closed form | within 1 %? |",
              "|---|---|---|---|---|"]  # fmt: skip
    for key, items in refs.items():
        label, unit = QUANTITIES[key]
        ref = q[key]["reference"]
        for what, v in items:
            d = relative_error(ref, v)
            lines.append(
                f"| {label} | {what} | {_fmt(v, 6)} {unit} | {_pct(d)} | "
                f"{'yes' if abs(d) < 0.01 else 'no'} |"
            )
    paper = next(
        (
            r
            for r in rows.get(PAPER_MESH["element"], [])
            if (r.size_mm, r.layers) == (PAPER_MESH["size_mm"], PAPER_MESH["layers"])
        ),
        None,
    )
    if paper is not None:
        lines += ["", "## The paper's mesh (hex20, 1 mm, one layer)", ""]
        lines += ["| quantity | paper mesh | vs converged FE | vs closed form |"]
        lines += ["|---|---|---|---|"]
        for key, items in refs.items():
            label, unit = QUANTITIES[key]
            v = getattr(paper, key)
            d_ref = relative_error(v, q[key]["reference"])
            cf = "; ".join(f"{w}: {_pct(relative_error(v, c))}" for w, c in items)
            lines.append(f"| {label} | {v:.6g} {unit} | {_pct(d_ref)} | {cf} |")
    return "\n".join(lines) + "\n"


def relative_error(q: float, reference: float) -> float:
    return (q - reference) / abs(reference)


def plot(name: str, rows, summary: dict, path: Path) -> None:
    """Relative error vs DOFs (log-log) for the three quantities, paper mesh marked."""
    import matplotlib
    import numpy as np

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    from fem.convergence import PAPER_MESH, QUANTITIES

    fig, axes = plt.subplots(1, 3, figsize=(15, 4.6), constrained_layout=True)
    markers = {"hex8": "s", "hex8i": "D", "hex20": "o", "beam": "^"}
    for ax, (key, (label, _unit)) in zip(axes, QUANTITIES.items(), strict=True):
        d = summary["quantities"][key]
        for el, rs in rows.items():
            n = np.array([r.n_dofs for r in rs], float)
            e = np.abs(np.array(d["errors"][el]["relative_error"]))
            ok = e > 0
            rates = [v for v in d["errors"][el]["rates"] if np.isfinite(v)]
            lab = f"{el} (last rate {rates[-1]:.2f})" if rates else el
            ax.loglog(n[ok], e[ok], marker=markers.get(el, "o"), label=lab)
            for r, err in zip(rs, e, strict=True):
                if (el, r.size_mm, r.layers) == tuple(PAPER_MESH.values()) and err > 0:
                    ax.loglog([r.n_dofs], [err], "*", ms=18, color="k", zorder=5,
                              label="paper mesh (hex20 1 mm, 1 layer)")  # fmt: skip
        ax.axhline(0.01, color="grey", ls="--", lw=1, label="1 %")
        ax.set_xlabel("free DOFs")
        ax.set_ylabel("|relative error| vs reference")
        ax.set_title(label)
        ax.grid(True, which="both", alpha=0.3)
        ax.legend(fontsize=8)
    fig.suptitle(f"{name}: error vs DOFs (reference: {summary['reference_element']} Richardson)")
    fig.savefig(path, dpi=110)
    plt.close(fig)


def write_report(
    name: str,
    rows,
    summary: dict,
    refs: dict,
    out: Path,
    notes: Sequence[str] = (),
    echo_fn: Callable[[str], None] = echo,
    shown: Path | None = None,
) -> str:
    """Write csv, json, md and png into ``out`` (made if need be; the command gives a
    staging directory, see :mod:`fem.io.staging`); returns the Markdown text. ``shown``:
    the directory named in the closing line (default ``out``)."""
    from fem.io.staging import write_text

    out.mkdir(parents=True, exist_ok=True)
    flat = [r.as_dict() for rs in rows.values() for r in rs]
    if flat:
        with open(out / "convergence.csv", "w", newline="", encoding="utf-8") as f:
            w = csv.DictWriter(f, fieldnames=list(flat[0]))
            w.writeheader()
            w.writerows(flat)
    data = {"case": name, "rows": flat, "summary": summary, "closed_form": refs,
            "notes": list(notes)}  # fmt: skip
    write_text(out / "convergence.json", json.dumps(data, indent=2, default=float))
    text = markdown(name, rows, summary, refs, notes)
    write_text(out / "convergence.md", text)
    if flat:
        plot(name, rows, summary, out / "convergence.png")
    echo_fn(f"wrote {shown or out}/convergence.{{csv,json,md,png}}")
    return text
