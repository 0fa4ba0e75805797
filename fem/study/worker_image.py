"""The process the local cluster's study workers are forked from.

``jerkfem study`` starts its local Dask cluster with the ``forkserver`` start method
(:func:`fem.study.runners.start_worker_forkserver`): multiprocessing's fork server, a fresh
single-threaded interpreter, imports this module once, at the command's start and on the
other core while the command imports Dask and reads the study; every worker is then a
``fork`` of it, with Dask's worker, the evaluation's modules and numba's compiler set up
already. With ``spawn`` each worker imported all of that itself, on the same two cores as
the client, and paid numba's first dispatch (its target registries, ~0.3 s) and the
summary's imports in its first design (benchmarks/study.py measures both ways).

Only the fork server imports this module (its preload list); the client never does: the
imports below are the workers' whole numerical stack. Nothing here starts a thread, opens
MKL or runs a parallel kernel, which a ``fork`` could not carry over: those happen in the
worker, at its first design. An import that fails here is only slower workers: each worker
then imports for itself and meets the error where a design needs the module.
"""

from __future__ import annotations

import atexit
import os
import signal

# Ctrl-C in a terminal (SIGINT) reaches every process of the command's group, and so
# does a SIGTERM to the group (a job's timeout); the command reports either, ends the
# study and closes its cluster. The server, and the workers forked from it (which
# inherit the setting), ignore SIGINT rather than each print a traceback; the server
# ignores SIGTERM while it imports (a server killed with a fork request pending makes
# Dask log a traceback in the command), and its workers end by it as usual (Dask's
# nanny stops them with it). The command started this process with both blocked
# (start_worker_forkserver): a signal that came before these lines is dropped here.
signal.signal(signal.SIGINT, signal.SIG_IGN)
signal.signal(signal.SIGTERM, signal.SIG_IGN)
signal.pthread_sigmask(signal.SIG_UNBLOCK, {signal.SIGINT, signal.SIGTERM})

from fem.study.runners import WORKER_ENV  # noqa: E402

# the workers' thread counts, before numpy (OpenBLAS), numba and MKL read them
os.environ.update(WORKER_ENV)


def _preload() -> None:
    import distributed.nanny  # noqa: F401 - a worker process starts in Dask's nanny code
    import numpy as np

    import fem.io.outputs  # noqa: F401 - the design's summary
    import fem.study.evaluation  # noqa: F401
    from fem.solve.pardiso import _upper_csr
    from fem.study.runners import _warm_up

    _warm_up()
    # numba's first dispatch in a process loads its target registries (~0.3 s): done here
    # once by a serial kernel on a 1 x 1 matrix (no thread pool is started)
    _upper_csr(np.array([0, 1], np.int32), np.zeros(1, np.int32), np.ones(1), 1)


def dask_setup(worker) -> None:
    """Dask's worker preload hook (``distributed.worker.preload``, which
    :func:`fem.study.runners.local_cluster` sets to this module), run in each forked
    worker as it starts: the worker's own start method is ``spawn``, as a spawned worker's
    is. A worker starts no processes; what it changes is numba's threading-layer start,
    which takes a process lock only where the start method has "fork" in its name: with
    ``forkserver`` that lock is a named semaphore, and a worker ended by a signal to the
    command's group left it for multiprocessing's resource tracker to remove, with a
    warning on the command's stderr."""
    import multiprocessing

    multiprocessing.set_start_method("spawn", force=True)


def _exit_without_teardown() -> None:
    """The fork server ends when the command does (its pipe from the command closes);
    the interpreter's teardown of the modules above would take ~0.5 s, with the command's
    stderr still open in this process (a pipe reading the command's output would wait for
    it). Nothing here has files to flush. Forked workers never run this: multiprocessing
    ends them with ``os._exit``."""
    os._exit(0)


atexit.register(_exit_without_teardown)  # runs after the handlers the imports register
try:
    _preload()
except Exception:  # noqa: BLE001,S110 - see the module's docstring: the worker imports anew
    pass
finally:
    signal.signal(signal.SIGTERM, signal.SIG_DFL)
