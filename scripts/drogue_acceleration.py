"""What the relative navigation's noise takes from BHOSM in case 2: the drogue acceleration fed
forward (issue 10).

    PYTHONPATH=src python scripts/drogue_acceleration.py [--budget 120] [--train-runs 40] \\
        [--eval-runs 200] [--diag-runs 20] [--workers 2] [--write] [--retune]

Why: docs/LIMITS-RETUNED.md found (with the objective before the rudder was counted) that BHOSM
tuned again for case2-moderate-real docks 128 of 200 held-out runs without the relative
navigation's noise and 7 with it, the rest of the realistic world as cited. The set tuned
without the noise feeds the drogue's acceleration forward (ref_order = 1); every realistic set
tuned with the noise does not (ref_order = 0). This script
measures whether that is the path the noise takes, and whether a better acceleration estimate
buys it back:

1. **The estimate, open loop.** The shipped realistic BHOSM set (ref_order 0: no estimate is fed
   forward, so the flight does not depend on it) over turbulence seeds 6000.. of
   case2-moderate-real, in the realistic world and without the relative navigation's noise. Each
   run logs the drogue acceleration estimated two ways: the paper's chain (Han's TD on the drogue
   command's rate, the cascade's ``ra2``) and the navigation filter's (``sensing.navigation``:
   the constant-acceleration model at several jerk densities q_j, and the pendulum model). Each
   is compared over the metrics window with the true drogue acceleration (second differences of
   the logged true drogue position, 50 Hz): its rms error, and the delay (0-1 s) at which it
   best matches the truth with the error there.
2. **Closed loop.** BHOSM tuned for case 2 alone without the noise (the LIMITS-RETUNED protocol:
   Optuna CMA-ES, 120 trials, training runs 0..39 of campaign seed 1000, no calm term, from the
   scenario's gains), flown on the held-out runs 0..m-1 of campaign seed 2027 with and without
   the noise, with its acceleration feedforward as tuned (the TD's), off (ref_order 0) and fed
   from the pendulum filter; then BHOSM tuned the same way in the realistic world with each
   filter's estimate as its acceleration source (ref_order free, as always). Each tuning is kept
   under build/drogue_acceleration/ and reused while its key is the same (--retune: tune again).

--write puts the tables into docs/DROGUE-ACCELERATION.md (generated).
"""

from __future__ import annotations

import argparse
import json
import re
import time
from pathlib import Path

import numpy as np
from _docs import emit  # scripts/_docs.py (the script's folder is on sys.path)
from aided_velocity import EVAL_SEED, _cells  # success [Wilson], median R_max, diverged of runs of EVAL_SEED
from realistic_limits import VARIANTS
from tune_all import TRAIN_SEED, check_held_out, gains_text

ROOT = Path(__file__).resolve().parents[1]
CACHE = ROOT / "build" / "drogue_acceleration"
CASE = "case2-moderate-real"
SHIPPED = "case2-moderate-real-bhosm-tuned"
NOISELESS = "relative navigation without noise"
DIAG_SEED0 = 6000
JERK_PSDS = (0.1, 1.0, 10.0, 100.0)
CA = "constant-acceleration"
# the navigation filter's acceleration models of section 1: (label, [navigation] updates)
FILTER_MODELS = (*((f"navigation filter, constant acceleration, q_j = {q:g} m^2/s^5",
                    {"drogue_accel_model": CA, "drogue_jerk_psd": q}) for q in JERK_PSDS),
                 ("navigation filter, pendulum (the default)", {"drogue_accel_model": "pendulum"}))
MAX_LAG_S = 1.0
R0 = 0.3


def _worlds():
    """(label, scenario updates) of the two worlds: the realistic one, and without the noise."""
    return (("the realistic world", {}), (f"{NOISELESS} (the rest as cited)", dict(VARIANTS)[NOISELESS]))


def estimate_errors(t, truth, est, window_start_s):
    """rms of the truth, rms error of est at no delay, and the delay (0..MAX_LAG_S) that best
    aligns est with the truth delayed, with the rms error there, over t >= window_start_s."""
    w = np.flatnonzero(t >= window_start_s)
    dt = float(t[1] - t[0])
    err0 = float(np.sqrt(np.mean((est[w] - truth[w]) ** 2)))
    lags = range(0, int(round(MAX_LAG_S / dt)) + 1)
    errs = [float(np.sqrt(np.mean((est[w] - truth[w - k]) ** 2))) for k in lags]
    k = int(np.argmin(errs))
    return float(np.sqrt(np.mean(truth[w] ** 2))), err0, k * dt, errs[k]


def _diag_job(args):
    """One logged run of the shipped set: the true drogue acceleration and both estimates, y and z."""
    upd, nav, seed = args
    import aardock
    from aardock.io.scenario import load_scenario

    scn = load_scenario(SHIPPED).with_updates(**upd) if upd else load_scenario(SHIPPED)
    scn = scn.with_updates(flows={"seed": seed}, navigation=nav)
    ds = aardock.simulate(scn, "bhosm")
    if ds.attrs.get("diverged"):
        return None
    t = ds["time"].values
    dt = float(t[1] - t[0])
    out = {}
    for ax, col in (("y", "drogue_east"), ("z", "drogue_down")):
        x = ds[col].values
        truth = np.zeros_like(x)
        truth[1:-1] = (x[2:] - 2 * x[1:-1] + x[:-2]) / (dt * dt)
        for src in ("td", "nav"):
            out[(src, ax)] = estimate_errors(t[1:-1], truth[1:-1], ds[f"drogue_acc_{src}_{ax}"].values[1:-1],
                                             scn.timing.metrics_start_s)
    return out


def main():
    from aardock.io.scenario import load_scenario
    from aardock.parallel import process_pool
    from aardock.tuning import _updates, tune, tuning_key

    ap = argparse.ArgumentParser()
    ap.add_argument("--budget", type=int, default=120)
    ap.add_argument("--train-runs", type=int, default=40)
    ap.add_argument("--eval-runs", type=int, default=200)
    ap.add_argument("--diag-runs", type=int, default=20)
    ap.add_argument("--workers", type=int, default=2)
    ap.add_argument("--write", action="store_true")
    ap.add_argument("--retune", action="store_true")
    a = ap.parse_args()
    check_held_out(a, EVAL_SEED, a.eval_runs)
    t0 = time.perf_counter()
    worlds = _worlds()

    # ---- 1. the estimate, open loop ----------------------------------------------------------
    jobs = [(upd, nav, DIAG_SEED0 + i) for _, upd in worlds for _, nav in FILTER_MODELS for i in range(a.diag_runs)]
    with process_pool(a.workers) as pool:
        diag = list(pool.map(_diag_job, jobs))
    est_rows = []
    n_m = len(FILTER_MODELS)
    for wi, (label, _) in enumerate(worlds):
        block = diag[wi * n_m * a.diag_runs:(wi + 1) * n_m * a.diag_runs]
        for mi, (model, _) in enumerate(FILTER_MODELS):
            runs = [r for r in block[mi * a.diag_runs:(mi + 1) * a.diag_runs] if r is not None]
            # the TD's estimate does not depend on the filter's model: once per world
            srcs = ([("td", "TD on the drogue command's rate (the paper's chain)")] if mi == 0 else []) + \
                [("nav", model)]
            for src, what in srcs:
                med = {ax: np.median(np.array([r[(src, ax)] for r in runs]), axis=0) for ax in ("y", "z")}
                est_rows.append((label, what, len(runs), med))
    print(f"estimates: {len(jobs)} runs ({time.perf_counter() - t0:.0f} s)", flush=True)

    # ---- 2. closed loop ----------------------------------------------------------------------
    def tuned_in(label, world):
        stem = re.sub(r"[^a-z0-9]+", "-", label.lower()).strip("-")
        cached = CACHE / f"{stem}-b{a.budget}-t{a.train_runs}.json"
        key = tuning_key([world], "bhosm")
        got = json.loads(cached.read_text()) if cached.is_file() and not a.retune else {}
        if got.get("key") != key:
            r = tune(world, "bhosm", a.budget, train_runs=a.train_runs, train_seed=TRAIN_SEED, workers=a.workers,
                     progress=False)
            got = {"key": key, **{k: r[k] for k in ("params", "start", "objective")}}
            CACHE.mkdir(parents=True, exist_ok=True)
            cached.write_text(json.dumps(got))
        print(f"{label}: J {got['start']['J']:.4f} -> {got['objective']['J']:.4f} "
              f"({time.perf_counter() - t0:.0f} s)", flush=True)
        return got

    real = load_scenario(CASE)
    quiet = real.with_updates(**worlds[1][1])
    t_quiet = tuned_in("tuned without the noise", quiet.with_updates(controller={"kind": "bhosm"}))
    from_filter = {"drogue_accel": "navigation", "drogue_rate": "navigation", "ref_order": 1}
    t_pend = tuned_in("tuned with the pendulum estimate", real.with_updates(
        controller={"kind": "bhosm", "gains": from_filter}))
    ca = real.with_updates(navigation={"drogue_accel_model": CA, "drogue_jerk_psd": 1.0})
    t_ca = tuned_in("tuned with the constant-acceleration estimate", ca.with_updates(
        controller={"kind": "bhosm", "gains": from_filter}))
    quiet_gains = _updates(t_quiet["params"])["gains"]
    order = quiet_gains["ref_order"]
    fed = quiet_gains | {"ref_order": max(order, 1), "drogue_accel": "navigation"}

    def chosen(t):
        return f"ref_order {t['params']['gains.ref_order']} chosen"

    variants = [
        (worlds[1][0], quiet, quiet_gains, f"tuned without the noise (ref_order {order}, the TD's acceleration)"),
        (worlds[1][0], quiet, quiet_gains | {"ref_order": 0}, "the same, ref_order 0 (no acceleration fed forward)"),
        (worlds[1][0], quiet, fed, f"the same, ref_order {max(order, 1)}, the pendulum estimate"),
        (worlds[0][0], real, quiet_gains, f"tuned without the noise (ref_order {order}, the TD's acceleration)"),
        (worlds[0][0], real, quiet_gains | {"ref_order": 0}, "the same, ref_order 0"),
        (worlds[0][0], real, fed, f"the same, ref_order {max(order, 1)}, the pendulum estimate"),
        (worlds[0][0], real, _updates(t_pend["params"])["gains"] | {"drogue_accel": "navigation"},
         f"tuned with the pendulum estimate as its source ({chosen(t_pend)})"),
        (worlds[0][0], ca, _updates(t_ca["params"])["gains"] | {"drogue_accel": "navigation"},
         f"tuned with the constant-acceleration estimate (q_j = 1) as its source ({chosen(t_ca)})"),
        (worlds[0][0], real, load_scenario(SHIPPED).model_dump(exclude_unset=True)["controller"]["gains"],
         "the shipped realistic set"),
    ]
    loop_rows = []
    with process_pool(a.workers) as pool:
        for wl, scn, gains, what in variants:
            h = _cells(pool, scn.with_updates(controller={"kind": "bhosm", "gains": gains}), "bhosm", a.eval_runs,
                       a.workers)
            loop_rows.append((wl, what, h))
            print(wl, what, h["ok"], h["median"], h["diverged"], flush=True)

    lines = ["# What the relative navigation's noise takes from BHOSM in case 2: the drogue acceleration fed "
             "forward (`scripts/drogue_acceleration.py`)", "",
             "Generated; do not edit by hand. Case2-moderate-real, BHOSM; \"the realistic world\" is the scenario as "
             f"shipped, \"{NOISELESS}\" the same with the relative navigation's white noise set to 0 (its bias, "
             "latency and 25 Hz rate as cited; the navigation filter then assumes its 1 cm noise floor). The "
             "module docstring of the script says why and how.", "",
             "## 1. The drogue acceleration estimate, open loop", "",
             f"The shipped realistic BHOSM set (ref_order 0: no estimate is fed forward, so the flight does not "
             f"depend on it) over turbulence seeds {DIAG_SEED0}-{DIAG_SEED0 + a.diag_runs - 1}; each estimate against "
             "the true drogue acceleration over the metrics window (30-100 s), medians over the runs: the truth's "
             f"rms, the estimate's rms error, the delay (0-{MAX_LAG_S:g} s) at which it best matches the truth, and "
             "its rms error at that delay. The TD's estimate is of the eq-12 command (the drogue less the low-"
             "passed probe arm), whose acceleration is the drogue's but for the arm's slow part.", "",
             "| world | estimate | runs | y: truth rms (m/s^2) | y: error rms | y: best delay (s) | y: error there "
             "| z: truth rms | z: error rms | z: best delay (s) | z: error there |",
             "|---|---|---|---|---|---|---|---|---|---|---|"]
    for label, what, n, med in est_rows:
        lines.append(f"| {label} | {what} | {n} | " + " | ".join(
            f"{med[ax][0]:.3f} | {med[ax][1]:.3f} | {med[ax][2]:.2f} | {med[ax][3]:.3f}" for ax in ("y", "z")) + " |")
    lines += ["", "## 2. Closed loop", "",
              f"Held-out runs 0..{a.eval_runs - 1} of campaign seed {EVAL_SEED} (success: R <= {R0} m over the metrics "
              "window, no divergence, Wilson 95 %; a diverged run counts as infinite R_max). The tunings: "
              f"Optuna CMA-ES, {a.budget} trials, training runs 0..{a.train_runs - 1} of campaign seed {TRAIN_SEED}, "
              "case 2 alone, no calm term, from the scenario's gains (docs/LIMITS-RETUNED.md's protocol).", "",
              "| world flown | BHOSM gains | success | median R_max (m) | diverged |", "|---|---|---|---|---|"]
    for wl, what, h in loop_rows:
        lo, hi = h["wilson"]
        lines.append(f"| {wl} | {what} | {h['ok']}/{h['n']} [{lo:.3f}, {hi:.3f}] | {h['median']:.3f} | "
                     f"{h['diverged']} |")
    lines += ["", "The tuned gains:", ""]
    for what, t in (("tuned without the noise", t_quiet), ("tuned with the pendulum estimate", t_pend),
                    ("tuned with the constant-acceleration estimate", t_ca)):
        lines.append(f"- {what}: training J {t['start']['J']:.4f} -> {t['objective']['J']:.4f}; "
                     f"{gains_text(t['params'])}")
    lines += ["", f"This call took {time.perf_counter() - t0:.0f} s on {a.workers} processes.", ""]
    emit(lines, "DROGUE-ACCELERATION.md", a.write)


if __name__ == "__main__":
    main()
