"""Check cases: shipped scenarios rerun against stored reference logs (tests/data/reference).

Like JSBSim's check cases, a refactor or a retune must not move the results silently. The
references were made by scripts/make_reference_runs.py (its NOTES.md says when and why).
Tolerances: a change of floating-point round-off alone (the refactor that introduced the
sensing stage) moved the probe error by 5e-11 m in still air; a real model or tuning change
moves it by millimetres or more. So positions must agree to 1e-5 m, angles to 1e-7 rad,
controls to 1e-6, and R_max to 1e-6 m.
"""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pytest

import aardock

REF = Path(__file__).parent / "data" / "reference"
CASES = [(c, k) for c in ("case1-light", "case2-moderate") for k in ("bhosm", "flc")]
TOL = {"time": 1e-12, "north": 1e-5, "east": 1e-5, "down": 1e-5, "e_y": 1e-5, "e_z": 1e-5,
       "drogue_east": 1e-5, "drogue_down": 1e-5, "Vk": 1e-6, "phi": 1e-7, "theta": 1e-7,
       "aileron": 1e-6, "elevator": 1e-6, "rudder": 1e-6, "throttle": 1e-6}


@pytest.mark.parametrize("case,controller", CASES)
def test_shipped_run_reproduces_its_reference_log(case, controller):
    ref = np.load(REF / f"{case}-{controller}.npz")
    ds = aardock.simulate(case, controller)
    for name, tol in TOL.items():
        got = (ds["time"].values if name == "time" else ds[name].values)[::10]
        assert got.shape == ref[name].shape, name
        err = float(np.max(np.abs(got - ref[name])))
        assert err <= tol, f"{case}/{controller}: {name} drifted by {err:.3g} (tolerance {tol:g})"
    m, m_ref = aardock.run_metrics(ds), json.loads(str(ref["metrics_json"]))
    assert abs(m["R_max_m"] - m_ref["R_max_m"]) <= 1e-6
    assert m["diverged"] == m_ref["diverged"]


REALISM_OFF = dict(receiver={"aerodynamics": "paper"}, actuators={"model": "ideal"},
                   navigation={"filter": "none", "station_align_tau_s": 0.0, "velocity_crossover_radps": 0.0},
                   sensors={"model": "ideal"}, controller={"rate_hz": None, "computation_delay_s": 0.0,
                                                         # the realistic world's controller
                                                         # choices back to the paper's
                                                         "gains": {"drogue_rate": "td", "t2_min_deg": None}})


@pytest.mark.parametrize("case,controller", [("case1-light", "bhosm"), ("case2-moderate", "flc")])
def test_realistic_scenario_with_every_option_off_reproduces_the_reference(case, controller):
    """The realistic scenarios share the loop with the paper's world: ``<case>-real`` with every
    realism option switched off must give the stored idealised reference run exactly (same
    tolerances as above, which only round-off can meet)."""
    from aardock.io.results import world_of
    from aardock.io.scenario import load_scenario

    real = load_scenario(f"{case}-real")
    assert world_of(real) == "realistic"
    # the realistic scenarios keep two hose substeps and the wake every step where the paper's
    # take one and every 3rd (numerical choices, measured per world in docs/PERFORMANCE.md, not
    # realism options), and run the observers once per controller step where the paper's world
    # substeps them (docs/ABLATIONS.md, realistic verdicts): fly the paper's
    paper_scn = load_scenario(case)
    paper = paper_scn.timing
    off = real.with_updates(**REALISM_OFF, timing={"hose_substeps": paper.hose_substeps,
                                                   "wake_every_steps": paper.wake_every_steps})
    off = off.with_updates(controller={"gains": {"observer_substeps": paper_scn.controller.gains.observer_substeps}})
    assert world_of(off) == "paper"
    ref = np.load(REF / f"{case}-{controller}.npz")
    ds = aardock.simulate(off, controller)
    for name, tol in TOL.items():
        got = (ds["time"].values if name == "time" else ds[name].values)[::10]
        err = float(np.max(np.abs(got - ref[name])))
        assert err <= tol, f"{case}-real, realism off/{controller}: {name} differs by {err:.3g}"
    assert ds.attrs["world"] == "paper"
