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

import importlib

#: the public names and the module each lives in; imported on first use (PEP 562), so
#: ``jerkfem study`` starts its workers before this process imports the evaluation's
#: numerical stack (scipy, the element code), which only the workers need
_MODULES = {
    "constants": "CRITERION FE_METHODS METHODS SOLID_METHODS",
    "evaluation": "evaluate_keys fe_columns formula_columns inputs_of paper_columns run_design",
    "outputs": "columns_of plot_f1 plot_tradeoff study_markdown write_study write_study_csv",
    "placeholders": "case_with design_overrides",
    "runners": "LocalStart Progress Task local_cluster run_dask run_serial tasks_of",
    "schema": "STUDY_KEYS Design Study load_study parse_study",
}
_WHERE = {name: module for module, names in _MODULES.items() for name in names.split()}
__all__ = sorted(_WHERE)


def __getattr__(name: str):
    if name not in _WHERE:
        raise AttributeError(f"module 'fem.study' has no attribute {name!r}")
    value = getattr(importlib.import_module(f"fem.study.{_WHERE[name]}"), name)
    globals()[name] = value
    return value


def __dir__() -> list[str]:
    return sorted([*globals(), *_WHERE])
