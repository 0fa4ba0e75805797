"""The run's warm worker processes: each one ``spawn`` process of a
:class:`ProcessPoolExecutor`, warmed up while the parent meshes and solves.

:class:`WarmWorker` starts its worker at once; the initializer follows the parent (see
below) and runs a warm-up function: the renderer's (:class:`RenderPool`) imports pyvista,
opens the off-screen OpenGL context and draws a small warm-up picture (compiling the
shaders); the figure worker's (:mod:`fem.io.figures`) imports matplotlib and draws a small
figure. Jobs are module-level functions with pickled arguments; :meth:`WarmWorker.reply`
waits for one. A worker that crashes (VTK segfaults without an OpenGL library) breaks the
pool, whether before a job was sent or during it: that arrives as ``BrokenProcessPool``
and becomes one warning line, never an error (the renderer: no PNGs; the figures: drawn
in the parent). A worker ignores Ctrl-C (the parent handles it and ends the worker) and
ends by itself when the parent dies (``multiprocessing.parent_process().sentinel``),
removing the parent's unfinished staging directory on its way out.

:meth:`RenderPool.render` sends render jobs (see :func:`fem.render.render_jobs`; the
mesh and mode arrays travel pickled) and returns a future.
"""

from __future__ import annotations

import contextlib
import multiprocessing
import multiprocessing.connection
import os
import shutil
import signal
import threading
import time
import warnings
from collections.abc import Callable, Iterator, Sequence
from concurrent.futures import CancelledError, Future, ProcessPoolExecutor
from concurrent.futures.process import BrokenProcessPool
from pathlib import Path
from typing import Any

FIX = (
    "on a machine without a display install Mesa's EGL (apt-get install -y libegl1 "
    "libegl-mesa0 libgl1-mesa-dri), see docs/meshes-and-rendering.md"
)

Warn = Callable[[str], None]


@contextlib.contextmanager
def _signals_deferred() -> Iterator[None]:
    """For the block (the worker's launch, milliseconds): SIGTERM is held back and
    delivered after it, Ctrl-C is ignored, which the worker inherits (Python then never
    turns Ctrl-C into a KeyboardInterrupt there: the parent handles it and ends the
    worker). A launch cut short would leave the child reading half its start-up data."""
    pending: list[int] = []
    try:
        previous = {
            signal.SIGINT: signal.signal(signal.SIGINT, signal.SIG_IGN),
            signal.SIGTERM: signal.signal(signal.SIGTERM, lambda n, frame: pending.append(n)),
        }
    except ValueError:  # not the main thread: signals go to the main thread anyway
        yield
        return
    try:
        yield
    finally:
        for signum, handler in previous.items():
            signal.signal(signum, handler)
        if pending:
            signal.raise_signal(signal.SIGTERM)


# --------------------------------------------------------------------------- in the worker

_canvas = None
_startup_s = 0.0


def _initialize(cleanup: str | None, warm_up: Callable[[], None]) -> None:
    """The worker's start: follow the parent, then ``warm_up`` (a failure there is the
    warm-up's to note; each job then reports the error it meets)."""
    global _startup_s
    t0 = time.perf_counter()
    signal.signal(signal.SIGINT, signal.SIG_IGN)  # Ctrl-C is the parent's to handle
    signal.signal(signal.SIGTERM, signal.SIG_DFL)
    _follow_parent(cleanup)
    warm_up()
    _startup_s = time.perf_counter() - t0


def _warm_up_renderer() -> None:
    """Import pyvista and draw a tiny picture on the worker's canvas (left unset when
    that fails: each render job then reports the error)."""
    global _canvas
    warnings.simplefilter("ignore")  # pyvista deprecations are not the user's business
    from fem.render import _Canvas, _warm_up, headless_environment

    os.environ.update(headless_environment())
    try:
        _canvas = _Canvas()
        _warm_up(_canvas)
    except Exception:
        _canvas = None


#: attempts (10 ms apart) at removing a staging directory whose files are still open
STAGING_REMOVAL_ATTEMPTS = 100


def remove_staging(path: str) -> None:
    """Remove the parent's staging directory while this worker's render and figure
    threads may still write into it. It is renamed first (``<path>-removing``, still a
    name the next run into that parent removes): from then on no thread can create a
    file in it, since none makes directories and their paths name the old one; then
    ``rmtree`` until it is gone. One ``rmtree`` in place left it when a file appeared
    between its listing and its ``rmdir`` (1 of ~5 fresh-clone CI runs: the staging of a
    SIGKILLed parent, with the figures in it)."""
    doomed = f"{path}-removing"
    try:
        os.rename(path, doomed)
    except OSError:  # gone already, or not renamable: removed where it is
        doomed = path
    for _ in range(STAGING_REMOVAL_ATTEMPTS):
        shutil.rmtree(doomed, ignore_errors=True)
        if not os.path.lexists(doomed):
            return
        time.sleep(0.01)


def _follow_parent(cleanup: str | None) -> None:
    """End this worker when the parent process dies (SIGKILL included): a thread waits
    on the parent's sentinel, removes ``cleanup`` (the parent's staging directory) and
    exits."""
    parent = multiprocessing.parent_process()
    if parent is None:
        return

    def watch() -> None:
        multiprocessing.connection.wait([parent.sentinel])
        if cleanup:
            remove_staging(cleanup)
        os._exit(0)

    threading.Thread(target=watch, name="jerkfem-parent-watch", daemon=True).start()


def worker_times(**stages_s: float) -> dict[str, float]:
    """A worker's times for its reply: its start-up (the warm-up included), the given
    stages (``render_s=...``) and its CPU time so far (user + system)."""
    times = os.times()
    return {"startup_s": _startup_s, **stages_s, "cpu_s": times.user + times.system}


def render_in_worker(jobs: Sequence[dict[str, Any]]) -> dict[str, Any]:
    """Render ``jobs`` on the worker's canvas; the per-job results and the times."""
    from fem.render import render_jobs

    t0 = time.perf_counter()
    results = render_jobs(jobs, _canvas)
    return {"results": results, "times": worker_times(render_s=time.perf_counter() - t0)}


def _ready() -> float:
    """A no-op job: the worker starts now (the pool starts workers on the first job)."""
    return _startup_s


# --------------------------------------------------------------------------- in the parent


class WarmWorker:
    """One worker process, started at once and warmed up by ``warm_up`` (a module-level
    function: it travels by name); close it (or leave the ``with`` block) in any case.
    ``cleanup``: a directory the worker removes if the parent dies first."""

    def __init__(
        self, warm_up: Callable[[], None], warn: Warn | None = None, cleanup: Path | None = None
    ):
        self.warn = warn or (lambda s: None)
        #: the worker's own times of its last reply (see :func:`worker_times`)
        self.times: dict[str, float] = {}
        self._failed = False
        # Python ignores SIGPIPE (a write to a dead worker's pipe is an error, then the
        # pool reports the crash); a library may have reset it (gmsh does), and then that
        # write would kill this process
        with contextlib.suppress(ValueError):  # not the main thread: leave it
            signal.signal(signal.SIGPIPE, signal.SIG_IGN)
        context = multiprocessing.get_context("spawn")
        self._executor = ProcessPoolExecutor(
            max_workers=1, mp_context=context, initializer=_initialize,
            initargs=(None if cleanup is None else str(cleanup), warm_up),
        )  # fmt: skip
        # start the worker now; Ctrl-C or SIGTERM waits the few milliseconds the launch
        # takes (cut short, it would leave the child reading half its start-up data)
        try:
            with _signals_deferred():
                self._executor.submit(_ready)
        except BaseException:  # the deferred Ctrl-C or SIGTERM: nobody else can close it
            self.close(abort=True)
            raise

    def __enter__(self):
        return self

    def __exit__(self, exc_type, *exc) -> None:
        self.close(abort=exc_type is not None)

    def submit(self, fn: Callable[..., Any], *args: Any) -> Future:
        """Send a job; returns at once (:meth:`reply` waits). A worker gone already (it
        crashed while warming up) gives a future holding that ``BrokenProcessPool``."""
        try:
            return self._executor.submit(fn, *args)
        except (BrokenProcessPool, RuntimeError) as error:  # broken, or closed after a crash
            future: Future = Future()
            future.set_exception(BrokenProcessPool(str(error)))
            return future

    def reply(
        self, future: Future, crashed: str, timed_out: str, timeout: float = 300.0,
        warn: Warn | None = None,
    ):  # fmt: skip
        """The job's reply, or ``None`` after one warning line: ``crashed`` when the
        worker died, ``timed_out`` (formatted with ``timeout``) when no reply came in
        ``timeout`` seconds (the worker is ended then). ``warn``: who says it (default:
        the worker's ``warn``, once for all its jobs)."""
        try:
            reply = future.result(timeout=timeout)
        except (BrokenProcessPool, CancelledError):  # cancelled: ended while queued
            return self._fail(crashed, warn)
        except TimeoutError:
            self.close(abort=True)
            return self._fail(timed_out.format(timeout=timeout), warn)
        self.times = dict(reply.get("times", {})) if isinstance(reply, dict) else {}
        return reply

    def close(self, abort: bool = False) -> None:
        """End the worker: at once when ``abort`` (an error, Ctrl-C); else once idle, also
        at once: its results are collected by then, and an orderly exit would spend
        0.2-0.4 s tearing VTK down for nothing (``benchmarks/latency.py --optimisations``)."""
        # the executor has no public way to stop a worker (Python 3.14 adds
        # terminate_workers); its process table is the standard library's own
        processes = list((getattr(self._executor, "_processes", None) or {}).values())
        if not abort:
            self._executor.shutdown(wait=False, cancel_futures=True)  # no new work
        for proc in processes:
            proc.terminate()
        for proc in processes:
            proc.join(timeout=10)  # reaped: no process outlives the run
        self._executor.shutdown(wait=True, cancel_futures=True)

    def _fail(self, message: str, warn: Warn | None = None) -> None:
        if warn is not None:
            warn(message)
        elif not self._failed:
            self._failed = True
            self.warn(message)
        return None


class RenderPool(WarmWorker):
    """The renderer worker (pyvista warmed up); as :class:`WarmWorker`."""

    def __init__(self, warn: Warn | None = None, cleanup: Path | None = None):
        super().__init__(_warm_up_renderer, warn, cleanup)

    def render(self, jobs: Sequence[dict[str, Any]]) -> Future:
        """Send the jobs; returns at once (:meth:`results` waits)."""
        return self.submit(render_in_worker, list(jobs))

    def results(self, future: Future, timeout: float = 300.0) -> list[dict[str, Any]] | None:
        """The per-job results of :meth:`render`, or ``None`` (with one warning line)
        when the worker crashed or timed out."""
        reply = self.reply(
            future, f"the renderer crashed; no PNG renderings were made: {FIX}.",
            "rendering timed out after {timeout:g} s; no PNG renderings.", timeout,
        )  # fmt: skip
        if reply is None:
            return None
        for r in reply["results"]:
            if not r.get("ok"):
                self.warn(f"could not render {Path(r['png']).name}: {r.get('error')}.")
        return reply["results"]


def render_once(
    jobs: Sequence[dict[str, Any]], warn: Warn | None = None, cleanup: Path | None = None
) -> list | None:
    """Render ``jobs`` in a worker process (``jerkfem render``); as :meth:`RenderPool.results`.
    ``cleanup``: as for :class:`RenderPool`."""
    if not jobs:
        return []
    with RenderPool(warn, cleanup) as pool:
        return pool.results(pool.render(jobs))
