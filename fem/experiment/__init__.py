"""The experiment side (the paper's sections 2.5 and 3.2): a virtual shaker test that
produces the recordings the paper's test would produce for a model
(:mod:`~fem.experiment.shaker`, plan in :mod:`~fem.experiment.plan`), the recording
format and its reader (:mod:`~fem.experiment.recordings`), the calibration from
recordings (:mod:`~fem.experiment.calibrate`) and its files
(:mod:`~fem.experiment.outputs`). The measurement chains are those of the time domain
(:mod:`fem.transient.chain`)."""
