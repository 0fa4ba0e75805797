"""``fitted.yaml``: the case file as written, with the fitted values put in its place.

Each changed key that the file holds as a single value (or a flow list or mapping such as
``[30 mm, 0 mm, 0.25 mm]``) is replaced in the text itself by YAML flow text (at
the position YAML reports for it), so comments, order and layout stay. A key the file
does not hold (a default, or an override that replaces a whole section) makes the file
be written anew from the case's mapping instead, with a header saying the comments were
lost. Relative paths in the case (``mesh.file``, ``transient.record``) are rewritten to
hold from the results directory, so that ``jerkfem run fitted.yaml`` reads the same files.
"""

from __future__ import annotations

import copy
import json
import os
import re
from collections.abc import Mapping
from pathlib import Path
from typing import Any

import yaml

from fem.case import apply_override, load_yaml, lookup, steps_of
from fem.transient.examples import EXAMPLE_PREFIX

PATH_KEYS = ("mesh.file", "transient.record")
"""Case keys holding a path relative to the case file's folder."""
_PLAIN = re.compile(r"[A-Za-z0-9 ._+\-/*^()]+")


def _value_node(root: yaml.Node | None, path: str) -> yaml.Node | None:
    """The YAML node at ``path`` when its text can be replaced in place (a single value or
    a flow collection such as ``[30 mm, 0 mm, 0.25 mm]``), else None."""
    node = root
    for step in steps_of(path):
        if isinstance(step, str) and isinstance(node, yaml.MappingNode):
            node = next((v for k, v in node.value if getattr(k, "value", None) == step), None)
        elif isinstance(step, int) and isinstance(node, yaml.SequenceNode):
            node = node.value[step] if step < len(node.value) else None
        else:
            return None
    if isinstance(node, yaml.ScalarNode) or getattr(node, "flow_style", False):
        return node
    return None


def _yaml_text(value: Any) -> str:
    """A single value as YAML text that reads back as ``value`` in any context."""
    if isinstance(value, str) and _PLAIN.fullmatch(value) and value.strip() == value:
        try:
            if yaml.safe_load(value) == value:
                return value
        except yaml.YAMLError:
            pass
    return json.dumps(value, ensure_ascii=False)


def relocated_paths(raw: Mapping, case_dir: Path, out_dir: Path) -> dict[str, str]:
    """The path keys of ``raw`` rewritten to hold from ``out_dir`` instead of ``case_dir``."""
    out = {}
    for key in PATH_KEYS:
        value = lookup(raw, key)
        if not isinstance(value, str) or value.startswith(EXAMPLE_PREFIX):
            continue
        if Path(value).is_absolute():
            continue
        target = (case_dir / value).resolve()
        out[key] = os.path.relpath(target, out_dir.resolve())
    return out


def fitted_yaml(text: str, raw: Mapping, changes: Mapping[str, Any], header: str) -> str:
    """The case file ``text`` (whose mapping after overrides is ``raw``) with ``changes``
    (key path -> new value) applied, preceded by the comment lines of ``header``."""
    comment = "".join(f"# {line}\n" if line else "#\n" for line in header.splitlines())
    try:
        root = yaml.compose(text, Loader=yaml.SafeLoader)
    except yaml.YAMLError:  # pragma: no cover - the case file was read already
        root = None
    spans = []
    for key, value in changes.items():
        node = _value_node(root, key)
        if node is None or lookup(raw, key) is None:
            spans = None
            break
        spans.append((node.start_mark.index, node.end_mark.index, _yaml_text(value)))
    if spans is not None and _untouched_by_overrides(text, raw, changes):
        for start, end, new in sorted(spans, reverse=True):
            text = text[:start] + new + text[end:]
        return comment + text
    data = copy.deepcopy(dict(raw))
    for key, value in changes.items():
        apply_override(data, f"{key}={json.dumps(value)}")
    body = yaml.safe_dump(
        data, sort_keys=False, allow_unicode=True, default_flow_style=None, width=1000
    )
    return (
        comment
        + "# (written anew from the case: the original file's comments are not kept)\n"
        + body
    )


def _untouched_by_overrides(text: str, raw: Mapping, changes: Mapping[str, Any]) -> bool:
    """True when the file's own mapping, with ``changes`` applied, is ``raw`` with them:
    no ``--set`` override changed anything else."""
    data = load_yaml(text, "the case file")
    ours = copy.deepcopy(dict(raw))
    for key, value in changes.items():
        for mapping in (data, ours):
            apply_override(mapping, f"{key}={json.dumps(value)}")
    return data == ours
