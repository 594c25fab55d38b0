"""The drogue command's rate from the navigation filter (``[controller.gains] drogue_rate =
"navigation"``): eq 12's CG command is y* = d - arm_lp (drogue minus the low-passed probe arm),
so its rate is v_d - d(arm_lp)/dt. ``cascade.docking_reference`` forms it from the filter's drogue
velocity and the low-pass's own rate; here it is checked against an independent computation, the
central finite difference of the command y* itself over a record where the drogue moves at a
known velocity and the receiver rolls and pitches (so the arm and its low-pass move)."""

from __future__ import annotations

import numpy as np
import pytest

from aardock.control import bhosm
from aardock.control.cascade import docking_reference, new_state, read_measurement
from aardock.io.scenario import load_scenario
from aardock.receiver.aircraft import aircraft_params, load_aircraft
from aardock.sensing.measurement import MEASUREMENT

DT = 0.02


def _quat(phi, theta):
    """Body -> NED quaternion of roll phi, pitch theta (psi = 0)."""
    cp, sp, ct, st = np.cos(phi / 2), np.sin(phi / 2), np.cos(theta / 2), np.sin(theta / 2)
    return np.array([cp * ct, sp * ct, cp * st, -sp * st])


@pytest.mark.parametrize("arm_tau", [2.0, 0.0])
def test_the_command_rate_is_the_drogue_velocity_less_the_arm_low_pass_rate(arm_tau):
    scn = load_scenario("case1-light-real").with_updates(
        controller={"gains": {"drogue_rate": "navigation", "probe_arm_tau_s": arm_tau}})
    p = bhosm.build_params(scn)[0]
    ac = aircraft_params(load_aircraft(scn.receiver.aircraft))
    s = new_state()[0]
    m = np.zeros(1, MEASUREMENT)[0]
    n = 600
    t = np.arange(n) * DT
    ref, rate = np.zeros((n, 2)), np.zeros((n, 2))
    for k in range(n):
        phi, theta = 0.3 * np.sin(0.8 * t[k]), 0.05 + 0.02 * np.sin(1.3 * t[k])
        vy = 0.7 + 0.4 * np.cos(0.5 * t[k])
        drogue = np.array([200.0 * t[k], 0.7 * t[k] + 0.8 * np.sin(0.5 * t[k]), -7000.0 - 0.3 * t[k]])
        v_d = np.array([200.0, vy, -0.3])
        cg = np.array([200.0 * t[k] - 15.0, 0.2 * t[k], -7001.0])
        m["attitude_quat"] = _quat(phi, theta)
        m["position_ned"] = cg
        m["velocity_body"] = [200.0, 0.0, 0.0]
        m["airspeed_mps"] = 200.0
        read_measurement(m, s)
        C = s["C"]
        probe = cg + C @ np.asarray(ac["probe_body_m"])
        m["drogue_rel_ned"] = drogue - probe
        m["drogue_vel_ned"] = v_d
        if k == 0:
            s["probe_arm_yz"][:] = (C @ np.asarray(ac["probe_body_m"]))[1:]
        docking_reference(p, s, m, ac, True, np.zeros(2))
        ref[k], rate[k] = s["yz_ref"], s["yz_ref_rate"]
    fd = (ref[2:] - ref[:-2]) / (2 * DT)
    # the low-pass is backward Euler, so its rate is exact only to O(dt): 1e-2 of the arm's rate
    # (about 0.3 m/s here) plus the central difference's O(dt^2)
    np.testing.assert_allclose(rate[1:-1][50:], fd[50:], rtol=0, atol=3e-3)
    vy = 0.7 + 0.4 * np.cos(0.5 * t)
    if arm_tau == 0.0:  # a held arm: the command moves with the drogue alone
        np.testing.assert_allclose(rate[:, 0], vy, rtol=0, atol=1e-12)
    else:  # the arm's low-pass term matters here: leaving it out would fail the check above
        assert np.max(np.abs(rate[50:, 0] - vy[50:])) > 10 * 3e-3


def test_navigation_rate_needs_the_filter():
    with pytest.raises(ValueError, match="drogue_rate = 'navigation' needs navigation.filter = 'kalman'"):
        load_scenario("case1-light").with_updates(controller={"gains": {"drogue_rate": "navigation"}})


def test_the_loop_takes_the_filter_rate_while_tracking_and_nothing_changes_before():
    """The wiring, closed loop (realistic world, calm air): the option reaches the parameter
    record; before tracking starts the station-keeping command carries no drogue rate, so the
    two choices fly bitwise the same run; once tracking starts the X2 command (eq 14) differs."""
    from aardock.sim import simulate

    td = load_scenario("still-air-real").with_updates(
        timing={"duration_s": 4.0, "track_start_s": 2.0, "metrics_start_s": 2.0})
    nav = td.with_updates(controller={"gains": {"drogue_rate": "navigation"}})
    assert bhosm.build_params(nav)[0]["drogue_rate_nav"] == 1.0
    assert bhosm.build_params(td)[0]["drogue_rate_nav"] == 0.0
    a, b = simulate(nav, "bhosm"), simulate(td, "bhosm")
    t = a.column("t")
    before, after = t < 2.0 - 1e-9, t > 2.5
    for name in ("cmd_chi", "cmd_gamma", "u_cmd"):
        x, y = a.column(name), b.column(name)
        assert np.array_equal(x[before], y[before]), name
    assert np.max(np.abs(a.column("cmd_chi")[after] - b.column("cmd_chi")[after])) > 1e-6


def _u_act(w, r1):
    from aardock.sim import simulate

    # case2-moderate: drogue rate from the TD, loop errors against the raw commands; no
    # acceleration or jerk fed forward, so the TD's speed factor r1 reaches the law only
    # through the rate it estimates
    scn = load_scenario("case2-moderate").with_updates(
        timing={"duration_s": 40.0},
        controller={"gains": {"ref_order": 0, "drogue_rate_weight": w, "r1": r1}})
    return simulate(scn, "bhosm").column("u_act")


def test_the_rate_weight_scales_the_drogue_rate_out_of_the_law():
    """With the weight at 0 the drogue command's rate is gone from eq 14 (and from the model
    derivative of nu1): a run no longer depends on how the TD estimates it (r1) and is bitwise
    the same for two r1; at 1 (the paper) and in between it does."""
    assert np.array_equal(_u_act(0.0, 20.0), _u_act(0.0, 5.0))
    for w in (1.0, 0.5):
        assert float(np.max(np.abs(_u_act(w, 20.0) - _u_act(w, 5.0)))) > 1e-4
