"""Plain result files: JSON, CSV tables and VTU meshes with point data.

They are written directly: callers write into a staging directory
(:func:`fem.io.staging.staged_directory`), whose swap makes the whole set atomic."""

from __future__ import annotations

import csv
import io
import json
import math
import re
from collections.abc import Mapping, Sequence
from pathlib import Path
from xml.sax.saxutils import escape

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


#: units of the point-data arrays jerkfem writes, by name (the first pattern matching)
UNITS = (
    (re.compile(r"mode_\d+$"), "1 (mode shape scaled to a largest component of 1)"),
    (re.compile(r"rotation_\d+$"), "rad (on the scale of the mode_N of the same number)"),
    (re.compile(r".*_phase_deg$"), "deg"),
    (re.compile(r"u_per_G_.*"), "m per G of base acceleration (complex amplitude parts)"),
    (re.compile(r"rot_per_G_.*"), "rad per G of base acceleration (complex amplitude parts)"),
    (re.compile(r"(displacement|u)$"), "m"),
    (
        re.compile(r"von_mises_pa_per_G_.*"),
        "Pa per G of base acceleration (largest over the phase cycle)",
    ),
    (re.compile(r"(stress|von_mises|.*_pa)$"), "Pa"),
)


def unit_of(name: str) -> str | None:
    """The unit of a point-data array jerkfem writes (None: not one of :data:`UNITS`)."""
    return next((unit for pattern, unit in UNITS if pattern.match(name)), None)


def write_vtu(
    path: Path,
    mesh: Mesh,
    point_data: Mapping[str, np.ndarray],
    field_data: Mapping[str, Sequence[float]] | None = None,
    units: Mapping[str, str] | None = None,
) -> None:
    """The mesh with point-data arrays (vectors (n, 3) or scalars (n,)), VTK XML.

    The file's field data holds the numbers of ``field_data`` (such as
    ``frequencies_hz``: the mode frequencies) and ``units``: a JSON object of each point
    array's unit (``units`` given here, else :func:`unit_of`), stored as its UTF-8 bytes
    (VTK's string arrays are not read by meshio):
    ``json.loads(bytes(meshio.read(path).field_data["units"]))``.
    """
    for name, arr in point_data.items():
        if not np.all(np.isfinite(arr)):
            raise SolverError(f"point data {name} holds NaN or Inf; refusing to write {path}.")
    m = meshio.Mesh(
        mesh.points,
        [(mesh.cell_type, mesh.cells)],
        point_data={k: np.ascontiguousarray(v, dtype=float) for k, v in point_data.items()},
    )
    # binary, uncompressed: zlib (meshio's default) took 1.1 s for the 0.5 mm L-35's
    # harmonic.vtu against 0.1 s, to make the file 26 % smaller (point data of floats
    # compresses poorly): benchmarks/README.md "Session 5"
    meshio.write(Path(path), m, file_format="vtu", compression=None)
    described = {k: (units or {}).get(k) or unit_of(k) for k in point_data}
    arrays = {k: np.asarray(v, float).ravel() for k, v in (field_data or {}).items()}
    for name, values in arrays.items():
        if not np.all(np.isfinite(values)):
            raise SolverError(f"field data {name} holds NaN or Inf; refusing to write {path}.")
    text = json.dumps({k: v for k, v in described.items() if v}, ensure_ascii=False)
    _add_field_data(Path(path), arrays, text.encode("utf-8"))


#: bytes that hold meshio's VTU header up to ``<UnstructuredGrid>`` (about 150)
_HEAD_BYTES = 4096


def _add_field_data(path: Path, arrays: Mapping[str, np.ndarray], units: bytes) -> None:
    """Insert a ``<FieldData>`` block (ASCII arrays) into the VTU file meshio wrote (its
    writer has none)."""
    rows = [
        f'<DataArray type="Float64" Name="{escape(name, {chr(34): "&quot;"})}" '
        f'NumberOfTuples="{values.size}" format="ascii">'
        + " ".join(f"{v:.17g}" for v in values)
        + "</DataArray>"
        for name, values in arrays.items()
    ]
    rows.append(
        f'<DataArray type="UInt8" Name="units" NumberOfTuples="{len(units)}" format="ascii">'
        + " ".join(str(b) for b in units)
        + "</DataArray>"
    )
    block = ("<FieldData>\n" + "\n".join(rows) + "\n</FieldData>\n").encode("ascii")
    tag = b"<UnstructuredGrid>\n"
    # in place: the rest of the file moves by the block (not read whole, joined and
    # written anew: 0.07-0.38 s against 0.016-0.03 s for the 0.5 mm L-35's 28 MB
    # harmonic.vtu, benchmarks/README.md "Session 7")
    with open(path, "r+b") as f:
        head = f.read(_HEAD_BYTES)
        at = head.index(tag) + len(tag)
        f.seek(at)
        rest = f.read()
        f.seek(at)
        f.write(block)
        f.write(rest)
