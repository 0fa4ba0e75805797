"""Helpers shared by the sub-commands."""

from __future__ import annotations

import argparse
import sys
from pathlib import Path


def echo(msg: str) -> None:
    """Progress and diagnostics go to stderr; results go to stdout."""
    print(msg, file=sys.stderr, flush=True)


def add_case_arguments(p: argparse.ArgumentParser) -> None:
    p.add_argument("case", type=Path, help="case file (YAML)")
    p.add_argument(
        "--set",
        dest="overrides",
        action="append",
        default=[],
        metavar="KEY=VALUE",
        help="override a case key, e.g. --set mesh.element=hex8i --set 'mesh.size=0.5 mm' "
        "(repeatable; VALUE is YAML)",
    )
