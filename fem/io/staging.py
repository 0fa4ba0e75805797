"""All-or-nothing result directories.

A run writes every file into a fresh staging directory next to the target and only at
the end swaps it in place of the target. An interrupted run (Ctrl-C, SIGKILL, a crash)
leaves the previous complete results, or none, never a mix; a leftover staging
directory is recognisable by its name and removed by the next run.
"""

from __future__ import annotations

import contextlib
import ctypes
import os
import shutil
import tempfile
from collections.abc import Iterator
from pathlib import Path

STAGING_PREFIX = ".jerkfem-staging-"
RETIRED_PREFIX = ".jerkfem-retired-"


def write_text_atomic(path: Path, text: str) -> None:
    """Write ``text`` to ``path`` via a temporary file and a rename."""
    path = Path(path)
    fd, tmp = tempfile.mkstemp(prefix=f".{path.name}.", dir=path.parent)
    try:
        with os.fdopen(fd, "w", encoding="utf-8", newline="\n") as fh:
            fh.write(text)
            fh.flush()
            os.fsync(fh.fileno())
        os.chmod(tmp, 0o666 & ~_umask())
        os.replace(tmp, path)
    except BaseException:
        with contextlib.suppress(FileNotFoundError):
            os.unlink(tmp)
        raise


def _umask() -> int:
    mask = os.umask(0)
    os.umask(mask)
    return mask


def _exchange(a: Path, b: Path) -> bool:
    """Atomically swap two paths with renameat2(RENAME_EXCHANGE) where the OS has it."""
    try:
        libc = ctypes.CDLL(None, use_errno=True)
        renameat2 = libc.renameat2
    except (OSError, AttributeError):
        return False
    at_fdcwd, rename_exchange = -100, 2
    rc = renameat2(at_fdcwd, os.fsencode(a), at_fdcwd, os.fsencode(b), rename_exchange)
    return rc == 0


def _clean_leftovers(parent: Path, name: str) -> None:
    """Remove staging dirs of dead runs; restore a retired result a dead run left behind."""
    target = parent / name
    for p in sorted(parent.glob(f"{RETIRED_PREFIX}{name}-*")):
        if p.is_dir() and _owner_dead(p):
            if not target.exists():
                os.replace(p, target)
            else:
                shutil.rmtree(p, ignore_errors=True)
    for p in parent.glob(f"{STAGING_PREFIX}{name}-*"):
        if p.is_dir() and _owner_dead(p):
            shutil.rmtree(p, ignore_errors=True)


def _owner_dead(path: Path) -> bool:
    try:
        pid = int(path.name.rsplit("-", 2)[-2])
    except (ValueError, IndexError):
        return True
    if pid == os.getpid():
        return False
    try:
        os.kill(pid, 0)
    except ProcessLookupError:
        return True
    except PermissionError:
        return False
    return False


@contextlib.contextmanager
def staged_directory(target: Path) -> Iterator[Path]:
    """Yield a staging directory; on normal exit it replaces ``target`` atomically.

    On any exception the staging directory is removed and ``target`` is untouched.
    """
    target = Path(target).resolve()
    parent = target.parent
    parent.mkdir(parents=True, exist_ok=True)
    _clean_leftovers(parent, target.name)
    stage = Path(
        tempfile.mkdtemp(prefix=f"{STAGING_PREFIX}{target.name}-{os.getpid()}-", dir=parent)
    )
    os.chmod(stage, 0o777 & ~_umask())
    try:
        yield stage
    except BaseException:
        shutil.rmtree(stage, ignore_errors=True)
        raise
    if target.exists() and _exchange(stage, target):
        shutil.rmtree(stage, ignore_errors=True)  # now holds the previous results
        return
    retired = None
    if target.exists():
        retired = Path(
            tempfile.mkdtemp(prefix=f"{RETIRED_PREFIX}{target.name}-{os.getpid()}-", dir=parent)
        )
        os.rmdir(retired)
        os.replace(target, retired)
    os.replace(stage, target)
    if retired is not None:
        shutil.rmtree(retired, ignore_errors=True)
