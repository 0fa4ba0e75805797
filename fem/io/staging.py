"""All-or-nothing result directories that never replace a user's files.

A writing command (``run``, ``study``, ``convergence``) works inside
:func:`staged_directory`:

1. before any work, :func:`check_destination` refuses an ``--out`` that names a file, a
   non-empty directory jerkfem did not write (no manifest ``.jerkfem-results.json``, or
   files the manifest does not list: a user's own), the current directory, or a place
   without write permission (:class:`~fem.errors.OutputError`, exit 73);
2. every file is written into a fresh staging directory next to the target
   (``.jerkfem-staging-<name>-XXXXXXXX``), which the run holds an ``flock`` on while it
   lives; leftovers of killed runs are recognised by name and the free lock, and removed
   by the next run into the same parent;
3. at the end the manifest (command, version, every file written) is added and, under an
   ``flock`` on the parent directory (concurrent runs into one target commit one after
   the other: the end state is one complete result set), the staging directory is
   swapped with the target (``renameat2(RENAME_EXCHANGE)``; the previous results are
   removed only once the new ones are in place).

An OS error while writing becomes :class:`~fem.errors.OutputIOError` (exit 74: disk full,
I/O error) or :class:`~fem.errors.OutputError` (exit 73: permission, read-only), with the
previous results unchanged. :func:`staged_file` is the one temporary-file-and-rename
writer, for the few files written outside a staging directory (``jerkfem render``).
"""

from __future__ import annotations

import contextlib
import ctypes
import errno
import fcntl
import json
import os
import shutil
import tempfile
from collections.abc import Iterable, Iterator
from pathlib import Path

from fem import __version__
from fem.errors import OutputError, OutputIOError

MANIFEST = ".jerkfem-results.json"
STAGING_PREFIX = ".jerkfem-staging-"
RETIRED_PREFIX = ".jerkfem-retired-"
#: the run's private scratch directory inside its staging directory (MPLCONFIGDIR when
#: the user's configuration directory is not writable); removed before the swap
SCRATCH = ".jerkfem-scratch"

_IO_ERRNOS = {errno.ENOSPC, errno.EDQUOT, errno.EFBIG, errno.EIO}


# --------------------------------------------------------------------------- ownership


def read_manifest(directory: Path) -> dict | None:
    """The manifest of a results directory jerkfem wrote, or ``None``."""
    try:
        data = json.loads((Path(directory) / MANIFEST).read_text(encoding="utf-8"))
    except (OSError, ValueError):
        return None
    if not isinstance(data, dict) or not isinstance(data.get("files"), list):
        return None
    return data


def foreign_entries(directory: Path) -> list[str]:
    """Entries of an existing directory that jerkfem did not write (all of them when it
    has no manifest; none for an empty directory)."""
    names = sorted(os.listdir(directory))
    if not names:
        return []
    manifest = read_manifest(directory)
    if manifest is None:
        return names
    listed = {str(f).split("/")[0] for f in manifest["files"]}
    return [n for n in names if n != MANIFEST and n not in listed]


def check_destination(target: Path, option: str = "--out") -> Path:
    """Refuse a destination jerkfem may not write (before any work); the resolved path."""
    shown = str(target)
    path = Path(os.path.abspath(target))
    if path.is_symlink() or path.exists():
        path = path.resolve()
    cwd = Path.cwd().resolve()
    if path == cwd or path in cwd.parents:
        raise OutputError(
            f"{option} {shown!r} is the current directory (or holds it); give a new "
            "sub-directory such as results/, jerkfem replaces only what it wrote."
        )
    if path.exists() and not path.is_dir():
        raise OutputError(
            f"{option} {shown!r} is an existing file, not a results directory; give the name "
            "of a new directory (jerkfem never replaces a file it did not write)."
        )
    if path.is_dir():
        try:
            foreign = foreign_entries(path)
        except OSError as exc:
            raise output_error(exc, path, option) from None
        if foreign:
            listed = ", ".join(foreign[:3]) + (", ..." if len(foreign) > 3 else "")
            raise OutputError(
                f"{option} {shown!r} is a directory jerkfem did not write (it holds {listed}); "
                "give a new or empty directory, or move those files out of it."
            )
    ancestor = path.parent
    while not ancestor.exists():
        ancestor = ancestor.parent
    if not ancestor.is_dir():
        raise OutputError(
            f"{option} {shown!r} cannot be created: {str(ancestor)!r} is a file, not a "
            "directory; choose another place."
        )
    if not os.access(ancestor, os.W_OK | os.X_OK):
        why = "is on a read-only file system" if _read_only(ancestor) else "is not writable"
        raise OutputError(
            f"{option} {shown!r} cannot be created: {str(ancestor)!r} {why}; choose a "
            "directory you can write to."
        )
    return path


def _read_only(path: Path) -> bool:
    try:
        return bool(os.statvfs(path).f_flag & os.ST_RDONLY)
    except OSError:
        return False


def output_error(exc: OSError, target: Path, option: str = "--out") -> OutputError:
    """The one-sentence error for an OS error while writing ``target``."""
    what = os.strerror(exc.errno) if exc.errno else str(exc)
    where = f"{option} {str(target)!r}"
    if exc.errno in _IO_ERRNOS:
        return OutputIOError(
            f"writing the results to {where} failed ({what}); free space or choose another "
            f"{option}; the previous results there are unchanged."
        )
    return OutputError(
        f"cannot write the results to {where} ({what}); choose a directory you can write to; "
        "the previous results there are unchanged."
    )


@contextlib.contextmanager
def writing(target: Path, option: str = "--out") -> Iterator[None]:
    """Turn an OS error raised in the block into the one-sentence output error."""
    try:
        yield
    except OSError as exc:
        raise output_error(exc, target, option) from None


# --------------------------------------------------------------------------- writers


@contextlib.contextmanager
def staged_file(target: Path) -> Iterator[Path]:
    """Yield a path to write the file ``target`` at; on normal exit it replaces ``target``
    by a rename (for the few files written outside a staging directory: ``jerkfem
    render``'s PNG, a manifest update). The path lies in a staging directory next to
    ``target``, locked and named like a run's, so a killed writer's leftover is removed
    by the next writer there."""
    target = Path(target)
    parent = target.parent
    with _locked(parent):
        _clean_leftovers(parent, target.name)
    stage = Path(tempfile.mkdtemp(prefix=f"{STAGING_PREFIX}{target.name}-", dir=parent))
    lock = os.open(stage, os.O_RDONLY | os.O_DIRECTORY)
    try:
        fcntl.flock(lock, fcntl.LOCK_EX)
        path = stage / target.name
        yield path
        os.chmod(path, 0o666 & ~_umask())
        os.replace(path, target)
    finally:
        os.close(lock)
        shutil.rmtree(stage, ignore_errors=True)


def write_bytes_atomic(path: Path, data: bytes) -> None:
    """Write ``data`` to ``path`` outside a staging directory (see :func:`staged_file`)."""
    with staged_file(path) as tmp:
        tmp.write_bytes(data)


def write_text(path: Path, text: str) -> None:
    """UTF-8 text with ``\\n`` line ends (into a staging directory: written directly)."""
    Path(path).write_text(text, encoding="utf-8", newline="\n")


def add_to_manifest(directory: Path, names: Iterable[str]) -> None:
    """List more files (written by a later command, ``jerkfem render``) in a results
    directory's manifest."""
    manifest = read_manifest(directory) or {"jerkfem": __version__, "files": []}
    manifest["files"] = sorted(set(manifest["files"]) | set(names))
    write_bytes_atomic(Path(directory) / MANIFEST, _manifest_bytes(manifest))


def _manifest_bytes(manifest: dict) -> bytes:
    return (json.dumps(manifest, indent=2) + "\n").encode("utf-8")


def _umask() -> int:
    mask = os.umask(0)
    os.umask(mask)
    return mask


# --------------------------------------------------------------------------- staging


def _exchange(a: Path, b: Path) -> bool:
    """Atomically swap two paths with renameat2(RENAME_EXCHANGE) where the OS has it."""
    try:
        renameat2 = ctypes.CDLL(None, use_errno=True).renameat2
    except (OSError, AttributeError):
        return False
    at_fdcwd, rename_exchange = -100, 2
    return renameat2(at_fdcwd, os.fsencode(a), at_fdcwd, os.fsencode(b), rename_exchange) == 0


@contextlib.contextmanager
def _locked(directory: Path) -> Iterator[None]:
    """An exclusive ``flock`` on a directory (no lock file: the directory itself)."""
    fd = os.open(directory, os.O_RDONLY | os.O_DIRECTORY)
    try:
        fcntl.flock(fd, fcntl.LOCK_EX)
        yield
    finally:
        os.close(fd)


def _in_use(path: Path) -> bool:
    """True while a living run holds the lock on its staging directory."""
    try:
        fd = os.open(path, os.O_RDONLY | os.O_DIRECTORY)
    except OSError:
        return False
    try:
        fcntl.flock(fd, fcntl.LOCK_EX | fcntl.LOCK_NB)
    except BlockingIOError:
        return True
    finally:
        os.close(fd)
    return False


def _clean_leftovers(parent: Path, name: str) -> None:
    """Remove staging directories of dead runs; put back a retired result a dead run left
    (only where the rename fallback ran). Call with the parent locked."""
    target = parent / name
    for p in sorted(parent.glob(f"{RETIRED_PREFIX}{name}-*")):
        if p.is_dir() and not p.is_symlink() and not _in_use(p):
            if not target.exists():
                os.replace(p, target)
            else:
                shutil.rmtree(p, ignore_errors=True)
    for p in parent.glob(f"{STAGING_PREFIX}{name}-*"):
        if p.is_dir() and not p.is_symlink() and not _in_use(p):
            shutil.rmtree(p, ignore_errors=True)


def _make_parents(directory: Path) -> list[Path]:
    """``mkdir -p``; the directories it created, outermost first."""
    missing = []
    d = directory
    while not d.exists():
        missing.append(d)
        d = d.parent
    for d in reversed(missing):
        with contextlib.suppress(FileExistsError):
            d.mkdir()
    return list(reversed(missing))


def _listing(stage: Path) -> list[str]:
    return sorted(
        str(p.relative_to(stage)) for p in stage.rglob("*") if p.is_file() and p.name != MANIFEST
    )


def _need_private_mplconfig() -> bool:
    """True when matplotlib would make (and, killed, leave) a temporary configuration
    directory because the user's is not writable (a read-only HOME)."""
    if os.environ.get("MPLCONFIGDIR"):
        return False
    base = os.environ.get("XDG_CONFIG_HOME") or os.path.join(os.path.expanduser("~"), ".config")
    d = Path(base) / "matplotlib"
    while not d.exists():
        d = d.parent
    return not (d.is_dir() and os.access(d, os.W_OK | os.X_OK))


@contextlib.contextmanager
def _private_scratch(stage: Path) -> Iterator[None]:
    scratch = stage / SCRATCH
    if not _need_private_mplconfig():
        yield
        return
    scratch.mkdir()
    os.environ["MPLCONFIGDIR"] = str(scratch)
    try:
        yield
    finally:
        os.environ.pop("MPLCONFIGDIR", None)
        shutil.rmtree(scratch, ignore_errors=True)


@contextlib.contextmanager
def staged_directory(target: Path, command: str, option: str = "--out") -> Iterator[Path]:
    """Check ``target`` and yield a staging directory for the results; on normal exit
    it replaces ``target`` atomically (with a manifest listing every file in it).

    Enter it before the work: a destination that cannot be used is refused at once. On
    any exception the staging directory (and any parent directory it made) is removed
    and ``target`` is untouched; an OS error while writing or swapping becomes an
    :class:`~fem.errors.OutputError` or :class:`~fem.errors.OutputIOError`.
    """
    shown = target
    target = check_destination(target, option)
    parent = target.parent
    with writing(shown, option):
        made = _make_parents(parent)
    stage = None
    lock = None
    try:
        with writing(shown, option):
            with _locked(parent):
                _clean_leftovers(parent, target.name)
            stage = Path(tempfile.mkdtemp(prefix=f"{STAGING_PREFIX}{target.name}-", dir=parent))
            lock = os.open(stage, os.O_RDONLY | os.O_DIRECTORY)
            fcntl.flock(lock, fcntl.LOCK_EX)
            os.chmod(stage, 0o777 & ~_umask())
        with _private_scratch(stage):
            yield stage
        with writing(shown, option):
            manifest = {"jerkfem": __version__, "command": command, "files": _listing(stage)}
            (stage / MANIFEST).write_bytes(_manifest_bytes(manifest))
            with _locked(parent):
                _commit(stage, target, shown, option)
        stage = None
    except BaseException:
        if stage is not None:
            shutil.rmtree(stage, ignore_errors=True)
        for d in reversed(made):
            with contextlib.suppress(OSError):
                d.rmdir()
        raise
    finally:
        if lock is not None:
            os.close(lock)


def _commit(stage: Path, target: Path, shown: Path, option: str) -> None:
    """Swap the finished staging directory in (the parent is locked)."""
    if target.exists():
        check_destination(target, option)  # a concurrent run or the user may have been here
        if not any(target.iterdir()):
            target.rmdir()
    if target.exists() and _exchange(stage, target):
        shutil.rmtree(stage, ignore_errors=True)  # now holds the previous results
        return
    retired = None
    if target.exists():  # no renameat2 here: retire the old results, then rename
        retired = Path(
            tempfile.mkdtemp(prefix=f"{RETIRED_PREFIX}{target.name}-", dir=target.parent)
        )
        os.rmdir(retired)
        os.replace(target, retired)
    try:
        os.replace(stage, target)
    except BaseException:
        if retired is not None:
            os.replace(retired, target)
        raise
    if retired is not None:
        shutil.rmtree(retired, ignore_errors=True)
