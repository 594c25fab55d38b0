"""BHOSM's calm-air oscillation against its tracking (issue 10): what removing it costs.

    PYTHONPATH=src python scripts/limit_cycle_tradeoff.py [--seeds 100] [--workers 2] [--write]

The super-twisting rate law w4 = b sig(e4)^1/2 + integral a sign(e4) has an unbounded gain at
e4 = 0; with the lag of the rest of the loop this gives a self-sustained oscillation (the
chattering of a continuous sliding-mode law with unmodelled dynamics: Boiko & Fridman, IEEE
TAC 50(9), 2005). Two ways to remove it are flown here, each on the same seeds:

* a boundary layer phi (``st_boundary_radps``): inside |e4| < phi the law is linear, a PI with
  gains b / sqrt(phi) and a / phi, so its gain is bounded;
* the implicit discretisation (``st_discretization = "implicit"``, Brogliato, Polyakov & Efimov,
  IEEE TAC 65(8), 2020), which removes chattering caused by the discrete sign.

Worlds: the paper's (case1-light without turbulence for calm air, case2-moderate for tracking,
the shipped gains) and the realistic one (still-air-real and case1-light-real, the controller
section of case2-moderate-real-bhosm-tuned). Turbulence seeds 7000 .. 7000 + seeds - 1 (disjoint
from the tuning and evaluation draws). Calm air is one deterministic run: aileron peak to peak
over the metrics window (30-100 s, which includes the move onto the drogue at 30 s) and over
60-100 s (the steady oscillation alone). --write puts the table into docs/LIMIT-CYCLE.md
(generated; do not edit by hand).
"""

from __future__ import annotations

import argparse
import math
import time

import numpy as np
from _docs import emit  # scripts/_docs.py (the script's folder is on sys.path)

from aardock.parallel import process_pool

SEED0 = 7000
R0 = 0.3
TUNED_REAL = "case2-moderate-real-bhosm-tuned"
WORLDS = (  # (world, calm-air scenario, turbulence scenario, controller section from)
    ("paper", "case1-light", "case2-moderate", None),
    ("realistic", "still-air-real", "case1-light-real", TUNED_REAL),
)
VARIANTS = (  # (label, gains update)
    ("shipped gains", {}),
    ("boundary layer 0.03 rad/s", {"st_boundary_radps": 0.03}),
    ("boundary layer 0.1 rad/s", {"st_boundary_radps": 0.1}),
    ("boundary layer 0.2 rad/s", {"st_boundary_radps": 0.2}),
    ("boundary layer 0.3 rad/s", {"st_boundary_radps": 0.3}),
    ("implicit discretisation", {"st_discretization": "implicit", "st_boundary_radps": 0.0}),
)


def _scenario(name, tuned, gains):
    from aardock.io.scenario import load_scenario

    scn = load_scenario(name)
    if tuned:
        scn = scn.with_updates(controller=load_scenario(tuned).model_dump(exclude_unset=True)["controller"])
    return scn.with_updates(controller={"gains": gains}) if gains else scn


def _calm(args):
    world, name, tuned, label, gains = args
    from aardock.io.results import metrics_of
    from aardock.sim import simulate

    scn = _scenario(name, tuned, gains)
    if world == "paper":
        scn = scn.with_updates(flows={"turbulence": "none"})
    r = simulate(scn, "bhosm")
    m = metrics_of(r)
    if m["diverged"]:
        return world, label, (math.inf, math.inf, math.inf, math.nan)
    t, ail = r.column("t"), r.column("u_act")[:, 0]
    steady = ail[t >= 60.0]
    steady_pp_deg = float(np.ptp(steady) * 180 / math.pi)
    # the strongest line of the steady aileron's spectrum (Hann window, mean removed), above 0.1 Hz
    f = np.fft.rfftfreq(len(steady), float(t[1] - t[0]))
    amp = np.abs(np.fft.rfft((steady - steady.mean()) * np.hanning(len(steady))))
    band = f > 0.1
    peak_hz = float(f[band][np.argmax(amp[band])])
    return world, label, (float(m["R_max_m"]), float(m["aileron_pp_deg"]), steady_pp_deg, peak_hz)


def _turbulent(args):
    world, name, tuned, label, gains, seeds = args
    from aardock.io.results import metrics_of
    from aardock.sim import simulate

    scn = _scenario(name, tuned, gains)
    R = []
    for i in range(seeds):
        m = metrics_of(simulate(scn.with_updates(flows={"seed": SEED0 + i}), "bhosm", log=False))
        R.append(float(m["R_max_m"]) if not m["diverged"] else math.inf)
    return world, label, np.array(R)


def mcnemar_p(ref_ok: np.ndarray, var_ok: np.ndarray) -> tuple[int, int, float]:
    """Exact McNemar test of two paired success vectors: (seeds only the variant docks, seeds only
    the reference docks, two-sided p) from the binomial test of the discordant pairs."""
    from scipy.stats import binomtest

    gained, lost = int(np.sum(var_ok & ~ref_ok)), int(np.sum(ref_ok & ~var_ok))
    p = 1.0 if gained + lost == 0 else float(binomtest(min(gained, lost), gained + lost, 0.5).pvalue)
    return gained, lost, p


def main():
    from aardock.campaign import wilson_interval

    ap = argparse.ArgumentParser()
    ap.add_argument("--seeds", type=int, default=100)
    ap.add_argument("--workers", type=int, default=2)
    ap.add_argument("--write", action="store_true")
    a = ap.parse_args()
    t0 = time.perf_counter()
    calm_jobs = [(w, calm, tuned, lab, g) for w, calm, _, tuned in WORLDS for lab, g in VARIANTS]
    turb_jobs = [(w, turb, tuned, lab, g, a.seeds) for w, _, turb, tuned in WORLDS for lab, g in VARIANTS]
    with process_pool(a.workers) as ex:
        calm = {(w, lab): v for w, lab, v in ex.map(_calm, calm_jobs)}
        turb = {(w, lab): v for w, lab, v in ex.map(_turbulent, turb_jobs)}
    lines = ["# BHOSM's calm-air oscillation against its tracking (`scripts/limit_cycle_tradeoff.py`)", "",
             "Generated; do not edit by hand. Each row changes only BHOSM's super-twisting rate law; "
             "the module docstring of the script says why and how. Calm air: one run, aileron peak to "
             "peak over the metrics window (30-100 s, including the move onto the drogue at 30 s) and "
             f"over 60-100 s, with the strongest line of the 60-100 s aileron spectrum. Turbulence: seeds "
             f"{SEED0}..{SEED0 + a.seeds - 1}, success R <= {R0} m over the metrics window and no "
             "divergence (Wilson 95 %); a diverged run counts as infinite R_max. Paired against the "
             "shipped law on the same seeds: seeds only the variant docks / only the shipped law docks, "
             "exact McNemar p (no correction for the five comparisons per world).", ""]
    for world, calm_name, turb_name, tuned in WORLDS:
        src = f"the controller section of `{tuned}`" if tuned else "the shipped gains"
        lines += [f"## The {world} world ({calm_name} calm, {turb_name} turbulent; {src})", "",
                  "| rate law | calm aileron p-p 30-100 s (deg) | calm aileron p-p 60-100 s (deg) | "
                  f"calm aileron line (Hz) | {turb_name} success | paired vs shipped (gained / lost, p) | "
                  "median R_max (m) | diverged |",
                  "|---|---|---|---|---|---|---|---|"]
        ref_ok = turb[(world, VARIANTS[0][0])] <= R0
        for lab, _ in VARIANTS:
            _, pp, pp60, peak = calm[(world, lab)]
            R = turb[(world, lab)]
            ok = int(np.sum(R <= R0))
            lo, hi = wilson_interval(ok, len(R))
            paired = "-"
            if lab != VARIANTS[0][0]:
                gained, lost, p = mcnemar_p(ref_ok, R <= R0)
                paired = f"{gained} / {lost}, p {p:.2g}"
            lines.append(f"| {lab} | {pp:.2f} | {pp60:.3f} | {peak:.2f} | {ok}/{len(R)} [{lo:.2f}, {hi:.2f}] | "
                         f"{paired} | {np.median(R):.3f} | {int(np.sum(~np.isfinite(R)))} |")
        lines.append("")
    n = len(calm_jobs) + len(turb_jobs) * a.seeds
    lines += [f"{n} runs in {time.perf_counter() - t0:.0f} s on {a.workers} processes.", ""]
    emit(lines, "LIMIT-CYCLE.md", a.write)


if __name__ == "__main__":
    main()
