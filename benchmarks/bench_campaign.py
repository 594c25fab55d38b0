"""Campaign throughput: N runs of case2-moderate per controller (BHOSM and FLC) on a local Dask
cluster with 2 workers, wall time including cluster start-up, and the throughput of 2 workers
against 1 (measured on a smaller campaign of the same runs), beside the machine's own ceiling
for it: the same runs in one process alone against two processes at once, without Dask (what
two cores give this loop here; no scheduler can do better).

    PYTHONPATH=src python benchmarks/bench_campaign.py [--runs 1000] [--ratio-runs 250] [--rounds 2]
"""

from __future__ import annotations

import argparse
import tempfile
import time


def timed(runs, workers, out, batch=20):
    from aardock.campaign import run_campaign

    t0 = time.perf_counter()
    summary = run_campaign("case2-moderate", runs, ("bhosm", "flc"), workers=workers,
                           out_dir=out, seed=2026, batch=batch, progress=False)
    return time.perf_counter() - t0, summary


def _batch(n):
    """Seconds for n case2-moderate runs (BHOSM then FLC) in this process, after a warm-up run."""
    from aardock.campaign import Dispersions, run_batch, settled_hose
    from aardock.io.scenario import load_scenario

    scn = load_scenario("case2-moderate")
    hose = settled_hose(scn)
    bj, dj = scn.model_dump_json(), Dispersions().model_dump_json()
    run_batch(bj, dj, 5, [(0, "bhosm"), (0, "flc")], hose)
    t0 = time.perf_counter()
    run_batch(bj, dj, 5, [(k, c) for k in range(n // 2) for c in ("bhosm", "flc")], hose)
    return time.perf_counter() - t0


def machine_ceiling(n=40):
    """(one process alone, two processes at once) seconds for n runs each: the throughput ratio
    2 t1 / t2 is what two cores of this machine give the loop, with no scheduler in between
    (each process with one BLAS thread, as Dask's workers have: ``aardock.parallel``)."""
    from aardock.parallel import process_pool

    with process_pool(2) as ex:
        list(ex.map(_batch, [2, 2]))  # both workers compiled and warm
        t1 = ex.submit(_batch, n).result()
        t2 = max(ex.map(_batch, [n, n]))
    return t1, t2


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--runs", type=int, default=1000)
    ap.add_argument("--ratio-runs", type=int, default=250)
    ap.add_argument("--batch", type=int, default=20, help="runs per Dask task")
    ap.add_argument("--skip-ratio", action="store_true", help="only the full campaign")
    ap.add_argument("--rounds", type=int, default=2, help="interleaved rounds of the ratio's timings (best kept)")
    a = ap.parse_args()
    if a.rounds < 1:
        ap.error(f"--rounds must be >= 1, got {a.rounds}")
    with tempfile.TemporaryDirectory() as d:
        if a.skip_ratio:
            tf, _ = timed(a.runs, 2, f"{d}/full", a.batch)
            print(f"{2 * a.runs} runs (BHOSM and FLC), batch {a.batch}, 2 workers incl. start-up: {tf:.1f} s")
            return
        c1, c2 = machine_ceiling()
        print(f"machine ceiling (no Dask): 40 runs in 1 process {c1:.1f} s, 40 runs in each of 2 processes "
              f"at once {c2:.1f} s; throughput ratio 2/1 = {2 * c1 / c2:.2f}")
        timed(1, 1, f"{d}/warm")  # this process's imports and numba cache, paid before any timing
        # interleaved rounds, each configuration keeping its best: the machine's speed drifts by
        # 10-20 % over minutes here, and a ratio should compare runs that saw the same machine
        s1 = s2 = t1 = t2 = float("inf")
        for r in range(a.rounds):
            s1 = min(s1, timed(1, 1, f"{d}/s1-{r}")[0])  # start-up and one run per controller
            s2 = min(s2, timed(1, 2, f"{d}/s2-{r}")[0])
            t1 = min(t1, timed(a.ratio_runs, 1, f"{d}/w1-{r}")[0])
            t2 = min(t2, timed(a.ratio_runs, 2, f"{d}/w2-{r}")[0])
        n = 2 * a.ratio_runs
        print(f"{n} runs (best of {a.rounds} interleaved rounds): 1 worker {t1:.1f} s ({n / t1:.2f} runs/s), "
              f"2 workers {t2:.1f} s "
              f"({n / t2:.2f} runs/s); throughput ratio 2/1 = {t1 / t2:.2f} incl. start-up")
        print(f"start-up with 2 runs: 1 worker {s1:.1f} s, 2 workers {s2:.1f} s; throughput of the "
              f"other {n - 2} runs, 2/1 = {(t1 - s1) / (t2 - s2):.2f}")
        tf, s = timed(a.runs, 2, f"{d}/full", a.batch)
        print(f"{2 * a.runs} runs (BHOSM and FLC) with 2 workers incl. start-up: {tf:.1f} s "
              f"({2 * a.runs / tf:.2f} runs/s)")
        for k, v in s["controllers"].items():
            print(f"  {k}: success {v['successes']}/{v['runs']}, Wilson 95 % "
                  f"[{v['wilson95'][0]:.3f}, {v['wilson95'][1]:.3f}]")


if __name__ == "__main__":
    main()
