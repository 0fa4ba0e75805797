"""The recording format of a shaker test, its writer and its reader.

A recordings directory holds ``index.csv`` and one CSV per recording.

``index.csv`` (``#`` starts a comment line), one row per recording:

- ``file``: the recording's CSV, relative to the directory;
- ``frequency_hz``: the nominal excitation frequency;
- ``level_g``: the nominal level (the commanded base acceleration amplitude, G; a torque
  setting may be written as its nominal acceleration);
- ``calibration`` (optional): 1 for a recording of the calibration set, 0 otherwise
  (default: 1 for the recordings at or below 40 Hz);
- ``sampling_hz`` (optional): the sampling rate the recording must have.

A recording CSV: comment lines ``# key: value`` (the scale factors below, and anything
else as free text), a header naming the columns, then one row per sample:

- ``time_s``: the sample times (uniform within 1 % of the median step);
- the base accelerometer, one of ``accel_g``, ``accel_m_s2``, ``accel_counts`` (counts
  need the header line ``# accel_lsb_per_g: 16384``);
- the gyroscope, one of ``gyro_deg_s``, ``gyro_mV`` (needs ``# gyro_mV_per_deg_s: 5``),
  ``gyro_counts`` (needs ``# gyro_lsb_per_deg_s: 131``).

``# gyro_mV_per_deg_s: 5`` beside ``gyro_deg_s`` gives the gyroscope's analog sensitivity
for the calibration curve in mV. Every problem is a :class:`RecordingError`: one
sentence naming the file and what to fix.
"""

from __future__ import annotations

import csv
import io
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from fem.constants import STANDARD_GRAVITY
from fem.errors import JerkfemError

INDEX = "index.csv"
ACCEL_COLUMNS = {"accel_g": 1.0, "accel_m_s2": 1.0 / STANDARD_GRAVITY, "accel_counts": None}
GYRO_COLUMNS = {"gyro_deg_s": 1.0, "gyro_mV": None, "gyro_counts": None}
SCALE_KEYS = {
    "accel_counts": "accel_lsb_per_g",
    "gyro_mV": "gyro_mV_per_deg_s",
    "gyro_counts": "gyro_lsb_per_deg_s",
}
STEP_TOLERANCE = 0.01  # relative deviation of any time step from the median step
DEFAULT_CALIBRATION_TOP_HZ = 40.0


class RecordingError(JerkfemError):
    """A recording or the index cannot be used (exit status 2, like any bad input)."""

    exit_code = 2


@dataclass(frozen=True)
class Recording:
    """One recording in physical units: base acceleration (G) and gyroscope (deg/s)."""

    file: str
    frequency_hz: float
    level_g: float
    time_s: np.ndarray
    accel_g: np.ndarray
    gyro_deg_s: np.ndarray
    calibration: bool
    gyro_mV_per_deg_s: float | None = None  # the gyroscope's analog sensitivity, if known
    notes: tuple[str, ...] = field(default=())  # free comment lines of the file

    @property
    def sampling_hz(self) -> float:
        return 1.0 / float(np.median(np.diff(self.time_s)))

    @property
    def duration_s(self) -> float:
        return float(self.time_s[-1] - self.time_s[0]) + 1.0 / self.sampling_hz


def recording_text(rec: Recording) -> str:
    """The CSV text of a recording (see the module docstring)."""
    buf = io.StringIO()
    for note in rec.notes:
        buf.write(f"# {note}\n")
    if rec.gyro_mV_per_deg_s is not None:
        buf.write(f"# gyro_mV_per_deg_s: {rec.gyro_mV_per_deg_s:.10g}\n")
    buf.write("time_s,accel_g,gyro_deg_s\n")
    np.savetxt(
        buf,
        np.column_stack([rec.time_s, rec.accel_g, rec.gyro_deg_s]),
        fmt=("%.9g", "%.9g", "%.9g"),
        delimiter=",",
    )
    return buf.getvalue()


def index_text(recordings: list[Recording], sampling_hz: float | None = None) -> str:
    rows = ["file,frequency_hz,level_g,calibration" + (",sampling_hz" if sampling_hz else "")]
    for r in recordings:
        extra = f",{sampling_hz:.10g}" if sampling_hz else ""
        rows.append(f"{r.file},{r.frequency_hz:.10g},{r.level_g:.10g},{int(r.calibration)}{extra}")
    return "\n".join(rows) + "\n"


def write_recordings(directory: Path, recordings: list[Recording], sampling_hz: float) -> None:
    """``index.csv`` and one CSV per recording into ``directory``."""
    from fem.io.staging import write_text

    for rec in recordings:
        write_text(Path(directory) / rec.file, recording_text(rec))
    write_text(Path(directory) / INDEX, index_text(recordings, sampling_hz))


# --------------------------------------------------------------------------- reading


def _fail(path: Path, problem: str) -> RecordingError:
    return RecordingError(f"{path}: {problem}")


def _table(path: Path) -> tuple[list[str], list[list[str]], dict[str, str], list[str]]:
    """Header, rows, ``# key: value`` comments and the other comment lines of a CSV."""
    try:
        text = path.read_text(encoding="utf-8")
    except (OSError, UnicodeDecodeError) as err:
        raise _fail(path, f"cannot be read as a text file ({err})") from None
    keys: dict[str, str] = {}
    notes: list[str] = []
    body = []
    for line in text.splitlines():
        if line.startswith("#"):
            content = line[1:].strip()
            key, sep, value = content.partition(":")
            if sep and key.strip() in SCALE_KEYS.values():
                keys[key.strip()] = value.strip()
            elif content:
                notes.append(content)
        elif line.strip():
            body.append(line)
    if not body:
        raise _fail(path, "holds no header and no data; see the recording format in the docs")
    reader = csv.reader(body)
    header = [name.strip() for name in next(reader)]
    return header, list(reader), keys, notes


def _scale(path: Path, keys: dict[str, str], key: str) -> float:
    if key not in keys:
        raise _fail(
            path,
            f"has no '# {key}: VALUE' header line, which its counts or mV "
            "column needs to be read in physical units; add it",
        )
    try:
        value = float(keys[key])
    except ValueError:
        value = float("nan")
    if not np.isfinite(value) or value <= 0:
        raise _fail(path, f"the header line '{key}' is {keys[key]!r}; give a positive number")
    return value


def read_index(directory: Path) -> list[dict]:
    """The rows of ``directory/index.csv`` (file, frequency_hz, level_g, calibration,
    sampling_hz or None), checked."""
    directory = Path(directory)
    if not directory.is_dir():
        raise RecordingError(
            f"{directory}: is not a directory; give the directory that holds "
            "index.csv and the recordings (jerkfem shaker writes one)"
        )
    path = directory / INDEX
    if not path.is_file():
        raise _fail(
            directory,
            "has no index.csv; add one with the columns file, "
            "frequency_hz, level_g (one row per recording)",
        )
    header, rows, _, _ = _table(path)
    for name in ("file", "frequency_hz", "level_g"):
        if name not in header:
            raise _fail(
                path,
                f"has no column {name!r}; its header must name file, "
                "frequency_hz and level_g (calibration, sampling_hz optional)",
            )
    col = {name: header.index(name) for name in header}
    out = []
    for number, row in enumerate(rows, start=2):
        if len(row) != len(header):
            raise _fail(path, f"row {number} has {len(row)} fields, the header {len(header)}")
        values = {}
        for name in ("frequency_hz", "level_g", "sampling_hz", "calibration"):
            if name not in col:
                continue
            try:
                values[name] = float(row[col[name]])
            except ValueError:
                values[name] = float("nan")
            if not np.isfinite(values[name]) or (values[name] <= 0 and name != "calibration"):
                raise _fail(
                    path, f"row {number}: {name} is {row[col[name]]!r}; give a positive number"
                )
        f = values["frequency_hz"]
        calibration = values.get("calibration", float(f <= DEFAULT_CALIBRATION_TOP_HZ))
        out.append(
            {
                "file": row[col["file"]].strip(),
                "frequency_hz": f,
                "level_g": values["level_g"],
                "calibration": bool(calibration),
                "sampling_hz": values.get("sampling_hz"),
                "row": number,
            }
        )
    if not out:
        raise _fail(path, "lists no recordings; add one row per recording")
    return out


def _column(path: Path, header, rows, keys, choices: dict, what: str) -> np.ndarray:
    names = [n for n in choices if n in header]
    if not names:
        hints = ", ".join(
            n + (f" (with a '# {SCALE_KEYS[n]}: VALUE' line)" if n in SCALE_KEYS else "")
            for n in choices
        )
        raise _fail(path, f"has no {what} channel; name a column {hints}")
    name = names[0]
    values = _numbers(path, rows, header.index(name), name)
    factor = choices[name]
    if factor is None:  # counts or mV: the header's scale to G or deg/s
        factor = 1.0 / _scale(path, keys, SCALE_KEYS[name])
    return values * factor


def _numbers(path: Path, rows, index: int, name: str) -> np.ndarray:
    try:
        values = np.array([float(r[index]) for r in rows])
    except (ValueError, IndexError):
        bad = next(i for i, r in enumerate(rows) if not _is_number(r, index))
        raise _fail(path, f"column {name}, data row {bad + 1} is not a number") from None
    bad = np.flatnonzero(~np.isfinite(values))
    if bad.size:
        raise _fail(path, f"column {name}, data row {bad[0] + 1} is {values[bad[0]]}")
    return values


def _is_number(row, index: int) -> bool:
    try:
        float(row[index])
    except (ValueError, IndexError):
        return False
    return True


def read_recording(directory: Path, entry: dict) -> Recording:
    """One recording of the index, in G and deg/s, its sampling checked."""
    path = Path(directory) / entry["file"]
    if not path.is_file():
        raise _fail(
            Path(directory) / INDEX,
            f"row {entry['row']} names {entry['file']!r}, which is not a file in the directory",
        )
    header, rows, keys, notes = _table(path)
    if "time_s" not in header:
        raise _fail(
            path, "has no time_s column; the first column must be the sample times in seconds"
        )
    t = _numbers(path, rows, header.index("time_s"), "time_s")
    if t.size < 16:
        raise _fail(path, f"has {t.size} samples; a recording needs many periods of its excitation")
    steps = np.diff(t)
    step = float(np.median(steps))
    if step <= 0 or np.any(steps <= 0):
        raise _fail(path, "its time_s column does not increase at every sample")
    worst = float(np.max(np.abs(steps - step)) / step)
    if worst > STEP_TOLERANCE:
        raise _fail(
            path,
            f"is not uniformly sampled: a time step differs from the median "
            f"{step:.6g} s by {worst * 100:.3g} %; resample it to a uniform "
            "rate",
        )
    rate = 1.0 / step
    if entry["sampling_hz"] is not None and abs(rate - entry["sampling_hz"]) > 0.01 * rate:
        raise _fail(
            path, f"is sampled at {rate:.6g} Hz, but index.csv says {entry['sampling_hz']:.6g} Hz"
        )
    f = entry["frequency_hz"]
    if f >= 0.5 * rate:
        raise _fail(
            path,
            f"is sampled at {rate:.6g} Hz, too slowly for its {f:g} Hz "
            f"excitation (Nyquist {0.5 * rate:.6g} Hz)",
        )
    accel = _column(path, header, rows, keys, ACCEL_COLUMNS, "accelerometer")
    gyro = _column(path, header, rows, keys, GYRO_COLUMNS, "gyroscope")
    mV = float(keys["gyro_mV_per_deg_s"]) if "gyro_mV_per_deg_s" in keys else None
    if mV is not None:
        mV = _scale(path, keys, "gyro_mV_per_deg_s")
    return Recording(
        file=entry["file"],
        frequency_hz=f,
        level_g=entry["level_g"],
        time_s=t,
        accel_g=accel,
        gyro_deg_s=gyro,
        calibration=entry["calibration"],
        gyro_mV_per_deg_s=mV,
        notes=tuple(notes),
    )


def read_recordings(directory: Path) -> list[Recording]:
    """Every recording of ``directory/index.csv`` (the first bad one stops the reading)."""
    return [read_recording(directory, entry) for entry in read_index(directory)]
