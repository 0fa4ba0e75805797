# The fabricated L-35 sensor as the paper's section 2.5 describes it, as far as it does:
# - the 35 x 20 x 0.5 mm strip sits 5 mm deep in a groove of a 30 x 30 x 15 mm stainless
#   steel base, so 30 mm of it is free (the groove is modelled as a perfect bond: the
#   embedded 5 mm is part of the base block);
# - the MPU9250 board (25.5 x 15.4 x 1.5 mm) weighs 3 g and is "fixed at the free tip";
#   its centre is put 5 mm from the tip as in the paper's FE model (the paper gives no
#   position), coupled over a 5 mm pinball;
# - calibration as in section 2.5.3: 5-40 Hz in 5 Hz steps, 0.1-1.2 G.
# The measured first frequency was 111 Hz; this model gives a much stiffer sensor (see the
# README: the shorter free length and lighter board both raise f1, and the paper blames the
# wires it did not model).
name: L-35-fabricated
geometry:
  cantilever: {length: 30 mm, width: 20 mm, thickness: 0.5 mm}
  base: {length: 30 mm, width: 30 mm, height: 15 mm}
material:  # the paper's stainless steel 304 (its Table 2), every value written out
  name: stainless-304
  youngs_modulus: 195 GPa
  poisson_ratio: 0.27
  density: 7969 kg/m^3
  yield_strength: 252.1 MPa
point_mass:
  mass: 3 g
  position: [25 mm, 0 mm, 0.25 mm]
  pinball_radius: 5 mm
  coupling: distributing
  surface: top
mesh: {element: hex20, size: 1 mm, thickness_layers: 1, base_size: 3 mm}
modal: {modes: 6}
harmonic:
  range: [0 Hz, 300 Hz]
  points: 301
  method: modal
  accelerations: [0.1 G, 0.3 G, 0.6 G, 0.9 G, 1.2 G]
  damping: {ratio: 0.02}
  probes: [1 Hz, 40 Hz, mode_1]
sensor:
  gyroscope: {sensitivity: 5 mV/(deg/s), range: 250 deg/s, axis: y}
  band: [0.1 Hz, 40 Hz]
calibration:
  frequencies: [5 Hz, 10 Hz, 15 Hz, 20 Hz, 25 Hz, 30 Hz, 35 Hz, 40 Hz]
  accelerations: [0.1 G, 0.3 G, 0.6 G, 0.9 G, 1.2 G]
