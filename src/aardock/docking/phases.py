"""The docking phase machine (compiled): pre-contact, closure, contact, captured or breakaway.

Phases (``DOCK_STATE.phase``)::

    PRECONTACT --(stable for stabilise_s, tracking on)--> CLOSURE
    CLOSURE --(crossing of the coupling plane)--> CAPTURED          (|r_c| <= capture radius)
                                              --> BREAKAWAY         (rim strike or miss)
    CLOSURE --(y-z error > abort bound)--> BREAKAWAY                (aborted)
    BREAKAWAY --(back at the pre-contact distance)--> PRECONTACT    (re-armed: next attempt)
                                                  --> DONE          (all attempts used)

The machine commands the receiver only through the references its controller already follows
(``control.registry.controller_step``): the ground-speed reference vk_ref and, after capture,
the y-z station (tracking off: the receiver holds the y-z it had at contact, formation on the
tanker with the drogue on its probe). During a breakaway (``breakaway_hold`` = 1) the same:
tracking off, the y-z held where the breakaway began, until back at the pre-contact distance.
Along track, with d the measured distance of the probe behind the drogue (relative
navigation, north):

    PRECONTACT, DONE: vk_ref = V_t + clip(k_d (d - d_pre), -v_d, v_d)   (P law, saturated)
    CLOSURE:          vk_ref = V_t + v_close
    BREAKAWAY:        vk_ref = V_t - v_open
    CAPTURED:         vk_ref = V_t + clip(k_d (push - x_push), -v_close, v_close)

x_push: the probe's distance north of where it was at contact, relative to the tanker.
Arming (PRECONTACT) and aborting (CLOSURE) read the measured y-z error R = |(rel_E, rel_D)|
(the relative navigation); contact (``docking.contact``) is the truth geometry. A contact is
counted once per crossing: only in CLOSURE, which a contact ends, and a new closure needs the
receiver back at the pre-contact distance (BREAKAWAY to PRECONTACT), so a probe that wobbles
about the plane (small closing speeds) or crosses it backwards while opening is never counted
twice.
"""

from __future__ import annotations

import numpy as np

from ..compiled import kernel
from ..records import Field, dtype_of
from .contact import (
    OUT_ABORTED,
    OUT_CAPTURED,
    OUT_UNFINISHED,
    classify,
    contact_angle,
    crossing_fraction,
    plane_components,
)

PH_OFF = 0
PH_PRECONTACT = 1
PH_CLOSURE = 2
PH_CAPTURED = 3
PH_BREAKAWAY = 4
PH_DONE = 5
PHASE_NAMES = {PH_OFF: "off", PH_PRECONTACT: "precontact", PH_CLOSURE: "closure", PH_CAPTURED: "captured",
               PH_BREAKAWAY: "breakaway", PH_DONE: "done"}

DOCK_PARAM_FIELDS = (
    Field("on", (), "1", "1: the docking event runs", "i8"),
    Field("attempts_max", (), "1", "attempts K", "i8"),
    Field("closure_mps", (), "m/s", "closing speed v_close"),
    Field("opening_mps", (), "m/s", "opening speed v_open of a breakaway"),
    Field("breakaway_hold", (), "1", "1: hold the y-z of the breakaway's start while opening; 0: track the drogue",
          "i8"),
    Field("precontact_m", (), "m", "pre-contact distance d_pre behind the drogue"),
    Field("precontact_tol_m", (), "m", "pre-contact distance tolerance to arm"),
    Field("stabilise_s", (), "s", "time stable at pre-contact before closing"),
    Field("arm_radius_m", (), "m", "y-z error below which a closure may start"),
    Field("abort_radius_m", (), "m", "y-z error above which a closure breaks away"),
    Field("kp_along", (), "1/s", "along-track P gain k_d"),
    Field("vmax_along", (), "m/s", "along-track speed limit v_d of the P law"),
    Field("push_m", (), "m", "push beyond the contact point to the refuelling position"),
    Field("capture_radius_m", (), "m", "throat capture radius"),
    Field("canopy_radius_m", (), "m", "drogue canopy radius"),
    Field("aim_offset", (2,), "m", "aim point offset from the drogue centre (east, down)"),
)
DOCK_PARAMS = dtype_of(DOCK_PARAM_FIELDS)

DOCK_STATE_FIELDS = (
    Field("phase", (), "1", "phase code (PHASE_NAMES)", "i8"),
    Field("attempts_used", (), "1", "attempts started", "i8"),
    Field("stable_since", (), "s", "time the pre-contact conditions have held since (-1: not)"),
    Field("s", (), "m", "signed distance of the probe tip from the coupling plane"),
    Field("s_prev", (), "m", "s at the previous step"),
    Field("axis", (3,), "1", "drogue axis u (NED)"),
    Field("radial", (3,), "m", "radial vector of the probe tip from the drogue axis"),
    Field("radial_prev", (3,), "m", "radial vector at the previous step"),
    Field("have_prev", (), "1", "1 once s_prev is set", "i8"),
    Field("captured", (), "1", "1 once the drogue is coupled to the probe", "i8"),
    Field("t_capture", (), "s", "time of capture (-1: none)"),
    Field("contact_n", (), "m", "probe north relative to the tanker at contact"),
    Field("station", (2,), "m", "y-z station the controller holds after capture"),
    Field("vk_ref", (), "m/s", "ground-speed reference of this step"),
    Field("tip_vel", (3,), "m/s", "probe tip velocity (NED) this step"),
    Field("reel_length_m", (), "m", "trailed hose length L"),
    Field("reel_speed_mps", (), "m/s", "reel take-up speed v"),
    Field("pod_tension_N", (), "N", "tension of the first link (at the reel)"),
    Field("max_link_tension_N", (), "N", "largest link tension this step"),
    Field("peak_tension_N", (), "N", "largest link tension of the run"),
    Field("slack_ref_m", (), "m", "L minus chord at contact"),
    Field("deflection_ref_m", (), "m", "hose deflection from its chord at contact"),
    Field("slack_m", (), "m", "hose slack: (L - chord) - its value at contact"),
    Field("deflection_m", (), "m", "hose deflection from its chord this step"),
    Field("max_slack_m", (), "m", "largest slack after capture"),
    Field("max_whip_m", (), "m", "largest deflection after capture minus that at contact"),
)
DOCK_STATE = dtype_of(DOCK_STATE_FIELDS)

ATTEMPT_FIELDS = (
    Field("outcome", (), "1", "outcome code (docking.contact.OUTCOME_NAMES)", "i8"),
    Field("t_start", (), "s", "start of the closure"),
    Field("t_contact", (), "s", "crossing time of the coupling plane (or of the abort)"),
    Field("miss_m", (), "m", "radial miss at the crossing"),
    Field("miss_y_m", (), "m", "radial miss on the plane's horizontal axis (about east)"),
    Field("miss_z_m", (), "m", "radial miss on the plane's vertical axis (about down)"),
    Field("closure_mps", (), "m/s", "closing speed along the drogue axis at the crossing"),
    Field("angle_rad", (), "rad", "angle between the probe axis and the drogue's forward axis"),
    Field("yz_error_m", (), "m", "measured y-z error at the crossing or abort"),
)
ATTEMPT = dtype_of(ATTEMPT_FIELDS)


def new_dock_state(phase: int, reel_length_m: float, station_yz) -> np.ndarray:
    """The initial phase-machine state (length-1 record)."""
    d = np.zeros(1, DOCK_STATE)
    d["phase"] = phase
    d["stable_since"] = -1.0
    d["t_capture"] = -1.0
    d["reel_length_m"] = reel_length_m
    d["station"][0] = station_yz
    return d


def new_attempts(k: int) -> np.ndarray:
    """k empty attempt records (at least one row)."""
    a = np.zeros(max(1, k), ATTEMPT)
    a["t_start"] = np.nan
    a["t_contact"] = np.nan
    for name in ("miss_m", "miss_y_m", "miss_z_m", "closure_mps", "angle_rad", "yz_error_m"):
        a[name] = np.nan
    return a


@kernel
def _sat(v, lim):
    return min(lim, max(-lim, v))


@kernel
def phase_step(dp, d, att, t, dt, tracking, dist_meas, R_meas, C, push_now, V_t):
    """One step of the phase machine; returns the ground-speed reference [m/s].

    dp: DOCK_PARAMS record; d: DOCK_STATE record with this step's truth geometry already in
    d.s, d.radial, d.axis (``contact.coupling_geometry``); att: the ATTEMPT records; t [s];
    tracking: the controller follows the drogue (t >= track_start_s); dist_meas [m]: measured
    distance of the probe behind the drogue (north); R_meas [m]: measured y-z error; C: the
    body-to-NED DCM; push_now [m]: probe north relative to the tanker; V_t [m/s].
    On a capture d.captured becomes 1 and d.t_capture, d.contact_n are set (the caller sets
    the station and couples the hose).
    """
    ph = d.phase
    vk = V_t
    if ph == PH_PRECONTACT or ph == PH_DONE:
        vk = V_t + _sat(dp.kp_along * (dist_meas - dp.precontact_m), dp.vmax_along)
        if ph == PH_PRECONTACT:
            near = (tracking and abs(dist_meas - dp.precontact_m) <= dp.precontact_tol_m
                    and R_meas <= dp.arm_radius_m)
            if not near:
                d.stable_since = -1.0
            elif d.stable_since < 0.0:
                d.stable_since = t
            if near and t - d.stable_since >= dp.stabilise_s - 1e-9 and d.attempts_used < dp.attempts_max:
                ph = PH_CLOSURE
                a = att[d.attempts_used]
                a.t_start = t
                a.outcome = OUT_UNFINISHED
                d.attempts_used += 1
                vk = V_t + dp.closure_mps
    elif ph == PH_CLOSURE:
        vk = V_t + dp.closure_mps
        a = att[d.attempts_used - 1]
        f = crossing_fraction(d.s_prev, d.s) if d.have_prev == 1 else -1.0
        if f >= 0.0:
            rx = (1.0 - f) * d.radial_prev[0] + f * d.radial[0]
            ry = (1.0 - f) * d.radial_prev[1] + f * d.radial[1]
            rz = (1.0 - f) * d.radial_prev[2] + f * d.radial[2]
            miss = np.sqrt(rx * rx + ry * ry + rz * rz)
            a.t_contact = t - dt + f * dt
            a.miss_m = miss
            a.miss_y_m, a.miss_z_m = plane_components(d.axis, rx, ry, rz)
            a.closure_mps = (d.s_prev - d.s) / dt
            a.angle_rad = contact_angle(d.axis, C)
            a.yz_error_m = R_meas
            a.outcome = classify(miss, dp.capture_radius_m, dp.canopy_radius_m)
            if a.outcome == OUT_CAPTURED:
                ph = PH_CAPTURED
                d.captured = 1
                d.t_capture = a.t_contact
                d.contact_n = push_now
            else:
                ph = PH_BREAKAWAY
                vk = V_t - dp.opening_mps
        elif R_meas > dp.abort_radius_m:
            a.outcome = OUT_ABORTED
            a.t_contact = t
            a.yz_error_m = R_meas
            ph = PH_BREAKAWAY
            vk = V_t - dp.opening_mps
    elif ph == PH_BREAKAWAY:
        vk = V_t - dp.opening_mps
        if dist_meas >= dp.precontact_m:
            ph = PH_PRECONTACT if d.attempts_used < dp.attempts_max else PH_DONE
            d.stable_since = -1.0
            vk = V_t + _sat(dp.kp_along * (dist_meas - dp.precontact_m), dp.vmax_along)
    elif ph == PH_CAPTURED:
        vk = V_t + _sat(dp.kp_along * (dp.push_m - (push_now - d.contact_n)), dp.closure_mps)
    d.s_prev = d.s
    for i in range(3):
        d.radial_prev[i] = d.radial[i]
    d.have_prev = 1
    d.phase = ph
    d.vk_ref = vk
    return vk

