"""The ``jerkfem`` command line: sub-commands live in ``fem.commands``.

Every user error ends as one sentence on stderr and exit status 2 (3 for a numerical
failure), never a traceback; ``--debug`` shows tracebacks for bug reports.
"""

from __future__ import annotations

import argparse
import importlib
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
    parser = build_parser()
    args = parser.parse_args(argv)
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
