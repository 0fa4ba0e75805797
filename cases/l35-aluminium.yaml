# The L-35 geometry in aluminium: the paper's 35 x 20 x 0.5 mm strip in a 5 x 20 x 10 mm
# base with the 5 g gyroscope 5 mm from the tip, but strip and base of aluminium 6061-T6
# (the named material; its values and their sources are in fem/materials.py). With about a
# third of the steel's stiffness and the same gyroscope, f1 falls to about 88 Hz, 2.2 times
# the 40 Hz band top: S_j is 2.5 times the steel sensor's but varies by about 24 % over the
# band, and the design checks say so (f1 below the 3-5 times rule, S_j not flat).
name: L-35-aluminium
geometry:
  cantilever: {length: 35 mm, width: 20 mm, thickness: 0.5 mm}
  base: {length: 5 mm, width: 20 mm, height: 10 mm}
material: aluminium-6061-t6
point_mass:
  mass: 5 g
  position: [30 mm, 0 mm, 0.25 mm]
  pinball_radius: 5 mm
  coupling: distributing
  surface: top
mesh: {element: hex20, size: 1 mm, thickness_layers: 1}
modal: {modes: 6}
harmonic:
  range: [0 Hz, 300 Hz]
  points: 301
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
