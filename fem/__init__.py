"""jerkfem: finite-element modal and harmonic analysis of cantilever jerk sensors.

Data flows one way (see DESIGN.md): case -> mesh -> model -> K, M -> constraints ->
modal -> harmonic -> sensor quantities -> files.  Everything inside is SI.
"""

__version__ = "0.1.0"
