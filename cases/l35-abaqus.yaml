# The L-35 model of cases/l35.yaml on the Abaqus input file meshes/l35-hex20.inp (C3D20
# elements, the same mesh as meshes/l35-hex20.msh). Sets mix the file's *NSET/*ELSET names
# with geometric selectors.
name: L-35-abaqus
reference: paper-l35  # compare with the paper's numbers (fem/references/paper_l35.py)
geometry:
  cantilever: {length: 35 mm, width: 20 mm, thickness: 0.5 mm}
  base: {length: 5 mm, width: 20 mm, height: 10 mm}
material:  # the paper's stainless steel 304 (its Table 2), every value written out
  name: stainless-304
  youngs_modulus: 195 GPa
  poisson_ratio: 0.27
  density: 7969 kg/m^3
  yield_strength: 252.1 MPa
point_mass:
  mass: 5 g
  position: [30 mm, 0 mm, 0.25 mm]
  inertia: null
  pinball_radius: 5 mm
  coupling: distributing
  surface: top
mesh:
  file: ../meshes/l35-hex20.inp
  element: hex20
  unit: mm
  sets:
    fixed: {plane: "z = -9.75 mm"}                 # the base bottom face
    coupling: TOP                                  # *NSET, NSET=TOP
    tip: {point: [35 mm, 0 mm, 0.25 mm]}
    strip: STRIP                                   # *ELSET, ELSET=STRIP
    base: {box: [-5 mm, -10 mm, -9.75 mm, 0 mm, 10 mm, 0.25 mm]}   # cells centred inside
modal: {modes: 6}
harmonic:
  range: [0 Hz, 300 Hz]
  points: 301
  cluster: true
  method: modal
  direction: z
  accelerations: [0.1 G, 0.25 G, 0.5 G, 0.75 G, 1.0 G, 1.25 G, 1.5 G, 1.75 G, 2.0 G]
  damping: {ratio: 0.02}
  probes: [1 Hz, 40 Hz, mode_1]
sensor:
  gyroscope: {sensitivity: 5 mV/(deg/s), range: 250 deg/s, axis: y}
  band: [0.1 Hz, 40 Hz]
calibration:
  frequencies: [10 Hz, 20 Hz, 30 Hz, 40 Hz]
  accelerations: [0.1 G, 0.25 G, 0.5 G, 0.75 G, 1.0 G, 1.25 G, 1.5 G, 1.75 G, 2.0 G]
