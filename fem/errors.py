"""Errors that reach the user as one sentence (the CLI prints them without a traceback)."""

from __future__ import annotations


class JerkfemError(Exception):
    """Base class: ``str(err)`` is one complete sentence naming what is wrong and the fix."""

    exit_code = 2


class CaseError(JerkfemError):
    """A case-file value is missing, malformed or out of range.

    ``key`` is the dotted key path (``geometry.cantilever.thickness``) and ``message``
    says what was found and what is expected.
    """

    def __init__(self, key: str, message: str):
        self.key = key
        self.message = message
        super().__init__(f"{key}: {message}" if key else message)


class MeshError(JerkfemError):
    """A mesh cannot be used (unreadable file, inverted or degenerate elements)."""


class ModelError(JerkfemError):
    """The assembled model cannot be solved as asked (unconstrained, empty pinball...)."""


class SolverError(JerkfemError):
    """A numerical solve failed (no convergence, singular factorization, NaN result)."""

    exit_code = 3
