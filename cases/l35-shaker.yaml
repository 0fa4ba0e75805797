# The paper's shaker test of the L-35 (sections 2.5.3 and 3.2), virtually: 24 frequencies
# 5-120 Hz x 5 torque levels (0.1-1.2 G), 60 s at 250 Hz each, the calibration set at
# 5-40 Hz; the gyroscope and the accelerometer are the MPU-9250 the paper used (92 Hz DLPF,
# 250 Hz, quantised, with its noise), and the shaker is imperfect in the way the paper's
# Fig. 15 shows (harmonics of the drive, a low-frequency line the gyroscope sees, a
# scatter of the delivered level). Everything else is cases/l35.yaml.
#   jerkfem shaker cases/l35-shaker.yaml --out results/l35-recordings
#   jerkfem calibrate results/l35-recordings --case cases/l35-shaker.yaml --out results/l35-cal
name: L-35
reference: paper-l35
geometry:
  cantilever: {length: 35 mm, width: 20 mm, thickness: 0.5 mm}
  base: {length: 5 mm, width: 20 mm, height: 10 mm}
material: {youngs_modulus: 195 GPa, poisson_ratio: 0.27, density: 7969 kg/m^3}
point_mass:
  mass: 5 g
  position: [30 mm, 0 mm, 0.25 mm]
  inertia: null
  pinball_radius: 5 mm
  coupling: distributing
  surface: top
mesh: {element: hex20, size: 1 mm, thickness_layers: 1}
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
  gyroscope: {preset: mpu9250, sensitivity: 5 mV/(deg/s), range: 250 deg/s, axis: y}
  accelerometer: {preset: mpu9250}
  band: [0.1 Hz, 40 Hz]
calibration:
  frequencies: [10 Hz, 20 Hz, 30 Hz, 40 Hz]
  accelerations: [0.1 G, 0.25 G, 0.5 G, 0.75 G, 1.0 G, 1.25 G, 1.5 G, 1.75 G, 2.0 G]
shaker:
  frequencies: [5 Hz, 10 Hz, 15 Hz, 20 Hz, 25 Hz, 30 Hz, 35 Hz, 40 Hz, 45 Hz, 50 Hz, 55 Hz,
                60 Hz, 65 Hz, 70 Hz, 75 Hz, 80 Hz, 85 Hz, 90 Hz, 95 Hz, 100 Hz, 105 Hz, 110 Hz,
                115 Hz, 120 Hz]
  levels: [0.1 G, 0.375 G, 0.65 G, 0.925 G, 1.2 G]  # 20, 40, 60, 80, 100 % torque
  duration: 60 s
  sampling: 250 Hz
  settling: 0 s  # recording starts with the shaker: the start-up transient is in it
  calibration_set: [5 Hz, 10 Hz, 15 Hz, 20 Hz, 25 Hz, 30 Hz, 35 Hz, 40 Hz]
  max_frequency: 120 Hz
  stroke: 25.4 mm
  imperfections:
    harmonics: [2 %, 1 %]  # the drive's 2nd and 3rd harmonics in the base acceleration
    spurious_frequency: 2.5 Hz  # a rocking of the stage the gyroscope sees directly
    spurious_amplitude: 0.05 deg/s
    level_scatter: 3 %
  seed: 0
