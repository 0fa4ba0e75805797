"""Running the designs: serially in this process, or as Dask tasks on a cluster."""

from __future__ import annotations

import json
import logging
import os
import sys
import uuid
from dataclasses import dataclass
from typing import Any

from fem.errors import CaseError, JerkfemError
from fem.study.evaluation import _message, run_design
from fem.study.placeholders import design_overrides
from fem.study.schema import Design, Study


@dataclass(frozen=True)
class Task:
    design: Design
    overrides: tuple[str, ...] | None  # None: the overrides themselves failed
    error: str = ""


def tasks_of(study: Study) -> list[Task]:
    """Resolved overrides per design (a placeholder error fails only that design)."""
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


def _progress(total: int, enabled: bool, desc: str):
    from tqdm import tqdm

    return tqdm(total=total, disable=not enabled, file=sys.stderr, desc=desc, unit="design")


def run_serial(study: Study, progress: bool = False) -> list[dict]:
    """All designs one after the other in this process."""
    rows = []
    tasks = tasks_of(study)
    with _progress(len(tasks), progress, study.name) as bar:
        for t in tasks:
            res = None
            if t.overrides is not None:
                res = run_design(study.base_raw, t.overrides, study.methods)
            rows.append(_row(study, t, res))
            bar.update()
    return rows


def local_cluster(n_workers: int | None = None):
    """A LocalCluster of single-threaded worker processes (default: one per core)."""
    from dask.distributed import LocalCluster

    return LocalCluster(
        n_workers=n_workers or os.cpu_count() or 1, threads_per_worker=1, processes=True,
        dashboard_address=None, silence_logs=logging.ERROR,
        env={"NUMBA_NUM_THREADS": "1", "OMP_NUM_THREADS": "1", "OPENBLAS_NUM_THREADS": "1",
             "MKL_NUM_THREADS": "1"},
    )  # fmt: skip


def run_dask(
    study: Study,
    scheduler: str | None = None,
    n_workers: int | None = None,
    progress: bool = False,
    client=None,
) -> list[dict]:
    """All designs as Dask tasks: on ``client``, on the cluster at ``scheduler``
    (``tcp://host:port``), or on a new local cluster; rows come back in design order."""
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
        tasks = tasks_of(study)
        todo = [t for t in tasks if t.overrides is not None]
        token = uuid.uuid4().hex[:8]
        futures = client.map(
            run_design, [study.base_raw] * len(todo), [list(t.overrides) for t in todo],
            [list(study.methods)] * len(todo),
            key=[f"jerkfem-design-{t.design.index}-{token}" for t in todo], pure=False,
        )  # fmt: skip
        with _progress(len(tasks), progress, study.name) as bar:
            bar.update(len(tasks) - len(todo))
            for _ in as_completed(futures):
                bar.update()
        by_index = {}
        for t, fut in zip(todo, futures, strict=True):
            try:
                by_index[t.design.index] = (fut.result(), "")
            except Exception as exc:  # noqa: BLE001 - a worker died or the task was lost
                by_index[t.design.index] = (None, _message(exc))
        rows = []
        for t in tasks:
            res, err = by_index.get(t.design.index, (None, ""))
            rows.append(_row(study, t, res, err))
        return rows
    finally:
        if own_client is not None:
            own_client.close()
        if own_cluster is not None:
            own_cluster.close()
