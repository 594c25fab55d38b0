"""Ablation of each departure from the paper's Table 1 / equations in the shipped paper-world
scenarios (issue 10, item 3): revert one departure at a time to the paper's choice, fly the
same turbulence seeds, and compare success and R_max seed by seed with the shipped set.

    PYTHONPATH=src python scripts/ablate_departures.py [--seeds 100] [--workers 2] [--write]

World: the paper's (idealised) world, scenarios case1-light and case2-moderate, BHOSM and FLC
(both fly the shared cascade, so every departure touches both); and the realistic world
(case1-light-real, case2-moderate-real) for the command filter and the full drogue-rate
feedforward on the tuned BHOSM, and for the tuned choice of the drogue command's source on the
tuned BHOSM, FLC and ADRC (each flies the source its tuning did not choose). Turbulence seeds
5000 .. 5000 + seeds - 1: disjoint from the tuning (campaign seed 1000) and evaluation
(campaign seed 2026) draws, which use campaign-derived seeds. A departure is *kept*
if reverting it makes BHOSM worse in at least one case by a paired sign test on R_max (two-sided p
< 0.05) and not significantly better in the other. One that reverting makes better in turbulence
is still kept, and called "mixed", if reverting it raises BHOSM's calm-air aileron peak to peak or
R_max by a quarter or more (one deterministic calm-air run; with turbulence off both cases fly the
same run, so it is made once, in case1-light); otherwise the table says "not shown to help". No
correction for the number of tests is made: read p values near 0.05 as weak.
--write puts the table into docs/ABLATIONS.md (generated; do not edit by hand).
"""

from __future__ import annotations

import argparse
import math
import pickle
import time
from pathlib import Path
from typing import get_args

import numpy as np
from _docs import emit  # scripts/_docs.py (the script's folder is on sys.path)

from aardock.io.scenario import Gains
from aardock.parallel import process_pool

SEED0 = 5000
CASES = ("case1-light", "case2-moderate")
CALM_CASE = CASES[0]  # with turbulence off the two cases are the same run
CONTROLLERS = ("bhosm", "flc")
R0 = 0.3

# (label, what the paper does, gain updates that revert the departure); a label starting with "+"
# adds back a departure that an earlier run of this ablation removed from the shipped scenarios
DEPARTURES = (
    ("shipped", "all departures as shipped", {}),
    ("eq-12 arm not low-passed", "eq 12 uses R_IB p_bp as is (tau = 1 us ~ no filter)", {"probe_arm_tau_s": 1e-6}),
    ("eq-12 arm held (tau = 0)", "R_IB p_bp held at its value at the start of the run", {"probe_arm_tau_s": 0.0}),
    ("Gamma2 = 0.008", "Table 1 flight-path observer gain", {"Gamma2": 0.008}),
    ("r1 = 1", "Table 1 drogue-command TD speed", {"r1": 1.0}),
    ("derivatives from TDs", "the paper differentiates inner commands with TDs", {"derivatives": "td"}),
    ("no observer boundary layers", "plain super-twisting observers", {"observer_bw": 0.0}),
    ("no drogue accel/jerk feed-forward", "eq 12 feeds only the drogue position (TD rate)", {"ref_order": 0}),
    ("H3 = 3", "Table 1 attitude gain", {"H3": 3.0}),
    ("observer not substepped", "observers at the controller step", {"observer_substeps": 1}),
)
# realistic world (issue 10 item 3): each cascade controller's tuned set as tuned and with the other
# drogue-command source than its tuning chose; BHOSM's also with the command filter on and with
# the drogue rate fed forward in full
REAL_CASES = ("case1-light-real", "case2-moderate-real")
REAL_TUNED = "case2-moderate-real-{}-tuned"
OTHER_SOURCE = "the other one"
SOURCES = get_args(Gains.model_fields["drogue_rate"].annotation)  # the field's own options
REAL_VARIANTS = (
    ("tuned", {}),
    ("tuned + command filter", {"command_filter": True}),
    ("tuned, the other drogue-command source", {"drogue_rate": OTHER_SOURCE}),
    ("tuned, drogue rate fed forward in full (eq 14, weight 1)", {"drogue_rate_weight": 1.0}),
)
# each earlier departure reverted on the tuned sets, in the realistic world (BHOSM and FLC fly the
# super-twisting observers and the model-based derivatives; ADRC shares only the eq-12 arm)
# (the observers' substeps were removed from the realistic world by this ablation's verdict on the
# sets tuned with them: their row adds them back, as the paper world's base has them)
_REMOVED_IN_REAL = {"observer not substepped": ("+ observers substepped", {"observer_substeps": 10})}
REAL_DEPARTURES = tuple((f"tuned, {_REMOVED_IN_REAL.get(lab, (lab, upd))[0]}", _REMOVED_IN_REAL.get(lab, (lab, upd))[1])
                        for lab, _, upd in DEPARTURES[1:])
_ARM = ("tuned, eq-12 arm not low-passed", "tuned, eq-12 arm held (tau = 0)")
# the drogue-command source is a tuned choice of each cascade controller: each flies the other one
_SOURCE_ONLY = ("tuned", "tuned, the other drogue-command source")
REAL_CONTROLLERS = {"bhosm": REAL_VARIANTS + REAL_DEPARTURES,
                    "flc": tuple(v for v in REAL_VARIANTS if v[0] in _SOURCE_ONLY) + REAL_DEPARTURES,
                    "adrc": tuple(v for v in REAL_VARIANTS if v[0] in _SOURCE_ONLY)
                    + tuple(v for v in REAL_DEPARTURES if v[0] in _ARM)}
REAL_CALM = "still-air-real"  # the calm-air target's scenario


def _real_variant(case: str, kind: str, updates: dict):
    """A realistic scenario flown with the controller's tuned set and the variant's gain updates."""
    from aardock.io.scenario import load_scenario

    tuned = load_scenario(REAL_TUNED.format(kind)).model_dump(exclude_unset=True)["controller"]
    base = load_scenario(case).with_updates(controller=tuned)
    if updates.get("drogue_rate") == OTHER_SOURCE:
        updates = dict(updates, drogue_rate=next(x for x in SOURCES if x != base.controller.gains.drogue_rate))
    return base.with_updates(controller={"gains": updates}) if updates else base


def _job(args):
    case, kind, label, updates, seeds = args
    from aardock.io.results import metrics_of
    from aardock.io.scenario import load_scenario
    from aardock.sim import simulate

    if case in REAL_CASES:
        base = _real_variant(case, kind, updates)
    else:
        base = load_scenario(case)
        base = base.with_updates(controller={"gains": updates}) if updates else base
    out, act = [], []
    window = base.timing.duration_s - base.timing.metrics_start_s
    for i in range(seeds):
        m = metrics_of(simulate(base.with_updates(flows={"seed": SEED0 + i}), kind, log=False))
        r = float(m["R_max_m"]) if not m["diverged"] else math.inf
        out.append(r)
        # mean aileron + elevator surface rate (rad/s), the tuning objective's activity term until
        # it counted the rudder too (kept so, the paper rows being reused; a non-finite one counts 0)
        u = ((m.get("tv_aileron") or 0.0) + (m.get("tv_elevator") or 0.0)) / window
        act.append(u if math.isfinite(u) else 0.0)
    return case, kind, label, np.array(out), np.array(act)


def _calm_job(args):
    """One calm-air run (turbulence off; wake and bow wave on) of each case: R_max [m] and aileron
    peak to peak [deg] over the metrics window, the controller's own activity; REAL_CALM: the
    realistic one, with the tuned set."""
    case, kind, label, updates = args
    from aardock.io.results import metrics_of
    from aardock.io.scenario import load_scenario
    from aardock.sim import simulate

    if case == REAL_CALM:
        base = _real_variant(case, kind, updates)
    else:
        base = load_scenario(case).with_updates(flows={"turbulence": "none"})
        base = base.with_updates(controller={"gains": updates}) if updates else base
    m = metrics_of(simulate(base, kind, log=False))
    r = float(m["R_max_m"]) if not m["diverged"] else math.inf
    return case, kind, label, (r, float(m["aileron_pp_deg"]) if not m["diverged"] else math.inf)


def sign_test_p(wins: int, losses: int) -> float:
    """Two-sided exact sign test (ties dropped)."""
    from scipy.stats import binomtest

    n = wins + losses
    return 1.0 if n == 0 else float(binomtest(wins, n, 0.5).pvalue)


def main():
    from aardock.campaign import wilson_interval

    ap = argparse.ArgumentParser()
    ap.add_argument("--seeds", type=int, default=100)
    ap.add_argument("--workers", type=int, default=2)
    ap.add_argument("--write", action="store_true")
    ap.add_argument("--refresh-realistic", action="store_true",
                    help="rerun only the realistic-world rows, the rest from build/ablations/")
    ap.add_argument("--render-only", action="store_true",
                    help="re-render the tables from the last run's results (build/ablations/)")
    a = ap.parse_args()
    t0 = time.perf_counter()
    jobs = [(c, k, lab, upd, a.seeds) for c in CASES for k in CONTROLLERS for lab, _, upd in DEPARTURES]
    jobs += [(c, k, lab, upd, a.seeds) for k, variants in REAL_CONTROLLERS.items() for c in REAL_CASES
             for lab, upd in variants]
    calm_jobs = [(CALM_CASE, k, lab, upd) for k in CONTROLLERS for lab, _, upd in DEPARTURES]
    real_calm_jobs = [(REAL_CALM, k, lab, upd) for k, variants in REAL_CONTROLLERS.items() for lab, upd in variants]
    calm_jobs += real_calm_jobs
    cache = Path(__file__).resolve().parents[1] / "build" / "ablations" / f"results-{a.seeds}.pkl"
    if a.render_only or a.refresh_realistic:
        if not cache.is_file():
            raise SystemExit(f"no results at {cache}; run without --render-only/--refresh-realistic first")
        saved = pickle.loads(cache.read_bytes())
        res, calm = saved[:2]
        act = saved[2] if len(saved) > 2 else {}  # an older run kept no activity
        real_keys = {(c, k, lab) for c, k, lab, _, _ in jobs if c in REAL_CASES}
        missing = {(c, k, lab) for c, k, lab, _, _ in jobs} - set(res)
        if a.render_only and missing:
            raise SystemExit(f"{len(missing)} rows are not in {cache} (an older run of this script); run with "
                             "--refresh-realistic or without --render-only")
        if a.render_only and real_keys - set(act):
            raise SystemExit(f"{cache} was written before the surface-rate column; run with --refresh-realistic")
        calm = {key: v for key, v in calm.items() if key[0] in (CALM_CASE, REAL_CALM)}
        if a.render_only and {j[:3] for j in real_calm_jobs} - set(calm):
            raise SystemExit(f"{cache} was written before the realistic calm-air column; run with --refresh-realistic")
        if a.refresh_realistic:  # the realistic rows only (after re-tuning or a filter change)
            real = [j for j in jobs if j[0] in REAL_CASES]
            with process_pool(a.workers) as ex:
                for c, k, lab, r, u in ex.map(_job, real):
                    res[(c, k, lab)], act[(c, k, lab)] = r, u
                calm.update({(c, k, lab): r for c, k, lab, r in ex.map(_calm_job, real_calm_jobs)})
            cache.write_bytes(pickle.dumps((res, calm, act)))
    else:
        res, act = {}, {}
        with process_pool(a.workers) as ex:
            for c, k, lab, r, u in ex.map(_job, jobs):
                res[(c, k, lab)], act[(c, k, lab)] = r, u
            calm = {(c, k, lab): r for c, k, lab, r in ex.map(_calm_job, calm_jobs)}
        cache.parent.mkdir(parents=True, exist_ok=True)
        cache.write_bytes(pickle.dumps((res, calm, act)))
    lines = ["# Ablation of the departures from the paper (`scripts/ablate_departures.py`)", "",
             "Generated; do not edit by hand. World: the paper's (idealised) world. "
             f"Turbulence seeds {SEED0}..{SEED0 + a.seeds - 1}, each variant flies the same seeds. "
             "Each row reverts one departure of the shipped scenario to the paper's choice. "
             f"Success: R <= {R0} m over the metrics window and no divergence (Wilson 95 %). "
             "'worse/better': seeds where the variant's R_max is above/below the shipped one's "
             "(a diverged run counts as infinite R_max); p: two-sided sign test.", ""]
    verdicts = {}
    for k in CONTROLLERS:
        lines += [f"## {k.upper()}", "",
                  "| variant | paper's choice | case | success | median R_max (m) | diverged "
                  "| worse / better than shipped | p |",
                  "|---|---|---|---|---|---|---|---|"]
        for lab, what, _ in DEPARTURES:
            for c in CASES:
                r = res[(c, k, lab)]
                ref = res[(c, k, "shipped")]
                ok = int(np.sum(r <= R0))
                lo, hi = wilson_interval(ok, len(r))
                med = np.median(r)
                worse, better = int(np.sum(r > ref)), int(np.sum(r < ref))
                p = sign_test_p(worse, better)
                verdicts.setdefault((k, lab), []).append((worse, better, p))
                cmp_ = "" if lab == "shipped" else f"{worse} / {better}"
                ps = "" if lab == "shipped" else f"{p:.2g}"
                lines.append(f"| {lab} | {what} | {c} | {ok}/{len(r)} [{lo:.2f}, {hi:.2f}] | "
                             f"{med:.3f} | {int(np.sum(~np.isfinite(r)))} | {cmp_} | {ps} |")
        lines.append("")
    lines += ["## Verdict for BHOSM (the controller the departures were made for)", ""]
    for lab, _, _ in DEPARTURES[1:]:
        v = verdicts[("bhosm", lab)]
        hurts = [w > b and p < 0.05 for w, b, p in v]   # reverting makes it worse
        helps = [b > w and p < 0.05 for w, b, p in v]   # reverting makes it better
        # calm air: reverting it raises the aileron activity or the error by a quarter or more
        cv, cs0 = calm[(CALM_CASE, "bhosm", lab)], calm[(CALM_CASE, "bhosm", "shipped")]
        calm_worse = cv[1] > 1.25 * cs0[1] or cv[0] > 1.25 * cs0[0]
        if lab.startswith("+"):  # a removed departure added back
            if any(hurts) and not any(helps):
                word = "adding it back makes BHOSM worse: stays removed"
            elif any(helps) and not any(hurts):
                word = "adding it back makes BHOSM better: restore it"
            else:
                word = "adding it back is not shown to help: stays removed"
        elif any(hurts) and not any(helps):
            word = "kept: reverting it makes BHOSM worse"
        elif any(helps) and not any(hurts) and calm_worse:
            word = ("mixed: reverting it makes BHOSM better in turbulence but worse in calm air "
                    "(kept for the calm-air activity)")
        elif any(helps) and not any(hurts):
            word = "NOT shown to help: reverting it makes BHOSM better"
        elif any(helps) and any(hurts):
            word = "mixed: better in one case, worse in the other"
        else:
            word = "not shown to help: no significant difference"
        detail = "; ".join(f"{c}: {w} worse / {b} better, p {p:.2g}"
                           for c, (w, b, p) in zip(CASES, v, strict=True))
        still = (f"R_max {cs0[0]:.3f} -> {cv[0]:.3f} m, aileron {cs0[1]:.2f} -> {cv[1]:.2f} deg p-p")
        lines.append(f"- {lab}: {word} ({detail}). Calm air, shipped -> reverted: {still}")
    lines += ["", f"## Calm air ({CALM_CASE} with turbulence off, wake and bow wave on), one run", "",
              "The controllers' own precision and activity: R_max over the metrics window and the "
              "aileron's peak to peak there. A departure can matter here and not in turbulence.", "",
              "| variant | controller | R_max (m) | aileron p-p (deg) |", "|---|---|---|---|"]
    for k in CONTROLLERS:
        for lab, _, _ in DEPARTURES:
            r, pp = calm[(CALM_CASE, k, lab)]
            lines.append(f"| {lab} | {k} | {r:.3f} | {pp:.2f} |")
    from aardock.io.scenario import load_scenario

    source = {k: load_scenario(REAL_TUNED.format(k)).controller.gains.drogue_rate for k in REAL_CONTROLLERS}
    lines += ["", "## Realistic world: the departures, the command filter and the drogue command on the tuned sets",
              "",
              f"Each controller's `{REAL_TUNED.format('<controller>')}` controller section flown in each "
              "realistic scenario (as in docs/REPRODUCTION.md section 9), same seeds: as tuned, and with "
              "the other source of the drogue command's position and rate than the tuning chose "
              "(`drogue_rate`: `\"td\"`, the paper, Han's TD on the filtered drogue position, or "
              "`\"navigation\"`, the navigation filter's drogue state; tuned: "
              + ", ".join(f"{k.upper()} `\"{v}\"`" for k, v in source.items()) + "). BHOSM also with "
              "`command_filter` on (magnitude- and rate-limited surface commands with Farrell's "
              "compensating signals) and with the drogue command's rate fed forward in full in eq 14 "
              "(`drogue_rate_weight = 1`, the paper; the tuned weight is in the tuned file). "
              "BHOSM and FLC also with each earlier departure reverted as in the paper's-world tables above "
              "(ADRC, which shares only the eq-12 arm with them, with the arm's two rows), on the tuned gains "
              "and without retuning (a departure the tuning was fitted to can look better than it is); "
              "the observers' 10 substeps, which the realistic scenarios no longer fly, are added back instead. "
              "'calm p-p': the aileron's peak to peak over the metrics window of one `" + REAL_CALM + "` run "
              "with the variant (the calm-air target asked of BHOSM: 0.5 deg). "
              "'surface rate': the mean over the runs of the aileron's and elevator's total variation "
              "over the metrics window per second, the tuning objective's activity term before it counted "
              "the rudder too (aardock.tuning, step 4); the paired test is on R_max only, the tuning also "
              "weighs activity, success and, in the realistic world, the calm-air surfaces.", "",
              "| variant | controller | case | success | median R_max (m) | diverged | surface rate (rad/s) "
              "| worse / better than tuned | p | calm p-p (deg) |",
              "|---|---|---|---|---|---|---|---|---|---|"]
    for k, variants in REAL_CONTROLLERS.items():
        for c in REAL_CASES:
            ref = res[(c, k, REAL_VARIANTS[0][0])]
            for lab, _ in variants:
                r = res[(c, k, lab)]
                ok = int(np.sum(r <= R0))
                lo, hi = wilson_interval(ok, len(r))
                worse, better = int(np.sum(r > ref)), int(np.sum(r < ref))
                first = lab == REAL_VARIANTS[0][0]
                lines.append(f"| {lab} | {k} | {c} | {ok}/{len(r)} [{lo:.2f}, {hi:.2f}] | {np.median(r):.3f} | "
                             f"{int(np.sum(~np.isfinite(r)))} | {np.mean(act[(c, k, lab)]):.3f} | "
                             f"{'' if first else f'{worse} / {better}'} | "
                             f"{'' if first else f'{sign_test_p(worse, better):.2g}'} | "
                             f"{calm[(REAL_CALM, k, lab)][1]:.2f} |")
    lines += ["", "### Verdicts on the realistic tuned sets (generated by the paper section's rule)", "",
              "Each variant against the tuned set on the same seeds (sign test, p < 0.05): 'worse' where the "
              "variant's R_max is worse in some case and better in none, and so on; 'calm' where it raises the "
              "calm-air aileron peak to peak by a quarter or more. A departure the tuned set flies stays only "
              "where reverting it is worse; one removed from the realistic world (a row starting with '+') "
              "comes back only where adding it is better and costs no calm air.", ""]
    for k, variants in REAL_CONTROLLERS.items():
        c0 = calm[(REAL_CALM, k, REAL_VARIANTS[0][0])][1]
        for lab, _ in variants[1:]:
            v = []
            for c in REAL_CASES:
                ref, r = res[(c, k, REAL_VARIANTS[0][0])], res[(c, k, lab)]
                w, b = int(np.sum(r > ref)), int(np.sum(r < ref))
                v.append((w, b, sign_test_p(w, b)))
            hurts = any(w > b and p < 0.05 for w, b, p in v)
            helps = any(b > w and p < 0.05 for w, b, p in v)
            cv = calm[(REAL_CALM, k, lab)][1]
            calm_worse = not cv <= 1.25 * c0
            if lab.startswith("tuned, +"):  # a departure removed from the realistic world, added back
                word = ("adding it back makes it better: restore it" if helps and not hurts and not calm_worse
                        else "adding it back makes it worse: stays removed" if hurts and not helps
                        else "adding it back is not shown to help: stays removed")
            elif hurts and not helps:
                word = "worse than the tuned set"
            elif helps and not hurts and calm_worse:
                word = "better in turbulence, worse in calm air (a trade)"
            elif helps and not hurts:
                word = "**better than the tuned set**: what the tuned set flies here is not shown to help"
            elif helps and hurts:
                word = "mixed: better in one case, worse in the other"
            else:
                word = "no significant difference"
            detail = "; ".join(f"{c}: {w} worse / {b} better, p {p:.2g}" for c, (w, b, p) in zip(REAL_CASES, v,
                                                                                              strict=True))
            lines.append(f"- {k.upper()}, {lab}: {word} ({detail}; calm aileron {c0:.2f} -> {cv:.2f} deg).")
    how = ("the realistic rows rerun on their own, the rest from the last full run" if a.refresh_realistic
           else "re-rendered from the last run" if a.render_only else "one full run")
    lines += ["", f"{len(jobs) * a.seeds + len(calm_jobs)} runs ({how}); this call took "
              f"{time.perf_counter() - t0:.0f} s on {a.workers} processes.", ""]
    emit(lines, "ABLATIONS.md", a.write)


if __name__ == "__main__":
    main()
