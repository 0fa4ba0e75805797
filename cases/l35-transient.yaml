# The L-35 under a real earthquake record: the K-NET accelerogram of the 1996-08-10 M5.9
# Akita earthquake (station AKT013, EW, 100 Hz, 59 s; PGA 4.38 gal), shipped in ObsPy's own
# test data (obspy/io/nied/tests/data/test.knet, located through the installed package),
# scaled to 0.5 G, along z. The gyroscope and the accelerometer are the MPU-9250 the paper
# used (131 LSB/(deg/s) at +-250 deg/s and 16384 LSB/g at +-2 g, 92 Hz DLPF, 250 Hz).
# Everything else is cases/l35.yaml.
name: L-35-transient
reference: paper-l35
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
  damping: {ratio: 0.02}
  probes: [1 Hz, 40 Hz, mode_1]
sensor:
  gyroscope: {preset: mpu9250, sensitivity: 5 mV/(deg/s), range: 250 deg/s, axis: y}
  accelerometer: {preset: mpu9250}
  band: [0.1 Hz, 40 Hz]
  seed: 0
transient:
  record: obspy-example:knet_akita
  direction: z
  scale_to_pga: 0.5 G
  method: modal
