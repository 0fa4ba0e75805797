"""Reading case and study files: bytes -> UTF-8 text -> YAML 1.2 data, every failure a
one-sentence :class:`~fem.errors.CaseError` (file, line and column)."""

from __future__ import annotations

import re
from pathlib import Path
from typing import Any

import yaml

from fem.errors import CaseError
from fem.units import shown

MAX_DEPTH = 32
"""Deepest nesting of lists and mappings a case or study file may have (a case needs 6)."""
MAX_VALUES = 100_000
"""Most values (counting aliases each time they are used) a case or study file may hold."""


class _CaseLoader(yaml.SafeLoader):
    """SafeLoader that reads ``1e-9`` as a float (YAML 1.2) and rejects duplicate keys."""

    def construct_mapping(self, node: yaml.MappingNode, deep: bool = False) -> dict:
        seen: set = set()
        for key_node, _ in node.value:
            if key_node.tag == "tag:yaml.org,2002:merge":
                continue
            key = self.construct_object(key_node, deep=deep)
            try:
                duplicate = key in seen
                seen.add(key)
            except TypeError:  # unhashable; the base class reports it
                continue
            if duplicate:
                raise yaml.constructor.ConstructorError(
                    None, None, f"the key {shown(key)} appears twice", key_node.start_mark
                )
        return super().construct_mapping(node, deep=deep)


_CaseLoader.add_implicit_resolver(
    "tag:yaml.org,2002:float",
    re.compile(r"^[-+]?(?:[0-9][0-9_]*(?:\.[0-9_]*)?|\.[0-9_]+)[eE][-+]?[0-9]+$"),
    list("-+0123456789."),
)


def read_bytes(path: str | Path) -> bytes:
    """File bytes, or a CaseError saying why the file cannot be read."""
    try:
        return Path(path).read_bytes()
    except FileNotFoundError:
        reason = "no such file"
    except IsADirectoryError:
        reason = "it is a directory"
    except PermissionError:
        reason = "permission denied"
    except OSError as err:
        reason = one_line(err.strerror or type(err).__name__)
    raise CaseError("", f"cannot read the case file {quoted(path)} ({reason}); check the path.")


def read_text(path: str | Path) -> str:
    """File text as UTF-8."""
    try:
        return read_bytes(path).decode("utf-8")
    except UnicodeDecodeError:
        raise CaseError(
            "", f"the case file {quoted(path)} is not UTF-8 text; save it as UTF-8."
        ) from None


def _too_deep(text: str) -> int | None:
    """The 1-based line where the nesting first exceeds :data:`MAX_DEPTH`, else None.

    Reads the event stream (flat, not recursive), so even thousands of ``[`` cost no stack.
    """
    depth = 0
    for event in yaml.parse(text, Loader=_CaseLoader):
        if isinstance(event, (yaml.SequenceStartEvent, yaml.MappingStartEvent)):
            depth += 1
            if depth > MAX_DEPTH:
                return event.start_mark.line + 1
        elif isinstance(event, (yaml.SequenceEndEvent, yaml.MappingEndEvent)):
            depth -= 1
    return None


def _shape(data: Any) -> tuple[int, int]:
    """(deepest nesting, number of values) of loaded YAML, walked without recursion and
    stopped early past the limits (aliases can make a small text huge, or a cycle)."""
    deepest, count = 0, 0
    stack = [(data, 0)]
    while stack:
        node, depth = stack.pop()
        count += 1
        if isinstance(node, (dict, list)):
            deepest = max(deepest, depth + 1)
            if deepest > MAX_DEPTH or count > MAX_VALUES:
                break
            children = node.values() if isinstance(node, dict) else node
            stack.extend((child, depth + 1) for child in children)
    return deepest, count


def load_yaml(text: str, source: str, key: str = "") -> Any:
    """Parse YAML text; syntax errors become one-sentence CaseErrors naming the line, and
    nesting deeper than :data:`MAX_DEPTH` or more than :data:`MAX_VALUES` values too."""
    try:
        data = yaml.load(text, Loader=_CaseLoader)  # a SafeLoader subclass: no code runs
    except yaml.MarkedYAMLError as err:
        mark = err.problem_mark or err.context_mark
        where = f" line {mark.line + 1}, column {mark.column + 1}" if mark else ""
        problem = one_line(err.problem or err.context or "invalid YAML")
        raise CaseError(key, f"{source}{where}: {problem}; fix the YAML syntax there.") from None
    except yaml.YAMLError as err:
        raise CaseError(
            key, f"{source}: invalid YAML ({one_line(str(err))}); fix the syntax."
        ) from None
    except RecursionError:
        data = None
        deepest, count = MAX_DEPTH + 1, 0
    else:
        deepest, count = _shape(data)
    if deepest > MAX_DEPTH:
        line = _too_deep(text)
        where = f" line {line}" if line else ""
        raise CaseError(
            key,
            f"{source}{where}: lists and mappings are nested more than {MAX_DEPTH} deep; "
            "a case needs at most 6 levels, so check the brackets there.",
        )
    if count > MAX_VALUES:
        raise CaseError(
            key,
            f"{source}: the YAML holds more than {MAX_VALUES} values (are aliases "
            "repeating a list?); a case needs about a hundred.",
        )
    return data


def quoted(path: str | Path) -> str:
    """A file name quoted for a message, in full (control characters escaped)."""
    return repr(str(path))


def one_line(text: str) -> str:
    """Collapse whitespace (including newlines) so a message stays on one line."""
    return " ".join(str(text).split())
