"""Numerics: a docking result must not depend on the step beyond a stated tolerance.

The same frozen gust field is flown at dt = 0.02 s and 0.01 s (``flows.gust_spacing_m`` fixes
the table's spacing, so both steps interpolate the same field). Tolerance, stated before the
measurement and not widened: the median over runs of |R_max(0.01) - R_max(0.02)| / R_max(0.02)
at most 10 % (half the 20 % spread of R_max between turbulence seeds of one case). Measured for
the shipped BHOSM: 0.5-18 %, median about 4 %. (FLC flying the scenarios' own gains, BHOSM's,
differed by 35-65 % between the two steps in case 2 when it was measured; not asserted here,
those gains not being FLC's: its tuned set is held to the tolerance below.)

The tuned sets of the paper's world (``case2-moderate-<controller>-tuned``, every controller)
are held to the same R_max tolerance and, stated with it, to a success count (R_max <= R0 and
no divergence) that differs by at most one of the six runs between the steps. Measured with the
sets tuned with the rudder counted: median relative R_max difference BHOSM 2.3 %, FLC 3.4 %,
LQR 0.5 %, ADRC 2.9 % (the sets before: 1.8, 3.4, 0.4, 4.0 %); the success counts equal for each.

The realistic tuned sets (``case2-moderate-real-<controller>-tuned``) are held to the same two
tolerances in ``case1-light-real`` and ``case2-moderate-real``. Their controller samples at
50 Hz at either step (``controller.rate_hz``), and so do the navigation filter and the sensor
noise table (``sensing.navigation``, ``sensing.sensors``): halving dt refines the plant, the
hose, the flows and the servos, not the controller's system. (Before the filter stepped with
the controller it ran at every step, so this comparison flew another system and was not made.)
Measured: median relative R_max difference BHOSM 0.4 %, FLC 0.3 %, LQR 0.3 %, ADRC 0.3 %
(largest single run 1.4 %); the success counts equal for each (3, 3, 2 and 0 of the six).
"""

from __future__ import annotations

import numpy as np
import pytest

from aardock.io.results import metrics_of
from aardock.io.scenario import load_scenario
from aardock.sim import simulate


def _rmax(case, seed, dt, controller):
    scn = load_scenario(case).with_updates(timing={"dt_s": dt}, flows={"gust_spacing_m": 2.0, "seed": seed})
    m = metrics_of(simulate(scn, controller, log=False))
    assert not m["diverged"]
    return m["R_max_m"]


def test_gust_spacing_flies_the_same_field_at_both_steps():
    """With the spacing fixed, the gust table is the same whatever dt is."""
    from aardock.sim import build

    a = build(load_scenario("case1-light").with_updates(flows={"gust_spacing_m": 2.0}))
    b = build(load_scenario("case1-light").with_updates(timing={"dt_s": 0.01}, flows={"gust_spacing_m": 2.0}))
    np.testing.assert_array_equal(a.world.gust_table, b.world.gust_table)
    assert a.world.gust_dx == b.world.gust_dx == 2.0


@pytest.mark.parametrize("controller", ["bhosm"])
def test_result_does_not_depend_on_the_step(controller):
    rel = []
    for case in ("case1-light", "case2-moderate"):
        for seed in (1, 2, 3):
            r2, r1 = _rmax(case, seed, 0.02, controller), _rmax(case, seed, 0.01, controller)
            rel.append(abs(r1 - r2) / r2)
    assert np.median(rel) <= 0.10, rel


def _tuned_run(world, case, controller, seed, dt):
    """R_max and success of the world's tuned set (``world``: "" for the paper's, "-real") flown in
    case at step dt over the frozen gust field of seed; the controller keeps its own rate."""
    tuned = load_scenario(f"case2-moderate{world}-{controller}-tuned").model_dump(exclude_unset=True)["controller"]
    scn = load_scenario(case).with_updates(controller=tuned).with_updates(
        timing={"dt_s": dt}, flows={"gust_spacing_m": 2.0, "seed": seed})
    if world:
        assert scn.control_every == round(0.02 / dt)  # the controller's 50 Hz at either step
    m = metrics_of(simulate(scn, controller, log=False))
    return m["R_max_m"], (not m["diverged"]) and m["R_max_m"] <= 0.3


@pytest.mark.parametrize("world", ["", "-real"])
@pytest.mark.parametrize("controller", ["bhosm", "flc", "lqr", "adrc"])
def test_tuned_sets_do_not_depend_on_the_step(world, controller):
    rel, ok = [], {0.02: 0, 0.01: 0}
    for case in (f"case1-light{world}", f"case2-moderate{world}"):
        for seed in (1, 2, 3):
            (r2, s2), (r1, s1) = (_tuned_run(world, case, controller, seed, 0.02),
                                  _tuned_run(world, case, controller, seed, 0.01))
            rel.append(abs(r1 - r2) / r2)
            ok[0.02] += s2
            ok[0.01] += s1
    assert np.median(rel) <= 0.10, rel
    assert abs(ok[0.02] - ok[0.01]) <= 1, ok
