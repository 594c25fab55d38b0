"""Tune every controller by the fair protocol, in each world, and ship the gain sets.

    PYTHONPATH=src python scripts/tune_all.py [--budget 40] [--train-runs 20] [--validate-runs 0]
        [--validate-top 5] [--workers 2] [--worlds paper,realistic] [--only bhosm,...]

For each world (the paper's: tuned on `case2-moderate`; the realistic one: on
`case2-moderate-real` and `case1-light-real` together, because in the moderate case alone no
controller docks in any training run, so the success term of the objective is flat there) and
each controller (bhosm, flc, lqr, adrc), ``aardock.tuning.tune``
with the same budget, training runs (campaign seed 1000), validation runs (campaign seed 1001,
when --validate-runs > 0: the shipped trial is chosen among the --validate-top best on them) and
objective writes
``src/aardock/data/scenarios/<scenario>-<controller>-tuned.toml``.

In the realistic world, where a calm-air aileron target is asked, the tuning has two stages of
the same budget each, for every controller alike: stage 1 tunes without the calm-air term from
the scenario's gains; stage 2 tunes with it (``aardock tune --calm-on still-air-real``) from stage
1's gains, and its choice ships. Measured before: one stage with the calm term, from the
scenario's gains (which diverge in the realistic world), shipped a BHOSM set that docked 57 of 60
case1-light-real runs (turbulence seeds 6000-6059; median R_max 0.235 m) with a calm-air aileron
of 5.7 deg peak to peak, where the set tuned without the term docked 59 (0.205 m) at 8.2 deg and
a search with the term started from that set's gains found one that docked 59 (0.204 m) at
4.8 deg: within 120 trials the search from a diverging start does not reach the region where
the calm term can be traded at no cost in docking. Stage 1 is kept under build/tune_all/ and
reused for the same scenarios, free gains and package version (aardock.tuning.tuning_key;
--retune: tune it again, e.g. after another change of the code). Run it on purpose only (the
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
CACHE = ROOT / "build" / "tune_all"
CONTROLLERS = ("bhosm", "flc", "lqr", "adrc")
TRAIN_SEED = 1000


def study_arguments(ap: argparse.ArgumentParser) -> None:
    """The arguments of a study that tunes by the shipped realistic protocol and flies held-out
    runs (scripts/aided_velocity.py, scripts/lateral_tracking.py): the budget, training and
    validation runs of the shipped sets by default."""
    ap.add_argument("--budget", type=int, default=120)
    ap.add_argument("--train-runs", type=int, default=40)
    ap.add_argument("--validate-runs", type=int, default=40)
    ap.add_argument("--validate-top", type=int, default=5)
    ap.add_argument("--eval-runs", type=int, default=200)
    ap.add_argument("--workers", type=int, default=2)
    ap.add_argument("--write", action="store_true")
    ap.add_argument("--retune", action="store_true")


def check_held_out(a, eval_seed: int, runs: int) -> None:
    """The held-out runs 0..runs-1 of eval_seed share no draw with the training and validation runs
    nor with docs/REPRODUCTION.md's evaluation (campaign seed 2026, 500 runs). A study without
    validation runs (no ``a.validate_runs``) is checked against as many validation runs as it
    trains on, the shipped sets' validation seed."""
    from aardock.tuning import VALIDATION_SEED_OFFSET, disjoint_seeds

    validate_runs = getattr(a, "validate_runs", a.train_runs)
    for seed, n in ((TRAIN_SEED, a.train_runs), (TRAIN_SEED + VALIDATION_SEED_OFFSET, validate_runs), (2026, 500)):
        assert disjoint_seeds(seed, n, eval_seed, runs), f"seed {eval_seed} overlaps {seed}"


def gains_text(params: dict) -> str:
    """A tuned set's gains for a study's document: 'H1 = 0.8436, ..., drogue_rate = navigation'
    (floats to 4 significant digits, without the section names)."""
    return ", ".join(f"{k.split('.', 1)[1]} = {v:.4g}" if isinstance(v, float) else f"{k.split('.', 1)[1]} = {v}"
                     for k, v in params.items())


def validation_J(r: dict) -> float:
    """The validation J of the trial a tuning with validation runs chose (nan without them)."""
    v = r["validation"]
    return next(x["validation_J"] for x in v["candidates"] if x["trial"] == v["chosen"]) if v else float("nan")


def tuned_set_text(r: dict) -> str:
    """A two-stage tuning's chosen set for a study's document: its training J and success rate,
    calm-air figure and validation J, then its gains."""
    o = r["objective"]
    from aardock.tuning import calm_pp_text

    calm = f"calm p-p {calm_pp_text(o)} deg" if calm_pp_text(o) else "no calm-air term"
    return (f"training J {o['J']:.4f} (S = {o['success_rate']:.3f}, {calm}), validation J "
            f"{validation_J(r):.4f}; "
            f"{gains_text(r['params'])}")


def _stage1_text(first: dict) -> str:
    return (f"stage 1 reached J = {first['objective']['J']:.4f} (S = {first['objective']['success_rate']:.3f}) "
            "without the calm term, and its gains as written to 6 digits are the start below (the runs can feel "
            "the last digits: the start's J is that of the written gains)")


def two_stages(scenario, c: str, budget: int, calm, kw: dict, cached: Path, retune: bool, out=None,
               command_head: str | None = None, calm_weight: float | None = None):
    """The two stages of the realistic world (module docstring) for controller c: stage 1 without
    the calm-air term from the scenario's gains (kept in ``cached`` and reused while its tuning key
    is the same: deterministic in its arguments), stage 2 with the term (``calm``: the calm-air
    scenario) from stage 1's gains as a file writes them. ``scenario`` and ``calm`` may be
    Scenario objects (a study's variant); the header's command is ``command_head`` and what stage 1
    reached; ``calm_weight`` the calm-air term's weight in stage 2 (None: the protocol's).
    Returns (stage 1's gains and J, stage 2's tune result)."""
    from aardock.io.scenario import load_scenario
    from aardock.tuning import _updates, tune, tuning_key, written_params

    base = load_scenario(scenario) if isinstance(scenario, (str, Path)) else scenario
    key = tuning_key([base, *kw.get("also_train_on", ())], c)
    first = json.loads(cached.read_text()) if cached.is_file() and not retune else {}
    if first.get("key") != key:
        first = tune(base, c, budget, **kw)
        first = {"key": key, **{k: first[k] for k in ("params", "start", "objective")}}
        cached.parent.mkdir(parents=True, exist_ok=True)
        cached.write_text(json.dumps(first))
    # as stage1.toml writes them (6 significant digits): the header's two commands start stage 2
    # from the same gains
    start = base.with_updates(controller={"kind": c, **_updates(written_params(first["params"]))})
    command = command_head + _stage1_text(first) if command_head is not None else None
    weight = {} if calm_weight is None else {"calm_weight": calm_weight}
    r = tune(start, c, budget, out=out, command=command, calm_on=calm, **weight, **kw)
    return first, r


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
    ap.add_argument("--retune", action="store_true",
                    help="tune stage 1 again instead of reusing build/tune_all/ (same budget and runs)")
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
            one = (f"aardock tune {scenario} --controller {c} --budget {a.budget} --train-seeds {a.train_runs} "
                   f"--train-seed {TRAIN_SEED}{also_arg}{val}")
            kw = dict(train_runs=a.train_runs, train_seed=TRAIN_SEED, workers=a.workers, progress=False,
                      also_train_on=also, validate_runs=a.validate_runs, validate_top=a.validate_top)
            calm = CALM_ON[world]
            prefix = (f"PYTHONPATH=src python scripts/tune_all.py --budget {a.budget} --train-runs {a.train_runs}"
                      f"{val}{only}")
            if calm is None:
                r = tune(scenario, c, a.budget, out=out, command=f"{prefix} ({one})", **kw)
            else:
                cached = CACHE / f"{world}-{c}-b{a.budget}-t{a.train_runs}-v{a.validate_runs}-{a.validate_top}.json"
                head = (f"{prefix}, in two stages of {a.budget} trials (stage 1: {one} --out stage1.toml; stage 2, "
                        f"from stage 1's gains: {one.replace(f'tune {scenario} ', 'tune stage1.toml ')} --calm-on "
                        f"{calm}); ")
                first, r = two_stages(scenario, c, a.budget, calm, kw, cached, a.retune, out=out, command_head=head)
                print(f"{world} {c}, stage 1: J {first['start']['J']:.4f} -> {first['objective']['J']:.4f}",
                      flush=True)
            summary[f"{world}/{c}"] = {"start": r["start"], "best": r["objective"], "params": r["params"],
                                       "validation": r["validation"], "elapsed_s": r["elapsed_s"],
                                       "trials": r["trials"], "trial_params": r["trial_params"]}
            print(f"{world} {c}: J {r['start']['J']:.4f} -> {r['objective']['J']:.4f} (success "
                  f"{r['start']['success_rate']:.2f} -> {r['objective']['success_rate']:.2f}) in "
                  f"{r['elapsed_s']:.0f} s", flush=True)
    json.dump(summary, sys.stdout, indent=1, default=float)


if __name__ == "__main__":
    main()
