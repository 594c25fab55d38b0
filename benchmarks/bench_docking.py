"""Whole docking loop: a 100 s case2-moderate BHOSM run (20-link hose, Dryden, wake, bow
wave, controller and observers) after compilation, beside JSBSim's bare F-16 flying 100 s at
120 Hz. Ratio < 1 means our whole docking loop is faster than JSBSim's aircraft alone. The
same run in the realistic world (case2-moderate-real with the shipped BHOSM set: servos, every
sensor, the navigation filter, the full aerodynamics) is timed beside it.

The machine's speed drifts by 10-20 % over minutes here, so the four runs (ours with the
scenario's step, in the exact model and in the realistic world, JSBSim's) are timed in
interleaved rounds and each keeps its best: a ratio compares runs that saw the same machine.

    PYTHONPATH=src python benchmarks/bench_docking.py [--cold]
"""

from __future__ import annotations

import os
import sys
import tempfile
import time

if "--cold" in sys.argv:
    os.environ["NUMBA_CACHE_DIR"] = tempfile.mkdtemp(prefix="aardock-bench-")

sys.path.insert(0, os.path.dirname(__file__))
from _jsbsim_ref import jsbsim_f16_seconds  # noqa: E402

ROUNDS = 5


def best_run(simulate, scn, setup, repeats: int = 5):
    """Best wall time [s] of ``repeats`` BHOSM runs of scn on its prebuilt setup, and the last run."""
    best = float("inf")
    for _ in range(repeats):
        t0 = time.perf_counter()
        res = simulate(scn, "bhosm", setup=setup)
        best = min(best, time.perf_counter() - t0)
    return best, res


def main():
    t0 = time.perf_counter()
    from aardock.io.scenario import load_scenario
    from aardock.sim import build, simulate

    scn = load_scenario("case2-moderate")
    setup = build(scn)
    simulate(scn, "bhosm", setup=setup)
    cold = time.perf_counter() - t0
    print(f"first run incl. import, build and compile / cache load: {cold:.2f} s")
    t0 = time.perf_counter()
    setup = build(scn)
    build_s = time.perf_counter() - t0
    # the same run in the exact model (the defaults: two hose substeps, the wake every step, as in
    # the realistic world), side by side with the shipped cheaper step
    two = scn.with_updates(timing={"hose_substeps": 2, "wake_every_steps": 1})
    setup2 = build(two)
    simulate(two, "bhosm", setup=setup2)  # its first run sets up nothing the timing should see
    real = load_scenario("case2-moderate-real-bhosm-tuned")
    setup3 = build(real)
    simulate(real, "bhosm", setup=setup3)
    best = best2 = best3 = js = float("inf")
    for _ in range(ROUNDS):
        b, res = best_run(simulate, scn, setup, repeats=3)
        b2, _ = best_run(simulate, two, setup2, repeats=3)
        b3, _ = best_run(simulate, real, setup3, repeats=3)
        best, best2, best3 = min(best, b), min(best2, b2), min(best3, b3)
        j = None if js is None else jsbsim_f16_seconds(repeats=1)
        js = None if j is None else min(js, j)
    print(f"build (trim, hose settling, gust field): {build_s * 1e3:.0f} ms")
    print(f"docking loop, 100 s (5000 steps, {res.rows} logged, hose_substeps = "
          f"{scn.timing.hose_substeps}, wake_every_steps = {scn.timing.wake_every_steps}): {best * 1e3:.1f} ms "
          f"(best of {ROUNDS} rounds of 3)")
    print(f"the same run in the exact model (hose_substeps = 2, wake_every_steps = 1): {best2 * 1e3:.1f} ms "
          f"(ratio {best / best2:.3f})")
    print(f"the realistic world ({real.name}, the exact model, servos, sensors, navigation filter): "
          f"{best3 * 1e3:.1f} ms")
    if js is None:
        print("jsbsim not installed (pip install '.[bench]'): no ratio")
        return
    print(f"JSBSim F-16 alone, 100 s at 120 Hz: {js * 1e3:.1f} ms")
    print(f"ratio aardock docking loop / JSBSim bare aircraft: {best / js:.3f} (goal < 1)")
    print(f"ratio incl. build: {(best + build_s) / js:.3f}")
    print(f"ratio in the exact model: {best2 / js:.3f}")
    print(f"the realistic world ({real.name}): {best3 * 1e3:.1f} ms, ratio to JSBSim {best3 / js:.3f}")


if __name__ == "__main__":
    main()
