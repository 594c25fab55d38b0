"""The fair tuning protocol: every controller tuned the same way, judged on held-out seeds.

Procedure (the same for every controller, in code so that nobody tunes one by hand):

1. **Free gains.** Each controller declares its free gains (``free_gains``):

   - BHOSM and FLC: the cascade's loop gains H1-H3 and H_vk, the order of the drogue
     feedforward (ref_order) and the Gamma of each super-twisting observer without a boundary
     layer (Table 1's HOSMO bounds: the observers are part of the method, as ADRC's observer
     bandwidths are part of ADRC);
   - FLC also its rate-loop gain H4; BHOSM also its super-twisting constant st_L, its boundary
     layer and, with the command filter on, its compensating signal's decay cf_gain_radps;
     BHOSM, FLC and ADRC (the three fly the cascade's attitude commands) with sideslip pointing
     switched on (``sideslip_pointing`` > 0, a variant: the paper's beta_k* is 0) also its weight;
     BHOSM's rate law has no linear gain, so H4 is not one of its gains: a free gain that
     changes nothing only thins the optimiser's budget (``test_tuning`` flies each free gain
     changed alone and requires the run to change);
   - LQR: every field of ``[controller.lqr]``; ADRC: every numeric field of ``[controller.adrc]``
     and the order of the drogue feedforward (ref_order), which it flies in the same cascade as
     BHOSM and FLC. Found missing after ADRC had been tuned without it (at the starting
     scenarios' ref_order = 2): the realistic ADRC set then banked +-40 deg in calm air
     (still-air-real, bank p-p 80 deg), the relative navigation's noise differentiated into the
     drogue acceleration and jerk it fed forward; the same set at ref_order 0 banked 0.9 deg
     p-p (aileron 43 -> 6.3 deg p-p over 60-100 s);
   - BHOSM, FLC and ADRC (the three fly the cascade's eq-12 command and eq-14 position loop):
     the weight of the drogue command's rate fed forward in eq 14, ``drogue_rate_weight``
     (1: the paper). LQR feeds forward no drogue rate: it regulates the probe error with
     integral action. Measured before it was free, with the realistic BHOSM set then shipped
     (tuned with the weight fixed at 1; turbulence seeds 6000-6099): weight 1, 0.5, 0 docked
     88, 99, 100 of 100 case1-light-real runs and 0, 2, 4 of 100 case2-moderate-real runs
     (median R_max 0.518, 0.375, 0.382 m), while in the paper's world (case2-moderate's gains) they docked 79, 84,
     53 of 100 case2-moderate runs: with the navigation filter's estimate the feedforward
     brings more noise and lag than tracking, with the TD's of a noise-free measurement it
     helps, so it is the tuner's to choose in each world;
   - BHOSM, FLC and ADRC in a world with a navigation filter (the realistic one): the source of
     the drogue command's position and rate, ``drogue_rate`` (Han's TD on the filtered drogue
     position, the paper, or the filter's drogue state). Measured before it was free, with the
     realistic sets then shipped (tuned with the filter's state; turbulence seeds 5000-5099,
     case1-light-real, TD against the filter): BHOSM better R_max in 81 seeds, worse in 16
     (100 against 99 docked); FLC better in 22, worse in 77 (47 against 66 docked); ADRC
     better in 7, worse in 93 (15 against 0 diverged). No one source is right for every
     controller, so each one's tuning chooses.
   - BHOSM, FLC and ADRC: the time constant of eq 12's probe-arm low-pass, ``probe_arm_tau_s``
     (our departure, 2 s in the starting scenarios; 0, the arm held at its first value, is a
     variant outside the log range). It was fixed at 2 s until the realistic ablation on the
     tuned sets of then (docs/ABLATIONS.md, 100 seeds) found the low-pass better than the arm
     held for each of the three and better than the unfiltered arm for FLC and ADRC (for BHOSM
     in case 1, even in case 2), on sets that had been tuned with it: a fair comparison lets each
     controller's tuning choose it. On the sets tuned so (BHOSM 9.8 s, FLC 1.1 s, ADRC 2.9 s)
     the arm held is still worse for each, the unfiltered arm still worse for FLC (91 and 90 of
     100 seeds worse) and ADRC in case 1 (67 of 100), and for BHOSM not significantly different
     (44 worse / 54 better, 40 / 59).

   The Gamma of an observer with a boundary layer (``observer_bw`` > 0; in the shipped cases
   the flight-path and attitude observers, 40 rad/s) is not free, and this is a choice of
   budget, not because it changes nothing: such an observer is linear with bandwidth w inside
   its layer phi = 1.1 Gamma / w^2, which is thin, and outside it Gamma bounds the estimate's
   rate. Measured in the realistic world at a budget of 120 trials (40 + 40 training runs,
   validation as in step 5): with these two Gammas free as well (12 dimensions for BHOSM), the
   chosen set's validation J was 0.841 (S 0.39) against 0.746 (S 0.46) without them, and it
   docked 77 against 89 of 100 case1-light-real runs (turbulence seeds 6000-6099). At this
   budget the search gains less from the two dimensions than it loses by spreading over them.
   Nor is the flight-path observer's bandwidth itself (``observer_bw``'s X2 entry, 40 rad/s),
   measured in the realistic world before its velocity was aided (the INS velocity as measured;
   "shipped" below: the sets of then). With the shipped gains a lower one lowers the calm-air
   aileron (the INS velocity's noise on the course is differentiated up to it:
   docs/REALISTIC-LIMITS.md), so it was tried as a free gain of BHOSM and FLC in the realistic
   world (written back into the whole tuple), retuned by
   scripts/tune_all.py's two stages at the shipped budget and flown over turbulence seeds
   6000-6099 beside the shipped sets. BHOSM chose 9.7 rad/s with other gains around it (H1 1.03
   against 0.14), and the set had the validation J of the shipped one (0.8486 against 0.8496),
   the same docking (98 of 100 case1-light-real runs each; 0 against 1 of 100
   case2-moderate-real) and a larger calm-air aileron (5.33 against 4.55 deg peak to peak, one
   still-air-real run): the search spent the lower noise on faster loops, not on calm air. FLC
   chose 19 rad/s: calm air improved (4.55 against 6.72 deg), but docking fell (19 against 74 of
   100 case1-light-real runs) and its validation J was worse (1.2875 against 1.1390). For
   neither controller is the dimension worth it at this budget, so the bandwidth stays fixed.

   A field left unset (None) whose value another gain defines is tuned from that value: ADRC's
   controller bandwidths w_c default to the H gains of their loops (``control.adrc.bandwidths``),
   so its free gains are the five w_c and wo_ratio, not wo_ratio alone (the observer bandwidths
   stay wo_ratio * w_c unless a scenario sets them).
2. **Search space.** Each free gain g is searched on a log scale over [g0 / 4, 4 g0] around its
   value g0 in the starting scenario, clipped to the field's own validation bounds: the same
   relative range for every controller. An integer field (a structural choice such as
   ref_order) is searched over its whole validated range, and so is a weight bounded to
   [0, 1] (``drogue_rate_weight``), on a linear scale, and a choice between named options
   (``drogue_rate``) as the integer index of its option.
3. **Optimiser and budget.** Optuna's CMA-ES sampler (``optuna.samplers.CmaEsSampler``, a
   well-kept library, seeded), the starting scenario's gains enqueued as the first trial, the
   same number of trials (the budget) for every controller. The search's mean starts at the
   middle of each range (Optuna's default ``x0``): on the log scale of step 2 that is the
   starting gain itself (unless the field's bounds clip its range), but for an integer, a
   weight or a choice it is the middle of its whole range, so their starting values are only
   trial 0. Measured: the realistic BHOSM, FLC and ADRC retuned from ``drogue_rate = "td"``
   instead of ``"navigation"`` (same budget and seeds) chose exactly the gains they had chosen
   before; at most trial 0's J changed.
4. **Objective** on the training runs (campaign seed ``train_seed``, runs 0..n-1: turbulence
   seeds drawn exactly as a campaign draws them), to be minimised:

       J = (1 - S) + 0.1 median(min(R_max, 3 m)) / R0 + 0.1 mean(TV_a + TV_e + TV_r) / T + D + mean(lost)

   with S the success rate (R <= R0 over the metrics window, no divergence), R_max per run,
   TV_a, TV_e, TV_r the total variation of the applied aileron, elevator and rudder over the
   window of length T (rad; so the third term is a mean surface rate in rad/s, the
   control-activity penalty), D the fraction of runs that diverged and lost the fraction of the
   run a divergence cut off (0 for a run that did not diverge), which tells "diverged at 5 s"
   from "diverged at 90 s" where every trial diverges. The rudder is counted since the sets of
   then, tuned with the aileron and elevator only, shipped a realistic LQR set that docked
   through sideslip with its rudder at the servo's 120 deg/s rate limit in calm air (16.2 deg
   peak to peak, docs/RUDDER-ACTIVITY.md): a surface the objective does not see is free to
   every tuner, and an engineer would reject that rudder. ``tune(activity=...)`` names other
   surfaces for a study (``("aileron", "elevator")``: the earlier objective).
   With a calm-air scenario (``calm_on``: the same world without turbulence, in the realistic
   world ``still-air-real``) J also has

       + 0.025 mean(pp_a + pp_e + pp_r) / 0.5 deg

   with pp_a, pp_e, pp_r the aileron's, elevator's and rudder's peak to peak over the metrics
   window of each calm-air run (runs 0..calm_runs-1 of the same campaign seed; a run that
   diverged or failed counts each surface's whole travel), over the same surfaces as the
   activity term; 0.5 deg is the calm-air aileron target asked of BHOSM in the realistic world.
   Added after the realistic sets tuned without it moved their ailerons 2-14 deg peak to peak in
   calm air (BHOSM 8.2, FLC 13.5, ADRC 8.1, LQR 2.1 deg): in turbulence the activity term cannot
   tell a noise- or servo-driven oscillation from the work of tracking the drogue, and a calm-air
   oscillation costs nothing in success. It took the aileron alone until the rudder above showed
   that a term over one surface moves the oscillation onto another: with the rudder counted in
   the activity term only (weight 0.1), the LQR set retuned still held its calm-air rudder at
   the rate limit (13.2 deg peak to peak, docs/RUDDER-ACTIVITY.md). scripts/tune_all.py applies
   it in a second stage, from the gains tuned without it (its docstring says why).
   A run that diverges counts R_max = 3 m and the activity it had; a run that failed (an
   exception) counts as diverged over the whole run. With D a diverged run costs 2 + lost (and
   the 3 m cap in the median) against 1 for a miss: without it, pooled training on the two
   realistic cases picked an LQR set that docked more often in the moderate case but diverged
   in 101 of 500 held-out light-turbulence runs (the previous set: none).
   A trial whose gains are each within their range but whose combination the controller
   section rejects (ADRC: wo_ratio * w_c beyond the observer bound) is not flown: it is pruned
   (``optuna.TrialPruned``), counts against the budget and is never ranked, so CMA-ES learns
   only from flown trials.
5. **Choosing** (``validate_runs`` > 0): the best trial on the training runs is the best of
   many noisy draws, so it is biased low (the winner's curse) and can fit the training seeds
   rather than the task. The ``validate_top`` trials with the lowest training J are flown again
   on validation runs (campaign seed train_seed + 1, runs 0..validate_runs-1, in every training
   scenario) and the one with the lowest validation J is shipped (a tie goes to the lower
   training J). Seen in the realistic world: a budget of 200 on 20 training runs picked a
   BHOSM set with training J 0.82 (against 0.86 at budget 100) that docked 60 of 100
   held-out runs against 69 for the budget-100 set (about 1.3 sigma apart: a hint, not a
   proof; the selection bias itself is the reason for this step). With this step, a budget of
   300 on the shipped 40 + 40 training runs (realistic BHOSM, 10 free gains) reached training J
   0.787 against 0.834 at 120, but validation J 0.772 against 0.746, and docked 76 against 89
   of 100 case1-light-real runs (turbulence seeds 6000-6099): past about 120 trials the search
   fits the training seeds, not the task, so the shipped budgets stay 120 (realistic) and 40
   (paper).
6. **Judging** happens elsewhere, on a campaign with a campaign seed other than train_seed and
   train_seed + 1 (held-out seeds); ``disjoint_seeds`` checks that no turbulence seed of it was
   used in training or validation.

The result is a scenario file (``base = <scenario>``) holding the tuned gains, with the command,
budget, seeds, objective and best value in its header.
"""

from __future__ import annotations

import math
import tempfile
import time
from pathlib import Path
from typing import get_args

import numpy as np

from .io.scenario import Controller, Scenario, load_scenario
from .parallel import process_pool

MAX_BUDGET = 5000
MAX_TRAIN_RUNS = 2000
MAX_VALIDATE_TOP = 50
VALIDATION_SEED_OFFSET = 1  # validation runs: campaign seed train_seed + 1
RANGE_FACTOR = 4.0
R_CAP_M = 3.0
W_RMAX = 0.1
W_ACTIVITY = 0.1
# the surfaces whose total variation the activity term and whose calm-air peak to peak the calm
# term count (step 4): the protocol's, every control surface; a study may name fewer
# (``tune(activity=...)``; ("aileron", "elevator") is the objective before the rudder was counted)
ACTIVITY_SURFACES = ("aileron", "elevator", "rudder")
ACTIVITY = ACTIVITY_SURFACES
# the calm-air term (step 4): W_CALM per CALM_PP_REF_RAD of calm-air peak to peak (summed over the
# surfaces)
W_CALM = 0.025
CALM_PP_REF_RAD = math.radians(0.5)  # the calm-air target asked of BHOSM in the realistic world
MAX_CALM_RUNS = 200

# (section path, field) of each controller's free gains; "lqr" and "adrc": every field
_OBSERVER_GAINS = ("Gamma_vk", "Gamma1", "Gamma2", "Gamma3", "Gamma4")  # observer_bw's order
_CASCADE = [("gains", n) for n in ("H1", "H2", "H3", "H_vk", "ref_order") + _OBSERVER_GAINS
            + ("drogue_rate_weight", "probe_arm_tau_s")]
# weights bounded to [0, 1]: searched over the whole range on a linear scale
_FRACTIONS = {("gains", "drogue_rate_weight"), ("gains", "sideslip_pointing")}
# structural choices: searched as the index of their option (an integer over its whole range);
# the options are the field's own (its Literal), in its order
_CHOICE_FIELDS = (("gains", "drogue_rate"),)


def _options(section: str, field: str) -> tuple:
    model = Controller.model_fields[section].annotation
    return get_args(model.model_fields[field].annotation)


_CHOICES = {key: _options(*key) for key in _CHOICE_FIELDS}
FREE_GAINS = {"bhosm": _CASCADE + [("gains", "st_L"), ("gains", "st_boundary_radps")],
              "flc": _CASCADE + [("gains", "H4")]}


def free_gains(scn: Scenario, controller: str) -> list[tuple[str, str]]:
    """The (section, field) pairs a tuner may change for this controller (module docstring).
    BHOSM with the implicit super-twisting law has no boundary layer to tune (it must stay 0)."""
    if controller in FREE_GAINS:
        g = scn.controller.gains
        out = list(FREE_GAINS[controller]) + _drogue_rate_source(scn)
        if controller == "bhosm" and g.st_discretization == "implicit":
            out.remove(("gains", "st_boundary_radps"))
        # the Gamma of an observer with a boundary layer stays fixed: a budget choice, measured
        # (module docstring, step 1)
        for w, name in zip(g.observer_bandwidths, _OBSERVER_GAINS, strict=True):
            if w > 0.0:
                out.remove(("gains", name))
        out += _pointing_weight(scn)
        if controller == "bhosm" and g.command_filter:
            # the decay of the rate loop's compensating signal (FLC's is its H4)
            out.append(("gains", "cf_gain_radps"))
        return out
    section = getattr(scn.controller, controller, None)
    if section is None or not type(section).model_fields:
        raise ValueError(f"controller {controller!r} declares no free gains to tune; tunable: "
                         f"{', '.join(sorted(set(FREE_GAINS) | {'lqr', 'adrc'}))}")
    out = []
    for f in type(section).model_fields:
        v = _start_value(scn, controller, f)
        if isinstance(v, (int, float)) and not isinstance(v, bool):
            out.append((controller, f))
    if controller == "adrc":  # the same cascade above its loops: eq 12 and eq 14's feedforward
        out += [("gains", "ref_order"), ("gains", "drogue_rate_weight"), ("gains", "probe_arm_tau_s")]
        out += _drogue_rate_source(scn)
        out += _pointing_weight(scn)
    return out


def _pointing_weight(scn: Scenario) -> list[tuple[str, str]]:
    """The sideslip-pointing weight of the cascade's beta_k* is free only where it is switched on
    (``sideslip_pointing`` > 0; 0 is the paper's beta_k* = 0, a variant the tuner does not add)."""
    return [("gains", "sideslip_pointing")] if scn.controller.gains.sideslip_pointing > 0.0 else []


def _drogue_rate_source(scn: Scenario) -> list[tuple[str, str]]:
    """The source of the drogue command's position and rate (``drogue_rate``: Han's TD, the
    paper, or the navigation filter's drogue state) is a choice only where a navigation filter
    estimates the drogue's velocity (the realistic world)."""
    return [("gains", "drogue_rate")] if scn.navigation.filter == "kalman" else []


def _start_value(scn: Scenario, section: str, field: str):
    """The value a tuner starts a gain from: the field's own, or for a field left unset, the
    value its section says it takes (the section's ``tuning_start(scn, field)``, if it has one;
    ADRC's w_c: the H gain of its loop)."""
    model = getattr(scn.controller, section)
    v = getattr(model, field)
    start = getattr(model, "tuning_start", None)
    return start(scn, field) if v is None and start is not None else v


def _field_bounds(model, field: str) -> tuple[float, float]:
    lo, hi = -math.inf, math.inf
    for meta in type(model).model_fields[field].metadata:
        for attr in ("ge", "gt"):
            if getattr(meta, attr, None) is not None:
                lo = float(getattr(meta, attr))
        for attr in ("le", "lt"):
            if getattr(meta, attr, None) is not None:
                hi = float(getattr(meta, attr))
    return lo, hi


def _bounds(scn: Scenario, section: str, field: str) -> tuple[float, float, float]:
    """(value, low, high) of one free gain: [g0 / 4, 4 g0] within the field's own bounds (a
    gain at 0, such as a boundary layer that is off, starts the range at the bottom of its
    field's bounds: [0, 4 x the default of 1e-2] is not a log range, so [1e-3, 1] is used)."""
    model = getattr(scn.controller, section)
    v = _start_value(scn, section, field)
    if (section, field) in _CHOICES:
        options = _CHOICES[(section, field)]
        return float(options.index(v)), 0.0, float(len(options) - 1)
    g0 = float(v)
    if (section, field) in _FRACTIONS:
        return g0, 0.0, 1.0
    if isinstance(v, int) and not isinstance(v, bool):
        lo, hi = _field_bounds(model, field)
        return g0, lo, hi
    if g0 == 0.0:
        return g0, 1e-3, min(1.0, _field_bounds(model, field)[1])
    if not (g0 > 0 and math.isfinite(g0)):
        raise ValueError(f"controller.{section}.{field} = {g0} must be > 0 to be tuned on a log scale")
    lo, hi = g0 / RANGE_FACTOR, g0 * RANGE_FACTOR
    for meta in type(model).model_fields[field].metadata:
        for attr, fn in (("ge", max), ("gt", max)):
            v = getattr(meta, attr, None)
            if v is not None:
                lo = fn(lo, float(v) * (1 + 1e-9) if attr == "gt" else float(v))
        for attr in ("le", "lt"):
            v = getattr(meta, attr, None)
            if v is not None:
                hi = min(hi, float(v) * (1 - 1e-9) if attr == "lt" else float(v))
    return g0, lo, hi


def _is_fraction(key: str) -> bool:
    return tuple(key.split(".")) in _FRACTIONS


def _is_choice(key: str) -> bool:
    return tuple(key.split(".")) in _CHOICES


def _is_int(scn: Scenario, key: str) -> bool:
    section, field = key.split(".")
    v = _start_value(scn, section, field)
    return isinstance(v, int) and not isinstance(v, bool)


def calm_pp_rad(row: dict, surface: str, travel_rad: float) -> float:
    """A calm-air run's peak to peak of one surface over the metrics window (rad) for the calm
    term of J: a run that diverged or failed, or whose figure is not finite, counts the surface's
    whole travel."""
    pp = row.get(f"{surface}_pp_deg")
    if row["diverged"] or row["status"] != "completed" or pp is None or not math.isfinite(pp):
        return travel_rad
    return min(math.radians(pp), travel_rad)


def objective_value(rows: list[dict], window_s: float, R0: float = 0.3, duration_s: float = 100.0,
                    calm_rows: list[dict] | None = None, travel_rad: dict | None = None,
                    calm_weight: float = W_CALM, activity: tuple[str, ...] = ACTIVITY) -> dict:
    """J of the module docstring from campaign rows (``campaign._row``), and its parts; with
    ``calm_rows`` (the calm-air runs, step 4) also the calm term, each calm run's peak to peak of
    each surface capped at its travel (``travel_rad``: surface name -> rad, ``surface_travel_rad``);
    ``activity``: the surfaces the activity and calm terms count."""
    if not rows:
        raise ValueError("no training runs")
    ok = [(not r["diverged"]) and r["status"] == "completed" and r["time_outside_R0_s"] == 0 for r in rows]
    # a failed run (an exception, not an outcome) is charged as a divergence of the whole run
    failed = [r["status"] == "failed" for r in rows]
    S = float(np.mean(ok))
    rmax = [R_CAP_M if (r["diverged"] or not math.isfinite(r["R_max_m"])) else min(r["R_max_m"], R_CAP_M)
            for r in rows]
    act = [sum(r.get(f"tv_{name}") or 0.0 for name in activity) / window_s for r in rows]
    act = [a if math.isfinite(a) else 0.0 for a in act]
    lost = [1.0 if f else 0.0 if not r["diverged"] else
            max(0.0, 1.0 - float(r.get("divergence_time_s") or 0.0) / duration_s)
            for r, f in zip(rows, failed, strict=True)]
    D = float(np.mean([bool(r["diverged"]) or f for r, f in zip(rows, failed, strict=True)]))
    J = ((1.0 - S) + W_RMAX * float(np.median(rmax)) / R0 + W_ACTIVITY * float(np.mean(act)) + D
         + float(np.mean(lost)))
    out = {"success_rate": S, "R_max_median_m": float(np.median(rmax)),
           "mean_surface_rate_radps": float(np.mean(act)), "diverged_fraction": D,
           "lost_fraction": float(np.mean(lost))}
    if calm_rows is not None:
        if not calm_rows:
            raise ValueError("no calm-air runs")
        missing = [name for name in activity if not math.isfinite((travel_rad or {}).get(name, math.inf))]
        if missing:
            raise ValueError(f"calm-air runs need each counted surface's travel (travel_rad: {', '.join(missing)}), "
                             "the charge of a diverged run")
        each = {name: float(np.mean([calm_pp_rad(r, name, travel_rad[name]) for r in calm_rows]))
                for name in activity}
        J += calm_weight * sum(each.values()) / CALM_PP_REF_RAD
        out["calm_pp_rad"] = sum(each.values())
        out.update({f"calm_{name}_pp_rad": v for name, v in each.items()})
    return {"J": J, **out}


def _updates(params: dict) -> dict:
    out: dict = {}
    for key, v in params.items():
        section, field = key.split(".")
        out.setdefault(section, {})[field] = v
    return out


def _evaluate(pool, base: Scenario, controller: str, params: dict, train_seed: int, runs: int,
              hose_state, workers: int) -> list[dict]:
    from .campaign import Dispersions, run_batch

    scn = base.with_updates(controller={"kind": controller, **_updates(params)})
    bj, dj = scn.model_dump_json(), Dispersions().model_dump_json()
    jobs = [(k, controller) for k in range(runs)]
    chunks = [jobs[i::workers] for i in range(workers) if jobs[i::workers]]
    if pool is None:
        return run_batch(bj, dj, train_seed, jobs, hose_state)
    rows = []
    for part in pool.map(run_batch, [bj] * len(chunks), [dj] * len(chunks), [train_seed] * len(chunks),
                         chunks, [hose_state] * len(chunks)):
        rows.extend(part)
    return sorted(rows, key=lambda r: r["run_id"])


def _rejected(base: Scenario, controller: str, params: dict) -> str | None:
    """The validation error of a trial's gains where their controller section rejects the
    combination (e.g. ADRC's wo_ratio * w_c beyond the observer bound: each gain is within its
    own range, their product is not), else None. Only the section's own validation counts; any
    other error is a fault and propagates."""
    from pydantic import ValidationError

    for section, fields in _updates(params).items():
        model = getattr(base.controller, section)
        try:
            type(model).model_validate(model.model_dump() | fields)
        except ValidationError as exc:
            return f"controller.{section}: {exc.errors()[0]['msg']}"
    return None


def _trial_value(pool, base: Scenario, controller: str, params: dict, training, train_seed: int,
                 train_runs: int, workers: int, calm=None, activity: tuple[str, ...] = ACTIVITY) -> dict:
    """J and its parts for one trial's gains, pooled over the training scenarios; ``calm``
    (scenario, settled hose, runs, surface travels in rad, weight) adds the calm-air term of
    step 4, flown on runs 0..runs-1 of the same campaign seed; ``activity``: the surfaces the
    activity and calm terms count."""
    rows = [r for scn, hose_state in training
            for r in _evaluate(pool, scn, controller, params, train_seed, train_runs, hose_state, workers)]
    calm_rows, travel, weight = None, None, W_CALM
    if calm is not None:
        calm_scn, calm_hose, calm_runs, travel, weight = calm
        calm_rows = _evaluate(pool, calm_scn, controller, params, train_seed, calm_runs, calm_hose, workers)
    return objective_value(rows, base.timing.duration_s - base.timing.metrics_start_s,
                           duration_s=base.timing.duration_s, calm_rows=calm_rows, travel_rad=travel,
                           calm_weight=weight, activity=activity)


def surface_travel_rad(scn: Scenario) -> dict[str, float]:
    """Each control surface's whole travel (upper - lower limit, rad) as the scenario flies it,
    by name (the actuator arrays' order: aileron, elevator, rudder)."""
    from .receiver.aircraft import load_aircraft
    from .sim.build import actuator_arrays

    lo, hi, *_ = actuator_arrays(scn, load_aircraft(scn.receiver.aircraft))
    return {name: float(hi[i] - lo[i]) for i, name in enumerate(ACTIVITY_SURFACES)}


def _runs_key(scn: Scenario) -> str:
    """What decides a scenario's runs: every field but its name and description."""
    return scn.model_dump_json(exclude={"name", "description"})


def _named_scenario(name, option: str, hint: str) -> Scenario:
    """The scenario an option names (a shipped name, a .toml path or a Scenario); an empty name or
    one that does not load is a one-line error under the option."""
    if isinstance(name, str):
        name = name.strip()
        if not name:
            raise ValueError(f"{option}: an empty scenario name ({hint})")
    try:
        return load_scenario(name) if isinstance(name, (str, Path)) else name
    except ValueError as exc:
        raise ValueError(f"{option} {str(name)!r}: {exc}") from None


def check_calm_scenario(base: Scenario, name, calm_runs: int) -> Scenario:
    """The calm-air scenario of step 4: it flies the tuned scenario's world and controller section
    (``_with_same_setup``) and no turbulence (the wake and bow wave may stay), so that its aileron
    figure is the trial's own activity in calm air under the same sensors and servos."""
    if isinstance(calm_runs, bool) or not isinstance(calm_runs, int) or not 1 <= calm_runs <= MAX_CALM_RUNS:
        raise ValueError(f"calm_runs = {calm_runs!r} must be an integer in [1, {MAX_CALM_RUNS}]")
    scn = _named_scenario(name, "--calm-on", "name a scenario without turbulence, e.g. --calm-on still-air-real")
    if scn.flows.turbulence != "none":
        raise ValueError(f"--calm-on {scn.name!r}: its flows.turbulence is {scn.flows.turbulence!r}; the calm-air "
                         "runs must fly with turbulence = \"none\" (e.g. --calm-on still-air-real)")
    return _with_same_setup(base, scn, "--calm-on", "the calm-air runs must fly the tuned scenario's world")


def _check_training_scenarios(base: Scenario, names) -> list[Scenario]:
    """The extra training scenarios: each flies the tuned scenario's world and controller section
    (``_with_same_setup``; only the flows, hose and the like may differ), so that one objective
    pools their runs; each is named once and none flies the runs of the tuned scenario or of
    another one named."""
    if isinstance(names, (str, Path, Scenario)):
        names = [names]
    out, seen, flown = [], {base.name}, {_runs_key(base)}
    for name in names:
        scn = _named_scenario(name, "--also-train-on", "write names separated by commas, e.g. --also-train-on "
                              "case1-light-real")
        if scn.name in seen:
            raise ValueError(f"--also-train-on {scn.name!r}: named twice or the tuned scenario itself "
                             "(its runs would count twice)")
        seen.add(scn.name)
        scn = _with_same_setup(base, scn, "--also-train-on", "the training runs must share one objective")
        if _runs_key(scn) in flown:
            raise ValueError(f"--also-train-on {scn.name!r}: with the tuned scenario's controller section it "
                             "flies exactly the tuned scenario or another one named (its runs would count twice)")
        flown.add(_runs_key(scn))
        out.append(scn)
    return out


def _with_same_setup(base: Scenario, scn: Scenario, option: str, why: str) -> Scenario:
    """A scenario named by ``option``, flying the tuned scenario's controller section (its own is
    replaced: the gains written out are the gains that flew, and the fields that are not tuned are
    the tuned scenario's); it must fly the same world, timing, receiver, actuators, sensors and
    navigation (so every trial's gains fly in it: a free choice such as ``drogue_rate`` needs the
    tuned scenario's navigation filter), or a one-line error says which differs and ``why`` it
    must not."""
    from .io.results import world_of

    for what, a, b in (("world", world_of(scn), world_of(base)), ("timing", scn.timing, base.timing),
                       ("receiver", scn.receiver, base.receiver), ("actuators", scn.actuators, base.actuators),
                       ("sensors", scn.sensors, base.sensors), ("navigation", scn.navigation, base.navigation)):
        if a != b:
            shown = (f"{a!r}, the tuned scenario {base.name!r} has {b!r}" if what == "world" else
                     f"differs from that of the tuned scenario {base.name!r}")
            raise ValueError(f"{option} {scn.name!r}: its {what} {'is ' if what == 'world' else ''}{shown} ({why})")
    if scn.controller == base.controller:
        return scn
    try:
        return scn.with_updates(controller=base.controller)
    except ValueError as exc:
        why_not = "; ".join(line.strip() for line in str(exc).strip().splitlines() if line.strip())
        raise ValueError(f"{option} {scn.name!r} with the controller section of the tuned scenario "
                         f"{base.name!r}: {why_not}") from None


def choose_on_validation(parts: dict, trial_params: dict, top: int, value_of) -> tuple[int, list[dict]]:
    """The trial to ship (module docstring, step 5): among the ``top`` flown trials with the
    lowest training J (ties: the earlier trial), the one whose validation J, ``value_of(params)``
    (J and its parts), is lowest; a tie goes to the lower training J. Returns (trial number,
    one record per candidate: trial, training J, validation J and parts)."""
    flown = sorted((p["J"], n) for n, p in parts.items() if math.isfinite(p["J"]))
    if not flown:
        raise ValueError("no trial was flown: nothing to validate")
    cands = []
    for train_J, n in flown[:top]:
        v = value_of(trial_params[n])
        cands.append({"trial": n, "train_J": train_J, "validation_J": v["J"], "validation": v})
    best = min(cands, key=lambda c: (c["validation_J"], c["train_J"], c["trial"]))
    return best["trial"], cands


def tune(scenario: str | Scenario, controller: str, budget: int, train_runs: int = 20,
         train_seed: int = 1000, workers: int = 2, sampler_seed: int = 0, out: str | Path | None = None,
         progress: bool = True, command: str | None = None, also_train_on=(), validate_runs: int = 0,
         validate_top: int = 5, calm_on=None, calm_runs: int = 1, calm_weight: float = W_CALM,
         activity: tuple[str, ...] = ACTIVITY) -> dict:
    """Tune one controller's free gains by the protocol of the module docstring.

    ``also_train_on``: further scenarios of the same world (e.g. the light-turbulence case beside
    the moderate one, where no controller docks and the success term of J would be flat); each
    flies the same training runs (0..train_runs-1 of train_seed) with the trial's gains, and J
    pools every run. Returns {"params": the shipped trial's gains, "objective": J and its parts
    of that trial on the training runs, "start": those of the starting gains, "trials": every
    trial's J, "trial_params": every trial's gains}. ``out`` writes the tuned scenario file
    (``.toml``). ``validate_runs`` > 0:
    the shipped trial is chosen among the ``validate_top`` best on validation runs (step 5;
    "validation" in the result). ``calm_on``: a scenario without turbulence of the same world
    whose runs 0..calm_runs-1 (of the training seed, and of the validation seed for validation)
    add the calm-air term to J (step 4), weighted by ``calm_weight`` (the protocol's W_CALM;
    another weight is a study's, e.g. scripts/calm_tradeoff.py). ``activity``: the surfaces
    (of ACTIVITY_SURFACES) whose total variation the activity term and whose calm-air peak to peak
    the calm term count, the protocol's ACTIVITY (all three) by default. Everything is checked before the first run.
    """
    import optuna

    from .campaign import check_controllers, settled_hose
    from .preflight import check_flight_condition

    for name, v, lo, hi in (("budget", budget, 1, MAX_BUDGET), ("train_runs", train_runs, 1, MAX_TRAIN_RUNS),
                            ("workers", workers, 1, 64), ("train_seed", train_seed, 0, 2**31 - 2),
                            ("validate_runs", validate_runs, 0, MAX_TRAIN_RUNS),
                            ("validate_top", validate_top, 1, MAX_VALIDATE_TOP)):
        if isinstance(v, bool) or not isinstance(v, int) or not lo <= v <= hi:
            raise ValueError(f"{name} = {v!r} must be an integer in [{lo}, {hi}]")
    if validate_runs > 0 and validate_top > budget:
        raise ValueError(f"validate_top = {validate_top} must be <= budget = {budget}: it is the number of "
                         "best training trials flown again on the validation runs")
    (controller,) = check_controllers([controller], "--controller")
    base = load_scenario(scenario) if isinstance(scenario, (str, Path)) else scenario
    if out is not None:
        out = Path(out)
        if out.suffix != ".toml":
            raise ValueError(f"--out {str(out)!r} must name a .toml scenario file")
        if out.exists():
            raise ValueError(f"--out {str(out)!r} exists; remove it or choose another name")
        if not out.parent.exists():  # made, as run --out makes its folder
            from .io.paths import output_dir

            output_dir(out.parent, "--out")
        if not out.parent.is_dir():
            raise ValueError(f"--out {str(out)!r}: {str(out.parent)!r} is not a folder")
        try:  # writable: found now, not after the whole budget has been flown
            with tempfile.NamedTemporaryFile(dir=out.parent, prefix=".aardock-write-check-"):
                pass
        except OSError as exc:
            raise ValueError(f"--out {str(out)!r}: cannot write into folder {str(out.parent)!r} "
                             f"({exc.strerror or exc})") from None
    check_flight_condition(base)
    extra = _check_training_scenarios(base, also_train_on)
    for scn in extra:
        check_flight_condition(scn)
    calm = None
    activity = tuple(activity) if isinstance(activity, (list, tuple)) else activity
    if (not isinstance(activity, tuple) or not activity or len(set(activity)) != len(activity)
            or not set(activity) <= set(ACTIVITY_SURFACES)):
        raise ValueError(f"activity = {activity!r} must name distinct surfaces among {', '.join(ACTIVITY_SURFACES)}")
    if isinstance(calm_weight, bool) or not isinstance(calm_weight, (int, float)) or not 0.0 < calm_weight <= 100.0:
        raise ValueError(f"calm_weight = {calm_weight!r} must be a number in (0, 100]")
    if calm_on is None and calm_weight != W_CALM:
        raise ValueError(f"calm_weight = {calm_weight!r} needs a calm-air scenario (--calm-on, e.g. --calm-on "
                         "still-air-real): it weighs the calm-air term")
    if calm_on is None and calm_runs != 1:
        raise ValueError(f"calm_runs = {calm_runs!r} needs a calm-air scenario (--calm-on, e.g. --calm-on "
                         "still-air-real)")
    if calm_on is not None:
        calm_scn = check_calm_scenario(base, calm_on, calm_runs)
        check_flight_condition(calm_scn)
        calm = (calm_scn, settled_hose(calm_scn), calm_runs, surface_travel_rad(calm_scn), calm_weight)
    space = {f"{s}.{f}": _bounds(base, s, f) for s, f in free_gains(base, controller)}
    training = [(base, settled_hose(base))] + [(scn, settled_hose(scn)) for scn in extra]
    t0 = time.perf_counter()
    sampler = optuna.samplers.CmaEsSampler(seed=sampler_seed, warn_independent_sampling=False)
    optuna.logging.set_verbosity(optuna.logging.WARNING)
    study = optuna.create_study(direction="minimize", sampler=sampler)
    # trial 0 is the starting scenario itself (a gain at 0, a term switched off, stays 0 there)
    study.enqueue_trial({k: int(v[0]) if _is_choice(k) else v[0] for k, v in space.items()
                         if v[0] != 0.0 or _is_int(base, k) or _is_fraction(k) or _is_choice(k)})
    parts: dict[int, dict] = {}
    trial_params: dict[int, dict] = {}
    pool = process_pool(workers) if workers > 1 else None
    try:
        def objective(trial):
            params = {}
            for k, (g0, lo, hi) in space.items():
                if _is_choice(k):
                    params[k] = _CHOICES[tuple(k.split("."))][trial.suggest_int(k, int(lo), int(hi))]
                elif _is_int(base, k):
                    params[k] = trial.suggest_int(k, int(lo), int(hi))
                elif _is_fraction(k):
                    params[k] = trial.suggest_float(k, lo, hi)
                elif g0 == 0.0 and trial.number == 0:
                    params[k] = 0.0  # the start exactly as given (a switched-off term)
                else:
                    params[k] = trial.suggest_float(k, lo, hi, log=True)
            why = _rejected(base, controller, params)
            if why is not None:  # not flown and never ranked (CMA-ES learns from completed trials)
                parts[trial.number] = {"J": math.inf, "rejected": why}
                trial_params[trial.number] = dict(params)
                raise optuna.TrialPruned(why)
            val = _trial_value(pool, base, controller, params, training, train_seed, train_runs, workers, calm,
                               activity)
            parts[trial.number] = val
            trial_params[trial.number] = dict(params)
            if progress:
                best = min(p["J"] for p in parts.values())
                print(f"trial {trial.number + 1}/{budget}: J = {val['J']:.4f} (success "
                      f"{val['success_rate']:.2f}, median R_max {val['R_max_median_m']:.3f} m{_calm_text(val)}), best "
                      f"{best:.4f}, {time.perf_counter() - t0:.0f} s", flush=True)
            return val["J"]

        study.optimize(objective, n_trials=budget)
        chosen, validation = study.best_trial.number, None
        if validate_runs > 0:
            vseed = train_seed + VALIDATION_SEED_OFFSET
            chosen, cands = choose_on_validation(
                parts, trial_params, validate_top,
                lambda params: _trial_value(pool, base, controller, params, training, vseed, validate_runs,
                                            workers, calm, activity))
            validation = {"seed": vseed, "runs": validate_runs, "top": validate_top, "chosen": chosen,
                          "candidates": cands}
            if progress:
                for c in cands:
                    print(f"validation: trial {c['trial'] + 1}: training J {c['train_J']:.4f}, validation J "
                          f"{c['validation_J']:.4f}{'  <- chosen' if c['trial'] == chosen else ''}", flush=True)
    finally:
        if pool is not None:
            pool.shutdown()
    result = {"scenario": base.name, "controller": controller, "params": dict(trial_params[chosen]),
              "objective": parts[chosen], "start": parts[0], "budget": budget, "validation": validation,
              "train_seed": train_seed, "train_runs": train_runs, "sampler_seed": sampler_seed,
              "also_train_on": [scn.name for scn in extra],
              "calm_on": calm[0].name if calm else None, "calm_runs": calm_runs if calm else 0,
              "calm_weight": calm_weight, "activity": list(activity),
              "trials": [parts[i]["J"] for i in sorted(parts)],
              "trial_params": [trial_params[i] for i in sorted(trial_params)], "elapsed_s": time.perf_counter() - t0}
    if out is not None:
        out.write_text(tuned_scenario_toml(base, result, command))
        result["out"] = str(out)
    return result


def tuning_key(scenarios, controller: str) -> dict:
    """What decides a tuning besides its budget, runs and seeds: the package version, the scenarios
    it flies (as dumped), the tuned scenario's free gains and the protocol's objective (its surfaces
    and weights). A tuning kept with this key is reused only while it is unchanged (scripts that
    keep their tunings; a change of the code that none of these show needs their ``--retune``)."""
    from . import __version__

    scns = [load_scenario(s) if isinstance(s, (str, Path)) else s for s in scenarios]
    return {"version": __version__, "scenarios": [s.model_dump_json() for s in scns],
            "free_gains": [f"{a}.{b}" for a, b in free_gains(scns[0], controller)],
            "objective": {"activity": list(ACTIVITY), "W_RMAX": W_RMAX, "W_ACTIVITY": W_ACTIVITY, "W_CALM": W_CALM,
                          "CALM_PP_REF_RAD": CALM_PP_REF_RAD, "R_CAP_M": R_CAP_M}}


def written_params(params: dict) -> dict:
    """Tuned gains as the scenario file writes them: a float to 6 significant digits."""
    return {k: v if isinstance(v, (int, str)) else float(f"{v:.6g}") for k, v in params.items()}


def calm_pp_text(parts: dict) -> str:
    """The calm-air peak to peak of each counted surface in J's parts, in degrees, e.g. 'aileron
    0.70 + rudder 1.20' (empty without the calm term)."""
    return " + ".join(f"{k[len('calm_'):-len('_pp_rad')]} {math.degrees(v):.2f}" for k, v in parts.items()
                      if k.startswith("calm_") and k.endswith("_pp_rad") and k != "calm_pp_rad")


def _calm_text(parts: dict) -> str:
    each = calm_pp_text(parts)
    return f", calm p-p {each} deg" if each else ""


def _activity_text(result: dict) -> str:
    """The surfaces the activity and calm terms counted (a file before the rudder was counted has
    no "activity": it counted the aileron and elevator)."""
    return f"; {' + '.join(result.get('activity') or ('aileron', 'elevator'))}"


def tuned_scenario_toml(base: Scenario, result: dict, command: str | None) -> str:
    """The tuned gains as a scenario file inheriting the starting scenario."""
    import tomli_w

    c = result["controller"]
    o, s = result["objective"], result["start"]
    head = [
        f"# Tuned gains of {c} for {base.name} by the fair tuning protocol (aardock.tuning).",
        f"# Command: {command or 'aardock.tuning.tune(...)'}",
        f"# Budget {result['budget']} trials, Optuna CMA-ES (sampler seed {result['sampler_seed']}); "
        f"training runs 0..{result['train_runs'] - 1} of campaign seed {result['train_seed']}"
        + (f", flown in {base.name} and in {', '.join(result['also_train_on'])}." if result.get("also_train_on")
           else "."),
        f"# Objective J = (1 - S) + {W_RMAX} median(min(R_max, {R_CAP_M} m))/R0 + {W_ACTIVITY} "
        f"mean surface rate (rad/s{_activity_text(result)}) + fraction of runs diverged + mean fraction of the "
        "run lost to divergence"
        + (f" + {result.get('calm_weight', W_CALM):g} mean calm-air peak to peak (summed over those surfaces) / "
           f"{math.degrees(CALM_PP_REF_RAD):g} deg (runs "
           f"0..{result['calm_runs'] - 1} in {result['calm_on']}, no turbulence)." if result.get("calm_on") else "."),
        f"# Start: J = {s['J']:.4f} (S = {s['success_rate']:.3f}{_calm_text(s)}); tuned: J = {o['J']:.4f} "
        f"(S = {o['success_rate']:.3f}, median R_max {o['R_max_median_m']:.3f} m{_calm_text(o)}) on the training "
        "runs.",
    ]
    v = result.get("validation")
    if v:
        cv = next(c for c in v["candidates"] if c["trial"] == v["chosen"])
        head.append(f"# Chosen among the {len(v['candidates'])} best trials by J on validation runs 0..{v['runs'] - 1} "
                    f"of campaign seed {v['seed']}: trial {v['chosen'] + 1}, validation J = {cv['validation_J']:.4f} "
                    f"(S = {cv['validation']['success_rate']:.3f}); the tuned J above is that trial's on the "
                    "training runs.")
    seeds = f"{result['train_seed']}" + (f" and {result['validation']['seed']}" if result.get("validation") else "")
    head += [
        f"# Judge it on held-out seeds: aardock campaign <this file> --controllers {c} --seed N, N other "
        f"than {seeds} (name the controller: another one would fly these gains).",
    ]
    body = {"base": base.name, "name": f"{base.name}-{c}-tuned",
            "description": f"{base.description} [{c} tuned: {result['budget']} trials, train seed "
                           f"{result['train_seed']}]",
            "controller": {"kind": c, **_updates(written_params(result["params"]))}}
    return "\n".join(head) + "\n" + tomli_w.dumps(body)


def disjoint_seeds(train_seed: int, train_runs: int, eval_seed: int, eval_runs: int) -> bool:
    """True when no turbulence seed of the evaluation campaign was drawn for training."""
    from .campaign import Dispersions, draw_run

    base, d = Scenario(), Dispersions()
    train = {draw_run(base, d, train_seed, k)[1]["turbulence_seed"] for k in range(train_runs)}
    test = {draw_run(base, d, eval_seed, k)[1]["turbulence_seed"] for k in range(eval_runs)}
    return not (train & test)
