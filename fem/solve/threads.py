"""BLAS thread control for the small dense parts of the sparse solves (threadpoolctl).

ARPACK's dense Lanczos work and small LAPACK eigen solves run on the BLAS threads (scipy's
OpenBLAS, or MKL); on a 2-core machine a second BLAS thread only contends with the sparse
solver (measured: eigsh on the 1 mm L-35 took 2-3 s with two OpenBLAS threads, 0.8 s with
one), and thread counts change dense results in the last digits.
"""

from __future__ import annotations

import contextlib
from collections.abc import Iterator


@contextlib.contextmanager
def single_threaded_blas() -> Iterator[None]:
    """Run the block with every loaded BLAS library (OpenBLAS, MKL, BLIS) on one thread,
    then restore the previous counts.

    Dense LAPACK results (the beam model's eigen solve) change in the last digits with
    the BLAS thread count; Dask workers run single-threaded, so a serial run must too for
    the two to give identical rows.
    """
    from threadpoolctl import threadpool_limits

    with threadpool_limits(limits=1, user_api="blas"):
        yield
