"""The one error every factorization backend raises for a singular matrix."""

from __future__ import annotations

from fem.errors import SolverError


def singular_matrix_error(detail: str) -> SolverError:
    """SolverError for a singular system matrix; ``detail`` is the backend's own words."""
    return SolverError(
        f"the system matrix is singular ({detail}); the model is not fully constrained or "
        "the shift equals an eigenvalue."
    )
