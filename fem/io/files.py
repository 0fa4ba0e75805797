"""Plain result files: JSON, CSV tables and VTU meshes with point data.

They are written directly: callers write into a staging directory
(:func:`fem.io.staging.staged_directory`), whose swap makes the whole set atomic."""

from __future__ import annotations

import csv
import io
import json
import math
from collections.abc import Mapping, Sequence
from pathlib import Path

import meshio
import numpy as np

from fem.errors import SolverError
from fem.io.staging import write_text
from fem.mesh import Mesh


def _jsonable(value):
    if isinstance(value, Mapping):
        return {str(k): _jsonable(v) for k, v in value.items()}
    if isinstance(value, (list, tuple)):
        return [_jsonable(v) for v in value]
    if isinstance(value, np.ndarray):
        return _jsonable(value.tolist())
    if isinstance(value, (np.floating, float)):
        v = float(value)
        if not math.isfinite(v):
            raise SolverError(f"a result value is {v}; refusing to write NaN or Inf to a file.")
        return v
    if isinstance(value, (np.integer,)):
        return int(value)
    if isinstance(value, np.bool_):
        return bool(value)
    return value


def write_json(path: Path, data: Mapping) -> None:
    """Pretty JSON; NaN or Inf anywhere is an error, never a file."""
    write_text(path, json.dumps(_jsonable(data), indent=2, allow_nan=False) + "\n")


def write_csv(path: Path, columns: Mapping[str, Sequence]) -> None:
    """Columns of equal length; the keys are the header (units in the names)."""
    names = list(columns)
    data = [np.asarray(columns[n]) for n in names]
    for n, d in zip(names, data, strict=True):
        if d.dtype.kind == "f" and not np.all(np.isfinite(d)):
            raise SolverError(f"column {n} holds NaN or Inf; refusing to write {Path(path).name}.")
    buf = io.StringIO()
    w = csv.writer(buf, lineterminator="\n")
    w.writerow(names)
    for row in zip(*data, strict=True):
        w.writerow([f"{v:.10g}" if isinstance(v, (float, np.floating)) else v for v in row])
    write_text(path, buf.getvalue())


def write_vtu(path: Path, mesh: Mesh, point_data: Mapping[str, np.ndarray]) -> None:
    """The mesh with point-data arrays (vectors (n, 3) or scalars (n,)), VTK XML."""
    for name, arr in point_data.items():
        if not np.all(np.isfinite(arr)):
            raise SolverError(f"point data {name} holds NaN or Inf; refusing to write {path}.")
    m = meshio.Mesh(
        mesh.points,
        [(mesh.cell_type, mesh.cells)],
        point_data={k: np.ascontiguousarray(v, dtype=float) for k, v in point_data.items()},
    )
    meshio.write(Path(path), m, file_format="vtu")
