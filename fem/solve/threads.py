"""BLAS thread control for the small dense parts of the sparse solves.

ARPACK's dense Lanczos work and small LAPACK eigen solves run on scipy's OpenBLAS
threads; on a 2-core machine a second BLAS thread only contends with the sparse solver
(measured: eigsh on the 1 mm L-35 took 2-3 s with two OpenBLAS threads, 0.8 s with one),
and thread counts change dense results in the last digits.
"""

from __future__ import annotations

import contextlib
import functools
import itertools
from collections.abc import Iterator


@contextlib.contextmanager
def single_threaded_blas() -> Iterator[None]:
    """Run the block with every loaded OpenBLAS on one thread, then restore.

    Dense LAPACK results (the beam model's eigen solve) change in the last digits with
    the BLAS thread count; Dask workers run single-threaded, so a serial run must too for
    the two to give identical rows. (The same as threadpoolctl's ``threadpool_limits(1)``,
    for the OpenBLAS builds numpy and scipy ship; a no-op where none is found.)
    """
    calls = []
    for lib in _openblas_libraries():
        for prefix, suffix in itertools.product(("scipy_openblas_", "openblas_"), ("64_", "")):
            get = getattr(lib, f"{prefix}get_num_threads{suffix}", None)
            put = getattr(lib, f"{prefix}set_num_threads{suffix}", None)
            if get is not None and put is not None:
                calls.append((put, int(get())))
                put(1)
                break
    try:
        yield
    finally:
        for put, n in calls:
            put(n)


@functools.cache
def _openblas_libraries() -> tuple:
    import ctypes

    try:
        with open("/proc/self/maps", encoding="utf-8") as fh:
            paths = sorted({ln.split()[-1] for ln in fh if "openblas" in ln.lower()})
    except OSError:
        return ()
    out = []
    for path in paths:
        try:
            out.append(ctypes.CDLL(path))
        except OSError:
            continue
    return tuple(out)
