"""What limits BHOSM in case 2 of the realistic world, with the gains retuned (issue 10): the
fair tuning protocol run again on case2-moderate-real alone, in the realistic world and with one
part of it made ideal (the sensors, the actuators), then each tuned set judged on held-out runs;
and LQR (the baseline that led the realistic world with the sets tuned before the rudder was
counted), tuned the same way with the sensors as cited and ideal,
to tell what the sensors cost each.

    PYTHONPATH=src python scripts/limits_retuned.py [--budget 120] [--train-runs 40] \\
        [--eval-runs 200] [--workers 2] [--write] [--retune]

docs/REALISTIC-LIMITS.md makes one part ideal under the shipped realistic set, whose gains were
tuned for the whole realistic world; a part made ideal there may help little only because those
gains were chosen for it. Here each world gets its own gains by the same procedure as the shipped
sets (aardock.tuning: Optuna CMA-ES, the same budget and objective but for its calm-air term,
training runs 0..n-1 of campaign seed 1000), trained on case 2 alone (the shipped sets pool case 1
with it and weigh calm air), without the validation step; each set is then flown on runs 0..m-1
of campaign seed 2027, disjoint from the
training, validation (1001) and evaluation (2026) draws. A row with an ideal part is *not* a
realistic result. Each tuning (about 4-5 min on 2 cores) is kept under build/limits_retuned/ and
reused by the next call with the same budget and runs, scenario, free gains and package version
(aardock.tuning.tuning_key; --retune: tune again). --write puts the
table into docs/LIMITS-RETUNED.md (generated).
"""

from __future__ import annotations

import argparse
import json
import re
import time
from pathlib import Path

from _docs import emit  # scripts/_docs.py (the script's folder is on sys.path)
from realistic_limits import IDEAL_SENSOR, VARIANTS  # the same ideal sensor and parts as that document's rows
from tune_all import TRAIN_SEED, check_held_out, gains_text

CASE = "case2-moderate-real"
SHIPPED = "case2-moderate-real-bhosm-tuned"
EVAL_SEED = 2027
R0 = 0.3
SMOOTHER = "the realistic world, a smoother drogue estimate (navigation filter drogue acceleration density x0.1)"
# (label, scenario updates); a sensor made ideal as in docs/REALISTIC-LIMITS.md (air data, which
# only the speed loop reads, is left out to save a tuning)
WORLDS = (
    ("the realistic world", {}),
    ("ideal sensors (servo actuators as cited)", {"sensors": {"model": "ideal"}}),
    ("ideal actuators (sensors as cited)", {"actuators": {"model": "ideal"}}),
    ("ideal INS velocity (the rest as cited)", {"sensors": {"ins_velocity": IDEAL_SENSOR}}),
    ("ideal INS position", {"sensors": {"ins_position": IDEAL_SENSOR}}),
    ("ideal relative navigation", {"sensors": {"relative_navigation": IDEAL_SENSOR | {"noise_per_m": 0.0}}}),
    # which part of the relative navigation (docs/REALISTIC-LIMITS.md's rows of the same name)
    *((f"{label} (the rest as cited)", dict(VARIANTS)[label]) for label in (
        "relative navigation without noise", "relative navigation without bias",
        "relative navigation without latency, every step")),
    ("ideal attitude and IMU rates", {"sensors": {"attitude": {k: v for k, v in IDEAL_SENSOR.items() if k != "lag_s"},
                                                  "imu_rates": IDEAL_SENSOR}}),
    # a design, not an ideal part (the last row, realistic): can filtering the drogue measurement's
    # noise buy back what its absence is worth?
    (SMOOTHER, {"navigation": {"drogue_accel_psd": 0.1}}),
)
# the baseline that led the realistic world before the rudder was counted, tuned the same way
# in the first two worlds: what the sensors cost it beside what they cost BHOSM
BASELINE = "lqr"
BASELINE_WORLDS = WORLDS[:2]
CACHE = Path(__file__).resolve().parents[1] / "build" / "limits_retuned"


def _held_out(pool, scn, runs: int, workers: int, controller: str = "bhosm") -> dict:
    """Success (with its Wilson interval), R_max median and p95, diverged count and the tuning
    objective's parts of the controller flown in scn on runs 0..runs-1 of EVAL_SEED."""
    import numpy as np

    from aardock.campaign import wilson_interval
    from aardock.tuning import _evaluate, objective_value

    # the tuning's own evaluation: campaign rows of runs 0..runs-1, split over the pool
    rows = _evaluate(pool, scn, controller, {}, EVAL_SEED, runs, None, workers)
    o = objective_value(rows, scn.timing.duration_s - scn.timing.metrics_start_s, R0, scn.timing.duration_s)
    ok = round(o["success_rate"] * len(rows))
    # a diverged run, or a failed one (an exception; the objective charges it as a divergence)
    R = np.array([np.inf if r["diverged"] or r["status"] == "failed" else r["R_max_m"] for r in rows])
    return {"ok": ok, "n": len(rows), "wilson": wilson_interval(ok, len(rows)), "median": float(np.median(R)),
            "p95": float(np.percentile(R, 95)), "diverged": int(np.sum(np.isinf(R))), **o}


def main():
    from aardock.io.scenario import load_scenario
    from aardock.parallel import process_pool
    from aardock.tuning import _updates, tune, tuning_key

    ap = argparse.ArgumentParser()
    ap.add_argument("--budget", type=int, default=120)
    ap.add_argument("--train-runs", type=int, default=40)
    ap.add_argument("--eval-runs", type=int, default=200)
    ap.add_argument("--workers", type=int, default=2)
    ap.add_argument("--write", action="store_true")
    ap.add_argument("--retune", action="store_true",
                    help="tune every world again instead of reusing build/limits_retuned/ (same budget and runs)")
    a = ap.parse_args()
    check_held_out(a, EVAL_SEED, a.eval_runs)
    t0 = time.perf_counter()
    shipped = load_scenario(SHIPPED).model_dump(exclude_unset=True)["controller"]
    reused = 0

    def tuned_in(controller, label, upd):
        nonlocal reused
        world = load_scenario(CASE).with_updates(**upd) if upd else load_scenario(CASE)
        world = world.with_updates(controller={"kind": controller})
        # a tuning is deterministic in its budget, runs, seeds and key: kept, it is reused unless --retune
        stem = re.sub(r'[^a-z0-9]+', '-', label.lower()).strip('-')
        prefix = "" if controller == "bhosm" else f"{controller}-"
        cached = CACHE / f"{prefix}{stem}-b{a.budget}-t{a.train_runs}.json"
        key = tuning_key([world], controller)
        tuned = json.loads(cached.read_text()) if cached.is_file() and not a.retune else {}
        if tuned.get("key") == key:
            reused += 1
        else:
            tuned = tune(world, controller, a.budget, train_runs=a.train_runs, train_seed=TRAIN_SEED,
                         workers=a.workers, progress=False)
            tuned = {"key": key, **{k: tuned[k] for k in ("params", "start", "objective")}}
            CACHE.mkdir(parents=True, exist_ok=True)
            cached.write_text(json.dumps(tuned))
        print(f"{controller}, {label}: J {tuned['start']['J']:.4f} -> {tuned['objective']['J']:.4f} "
              f"({time.perf_counter() - t0:.0f} s)", flush=True)
        return world, tuned

    rows, base_rows = [], []
    for label, upd in WORLDS:
        world, tuned = tuned_in("bhosm", label, upd)
        with process_pool(a.workers) as pool:
            own = _held_out(pool, world.with_updates(controller={"kind": "bhosm", **_updates(tuned["params"])}),
                            a.eval_runs, a.workers)
            ship = _held_out(pool, world.with_updates(controller=shipped), a.eval_runs, a.workers)
        rows.append((label, tuned, own, ship))
    for label, upd in BASELINE_WORLDS:
        world, tuned = tuned_in(BASELINE, label, upd)
        with process_pool(a.workers) as pool:
            own = _held_out(pool, world.with_updates(controller={"kind": BASELINE, **_updates(tuned["params"])}),
                            a.eval_runs, a.workers, BASELINE)
        base_rows.append((label, tuned, own))

    def cells(h):
        lo, hi = h["wilson"]
        return (f"{h['ok']}/{h['n']} [{lo:.3f}, {hi:.3f}] | {h['median']:.3f} | {h['p95']:.3f} | {h['diverged']} | "
                f"{h['mean_surface_rate_radps']:.3f}")

    lines = ["# What limits BHOSM in case 2, with the gains retuned (`scripts/limits_retuned.py`)", "",
             "Generated; do not edit by hand. BHOSM in `" + CASE + "` (moderate turbulence at the paper's "
             "sigma), tuned again by the fair protocol (aardock.tuning; Optuna CMA-ES, sampler seed 0, "
             f"{a.budget} trials, training runs 0..{a.train_runs - 1} of campaign seed {TRAIN_SEED}, the "
             "objective J without its calm-air term: this study asks what limits docking in case 2, and the "
             "calm term trades docking for calm-air activity) on case 2 alone, with no validation step, in "
             "the realistic world and with one of "
             "its parts made ideal; each tuned set flown on the held-out runs "
             f"0..{a.eval_runs - 1} of campaign seed {EVAL_SEED}, and beside it the shipped realistic set "
             f"(`{SHIPPED}`, tuned on both realistic cases with the calm-air term) on the same runs in the "
             "same world. Only the "
             "first and the last row are the realistic world (the last with a smoother drogue estimate of "
             "the navigation filter, shared by every controller: a design, not an ideal part); the others say "
             "what the ideal part would be worth to a controller tuned for it. Success: R <= 0.3 m over the "
             "metrics window, no divergence (Wilson "
             "95 %); a diverged run counts as infinite R_max; surface rate: the mean aileron + elevator + "
             "rudder total variation per second over the window, the objective's activity term. The target asked "
             "of BHOSM in the realistic world is 90 %.", "",
             "| world | training J, start -> tuned | retuned: success | median R_max (m) | p95 R_max (m) | "
             "diverged | surface rate (rad/s) | shipped set: success | median R_max (m) | p95 R_max (m) | "
             "diverged | surface rate (rad/s) |",
             "|---|---|---|---|---|---|---|---|---|---|---|---|"]
    for label, tuned, own, ship in rows:
        lines.append(f"| {label} | {tuned['start']['J']:.4f} -> {tuned['objective']['J']:.4f} | {cells(own)} | "
                     f"{cells(ship)} |")
    lines += ["", "The retuned gains (the shipped set's are in its file):", ""]
    for label, tuned, _, _ in rows:
        lines.append(f"- {label}: {gains_text(tuned['params'])}")
    B = BASELINE.upper()
    lines += ["", f"## What the sensors cost BHOSM and {B}", "",
              f"{B}, the baseline that led the realistic world before the objective counted the rudder, tuned by the "
              "same procedure (the same budget, training runs and objective, case 2 alone, from its scenario's "
              "gains) in the realistic world and with every sensor ideal, and flown on the same held-out runs. "
              "BHOSM's rows are those above. A controller that loses more between the two rows is the one the "
              "cited sensors limit more.", "",
              "| world | BHOSM retuned: success | median R_max (m) | surface rate (rad/s) | "
              f"{B} retuned: success | median R_max (m) | surface rate (rad/s) |", "|---|---|---|---|---|---|---|"]

    def short(h):
        lo, hi = h["wilson"]
        return f"{h['ok']}/{h['n']} [{lo:.3f}, {hi:.3f}] | {h['median']:.3f} | {h['mean_surface_rate_radps']:.3f}"

    own_of = {label: own for label, _, own, _ in rows}
    for label, _, own in base_rows:
        lines.append(f"| {label} | {short(own_of[label])} | {short(own)} |")
    lines += ["", f"The retuned {B} gains:", ""]
    for label, tuned, _ in base_rows:
        lines.append(f"- {label}: {gains_text(tuned['params'])}")
    n_tunings = len(WORLDS) + len(BASELINE_WORLDS)
    lines += ["", f"{n_tunings} tunings ({reused} of them reused from build/limits_retuned/) and "
              f"{(2 * len(WORLDS) + len(BASELINE_WORLDS)) * a.eval_runs} held-out runs; this call took "
              f"{time.perf_counter() - t0:.0f} s on {a.workers} processes.", ""]
    emit(lines, "LIMITS-RETUNED.md", a.write)


if __name__ == "__main__":
    main()
