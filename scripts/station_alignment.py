"""The pre-contact station aligned with the drogue, against the fixed one (realistic world).

    PYTHONPATH=src python scripts/station_alignment.py [--seeds 200] [--workers 2] [--write]

Before tracking starts the receiver holds its pre-contact station. In the paper's world that is
a fixed NED point, exact there because the receiver knows its position exactly. In the
realistic world it flies that point on its own position estimate, whose bias and drift
(``[sensors] ins_position``) move the true station, so that tracking starts with a probe-drogue
offset of about that error: part of the metrics window (which opens when tracking starts) then
measures the navigation error, not the docking controller. ``[navigation]
station_align_tau_s`` > 0 aligns the station with the drogue as the receiver sees it
(``sensing.navigation.align_station``). Each controller flies with the controller section of
its shipped realistic tuned set, at every time constant, on the same turbulence seeds
8000 .. 8000 + seeds - 1 (disjoint from the tuning and evaluation draws). R(30) is the true
probe-drogue distance when tracking starts. Paired against tau = 0 by the exact McNemar test.
--write puts the table into docs/STATION-ALIGNMENT.md (generated; do not edit by hand).
"""

from __future__ import annotations

import argparse
import math
import time

import numpy as np
from _docs import emit  # scripts/_docs.py (the script's folder is on sys.path)
from limit_cycle_tradeoff import mcnemar_p

from aardock.parallel import process_pool

SEED0 = 8000
R0 = 0.3
TAUS = (0.0, 2.0, 5.0, 10.0)
CONTROLLERS = ("bhosm", "flc", "lqr", "adrc")
SCENARIOS = ("case1-light-real", "case2-moderate-real")


def _runs(args):
    controller, scenario, tau, seeds = args
    from aardock.io.results import metrics_of
    from aardock.io.scenario import load_scenario
    from aardock.sim import simulate

    tuned = load_scenario(f"case2-moderate-real-{controller}-tuned").model_dump(exclude_unset=True)["controller"]
    scn = load_scenario(scenario).with_updates(controller=tuned, navigation={"station_align_tau_s": tau})
    out = []
    for seed in seeds:
        r = simulate(scn.with_updates(flows={"seed": seed}), controller)
        m = metrics_of(r)
        t, e = r.column("t"), r.column("e_yz")
        i = int(np.searchsorted(t, scn.timing.track_start_s - 1e-9))
        r30 = float(np.hypot(*e[i])) if i < len(t) else math.nan
        out.append((r30, math.inf if m["diverged"] else float(m["R_max_m"])))
    return controller, scenario, tau, out


def main():
    from aardock.campaign import wilson_interval

    ap = argparse.ArgumentParser()
    ap.add_argument("--seeds", type=int, default=200)
    ap.add_argument("--workers", type=int, default=2)
    ap.add_argument("--write", action="store_true")
    a = ap.parse_args()
    t0 = time.perf_counter()
    seeds = list(range(SEED0, SEED0 + a.seeds))
    chunks = [seeds[i::a.workers] for i in range(a.workers)]
    jobs = [(c, s, tau, ch) for c in CONTROLLERS for s in SCENARIOS for tau in TAUS for ch in chunks]
    res: dict = {}
    with process_pool(a.workers) as ex:
        for c, s, tau, out in ex.map(_runs, jobs):
            res.setdefault((c, s, tau), []).extend(out)
    lines = ["# The pre-contact station aligned with the drogue (`scripts/station_alignment.py`)", "",
             "Generated; do not edit by hand. Realistic world. Each controller flies with the controller "
             "section of its shipped realistic tuned set; only `[navigation] station_align_tau_s` changes "
             "(0: the station is a fixed NED point flown on the receiver's own position estimate; > 0: it "
             "is aligned with the drogue as the receiver sees it, with that time constant). Turbulence "
             f"seeds {SEED0}..{SEED0 + a.seeds - 1}; success R <= {R0} m over the metrics window "
             "(30-100 s) and no divergence, Wilson 95 %; R(30 s) is the true probe-drogue distance when "
             "tracking starts (median over the runs that reach it); a diverged run counts as infinite "
             "R_max. Paired against tau = 0 on the same seeds: seeds only the aligned station docks / "
             "only the fixed one docks, exact McNemar p.", ""]
    for s in SCENARIOS:
        lines += [f"## {s}", "",
                  "| controller | tau (s) | R(30 s) median (m) | success | paired vs tau = 0 (gained / lost, p) "
                  "| median R_max (m) | diverged |", "|---|---|---|---|---|---|---|"]
        for c in CONTROLLERS:
            ref_ok = np.array([r[1] for r in res[(c, s, 0.0)]]) <= R0
            for tau in TAUS:
                rows = res[(c, s, tau)]
                r30 = np.array([r[0] for r in rows])
                R = np.array([r[1] for r in rows])
                ok = int(np.sum(R <= R0))
                lo, hi = wilson_interval(ok, len(R))
                paired = "-"
                if tau != 0.0:
                    gained, lost, p = mcnemar_p(ref_ok, R <= R0)
                    paired = f"{gained} / {lost}, p {p:.2g}"
                med30 = f"{np.nanmedian(r30):.3f}" if np.any(np.isfinite(r30)) else "-"
                lines.append(f"| {c} | {tau:g} | {med30} | {ok}/{len(R)} [{lo:.2f}, {hi:.2f}] | {paired} | "
                             f"{np.median(R):.3f} | {int(np.sum(~np.isfinite(R)))} |")
        lines.append("")
    n = len(CONTROLLERS) * len(SCENARIOS) * len(TAUS) * a.seeds
    lines += [f"{n} runs in {time.perf_counter() - t0:.0f} s on {a.workers} processes.", ""]
    emit(lines, "STATION-ALIGNMENT.md", a.write)


if __name__ == "__main__":
    main()
