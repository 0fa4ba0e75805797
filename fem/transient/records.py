"""Ground-motion records: read one trace in physical units, correct its baseline, scale it
and resample it to the integration step without adding content above its own Nyquist.

Formats:

- CSV with a header naming the columns and their units: ``time_s`` and one of
  ``accel_gal``, ``accel_g``, ``accel_m_s2`` (``#`` starts a comment line);
- PEER NGA ``.AT2`` (four header lines, the fourth giving ``NPTS`` and ``DT``, then the
  acceleration in G);
- everything ObsPy reads (K-NET/KiK-net, Kinemetrics EVT, SAC, miniSEED, GSE2, ...), with
  the file's own calibration applied: ``trace.data * trace.stats.calib`` is m/s^2 for a
  K-NET/KiK-net file; for Kinemetrics EVT it is volts and the header's sensor sensitivity
  (``chan_sensitivity``, V/g) turns it into G. Other ObsPy formats must carry a
  calibration to m/s^2 (SAC with ``idep`` = acceleration in nm/s^2 is converted).

Every problem is a :class:`RecordError`: one sentence naming the file and what is wrong.
"""

from __future__ import annotations

import csv
import re
import warnings
from dataclasses import dataclass, replace
from pathlib import Path

import numpy as np
from scipy import signal

from fem.constants import STANDARD_GRAVITY
from fem.errors import JerkfemError


class RecordError(JerkfemError):
    """A ground-motion record cannot be used (exit status 2, like any bad input)."""

    exit_code = 2


#: CSV acceleration columns and their factor to m/s^2
CSV_UNITS: dict[str, float] = {
    "accel_gal": 0.01,
    "accel_g": STANDARD_GRAVITY,
    "accel_m_s2": 1.0,
}
_RELATIVE_STEP_TOLERANCE = 1e-4  # a CSV time column may vary this much from uniform


@dataclass(frozen=True)
class Record:
    """One acceleration trace at a uniform step: ``accel`` in m/s^2, ``time_step`` in s.

    ``source`` says where it came from (file, format, trace, calibration applied) and
    ``processing`` lists what was done to it since, in order, as sentences for the output.
    """

    path: str
    accel: np.ndarray
    time_step: float
    source: str
    processing: tuple[str, ...] = ()

    @property
    def duration(self) -> float:
        return self.time_step * (self.accel.size - 1)

    @property
    def time(self) -> np.ndarray:
        return np.arange(self.accel.size) * self.time_step

    @property
    def nyquist_hz(self) -> float:
        return 0.5 / self.time_step

    @property
    def pga(self) -> float:
        """Peak ground acceleration, m/s^2."""
        return float(np.max(np.abs(self.accel))) if self.accel.size else 0.0


def _fail(path: Path | str, problem: str) -> RecordError:
    return RecordError(f"record {path}: {problem}")


def read_record(path: str | Path, component: str | None = None) -> Record:
    """The record in ``path`` in m/s^2 (no processing yet); ``component`` picks one trace
    of a seismic file by channel name (K-NET ``EW``, EVT ``0``, ...); CSV and .AT2 files
    hold one trace and ignore it."""
    path = Path(path)
    if not path.is_file():
        raise _fail(path, "no such file; give the path of a CSV, PEER .AT2 or seismic file")
    suffix = path.suffix.lower()
    if suffix == ".csv":
        record = _read_csv(path)
    elif suffix == ".at2":
        record = _read_at2(path)
    else:
        record = _read_obspy(path, component)
    _check_samples(path, record.accel)
    return record


def _check_samples(path: Path, accel: np.ndarray) -> None:
    if accel.size < 2:
        raise _fail(path, f"has {accel.size} sample(s); a record needs at least two")
    bad = np.flatnonzero(~np.isfinite(accel))
    if bad.size:
        raise _fail(
            path, f"sample {bad[0]} is not a finite number ({accel[bad[0]]}); "
            f"{bad.size} non-finite sample(s) in all",
        )  # fmt: skip


def _check_step(path: Path, dt: float) -> float:
    if not np.isfinite(dt) or dt <= 0:
        raise _fail(path, f"the time step is {dt!r}; it must be a positive number of seconds")
    return float(dt)


def _read_csv(path: Path) -> Record:
    try:
        text = path.read_text(encoding="utf-8")
    except (OSError, UnicodeDecodeError) as err:
        raise _fail(path, f"cannot be read as a text file ({err})") from None
    lines = [line for line in text.splitlines() if line.strip() and not line.startswith("#")]
    if not lines:
        raise _fail(path, "is empty; expected a header such as 'time_s,accel_g'")
    header = [name.strip() for name in next(csv.reader([lines[0]]))]
    if "time_s" not in header:
        raise _fail(path, f"has no time_s column (header: {', '.join(header)})")
    accel_cols = [name for name in header if name.startswith("accel")]
    if len(accel_cols) != 1 or accel_cols[0] not in CSV_UNITS:
        given = ", ".join(accel_cols) or "none"
        raise _fail(
            path, f"needs exactly one acceleration column named {', '.join(CSV_UNITS)} "
            f"(found: {given}); the name gives the unit",
        )  # fmt: skip
    t_col, a_col = header.index("time_s"), header.index(accel_cols[0])
    rows = list(csv.reader(lines[1:]))
    try:
        t = np.array([float(r[t_col]) for r in rows])
        a = np.array([float(r[a_col]) for r in rows])
    except (ValueError, IndexError):
        bad = next(i for i, r in enumerate(rows) if len(r) <= max(t_col, a_col) or not _floats(r))
        raise _fail(path, f"line {bad + 2} is not a row of numbers: {lines[bad + 1]!r}") from None
    if t.size < 2:
        raise _fail(path, f"has {t.size} sample(s); a record needs at least two")
    steps = np.diff(t)
    if not np.all(np.isfinite(t)):
        raise _fail(path, "the time_s column has a non-finite value")
    dt = _check_step(path, float(np.mean(steps)))
    if np.any(steps <= 0):
        i = int(np.flatnonzero(steps <= 0)[0])
        raise _fail(path, f"time_s does not increase at row {i + 2} ({t[i]} then {t[i + 1]})")
    spread = float(np.max(np.abs(steps - dt))) / dt
    if spread > _RELATIVE_STEP_TOLERANCE:
        raise _fail(
            path, f"the time step is not uniform (from {steps.min():g} s to {steps.max():g} s); "
            "resample it to a uniform step first",
        )  # fmt: skip
    return Record(
        str(path), a * CSV_UNITS[accel_cols[0]], dt, f"{path.name} (CSV, {accel_cols[0]})"
    )


def _floats(row: list[str]) -> bool:
    try:
        [float(x) for x in row]
    except ValueError:
        return False
    return True


_AT2_STEP = re.compile(
    r"NPTS\s*=\s*(\d+)\s*,?\s*DT\s*=\s*([-+0-9.eE]+)|^\s*(\d+)\s+([-+0-9.eE]+)", re.IGNORECASE
)


def _read_at2(path: Path) -> Record:
    try:
        lines = path.read_text(encoding="latin-1").splitlines()
    except OSError as err:
        raise _fail(path, f"cannot be read ({err})") from None
    if len(lines) < 4:
        raise _fail(path, "is too short for a PEER .AT2 file (four header lines, then data)")
    match = _AT2_STEP.search(lines[3])
    if match is None:
        raise _fail(path, f"line 4 gives no NPTS and DT: {lines[3].strip()!r}")
    npts = int(match.group(1) or match.group(3))
    dt = _check_step(path, float(match.group(2) or match.group(4)))
    try:
        values = np.array([float(x) for line in lines[4:] for x in line.split()])
    except ValueError:
        raise _fail(path, "the data after the header are not all numbers") from None
    if values.size != npts:
        raise _fail(path, f"the header says NPTS = {npts} but the file has {values.size} values")
    return Record(str(path), values * STANDARD_GRAVITY, dt, f"{path.name} (PEER NGA .AT2, G)")


def _read_obspy(path: Path, component: str | None) -> Record:
    import obspy  # a heavy import: only for the formats it is needed for

    try:
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")
            stream = obspy.read(str(path))
    except Exception as err:  # ObsPy raises TypeError, ValueError, ... for unknown files
        raise _fail(
            path, "is not a format jerkfem reads (CSV with time_s and accel_* columns, PEER "
            f".AT2, or any format ObsPy reads: {type(err).__name__}: {err})",
        ) from None  # fmt: skip
    channels = [tr.stats.channel for tr in stream]
    if not channels:
        raise _fail(path, "holds no trace")
    if component is None:
        if len(stream) > 1:
            raise _fail(
                path, f"holds {len(stream)} traces ({', '.join(channels)}); choose one with "
                "transient.component",
            )  # fmt: skip
        trace = stream[0]
    else:
        chosen = [tr for tr in stream if tr.stats.channel == str(component)]
        if not chosen:
            raise _fail(path, f"has no trace {component!r}; its traces are {', '.join(channels)}")
        trace = chosen[0]
    stats = trace.stats
    data = np.asarray(trace.data, dtype=float)
    _check_samples(path, data)
    dt = _check_step(path, float(stats.delta))
    fmt = str(stats.get("_format", "?"))
    label = f"{path.name} ({fmt}, station {stats.station}, trace {stats.channel})"
    if fmt in ("KNET",):  # ObsPy's calib takes counts to m/s^2 (the file's scale factor)
        accel = data * stats.calib
        how = f"x {stats.calib:.6g} (m/s^2)/count from the file's scale factor"
    elif fmt == "KINEMETRICS_EVT":
        volts_per_g = float(stats.kinemetrics_evt.chan_sensitivity)
        if not volts_per_g > 0:
            raise _fail(path, f"the header's sensor sensitivity is {volts_per_g} V/g")
        accel = data * stats.calib / volts_per_g * STANDARD_GRAVITY
        how = (
            f"x {stats.calib:.6g} V/count (the file's calibration) / {volts_per_g:g} V/g "
            "(the header's sensor sensitivity)"
        )
    elif fmt == "SAC" and int(stats.sac.get("idep", 5)) == 8:  # IACC: nm/s^2
        accel = data * stats.calib * 1e-9
        how = f"x {stats.calib:.6g} nm/s^2 per count (SAC IACC)"
    else:
        accel = data * stats.calib
        how = f"x {stats.calib:.6g} (the file's calib, read as m/s^2)"
    return Record(str(path), accel, dt, f"{label}, calibrated {how}")


# --------------------------------------------------------------------------- processing


def baseline_corrected(record: Record) -> Record:
    """The record with its least-squares straight line (mean and linear trend) removed."""
    t = record.time
    slope, intercept = np.polyfit(t, record.accel, 1)
    accel = record.accel - (intercept + slope * t)
    note = (
        f"baseline corrected: mean and linear trend removed ({intercept:.6g} m/s^2 "
        f"+ {slope:.6g} m/s^3 t)"
    )
    return replace(record, accel=accel, processing=(*record.processing, note))


def scaled_to_pga(record: Record, pga: float) -> Record:
    """The record scaled so that its peak absolute acceleration is ``pga`` (m/s^2)."""
    peak = record.pga
    if peak == 0:
        raise _fail(record.path, "is zero everywhere after baseline correction; cannot scale it")
    factor = pga / peak
    note = f"scaled by {factor:.6g} to a peak ground acceleration of {pga / STANDARD_GRAVITY:g} G"
    return replace(record, accel=record.accel * factor, processing=(*record.processing, note))


def resampled(record: Record, factor: int) -> Record:
    """The record at ``time_step / factor``, band-limited: polyphase FIR interpolation
    (scipy.signal.resample_poly, Kaiser window) passes the record's band and adds nothing
    above its Nyquist frequency, unlike linear interpolation whose kinks do."""
    if factor == 1:
        return record
    n = record.accel.size
    accel = signal.resample_poly(record.accel, factor, 1)[: (n - 1) * factor + 1]
    note = (
        f"resampled by {factor} to a {record.time_step / factor * 1e3:.6g} ms step (polyphase "
        f"FIR, no content above the record's {record.nyquist_hz:g} Hz Nyquist)"
    )
    return replace(
        record, accel=accel, time_step=record.time_step / factor,
        processing=(*record.processing, note),
    )  # fmt: skip


def resample_factor(record_step: float, max_step: float) -> int:
    """The smallest integer factor bringing ``record_step`` to ``max_step`` or below."""
    return max(1, int(np.ceil(record_step / max_step - 1e-9)))


def prepared_record(
    record: Record, max_step: float, scale_to_pga: float | None = None, factor: int | None = None
) -> Record:
    """A record as read, baseline-corrected, resampled to an integration step of at most
    ``max_step`` s (or by ``factor`` when given) and scaled (optional: the resampled
    record's peak is the target)."""
    record = baseline_corrected(record)
    if factor is None:
        factor = resample_factor(record.time_step, max_step)
    record = resampled(record, factor)
    return record if scale_to_pga is None else scaled_to_pga(record, scale_to_pga)
