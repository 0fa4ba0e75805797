"""Dotted key paths (``point_mass.position[2]``) and ``--set KEY.PATH=VALUE`` overrides.

The one definition of a key path: ``jerkfem run --set``, study files (``vary``,
``designs``, ``overrides``, placeholders) and the schema's error locations all use it.
"""

from __future__ import annotations

import re
from typing import Any

from fem.case.reading import load_yaml
from fem.errors import CaseError
from fem.units import shown

KEY_PATH = re.compile(
    r"[A-Za-z_][A-Za-z0-9_]*(?:\[\d+\])*(?:\.[A-Za-z_][A-Za-z0-9_]*(?:\[\d+\])*)*"
)
"""A dotted key path: names joined by dots, each optionally followed by ``[index]``."""
STEP = re.compile(r"([A-Za-z_][A-Za-z0-9_]*)|\[(\d+)\]")
"""One step of a key path: group 1 a name, or group 2 a list index."""
_IDENT = re.compile(r"[A-Za-z_][A-Za-z0-9_]*")
NAMED = ("material", "base_material")
"""Top-level keys whose value may be a bare name standing for ``{name: NAME}`` (a named
material): an override of one of their keys keeps the name and sets that key."""


def steps_of(path: str) -> list[str | int]:
    """The steps of a key path: ``'a.b[2]'`` -> ``['a', 'b', 2]``."""
    return [name if name else int(index) for name, index in STEP.findall(path)]


def join(parent: str, child: Any) -> str:
    """Dotted key path: ``join('a', 'b') == 'a.b'``, ``join('a', 2) == 'a[2]'``."""
    if isinstance(child, int) and not isinstance(child, bool):
        return f"{parent}[{child}]"
    name = child if isinstance(child, str) and _IDENT.fullmatch(child) else shown(child)
    return f"{parent}.{name}" if parent else name


def lookup(data: Any, path: str) -> Any:
    """The value at a key path, or None where the path does not exist."""
    node = data
    for step in steps_of(path):
        if isinstance(step, str) and isinstance(node, dict):
            node = node.get(step)
        elif isinstance(step, int) and isinstance(node, list) and step < len(node):
            node = node[step]
        else:
            return None
    return node


def apply_override(data: dict, text: str) -> None:
    """Apply one ``KEY.PATH=VALUE`` override to ``data`` in place."""
    path, sep, value_text = str(text).partition("=")
    path = path.strip()
    if not sep or not KEY_PATH.fullmatch(path):
        raise CaseError(
            "",
            f"override {shown(text)} is malformed; write it as KEY.PATH=VALUE, "
            "such as 'mesh.size=0.5 mm'.",
        )
    value = load_yaml(value_text, f"the value of override {shown(text)}", key=path)
    steps = steps_of(path)
    container: Any = data
    walked = ""
    for i, step in enumerate(steps):
        last = i == len(steps) - 1
        if isinstance(step, str):
            if not isinstance(container, dict):
                raise CaseError(
                    walked,
                    f"override {shown(text)} needs a mapping here, "
                    f"but the case has {shown(container)}.",
                )
            if last:
                container[step] = value
                return
            if container.get(step) is None and not isinstance(steps[i + 1], int):
                container[step] = {}
            elif walked == "" and step in NAMED and isinstance(container.get(step), str):
                container[step] = {"name": container[step]}  # material: NAME, one value set
        else:
            if not isinstance(container, list) or step >= len(container):
                found = (
                    f"only {len(container)} items"
                    if isinstance(container, list)
                    else shown(container)
                )
                raise CaseError(
                    walked,
                    f"override {shown(text)} refers to item [{step}], "
                    f"but the case has {found} here.",
                )
            if last:
                container[step] = value
                return
        walked = join(walked, step)
        container = container.get(step) if isinstance(container, dict) else container[step]
