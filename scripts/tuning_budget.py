"""Is the tuning budget what keeps BHOSM from its case-2 targets? (issue 10)

    PYTHONPATH=src python scripts/tuning_budget.py [--factor 4] [--eval-runs 200] [--workers 2] \\
        [--only paper,realistic[,realistic-lqr]] [--write] [--retune]

The fair protocol (aardock.tuning: Optuna CMA-ES, sampler seed 0) is run with --factor times the
budget of the study it extends, and the best training trial after each checkpoint (the protocol's
budget, twice it, ..., the whole) is flown on held-out runs:

- **paper**: BHOSM in `case2-moderate` by the shipped paper-world protocol (40 trials, training
  runs 0..19 of campaign seed 1000, no validation; the 40-trial checkpoint is the shipped set's
  search, and its J is checked against the shipped file's header);
- **realistic**: BHOSM in `case2-moderate-real` alone by docs/LIMITS-RETUNED.md's protocol (120
  trials, training runs 0..39 of seed 1000, no calm-air term, no validation: the tuning that asks
  what limits docking in case 2);
- **realistic-lqr** (only when asked for): LQR, the baseline that led the realistic world before
  the rudder was counted, by
  the same protocol.

CMA-ES does not know its budget (Optuna's sampler draws the same trials whatever n_trials is), so
the best of a long search's first n trials is the n-trial search's result. Held-out: runs
0..m-1 of campaign seed 2027 (scripts/limits_retuned.py's), disjoint from the training,
validation and evaluation draws (checked). Each long search is kept under build/tuning_budget/ and
reused while its tuning key is the same (--retune: tune again). --write puts the tables into
docs/TUNING-BUDGET.md (generated).
"""

from __future__ import annotations

import argparse
import json
import math
import re
import time
from pathlib import Path

from _docs import emit  # scripts/_docs.py (the script's folder is on sys.path)
from limits_retuned import EVAL_SEED, _held_out
from tune_all import TRAIN_SEED, check_held_out, gains_text

CACHE = Path(__file__).resolve().parents[1] / "build" / "tuning_budget"
# (key, world, controller, scenario, the protocol's budget, training runs, what the protocol is)
STUDIES = (
    ("paper", "paper", "bhosm", "case2-moderate", 40, 20,
     "the shipped paper-world protocol (case2-moderate, training runs 0..19, no validation)"),
    ("realistic", "realistic", "bhosm", "case2-moderate-real", 120, 40,
     "docs/LIMITS-RETUNED.md's protocol (case2-moderate-real alone, training runs 0..39, no calm-air term, "
     "no validation)"),
    ("realistic-lqr", "realistic", "lqr", "case2-moderate-real", 120, 40,
     "the same protocol as the row above"),
)
SHIPPED_PAPER = "case2-moderate-bhosm-tuned"
LIMITS_DOC = Path(__file__).resolve().parents[1] / "docs" / "LIMITS-RETUNED.md"


def _header_J(name: str) -> float:
    """The tuned J that a shipped tuned file's header states."""
    from aardock.io.scenario import _locate

    text = _locate(name)[0].read_text()
    return float(re.search(r"tuned: J = ([0-9.]+)", text).group(1))


def main():
    from aardock.io.scenario import load_scenario
    from aardock.parallel import process_pool
    from aardock.tuning import _updates, tune, tuning_key

    ap = argparse.ArgumentParser()
    ap.add_argument("--factor", type=int, default=4, help="the long search's budget over the protocol's")
    ap.add_argument("--eval-runs", type=int, default=200)
    ap.add_argument("--workers", type=int, default=2)
    # LQR's row is a choice (about 20 min more): the question is BHOSM's
    ap.add_argument("--only", default="paper,realistic")
    ap.add_argument("--scale", type=int, default=1,
                    help="divide each protocol's budget and training runs by this (a smoke test; not a result)")
    ap.add_argument("--write", action="store_true")
    ap.add_argument("--retune", action="store_true")
    a = ap.parse_args()
    chosen = a.only.split(",")
    unknown = sorted(set(chosen) - {s[0] for s in STUDIES})
    if unknown:
        raise SystemExit(f"--only: {unknown} not among {[s[0] for s in STUDIES]}")
    t0 = time.perf_counter()
    rows, notes = [], []
    for key, world, controller, name, budget, train_runs, protocol in STUDIES:
        if key not in chosen:
            continue
        budget, train_runs = max(budget // a.scale, 2), max(train_runs // a.scale, 2)
        check_held_out(argparse.Namespace(train_runs=train_runs, validate_runs=train_runs), EVAL_SEED, a.eval_runs)
        base = load_scenario(name).with_updates(controller={"kind": controller})
        long = budget * a.factor
        cached = CACHE / f"{key}-b{long}-t{train_runs}.json"
        tkey = tuning_key([base], controller)
        r = json.loads(cached.read_text()) if cached.is_file() and not a.retune else {}
        if r.get("key") != tkey:
            r = tune(base, controller, long, train_runs=train_runs, train_seed=TRAIN_SEED, workers=a.workers,
                     progress=False)
            r = {"key": tkey, **{k: r[k] for k in ("trials", "trial_params", "start", "elapsed_s")}}
            CACHE.mkdir(parents=True, exist_ok=True)
            cached.write_text(json.dumps(r))
        print(f"{key}: {long} trials, J {r['start']['J']:.4f} -> {min(r['trials']):.4f} "
              f"({time.perf_counter() - t0:.0f} s)", flush=True)
        checkpoints = sorted({budget * k for k in (1, 2, a.factor)} | {budget * a.factor})
        flown = {}
        for n in checkpoints:
            J = r["trials"][:n]
            best = min(range(n), key=lambda i: (J[i], i))  # Optuna's best trial: the first of the least J
            params = r["trial_params"][best]
            scn = base.with_updates(controller={"kind": controller, **_updates(params)})
            if best not in flown:
                with process_pool(a.workers) as pool:
                    flown[best] = _held_out(pool, scn, a.eval_runs, a.workers, controller)
            rows.append((world, controller, protocol, n, budget, best, J[best], flown[best], params))
        if key == "paper" and a.scale == 1:
            shipped = _header_J(SHIPPED_PAPER)
            mine = min(r["trials"][:budget])
            notes.append(f"The paper row's {budget}-trial checkpoint is the shipped set's search: its best training "
                         f"J {mine:.4f} against {shipped:.4f} in `{SHIPPED_PAPER}`'s header"
                         f"{'' if round(mine, 4) == shipped else ' (they differ: the code changed since)'}.")
        if key == "realistic" and a.scale == 1:
            m = re.search(r"\| the realistic world \| [0-9.]+ -> ([0-9.]+) \|", LIMITS_DOC.read_text())
            mine = min(r["trials"][:budget])
            notes.append(f"The realistic BHOSM row's {budget}-trial checkpoint is docs/LIMITS-RETUNED.md's "
                         f"realistic-world tuning: its best training J {mine:.4f} against {m.group(1)} there.")

    lines = ["# Is the tuning budget what limits BHOSM in case 2? (`scripts/tuning_budget.py`)", "",
             "Generated; do not edit by hand. The fair tuning protocol (aardock.tuning: Optuna CMA-ES, sampler "
             f"seed 0, the objective J of docs/REPRODUCTION.md section 9 without its calm-air term) run with "
             f"{a.factor} times the budget of the protocol it extends; the best training trial after each "
             "checkpoint (the protocol's budget, twice it, the whole) is flown on the held-out runs "
             f"0..{a.eval_runs - 1} of campaign seed {EVAL_SEED} in the scenario it was tuned in. CMA-ES does not "
             "know its budget, so the first n trials of the long search are the n-trial search (its best is that "
             "search's result). Success: R <= 0.3 m over the metrics window, no divergence (Wilson 95 %); a "
             "diverged run counts as infinite R_max. World: **paper** (idealised) or **realistic** (the `*-real` "
             "scenarios). The targets asked of BHOSM in case 2: none in the paper's world; 90 % in the realistic "
             "world.", "",
             "| world | controller | protocol | trials | best trial | training J | held-out success | "
             "median R_max (m) | p95 R_max (m) | diverged |",
             "|---|---|---|---|---|---|---|---|---|---|"]
    for world, controller, protocol, n, budget, best, J, h, _ in rows:
        lo, hi = h["wilson"]
        x = "" if n == budget else f" ({n // budget}x)"
        lines.append(f"| {world} | {controller.upper()} | {protocol} | {n}{x} | {best + 1} | {J:.4f} | "
                     f"{h['ok']}/{h['n']} [{lo:.3f}, {hi:.3f}] | {h['median']:.3f} | "
                     f"{h['p95'] if math.isfinite(h['p95']) else math.inf:.3f} | {h['diverged']} |")
    for _key, world, controller, name, *_ in STUDIES:
        mine = [r for r in rows if r[0] == world and r[1] == controller]
        if mine:
            rates = [h["ok"] / h["n"] for *_, h, _ in mine]
            lines.append("")
            lines.append(f"{world} {controller.upper()} in `{name}`: held-out success {min(rates):.1%} to "
                         f"{max(rates):.1%} over the checkpoints, from {mine[0][3]} to {mine[-1][3]} trials.")
    lines += ["", *notes, "", "The gains of each checkpoint's best trial:", ""]
    for world, controller, _, n, _, best, _, _, params in rows:
        lines.append(f"- {world} {controller.upper()}, {n} trials (trial {best + 1}): {gains_text(params)}")
    lines += ["", f"This call took {time.perf_counter() - t0:.0f} s on {a.workers} processes.", ""]
    emit(lines, "TUNING-BUDGET.md", a.write)


if __name__ == "__main__":
    main()
