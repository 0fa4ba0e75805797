"""jerkfem: finite-element modal and harmonic analysis of cantilever jerk sensors.

Data flows one way (docs/architecture.md): case -> prepare (mesh, model, guards) ->
analyse (modal, static, harmonic, sensor quantities) -> outputs.  Everything inside is SI.
"""

__version__ = "0.1.0"
