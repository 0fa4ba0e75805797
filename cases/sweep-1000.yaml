# A 1,000-design 3D study (issue 17): L-35-like strips with the gyroscope 5 mm from the
# tip, hex20 at the paper's 1 mm mesh, plus the closed forms, for the S_j vs f1 trade-off
# (tradeoff.png) and the 3-5x band-top criterion.
#   jerkfem study cases/sweep-1000.yaml --out results/sweep-1000
# Progress goes to stderr (a bar on a terminal, a line every 10 s otherwise) and every
# finished design is appended to results/sweep-1000.partial.jsonl while the study runs.
# Grid: 10 lengths x 5 widths x 5 thicknesses x 4 masses, the mass varying fastest (the
# designs of one strip share the mesh topology: the factorization's symbolic phase is
# reused). On a Dask cluster: add --scheduler tcp://host:8786.
name: sweep-1000
base: l35.yaml
methods: [hex20, formulas]
vary:
  geometry.cantilever.length: [30 mm, 32 mm, 34 mm, 36 mm, 38 mm, 40 mm, 42 mm, 44 mm, 46 mm, 48 mm]
  geometry.cantilever.width: [12 mm, 14 mm, 16 mm, 18 mm, 20 mm]
  geometry.cantilever.thickness: [0.6 mm, 0.8 mm, 1 mm, 1.2 mm, 1.4 mm]
  point_mass.mass: [2 g, 3 g, 5 g, 8 g]
overrides:
  point_mass.position:
    - "{geometry.cantilever.length} - 5 mm"
    - 0 mm
    - "{geometry.cantilever.thickness} / 2"
  output: {vtu: false, plots: false}
output: results/sweep-1000
