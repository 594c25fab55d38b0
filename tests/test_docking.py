"""The docking event: phases, contact detection at the coupling plane, capture and coupling.

Each test flies the compiled loop (still air unless said) and checks the outcome against an
independent computation on the logged paths, or the phase machine alone on synthetic input.
"""

from __future__ import annotations

import numpy as np
import pytest

from aardock.docking.contact import OUT_CAPTURED, OUT_MISSED, OUT_RIM, classify, coupling_geometry
from aardock.docking.phases import (
    ATTEMPT,
    DOCK_PARAMS,
    PH_BREAKAWAY,
    PH_CAPTURED,
    PH_CLOSURE,
    PH_PRECONTACT,
    new_attempts,
    new_dock_state,
    phase_step,
)
from aardock.io.scenario import load_scenario
from aardock.sim import simulate

CANOPY_R = 0.305  # data/hose/rflysim-15m.toml drogue_radius_m


def _dock(duration=60.0, turbulence="none", **docking):
    scn = load_scenario("case1-light").with_updates(
        docking={"enabled": True, **docking}, flows={"turbulence": turbulence},
        timing={"duration_s": duration})
    return simulate(scn, "bhosm")


@pytest.fixture(scope="module")
def centred():
    return _dock()


@pytest.fixture(scope="module")
def offset():
    # aim 0.45 m east of the drogue centre: beyond the canopy radius; the arm and abort bounds
    # are widened so that the offset approach is flown through to the plane
    return _dock(duration=70.0, aim_offset_m=(0.45, 0.0), arm_radius_m=1.0, abort_radius_m=1.5)


def _used(res):
    return res.attempts[: int(res.dock_state[0]["attempts_used"])]


def test_centred_approach_in_still_air_is_captured_first_time(centred):
    d = centred.dock_state[0]
    att = _used(centred)
    assert not centred.diverged
    assert len(att) == 1 and att[0]["outcome"] == OUT_CAPTURED
    assert d["captured"] == 1 and d["phase"] == PH_CAPTURED
    assert att[0]["miss_m"] < 0.05
    # closure at the commanded 1.5 m/s (the speed loop still settling) and after tracking began
    assert 1.0 < att[0]["closure_mps"] < 1.8
    assert att[0]["t_start"] >= 30.0 and att[0]["t_contact"] > att[0]["t_start"]


def _crossings(res):
    """Crossings s > 0 -> s <= 0 of the coupling plane, from the logged probe, drogue and axis
    alone, during closure phases; (time, radial miss) with both found by linear interpolation."""
    L = res.log[: res.rows]
    t, p, dr, ax, ph = L["t"], L["probe"], L["drogue"], L["drogue_axis"], L["dock_phase"]
    s = np.einsum("ij,ij->i", p - dr, ax)
    out = []
    for k in range(1, len(t)):
        if ph[k - 1] == PH_CLOSURE and s[k - 1] > 0 >= s[k]:
            f = s[k - 1] / (s[k - 1] - s[k])
            tc = t[k - 1] + f * (t[k] - t[k - 1])
            pc = np.array([np.interp(tc, t[k - 1:k + 1], p[k - 1:k + 1, i]) for i in range(3)])
            dc = np.array([np.interp(tc, t[k - 1:k + 1], dr[k - 1:k + 1, i]) for i in range(3)])
            u = ax[k - 1] + f * (ax[k] - ax[k - 1])
            u /= np.linalg.norm(u)
            rel = pc - dc
            out.append((tc, float(np.linalg.norm(rel - (rel @ u) * u))))
    return out


def test_miss_distance_matches_an_interpolation_of_the_logged_paths(centred, offset):
    for res in (centred, offset):
        att = [a for a in _used(res) if a["outcome"] in (OUT_CAPTURED, OUT_RIM, OUT_MISSED)]
        xs = _crossings(res)
        assert len(xs) == len(att) >= 1  # one contact per crossing, none missed
        for a, (tc, miss) in zip(att, xs, strict=True):
            assert abs(a["t_contact"] - tc) < 1e-6
            assert abs(a["miss_m"] - miss) < 2e-3  # paths vs radial vectors interpolated


def test_offset_approach_misses_breaks_away_and_tries_again(offset):
    att = _used(offset)
    assert not offset.diverged
    assert len(att) >= 2
    assert att[0]["outcome"] == OUT_MISSED and att[0]["miss_m"] > CANOPY_R
    assert att[0]["miss_m"] == pytest.approx(0.45, abs=0.1)
    # the drogue's horizontal plane axis points about east: the miss lies on it, positive
    assert att[0]["miss_y_m"] > 0.3 and abs(att[0]["miss_z_m"]) < 0.15
    L = offset.log[: offset.rows]
    ph, t = L["dock_phase"], L["t"]
    after = (t > att[0]["t_contact"]) & (t < att[1]["t_start"])
    assert (ph[after] == PH_BREAKAWAY).any() and (ph[after] == PH_PRECONTACT).any()
    # the breakaway opened back to the pre-contact distance before the second closure
    s = L["coupling"][:, 0]
    assert s[after].max() >= 3.8 - 0.3
    assert att[1]["t_start"] > att[0]["t_contact"]


def test_contact_is_counted_once_per_crossing_by_the_phase_machine():
    """Synthetic input: the probe wobbles about the plane (+-) at a small closing speed; one
    contact, then no other until re-armed at the pre-contact distance."""
    dp = np.zeros(1, DOCK_PARAMS)[0]
    for k, v in dict(attempts_max=3, closure_mps=0.05, opening_mps=1.0, precontact_m=3.8,
                     precontact_tol_m=0.3, stabilise_s=0.0, arm_radius_m=0.2, abort_radius_m=0.5,
                     kp_along=0.5, vmax_along=1.0, push_m=2.0, capture_radius_m=0.15,
                     canopy_radius_m=0.305).items():
        dp[k] = v
    d = new_dock_state(PH_PRECONTACT, 15.0, np.zeros(2))[0]
    att = new_attempts(3)
    C = np.eye(3)
    dt = 0.02
    # arm at the pre-contact distance
    d["s"], d["axis"] = 3.8, (-1.0, 0.0, 0.0)
    phase_step(dp, d, att, 0.0, dt, True, 3.8, 0.0, C, 0.0, 200.0)
    assert d["phase"] == PH_CLOSURE
    s_seq = 0.02 * np.sin(np.linspace(0, 12 * np.pi, 400)) + 0.005  # many sign changes about 0
    s_seq[:5] = [0.3, 0.2, 0.1, 0.05, 0.03]
    d["radial"] = (0.0, 0.5, 0.0)  # a miss: outside the canopy
    contacts = 0
    for i, s in enumerate(s_seq):
        before = int(d["attempts_used"]), int(att[0]["outcome"])
        d["s"] = s
        phase_step(dp, d, att, (i + 1) * dt, dt, True, 0.0, 0.0, C, 0.0, 200.0)
        if (int(att[0]["outcome"]) != before[1]) and att[0]["outcome"] == OUT_MISSED:
            contacts += 1
    assert contacts == 1
    assert d["attempts_used"] == 1 and d["phase"] == PH_BREAKAWAY
    assert att[1]["outcome"] == 0  # no second attempt without re-arming


def test_classification_bounds():
    assert classify(0.10, 0.15, 0.305) == OUT_CAPTURED
    assert classify(0.15, 0.15, 0.305) == OUT_CAPTURED
    assert classify(0.20, 0.15, 0.305) == OUT_RIM
    assert classify(0.31, 0.15, 0.305) == OUT_MISSED


def test_coupling_geometry_against_numpy():
    rng = np.random.default_rng(3)
    for _ in range(20):
        p, x_n, x_m = rng.normal(size=(3, 3))
        axis, radial = np.zeros(3), np.zeros(3)
        s = coupling_geometry(p, x_n, x_m, axis, radial)
        u = (x_n - x_m) / np.linalg.norm(x_n - x_m)
        assert s == pytest.approx((p - x_n) @ u)
        np.testing.assert_allclose(radial, (p - x_n) - ((p - x_n) @ u) * u, atol=1e-12)
        assert abs(radial @ u) < 1e-12


def test_captured_drogue_moves_with_the_probe(centred):
    L = centred.log[: centred.rows]
    t = L["t"]
    tc = centred.dock_state[0]["t_capture"]
    m = t > tc + 0.5
    gap = np.linalg.norm(L["drogue"][m] - L["probe"][m], axis=1)
    assert gap.max() < 0.05  # the coupling's compliance: the drogue's drag over k_c
    # the probe pushed the drogue about push_m = 2 m forward relative to the tanker
    rel_n = L["drogue"][:, 0] - L["tanker_n"]
    k0 = np.searchsorted(t, tc)
    assert rel_n[-1] - rel_n[k0] == pytest.approx(2.0, abs=0.2)


def test_docking_off_leaves_the_phase_log_empty():
    scn = load_scenario("case1-light").with_updates(timing={"duration_s": 2.0, "track_start_s": 1.0,
                                                            "metrics_start_s": 1.0})
    res = simulate(scn, "bhosm")
    assert (res.log["dock_phase"][: res.rows] == 0).all()
    assert res.dock_state[0]["attempts_used"] == 0


def test_attempt_record_is_named():
    assert {"outcome", "miss_m", "closure_mps", "t_contact", "angle_rad"} <= set(ATTEMPT.names)


def _breakaway_target(res):
    """The y-z the controller was steering the CG to in each breakaway step: the measured CG
    minus BHOSM's logged position errors (the paper's world: measurement = truth), and the
    CG's own y-z there."""
    L, C = res.log[: res.rows], res.controller_log[: res.rows]
    m = L["dock_phase"] == PH_BREAKAWAY
    target = np.stack([L["x"][:, 1] - C["err_y"], L["x"][:, 2] - C["err_z"]], axis=1)
    return target[m], L["x"][m, 1:3]


def test_breakaway_holds_the_yz_where_it_began(offset):
    target, cg = _breakaway_target(offset)
    assert len(target) > 100  # the breakaways are flown
    # one held station per breakaway: the command moves only by what the CG moves in one step
    # (the log's state is the step's end, the controller's its start), not with the drogue
    assert np.ptp(target[:, 0]) < 0.01 and np.ptp(target[:, 1]) < 0.05
    assert np.ptp(cg[:, 0]) < 0.1


def test_breakaway_tracking_the_drogue_is_the_ablation(offset):
    track = _dock(duration=70.0, aim_offset_m=(0.45, 0.0), arm_radius_m=1.0, abort_radius_m=1.5,
                  breakaway="track")
    target, cg = _breakaway_target(track)
    held, _ = _breakaway_target(offset)
    # the command follows the drogue, which the receiver's bow wave pushes while the nose is
    # alongside: metres of lateral excursion in still air, where the held station has millimetres
    assert np.ptp(target[:, 0]) > 10 * np.ptp(held[:, 0]) and np.ptp(cg[:, 0]) > 1.0
