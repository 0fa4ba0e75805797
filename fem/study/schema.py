"""The study file: its keys, validated, as a :class:`Study` of :class:`Design` points."""

from __future__ import annotations

import itertools
import re
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from pydantic import Field, model_validator

from fem.case import KEY_PATH, load_case, load_yaml, read_text
from fem.case.fields import Checked, Text, fail
from fem.case.schema import Section, below, unknown_key, validate
from fem.errors import CaseError
from fem.study.constants import METHODS, SOLID_METHODS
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


def _base(value: Any) -> str:
    if not isinstance(value, str) or not value.strip():
        fail(f"expected the base case file, such as 'l35.yaml', got {shown(value)}.")
    return value


def _methods(value: Any) -> tuple[str, ...]:
    if (
        not isinstance(value, list)
        or not value
        or any(m not in METHODS for m in value)
        or len(set(value)) != len(value)
    ):
        fail(f"expected a list of distinct methods from {', '.join(METHODS)}, got {shown(value)}.")
    return tuple(value)


def _grid(value: Any) -> dict[str, list]:
    grid = _settings(value, allow_label=False)
    for k, values in grid.items():
        if not isinstance(values, list) or not values:
            fail(f"expected a non-empty list of values, got {shown(values)}.", k)
    return grid


def _designs(value: Any) -> tuple[tuple[str, dict[str, Any]], ...]:
    """(label, settings) per design."""
    if not isinstance(value, list) or not value:
        fail(f"expected a non-empty list of mappings, got {shown(value)}.")
    out = []
    for i, item in enumerate(value):
        settings = below(f"[{i}]", _settings, item, True)
        label = settings.pop("label", str(i + 1))
        if not isinstance(label, (str, int)):
            fail(f"expected a short text, got {shown(label)}.", f"[{i}].label")
        if not settings:
            fail("a design needs at least one case key to set.", f"[{i}]")
        out.append((str(label), settings))
    return tuple(out)


def _output(value: Any) -> str:
    if not isinstance(value, str) or not value.strip():
        fail(f"expected a directory such as 'results/table1', got {shown(value)}.")
    return value


class StudyFile(Section):
    """A study file's keys (the case keys it sets are checked against the case schema)."""

    name: Text(_NAME, "expected a short name such as 'table1'") | None = None
    base: Checked(_base, str)
    methods: Checked(_methods, tuple) | None = None
    vary: Checked(_grid, dict) | None = None
    designs: Checked(_designs, tuple) | None = None
    overrides: Checked(lambda v: _settings(v, False), dict) = Field(default_factory=dict)
    output: Checked(_output, str) | None = None

    @model_validator(mode="before")
    @classmethod
    def _vary_or_designs(cls, data: Any) -> Any:
        if isinstance(data, dict) and (data.get("vary") is None) == (data.get("designs") is None):
            fail("give either vary (a grid) or designs (a list), exactly one.", "vary")
        return data


STUDY_KEYS = tuple(StudyFile.model_fields)
"""The keys of a study file."""


def parse_study(
    raw: Any, source: str = "<dict>", root: Path | None = None, default_name: str = "study"
) -> Study:
    """Validate a raw study mapping; ``root`` is the directory ``base`` is relative to."""
    if not isinstance(raw, dict):
        raise CaseError("", f"{source}: a study file must be a mapping with keys base and vary.")
    study = validate(StudyFile, raw)
    base_path = (Path(root or ".") / study.base).resolve()
    try:
        base_raw = load_case(base_path).raw
    except CaseError as exc:
        raise CaseError("base", f"the base case {str(base_path)!r} is not valid ({exc})") from None
    base_element = base_raw.get("mesh", {}).get("element")
    default_solid = base_element if base_element in SOLID_METHODS else "hex20"
    methods = study.methods or ("beam", default_solid, "formulas")
    if study.vary is not None:
        keys = tuple(study.vary)
        designs = tuple(
            Design(i + 1, str(i + 1), dict(zip(keys, combo, strict=True)), "vary")
            for i, combo in enumerate(itertools.product(*(study.vary[k] for k in keys)))
        )
    else:
        designs = tuple(
            Design(i + 1, label, settings, f"designs[{i}]")
            for i, (label, settings) in enumerate(study.designs)
        )
        keys = tuple(dict.fromkeys(k for d in designs for k in d.settings))
    return Study(
        name=study.name or default_name, source=source, base_path=base_path,
        base_raw=base_raw, methods=methods, varied_keys=keys, designs=designs,
        common=study.overrides, output=None if study.output is None else Path(study.output),
    )  # fmt: skip


def _settings(value: Any, allow_label: bool) -> dict[str, Any]:
    """A mapping of dotted case keys, each checked against the case schema."""
    if not isinstance(value, dict):
        fail(f"expected a mapping of case keys to values, got {shown(value)}.")
    out: dict[str, Any] = {}
    for k, v in value.items():
        if allow_label and k == "label":
            out[k] = v
            continue
        if not isinstance(k, str) or not KEY_PATH.fullmatch(k):
            fail(
                "is not a case key path; write it like 'geometry.cantilever.length' or "
                "'point_mass.position[0]'.",
                str(k),
            )
        problem = unknown_key(k)
        if problem is not None:
            fail(problem, k)
        out[k] = v
    return out
