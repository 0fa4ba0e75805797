"""Running the designs: serially in this process, or as Dask tasks on a cluster.

Only the workers evaluate designs, so this module imports the evaluation (scipy, the
element code, numba) where a design runs, not at import: ``jerkfem study`` starts its
local cluster (:class:`LocalStart`) before it reads the study, and the workers' fork
server (:mod:`fem.study.worker_image`) imports their stack while this process loads the
case."""

from __future__ import annotations

import json
import logging
import os
import signal
import sys
import time
import uuid
from collections.abc import Callable, Sequence
from concurrent.futures import ThreadPoolExecutor
from dataclasses import dataclass
from typing import TYPE_CHECKING, Any

from fem.errors import CaseError, JerkfemError

if TYPE_CHECKING:
    from fem.study.schema import Design, Study


def _message(exc: BaseException) -> str:
    from fem.study.evaluation import _message

    return _message(exc)


def _design(base: Any, overrides: Sequence[str], methods: Sequence[str]) -> dict[str, Any]:
    """:func:`fem.study.evaluation.run_design`, imported where the design runs (a Dask
    task refers to this function, so the client need not import the evaluation)."""
    from fem.study.evaluation import run_design

    return run_design(base, overrides, methods)


@dataclass(frozen=True)
class Task:
    design: Design
    overrides: tuple[str, ...] | None  # None: the overrides themselves failed
    error: str = ""


def tasks_of(study: Study) -> list[Task]:
    """Resolved overrides per design (a placeholder error fails only that design)."""
    from fem.study.placeholders import design_overrides

    out = []
    for d in study.designs:
        try:
            out.append(Task(d, tuple(design_overrides(study, d))))
        except CaseError as exc:
            out.append(Task(d, None, _message(exc)))
    return out


def _row(study: Study, task: Task, result: dict[str, Any] | None, error: str = "") -> dict:
    row: dict[str, Any] = {"design": task.design.index, "label": task.design.label}
    for k in study.varied_keys:
        v = task.design.settings.get(k)
        row[k] = "" if v is None else v if isinstance(v, str) else json.dumps(v, default=str)
    row.update(result or {})
    if error or task.error:
        row["error"] = error or task.error
    return row


class Progress:
    """Designs done so far, on stderr: a tqdm bar on a terminal, otherwise one line at
    most every ``every_s`` seconds (and at the end) with the count, the failures and
    the time left (a log file or a CI job sees the study move)."""

    def __init__(self, total: int, enabled: bool, desc: str, every_s: float = 10.0):
        self.total, self.enabled, self.desc, self.every_s = total, enabled, desc, every_s
        self.done = self.failed = 0
        self.t0 = self.last = time.perf_counter()
        self.bar = None
        if enabled and sys.stderr.isatty():
            from tqdm import tqdm

            self.bar = tqdm(total=total, file=sys.stderr, desc=desc, unit="design")

    def __enter__(self) -> Progress:
        return self

    def __exit__(self, *exc) -> None:
        if self.bar is not None:
            self.bar.close()

    def update(self, n: int = 1, failed: int = 0) -> None:
        self.done += n
        self.failed += failed
        if self.bar is not None:
            self.bar.update(n)
            return
        now = time.perf_counter()
        if self.enabled and n and (now - self.last >= self.every_s or self.done == self.total):
            self.last = now
            print(self.line(), file=sys.stderr, flush=True)

    def line(self) -> str:
        elapsed = time.perf_counter() - self.t0
        rate = self.done / elapsed if elapsed > 0 else 0.0
        text = f"  {self.desc}: {self.done}/{self.total} designs"
        text += f", {self.failed} failed" if self.failed else ""
        text += f", {elapsed:.0f} s, {60 * rate:.0f} per minute"
        if 0 < self.done < self.total:
            text += f", about {(self.total - self.done) / rate:.0f} s left"
        return text


RowSink = Callable[[dict], None]

#: override keys that leave the clamping base as it is (the strip's length, the point
#: mass, what is computed and written); designs that differ only in these share a base
STRIP_ONLY_KEYS = (
    "name", "geometry.cantilever.length", "point_mass.", "harmonic.", "sensor.",
    "calibration.", "modal.", "output.",
)  # fmt: skip
#: designs per base from which a study runs each base's designs one after another on
#: one worker: a worker condenses a base at its third design in a row and gains from the
#: fourth on (fem.solve.substructure, measured in benchmarks/study.py), so grouping
#: smaller groups (Table 1: 3 designs per base) would only pay for condensing
GROUP_FROM = 8


def base_group(task: Task) -> tuple[str, ...]:
    """The task's overrides that may change its clamping base: equal for designs of one
    base (a scheduling hint only; whether a base is reused is decided by its matrices'
    exact content)."""
    if task.overrides is None:
        return ()
    return tuple(o for o in task.overrides if not o.partition("=")[0].startswith(STRIP_ONLY_KEYS))


def by_base(tasks: Sequence[Task]) -> list[list[Task]]:
    """The tasks in groups of one base (groups in the order of their first design, designs
    in their order) when the groups are large enough to pay (:data:`GROUP_FROM`), else
    one group of all, in their order."""
    groups: dict[tuple[str, ...], list[Task]] = {}
    for t in tasks:
        groups.setdefault(base_group(t), []).append(t)
    if not tasks or len(tasks) / len(groups) < GROUP_FROM:
        return [list(tasks)]
    return list(groups.values())


def run_serial(study: Study, progress: bool = False, on_row: RowSink | None = None) -> list[dict]:
    """All designs one after the other in this process; ``on_row`` gets each row as it
    is done (partial results)."""
    tasks = tasks_of(study)
    by_index: dict[int, dict] = {}
    with Progress(len(tasks), progress, study.name) as bar:
        for t in (t for group in by_base(tasks) for t in group):
            res = None
            if t.overrides is not None:
                res = _design(study.base_raw, t.overrides, study.methods)
            row = by_index[t.design.index] = _row(study, t, res)
            if on_row is not None:
                on_row(row)
            bar.update(failed=int(bool(row.get("error"))))
    return [by_index[t.design.index] for t in tasks]


#: Dask settings of the study's local cluster (each measured in benchmarks/study.py):
#: the nanny's default ``MALLOC_TRIM_THRESHOLD_=65536`` pins glibc's mmap threshold at
#: 128 KiB, so every large array a design allocates is a fresh mmap whose pages fault in
#: (3x the page faults and sys time of one process); unset, the
#: workers keep glibc's dynamic threshold and reuse their heap from design to design.
#: The workers' statistical profiler (a thread sampling every 10 ms) is off: nobody
#: reads it without a dashboard.
LOCAL_CLUSTER_CONFIG = {
    "distributed.nanny.pre-spawn-environ.MALLOC_TRIM_THRESHOLD_": None,
    "distributed.worker.profile.enabled": False,
}

#: the workers' environment: one thread each (the designs are the parallelism; MKL's
#: PARDISO reuses a symbolic factorization only in a process that stays on one thread)
WORKER_ENV = {"NUMBA_NUM_THREADS": "1", "OMP_NUM_THREADS": "1", "OPENBLAS_NUM_THREADS": "1",
              "MKL_NUM_THREADS": "1"}  # fmt: skip


#: the module the workers' fork server imports once (its ``preload``)
WORKER_IMAGE = "fem.study.worker_image"


def start_worker_forkserver() -> bool:
    """Start multiprocessing's fork server now, preloading :data:`WORKER_IMAGE`, where the
    platform has one (POSIX); False where it does not (the workers then spawn). Nothing
    happens when it is running already (its preload list is the one it started with)."""
    import multiprocessing
    from multiprocessing import forkserver, resource_tracker

    if "forkserver" not in multiprocessing.get_all_start_methods():
        return False
    multiprocessing.get_context("forkserver").set_forkserver_preload([WORKER_IMAGE])
    # the server starts with SIGINT and SIGTERM blocked (a new process inherits the mask)
    # until its preload sets them (fem.study.worker_image); here a signal meanwhile stays
    # pending and is raised once the mask is restored. The fork server would start the
    # resource tracker first, which unblocks both once it has started: it starts before.
    resource_tracker.ensure_running()
    blocked = signal.pthread_sigmask(signal.SIG_BLOCK, {signal.SIGINT, signal.SIGTERM})
    try:
        forkserver.ensure_running()
    finally:
        signal.pthread_sigmask(signal.SIG_SETMASK, blocked)
    return True


def local_cluster(n_workers: int | None = None, config: dict | None = None):
    """A LocalCluster of single-threaded worker processes (default: one per core) with
    :data:`LOCAL_CLUSTER_CONFIG` (``config`` replaces it: the benchmark's "without"),
    forked from the fork server of :func:`start_worker_forkserver` where there is one."""
    import dask
    from dask.distributed import LocalCluster

    config = dict(LOCAL_CLUSTER_CONFIG if config is None else config)
    if start_worker_forkserver():
        config.setdefault("distributed.worker.multiprocessing-method", "forkserver")
        preloads = list(dask.config.get("distributed.worker.preload", default=[]))
        config.setdefault("distributed.worker.preload", [*preloads, WORKER_IMAGE])
    with dask.config.set(config):
        return LocalCluster(
            n_workers=n_workers or os.cpu_count() or 1, threads_per_worker=1, processes=True,
            dashboard_address=None, silence_logs=logging.ERROR, env=WORKER_ENV,
            # the scheduler's HTTP routes on a free local port: no "port 8787 in use"
            # warning when studies run side by side
            scheduler_kwargs={"dashboard_address": "127.0.0.1:0"},
        )  # fmt: skip


def _warm_up() -> None:
    """Imports loaded once per worker process, before the first design (the numba
    kernels load from their cache on a worker's first design, then stay)."""
    import fem.builders  # noqa: F401 - the builders import the element kernels
    import fem.study.lean  # noqa: F401


class LocalStart:
    """A local cluster (:func:`local_cluster`) started in a background thread: its
    workers' fork server imports Dask and jerkfem (:mod:`fem.study.worker_image`), the
    workers fork from it and warm up (:func:`_warm_up`) while this process goes on
    (``jerkfem study`` loads the study meanwhile). :meth:`client` waits for it;
    :meth:`close` shuts it down, ``wait=False`` in the background (the command writes
    its files while the workers exit)."""

    def __init__(self, n_workers: int | None = None, config: dict | None = None):
        # the workers' fork server first: it imports their stack on the other core while
        # this process imports Dask; Dask's import here, not in the thread: two threads
        # importing share the GIL, and the workers start as soon as the thread has Dask
        start_worker_forkserver()
        import dask.distributed  # noqa: F401

        self._thread = ThreadPoolExecutor(1, thread_name_prefix="jerkfem-local-cluster")
        self._started = self._thread.submit(self._start, n_workers, config)
        self._closed = None

    @staticmethod
    def _start(n_workers: int | None, config: dict | None):
        from dask.distributed import Client

        cluster = local_cluster(n_workers, config)
        try:
            client = Client(cluster)
            client.run(_warm_up)
        except BaseException:
            cluster.close()
            raise
        return cluster, client

    def client(self):
        """The cluster's client, once its workers are up (re-raises a failed start)."""
        return self._started.result()[1]

    def _close(self) -> None:
        try:
            cluster, client = self._started.result()
        except BaseException:  # noqa: BLE001 - a failed start has nothing to close
            return
        client.close()
        cluster.close()

    def close(self, wait: bool = True) -> None:
        """Shut the cluster down (after its start, if that is still under way)."""
        if self._closed is None:
            self._closed = self._thread.submit(self._close)  # after _start: one thread
            self._thread.shutdown(wait=False)
        if wait:
            self._closed.result()


def run_dask(
    study: Study,
    scheduler: str | None = None,
    n_workers: int | None = None,
    progress: bool = False,
    client=None,
    on_row: RowSink | None = None,
) -> list[dict]:
    """All designs as Dask tasks: on ``client``, on the cluster at ``scheduler``
    (``tcp://host:port``), or on a new local cluster; rows come back in design order,
    and to ``on_row`` as they finish (partial results)."""
    from dask.distributed import Client, as_completed

    own_cluster = None
    own_client = None
    if client is None:
        if scheduler:
            try:
                own_client = Client(scheduler, timeout="20s")
            except (OSError, TimeoutError) as exc:
                raise JerkfemError(
                    f"cannot reach the Dask scheduler at {scheduler!r} ({exc}); check "
                    "--scheduler (tcp://host:port) and that the scheduler is running."
                ) from None
        else:
            own_cluster = local_cluster(n_workers)
            own_client = Client(own_cluster)
        client = own_client
    try:
        client.run(_warm_up)
        tasks = tasks_of(study)
        groups = by_base([t for t in tasks if t.overrides is not None])
        token = uuid.uuid4().hex[:8]
        workers = list(client.scheduler_info().get("workers", {})) if len(groups) > 1 else []
        futures, task_of = [], {}
        for g, group in enumerate(groups):
            # a base's designs to one worker, in order (others may still take them over)
            where = (
                {"workers": [workers[g % len(workers)]], "allow_other_workers": True}
                if workers else {}
            )  # fmt: skip
            futures += client.map(
                _design, [study.base_raw] * len(group), [list(t.overrides) for t in group],
                [list(study.methods)] * len(group),
                key=[f"jerkfem-design-{t.design.index}-{token}" for t in group], pure=False,
                **where,
            )  # fmt: skip
            task_of.update({f.key: t for f, t in zip(futures[-len(group) :], group, strict=True)})
        by_index = {t.design.index: _row(study, t, None) for t in tasks if t.overrides is None}
        with Progress(len(tasks), progress, study.name) as bar:
            bar.update(len(by_index), failed=len(by_index))
            for fut in as_completed(futures):
                t = task_of[fut.key]
                try:
                    row = _row(study, t, fut.result())
                except Exception as exc:  # noqa: BLE001 - a worker died or the task was lost
                    row = _row(study, t, None, _message(exc))
                by_index[t.design.index] = row
                if on_row is not None:
                    on_row(row)
                bar.update(failed=int(bool(row.get("error"))))
        return [by_index[t.design.index] for t in tasks]
    finally:
        if own_client is not None:
            own_client.close()
        if own_cluster is not None:
            own_cluster.close()
