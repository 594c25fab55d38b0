"""The docking loop releases the GIL (numba ``nogil``), so a Dask worker started with several
threads (``dask worker --nthreads 2``) runs that many runs at once. Runs in concurrent threads
must give exactly the metrics of the same runs one after another: the compiled loop keeps no
state outside its arguments."""

from __future__ import annotations

from concurrent.futures import ThreadPoolExecutor

from aardock.io.results import metrics_of
from aardock.sim import simulate
from aardock.sim.loop import run_loop


def test_the_loop_is_compiled_without_the_gil():
    assert run_loop.targetoptions.get("nogil") is True


def test_runs_in_concurrent_threads_equal_serial_runs(short_light):
    jobs = [(short_light.with_updates(flows={"seed": 40 + i}), kind)
            for i in range(3) for kind in ("bhosm", "flc")]
    # the realistic stages too: sensors, navigation filter, servos, computation delay
    from aardock.io.scenario import load_scenario

    real = load_scenario("case1-light-real").with_updates(
        timing={"duration_s": 6.0, "track_start_s": 2.0, "metrics_start_s": 2.0})
    jobs += [(real.with_updates(flows={"seed": 50 + i}), "lqr") for i in range(2)]

    def one(job):
        scn, kind = job
        return metrics_of(simulate(scn, kind, log=False))

    serial = [one(j) for j in jobs]
    with ThreadPoolExecutor(4) as ex:
        threaded = list(ex.map(one, jobs))
    assert threaded == serial
