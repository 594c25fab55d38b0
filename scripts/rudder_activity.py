"""What counting the rudder in the objective is worth, and what drives LQR's rudder (issue 10).

    PYTHONPATH=src python scripts/rudder_activity.py [--budget 120] [--train-runs 40] \\
        [--validate-runs 40] [--eval-runs 200] [--controllers lqr,bhosm] [--workers 2] [--write] [--retune]

Why: the objective every controller was tuned on (aardock.tuning, step 4) charged the total
variation of the aileron and the elevator, not of the rudder, and its calm-air term the aileron
alone. The realistic LQR set tuned so, which docked more case-2 runs than any other, docked
through sideslip as well as bank (docs/LATERAL-TRACKING.md), and in calm air (`still-air-real`)
its rudder swung about 16 deg peak to peak at the servo's 120 deg/s rate limit, where BHOSM's
moved 0.35 deg: a rate-limited oscillation the objective did not see, of the kind the issue
found in BHOSM's aileron. This study measured it (docs/RUDDER-ACTIVITY.md, on the sets of
then: the shipped set against one tuned with the rudder in the activity term) and the
objective now counts the rudder in both terms.

Run now, each tuned row is the controller tuned by the shipped realistic protocol
(scripts/tune_all.py's two stages: Optuna CMA-ES, the same budget each, training runs 0..n-1 of
campaign seed 1000 in case2-moderate-real and case1-light-real, the 5 best trials flown on runs
0..n-1 of seed 1001, stage 2 with the calm-air term on still-air-real) with one change: the
rudder left out of the activity and calm-air terms (``tune(activity=("aileron", "elevator"))``).
Each stage is kept under build/rudder_activity/ and reused while its key and start are the same
(--retune: tune again). Beside it the shipped set. Held-out: runs 0..m-1 of campaign seed 2027
per case (disjoint from training, validation and docs/REPRODUCTION.md's seed 2026, checked).
Calm air: `still-air-real`'s own run over the metrics window. A second table flies the shipped
LQR set in calm air with each sensor made ideal in turn, to find what drives its rudder. Every
row of the first table is the realistic world; the second table's rows but its first make a
part ideal. --write puts the tables into docs/RUDDER-ACTIVITY.md (generated).
"""

from __future__ import annotations

import argparse
import json
import time
from pathlib import Path

from _docs import emit  # scripts/_docs.py (the script's folder is on sys.path)
from aided_velocity import EVAL_SEED, _cells  # the held-out seed the realistic studies fly
from tune_all import TRAIN_SEED, check_held_out, study_arguments, tuned_set_text, two_stages

ROOT = Path(__file__).resolve().parents[1]
CACHE = ROOT / "build" / "rudder_activity"
SCENARIO = "case2-moderate-real"
ALSO = ("case1-light-real",)
CALM = "still-air-real"
CASES = ("case1-light-real", "case2-moderate-real", "case1-light-mil-real")
WITHOUT_RUDDER = ("aileron", "elevator")  # the surfaces of this study's tuning: the rudder left out
CALM_FIELDS = ("aileron_pp_deg", "rudder_pp_deg", "rms_rudder_rate_dps", "max_rudder_rate_dps", "elevator_pp_deg")


def calm_figures(scn, controller: str) -> dict:
    """The calm-air run's surface figures over the metrics window (deg, deg/s; inf where it diverged)."""
    import math

    from aardock.io.results import metrics_of
    from aardock.sim import simulate

    m = metrics_of(simulate(scn, controller, log=False))
    return {k: math.inf if m["diverged"] or m.get(k) is None else float(m[k]) for k in CALM_FIELDS}


def drive_variants() -> list[tuple[str, dict]]:
    """(label, scenario updates): the cited world, then docs/REALISTIC-LIMITS.md's own rows that
    make every sensor, one sensor or the actuators ideal, and the accelerometers ideal (which that
    document does not make ideal alone)."""
    from realistic_limits import IDEAL_SENSOR, VARIANTS  # the same ideal parts as that document's rows

    rows = dict(VARIANTS)
    labels = ("ideal sensors (all)", "ideal relative navigation", "ideal INS velocity", "ideal INS position",
              "ideal attitude", "ideal IMU rates", "ideal air data")
    return ([("the sensors as cited", {})] + [(label, rows[label]) for label in labels]
            + [("ideal IMU accelerometers", {"sensors": {"imu_accel": IDEAL_SENSOR}}),
               ("ideal actuators (no servo lag or rate limit)", rows["ideal actuators (no servo lag or rate limit)"])])


def main():
    from aardock.io.scenario import load_scenario
    from aardock.parallel import process_pool
    from aardock.tuning import VALIDATION_SEED_OFFSET, _updates

    ap = argparse.ArgumentParser()
    study_arguments(ap)
    ap.add_argument("--controllers", default="lqr,bhosm")
    a = ap.parse_args()
    check_held_out(a, EVAL_SEED, a.eval_runs)
    t0 = time.perf_counter()
    kw = dict(train_runs=a.train_runs, train_seed=TRAIN_SEED, workers=a.workers, progress=False,
              also_train_on=list(ALSO), validate_runs=a.validate_runs, validate_top=a.validate_top,
              activity=WITHOUT_RUDDER)
    tag = f"b{a.budget}-t{a.train_runs}-v{a.validate_runs}-{a.validate_top}"
    sets = []
    for c in a.controllers.split(","):
        shipped = load_scenario(f"{SCENARIO}-{c}-tuned").model_dump(exclude_unset=True)["controller"]
        sets.append((c, "shipped set (rudder counted)", shipped, None))
        stage2 = CACHE / f"{c}-stage2-{tag}.json"
        first_file = CACHE / f"{c}-stage1-{tag}.json"
        first = json.loads(first_file.read_text()) if first_file.is_file() else None
        got = json.loads(stage2.read_text()) if stage2.is_file() and not a.retune else {}
        if first is None or got.get("stage1") != first["params"] or a.retune:
            # two_stages reuses stage 1 while its tuning key is the same (the activity is this
            # study's own, so its cache is too)
            first, r = two_stages(SCENARIO, c, a.budget, CALM, kw, first_file, a.retune)
            got = {"stage1": first["params"], **{k: r[k] for k in ("params", "objective", "start", "validation")}}
            stage2.write_text(json.dumps(got))
        print(f"{c}: stage 1 J {first['objective']['J']:.4f}; stage 2 J {got['start']['J']:.4f} -> "
              f"{got['objective']['J']:.4f} ({time.perf_counter() - t0:.0f} s)", flush=True)
        sets.append((c, "tuned without the rudder (aileron + elevator)", {"kind": c, **_updates(got["params"])}, got))
    rows = []
    with process_pool(a.workers) as pool:
        for c, label, ctrl, r in sets:
            cells = {case: _cells(pool, load_scenario(case).with_updates(controller=ctrl), c, a.eval_runs, a.workers)
                     for case in CASES}
            calm = calm_figures(load_scenario(CALM).with_updates(controller=ctrl), c)
            rows.append((c, label, cells, calm, r))
            print(c, label, {k: v["ok"] for k, v in cells.items()}, calm, flush=True)

    def cell(h):
        lo, hi = h["wilson"]
        return (f"{h['ok']}/{h['n']} [{lo:.3f}, {hi:.3f}] | {h['median']:.3f} | {h['diverged']} | "
                f"{h['rms_rudder_rate_dps']:.1f}")

    lines = ["# The rudder in the tuning objective (`scripts/rudder_activity.py`)", "",
             "Generated; do not edit by hand. The realistic world. The shipped objective's activity and calm-air "
             "terms count the aileron, the elevator and the rudder; here each controller is tuned again by the "
             "shipped realistic protocol "
             f"(scripts/tune_all.py's two stages: Optuna CMA-ES, {a.budget} trials each, training runs "
             f"0..{a.train_runs - 1} of campaign seed {TRAIN_SEED} in {SCENARIO} and {', '.join(ALSO)}, the "
             f"{a.validate_top} best trials flown on runs 0..{a.validate_runs - 1} of seed "
             f"{TRAIN_SEED + VALIDATION_SEED_OFFSET}, stage 2 with the calm-air term on {CALM}) with the rudder "
             "left out of both terms (J's 0.1 mean surface rate and its calm-air peak to peak then sum aileron "
             "and elevator), and flown beside the shipped set. "
             f"Held-out: runs 0..{a.eval_runs - 1} of campaign seed {EVAL_SEED} per case (success: R <= 0.3 m "
             "over the metrics window, no divergence, Wilson 95 %; a diverged run counts as infinite R_max; rms "
             "rudder rate: the median over the runs). Calm air: the surfaces over the metrics window (30-100 s) "
             f"of `{CALM}`'s own run (the servo's rudder rate limit: 120 deg/s).", "",
             "| controller | gains | " + " | ".join(f"{c} success | median R_max (m) | diverged | rms rudder rate "
                                                    "(deg/s)" for c in CASES)
             + " | calm aileron p-p (deg) | calm rudder p-p (deg) | calm rms rudder rate (deg/s) | calm max rudder "
             "rate (deg/s) | calm elevator p-p (deg) |",
             "|---|---|" + "---|---|---|---|" * len(CASES) + "---|---|---|---|---|"]
    for c, label, cells, calm, _ in rows:
        lines.append(f"| {c.upper()} | {label} | " + " | ".join(cell(cells[k]) for k in CASES) + " | "
                     + " | ".join(f"{calm[k]:.2f}" if k.endswith("pp_deg") else f"{calm[k]:.1f}"
                                  for k in CALM_FIELDS) + " |")
    lines += ["", "## What drives the shipped LQR set's rudder in calm air", "",
              f"The shipped LQR set in `{CALM}`'s own run with the cited sensors, with every sensor ideal, and "
              "with one sensor made ideal at a time (as docs/REALISTIC-LIMITS.md makes them ideal: no noise, bias, "
              "walk, lag or latency, every step; the relative navigation also without its range-proportional "
              "noise), and with ideal actuators (no servo lag or rate limit). A sensor whose ideal row quiets "
              "the rudder is the one whose noise drives it.", "",
              "| variant | calm rudder p-p (deg) | calm rms rudder rate (deg/s) | calm max rudder rate (deg/s) | "
              "calm aileron p-p (deg) | calm elevator p-p (deg) |", "|---|---|---|---|---|---|"]
    lqr = load_scenario(f"{SCENARIO}-lqr-tuned").model_dump(exclude_unset=True)["controller"]
    calm_lqr = load_scenario(CALM).with_updates(controller=lqr)
    for label, upd in drive_variants():
        f = calm_figures(calm_lqr.with_updates(**upd) if upd else calm_lqr, "lqr")
        lines.append(f"| {label} | {f['rudder_pp_deg']:.2f} | {f['rms_rudder_rate_dps']:.1f} | "
                     f"{f['max_rudder_rate_dps']:.1f} | {f['aileron_pp_deg']:.2f} | {f['elevator_pp_deg']:.2f} |")
    lines += ["", "The tuned sets (training J without the rudder, calm-air figures of the chosen trial):", ""]
    for c, _label, _, _, r in rows:
        if r is not None:
            lines.append(f"- {c.upper()}: {tuned_set_text(r)}")
    lines += ["", f"This call took {time.perf_counter() - t0:.0f} s on {a.workers} processes.", ""]
    emit(lines, "RUDDER-ACTIVITY.md", a.write)


if __name__ == "__main__":
    main()
