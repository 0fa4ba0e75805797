"""The study file: its keys, validated, as a :class:`Study` of :class:`Design` points."""

from __future__ import annotations

import itertools
import re
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from fem.case import KEY_PATH, load_case, load_yaml, read_text
from fem.case.schema import unknown_key
from fem.errors import CaseError
from fem.study.constants import METHODS, SOLID_METHODS, STUDY_KEYS
from fem.units import shown

_NAME = re.compile(r"[A-Za-z0-9][A-Za-z0-9._+-]{0,99}")


@dataclass(frozen=True)
class Design:
    """One design point: 1-based ``index``, a ``label`` and its own case settings."""

    index: int
    label: str
    settings: dict[str, Any]
    where: str  # the study key the settings came from (for messages)


@dataclass(frozen=True)
class Study:
    """A validated study file."""

    name: str
    source: str
    base_path: Path
    base_raw: dict
    methods: tuple[str, ...]
    varied_keys: tuple[str, ...]
    designs: tuple[Design, ...]
    common: dict[str, Any]
    output: Path | None


def load_study(path: str | Path) -> Study:
    """Read and validate a study file (the base case must be a valid case by itself)."""
    path = Path(path)
    raw = load_yaml(read_text(path), repr(str(path)))
    stem = re.sub(r"[^A-Za-z0-9._+-]", "_", path.stem) or "study"
    return parse_study(raw, source=str(path), root=path.resolve().parent, default_name=stem)


def parse_study(
    raw: Any, source: str = "<dict>", root: Path | None = None, default_name: str = "study"
) -> Study:
    """Validate a raw study mapping; ``root`` is the directory ``base`` is relative to."""
    if not isinstance(raw, dict):
        raise CaseError("", f"{source}: a study file must be a mapping with keys base and vary.")
    for k in raw:
        if k not in STUDY_KEYS:
            raise CaseError(str(k), f"unknown study key; allowed: {', '.join(STUDY_KEYS)}.")
    name = raw.get("name", default_name)
    if not isinstance(name, str) or not _NAME.fullmatch(name):
        raise CaseError("name", f"expected a short name such as 'table1', got {shown(name)}.")
    if not isinstance(raw.get("base"), str) or not raw["base"].strip():
        raise CaseError("base", "required: the base case file, such as 'l35.yaml'.")
    base_path = (Path(root or ".") / raw["base"]).resolve()
    try:
        base_raw = load_case(base_path).raw
    except CaseError as exc:
        raise CaseError("base", f"the base case {str(base_path)!r} is not valid ({exc})") from None
    base_element = base_raw.get("mesh", {}).get("element")
    default_solid = base_element if base_element in SOLID_METHODS else "hex20"
    methods = raw.get("methods")
    if methods is None:
        methods = ["beam", default_solid, "formulas"]
    if (
        not isinstance(methods, list)
        or not methods
        or any(m not in METHODS for m in methods)
        or len(set(methods)) != len(methods)
    ):
        raise CaseError(
            "methods",
            f"expected a list of distinct methods from {', '.join(METHODS)}, got {shown(methods)}.",
        )
    common = _settings(raw.get("overrides") or {}, "overrides", allow_label=False)
    has_vary, has_designs = raw.get("vary") is not None, raw.get("designs") is not None
    if has_vary == has_designs:
        raise CaseError("vary", "give either vary (a grid) or designs (a list), exactly one.")
    if has_vary:
        grid = _settings(raw["vary"], "vary", allow_label=False)
        for k, values in grid.items():
            if not isinstance(values, list) or not values:
                raise CaseError(f"vary.{k}", f"expected a non-empty list of values, got "
                                f"{shown(values)}.")  # fmt: skip
        keys = tuple(grid)
        designs = tuple(
            Design(i + 1, str(i + 1), dict(zip(keys, combo, strict=True)), "vary")
            for i, combo in enumerate(itertools.product(*(grid[k] for k in keys)))
        )
    else:
        items = raw["designs"]
        if not isinstance(items, list) or not items:
            raise CaseError(
                "designs", f"expected a non-empty list of mappings, got {shown(items)}."
            )
        designs_l, keys_l = [], []
        for i, item in enumerate(items):
            where = f"designs[{i}]"
            s = _settings(item, where, allow_label=True)
            label = s.pop("label", str(i + 1))
            if not isinstance(label, (str, int)):
                raise CaseError(f"{where}.label", f"expected a short text, got {shown(label)}.")
            if not s:
                raise CaseError(where, "a design needs at least one case key to set.")
            designs_l.append(Design(i + 1, str(label), s, where))
            keys_l += [k for k in s if k not in keys_l]
        designs, keys = tuple(designs_l), tuple(keys_l)
    output = raw.get("output")
    if output is not None and (not isinstance(output, str) or not output.strip()):
        raise CaseError("output", f"expected a directory such as 'results/table1', got "
                        f"{shown(output)}.")  # fmt: skip
    return Study(
        name=name, source=source, base_path=base_path, base_raw=base_raw,
        methods=tuple(methods), varied_keys=keys, designs=designs, common=common,
        output=None if output is None else Path(output),
    )  # fmt: skip


def _settings(value: Any, where: str, allow_label: bool) -> dict[str, Any]:
    """A mapping of dotted case keys, each checked against the case schema."""
    if not isinstance(value, dict):
        raise CaseError(where, f"expected a mapping of case keys to values, got {shown(value)}.")
    out: dict[str, Any] = {}
    for k, v in value.items():
        if allow_label and k == "label":
            out[k] = v
            continue
        if not isinstance(k, str) or not KEY_PATH.fullmatch(k):
            raise CaseError(
                f"{where}.{k}", "is not a case key path; write it like "
                "'geometry.cantilever.length' or 'point_mass.position[0]'.",
            )  # fmt: skip
        problem = unknown_key(k)
        if problem is not None:
            raise CaseError(f"{where}.{k}", problem)
        out[k] = v
    return out
