"""BHOSM's calm-air aileron against its docking, retuned (issue 10).

    PYTHONPATH=src python scripts/calm_tradeoff.py [--budget 120] [--train-runs 40] \\
        [--validate-runs 40] [--eval-runs 200] [--calm-runs 10] [--weights 0.1,0.3,1,3] \\
        [--workers 2] [--write] [--retune]

Why: the realistic BHOSM set moves its aileron 1.64 deg peak to peak in calm air
(`still-air-real`, 30-100 s), where 0.5 deg is asked, while it docks 99.6 % of the light-
turbulence runs asked at 95 % (docs/REPRODUCTION.md). The shipped protocol weighs calm air by
W_CALM = 0.025 per 0.5 deg of aileron peak to peak (aardock.tuning, step 4): 1 deg less is worth
5 % of docking to it. docs/LIMIT-CYCLE.md changed only the rate law under the shipped gains; this
study lets the search trade again: can BHOSM meet the calm-air number and the light-case numbers
(>= 95 % in `case1-light-real`, no divergence in `case1-light-mil-real`) with one gain set, and
what does it cost?

Each row is BHOSM tuned by the shipped realistic protocol (scripts/tune_all.py's two stages:
stage 1 without the calm-air term from the scenario's gains; stage 2 with the term from stage
1's gains; both kept under build/calm_tradeoff/ and reused while stage 1's tuning key and stage
2's start are the same, --retune: tune again; the same budget, training runs 0..n-1 of campaign
seed 1000 in case2-moderate-real and case1-light-real, validation on campaign seed 1001, calm air
in still-air-real) with only the
calm-air weight of stage 2 changed. The first row is the shipped set (weight 0.025) as its file
has it. Each set is flown on runs 0..m-1 of campaign seed 2027 (disjoint from the training,
validation and the REPRODUCTION evaluation, 2026) in the three realistic cases, and in calm air:
`still-air-real`'s own run (the one docs/REPRODUCTION.md reports and the target names) and runs
0..k-1 of seed 2027 (other sensor-noise draws). Every row is the realistic world. --write puts the
table into docs/CALM-TRADEOFF.md (generated).
"""

from __future__ import annotations

import argparse
import json
import time
from pathlib import Path

from _docs import emit  # scripts/_docs.py (the script's folder is on sys.path)
from aided_velocity import EVAL_SEED, _calm, _cells  # the held-out seed those two fly
from tune_all import TRAIN_SEED, check_held_out, study_arguments, tuned_set_text, two_stages

ROOT = Path(__file__).resolve().parents[1]
CACHE = ROOT / "build" / "calm_tradeoff"
SCENARIO = "case2-moderate-real"
ALSO = ("case1-light-real",)
CALM = "still-air-real"
CASES = ("case1-light-real", "case2-moderate-real", "case1-light-mil-real")
R0 = 0.3
CALM_TARGET_DEG = 0.5
LIGHT_TARGET = 0.95


def targets_met(cells: dict, calm_own_deg: float) -> list[str]:
    """The issue's numbers this set meets on the held-out runs (case 2's 90 % is listed too)."""
    out = []
    if cells["case1-light-real"]["ok"] >= LIGHT_TARGET * cells["case1-light-real"]["n"]:
        out.append("light >= 95 %")
    if cells["case2-moderate-real"]["ok"] >= 0.90 * cells["case2-moderate-real"]["n"]:
        out.append("moderate >= 90 %")
    if cells["case1-light-mil-real"]["diverged"] == 0:
        out.append("MIL light: none diverged")
    if calm_own_deg <= CALM_TARGET_DEG:
        out.append("calm <= 0.5 deg")
    return out


def main():
    from aardock.io.scenario import load_scenario
    from aardock.parallel import process_pool
    from aardock.tuning import ACTIVITY_SURFACES, VALIDATION_SEED_OFFSET, W_CALM, _updates, tuning_key

    ap = argparse.ArgumentParser()
    study_arguments(ap)
    ap.add_argument("--calm-runs", type=int, default=10)
    ap.add_argument("--weights", default="0.1,0.3,1,3", help="comma-separated calm-air weights of stage 2")
    a = ap.parse_args()
    weights = [float(w) for w in a.weights.split(",")]
    if any(not 0 <= w <= 100 for w in weights):
        raise SystemExit(f"--weights {a.weights}: each weight must be in [0, 100]")
    check_held_out(a, EVAL_SEED, max(a.eval_runs, a.calm_runs))
    t0 = time.perf_counter()
    kw = dict(train_runs=a.train_runs, train_seed=TRAIN_SEED, workers=a.workers, progress=False,
              also_train_on=list(ALSO), validate_runs=a.validate_runs, validate_top=a.validate_top)
    shipped = load_scenario(f"{SCENARIO}-bhosm-tuned").model_dump(exclude_unset=True)["controller"]
    sets = [(f"shipped set (weight {W_CALM:g})", W_CALM, shipped, None)]
    cached = CACHE / f"bhosm-stage1-b{a.budget}-t{a.train_runs}-v{a.validate_runs}-{a.validate_top}.json"
    first = None
    for i, w in enumerate(weights):
        # stage 2 is deterministic in its start (stage 1's gains), weight and runs: kept too
        stage2 = CACHE / f"bhosm-stage2-w{w:g}-b{a.budget}-t{a.train_runs}-v{a.validate_runs}-{a.validate_top}.json"
        first = json.loads(cached.read_text()) if cached.is_file() else None
        key = tuning_key([SCENARIO, *ALSO], "bhosm")  # as two_stages keys stage 1
        got = json.loads(stage2.read_text()) if stage2.is_file() and not a.retune else {}
        if first is None or first.get("key") != key or got.get("stage1") != first["params"]:
            # --retune tunes stage 1 again once, for the first weight; the others reuse it
            # weight 0: stage 2 without the calm-air term (the tuner takes no zero weight)
            first, r = two_stages(SCENARIO, "bhosm", a.budget, CALM if w > 0 else None, kw, cached,
                                  a.retune and i == 0, calm_weight=w if w > 0 else None)
            got = {"stage1": first["params"], **{k: r[k] for k in ("params", "objective", "start", "validation")}}
            stage2.write_text(json.dumps(got))
        r = got
        print(f"weight {w:g}: stage 1 J {first['objective']['J']:.4f}; stage 2 J {r['start']['J']:.4f} -> "
              f"{r['objective']['J']:.4f} ({time.perf_counter() - t0:.0f} s)", flush=True)
        label = f"tuned with weight {w:g}" + (" (no calm-air term)" if w == 0 else "")
        sets.append((label, w, {"kind": "bhosm", **_updates(r["params"])}, r))
    rows = []
    with process_pool(a.workers) as pool:
        for label, w, ctrl, r in sets:
            cells = {case: _cells(pool, load_scenario(case).with_updates(controller=ctrl), "bhosm", a.eval_runs,
                                  a.workers) for case in CASES}
            calm = _calm(pool, load_scenario(CALM).with_updates(controller=ctrl), "bhosm", a.calm_runs, a.workers)
            rows.append((label, w, cells, calm, r))
            print(label, {k: v["ok"] for k, v in cells.items()}, calm, flush=True)

    def cell(h):
        lo, hi = h["wilson"]
        return f"{h['ok']}/{h['n']} [{lo:.3f}, {hi:.3f}] | {h['median']:.3f} | {h['diverged']}"

    lines = ["# BHOSM's calm-air aileron against its docking, retuned (`scripts/calm_tradeoff.py`)", "",
             "Generated; do not edit by hand. The realistic world. BHOSM tuned by the shipped realistic protocol "
             f"(scripts/tune_all.py's two stages: Optuna CMA-ES, {a.budget} trials each, training runs "
             f"0..{a.train_runs - 1} of campaign seed {TRAIN_SEED} in {SCENARIO} and {', '.join(ALSO)}, the "
             f"{a.validate_top} best trials flown on runs 0..{a.validate_runs - 1} of seed "
             f"{TRAIN_SEED + VALIDATION_SEED_OFFSET}, stage 2 with the calm-air term on {CALM}) with only the "
             "weight of the calm-air term changed in stage 2: J gains weight x the calm-air peak to peak, summed "
             f"over the {', '.join(ACTIVITY_SURFACES)}, / 0.5 deg (weight 0: stage 2 without the term); the "
             f"shipped weight is {W_CALM:g}. The first row is the shipped set as its file has it. "
             f"Held-out: runs 0..{a.eval_runs - 1} of campaign seed {EVAL_SEED} per case (success: R <= {R0} m "
             "over the metrics window, no divergence, Wilson 95 %; a diverged run counts as infinite R_max). "
             f"Calm air: the aileron's peak to peak over the metrics window (30-100 s) of `{CALM}`'s own run (the "
             f"run docs/REPRODUCTION.md reports and the target names) and the mean and largest over runs "
             f"0..{a.calm_runs - 1} of seed {EVAL_SEED} (other sensor-noise draws). Asked of BHOSM: "
             f">= 95 % light, >= 90 % moderate, no divergence in MIL light, calm <= {CALM_TARGET_DEG} deg.", "",
             "| gains | calm weight | " + " | ".join(f"{c} success | median R_max (m) | diverged" for c in CASES)
             + " | calm p-p, own run (deg) | calm p-p, mean (deg) | calm p-p, largest (deg) | numbers met |",
             "|---|---|" + "---|---|---|" * len(CASES) + "---|---|---|---|"]
    for label, w, cells, calm, _ in rows:
        met = targets_met(cells, calm[0])
        lines.append(f"| {label} | {w:g} | " + " | ".join(cell(cells[k]) for k in CASES) + " | "
                     + " | ".join(f"{v:.2f}" for v in calm) + f" | {', '.join(met) or 'none'} |")
    lines += ["", f"Stage 1 (shared by every tuned row): training J {first['start']['J']:.4f} -> "
              f"{first['objective']['J']:.4f} (S = {first['objective']['success_rate']:.3f})." if first else "",
              "", "The tuned sets (training J with their own weight, calm-air figure of the chosen trial):", ""]
    for label, _w, _, _, r in rows:
        if r is None:
            continue
        lines.append(f"- {label}: {tuned_set_text(r)}")
    lines += ["", f"This call took {time.perf_counter() - t0:.0f} s on {a.workers} processes.", ""]
    emit(lines, "CALM-TRADEOFF.md", a.write)


if __name__ == "__main__":
    main()
