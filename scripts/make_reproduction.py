"""Generate docs/REPRODUCTION.md (and docs/figures/) from real runs. Never edit the output by hand.

    PYTHONPATH=src python scripts/make_reproduction.py [--campaign-runs 200] [--workers 2]

Runs: the drogue alone in both cases; both controllers in both cases with the shipped (tuned)
gains, with figures; both controllers with the paper's gains as printed; a Monte-Carlo campaign
per case for the docking success rates.
"""

from __future__ import annotations

import argparse
import math
import pickle
import platform
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]


def fmt(v, f="{:.3f}"):
    if v is None or (isinstance(v, float) and not math.isfinite(v)):
        return "-"
    return f.format(v)


def claim_cells(out_dir) -> dict:
    """Per controller, from a campaign's per-run table: success (R <= R0 over the window, not
    diverged), R_max <= 0.105 m (the paper's case-1 figure), and, paired by run (same seed and
    draws), BHOSM's ITAE below FLC's in both y and z (a diverged BHOSM run fails the claim; a
    diverged FLC run beside a completed BHOSM run passes it). Counts and Wilson 95 % intervals."""
    import pandas as pd

    from aardock.campaign import wilson_interval

    df = pd.read_csv(out_dir / "table.csv")
    df = df[df["status"] != "failed"].drop_duplicates(["controller", "run_id"], keep="last")
    out = {}
    for k, g in df.groupby("controller"):
        ok = (~g["diverged"]) & (g["time_outside_R0_s"] == 0)
        tight = (~g["diverged"]) & (g["R_max_m"] <= 0.105)
        n = len(g)
        out[k] = {"n": n, "success": int(ok.sum()), "success_ci": wilson_interval(int(ok.sum()), n),
                  "tight": int(tight.sum()), "tight_ci": wilson_interval(int(tight.sum()), n),
                  "diverged": int(g["diverged"].sum()),
                  "aileron_pp_median_deg": float(g["aileron_pp_deg"].median())
                  if "aileron_pp_deg" in g else math.nan}
    b = df[df.controller == "bhosm"].set_index("run_id")
    f = df[df.controller == "flc"].set_index("run_id")
    ids = b.index.intersection(f.index)
    b, f = b.loc[ids], f.loc[ids]
    better = (~b["diverged"]) & (f["diverged"] | ((b["itae_y"] < f["itae_y"]) & (b["itae_z"] < f["itae_z"])))
    out["itae"] = {"n": len(ids), "bhosm_better": int(better.sum()),
                   "ci": wilson_interval(int(better.sum()), len(ids))}
    return out


def _aiding_radps() -> float:
    """The realistic world's aided-velocity crossover, as its scenarios set it (rad/s)."""
    from aardock.io.scenario import load_scenario

    return load_scenario("case1-light-real").navigation.velocity_crossover_radps


def claims_section(cases, real_cases, claims, calm, paper_runs, real_runs) -> list[str]:
    """Section 7: each claim of the paper in both worlds, and the calm-air control activity."""
    def cell(n_ok, n, ci):
        return f"{n_ok / n:.3f} ({n_ok}/{n}) [{ci[0]:.3f}, {ci[1]:.3f}]"

    L = ["## 7. The paper's claims in the paper's world and in the realistic world", "",
         "World **paper**: the idealised runs of sections 2-4 (ideal actuators and sensors, the "
         "paper's App. A aerodynamics, control every 20 ms step without delay). World "
         "**realistic**: the `*-real` scenarios, the same cases (same gains, but for the observers "
         "run once per controller step, section 6: the controllers are not retuned here) with "
         "rate-limited servos and engine spool lags "
         "(`data/actuators/servo-stevens-lewis.toml`), the cited sensor suite "
         "(`data/sensors/realistic-receiver.toml`: noise, bias, bias walk, lags, latency, update "
         "rates; the wind is estimated from the sensors), Roskam's alpha-dot and speed "
         "derivatives in the truth plant, a 50 Hz controller with one frame (20 ms) of "
         "computation delay, the shared navigation filter between the sensors and every "
         f"controller (the CG velocity aided by the IMU's accelerometers below {_aiding_radps():g} rad/s, the "
         "pre-contact station aligned with the drogue as the receiver sees it, and "
         "the cascade's drogue command position and rate from Han's TD, as the paper has it, or from "
         "the filter's drogue state, as each tuned set chose; the base scenarios start from the TD); "
         "`*-mil-real` at the MIL-F-8785C intensities. "
         f"{paper_runs} runs per controller in the paper's world and {real_runs} in the realistic "
         "world, campaign seed 2026 (the same turbulence seeds for both controllers); rate "
         "(successes/runs) [Wilson 95 %].", "",
         "| world | scenario | claim | BHOSM | FLC |", "|---|---|---|---|---|"]
    for c in cases + real_cases:
        world = "realistic" if c.endswith("-real") else "paper"
        cl = claims[c]
        b, f = cl["bhosm"], cl["flc"]
        L.append(f"| {world} | {c} | inside R0 = 0.3 m over 30-100 s, no divergence | "
                 f"{cell(b['success'], b['n'], b['success_ci'])} | {cell(f['success'], f['n'], f['success_ci'])} |")
        if c.startswith("case1"):
            L.append(f"| {world} | {c} | R_max <= 0.105 m (paper's case 1) | "
                     f"{cell(b['tight'], b['n'], b['tight_ci'])} | {cell(f['tight'], f['n'], f['tight_ci'])} |")
        it = cl["itae"]
        L.append(f"| {world} | {c} | BHOSM ITAE y and z below FLC's, same seed | "
                 f"{cell(it['bhosm_better'], it['n'], it['ci'])} | - |")
        L.append(f"| {world} | {c} | diverged runs | {b['diverged']}/{b['n']} | {f['diverged']}/{f['n']} |")
    L += ["", "### Calm-air control activity (no turbulence; wake and bow wave on)", "",
          "Over the metrics window 30-100 s of `case1-light` without turbulence (paper's world) "
          "and of `still-air-real`: peak-to-peak of the applied surface positions and their "
          "largest rate.", "",
          "| world | controller | aileron p-p (deg) | elevator p-p (deg) | rudder p-p (deg) | "
          "max aileron rate (deg/s) | max elevator rate (deg/s) | max rudder rate (deg/s) | R_max (m) | diverged |",
          "|---|---|---|---|---|---|---|---|---|---|"]
    for world, runs in calm.items():
        for k, m in runs.items():
            L.append(f"| {world} | {k} | {fmt(m.get('aileron_pp_deg'), '{:.2f}')} | "
                     f"{fmt(m.get('elevator_pp_deg'), '{:.2f}')} | {fmt(m.get('rudder_pp_deg'), '{:.2f}')} | "
                     f"{fmt(m.get('max_aileron_rate_dps'), '{:.1f}')} | "
                     f"{fmt(m.get('max_elevator_rate_dps'), '{:.1f}')} | "
                     f"{fmt(m.get('max_rudder_rate_dps'), '{:.1f}')} | {fmt(m.get('R_max_m'))} | "
                     f"{_diverged(m)} |")
    L += ["", "A diverged calm-air run's activity covers the samples it ran (none when it diverged "
          "before the window). The realistic numbers are the baseline the controller work (LQR, "
          "ADRC, a BHOSM that honours actuator limits) must beat; section 8 shows which part of "
          "the realistic world breaks the untuned controllers.", ""]
    return L


def _diverged(m) -> str:
    return f"at {m['divergence_time_s']:.1f} s" if m["diverged"] else "no"


TUNED_ON = {"paper": "case2-moderate", "realistic": "case2-moderate-real"}
EVAL = {"paper": ["case1-light", "case2-moderate", "case1-light-mil", "case2-moderate-mil"],
        "realistic": ["case1-light-real", "case2-moderate-real", "case1-light-mil-real", "case2-moderate-mil-real"]}
COMPARED = ("bhosm", "flc", "lqr", "adrc")
DOCK_SCENARIOS = ("case1-light-dock", "case2-moderate-dock", "case1-light-dock-real", "case2-moderate-dock-real")
EVAL_SEED = 2026


def _tuned_controller(world: str, c: str):
    """The controller section of the shipped tuned set (scripts/tune_all.py), or None."""
    from aardock.io.scenario import load_scenario, scenario_names

    name = f"{TUNED_ON[world]}-{c}-tuned"
    if name not in scenario_names():
        return None
    return load_scenario(name).model_dump(exclude_unset=True)["controller"]


def _tuned_arm_tau(c: str) -> float | None:
    """The eq-12 probe-arm time constant [s] of controller c's realistic tuned set, or None."""
    ctrl = _tuned_controller("realistic", c)
    return None if ctrl is None else ctrl.get("gains", {}).get("probe_arm_tau_s")


def compare_tuned(runs: int, workers: int, still_paper) -> dict:
    """Section 9: each controller's tuned set on held-out seeds (campaign seed 2026) in every
    scenario of its world, and in calm air."""
    from aardock.campaign import run_campaign
    from aardock.io.results import metrics_of
    from aardock.io.scenario import load_scenario
    from aardock.sim import simulate
    from aardock.tuning import disjoint_seeds

    # neither the training runs (seed 1000) nor the validation runs (1001) share a seed with these
    assert disjoint_seeds(1000, 200, EVAL_SEED, runs) and disjoint_seeds(1001, 200, EVAL_SEED, runs)
    out = {}
    for world, scenarios in EVAL.items():
        for c in COMPARED:
            ctrl = _tuned_controller(world, c)
            if ctrl is None:
                continue
            for sname in scenarios:
                scn = load_scenario(sname).with_updates(name=f"{sname}-{c}-tuned-eval", controller=ctrl)
                res = run_campaign(scn, runs, (c,), workers=workers, seed=EVAL_SEED, batch=20, progress=False,
                                   out_dir=ROOT / "build" / "comparison" / f"{sname}-{c}", force=True)
                out[(world, sname, c)] = res["controllers"][c] | {"table": res["table"]}
            calm = still_paper if world == "paper" else load_scenario("still-air-real")
            out[(world, "calm", c)] = metrics_of(simulate(calm.with_updates(controller=ctrl), c, log=False))
    return out


def tuning_headers() -> list[str]:
    """Per world, the budget, training-run and validation lines of the shipped tuned sets'
    headers (``aardock.tuning.tuned_scenario_toml``), one bullet per distinct line."""
    from aardock.io.datafiles import data_path

    L = []
    for world, scenario in TUNED_ON.items():
        lines = []
        for c in COMPARED:
            try:
                text = Path(data_path("scenarios", f"{scenario}-{c}-tuned")).read_text()
            except (OSError, ValueError):
                continue
            for line in text.splitlines():
                if line.startswith(("# Budget", "# Chosen")):
                    body = line[2:]
                    if line.startswith("# Chosen"):
                        body = f"{c.upper()}: " + body.split("; the tuned J above")[0].rstrip(".") + "."
                    if body not in lines:
                        lines.append(body)
        if lines and not any(b.split(": ", 1)[-1].startswith("Chosen") for b in lines):
            lines.append("the shipped trial is the best on the training runs (no validation runs)")
        L += [f"- {world}: {b}" for b in lines]
    return L


def comparison_section(cmp: dict, runs: int) -> list[str]:
    import pandas as pd

    L = ["## 9. Controllers compared fairly: BHOSM, FLC, LQR, ADRC", "",
         "Every controller's free gains were tuned by the same protocol (`aardock.tuning`, run by "
         "`scripts/tune_all.py`; free gains, `aardock.tuning.free_gains`: for BHOSM and FLC the "
         "loop gains H1-H3 and H_vk, the drogue feedforward order and the Gamma of each observer "
         "without a boundary layer (fixed for the others: a budget choice, measured), plus "
         "FLC's rate-loop gain H4 and BHOSM's super-twisting constant and boundary layer; every field "
         "of LQR's section; ADRC's five loop bandwidths w_c, its observer ratio and the drogue "
         "feedforward order; for BHOSM, FLC "
         "and ADRC, which fly the same eq-14 position loop, the weight of the drogue command's rate "
         "fed forward there (1: the paper; LQR feeds forward none) and, in the realistic world, the "
         "source of the drogue command (`drogue_rate`: Han's TD, the paper, or the navigation "
         "filter's drogue state), and the time constant of eq 12's probe-arm low-pass (our departure, "
         "2 s before it was free); a test requires "
         "each to change a run): the "
         "same relative ranges (x1/4 to x4 of the starting gains, log "
         "scale; structural integers and that weight over their whole range, a choice as the index "
         "of its option), Optuna's CMA-ES with "
         "the same budget within "
         "a world, the same objective J = (1 - success) + 0.1 median(min(R_max, 3 m))/R0 + 0.1 mean "
         "surface rate (aileron, elevator and rudder) + fraction of runs diverged + mean fraction of the run "
         "lost to divergence, on "
         "training runs of campaign seed 1000 in `case2-moderate` (paper's world) or in both "
         "`case2-moderate-real` and `case1-light-real` (realistic world: in the moderate case alone no "
         "controller docks in any training run, so the success term would be flat), and in the realistic "
         "world + 0.025 mean calm-air peak to peak (aileron + elevator + rudder) / 0.5 deg over one "
         "`still-air-real` run of the same seed (0.5 deg: the calm-air aileron target asked of BHOSM; "
         "`aardock tune --calm-on`). The rudder is counted in both terms since the sets tuned without it "
         "shipped a realistic LQR set whose calm-air rudder swung 16.2 deg at the servo's 120 deg/s rate "
         "limit (`docs/RUDDER-ACTIVITY.md`, measured on those sets). Budget, training "
         "runs and the choice of the shipped trial, per world, as the tuned files' headers say:", ""]
    L += tuning_headers()
    L += ["", "The tuned sets ship as "
          "`<scenario>-<controller>-tuned` scenario files (command, budget, seeds and objective in "
         f"their headers). Judged here on {runs} held-out runs per cell (campaign seed {EVAL_SEED}; "
         "no turbulence seed shared with the training or validation runs, checked), success = R <= R0 "
         "= 0.3 m over 30-100 s and no divergence, Wilson 95 %. The calm-air columns are one run "
         "without turbulence (wake "
         "and bow wave on): `case1-light` without turbulence in the paper's world, `still-air-real` "
         "in the realistic one.", "",
         "| world | scenario | controller | success [Wilson 95 %] | R_max median (m) | R_max p95 (m) | "
         "diverged | calm-air aileron p-p (deg) | calm-air rms aileron rate (deg/s) | "
         "rms aileron rate (deg/s, median) | calm-air rudder p-p (deg) | calm-air rms rudder rate (deg/s) | "
         "rms rudder rate (deg/s, median) |",
         "|---|---|---|---|---|---|---|---|---|---|---|---|---|"]
    n_header = len(L)
    for (world, sname, c), s in cmp.items():
        if sname == "calm":
            continue
        m = cmp.get((world, "calm", c), {})
        df = pd.read_csv(Path(s["table"]).parent / "table.csv")
        rate, rudder_rate = (df[k].median() if k in df else math.nan
                             for k in ("rms_aileron_rate_dps", "rms_rudder_rate_dps"))
        L.append(f"| {world} | {sname} | {c} | {s['success_rate']:.3f} ({s['successes']}/{s['runs']}) "
                 f"[{s['wilson95'][0]:.3f}, {s['wilson95'][1]:.3f}] | {fmt(s['R_max_median_m'])} | "
                 f"{fmt(s['R_max_p95_m'])} | {s['diverged']} | {fmt(m.get('aileron_pp_deg'), '{:.2f}')} | "
                 f"{fmt(m.get('rms_aileron_rate_dps'), '{:.1f}')} | {fmt(rate, '{:.1f}')} | "
                 f"{fmt(m.get('rudder_pp_deg'), '{:.2f}')} | {fmt(m.get('rms_rudder_rate_dps'), '{:.1f}')} | "
                 f"{fmt(rudder_rate, '{:.1f}')} |")
    if len(L) == n_header:
        L.append("| - | - | - | no tuned sets shipped yet (run scripts/tune_all.py) | | | | | | | | | |")
    L.append("")
    L += targets_section(cmp)
    return L


# the numbers for BHOSM in the realistic world: (scenario, minimum success rate)
SUCCESS_TARGETS = (("case1-light-real", 0.95), ("case2-moderate-real", 0.90))
CALM_AILERON_TARGET_DEG = 0.5


def targets_section(cmp: dict) -> list[str]:
    """The realistic-world numbers asked of BHOSM, each against what section 9 measured; and
    BHOSM against every tuned baseline per scenario (Wilson intervals disjoint or not)."""
    def get(sname, c):
        return cmp.get(("realistic", sname, c))

    if get("case1-light-real", "bhosm") is None:
        return []

    def rate(s):
        return f"{s['success_rate']:.3f} [{s['wilson95'][0]:.3f}, {s['wilson95'][1]:.3f}]"

    L = ["### Against the numbers asked of BHOSM (realistic world; generated from the table above)", ""]
    for sname, floor in SUCCESS_TARGETS:
        s = get(sname, "bhosm")
        if s is not None:
            ok = "reached" if s["success_rate"] >= floor else "**not reached**"
            L.append(f"- success >= {floor:.0%} in `{sname}`: {rate(s)}: {ok}.")
    s = get("case1-light-mil-real", "bhosm")
    if s is not None:
        L.append(f"- no divergence in `case1-light-mil-real`: {s['diverged']} of {s['runs']} diverged: "
                 f"{'reached' if s['diverged'] == 0 else '**not reached**'}.")
    m = cmp.get(("realistic", "calm", "bhosm"), {})
    pp = m.get("aileron_pp_deg")
    if pp is not None:
        ok = "reached" if pp <= CALM_AILERON_TARGET_DEG else "**not reached**"
        L.append(f"- calm-air (`still-air-real`) aileron peak to peak <= {CALM_AILERON_TARGET_DEG} deg over the "
                 f"metrics window: {pp:.2f} deg: {ok}.")
    for (world, sname, c), s in cmp.items():
        if world != "realistic" or sname == "calm" or c == "bhosm" or get(sname, "bhosm") is None:
            continue
        b = get(sname, "bhosm")
        if b["wilson95"][0] > s["wilson95"][1]:
            verdict = "BHOSM higher (intervals disjoint)"
        elif b["wilson95"][1] < s["wilson95"][0]:
            verdict = "**BHOSM lower** (intervals disjoint)"
        else:
            verdict = "no difference shown (intervals overlap)"
        L.append(f"- `{sname}`, BHOSM {rate(b)} against {c.upper()} {rate(s)}: {verdict}.")
    # where a baseline's rudder works far harder than BHOSM's in calm air (the objective counts it
    # since the realistic LQR set tuned without it held its rudder at the servo's rate limit)
    calm_b = cmp.get(("realistic", "calm", "bhosm"), {})
    for c in COMPARED:
        m = cmp.get(("realistic", "calm", c), {})
        rb, rc = calm_b.get("rms_rudder_rate_dps"), m.get("rms_rudder_rate_dps")
        if c == "bhosm" or rb is None or rc is None or not rc > 10 * max(rb, 0.1):
            continue
        L.append(f"- {c.upper()}'s rudder works more than ten times harder than BHOSM's in calm air, although "
                 f"the tuning objective counts it: {m['rudder_pp_deg']:.2f} deg peak to peak at {rc:.1f} deg/s rms "
                 f"(largest {m['max_rudder_rate_dps']:.0f} deg/s), against BHOSM's {calm_b['rudder_pp_deg']:.2f} deg "
                 f"at {rb:.1f} deg/s: its results above come with that rudder.")
    # where no controller docks, "no difference shown" tests nothing: say so
    for sname in sorted({k[1] for k in cmp if k[0] == "realistic" and k[1] != "calm"}):
        cells = [s for (world, name, _), s in cmp.items() if world == "realistic" and name == sname]
        best = max(s["successes"] for s in cells)
        if best <= 0.01 * min(s["runs"] for s in cells):
            L.append(f"- `{sname}`: no controller docks more than {best} of {cells[0]['runs']} runs, so the "
                     "comparison there has no power: it says that none of them docks, not which law is better.")
    now = {s: get(s, "bhosm") for s in ("case1-light-real", "case2-moderate-real", "case1-light-mil-real")}
    calm_now = cmp.get(("realistic", "calm", "bhosm"), {}).get("aileron_pp_deg")
    now_text = (", ".join(f"`{s}` {v['successes']}/{v['runs']}" for s, v in now.items() if v is not None)
                + (f", calm-air aileron {calm_now:.2f} deg" if calm_now is not None else ""))
    L += ["", "With the sets tuned before the objective counted the rudder (two versions of this section ago, "
          "same held-out runs), LQR led `case2-moderate-real` (0.686 against BHOSM's 0.036) and "
          "`case1-light-mil-real` (0.818 against 0.124), with its calm-air rudder at the servo's 120 deg/s rate "
          "limit (16.19 deg peak to peak, 48.1 deg/s rms; `docs/RUDDER-ACTIVITY.md` traces it to the relative "
          "navigation's noise in LQR's probe-error feedback). Counting the rudder in the activity and calm-air "
          "terms took both leads and that rudder. The sets of the previous version were tuned with the "
          "super-twisting observers substepped 10 times per step in the realistic world as well; on them "
          "`docs/ABLATIONS.md` found the substeps no help, so the realistic scenarios now run the observers once "
          "per controller step, as the paper does, and BHOSM and FLC were tuned again. BHOSM's set then docked "
          "`case1-light-real` 485/500, `case2-moderate-real` 0/500 and `case1-light-mil-real` 1/500 with a "
          "calm-air aileron of 1.73 deg; the set tuned without the substeps: " + now_text + " (FLC: 457, 0 and 0 "
          "of 500 then, at 1.76 deg). The objective trades docking in the moderate cases against calm air and "
          "quiet surfaces by the same weights for every controller: `docs/CALM-TRADEOFF.md` tunes BHOSM again "
          "with the calm-air weight from 0 to 3, and `docs/LIMITS-RETUNED.md` tunes case 2 alone, without the "
          "calm-air term, with the sensors or the actuators made ideal. The two-stage tuning starts stage 2 "
          "from stage 1's gains, so a gain can end up to 16 times from the scenario's value (x1/4 to x4 in each "
          "stage"
          + (f"; BHOSM's eq-12 time constant {tau:.1f} s from 2 s" if (tau := _tuned_arm_tau("bhosm")) else "")
          + "), the same for every controller."]
    ref = cmp.get(("paper", "case2-moderate", "bhosm"))

    def bhosm_below(c):
        """Is BHOSM's success below controller c's in some realistic scenario (intervals disjoint)?"""
        return any(world == "realistic" and k == c and get(sname, "bhosm") is not None
                   and get(sname, "bhosm")["wilson95"][1] < s["wilson95"][0]
                   for (world, sname, k), s in cmp.items() if sname != "calm")

    L += ["", "What limits them is measured elsewhere: `docs/REALISTIC-LIMITS.md` makes each imperfection "
          "of the realistic world ideal in turn under the realistic tuned BHOSM set (docking and the "
          "calm-air aileron alike) and measures the calm-air noise floor of the INS velocity, "
          "`docs/LIMIT-CYCLE.md` measures the calm-air oscillation against its "
          "remedies, the drogue's demanded acceleration against the receiver's is in "
          "`docs/REALISTIC-LIMITS.md`, `docs/AIDED-VELOCITY.md` flies the realistic world's "
          "accelerometer-aided velocity against the INS velocity as measured (BHOSM and LQR tuned for "
          "each), `docs/LIMITS-RETUNED.md` tunes case 2 again with the sensors or the actuators "
          "made ideal, and `docs/LATERAL-TRACKING.md` measures how far and how late each tuned set's "
          "probe follows the drogue sideways, through bank or sideslip, and tunes BHOSM with sideslip "
          "pointing (a variant, not shipped); `docs/DROGUE-ACCELERATION.md` measures the drogue "
          "acceleration fed forward with and without the relative navigation's noise and flies the "
          "navigation filter's estimates of it (a variant, not shipped), `docs/CALM-TRADEOFF.md` tunes "
          "BHOSM with more weight on calm air, `docs/TUNING-BUDGET.md` tunes BHOSM with four "
          "times the budget, `docs/RUDDER-ACTIVITY.md` measures the LQR set tuned before the rudder was "
          "counted (its calm-air rudder at the servo's rate limit, driven by the relative navigation's noise: "
          "the reason the objective counts it), and `docs/ABLATIONS.md`'s last table reverts each earlier "
          "departure on the realistic tuned sets."
          + (" Where BHOSM is below LQR (the list above), "
             "`docs/LATERAL-TRACKING.md` measures where they differ: LQR's probe follows the drogue sideways sooner "
             "and further, through sideslip as well as bank, where BHOSM's cascade turns only through bank "
             "(beta_k* = 0, the paper's), behind the roll loop; BHOSM tuned with sideslip pointing docks more "
             "case-2 runs there, far fewer than LQR." if bhosm_below("lqr") else "")
          + " Some of these studies were measured on earlier tuned sets (before the objective counted the "
          "rudder, or before the realistic world ran the observers once per step), and each of those says so "
          "at its top: what it "
          "measures is what those sets did, and its script's --write measures it again with the sets judged "
          "above."
          + (f" In the paper's world, with every actuator, sensor and delay ideal, the tuned BHOSM docks "
             f"{rate(ref)} of `case2-moderate` runs (table above): the case-2 realistic target of "
             f"{SUCCESS_TARGETS[1][1]:.0%} is above what the method reaches there with nothing imperfect."
             if ref and ref["wilson95"][1] < SUCCESS_TARGETS[1][1] else ""), ""]
    return L


ABLATION_DOCK_RUNS = 200  # the breakaway ablation: the first runs (same seeds) of section 10's


def docking_campaigns(runs: int, workers: int) -> dict:
    """Section 10: every controller with its world's tuned set (section 9) in each docking
    scenario, on the held-out seeds (campaign seed 2026), with the breakaway as shipped
    ("hold"), and as an ablation its first ABLATION_DOCK_RUNS runs with the receiver tracking
    the drogue while it opens ("track"). Returns {(scenario, breakaway): {"controllers":
    {name: summary with "diverged_after_capture", and "ablation": (captured, diverged, runs)
    over the ablation's runs}}}."""
    from aardock.campaign import read_table, run_campaign
    from aardock.io.scenario import load_scenario

    out = {}
    for sname in DOCK_SCENARIOS:
        world = "realistic" if sname.endswith("-real") else "paper"
        for breakaway in ("hold", "track"):
            row = {}
            n = runs if breakaway == "hold" else min(runs, ABLATION_DOCK_RUNS)
            for c in COMPARED:
                ctrl = _tuned_controller(world, c)
                scn = load_scenario(sname).with_updates(name=f"{sname}-{c}-tuned-{breakaway}",
                                                        docking={"breakaway": breakaway},
                                                        **({"controller": ctrl} if ctrl else {}))
                res = run_campaign(scn, n, (c,), workers=workers, seed=EVAL_SEED, batch=20, progress=False,
                                   out_dir=ROOT / "build" / "docking" / f"{sname}-{c}-{breakaway}", force=True,
                                   mode="dock")
                t = read_table(Path(res["table"]).parent)
                div, cap = t["diverged"].astype(bool), t["captured"].astype(bool)
                first = (t["run_id"] < min(runs, ABLATION_DOCK_RUNS)).to_numpy()
                row[c] = res["controllers"][c] | {
                    "diverged_after_capture": int((div & cap).sum()),
                    "ablation": (int(cap[first].sum()), int(div[first].sum()), int(first.sum()))}
            out[(sname, breakaway)] = {"controllers": row}
    return out


def docking_section(camps: dict, runs: int) -> list[str]:
    """Section 10: the docking event (pre-contact, closure at 1.5 m/s, contact, capture or miss,
    breakaway and retry), capture rates per attempt and within the attempts, and the breakaway
    ablation (``docking_campaigns``)."""
    L = ["## 10. The docking event: capture rates (not measured in the paper)", "",
         f"`case1-light-dock` and `case2-moderate-dock` (paper's world) and their realistic variants "
         "`*-dock-real` (the cases' turbulence), each controller with its world's tuned set of section 9 "
         "(the realistic world's for `*-dock-real`: the paper's gains diverge there, section 8), "
         f"{runs} runs per controller, campaign seed "
         f"{EVAL_SEED}, `aardock campaign ... --mode dock`. A run closes on the drogue from the "
         "pre-contact station at the commanded closing speed; contact at the coupling plane is a "
         "capture inside the capture radius, a miss otherwise; a miss or an abort is followed by a "
         "breakaway and another attempt, up to the scenario's attempts (3). While it opens the "
         "receiver holds the y-z it had when the breakaway began (`docking.breakaway = \"hold\"`). "
         "Wilson 95 % intervals; the radial miss is over every contact. Diverged: of all runs; "
         "after capture: of those, the runs that had captured (for example the hose and coupling "
         "overloaded, beyond 40 kN, when the receiver falls back beyond the reel's full trail).", "",
         "| scenario | controller | captured within the attempts | first attempt | miss median (m) | "
         "miss p95 (m) | time to capture median (s) | peak hose tension max (N) | max hose slack max (m) "
         "| diverged | after capture |", "|---|---|---|---|---|---|---|---|---|---|---|"]
    for (c, breakaway), camp in camps.items():
        if breakaway != "hold":
            continue
        for k, s in camp["controllers"].items():
            w, w1 = s["capture_rate_wilson95"], s["capture_rate_first_attempt_wilson95"]
            L.append(f"| {c} | {k} | {s['capture_rate']:.3f} ({s['captures']}/{s['evaluated']}) "
                     f"[{w[0]:.3f}, {w[1]:.3f}] | {s['capture_rate_first_attempt']:.3f} [{w1[0]:.3f}, "
                     f"{w1[1]:.3f}] | {fmt(s['miss_median_m'])} | {fmt(s['miss_p95_m'])} | "
                     f"{fmt(s['time_to_capture_median_s'], '{:.2f}')} | "
                     f"{fmt(s['peak_hose_tension_max_N'], '{:.0f}')} | "
                     f"{fmt(s['max_hose_slack_max_m'])} | {s['diverged']} | {s['diverged_after_capture']} |")
    from aardock.campaign import wilson_interval

    n_abl = min(runs, ABLATION_DOCK_RUNS)
    L += ["", "### The breakaway: hold the y-z, or keep tracking the drogue (ablation)", "",
          f"The first {n_abl} runs above (the same seeds) again with `docking.breakaway = \"track\"`: while "
          "it opens the receiver keeps following the drogue, nose alongside it, where the strike and the "
          "receiver's own bow wave set the drogue swinging.", "",
          "| scenario | controller | captured, hold | captured, track | diverged, hold | diverged, track |",
          "|---|---|---|---|---|---|"]
    for (c, breakaway), camp in camps.items():
        if breakaway != "hold" or (c, "track") not in camps:
            continue
        for k, s in camp["controllers"].items():
            t = camps[(c, "track")]["controllers"][k]
            cap_h, div_h, n_h = s["ablation"]
            cap_t, div_t, n_t = t["ablation"]
            wh, wt = wilson_interval(cap_h, n_h), wilson_interval(cap_t, n_t)
            L.append(f"| {c} | {k} | {cap_h}/{n_h} [{wh[0]:.3f}, {wh[1]:.3f}] | "
                     f"{cap_t}/{n_t} [{wt[0]:.3f}, {wt[1]:.3f}] | {div_h} | {div_t} |")
    L += ["", "Miss scatter at the coupling plane (capture and canopy radii marked): "
          "`build/docking/<scenario>-<controller>-hold/miss_scatter.png` after a regeneration.", ""]
    return L


def realism_ablation(still) -> dict:
    """Each realism option alone, in calm air (case1-light without turbulence; wake and bow
    wave on), both controllers: which one breaks the controllers tuned in the paper's world."""
    from aardock.io.results import metrics_of
    from aardock.sensing.spec import SENSOR_FIELDS, load_sensor_data
    from aardock.sim import simulate

    suite = load_sensor_data("realistic-receiver")
    variants = {"none (paper's world)": {},
                "servo actuators and engine lags": {"actuators": {"model": "servo-stevens-lewis"}},
                "full aerodynamics": {"receiver": {"aerodynamics": "full"}},
                "one-frame computation delay": {"controller": {"computation_delay_s": 0.02}},
                "the whole sensor suite": {"sensors": {"model": "realistic-receiver"}}}
    for name in SENSOR_FIELDS:
        variants[f"sensor {name} alone"] = {"sensors": {name: suite[name].model_dump()}}
    return {v: {k: metrics_of(simulate(still.with_updates(**upd), k, log=False)) for k in ("bhosm", "flc")}
            for v, upd in variants.items()}


def ablation_section(ablation) -> list[str]:
    L = ["## 8. What breaks the paper-tuned controllers in the realistic world", "",
         "Calm air (`case1-light` without turbulence; wake and bow wave on), one realism option "
         "at a time on top of the paper's world, tracking from 30 s; R_max over 30-100 s and the "
         "aileron's peak-to-peak, or the divergence time.", "",
         "| realism option alone | BHOSM R_max (m) | BHOSM aileron p-p (deg) | BHOSM diverged | "
         "FLC R_max (m) | FLC aileron p-p (deg) | FLC diverged |", "|---|---|---|---|---|---|---|"]
    for v, runs in ablation.items():
        b, f = runs["bhosm"], runs["flc"]
        L.append(f"| {v} | {fmt(b.get('R_max_m'))} | {fmt(b.get('aileron_pp_deg'), '{:.2f}')} | {_diverged(b)} | "
                 f"{fmt(f.get('R_max_m'))} | {fmt(f.get('aileron_pp_deg'), '{:.2f}')} | {_diverged(f)} |")
    L += ["", "Reading the table (measured above, not tuned toward): the full aerodynamics barely "
          "move either controller in calm air. The servos alone turn BHOSM's calm-air aileron "
          "activity into a rate-limited limit cycle and make FLC diverge. What neither survives "
          "is the position sensing: the relative navigation (2 cm noise, 60 ms late at 25 Hz) or the "
          "INS position (3 cm noise, 25 Hz, one step late, drifting) alone diverges both; "
          "attitude, rates and air data alone are harmless. The cascade's inner loops were tuned "
          "in a world where every signal is exact and current. Retuning, delay-aware estimation "
          "and a cascade that honours the actuator "
          "limits belong to the controller work; here the controllers are as the paper's world "
          "tuned them.", ""]
    return L


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--campaign-runs", type=int, default=200)
    ap.add_argument("--workers", type=int, default=2)
    ap.add_argument("--claims-runs", type=int, default=200,
                    help="runs per controller and realistic scenario of section 7")
    ap.add_argument("--dock-runs", type=int, default=500,
                    help="runs per controller and docking scenario of section 10")
    ap.add_argument("--compare-runs", type=int, default=500,
                    help="held-out runs per controller and scenario of section 9")
    ap.add_argument("--reuse-runs", action="store_true",
                    help="render the text from the runs the last call kept under build/reproduction/, if the "
                    "package's files and these options are the same as then (to fix only the text)")
    a = ap.parse_args()
    key = _runs_key(a)
    kept = ROOT / "build" / "reproduction" / "runs.pkl"
    if a.reuse_runs:
        saved = pickle.loads(kept.read_bytes()) if kept.is_file() else {}
        if saved.get("key") != key:
            raise SystemExit(f"no runs kept for this package and these options at {kept}: run without --reuse-runs")
        render(a, saved["results"], reused=True)
        return
    results = compute(a)
    kept.parent.mkdir(parents=True, exist_ok=True)
    kept.write_bytes(pickle.dumps({"key": key, "results": results}))
    render(a, results, reused=False)


def _runs_key(a) -> str:
    """What the runs depend on: every file of the package (code and data) and the run counts."""
    import hashlib

    h = hashlib.sha256(repr((a.campaign_runs, a.claims_runs, a.dock_runs, a.compare_runs)).encode())
    src = ROOT / "src" / "aardock"
    for f in sorted(src.rglob("*")):
        if f.is_file() and f.suffix in (".py", ".toml"):
            h.update(str(f.relative_to(src)).encode())
            h.update(f.read_bytes())
    return h.hexdigest()


def compute(a) -> dict:
    """Every run behind the document (and its figures, written here)."""
    from aardock.analysis.plots import comparison_figures
    from aardock.campaign import run_campaign
    from aardock.io.results import metrics_of
    from aardock.io.scenario import load_scenario
    from aardock.sim import build, drogue_statistics, simulate, simulate_drogue

    t_start = time.perf_counter()
    figdir = ROOT / "docs" / "figures"
    cases = ["case1-light", "case2-moderate"]
    drogue, tuned, paper_gains, camp, mil = {}, {}, {}, {}, {}
    for c in cases + [f"{c}-mil" for c in cases]:
        scn = load_scenario(c)
        d = simulate_drogue(scn)
        drogue[c] = drogue_statistics(d["t"], d["drogue"], scn.timing.metrics_start_s)
    for c in cases:
        scn = load_scenario(c)
        runs = {}
        for k in ("bhosm", "flc"):
            res = simulate(scn, k, setup=build(scn))
            runs[k] = (res, metrics_of(res))
        tuned[c] = {k: m for k, (_, m) in runs.items()}
        comparison_figures(runs, figdir / c)
        mil[c] = {k: metrics_of(simulate(load_scenario(f"{c}-mil"), k)) for k in ("bhosm", "flc")}
        pg = load_scenario(f"{c}-paper-gains")
        paper_gains[c] = {k: metrics_of(simulate(pg, k)) for k in ("bhosm", "flc")}
        out = ROOT / "build" / "reproduction-campaign" / c
        camp[c] = run_campaign(c, a.campaign_runs, ("bhosm", "flc"), workers=a.workers,
                               out_dir=out, seed=2026, batch=20, progress=False, force=True)
    # section 7: the paper's claims in the realistic world (the paper's world: the campaigns above)
    real_cases = ["case1-light-real", "case2-moderate-real", "case1-light-mil-real", "case2-moderate-mil-real"]
    claims = {c: claim_cells(ROOT / "build" / "reproduction-campaign" / c) for c in cases}
    for c in real_cases:
        out = ROOT / "build" / "reproduction-campaign" / c
        camp[c] = run_campaign(c, a.claims_runs, ("bhosm", "flc"), workers=a.workers,
                               out_dir=out, seed=2026, batch=20, progress=False, force=True)
        claims[c] = claim_cells(out)
    calm = {}
    still_paper = load_scenario("case1-light").with_updates(name="still-air-paper", flows={"turbulence": "none"})
    for label, scn in (("paper", still_paper), ("realistic", load_scenario("still-air-real"))):
        calm[label] = {k: metrics_of(simulate(scn, k, log=False)) for k in ("bhosm", "flc")}
    ablation = realism_ablation(still_paper)
    comparison = compare_tuned(a.compare_runs, a.workers, still_paper)
    docking = docking_campaigns(a.dock_runs, a.workers)
    elapsed = time.perf_counter() - t_start
    return dict(drogue=drogue, tuned=tuned, paper_gains=paper_gains, camp=camp, mil=mil, claims=claims, calm=calm,
                ablation=ablation, comparison=comparison, docking=docking, elapsed=elapsed)


def render(a, r: dict, reused: bool) -> None:
    """docs/REPRODUCTION.md from the runs (``compute``)."""
    from aardock import __version__
    from aardock.analysis.report import paper_case
    from aardock.io.scenario import load_scenario

    drogue, tuned, paper_gains, camp, mil = r["drogue"], r["tuned"], r["paper_gains"], r["camp"], r["mil"]
    claims, calm, ablation, comparison, docking = r["claims"], r["calm"], r["ablation"], r["comparison"], r["docking"]
    elapsed = r["elapsed"]
    cases = ["case1-light", "case2-moderate"]
    real_cases = ["case1-light-real", "case2-moderate-real", "case1-light-mil-real", "case2-moderate-mil-real"]
    how = " (this text re-rendered from those runs, kept)" if reused else ""
    L = ["# Reproduction of Su et al. (2018) with aardock", "",
         f"Generated by `scripts/make_reproduction.py` (aardock {__version__}, Python "
         f"{platform.python_version()}) from real runs in {elapsed:.0f} s{how}. Do not edit by hand.", "",
         "Paper: Z. Su, H. Wang, N. Li, Y. Yu, J. Wu, *Exact docking flight controller for "
         "autonomous aerial refueling with back-stepping based high order sliding mode*, MSSP 101 "
         "(2018) 338-360. Paper numbers are read off its figures and Table 1 "
         "(docs/notes/paper-guide.md).", "",
         "## 1. Drogue motion, hose alone (paper Figs 4 and 12)", "",
         "| scenario | turbulence sigma (m/s) | y range (m) | paper | z range (m) | paper | mean y (m) | mean z (m) |",
         "|---|---|---|---|---|---|---|---|"]
    for c in cases + [f"{c}-mil" for c in cases]:
        s, p = drogue[c], paper_case(c)
        sig = load_scenario(c).flows.turbulence_sigma_mps
        L.append(f"| {c} | {sig if sig is not None else 'MIL-F-8785C'} | {s['y_range_m']:.3f} | "
                 f"{p['drogue_y_range_m']} | {s['z_range_m']:.3f} | {p['drogue_z_range_m']} | "
                 f"{s['mean_y_m']:.3f} | {s['mean_z_m']:.3f} |")
    rat = {c: (drogue[c]["y_range_m"] / paper_case(c)["drogue_y_range_m"],
               drogue[c]["z_range_m"] / paper_case(c)["drogue_z_range_m"]) for c in drogue}
    shipped = [v for c in cases for v in rat[c]]
    mils = [v for c in cases for v in rat[f"{c}-mil"]]
    L += ["", "Max - min of the drogue centre over 30-100 s, receiver held at its pre-contact "
          "station (bow wave on), frozen Dryden field, tanker wake (assumed 100 t KC-135R). The "
          "paper's settled drogue is at (y, z) = (-17.8, -6999.6) m; the pod is placed so that ours "
          "settles there.", "",
          f"With the MIL-F-8785C intensities at 7000 m (light 0.94, moderate 2.10 m/s; `*-mil` "
          f"scenarios) our drogue moves {min(mils):.1f}-{max(mils):.1f} times as far as the paper's. "
          "The paper's own turbulence plots (Figs 3a, 11a) peak at about +-1 and +-2 m/s per axis, "
          "well below a MIL record of those intensities (peaks ~3 sigma). The shipped `case1-light` "
          "and `case2-moderate` therefore set sigma = 0.5 and 1.0 m/s, which gives drogue ranges "
          f"{min(shipped):.1f}-{max(shipped):.1f} times the paper's; all docking results below use "
          "them unless marked MIL. The paper's hose (its ref. [43]) is not published; ours is the "
          "RflySimAAR-derived 15 m hose (4.1 kg/m, 29.5 kg drogue, CD 0.8; normal drag coefficient 1.2 "
          "assumed).", ""]
    L += ["## 2. Docking, shipped (tuned) gains (paper Figs 5-18, ITAE)", ""]
    for c in cases:
        p = paper_case(c)
        L += [f"### {c}", "",
              "| controller | R_max (m) | paper | time R > R0 (s) | ITAE y | paper | ITAE z | paper | "
              "ITAE Vk | paper | rms aileron (deg) | TV aileron (deg) | diverged |",
              "|---|---|---|---|---|---|---|---|---|---|---|---|---|"]
        for k, m in tuned[c].items():
            pk = p[k]
            L.append(f"| {k} | {fmt(m['R_max_m'], '{:.4f}')} | {fmt(pk['R_max_m'])} | "
                     f"{fmt(m['time_outside_R0_s'], '{:.2f}')} | {fmt(m['itae_y'], '{:.1f}')} | "
                     f"{pk['itae_y']} | {fmt(m['itae_z'], '{:.1f}')} | {pk['itae_z']} | "
                     f"{fmt(m['itae_vk'], '{:.2f}')} | {pk['itae_vk']} | "
                     f"{fmt(math.degrees(m.get('rms_aileron', math.nan)), '{:.2f}')} | "
                     f"{fmt(math.degrees(m.get('tv_aileron', math.nan)), '{:.0f}')} | {m['diverged']} |")
        b, f = tuned[c]["bhosm"], tuned[c]["flc"]
        ry = b["itae_y"] / f["itae_y"] if f["itae_y"] else math.nan
        rz = b["itae_z"] / f["itae_z"] if f["itae_z"] else math.nan
        L += ["", f"ITAE ratio BHOSM/FLC: y {fmt(ry)} (paper {p['bhosm']['itae_y'] / p['flc']['itae_y']:.2f}), "
              f"z {fmt(rz)} (paper {p['bhosm']['itae_z'] / p['flc']['itae_z']:.2f}).", "",
              f"Figures: `docs/figures/{c}/` (fig03 flows, fig04 drogue, fig05 tracking and ITAE, "
              "fig06 y-z error scatter with R0, fig07 barycentre and ground speed, fig09 angles, "
              "fig10 controls).", ""]
    L += ["### MIL-F-8785C intensities (`*-mil`, same tuned gains)", "",
          "| case | controller | R_max (m) | time R > R0 (s) | ITAE y | ITAE z | diverged |",
          "|---|---|---|---|---|---|---|"]
    for c in cases:
        for k, m in mil[c].items():
            L.append(f"| {c}-mil | {k} | {fmt(m.get('R_max_m'), '{:.3f}')} | "
                     f"{fmt(m.get('time_outside_R0_s'), '{:.2f}')} | {fmt(m.get('itae_y'), '{:.1f}')} | "
                     f"{fmt(m.get('itae_z'), '{:.1f}')} | {m['diverged']} |")
    L += [""]
    L += ["## 3. The paper's gains as printed (Table 1, TD derivatives)", "",
          "| case | controller | R_max (m) | diverged | reason |", "|---|---|---|---|---|"]
    for c in cases:
        for k, m in paper_gains[c].items():
            L.append(f"| {c} | {k} | {fmt(m.get('R_max_m'), '{:.3f}')} | {m['diverged']} | {m['reason'] or '-'} |")
    L += ["", "## 4. Docking success rate over Monte-Carlo runs (not measured in the paper)", "",
          f"{a.campaign_runs} runs per controller and case (turbulence seed drawn per run, campaign "
          "seed 2026); success = R <= R0 = 0.3 m over the whole 30-100 s window and no divergence; "
          "Wilson 95 % intervals.", "",
          "| case | controller | success rate | Wilson 95 % | R_max median (m) | R_max p95 (m) | diverged |",
          "|---|---|---|---|---|---|---|"]
    for c in cases:
        for k, s in camp[c]["controllers"].items():
            L.append(f"| {c} | {k} | {s['success_rate']:.3f} ({s['successes']}/{s['runs']}) | "
                     f"[{s['wilson95'][0]:.3f}, {s['wilson95'][1]:.3f}] | {fmt(s['R_max_median_m'])} | "
                     f"{fmt(s['R_max_p95_m'])} | {s['diverged']} |")
    c1, c2 = tuned["case1-light"], tuned["case2-moderate"]
    cs2 = camp["case2-moderate"]["controllers"]["bhosm"]
    L += ["", "## 5. What matches, what does not", ""]
    L += [
        f"- BHOSM keeps R <= R0 = 0.3 m over 30-100 s in both cases with the shipped seeds "
        f"(R_max {c1['bhosm']['R_max_m']:.3f} and {c2['bhosm']['R_max_m']:.3f} m); FLC crosses R0 "
        f"in case 2 ({c2['flc']['time_outside_R0_s']:.1f} s outside), as in the paper.",
        "- BHOSM beats FLC on ITAE of ey and ez in both cases; our ratios are lower (a larger "
        "advantage) than the paper's, mostly because our FLC is weaker in z.",
        (f"- Case 1 BHOSM R_max is {c1['bhosm']['R_max_m']:.3f} m, within the paper's 0.105 m."
         if c1["bhosm"]["R_max_m"] <= 0.105 else
         f"- Case 1 BHOSM R_max is {c1['bhosm']['R_max_m']:.3f} m against the paper's 0.105 m: not "
         "reached. Vertical gusts move this light receiver more than the paper's (see below)."),
        f"- Over {a.campaign_runs} turbulence seeds the paper's case-2 claim holds in "
        f"{cs2['success_rate'] * 100:.0f} % of runs for BHOSM (Wilson 95 % "
        f"[{cs2['wilson95'][0]:.2f}, {cs2['wilson95'][1]:.2f}]): a single run, as in the paper, "
        "cannot show a success rate.",
        f"- ITAE of the ground-speed error is {c1['bhosm']['itae_vk'] / 2.83:.0f} (case 1) and "
        f"{c2['bhosm']['itae_vk'] / 12.51:.0f} (case 2) times the paper's for BHOSM (the paper's eVk "
        "stays within about +-4e-3 and +-0.02 m/s): our receiver's drag reacts more to the "
        "longitudinal gusts and the Vk observer (Gamma_Vk = 0.05, Table 1) is slow.",
        "- With Table 1 exactly as printed (section 3) both schemes diverge on our receiver.",
        ""]
    L += ["## 6. Differences from the paper and their likely causes", ""]
    L += [
        "- **Receiver.** The paper's receiver (Kim 2007) is not published; we fly a Learjet 24 "
        "(Roskam's Airplane F). It is light (5.9 t) for its wing: at 200 m/s and 7010 m it cruises "
        "only 2.1 deg above its zero-lift angle, so a 1 m/s vertical gust changes its lift by "
        "about 13 %, and bank commands are amplified by 1/(alpha - alpha_0) ~ 27 in the map from "
        "the virtual input t to mu. Both make docking harder than on the paper's aircraft.",
        "- **Virtual input t.** We measure alpha in t from the zero-lift line, so that lift is "
        "exactly linear in t; with the paper's alpha the constant lift cL0 (most of the Learjet's "
        "lift) would rotate with mu inside F2.",
        "- **Command derivatives.** With every inner command derivative taken from Han's TD "
        "(h0 = 3h, the paper's Remark 1) the cascade is unstable on this aircraft at every loop "
        "gain we tried, even after a 5 cm step in still air: the TD's lag turns the derivatives "
        "of state-dependent commands into delayed state feedback. The shipped scenarios use "
        "model-based derivatives (each loop error's rate from its own model, F^ + B u) and feed "
        "the drogue's acceleration and jerk forward from two more TDs chained on the drogue's "
        "velocity (r1 raised from 1 to 20 m/s^2: the drogue accelerates at 2-4 m/s^2).",
        "- **Observers.** The super-twisting observers run 10 substeps per 20 ms step on linearly "
        "interpolated measurements with trapezoidal input terms, the laws use the mean of the last "
        "two estimates, and the flight-path and attitude observers have a boundary layer (linear "
        "inside, bandwidth 40 rad/s): the discrete sign otherwise chatters by 1.1 Gamma h per step, "
        "and that chatter, amplified into mu*, drove a 5 Hz roll limit cycle. Gamma2 is raised "
        "from 0.008 to 0.2 because vertical gusts change F2 faster than 1.1 Gamma2 on this "
        "aircraft. The realistic scenarios (`*-real`) run the observers once per controller step, "
        "as the paper does: on the realistic tuned sets the substeps were no help (docs/ABLATIONS.md, "
        "realistic verdicts), so they were removed there and those sets tuned again without them.",
        "- **Gains.** H3 = 4 (Table 1: 3) for a slightly faster attitude loop, and the BHOSM "
        "super-twisting constant L = 1.5 (Table 1: 1); all other loop, observer and TD gains are "
        "Table 1's, except Gamma2 and r1 above.",
        "- **Eq 12.** The rotated probe arm R_I/B p_bp in the CG command is low-passed (2 s in the "
        "scenarios; each tuned set of section 9 has its own time constant, a free gain of the tuning); "
        "with the instantaneous attitude every roll moves the command through the 7.5 m arm.",
        "- **Each departure measured.** `docs/ABLATIONS.md` (`scripts/ablate_departures.py`) reverts "
        "each of the above to the paper's choice, one at a time, over 100 seeds of both cases and in "
        "calm air, with the verdict for each (paired sign test on R_max).",
        "- **Cross terms.** The back-stepping cross terms are those of a Lyapunov function with "
        "scalar weights w_(i+1) = w_i |B_i J_i|^2; the unweighted -B_i^T e_i couples e1 and e2 at "
        "Vk = 200 rad/s.",
        "- **Flows and hose.** Turbulence intensity matched to the paper's figures (section 1); a "
        "Rankine half-body bow wave; a constant-core horseshoe wake of an assumed 100 t tanker; "
        "our hose and drogue data (section 1).",
    ]
    L += claims_section(cases, real_cases, claims, calm, a.campaign_runs, a.claims_runs)
    L += ablation_section(ablation)
    L += comparison_section(comparison, a.compare_runs)
    L += docking_section(docking, a.dock_runs)
    out = ROOT / "docs" / "REPRODUCTION.md"
    out.write_text("\n".join(L) + "\n")
    print(f"wrote {out}" + ("" if reused else f" in {elapsed:.0f} s"))


if __name__ == "__main__":
    main()
