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


class OutputError(JerkfemError):
    """The results cannot be written where asked: ``--out`` names a file, a directory
    jerkfem did not write, or a place without write permission (EX_CANTCREAT)."""

    exit_code = 73


class OutputIOError(JerkfemError):
    """Writing the results failed part-way (disk full, I/O error); the previous results
    are unchanged (EX_IOERR)."""

    exit_code = 74


class Interrupted(KeyboardInterrupt):
    """Ctrl-C (SIGINT) while a command runs: exit 130. A subclass, not the bare
    KeyboardInterrupt, so that CPython never turns the handled signal into death by
    SIGINT at exit (it does when a bare one passed through an embedded ``PyRun``)."""


class Terminated(KeyboardInterrupt):
    """SIGTERM arrived (``timeout``, a service manager): handled like Ctrl-C, exit 143."""
