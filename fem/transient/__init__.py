"""The sensor in the time domain: ground-motion records (:mod:`~fem.transient.records`),
time integration (:mod:`~fem.transient.integrate`), the gyroscope's and accelerometer's
measurement chains (:mod:`~fem.transient.chain`), the jerk estimates and their metrics
(:mod:`~fem.transient.analysis`), and the example records ObsPy ships
(:mod:`~fem.transient.examples`)."""
