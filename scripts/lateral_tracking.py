"""How the controllers follow the drogue sideways, and sideslip pointing for BHOSM (issue 10).

    PYTHONPATH=src python scripts/lateral_tracking.py [--budget 120] [--train-runs 40] \\
        [--validate-runs 40] [--eval-runs 200] [--diag-runs 100] [--workers 2] [--write] [--retune]

Why: in case2-moderate-real the realistic BHOSM misses the drogue sideways (docs/REALISTIC-LIMITS.md:
the drogue's lateral acceleration is twice the receiver's), while LQR, tuned before the
objective counted the rudder, docked most runs. The first
section measures, for each shipped realistic set (turbulence seeds 6000.., full logs), where the
largest miss lies (lateral or vertical), how far and how late the probe follows the drogue's
lateral motion (the ratio of their standard deviations; the lag of the peak of their cross-
correlation) and how each controller produces it: bank (the CG's lateral acceleration,
g tan mu) or sideslip (the nose yawed at a fixed course swings the probe, 7.5 m ahead of the CG,
sideways at once).

The second section tries the second path in BHOSM: ``Gains.sideslip_pointing`` (a departure
from the paper, whose beta_k* is 0; ``control.cascade.sideslip_pointing``). BHOSM with it on is
tuned by the shipped realistic protocol (scripts/tune_all.py's two stages from the scenario's
gains, the same budget, training and validation runs and calm-air term; the pointing weight
one more free gain, started at 0.3) and flown beside the shipped set on the held-out runs
0..m-1 of campaign seed 2027 (disjoint from training, validation and the REPRODUCTION
evaluation, 2026), paired run by run (sign test on R_max). The tuning is kept under
build/lateral_tracking/ and reused while its key is the same (--retune: tune again). --write puts
the tables into docs/LATERAL-TRACKING.md (generated). Every row is the realistic world.
"""

from __future__ import annotations

import argparse
import json
import math
import time
from pathlib import Path

import numpy as np
from _docs import emit  # scripts/_docs.py (the script's folder is on sys.path)
from ablate_departures import sign_test_p
from tune_all import TRAIN_SEED, check_held_out, study_arguments, tuned_set_text, two_stages

ROOT = Path(__file__).resolve().parents[1]
CACHE = ROOT / "build" / "lateral_tracking"
SCENARIO = "case2-moderate-real"
ALSO = ("case1-light-real",)
CALM = "still-air-real"
CASES = ("case1-light-real", "case2-moderate-real", "case1-light-mil-real")
DIAG_CASES = ("case1-light-real", "case2-moderate-real")
CONTROLLERS = ("bhosm", "flc", "lqr", "adrc")
DIAG_SEED0 = 6000
EVAL_SEED = 2027
POINTING_START = 0.3
R0 = 0.3
MAX_LAG_S = 3.0


def _shipped(c: str) -> dict:
    from aardock.io.scenario import load_scenario

    return load_scenario(f"{SCENARIO}-{c}-tuned").model_dump(exclude_unset=True)["controller"]


def lateral_following(t, drogue_y, probe_y, window_start_s):
    """(ratio, lag_s) of the probe's lateral motion to the drogue's over t >= window_start_s:
    ratio = std(probe) / std(drogue); lag = the delay (0 .. MAX_LAG_S) at which the cross-
    correlation of the probe's motion with the drogue's, delayed, peaks."""
    w = t >= window_start_s
    d = drogue_y[w] - drogue_y[w].mean()
    p = probe_y[w] - probe_y[w].mean()
    dt = float(t[1] - t[0])
    lags = np.arange(0, int(round(MAX_LAG_S / dt)) + 1)
    cc = np.array([np.dot(d[: len(d) - k], p[k:]) for k in lags])
    return float(np.std(p) / np.std(d)), float(lags[int(np.argmax(cc))] * dt)


def _diag_job(args):
    """One logged run of a shipped set: where its largest miss is and how it follows sideways."""
    c, ctrl, case, seed = args
    import aardock
    from aardock.io.scenario import load_scenario

    scn = load_scenario(case).with_updates(controller=ctrl, flows={"seed": seed})
    ds = aardock.simulate(scn, c)
    if ds.attrs.get("diverged"):
        return c, case, None
    t = ds["time"].values
    t0 = scn.timing.metrics_start_s
    w = t >= t0
    ey, ez = ds["e_y"].values[w], ds["e_z"].values[w]
    k = int(np.argmax(np.hypot(ey, ez)))
    ratio, lag = lateral_following(t, ds["drogue_east"].values, ds["probe_east"].values, t0)

    def rms_deg(v):
        x = ds[v].values[w]
        return math.degrees(float(np.sqrt(np.mean((x - x.mean()) ** 2))))

    return c, case, {"lat_at_max": abs(float(ey[k])), "vert_at_max": abs(float(ez[k])),
                     "rms_lat": float(np.sqrt(np.mean(ey ** 2))), "rms_vert": float(np.sqrt(np.mean(ez ** 2))),
                     "ratio": ratio, "lag": lag, "beta": rms_deg("beta_k"), "rudder": rms_deg("rudder"),
                     "mu": rms_deg("mu"), "aileron": rms_deg("aileron")}


def _with_pointing(ctrl: dict, k: float) -> dict:
    """A controller section with its sideslip-pointing weight set to k (the rest unchanged)."""
    out = json.loads(json.dumps(ctrl))
    out.setdefault("gains", {})["sideslip_pointing"] = k
    return out


def _eval(pool, scn, c, runs, workers):
    """R_max per run (inf: diverged or failed) and the success count over runs 0..runs-1 of
    EVAL_SEED."""
    from aardock.tuning import _evaluate

    rows = _evaluate(pool, scn, c, {}, EVAL_SEED, runs, None, workers)
    ok = np.array([(not r["diverged"]) and r["status"] == "completed" and r["time_outside_R0_s"] == 0 for r in rows])
    R = np.array([np.inf if r["diverged"] or r["status"] == "failed" else r["R_max_m"] for r in rows])
    return R, ok


def _calm_pp(scn, c):
    from aardock.io.results import metrics_of
    from aardock.sim import simulate

    m = metrics_of(simulate(scn, c, log=False))
    return math.inf if m["diverged"] else float(m["aileron_pp_deg"])


def main():
    from aardock.campaign import wilson_interval
    from aardock.io.scenario import load_scenario
    from aardock.parallel import process_pool
    from aardock.tuning import VALIDATION_SEED_OFFSET, _updates, tuning_key

    ap = argparse.ArgumentParser()
    study_arguments(ap)
    ap.add_argument("--diag-runs", type=int, default=100)
    a = ap.parse_args()
    check_held_out(a, EVAL_SEED, a.eval_runs)
    t0 = time.perf_counter()

    # ---- 1. how each shipped set follows the drogue sideways ---------------------------------
    jobs = [(c, _shipped(c), case, DIAG_SEED0 + i) for c in CONTROLLERS for case in DIAG_CASES
            for i in range(a.diag_runs)]
    diag: dict = {}
    with process_pool(a.workers) as pool:
        for c, case, d in pool.map(_diag_job, jobs, chunksize=8):
            diag.setdefault((c, case), []).append(d)
    print(f"diagnostics done ({time.perf_counter() - t0:.0f} s)", flush=True)

    # ---- 2. sideslip pointing for BHOSM, tuned by the shipped protocol ------------------------
    def pointing(name):
        scn = load_scenario(name)
        return scn.with_updates(name=f"{name}-pointing", controller={"gains": {"sideslip_pointing": POINTING_START}})

    kw = dict(train_runs=a.train_runs, train_seed=TRAIN_SEED, workers=a.workers, progress=False,
              also_train_on=[pointing(n) for n in ALSO], validate_runs=a.validate_runs, validate_top=a.validate_top)
    tag = f"b{a.budget}-t{a.train_runs}-v{a.validate_runs}-{a.validate_top}"
    cached, cached2 = CACHE / f"bhosm-stage1-{tag}.json", CACHE / f"bhosm-stage2-{tag}.json"
    key = tuning_key([pointing(SCENARIO), *kw["also_train_on"]], "bhosm")
    kept = json.loads(cached2.read_text()) if cached2.is_file() and not a.retune else {}
    if kept.get("key") == key and cached.is_file():  # stage 2 is deterministic in stage 1's result
        first, r = json.loads(cached.read_text()), kept["result"]
    else:
        first, r = two_stages(pointing(SCENARIO), "bhosm", a.budget, pointing(CALM), kw, cached, a.retune)
        cached2.write_text(json.dumps({"key": key, "result": {k: r[k] for k in ("params", "objective", "validation")}}))
    print(f"bhosm with pointing: stage 1 J {first['start']['J']:.4f} -> {first['objective']['J']:.4f}; stage 2 J "
          f"{r['start']['J']:.4f} -> {r['objective']['J']:.4f} ({time.perf_counter() - t0:.0f} s)", flush=True)
    tuned = {"kind": "bhosm", **_updates(r["params"])}
    k_tuned = float(r["params"]["gains.sideslip_pointing"])
    shipped = _shipped("bhosm")
    sets = (("shipped (no pointing, the paper's beta_k* = 0)", shipped),
            ("tuned with sideslip pointing", tuned),
            # the pointing alone: each set's other gains with the other's pointing weight
            (f"shipped, pointing weight {k_tuned:.4g} added", _with_pointing(shipped, k_tuned)),
            ("tuned with pointing, pointing weight 0", _with_pointing(tuned, 0.0)))
    ev: dict = {}
    with process_pool(a.workers) as pool:
        for label, ctrl in sets:
            for case in CASES:
                ev[(label, case)] = _eval(pool, load_scenario(case).with_updates(controller=ctrl), "bhosm",
                                          a.eval_runs, a.workers)
            ev[(label, "calm")] = _calm_pp(load_scenario(CALM).with_updates(controller=ctrl), "bhosm")
            print(label, {case: int(ev[(label, case)][1].sum()) for case in CASES}, ev[(label, "calm")], flush=True)

    # ---- the document --------------------------------------------------------------------------
    def med(c, case, key):
        vals = [d[key] for d in diag[(c, case)] if d is not None]
        return float(np.median(vals)) if vals else math.nan

    lines = ["# How the controllers follow the drogue sideways (`scripts/lateral_tracking.py`)", "",
             "Generated; do not edit by hand. Realistic world only. Section 1: each shipped realistic set "
             f"(`{SCENARIO}-<controller>-tuned`) over turbulence seeds {DIAG_SEED0}..{DIAG_SEED0 + a.diag_runs - 1} "
             "(full logs; medians over the runs that did not diverge), over the metrics window: the lateral "
             "and the vertical miss at the moment of the largest R, their rms, how far the probe follows the "
             "drogue's lateral (NED east) motion (std of the probe's over std of the drogue's) and how late "
             f"(the delay, 0 to {MAX_LAG_S:g} s, at which their cross-correlation peaks), and the rms (about "
             "the mean) of the path sideslip beta_k, the rudder, the bank mu and the aileron. A probe that "
             "follows late can miss by more than the drogue moves: its error then exceeds the drogue's own "
             "motion.", "",
             "| controller | case | diverged | lateral miss at R_max (m) | vertical miss at R_max (m) "
             "| rms lateral (m) | rms vertical (m) | probe/drogue lateral std | lag (s) | rms beta_k (deg) "
             "| rms rudder (deg) | rms bank (deg) | rms aileron (deg) |",
             "|---|---|---|---|---|---|---|---|---|---|---|---|---|"]
    for c in CONTROLLERS:
        for case in DIAG_CASES:
            nd = sum(d is None for d in diag[(c, case)])
            lines.append(f"| {c.upper()} | {case} | {nd} | " + " | ".join(
                f"{med(c, case, k):.{p}f}" for k, p in (("lat_at_max", 3), ("vert_at_max", 3), ("rms_lat", 3),
                                                        ("rms_vert", 3), ("ratio", 2), ("lag", 2), ("beta", 2),
                                                        ("rudder", 2), ("mu", 2), ("aileron", 2))) + " |")
    lp = load_scenario(SCENARIO).controller.gains.sideslip_pointing_max_deg
    lines += ["", "## Sideslip pointing for BHOSM (a departure from the paper, measured)", "",
              "BHOSM's beta_k* = 0 in the paper; with `sideslip_pointing` = k it is sat(k e_py / l, "
              f"{lp:g} deg) (e_py the probe's lateral error, l = the probe's 7.5 m ahead of the CG; "
              "`control.cascade.sideslip_pointing`). Tuned by the shipped realistic protocol "
              f"(scripts/tune_all.py's two stages from the `{SCENARIO}` gains, Optuna CMA-ES, {a.budget} "
              f"trials each, training runs 0..{a.train_runs - 1} of campaign seed {TRAIN_SEED} in {SCENARIO} "
              f"and {', '.join(ALSO)}, the {a.validate_top} best trials flown on runs 0..{a.validate_runs - 1} "
              f"of seed {TRAIN_SEED + VALIDATION_SEED_OFFSET}, stage 2 with the calm-air term on {CALM}; "
              f"k free in [0, 1], started at {POINTING_START:g}), and flown beside the shipped set on runs "
              f"0..{a.eval_runs - 1} of campaign seed {EVAL_SEED} (success: R <= {R0} m over the metrics "
              "window, no divergence, Wilson 95 %; a diverged run counts as infinite R_max). The last two rows "
              "part the pointing from the retuning: each set's other gains with the other's pointing weight. "
              "Calm air: the aileron's peak to peak over 30-100 s of "
              f"`{CALM}`'s own run (the target asked of BHOSM: 0.5 deg).", "",
              "| BHOSM set | " + " | ".join(f"{case} success | median R_max (m) | diverged" for case in CASES)
              + " | calm aileron p-p (deg) |",
              "|---|" + "---|---|---|" * len(CASES) + "---|"]
    for label, _ in sets:
        cells = []
        for case in CASES:
            R, ok = ev[(label, case)]
            lo, hi = wilson_interval(int(ok.sum()), len(ok))
            cells.append(f"{int(ok.sum())}/{len(ok)} [{lo:.3f}, {hi:.3f}] | {np.median(R):.3f} | "
                         f"{int(np.isinf(R).sum())}")
        lines.append(f"| {label} | " + " | ".join(cells) + f" | {ev[(label, 'calm')]:.2f} |")
    lines += ["", "Paired, run by run: where the row's set (with pointing) has the smaller / larger R_max than "
              "the set beside it (without), and the sign test's two-sided p.", "",
              "| with pointing | against, without | case | with pointing better | worse | sign test p |",
              "|---|---|---|---|---|---|"]
    for i, j in ((1, 0), (2, 0), (1, 3)):
        for case in CASES:
            Rs, Rp = ev[(sets[j][0], case)][0], ev[(sets[i][0], case)][0]
            both = ~(np.isinf(Rs) & np.isinf(Rp))
            better, worse = int(np.sum((Rp < Rs) & both)), int(np.sum((Rp > Rs) & both))
            lines.append(f"| {sets[i][0]} | {sets[j][0]} | {case} | {better} | {worse} | "
                         f"{sign_test_p(better, worse):.2g} |")
    lines += ["", f"The tuned set with pointing: {tuned_set_text(r)}. The shipped "
              "set's training and validation J are in its file's header.", "",
              f"This call took {time.perf_counter() - t0:.0f} s on {a.workers} processes.", ""]
    emit(lines, "LATERAL-TRACKING.md", a.write)


if __name__ == "__main__":
    main()
