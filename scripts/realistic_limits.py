"""What limits BHOSM in the realistic world (issue 10): the tuned realistic BHOSM flown over the
same seeds with one realism option (or one sensor) made ideal at a time.

    PYTHONPATH=src python scripts/realistic_limits.py [--seeds 100] [--workers 2] [--write]

World: the realistic one (case1-light-real, case2-moderate-real) with the controller section of
`case2-moderate-real-bhosm-tuned`, turbulence seeds 6000 .. 6000 + seeds - 1 (disjoint from the
tuning and evaluation draws, which use campaign-derived seeds). Each row removes one
imperfection; the rise in success over the full realistic row is what that imperfection costs.
A row with an option made ideal (or, in the INS-velocity latency sweep, changed) is *not* a
realistic result: it says what limits the realistic one. Further sections: the drogue's demanded
acceleration, the calm-air noise floor of the INS velocity through the course observer, and the
realistic and the paper's-world tuned sets each flown with groups of realism removed, down to
the paper's own scenarios (the gains or the world). --write puts the tables into
docs/REALISTIC-LIMITS.md (generated; do not edit by hand).
"""

from __future__ import annotations

import argparse
import math
import time

import numpy as np
from _docs import emit  # scripts/_docs.py (the script's folder is on sys.path)

from aardock.parallel import process_pool

CALM_TARGET_DEG = 0.5  # the calm-air aileron peak to peak asked of BHOSM over 30-100 s

SEED0 = 6000
CASES = ("case1-light-real", "case2-moderate-real")
TUNED = "case2-moderate-real-bhosm-tuned"
R0 = 0.3
IDEAL_SENSOR = {"noise": [0.0, 0.0, 0.0], "bias": [0.0, 0.0, 0.0], "bias_walk": [0.0, 0.0, 0.0],
                "delay_s": 0.0, "rate_hz": None, "lag_s": [0.0, 0.0, 0.0]}


def _tuned_bandwidths() -> tuple[float, ...]:
    """The tuned set's observer bandwidths [Vk, X1, X2, X3, X4] (rad/s; fixed by the tuning, not tuned)."""
    from aardock.io.scenario import load_scenario

    return load_scenario(TUNED).controller.gains.observer_bandwidths


TUNED_BW = _tuned_bandwidths()[2]  # the flight-path (course) loop's, as the tuned set flies it


def _world_crossover() -> float:
    """The realistic world's aided-velocity crossover (rad/s), as the tuned set's scenario flies it."""
    from aardock.io.scenario import load_scenario

    return load_scenario(TUNED).navigation.velocity_crossover_radps


WORLD_CROSSOVER = _world_crossover()


def _course_observer_bw(w: float) -> dict:
    """Updates that set the boundary-layer bandwidth of the flight-path loop's observers (X2 =
    [chi, gamma]) to w rad/s, the others as the tuned set has them."""
    bw = list(_tuned_bandwidths())
    bw[2] = w
    return {"controller": {"gains": {"observer_bw": bw}}}


# (label, scenario updates)
VARIANTS = (
    ("all realism (the realistic world)", {}),
    ("paper aerodynamics", {"receiver": {"aerodynamics": "paper"}}),
    ("ideal actuators (no servo lag or rate limit)", {"actuators": {"model": "ideal"}}),
    ("controller at the loop rate, no computation delay", {"controller": {"rate_hz": None,
                                                                          "computation_delay_s": 0.0}}),
    # (the aided velocity is the filter's: off with it, the INS velocity as measured)
    ("no navigation filter (drogue rate from the TD)", {"navigation": {"filter": "none",
                                                                       "velocity_crossover_radps": 0.0},
                                                        "controller": {"gains": {"drogue_rate": "td"}}}),
    ("ideal sensors (all)", {"sensors": {"model": "ideal"}}),
    ("ideal INS position", {"sensors": {"ins_position": IDEAL_SENSOR}}),
    ("ideal INS velocity", {"sensors": {"ins_velocity": IDEAL_SENSOR}}),
    ("ideal attitude", {"sensors": {"attitude": {k: v for k, v in IDEAL_SENSOR.items() if k != "lag_s"}}}),
    ("ideal IMU rates", {"sensors": {"imu_rates": IDEAL_SENSOR}}),
    ("ideal air data", {"sensors": {"air_data": IDEAL_SENSOR}}),
    ("ideal relative navigation", {"sensors": {"relative_navigation": IDEAL_SENSOR | {"noise_per_m": 0.0}}}),
    # which part of the relative navigation: its noise, its bias, or its latency and rate
    ("relative navigation without noise", {"sensors": {"relative_navigation": {"noise": [0.0, 0.0, 0.0],
                                                                              "noise_per_m": 0.0}}}),
    ("relative navigation without bias", {"sensors": {"relative_navigation": {"bias": [0.0, 0.0, 0.0],
                                                                             "bias_walk": [0.0, 0.0, 0.0]}}}),
    ("relative navigation without latency, every step", {"sensors": {"relative_navigation": {
        "delay_s": 0.0, "rate_hz": None, "lag_s": [0.0, 0.0, 0.0]}}}),
    # the INS velocity's latency alone, swept (the spec: 0.02 s): why an ideal INS velocity docks
    # less; rows above 0.02 s make the velocity *worse* than the spec
    ("INS velocity latency 0 s (the rest of it as cited)", {"sensors": {"ins_velocity": {"delay_s": 0.0}}}),
    ("INS velocity latency 0.04 s", {"sensors": {"ins_velocity": {"delay_s": 0.04}}}),
    ("INS velocity latency 0.06 s", {"sensors": {"ins_velocity": {"delay_s": 0.06}}}),
    ("INS velocity latency 0.1 s", {"sensors": {"ins_velocity": {"delay_s": 0.1}}}),
    # design changes, not ideal parts: realistic-world results of another design
    # the tuned bandwidth w0 doubled and halved, quartered, divided by 8
    *((f"course-loop observer bandwidth {f * TUNED_BW:.3g} rad/s"
       + (f" (the tuned set's: {TUNED_BW:.3g})" if i == 0 else ""),
       _course_observer_bw(f * TUNED_BW)) for i, f in enumerate((2.0, 0.5, 0.25, 0.125))),
    ("drogue rate fed forward in full (eq 14, weight 1)", {"controller": {"gains": {"drogue_rate_weight": 1.0}}}),
    # the CG velocity: the realistic world's is aided by the IMU's accelerometers (sensing.navigation;
    # the accelerometers as cited); the INS velocity as measured (not aided), whose noise the course
    # observer differentiates, and the world's crossover halved and doubled
    ("INS velocity as measured, not aided (crossover 0)", {"navigation": {"velocity_crossover_radps": 0.0}}),
    *((f"accelerometer-aided velocity, crossover {kv:g} rad/s", {"navigation": {"velocity_crossover_radps": kv}})
      for kv in (WORLD_CROSSOVER / 2, WORLD_CROSSOVER * 2)),
    ("navigation filter drogue acceleration density x0.1", {"navigation": {"drogue_accel_psd": 0.1}}),
    ("navigation filter drogue acceleration density x0.01", {"navigation": {"drogue_accel_psd": 0.01}}),
)
CALM = "still-air-real"


def _job(args):
    case, label, updates, seeds = args
    from aardock.io.results import metrics_of
    from aardock.io.scenario import load_scenario
    from aardock.sim import simulate

    ctrl = load_scenario(TUNED).model_dump(exclude_unset=True)["controller"]
    base = load_scenario(case).with_updates(controller=ctrl)
    if updates:
        base = base.with_updates(**updates)
    R, pp = [], []
    for i in range(seeds):
        m = metrics_of(simulate(base.with_updates(flows={"seed": SEED0 + i}), "bhosm", log=False))
        R.append(float(m["R_max_m"]) if not m["diverged"] else math.inf)
        pp.append(float(m["aileron_pp_deg"]) if not m["diverged"] else math.inf)  # a diverged run: no activity figure
    return case, label, np.array(R), np.array(pp)


def _calm(args):
    """One calm-air run (``still-air-real``, its own seed) of a variant, full log: the aileron's
    peak to peak over the metrics window (30-100 s, with the move onto the drogue at 30 s) and
    over 60-100 s, and the bank command's (mu*, eq 8) over 60-100 s [deg]."""
    label, updates = args
    import aardock
    from aardock.io.scenario import load_scenario

    ctrl = load_scenario(TUNED).model_dump(exclude_unset=True)["controller"]
    scn = load_scenario(CALM).with_updates(controller=ctrl)
    if updates:
        scn = scn.with_updates(**updates)
    ds = aardock.simulate(scn, "bhosm")
    if ds.attrs.get("diverged"):
        return label, (math.inf, math.inf, math.inf)
    t = ds["time"].values
    win, late = t >= scn.timing.metrics_start_s, t >= 60.0
    pp = [math.degrees(float(np.ptp(ds[v].values[m]))) for v, m in
          (("aileron", win), ("aileron", late), ("cmd_mu", late))]
    return label, tuple(pp)


# the calm-air noise floor: INS velocity white noise alone (every other sensor ideal) against the
# course-loop observer's bandwidth
FLOOR_BW = (TUNED_BW, TUNED_BW / 2)
FLOOR_SIGMA = (0.0, 0.005, 0.01, 0.02)  # m/s per axis; the cited value is 0.01
G = 9.80665


def _noise_floor(args):
    """One calm-air run with every sensor ideal but the INS velocity's white noise (sigma_v per
    axis, no bias, walk or latency, every step), course-loop observer bandwidth w: the bank command's
    standard deviation and the aileron's peak to peak over 60-100 s [deg].

    Why sigma_v w / g: the course is chi = atan2(v_E, v_N), so its noise is sigma_v / V. Inside
    its boundary layer the course observer is linear with bandwidth w and its disturbance
    estimate differentiates the measured course up to w: noise of order w sigma_v / V on
    dchi/dt. Eq 8's bank command sets the turn rate, V dchi/dt ~ g tan mu*, so mu* carries noise
    of order (V / g) w sigma_v / V = sigma_v w / g, the speed cancelling. The script measures the
    factor in front of it."""
    w, sv = args
    import aardock
    from aardock.io.scenario import load_scenario

    ctrl = load_scenario(TUNED).model_dump(exclude_unset=True)["controller"]
    scn = load_scenario(CALM).with_updates(controller=ctrl).with_updates(sensors={"model": "ideal"})
    # the INS velocity as measured, not aided: the mechanism the aided velocity removes
    scn = scn.with_updates(sensors={"ins_velocity": IDEAL_SENSOR | {"noise": [sv, sv, sv]}},
                           navigation={"velocity_crossover_radps": 0.0}, **_course_observer_bw(w))
    ds = aardock.simulate(scn, "bhosm")
    if ds.attrs.get("diverged"):
        return (w, sv), (math.inf, math.inf)
    late = ds["time"].values >= 60.0
    return (w, sv), (math.degrees(float(np.std(ds["cmd_mu"].values[late]))),
                     math.degrees(float(np.ptp(ds["aileron"].values[late]))))


# the gains or the world: the realistic tuned set and the paper's world tuned set, each flown with
# groups of realism removed, down to the paper's own world
PAPER_TUNED = "case2-moderate-bhosm-tuned"
SETS = (("realistic tuned set", TUNED), ("paper's-world tuned set", PAPER_TUNED))
PAPER_CASE = {"case1-light-real": "case1-light", "case2-moderate-real": "case2-moderate"}
WORLDS = (
    ("the realistic world", {}),
    ("ideal actuators", {"actuators": {"model": "ideal"}}),
    ("ideal sensors", {"sensors": {"model": "ideal"}}),
    ("ideal actuators and sensors", {"actuators": {"model": "ideal"}, "sensors": {"model": "ideal"}}),
    ("the paper's world", None),  # the paper's scenario itself
)


def _set_controller(name: str, paper_world: bool) -> dict:
    """A tuned set's controller section to fly in another scenario: the set's kind and gains;
    the loop rate and computation delay are the world's, and in the paper's world the drogue
    rate is the TD's and there is no t2* floor (as the paper has it)."""
    from aardock.io.scenario import load_scenario

    ctrl = load_scenario(name).model_dump(exclude_unset=True)["controller"]
    ctrl.pop("rate_hz", None)
    ctrl.pop("computation_delay_s", None)
    if paper_world:
        ctrl.setdefault("gains", {}).update(drogue_rate="td", t2_min_deg=None)
    return ctrl


def _cross(args):
    """success and R_max of one tuned set in one world (a case, a group of realism removed)."""
    set_name, case, world, updates, seeds = args
    from aardock.io.results import metrics_of
    from aardock.io.scenario import load_scenario
    from aardock.sim import simulate

    if updates is None:
        base = load_scenario(PAPER_CASE[case]).with_updates(controller=_set_controller(set_name, True))
    else:
        base = load_scenario(case).with_updates(controller=_set_controller(set_name, False))
        if updates:
            base = base.with_updates(**updates)
    R = []
    for i in range(seeds):
        m = metrics_of(simulate(base.with_updates(flows={"seed": SEED0 + i}), "bhosm", log=False))
        R.append(float(m["R_max_m"]) if not m["diverged"] else math.inf)
    return (set_name, case, world), np.array(R)


def _demand(case: str) -> dict:
    """What the drogue asks of the receiver in one realistic run (seed SEED0, full log): the 95th
    percentile of the drogue's lateral and vertical acceleration against the receiver's own (the
    CG's, which the loops can produce), over the metrics window; second differences of the 50 Hz
    log, smoothed over 0.2 s so that the hose's numerical ripple does not count."""
    import aardock
    from aardock.io.scenario import load_scenario

    ctrl = load_scenario(TUNED).model_dump(exclude_unset=True)["controller"]
    scn = load_scenario(case).with_updates(controller=ctrl, flows={"seed": SEED0})
    ds = aardock.simulate(scn, "bhosm")
    t = ds["time"].values
    dt = float(t[1] - t[0])
    win = t >= scn.timing.metrics_start_s
    k = max(1, round(0.2 / dt))

    def acc(x):
        sm = np.convolve(x, np.ones(k) / k, mode="same")
        return np.gradient(np.gradient(sm, dt), dt)[win][k:-k]

    out = {}
    for axis, name in (("east", "lateral"), ("down", "vertical")):
        out[f"drogue_{name}"] = float(np.percentile(np.abs(acc(ds[f"drogue_{axis}"].values)), 95))
        out[f"receiver_{name}"] = float(np.percentile(np.abs(acc(ds[axis].values)), 95))
    return out


def main():
    from aardock.campaign import wilson_interval
    from aardock.io.scenario import load_scenario
    from aardock.receiver.atmosphere import G0

    ap = argparse.ArgumentParser()
    ap.add_argument("--seeds", type=int, default=100)
    ap.add_argument("--workers", type=int, default=2)
    ap.add_argument("--write", action="store_true")
    a = ap.parse_args()
    t0 = time.perf_counter()
    jobs = [(c, lab, upd, a.seeds) for c in CASES for lab, upd in VARIANTS]
    with process_pool(a.workers) as ex:
        res = {(c, lab): (r, pp) for c, lab, r, pp in ex.map(_job, jobs)}
        calm = dict(ex.map(_calm, list(VARIANTS)))
        floor = dict(ex.map(_noise_floor, [(w, sv) for w in FLOOR_BW for sv in FLOOR_SIGMA]))
        # the realistic set in the realistic world is the first table's first row: the same runs
        cross = {(TUNED, c, WORLDS[0][0]): res[(c, VARIANTS[0][0])][0] for c in CASES}
        cross_jobs = [(name, c, w, upd, a.seeds) for _, name in SETS for c in CASES for w, upd in WORLDS
                      if (name, c, w) not in cross]
        cross.update(ex.map(_cross, cross_jobs))
    lines = ["# What limits BHOSM in the realistic world (`scripts/realistic_limits.py`)", "",
             "Generated; do not edit by hand. The tuned realistic BHOSM "
             f"(`{TUNED}`'s controller section) over turbulence seeds {SEED0}..{SEED0 + a.seeds - 1}; "
             "each row below the first makes one imperfection ideal (the last rows instead sweep the INS "
             "velocity's latency, the cited 0.02 s, to 0 and beyond), so only the first row is a "
             f"realistic-world result. Success: R <= {R0} m over the metrics window, no divergence "
             "(Wilson 95 %). A diverged run counts as infinite R_max and aileron peak to peak in the "
             "medians. The last rows are not ideal parts but other designs, flown in the realistic world: "
             "other bandwidths of the course-loop observer's boundary layer (the flight-path loop X2 = [chi, gamma], "
             "whose estimate enters the bank command), the CG velocity as the INS measures it (not aided) and "
             "aided by the IMU's accelerometers at other crossovers (the navigation filter's "
             f"`velocity_crossover_radps`; the realistic world's: {WORLD_CROSSOVER:g} rad/s, accelerometers as "
             "cited), the drogue "
             "command's rate fed forward in full "
             "(the paper's eq 14; the tuned set's weight is in its file) and a smoother drogue estimate "
             "of the navigation "
             f"filter (shared by every controller). Calm air: one run of `{CALM}` (no turbulence; wake and "
             "bow wave on), the aileron's peak to peak over the metrics window (30-100 s, with the move "
             "onto the drogue at 30 s) and over 60-100 s, and the bank command mu* = atan(t1*/t2*)'s over "
             "60-100 s (the target asked of BHOSM is an aileron peak to peak of 0.5 deg over 30-100 s).", "",
             "| variant | " + " | ".join(f"{c} success | {c} median R_max (m) | {c} median aileron p-p (deg)"
                                        for c in CASES)
             + " | calm aileron p-p 30-100 s (deg) | calm aileron p-p 60-100 s (deg) | calm bank command p-p "
             "60-100 s (deg) |",
             "|---|" + "---|---|---|" * len(CASES) + "---|---|---|"]
    for lab, _ in VARIANTS:
        cells = []
        for c in CASES:
            r, pp = res[(c, lab)]
            ok = int(np.sum(r <= R0))
            lo, hi = wilson_interval(ok, len(r))
            cells.append(f"{ok}/{len(r)} [{lo:.2f}, {hi:.2f}] | {np.median(r):.3f} | {np.median(pp):.1f}")
        cells += [f"{v:.2f}" for v in calm[lab]]
        lines.append(f"| {lab} | " + " | ".join(cells) + " |")
    ideal = calm.get("ideal sensors (all)")
    if ideal is not None:
        lines += ["", f"Calm air with every sensor ideal: {ideal[0]:.2f} deg over 30-100 s, {ideal[1]:.2f} over "
                  f"60-100 s. The difference is the move onto the drogue when tracking starts at 30 s, so the "
                  f"transient alone is {'above' if ideal[0] > CALM_TARGET_DEG else 'within'} the "
                  f"{CALM_TARGET_DEG} deg asked over 30-100 s; with the cited sensors the 60-100 s figure "
                  f"({calm[VARIANTS[0][0]][1]:.2f} deg) is what the sensors' noise adds without it."]
    lines += ["", "## What the drogue demands (one run per case, seed "
              f"{SEED0}, full log)", "",
              "95th percentile over the metrics window of |acceleration| (m/s^2), from the log's "
              "second differences smoothed over 0.2 s. The receiver's CG must match the drogue's "
              "lateral and vertical motion; the lateral one only through bank (a_y = g tan mu), "
              "behind the roll loop, the servos and the one-frame computation delay, and the "
              "relative navigation reports the drogue 60 ms late at 25 Hz.", "",
              "| case | drogue lateral | receiver lateral | drogue vertical | receiver vertical |",
              "|---|---|---|---|---|"]
    demand = {c: _demand(c) for c in CASES}
    for c, d in demand.items():
        lines.append(f"| {c} | {d['drogue_lateral']:.2f} | {d['receiver_lateral']:.2f} | "
                     f"{d['drogue_vertical']:.2f} | {d['receiver_vertical']:.2f} |")
    mu_max = load_scenario(TUNED).controller.gains.mu_max_deg
    top = max(d["drogue_lateral"] for d in demand.values())
    reach = G0 * math.tan(math.radians(mu_max))
    lines += ["", f"What the receiver could do sideways: its bank command limit (the tuned set's mu_max = "
              f"{mu_max:g} deg) allows g tan(mu_max) = {reach:.1f} m/s^2, {reach / top:.0f} times the drogue's "
              f"largest demand above ({top:.2f} m/s^2). The receiver's lateral acceleration falls short of the "
              "drogue's not for want of bank authority; what it is short of is how soon the bank comes, behind the "
              "roll loop, the servos and the delays (docs/LATERAL-TRACKING.md measures how far and how late each "
              "controller's probe follows the drogue sideways)."]
    lines += ["", "## The calm-air noise floor: INS velocity noise through the course observer", "",
              f"One `{CALM}` run per row with every sensor ideal except the INS velocity's white noise "
              "sigma_v per axis (no bias, walk or latency, every step; the cited sensor: 0.01 m/s), the velocity "
              "as measured, not aided by the accelerometers (the mechanism the realistic world's aided velocity "
              "removes), at the tuned "
              "course-loop observer bandwidth w and at half of it. The course chi = atan2(v_E, v_N) "
              "carries noise sigma_v / V; the observer differentiates it up to w, and eq 8 turns a "
              "turn-rate error into bank, V dchi/dt ~ g tan mu*, so the bank command's noise is of order "
              "sigma_v w / g whatever the speed. 'noise part' is the bank command's standard deviation "
              "less, in quadrature, that of the sigma_v = 0 row (the controller's own motion with ideal "
              "sensors); 'factor' is the noise part over sigma_v w / g. The sigma_v = 0 rows' aileron "
              "is the tuned set's own activity with ideal sensors, under any sensor noise.", "",
              "| w (rad/s) | sigma_v (m/s) | bank command std (deg) | noise part (deg) | sigma_v w / g (deg) "
              "| factor | aileron p-p 60-100 s (deg) |", "|---|---|---|---|---|---|---|"]
    for w in FLOOR_BW:
        s0 = floor[(w, 0.0)][0]
        for sv in FLOOR_SIGMA:
            sd, pp = floor[(w, sv)]
            part = math.sqrt(max(sd * sd - s0 * s0, 0.0))
            est = math.degrees(sv * w / G)
            lines.append(f"| {w:.3g} | {sv:g} | {sd:.3f} | {part:.3f} | {est:.3f} | "
                         f"{part / est if est > 0 else float('nan'):.2f} | {pp:.2f} |".replace("| nan |", "| - |"))
    lines += ["", "## The gains or the world: each tuned set with realism removed", "",
              f"The realistic tuned set (`{TUNED}`) and the paper's-world tuned set (`{PAPER_TUNED}`), "
              f"BHOSM's gains each, over the same seeds ({SEED0}..{SEED0 + a.seeds - 1}). The first rows "
              "fly the realistic scenarios with the named parts made ideal (the rest as cited: full "
              "aerodynamics, the 50 Hz loop with one frame of delay, the navigation filter); the last "
              "row flies the paper's own scenarios (" + ", ".join(f"`{PAPER_CASE[c]}`" for c in CASES)
              + "), where the drogue rate is the TD's and t2* has no floor, as the paper has it. "
              "The paper's set was tuned in the paper's world, the realistic set in the realistic one, by "
              "the same protocol (the budget and training runs of each world, in each file's header; "
              "docs/REPRODUCTION.md section 9). Success: R <= "
              f"{R0} m over the metrics window, no divergence (Wilson 95 %); a diverged run counts as "
              "infinite R_max. docs/LIMITS-RETUNED.md goes one step further: it tunes BHOSM again for "
              "case 2 with the sensors or the actuators ideal.", "",
              "| world | " + " | ".join(f"{c}: {lab} success | median R_max (m) | diverged"
                                     for c in CASES for lab, _ in SETS) + " |",
              "|---|" + "---|---|---|" * len(CASES) * len(SETS)]
    for w, _ in WORLDS:
        cells = []
        for c in CASES:
            for _, name in SETS:
                r = cross[(name, c, w)]
                ok = int(np.sum(r <= R0))
                lo, hi = wilson_interval(ok, len(r))
                cells.append(f"{ok}/{len(r)} [{lo:.2f}, {hi:.2f}] | {np.median(r):.3f} | {int(np.sum(np.isinf(r)))}")
        lines.append(f"| {w} | " + " | ".join(cells) + " |")
    n_runs = len(jobs) * a.seeds + len(VARIANTS) + len(floor) + len(cross_jobs) * a.seeds
    lines += ["", f"{n_runs} runs in {time.perf_counter() - t0:.0f} s on {a.workers} processes.", ""]
    emit(lines, "REALISTIC-LIMITS.md", a.write)


if __name__ == "__main__":
    main()
