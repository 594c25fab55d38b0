"""Plant step rate: 100 s of trimmed open-loop flight at dt = 0.02 s, beside JSBSim's F-16.

Prints the cold-start compile (or cache-load) time, our steps per second, JSBSim's steps per
second (F-16, 100 s at 120 Hz, same process) and the ratio of step rates.

    PYTHONPATH=src python benchmarks/bench_plant.py [--cold]
"""

from __future__ import annotations

import os
import sys
import tempfile
import time

if "--cold" in sys.argv:
    os.environ["NUMBA_CACHE_DIR"] = tempfile.mkdtemp(prefix="aardock-bench-")

import numpy as np  # noqa: E402

from aardock.compiled import kernel  # noqa: E402

sys.path.insert(0, os.path.dirname(__file__))
from _jsbsim_ref import jsbsim_f16_seconds  # noqa: E402

from aardock.receiver.atmosphere import G0  # noqa: E402
from aardock.receiver.plant import plant_rk4_step, plant_workspace  # noqa: E402
from aardock.receiver.trim import trim_level  # noqa: E402


@kernel
def fly(x, u, rho, g, ac, dt, n, work):
    zero = np.zeros(3)
    for _ in range(n):
        plant_rk4_step(x, u, zero, zero, rho, g, ac, dt, work)


def main():
    from aardock.receiver.aircraft import aircraft_params, load_aircraft

    ac = aircraft_params(load_aircraft("learjet24"))
    tr = trim_level("learjet24", 7010.0, 200.0)
    work = plant_workspace()
    dt, n = 0.02, 5000
    t0 = time.perf_counter()
    fly(tr.state(), tr.controls(), tr.rho_kgm3, G0, ac, dt, 1, work)
    compile_s = time.perf_counter() - t0
    best = float("inf")
    for _ in range(5):
        x = tr.state()
        t0 = time.perf_counter()
        fly(x, tr.controls(), tr.rho_kgm3, G0, ac, dt, n, work)
        best = min(best, time.perf_counter() - t0)
    ours = n / best
    print(f"compile / cache load: {compile_s:.2f} s")
    print(f"aardock plant: 100 s at dt = 0.02 s in {best * 1e3:.2f} ms -> {ours:,.0f} steps/s")
    js = jsbsim_f16_seconds()
    if js is None:
        print("jsbsim not installed (pip install '.[bench]'): no ratio")
        return
    jrate = 12000 / js
    print(f"JSBSim F-16:   100 s at 120 Hz in {js * 1e3:.1f} ms -> {jrate:,.0f} steps/s")
    print(f"step-rate ratio aardock / JSBSim: {ours / jrate:.1f}x")


if __name__ == "__main__":
    main()
