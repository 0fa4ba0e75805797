# The paper's Table 1 (Sec. 2.3): 18 strip geometries, each with the 5 g gyroscope 5 mm
# from the tip, compared by Eq. 26, exact Euler-Bernoulli, the beam model and hex20.
#   jerkfem study cases/table1.yaml --out results/table1
# Grid order = Table 1 order: length slowest, then width, then thickness (models 1-18).
# The point mass follows the tip through placeholders: x = L - 5 mm, z = t/2 (top face).
name: table1
base: l35.yaml
methods: [beam, hex20, formulas]
vary:
  geometry.cantilever.length: [30 mm, 35 mm, 40 mm]
  geometry.cantilever.width: [15 mm, 20 mm]
  geometry.cantilever.thickness: [0.5 mm, 1 mm, 1.5 mm]
overrides:
  point_mass.position:
    - "{geometry.cantilever.length} - 5 mm"
    - 0 mm
    - "{geometry.cantilever.thickness} / 2"
  output: {vtu: false, plots: false}
output: results/table1
