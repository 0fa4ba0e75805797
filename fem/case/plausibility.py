"""Plausibility warnings: values that are valid but probably not what the user meant."""

from __future__ import annotations

from fem.case.model import Case


def case_warnings(case: Case) -> list[str]:
    """One sentence per suspicious value of ``case`` (empty when nothing is suspicious)."""
    return []


def response_warnings(band_mean: float, static_rotation: float) -> list[str]:
    """Warnings about a solved response (see the notes)."""
    return []
