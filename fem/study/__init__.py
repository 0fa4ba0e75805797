"""Design studies: many variants of one case, each run by the beam model, a 3D model and
the closed forms, as Dask tasks; results in study.csv, study.md, f1.png and tradeoff.png
(S_j against f1 with the 3-5x band-top window shaded).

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
``hex8`` evaluate the columns' summary keys with ``mesh.element`` set to that element by
:func:`evaluate_keys` (the least analysis: one mode, one factorization of K, one static
solve, the band S_j by one mode plus the static residual; :mod:`fem.study.lean`);
``formulas`` evaluates the closed forms of ``fem.analytic``. A design that fails (bad
value, solver error, a crashed worker) gets its message in the ``error`` column; the
other designs still run.
"""

from fem.study.constants import CRITERION, FE_METHODS, METHODS, SOLID_METHODS
from fem.study.evaluation import (
    evaluate_keys,
    fe_columns,
    formula_columns,
    inputs_of,
    paper_columns,
    run_design,
)
from fem.study.outputs import (
    columns_of,
    plot_f1,
    plot_tradeoff,
    study_markdown,
    write_study,
    write_study_csv,
)
from fem.study.placeholders import case_with, design_overrides
from fem.study.runners import Progress, Task, local_cluster, run_dask, run_serial, tasks_of
from fem.study.schema import STUDY_KEYS, Design, Study, load_study, parse_study

__all__ = [
    "CRITERION", "FE_METHODS", "METHODS", "SOLID_METHODS", "STUDY_KEYS", "Design", "Progress",
    "Study", "Task", "case_with", "columns_of", "design_overrides", "evaluate_keys",
    "fe_columns", "formula_columns",
    "inputs_of", "load_study", "local_cluster", "paper_columns", "parse_study", "plot_f1",
    "plot_tradeoff",
    "run_dask", "run_design", "run_serial", "study_markdown", "tasks_of", "write_study",
    "write_study_csv",
]  # fmt: skip
