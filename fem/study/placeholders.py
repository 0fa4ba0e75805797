"""Each design as ``--set`` overrides of the base case, ``{dotted.key}`` placeholders resolved."""

from __future__ import annotations

import copy
import json
import re
from collections.abc import Mapping, Sequence
from pathlib import Path
from typing import Any

from fem.case import KEY_PATH, STEP, Case, apply_override, load_case, parse_case
from fem.errors import CaseError
from fem.study.schema import Design, Study
from fem.units import shown

_PLACEHOLDER = re.compile(r"\{([^{}]*)\}")


def _yaml_value(value: Any, where: str = "") -> str:
    """A value as YAML flow text (JSON is YAML) for a ``KEY=VALUE`` override."""
    try:
        return json.dumps(value, ensure_ascii=False, allow_nan=False)
    except (TypeError, ValueError):
        raise CaseError(
            where, f"{shown(value)} is not a case value; write a number, text or a list."
        ) from None


def _has_placeholder(value: Any) -> bool:
    if isinstance(value, str):
        return bool(_PLACEHOLDER.search(value))
    if isinstance(value, list):
        return any(_has_placeholder(v) for v in value)
    if isinstance(value, dict):
        return any(_has_placeholder(v) for v in value.values())
    return False


def _lookup(raw: Any, path: str, where: str) -> Any:
    node = raw
    for name, index in STEP.findall(path):
        if name:
            if not isinstance(node, dict) or name not in node:
                raise CaseError(where, f"the placeholder {{{path}}} names a key the case lacks.")
            node = node[name]
        else:
            i = int(index)
            if not isinstance(node, list) or i >= len(node):
                raise CaseError(where, f"the placeholder {{{path}}} names a missing list item.")
            node = node[i]
    return node


def _substitute(value: Any, raw: dict, where: str) -> Any:
    if isinstance(value, list):
        return [_substitute(v, raw, f"{where}[{i}]") for i, v in enumerate(value)]
    if isinstance(value, dict):
        return {k: _substitute(v, raw, f"{where}.{k}") for k, v in value.items()}
    if not isinstance(value, str):
        return value
    whole = _PLACEHOLDER.fullmatch(value.strip())
    if whole and KEY_PATH.fullmatch(whole.group(1).strip()):
        found = _lookup(raw, whole.group(1).strip(), where)
        if _has_placeholder(found):
            raise CaseError(where, f"the placeholder {value!r} refers to another placeholder.")
        return copy.deepcopy(found)

    def text(match: re.Match) -> str:
        key = match.group(1).strip()
        if not KEY_PATH.fullmatch(key):
            raise CaseError(where, f"{{{key}}} is not a case key path such as "
                            "{geometry.cantilever.length}.")  # fmt: skip
        found = _lookup(raw, key, where)
        if isinstance(found, (dict, list)) or _has_placeholder(found):
            raise CaseError(where, f"the placeholder {{{key}}} must name a single value.")
        return str(found)

    return _PLACEHOLDER.sub(text, value)


def design_overrides(study: Study, design: Design) -> list[str]:
    """The design's ``KEY=VALUE`` overrides (common first, then its own), placeholders
    resolved against the design's case. Raises CaseError naming the study key."""
    items = [(f"overrides.{k}", k, v) for k, v in study.common.items()]
    items += [(f"{design.where}.{k}", k, v) for k, v in design.settings.items()]
    raw = copy.deepcopy(study.base_raw)
    for where, key, value in items:
        if not _has_placeholder(value):
            try:
                apply_override(raw, f"{key}={_yaml_value(value, where)}")
            except CaseError as exc:
                raise CaseError(where, exc.message) from None
    out = []
    for where, key, value in items:
        if _has_placeholder(value):
            value = _substitute(value, raw, where)
        out.append(f"{key}={_yaml_value(value, where)}")
    return out


def case_with(base: str | Path | Mapping, overrides: Sequence[str], source: str = "") -> Case:
    """The base case (a file, or a raw mapping as read from one) with ``--set`` overrides."""
    if not isinstance(base, Mapping):
        return load_case(base, overrides)
    raw = copy.deepcopy(dict(base))
    for text in overrides:
        apply_override(raw, text)
    return parse_case(raw, source=source or "<study>")
