"""Benchmark of the lumped hose: cost of 100 s of towing vs the number of links N.

Still air, 7010 m (rho 0.5895 kg/m^3), 200 m/s, 15 m hose, started from the static shape with
a small velocity kick; classical RK4 with projection (``hose_step``), one substep per step.
Prints the compile (or cache-load) time, the seconds per 100 s run and per link-step, the
log-log slope of cost vs N, the largest stable step per N and the step-size error.

    PYTHONPATH=src python benchmarks/bench_hose.py [--cold] [--dt 0.005]
"""

from __future__ import annotations

import argparse
import os
import sys
import tempfile
import time

if "--cold" in sys.argv:  # fresh numba cache: the first call measures true compilation
    os.environ["NUMBA_CACHE_DIR"] = tempfile.mkdtemp(prefix="aardock-bench-")

import numpy as np  # noqa: E402

from aardock.compiled import kernel  # noqa: E402
from aardock.hose.lumped import (  # noqa: E402
    hose_params,
    hose_project,
    hose_step,
    hose_workspace,
    load_hose,
    static_equilibrium,
)

RHO, V = 0.5895, 200.0


@kernel
def tow(pos, vel, pod_v, wind, params, work, dt, n_steps):
    """Advance n_steps of dt with the pod flying at pod_v from its current position."""
    zero = np.zeros(3)
    pod = np.zeros(3)
    for _ in range(n_steps):
        for k in range(3):
            pod[k] = pos[0, k]
        hose_step(pos, vel, pod, pod_v, zero, wind, RHO, zero, params, work, dt, 1)


def initial(n):
    spec = load_hose("rflysim-15m", n_links=n)
    p = hose_params(spec)
    rel = static_equilibrium(spec, V, RHO)
    pos, vel = rel.copy(), np.zeros((n + 1, 3))
    vel[:, 0] = V
    j = np.arange(1, n + 1)
    vel[1:, 1] += 0.5 * np.sin(np.pi * j / n)
    vel[1:, 2] += 0.3
    hose_project(pos, vel, p[0]["link_length_m"])
    return pos, vel, p, rel


def run(n, dt, t_end):
    """Tow from the kicked static state; returns (shape now, static shape, seconds in tow)."""
    pos, vel, p, rel = initial(n)
    args = (np.array([V, 0.0, 0.0]), np.zeros((n + 1, 3)), p, hose_workspace(n), dt,
            int(round(t_end / dt)))
    t0 = time.perf_counter()
    tow(pos, vel, *args)
    return pos - pos[0], rel, time.perf_counter() - t0


def stable(n, dt, t_end=30.0):
    with np.errstate(all="ignore"):
        try:
            rel_now, rel, _ = run(n, dt, t_end)
        except ZeroDivisionError:
            return False
    return bool(np.isfinite(rel_now).all() and np.abs(rel_now - rel).max() < 0.5)


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--cold", action="store_true", help="compile into a fresh numba cache")
    ap.add_argument("--dt", type=float, default=0.005, help="step for the cost runs [s]")
    ap.add_argument("--repeats", type=int, default=3)
    args = ap.parse_args()

    t0 = time.perf_counter()
    run(4, args.dt, args.dt)  # first call: compile (or load from the cache)
    print(f"compile{' (cold cache)' if args.cold else ' / cache load'}: "
          f"{time.perf_counter() - t0:.2f} s")

    ns, costs = [10, 20, 40, 80], []
    steps = int(round(100.0 / args.dt))
    print(f"\n100 s of towing, dt = {args.dt * 1e3:g} ms ({steps} RK4 steps), best of "
          f"{args.repeats}")
    print("    N   seconds   ns/link-step")
    for n in ns:
        best = np.inf
        for _ in range(args.repeats):  # the static setup is outside the timed part
            best = min(best, run(n, args.dt, 100.0)[2])
        costs.append(best)
        print(f"  {n:3d}   {best:7.4f}   {best / (steps * n) * 1e9:9.1f}")
    slope = np.polyfit(np.log(ns), np.log(costs), 1)[0]
    tail = np.polyfit(np.log(ns[-2:]), np.log(costs[-2:]), 1)[0]
    b, a = np.polyfit(ns, np.array(costs) / steps, 1)
    print(f"  log-log slope of cost vs N: {slope:.3f} (N = 10-80), {tail:.3f} (N = 40-80)")
    print(f"  linear fit per step: {a * 1e9:.0f} ns + {b * 1e9:.1f} ns x N")

    print("\nlargest stable step (RK4, 30 s, kick must decay), bisection:")
    for n in ns:
        lo, hi = 0.001, 0.2
        for _ in range(10):
            mid = np.sqrt(lo * hi)
            lo, hi = (mid, hi) if stable(n, mid) else (lo, mid)
        print(f"  N = {n:3d}: dt_max = {lo * 1e3:.1f} ms")

    print("\nstep-size error, N = 20: max node deviation after 10 s vs dt = 0.25 ms")
    ref = run(20, 0.00025, 10.0)[0]
    for dt in (0.002, 0.005, 0.01, 0.02, 0.03):
        now = run(20, dt, 10.0)[0]
        print(f"  dt = {dt * 1e3:4.0f} ms: {np.abs(now - ref).max():.2e} m")


if __name__ == "__main__":
    main()
