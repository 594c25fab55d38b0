"""Tune every controller by the fair protocol, in each world, and ship the gain sets.

    PYTHONPATH=src python scripts/tune_all.py [--budget 40] [--train-runs 20] [--validate-runs 0]
        [--validate-top 5] [--workers 2] [--worlds paper,realistic] [--only bhosm,...]

For each world (the paper's: tuned on `case2-moderate`; the realistic one: on
`case2-moderate-real` and `case1-light-real` together, because in the moderate case alone no
controller docks in any training run, so the success term of the objective is flat there, with
the calm-air term of `still-air-real`) and
each controller (bhosm, flc, lqr, adrc), ``aardock.tuning.tune``
with the same budget, training runs (campaign seed 1000), validation runs (campaign seed 1001,
when --validate-runs > 0: the shipped trial is chosen among the --validate-top best on them) and
objective writes
``src/aardock/data/scenarios/<scenario>-<controller>-tuned.toml``. Run it on purpose only (the
files are reference data): the comparison in docs/REPRODUCTION.md judges these sets on
held-out seeds (campaign seed 2026).
"""

from __future__ import annotations

import argparse
import json
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
WORLDS = {"paper": "case2-moderate", "realistic": "case2-moderate-real"}
ALSO_TRAIN_ON = {"paper": [], "realistic": ["case1-light-real"]}
# the calm-air term of the objective (aardock.tuning, step 4): in the realistic world, where the
# calm-air target is asked; the paper's world keeps the objective its shipped sets were tuned on
CALM_ON = {"paper": None, "realistic": "still-air-real"}
CONTROLLERS = ("bhosm", "flc", "lqr", "adrc")
TRAIN_SEED = 1000


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--budget", type=int, default=40)
    ap.add_argument("--train-runs", type=int, default=20)
    ap.add_argument("--validate-runs", type=int, default=0,
                    help="choose each shipped set among the --validate-top best trials on these many runs of "
                    f"campaign seed {TRAIN_SEED + 1} (0: the best training trial)")
    ap.add_argument("--validate-top", type=int, default=5)
    ap.add_argument("--workers", type=int, default=2)
    ap.add_argument("--only", default=None, help="comma-separated controllers")
    ap.add_argument("--worlds", default="paper,realistic")
    a = ap.parse_args()
    from aardock.tuning import tune

    folder = ROOT / "src" / "aardock" / "data" / "scenarios"
    summary = {}
    for world in a.worlds.split(","):
        scenario = WORLDS[world]
        for c in (a.only.split(",") if a.only else CONTROLLERS):
            out = folder / f"{scenario}-{c}-tuned.toml"
            if out.exists():
                out.unlink()  # regenerated on purpose
            only = f" --worlds {a.worlds}" if a.worlds != "paper,realistic" else ""
            only += f" --only {a.only}" if a.only else ""
            also = ALSO_TRAIN_ON[world]
            also_arg = f" --also-train-on {','.join(also)}" if also else ""
            val = (f" --validate-runs {a.validate_runs} --validate-top {a.validate_top}" if a.validate_runs
                   else "")
            calm_arg = f" --calm-on {CALM_ON[world]}" if CALM_ON[world] else ""
            cmd = (f"PYTHONPATH=src python scripts/tune_all.py --budget {a.budget} --train-runs "
                   f"{a.train_runs}{val}{only} (aardock tune {scenario} --controller {c} --budget {a.budget} "
                   f"--train-seeds {a.train_runs} --train-seed {TRAIN_SEED}{also_arg}{calm_arg}{val})")
            r = tune(scenario, c, a.budget, train_runs=a.train_runs, train_seed=TRAIN_SEED,
                     workers=a.workers, out=out, progress=False, command=cmd, also_train_on=also,
                     validate_runs=a.validate_runs, validate_top=a.validate_top, calm_on=CALM_ON[world])
            summary[f"{world}/{c}"] = {"start": r["start"], "best": r["objective"], "params": r["params"],
                                       "validation": r["validation"], "elapsed_s": r["elapsed_s"],
                                       "trials": r["trials"], "trial_params": r["trial_params"]}
            print(f"{world} {c}: J {r['start']['J']:.4f} -> {r['objective']['J']:.4f} (success "
                  f"{r['start']['success_rate']:.2f} -> {r['objective']['success_rate']:.2f}) in "
                  f"{r['elapsed_s']:.0f} s", flush=True)
    json.dump(summary, sys.stdout, indent=1, default=float)


if __name__ == "__main__":
    main()
