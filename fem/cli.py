"""The ``jerkfem`` command line: sub-commands live in ``fem.commands``.

Every user error ends as one sentence on stderr and exit status 2 (3 for a numerical
failure), never a traceback; ``--debug`` shows tracebacks for bug reports.
"""

from __future__ import annotations

import argparse
import importlib
import os
import sys

from fem import __version__
from fem.commands import COMMANDS
from fem.commands.common import echo
from fem.errors import JerkfemError

EXIT_INTERRUPTED = 130
EXIT_INTERNAL = 70


def build_parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(
        prog="jerkfem",
        description="Finite-element modal and harmonic analysis of cantilever jerk sensors.",
    )
    parser.add_argument("--version", action="version", version=f"jerkfem {__version__}")
    parser.add_argument("--debug", action="store_true", help="show tracebacks on errors")
    sub = parser.add_subparsers(dest="command", required=True, metavar="COMMAND")
    for name in COMMANDS:
        importlib.import_module(f"fem.commands.{name}").register(sub)
    return parser


def main(argv: list[str] | None = None) -> int:
    """Run the command line ``argv`` (default: ``sys.argv[1:]``); returns the exit status.

    Called without ``argv`` (the ``jerkfem`` program), a command that asks for it with
    ``fast_exit=True`` (``run``) ends the process right here once its files are written
    and its output flushed: tearing down numba, scipy, pint and matplotlib would take
    another 0.5 s for nothing (not under a profiler or tracer: see :func:`_observed`).
    """
    parser = build_parser()
    args = parser.parse_args(argv)
    args.from_shell = argv is None  # the process is this command (timings count its startup)
    code = _dispatch(args)
    if args.from_shell and getattr(args, "fast_exit", False) and not _observed():
        _exit_now(code)
    return code


def _observed() -> bool:
    """True under a profiler or tracer (cProfile, coverage, a debugger), whose results
    are written at the interpreter's exit, or with ``JERKFEM_FULL_EXIT`` set."""
    return bool(sys.getprofile() or sys.gettrace() or os.environ.get("JERKFEM_FULL_EXIT"))


def _exit_now(code: int) -> None:
    """End the process with ``code`` without the interpreter's teardown: every file is
    closed by now, so only the standard streams need flushing."""
    for stream in (sys.stdout, sys.stderr):
        try:
            stream.flush()
        except (OSError, ValueError):  # a closed pipe: nothing more can reach it anyway
            pass
    os._exit(code)


def _dispatch(args: argparse.Namespace) -> int:
    try:
        return int(args.func(args))
    except JerkfemError as exc:
        if args.debug:
            raise
        echo(f"error: {exc}")
        return exc.exit_code
    except KeyboardInterrupt:
        echo("interrupted: no results were changed.")
        return EXIT_INTERRUPTED
    except MemoryError:
        if args.debug:
            raise
        echo(
            "error: out of memory; use a coarser mesh (mesh.size), fewer thickness_layers, or "
            "hex8i instead of hex20."
        )
        return 3
    except Exception as exc:  # a bug: one line, the traceback only with --debug
        if args.debug:
            raise
        echo(
            f"internal error: {type(exc).__name__}: {exc} (this is a jerkfem bug; rerun with "
            "--debug for the traceback and report it)."
        )
        return EXIT_INTERNAL


if __name__ == "__main__":
    sys.exit(main())
