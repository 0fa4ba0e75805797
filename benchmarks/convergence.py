"""Mesh convergence of the L-35 sensor and of a slender clamped strip (closed form).

Run from the repository root (takes several minutes; the finest L-35 mesh has ~2e5 DOFs)::

    .venv/bin/python benchmarks/convergence.py [--out benchmarks/results] [--quick]
        [--elements hex8 hex8i hex20 beam]

For each case and element it runs three refinement families (modal first mode + 1 G
static each, see ``fem.convergence``):

* ``uniform``: in-plane size and thickness layers refined together, (h, layers) =
  (2 mm, 1), (1 mm, 2), (0.5 mm, 4) for L-35 and (4, 1) ... (0.5, 8) for the strip.
  Its hex20 Richardson extrapolation is the reference of every table and plot.
* ``in-plane``: one layer through the thickness, h = 4, 2, 1, 0.5 mm (the paper's
  family: its 1 mm mesh is hex20 with one layer).
* ``layers``: h = 1 mm, 1, 2, 4 layers.

Each family is written to ``OUT/convergence-<case>-<family>/`` (csv, json, md, png, see
``jerkfem convergence``) and a combined Markdown summary to
``OUT/convergence-summary.md``. The strip (40 x 1 x 1 mm, clamped root face, no base
and no point mass) has closed-form Euler-Bernoulli and Timoshenko answers; the L-35 is
compared with the paper's formulas and the exact beam solutions.
"""

from __future__ import annotations

import argparse
import os
import platform
import sys
import time
from pathlib import Path

REPO = Path(__file__).resolve().parents[1]
if str(REPO) not in sys.path:
    sys.path.insert(0, str(REPO))

STRIP = {
    "name": "strip-40x1x1",
    "geometry": {
        "cantilever": {"length": "40 mm", "width": "1 mm", "thickness": "1 mm"},
        "base": None,
    },
    "material": {"youngs_modulus": "195 GPa", "poisson_ratio": 0.27, "density": "7969 kg/m^3"},
    "point_mass": None,
    "mesh": {"element": "hex20", "size": "1 mm", "thickness_layers": 1},
    "modal": {"modes": 1},
}

FAMILIES = {
    "l35": {
        "uniform": [(2.0, 1), (1.0, 2), (0.5, 4)],
        "in-plane": [(4.0, 1), (2.0, 1), (1.0, 1), (0.5, 1)],
        "layers": [(1.0, 1), (1.0, 2), (1.0, 4)],
    },
    "strip": {
        "uniform": [(4.0, 1), (2.0, 2), (1.0, 4), (0.5, 8)],
        "in-plane": [(4.0, 1), (2.0, 1), (1.0, 1), (0.5, 1)],
        "layers": [(1.0, 1), (1.0, 2), (1.0, 4)],
    },
}
QUICK = {
    "l35": {"uniform": [(4.0, 1), (2.0, 1), (1.0, 2)], "in-plane": [(4.0, 1), (2.0, 1)]},
    "strip": {"uniform": [(4.0, 1), (2.0, 2), (1.0, 4)], "in-plane": [(4.0, 1), (2.0, 1)]},
}


def main(argv: list[str] | None = None) -> int:
    from fem.case import load_case, parse_case
    from fem.commands.common import echo
    from fem.commands.convergence import closed_form, write_report
    from fem.convergence import QUANTITIES, refine, summarize
    from fem.solve.linalg import available_backends, choose_backend

    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--out", type=Path, default=REPO / "benchmarks" / "results")
    ap.add_argument("--elements", nargs="+", default=["hex8", "hex8i", "hex20", "beam"])
    ap.add_argument("--cases", nargs="+", default=["l35", "strip"], choices=["l35", "strip"])
    ap.add_argument("--quick", action="store_true", help="coarse meshes only (a smoke test)")
    args = ap.parse_args(argv)

    t_start = time.perf_counter()
    sources = {"l35": REPO / "cases" / "l35.yaml", "strip": STRIP}
    cases = {"l35": load_case(sources["l35"]), "strip": parse_case(STRIP)}
    families = QUICK if args.quick else FAMILIES
    header = [
        "# Mesh convergence (benchmarks/convergence.py)",
        "",
        f"Command: `.venv/bin/python benchmarks/convergence.py{' --quick' if args.quick else ''}`",
        f"Machine: {platform.node()}, {os.cpu_count()} CPUs, {platform.platform()}; "
        f"load average at start {os.getloadavg()[0]:.1f}; linear solver "
        f"{choose_backend('spd')} (installed: {', '.join(available_backends())}).",
        "",
    ]
    summary_lines: list[str] = []
    for cname in args.cases:
        case = cases[cname]
        refs = closed_form(case)
        notes = []
        elements = list(args.elements)
        reference = None
        for fam, steps_mm in families[cname].items():
            echo(f"{case.name}: {fam} refinement")
            steps = [(h * 1e-3, n) for h, n in steps_mm]
            rows = {el: refine(sources[cname], el, steps, echo=echo) for el in elements}
            summary = summarize(rows, references=reference)
            if reference is None:  # the first family (uniform) defines the reference
                reference = {
                    k: (summary["quantities"][k]["reference"],
                        f"{summary['quantities'][k]['reference_how']} (uniform family)")
                    for k in QUANTITIES
                }  # fmt: skip
            text = write_report(
                f"{case.name}, {fam} refinement", rows, summary, refs,
                args.out / f"convergence-{cname}-{fam}", notes,
            )  # fmt: skip
            summary_lines += [text.replace("# Mesh convergence", "## Mesh convergence"), ""]
    summary_lines.append(f"Total time {time.perf_counter() - t_start:.0f} s.")
    args.out.mkdir(parents=True, exist_ok=True)
    path = args.out / "convergence-summary.md"
    path.write_text("\n".join(header + summary_lines) + "\n")
    echo(f"wrote {path}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
