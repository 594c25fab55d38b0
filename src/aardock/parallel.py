"""Worker processes for runs outside Dask (the tuner, the scripts): one BLAS thread each.

numpy and scipy call OpenBLAS, whose worker threads spin for a while after every call. A run's
set-up makes such calls (trim, hose equilibrium, LQR's Riccati equation), so in a pool of N
worker processes on N cores each process's idle BLAS threads take CPU from the other processes'
compiled loops: measured on 2 cores, two processes each flying 100 runs took 12.5 and 13.0 s at
once against 7.5 s alone (a throughput ratio of 1.2), and 7.5 and 7.6 s with one BLAS thread
per process (2.0). The matrices are tiny, so one BLAS thread costs nothing. Dask's nanny does
the same for campaign workers (``distributed.nanny.pre-spawn-environ``). The limit is set with
threadpoolctl (a well-kept library), which works at run time, also in forked children whose
OpenBLAS was loaded before the fork.
"""

from __future__ import annotations

from concurrent.futures import ProcessPoolExecutor
from contextlib import contextmanager


def single_blas_thread() -> None:
    """Limit every BLAS/OpenMP thread pool of this process to one thread (a pool initializer).

    A library reads its thread count when it is loaded, and threadpoolctl limits only the
    libraries already loaded: numpy and scipy each bring their own OpenBLAS, and a worker may
    load them after this call. So the environment says one thread (for any library loaded
    later), both are imported now, and threadpoolctl limits what is loaded (also a library a
    forked worker inherited already initialised)."""
    import os

    for name in ("OMP_NUM_THREADS", "OPENBLAS_NUM_THREADS", "MKL_NUM_THREADS"):
        os.environ[name] = "1"
    import numpy  # noqa: F401
    import scipy.linalg  # noqa: F401
    from threadpoolctl import threadpool_limits

    threadpool_limits(limits=1)


def process_pool(workers: int) -> ProcessPoolExecutor:
    """A process pool whose workers run one BLAS thread each (module docstring)."""
    return ProcessPoolExecutor(workers, initializer=single_blas_thread)


@contextmanager
def one_blas_thread():
    """This process's BLAS pools limited to one thread inside the block and restored after it:
    the process that drives a campaign (Dask client and, on a local cluster, scheduler) makes
    BLAS calls of its own (warm-up runs, the settled hose), whose idle threads would otherwise
    spin beside the workers. Measured on 2 cores (``benchmarks/bench_campaign.py``): 2 workers
    against 1, 1.64-1.67 without it, 1.75-1.86 with the whole process limited."""
    import numpy  # noqa: F401
    import scipy.linalg  # noqa: F401
    from threadpoolctl import threadpool_limits

    with threadpool_limits(limits=1):
        yield
