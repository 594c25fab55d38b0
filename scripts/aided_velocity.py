"""The accelerometer-aided velocity of the realistic world against the INS velocity as measured
(issue 10): does the aiding lower the calm-air aileron, and does it need its own gains?

    PYTHONPATH=src python scripts/aided_velocity.py [--budget 120] [--train-runs 40] \\
        [--validate-runs 40] [--eval-runs 200] [--calm-runs 10] [--workers 2] [--write] [--retune]

Why: the INS velocity's white noise (0.01 m/s per axis, an assumption of the sensor file)
reaches the course chi = atan2(v_E, v_N), which the flight-path observer differentiates into the
bank command: docs/REALISTIC-LIMITS.md measures that floor. A real receiver's velocity comes
from an inertial unit, whose accelerometers integrate to a smooth velocity; the navigation
filter's aided velocity models that, v^ += dt (C f + g), corrected toward the INS velocity below
the crossover (sensing.navigation). The realistic world flies it (``[navigation]
velocity_crossover_radps`` = 1 rad/s in the ``*-real`` scenarios); this script measures what it
changes against the velocity as the INS measures it (crossover 0, the realistic world before it).

BHOSM and LQR (the method under test and the baseline that led the realistic world before the
rudder was counted) are tuned
for the velocity as measured by the shipped realistic protocol: the two stages of
scripts/tune_all.py (``two_stages``: stage 1 without the calm-air term from the scenario's gains,
stage 2 with it from stage 1's gains; the same budget, training runs 0..n-1 of campaign seed 1000
in case2-moderate-real and case1-light-real, validation on campaign seed 1001, calm air in
still-air-real), every scenario with the aiding off. Those sets and the shipped ones (tuned for
the aided velocity) are flown on runs 0..m-1 of campaign seed 2027 (disjoint from the training,
validation and the REPRODUCTION evaluation, 2026) in the realistic cases and, for calm air, in
still-air-real: the scenario's own run (the one docs/REPRODUCTION.md reports) and runs 0..k-1 of
the same campaign seed (other sensor-noise draws). Each tuning is kept under
build/aided_velocity/ and reused while its tuning key is the same (--retune: tune again).
--write puts the tables into docs/AIDED-VELOCITY.md (generated).
"""

from __future__ import annotations

import argparse
import math
import time
from pathlib import Path

import numpy as np
from _docs import emit  # scripts/_docs.py (the script's folder is on sys.path)
from tune_all import TRAIN_SEED, check_held_out, study_arguments, tuned_set_text, two_stages

ROOT = Path(__file__).resolve().parents[1]
CACHE = ROOT / "build" / "aided_velocity"
SCENARIO = "case2-moderate-real"
ALSO = ("case1-light-real",)
CALM = "still-air-real"
CASES = ("case1-light-real", "case2-moderate-real", "case1-light-mil-real")
CONTROLLERS = ("bhosm", "lqr")
EVAL_SEED = 2027
R0 = 0.3


def _as_measured(name: str):
    """The realistic scenario ``name`` with the CG velocity as the INS measures it (not aided)."""
    from aardock.io.scenario import load_scenario

    scn = load_scenario(name)
    return scn.with_updates(name=f"{name}-ins-velocity", navigation={"velocity_crossover_radps": 0.0})


def _cells(pool, scn, controller, runs, workers):
    """Success [Wilson], median and p95 R_max, diverged count of runs 0..runs-1 of EVAL_SEED, and
    the medians over them of the rms aileron and rudder rates (deg/s)."""
    from aardock.campaign import wilson_interval
    from aardock.tuning import _evaluate

    rows = _evaluate(pool, scn, controller, {}, EVAL_SEED, runs, None, workers)
    ok = sum((not r["diverged"]) and r["status"] == "completed" and r["time_outside_R0_s"] == 0 for r in rows)
    R = np.array([np.inf if r["diverged"] or r["status"] == "failed" else r["R_max_m"] for r in rows])
    return {"ok": ok, "n": len(rows), "wilson": wilson_interval(ok, len(rows)), "median": float(np.median(R)),
            "p95": float(np.percentile(R, 95)), "diverged": int(np.sum(np.isinf(R))),
            **{f"rms_{s}_rate_dps": float(np.nanmedian([r[f"rms_{s}_rate_dps"] for r in rows]))
               for s in ("aileron", "rudder")}}


def _calm(pool, scn, controller, runs, workers):
    """The calm-air aileron peak to peak over the metrics window (deg): the scenario's own run and
    the mean and largest of runs 0..runs-1 of EVAL_SEED (a diverged run: infinite)."""
    from aardock.io.results import metrics_of
    from aardock.sim import simulate
    from aardock.tuning import _evaluate

    def pp(m):
        return math.inf if m["diverged"] or m.get("aileron_pp_deg") is None else float(m["aileron_pp_deg"])

    own = pp(metrics_of(simulate(scn, controller, log=False)))
    rows = _evaluate(pool, scn, controller, {}, EVAL_SEED, runs, None, workers)
    many = [math.inf if r["diverged"] or r["status"] != "completed" else float(r["aileron_pp_deg"]) for r in rows]
    return own, float(np.mean(many)), float(np.max(many))


def main():
    from aardock.io.scenario import load_scenario
    from aardock.parallel import process_pool
    from aardock.tuning import VALIDATION_SEED_OFFSET, _updates

    ap = argparse.ArgumentParser()
    study_arguments(ap)
    ap.add_argument("--calm-runs", type=int, default=10)
    a = ap.parse_args()
    check_held_out(a, EVAL_SEED, max(a.eval_runs, a.calm_runs))
    t0 = time.perf_counter()
    kw = dict(train_runs=a.train_runs, train_seed=TRAIN_SEED, workers=a.workers, progress=False,
              also_train_on=[_as_measured(n) for n in ALSO], validate_runs=a.validate_runs, validate_top=a.validate_top)
    results, tuned_sets = {}, {}
    for c in CONTROLLERS:
        cached = CACHE / f"{c}-stage1-b{a.budget}-t{a.train_runs}-v{a.validate_runs}-{a.validate_top}.json"
        first, r = two_stages(_as_measured(SCENARIO), c, a.budget, _as_measured(CALM), kw, cached, a.retune)
        print(f"{c}: stage 1 J {first['start']['J']:.4f} -> {first['objective']['J']:.4f}; stage 2 J "
              f"{r['start']['J']:.4f} -> {r['objective']['J']:.4f} ({time.perf_counter() - t0:.0f} s)", flush=True)
        tuned_sets[c] = (r, {"kind": c, **_updates(r["params"])})
        shipped = load_scenario(f"{SCENARIO}-{c}-tuned").model_dump(exclude_unset=True)["controller"]
        variants = (("shipped set, aided velocity (the realistic world)", shipped, True),
                    ("shipped set, INS velocity as measured", shipped, False),
                    ("tuned for the INS velocity as measured", tuned_sets[c][1], False))
        with process_pool(a.workers) as pool:
            for label, ctrl, aided in variants:
                def world(n, ctrl=ctrl, aided=aided):
                    return (load_scenario(n) if aided else _as_measured(n)).with_updates(controller=ctrl)
                cells = {case: _cells(pool, world(case), c, a.eval_runs, a.workers) for case in CASES}
                calm = _calm(pool, world(CALM), c, a.calm_runs, a.workers)
                results[(c, label)] = (cells, calm)
                print(c, label, {k: v["ok"] for k, v in cells.items()}, calm, flush=True)

    def cell(h):
        lo, hi = h["wilson"]
        return f"{h['ok']}/{h['n']} [{lo:.3f}, {hi:.3f}] | {h['median']:.3f} | {h['diverged']}"

    kv = load_scenario(SCENARIO).navigation.velocity_crossover_radps
    lines = ["# The aided velocity against the INS velocity as measured (`scripts/aided_velocity.py`)", "",
             "Generated; do not edit by hand. The realistic world flies the navigation filter's "
             f"accelerometer-aided CG velocity (crossover {kv:g} rad/s; the IMU's accelerometers as the sensor "
             "file cites them: 25 micro-g bias, 50 Hz, an assumed 100 micro-g white noise). Here it is "
             "compared with the CG velocity as the INS measures it (crossover 0, the realistic world before "
             "the aiding). BHOSM and LQR (the method under test and the baseline that led the realistic "
             "world before the rudder was counted): "
             "the shipped sets (tuned for the aided velocity), the same sets with the velocity as "
             "measured, and sets tuned for the velocity as measured by the shipped realistic protocol "
             f"(scripts/tune_all.py's two stages: Optuna CMA-ES, {a.budget} trials each, training runs "
             f"0..{a.train_runs - 1} of campaign seed {TRAIN_SEED} in {SCENARIO} and {', '.join(ALSO)}, the "
             f"{a.validate_top} best trials flown on runs 0..{a.validate_runs - 1} of seed "
             f"{TRAIN_SEED + VALIDATION_SEED_OFFSET}, stage 2 with the calm-air term on {CALM}, every scenario "
             "with the velocity as measured). Only the first row of each controller is a result of the "
             "realistic world as shipped. Held-out: runs "
             f"0..{a.eval_runs - 1} of campaign seed {EVAL_SEED} per case (success: R <= {R0} m over the "
             "metrics window, no divergence, Wilson 95 %; a diverged run counts as infinite R_max). Calm air: "
             f"the aileron's peak to peak over the metrics window (30-100 s) of `{CALM}`'s own run (the run "
             f"docs/REPRODUCTION.md reports) and the mean and largest over runs 0..{a.calm_runs - 1} of seed "
             f"{EVAL_SEED} (other sensor-noise draws). The target asked of BHOSM: 0.5 deg.", "",
             "| controller | gains, velocity | " + " | ".join(f"{c} success | median R_max (m) | diverged"
                                                      for c in CASES)
             + " | calm p-p, own run (deg) | calm p-p, mean (deg) | calm p-p, largest (deg) |",
             "|---|---|" + "---|---|---|" * len(CASES) + "---|---|---|"]
    for (c, label), (cells, calm) in results.items():
        lines.append(f"| {c.upper()} | {label} | " + " | ".join(cell(cells[k]) for k in CASES)
                     + " | " + " | ".join(f"{v:.2f}" for v in calm) + " |")
    lines += ["", "The sets tuned for the INS velocity as measured (training J and calm-air figure of the chosen "
              "trial; the shipped sets' are in their files):", ""]
    for c, (r, _) in tuned_sets.items():
        lines.append(f"- {c.upper()}: {tuned_set_text(r)}")
    lines += ["", f"This call took {time.perf_counter() - t0:.0f} s on {a.workers} processes.", ""]
    emit(lines, "AIDED-VELOCITY.md", a.write)


if __name__ == "__main__":
    main()
