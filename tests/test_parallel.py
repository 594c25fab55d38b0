"""Worker processes outside Dask run one BLAS thread each (aardock.parallel): every BLAS/OpenMP
pool a worker has loaded, numpy's and scipy's OpenBLAS included, reports one thread, while this
test process is left as it was."""

from __future__ import annotations

from threadpoolctl import threadpool_info

from aardock.parallel import process_pool


def _pools():
    import numpy as np
    import scipy.linalg

    scipy.linalg.solve(np.eye(3), np.ones(3))  # the libraries loaded and used
    return [(d["internal_api"], d["num_threads"]) for d in threadpool_info()]


def test_pool_workers_run_one_blas_thread():
    before = [(d["internal_api"], d["num_threads"]) for d in threadpool_info()]
    with process_pool(2) as ex:
        seen = list(ex.map(_worker_pools, range(2)))
    for pools in seen:
        assert pools and all(n == 1 for _, n in pools), pools
    assert [(d["internal_api"], d["num_threads"]) for d in threadpool_info()] == before


def _worker_pools(_):
    return _pools()
