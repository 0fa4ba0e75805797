"""Linear, modal and harmonic solves on reduced (constrained) systems."""
