"""What limits BHOSM in the realistic world (issue 10): the tuned realistic BHOSM flown over the
same seeds with one realism option (or one sensor) made ideal at a time.

    PYTHONPATH=src python scripts/realistic_limits.py [--seeds 100] [--workers 2] [--write]

World: the realistic one (case1-light-real, case2-moderate-real) with the controller section of
`case2-moderate-real-bhosm-tuned`, turbulence seeds 6000 .. 6000 + seeds - 1 (disjoint from the
tuning and evaluation draws, which use campaign-derived seeds). Each row removes one
imperfection; the rise in success over the full realistic row is what that imperfection costs.
A row with an option made ideal (or, in the INS-velocity latency sweep, changed) is *not* a
realistic result: it says what limits the realistic one. --write puts the table into
docs/REALISTIC-LIMITS.md (generated; do not edit by hand).
"""

from __future__ import annotations

import argparse
import math
import time

import numpy as np
from _docs import emit  # scripts/_docs.py (the script's folder is on sys.path)

from aardock.parallel import process_pool

SEED0 = 6000
CASES = ("case1-light-real", "case2-moderate-real")
TUNED = "case2-moderate-real-bhosm-tuned"
R0 = 0.3
IDEAL_SENSOR = {"noise": [0.0, 0.0, 0.0], "bias": [0.0, 0.0, 0.0], "bias_walk": [0.0, 0.0, 0.0],
                "delay_s": 0.0, "rate_hz": None, "lag_s": [0.0, 0.0, 0.0]}
# (label, scenario updates)
VARIANTS = (
    ("all realism (the realistic world)", {}),
    ("paper aerodynamics", {"receiver": {"aerodynamics": "paper"}}),
    ("ideal actuators (no servo lag or rate limit)", {"actuators": {"model": "ideal"}}),
    ("controller at the loop rate, no computation delay", {"controller": {"rate_hz": None,
                                                                          "computation_delay_s": 0.0}}),
    ("no navigation filter (drogue rate from the TD)", {"navigation": {"filter": "none"},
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
)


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

    ap = argparse.ArgumentParser()
    ap.add_argument("--seeds", type=int, default=100)
    ap.add_argument("--workers", type=int, default=2)
    ap.add_argument("--write", action="store_true")
    a = ap.parse_args()
    t0 = time.perf_counter()
    jobs = [(c, lab, upd, a.seeds) for c in CASES for lab, upd in VARIANTS]
    with process_pool(a.workers) as ex:
        res = {(c, lab): (r, pp) for c, lab, r, pp in ex.map(_job, jobs)}
    lines = ["# What limits BHOSM in the realistic world (`scripts/realistic_limits.py`)", "",
             "Generated; do not edit by hand. The tuned realistic BHOSM "
             f"(`{TUNED}`'s controller section) over turbulence seeds {SEED0}..{SEED0 + a.seeds - 1}; "
             "each row below the first makes one imperfection ideal (the last rows instead sweep the INS "
             "velocity's latency, the cited 0.02 s, to 0 and beyond), so only the first row is a "
             f"realistic-world result. Success: R <= {R0} m over the metrics window, no divergence "
             "(Wilson 95 %). A diverged run counts as infinite R_max and aileron peak to peak in the "
             "medians.", "",
             "| variant | " + " | ".join(f"{c} success | {c} median R_max (m) | {c} median aileron p-p (deg)"
                                        for c in CASES) + " |",
             "|---|" + "---|---|---|" * len(CASES)]
    for lab, _ in VARIANTS:
        cells = []
        for c in CASES:
            r, pp = res[(c, lab)]
            ok = int(np.sum(r <= R0))
            lo, hi = wilson_interval(ok, len(r))
            cells.append(f"{ok}/{len(r)} [{lo:.2f}, {hi:.2f}] | {np.median(r):.3f} | {np.median(pp):.1f}")
        lines.append(f"| {lab} | " + " | ".join(cells) + " |")
    lines += ["", "## What the drogue demands (one run per case, seed "
              f"{SEED0}, full log)", "",
              "95th percentile over the metrics window of |acceleration| (m/s^2), from the log's "
              "second differences smoothed over 0.2 s. The receiver's CG must match the drogue's "
              "lateral and vertical motion; the lateral one only through bank (a_y = g tan mu), "
              "behind the roll loop, the servos and the one-frame computation delay, and the "
              "relative navigation reports the drogue 60 ms late at 25 Hz.", "",
              "| case | drogue lateral | receiver lateral | drogue vertical | receiver vertical |",
              "|---|---|---|---|---|"]
    for c in CASES:
        d = _demand(c)
        lines.append(f"| {c} | {d['drogue_lateral']:.2f} | {d['receiver_lateral']:.2f} | "
                     f"{d['drogue_vertical']:.2f} | {d['receiver_vertical']:.2f} |")
    lines += ["", f"{len(jobs) * a.seeds} runs in {time.perf_counter() - t0:.0f} s on {a.workers} processes.", ""]
    emit(lines, "REALISTIC-LIMITS.md", a.write)


if __name__ == "__main__":
    main()
