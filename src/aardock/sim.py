"""The compiled docking loop and its Python set-up.

One controller step (dt, 0.02 s in the paper) advances, in this order: the tanker (straight and
level, north), the flow field at the hose nodes and over the receiver, the controller (measured
states, its own aircraft model), the actuators, the observers, the receiver plant (RK4, truth
model) and the hose (``hose_substeps`` RK4 substeps). Every signal is written into one
preallocated log (columns in ``LOG_COLUMNS``). A run that leaves the model's validity stops with
the time, the state and the reason, and keeps the log up to that step.

Before ``track_start_s`` the receiver holds its pre-contact station: its CG command is the point
that puts the probe on the drogue's *settled* (mean, turbulence-free) y-z position, a standoff
behind it. From then on the command is eq 12 with the measured (moving) drogue, with the rotated
probe arm R_I/B p_bp low-passed (time constant ``probe_arm_tau_s``): with the instantaneous
attitude every roll and yaw moves the CG command through the 7.5 m probe arm, and that fast
feedback destabilised both schemes; the slow estimate still removes the steady offset of a
changed trim attitude. The probe error itself is always measured with the true attitude.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np
from numba import njit

from .affine import lumped_disturbances
from .aircraft import AC_NOSE, AC_PROBE, aircraft_params, load_aircraft
from .atmosphere import G0, density
from .config import Scenario
from .control.actuators import actuator_step
from .control.cascade import (
    CO_SIZE,
    CP_A,
    CP_ALPHA_MAX,
    CP_B,
    CP_COORD,
    CP_CROSS,
    CP_DERIV,
    CP_FF,
    CP_FILTERED,
    CP_GAMMA,
    CP_H,
    CP_MODE,
    CP_MU_MAX,
    CP_OBS_PHI,
    CP_OBS_SUB,
    CP_R,
    CP_R_ACC,
    CP_R_JERK,
    CP_REF_ORDER,
    CP_SIZE,
    CP_T2_MIN,
    CP_TD_H,
    CP_TD_H0,
    CP_TD_H0_REF,
    CS_FHAT,
    CS_SIZE,
    MODE_BHOSM,
    MODE_FLC,
    W_SIZE,
    controller_init,
    controller_step,
    observer_update,
)
from .flightpath import FS_ALPHA, FS_PHI, FS_SIZE, FS_V, FS_VK, PD_SIZE, flight_state_from
from .flows.bow_wave import bow_wave_params, load_bow_wave_spec
from .flows.dryden import DrydenSpec, frozen_gust_field
from .flows.field import receiver_sample_points
from .flows.total import FP_SIZE, node_winds, receiver_wind
from .flows.wake import WakeSpec, load_wake_spec, wake_params
from .frames import dcm_body_to_ned
from .hose import hose_params, hose_step, hose_workspace, load_hose, static_equilibrium
from .plant import plant_rk4_step
from .trim import trim_level

# ---- log layout ---------------------------------------------------------------------------
_LOG_SPEC = [
    ("t", 1, "s", "time"),
    ("x", 13, "", "plant state [n, e, d, u, v, w, q0..q3, p, q, r]"),
    ("fs", FS_SIZE, "", "flight state"),
    ("u_cmd", 4, "", "commanded [da, de, dr, dT]"),
    ("u_act", 4, "", "applied [da, de, dr, dT]"),
    ("drogue", 3, "m", "drogue centre, NED"),
    ("probe", 3, "m", "probe tip, NED"),
    ("e_yz", 2, "m", "probe minus drogue, y and z"),
    ("co", CO_SIZE, "", "controller commands and errors"),
    ("fhat", PD_SIZE, "", "observer disturbance estimates"),
    ("wind", 3, "m/s", "effective wind over the receiver, NED"),
    ("wind_rates", 3, "rad/s", "wind-induced body rates (pw, qw, rw)"),
    ("gust", 6, "", "turbulence at the receiver CG (u, v, w m/s; p, q, r rad/s)"),
    ("wake", 3, "m/s", "wake part of the receiver's wind, NED"),
    ("wind_drogue", 3, "m/s", "total wind at the drogue, NED"),
    ("tanker_n", 1, "m", "tanker north position"),
]
LOG = {}
_i = 0
for _name, _n, _u, _d in _LOG_SPEC:
    LOG[_name] = (_i, _n, _u, _d)
    _i += _n
LOG_SIZE = _i
L_T, L_X, L_FS, L_UCMD, L_UACT = (LOG[k][0] for k in ("t", "x", "fs", "u_cmd", "u_act"))
L_DROGUE, L_PROBE, L_E, L_CO, L_FHAT = (LOG[k][0] for k in ("drogue", "probe", "e_yz", "co", "fhat"))
L_WIND, L_WRATES, L_GUST, L_WAKE, L_WDRO, L_TANK = (
    LOG[k][0] for k in ("wind", "wind_rates", "gust", "wake", "wind_drogue", "tanker_n"))

DIVERGENCE_REASONS = {
    0: "",
    1: "non-finite plant state",
    2: "angle of attack beyond +-0.6 rad (outside the aerodynamic model)",
    3: "bank angle beyond +-80 deg",
    4: "ground speed outside 0.5..1.5 of the tanker's",
    5: "non-finite hose state",
    6: "probe more than 30 m from the drogue in the y-z plane",
}
DIVERGENCE_STATE = {1: "x", 2: "alpha", 3: "phi", 4: "Vk", 5: "hose", 6: "R"}


@njit(cache=True)
def _check(x, fs, hose_pos, e_y, e_z, V_t):
    for i in range(x.shape[0]):
        if not math.isfinite(x[i]):
            return 1
    if abs(fs[FS_ALPHA]) > 0.6:
        return 2
    if abs(fs[FS_PHI]) > math.radians(80.0):
        return 3
    if fs[FS_VK] < 0.5 * V_t or fs[FS_VK] > 1.5 * V_t:
        return 4
    n = hose_pos.shape[0] - 1
    for i in range(3):
        if not math.isfinite(hose_pos[n, i]):
            return 5
    if e_y * e_y + e_z * e_z > 900.0:
        return 6
    return 0


@njit(cache=True)
def run_loop(n_steps, dt, n_sub, t_track, V_t, tanker0, pod_off, x, u_act, hpos, hvel, hp, hwork,
             ac_true, ac_ctrl, g, rho_model, fp, gx0, gdx, gtable, wake_p, bow_p, pts, wts,
             groups, samples, cp, cs, cwork, act_lo, act_hi, act_tau, sat_time, station_yz,
             vk_ref, probe_off, probe_tau, noise, control_on, log, status):
    """Advance the whole docking system n_steps steps of dt, logging n_steps + 1 rows.

    control_on = False holds the receiver in formation (it moves north at the tanker's speed
    at its initial attitude): the hose-alone runs. status[0] <- rows written, status[1] <-
    divergence code (0 = none).
    """
    nn = hpos.shape[0]
    C = np.zeros((3, 3))
    Cbn = np.zeros((3, 3))
    fs = np.zeros(FS_SIZE)
    tmp3 = np.zeros(3)
    tmp6 = np.zeros(6)
    gust6 = np.zeros(6)
    wake_ned = np.zeros(3)
    wind = np.zeros(3)
    wrates = np.zeros(3)
    wnodes = np.zeros((nn, 3))
    tank = np.zeros(3)
    pod = np.zeros(3)
    pod_v = np.zeros(3)
    pod_a = np.zeros(3)
    ext = np.zeros(3)
    xm = np.zeros(x.shape[0])
    u_cmd = np.zeros(4)
    co = np.zeros(CO_SIZE)
    yz = np.zeros(2)
    yz_ref = np.zeros(2)
    pwork = np.zeros(89)
    probe = np.zeros(3)
    pod_v[0] = V_t
    status[1] = 0
    for k in range(n_steps + 1):
        t = k * dt
        tank[0], tank[1], tank[2] = tanker0[0] + V_t * t, tanker0[1], tanker0[2]
        for i in range(3):
            pod[i] = tank[i] + pod_off[i]
        dcm_body_to_ned(x[6:10], C)
        receiver_wind(x[0:3], C, tank, fp, gx0, gdx, gtable, wake_p, pts, wts, groups, samples,
                      Cbn, tmp3, gust6, wake_ned, wind, wrates)
        flight_state_from(x, wind, C, fs)
        node_winds(hpos, tank, x[0:3], C, ac_true[AC_NOSE:AC_NOSE + 3], fs[FS_V], fp, gx0, gdx,
                   gtable, wake_p, bow_p, tmp6, tmp3, wnodes)
        for i in range(3):
            probe[i] = (x[i] + C[i, 0] * ac_true[AC_PROBE] + C[i, 1] * ac_true[AC_PROBE + 1]
                        + C[i, 2] * ac_true[AC_PROBE + 2])
        e_y = probe[1] - hpos[nn - 1, 1]
        e_z = probe[2] - hpos[nn - 1, 2]
        # measurement (sensor noise on position and rates)
        for i in range(x.shape[0]):
            xm[i] = x[i]
        for i in range(3):
            xm[i] += noise[k, i]
            xm[10 + i] += noise[k, 3 + i]
        rho = density(xm[2], rho_model)
        if control_on and probe_tau > 0.0:
            # slow estimate of the rotated probe arm (measured attitude, time constant probe_tau)
            kf = dt / (probe_tau + dt)
            for i in range(2):
                arm = (C[1 + i, 0] * ac_ctrl[AC_PROBE] + C[1 + i, 1] * ac_ctrl[AC_PROBE + 1]
                       + C[1 + i, 2] * ac_ctrl[AC_PROBE + 2])
                probe_off[i] += kf * (arm - probe_off[i])
        if control_on:
            # eq 12: CG command = drogue - R_IB p_bp, with R_IB p_bp low-passed
            yz_ref[0] = hpos[nn - 1, 1] - probe_off[0]
            yz_ref[1] = hpos[nn - 1, 2] - probe_off[1]
            tracking = t >= t_track - 1e-9
            if tracking:
                yz[0], yz[1] = yz_ref[0], yz_ref[1]
            else:
                yz[0], yz[1] = station_yz[0], station_yz[1]
            observer_update(xm, fs, u_act, rho, ac_ctrl, cp, cs, cwork)
            controller_step(xm, fs, yz, yz_ref, tracking, vk_ref, rho, ac_ctrl, cp, cs, cwork, u_cmd, co)
            actuator_step(u_cmd, u_act, act_lo, act_hi, act_tau, dt, sat_time)
        # log
        row = log[k]
        row[L_T] = t
        for i in range(13):
            row[L_X + i] = x[i]
        for i in range(FS_SIZE):
            row[L_FS + i] = fs[i]
        for i in range(4):
            row[L_UCMD + i] = u_cmd[i]
            row[L_UACT + i] = u_act[i]
        for i in range(3):
            row[L_DROGUE + i] = hpos[nn - 1, i]
            row[L_PROBE + i] = probe[i]
            row[L_WIND + i] = wind[i]
            row[L_WRATES + i] = wrates[i]
            row[L_WAKE + i] = wake_ned[i]
            row[L_WDRO + i] = wnodes[nn - 1, i]
        row[L_E], row[L_E + 1] = e_y, e_z
        for i in range(CO_SIZE):
            row[L_CO + i] = co[i]
        for i in range(PD_SIZE):
            row[L_FHAT + i] = cs[CS_FHAT + i]
        for i in range(6):
            row[L_GUST + i] = gust6[i]
        row[L_TANK] = tank[0]
        status[0] = k + 1
        code = _check(x, fs, hpos, e_y, e_z, V_t)
        if code != 0:
            status[1] = code
            return
        if k == n_steps:
            break
        # advance the truth
        if control_on:
            rho_t = density(x[2], rho_model)
            plant_rk4_step(x, u_act, wind, wrates, rho_t, g, ac_true, dt, pwork)
        else:
            x[0] += V_t * dt
        hose_step(hpos, hvel, pod, pod_v, pod_a, wnodes, density(pod[2], rho_model), ext, hp,
                  hwork, dt, n_sub)


# ---- Python set-up ----------------------------------------------------------------------------
@dataclass
class Setup:
    """Everything the compiled loop needs, built and validated from a scenario."""

    scenario: Scenario
    n_steps: int
    ac_true: np.ndarray
    ac_ctrl: np.ndarray
    trim: object
    x0: np.ndarray
    u0: np.ndarray
    hose_pos: np.ndarray
    hose_vel: np.ndarray
    hose_p: np.ndarray
    pod_off: np.ndarray
    tanker0: np.ndarray
    fp: np.ndarray
    gust: tuple
    wake_p: np.ndarray
    bow_p: np.ndarray
    sample_pts: tuple
    cp: np.ndarray
    act: tuple
    station_yz: np.ndarray
    noise: np.ndarray
    rho_model: int
    drogue_settled: np.ndarray = field(default_factory=lambda: np.zeros(3))
    probe_off: np.ndarray = field(default_factory=lambda: np.zeros(2))


def controller_params(scn: Scenario, kind: str | None = None) -> np.ndarray:
    """Controller record from the scenario's gains (Table 1 layout, see control.cascade)."""
    g = scn.controller.gains
    kind = kind or scn.controller.kind
    cp = np.zeros(CP_SIZE)
    cp[CP_H:CP_H + 11] = [g.H_vk, g.H1, g.H1, g.H2, g.H2, g.H3, g.H3, g.H3, g.H4, g.H4, g.H4]
    cp[CP_GAMMA:CP_GAMMA + 11] = [g.Gamma_vk, g.Gamma1, g.Gamma1, g.Gamma2, g.Gamma2, g.Gamma3,
                                  g.Gamma3, g.Gamma3, g.Gamma4, g.Gamma4, g.Gamma4]
    cp[CP_R:CP_R + 11] = [g.r_vk, g.r1, g.r1, g.r2, g.r2, g.r3, g.r3, g.r3, g.r4, g.r4, g.r4]
    h = g.td_h_s or scn.timing.dt_s
    cp[CP_TD_H], cp[CP_TD_H0] = h, g.td_h0_factor * h
    cp[CP_A:CP_A + 3] = 1.1 * g.st_L
    cp[CP_B:CP_B + 3] = 1.5 * math.sqrt(g.st_L)
    cp[CP_MODE] = {"bhosm": MODE_BHOSM, "flc": MODE_FLC}[kind]
    cp[CP_MU_MAX] = math.radians(g.mu_max_deg)
    cp[CP_ALPHA_MAX] = math.radians(g.alpha_max_deg)
    cp[CP_COORD] = 1.0 if g.coordinated else 0.0
    cp[CP_FILTERED] = 1.0 if g.filtered_errors else 0.0
    cp[CP_FF] = g.feedforward
    cp[CP_DERIV] = 1.0 if g.derivatives == "model" else 0.0
    cp[CP_OBS_SUB] = g.observer_substeps
    cp[CP_REF_ORDER] = g.ref_order
    cp[CP_T2_MIN] = -1e9 if g.t2_min_deg is None else math.radians(g.t2_min_deg)
    bw = g.observer_bw if isinstance(g.observer_bw, tuple) else (g.observer_bw,) * 5
    bw11 = [bw[0], bw[1], bw[1], bw[2], bw[2], bw[3], bw[3], bw[3], bw[4], bw[4], bw[4]]
    for i in range(11):
        w = bw11[i]
        if w < 0:
            raise ValueError("observer_bw must be >= 0")
        cp[CP_OBS_PHI + i] = 1.1 * cp[CP_GAMMA + i] / (w * w) if w > 0 else 0.0
    cp[CP_R_ACC], cp[CP_R_JERK] = g.r_acc, g.r_jerk
    cp[CP_TD_H0_REF] = (g.td_h0_ref_factor or g.td_h0_factor) * h
    cp[CP_CROSS] = 1.0 if (kind == "bhosm" and g.cross_terms) else 0.0
    return cp


def _actuator_arrays(scn: Scenario, data) -> tuple:
    a, lim = scn.actuators, data.actuators
    el = math.radians(a.elevator_limit_deg or lim.elevator_limit_deg)
    ai = math.radians(a.aileron_limit_deg or lim.aileron_limit_deg)
    ru = math.radians(a.rudder_limit_deg or lim.rudder_limit_deg)
    lo = np.array([-ai, -el, -ru, lim.throttle_min])
    hi = np.array([ai, el, ru, lim.throttle_max])
    tau = np.array([a.surface_tau_s] * 3 + [a.throttle_tau_s])
    return lo, hi, tau


def _wake(scn: Scenario, rho: float) -> tuple[WakeSpec, np.ndarray]:
    spec = load_wake_spec(scn.tanker.name, core=scn.flows.wake_core)
    if scn.tanker.mass_kg is not None:
        spec = spec.model_copy(update={"mass_kg": scn.tanker.mass_kg})
    return spec, wake_params(spec, scn.tanker.speed_mps, rho, G0)


def build(scn: Scenario, kind: str | None = None, hose_state=None) -> Setup:
    """Validate and build all parameters and the initial state of a run (Python, allocates).

    hose_state: (pos_rel_tanker, vel_rel, pod_off) of a settled hose to reuse (campaigns).
    """
    data = load_aircraft(scn.receiver.aircraft)
    ac_ctrl = aircraft_params(data)
    d = scn.dispersion
    ac_true = aircraft_params(data, scale={"mass": d.mass_scale, "inertia": d.inertia_scale})
    if d.aero_scale != 1.0:
        from .aircraft import AC_AERO, AERO_NAMES
        ac_true[AC_AERO:AC_AERO + len(AERO_NAMES)] *= d.aero_scale
    rho_model = 1 if scn.receiver.density_model == "exponential" else 0
    V_t, h_t = scn.tanker.speed_mps, scn.tanker.altitude_m
    tanker0 = np.array([0.0, 0.0, -h_t])
    rho = float(density(-h_t, rho_model))
    # flows
    fp = np.zeros(FP_SIZE)
    fp[0] = 1.0 if scn.flows.turbulence != "none" else 0.0
    fp[1] = 1.0 if scn.flows.wake else 0.0
    fp[2] = 1.0 if scn.flows.bow_wave else 0.0
    fp[3:6] = scn.flows.steady_wind_ned_mps
    _, wake_p = _wake(scn, rho)
    geom = _geometry(scn.receiver.aircraft)
    bow_p = bow_wave_params(load_bow_wave_spec(scn.receiver.aircraft))
    pts, wts, groups = receiver_sample_points(
        data.geometry.span_m, geom["tail_arm_m"], geom["fin_height_m"], 9,
        tail_span_m=geom["tail_span_m"], fuselage_length_m=geom["fuselage_length_m"],
        fuselage_nose_x_m=data.geometry.nose_body_m[0],
        chords_m=(data.geometry.chord_m, 0.6 * data.geometry.chord_m, 1.0, 1.0))
    sample = (pts, wts, groups, np.zeros_like(pts))
    # hose, pod placed so the settled drogue sits at the scenario's station
    hspec = load_hose(scn.hose.name, n_links=scn.hose.n_links)
    hp = hose_params(hspec, G0)
    rel = static_equilibrium(hspec, V_t, rho, G0)  # nodes relative to the pod
    drogue_target = np.array([scn.hose.pod_x_m + rel[-1, 0], scn.hose.drogue_y_m,
                              -h_t + scn.hose.drogue_below_tanker_m])
    # receiver trim in the wind it will meet at its station
    dt = scn.timing.dt_s
    n_steps = int(round(scn.timing.duration_s / dt))
    probe_b = np.array(data.geometry.probe_body_m)
    tr = trim_level(scn.receiver.aircraft, h_t, V_t, wind_ned_mps=fp[3:6], density_model=rho_model,
                    ac=ac_true, ac_data=data)
    if hose_state is None:
        pod_off = drogue_target - rel[-1] - tanker0
        hpos = tanker0 + pod_off + rel
        hvel = np.zeros_like(hpos)
        hvel[:, 0] = V_t
    else:
        hrel, hvel_rel, pod_off = hose_state
        hpos, hvel, pod_off = tanker0 + hrel, hvel_rel.copy(), pod_off.copy()
    gust = (0.0, 1.0, np.zeros((2, 6)))
    spec = DrydenSpec(level=scn.flows.turbulence if scn.flows.turbulence != "none" else "none",
                      spec=scn.flows.turbulence_spec, sigma_mps=scn.flows.turbulence_sigma_mps,
                      wingspan_m=data.geometry.span_m, seed=scn.flows.seed)
    x_lo = drogue_target[0] - 200.0
    x_hi = drogue_target[0] + V_t * scn.timing.duration_s + 200.0
    if fp[0]:
        gust = frozen_gust_field(x_lo, x_hi, V_t, h_t, spec, V_t * dt)
    # initial receiver: probe standoff behind the drogue
    x0 = tr.state()
    C = np.zeros((3, 3))
    dcm_body_to_ned(x0[6:10], C)

    def place(drogue):
        probe = drogue - np.array([scn.receiver.probe_standoff_m, 0.0, 0.0])
        return probe - C @ probe_b

    setup = Setup(scn, n_steps, ac_true, ac_ctrl, tr, x0, tr.controls(), hpos, hvel, hp, pod_off,
                  tanker0, fp, gust, wake_p, bow_p, sample, controller_params(scn, kind),
                  _actuator_arrays(scn, data), np.zeros(2), np.zeros((n_steps + 1, 6)),
                  rho_model)
    x0[0:3] = place(hpos[-1])
    if hose_state is None and scn.hose.settle_s > 0:
        # settle the hose in the steady flows (wake, bow wave; no turbulence) and re-place the pod
        for _ in range(2):
            settled = _settle(setup, x0)
            shift = drogue_target - settled[-1]
            shift[0] = 0.0
            setup.pod_off += shift
            setup.hose_pos = settled + shift
            x0[0:3] = place(setup.hose_pos[-1])
    setup.drogue_settled = setup.hose_pos[-1].copy()
    # re-trim in the wind at the station (wake), then place the receiver
    w0 = station_wind(setup, x0)
    tr = trim_level(scn.receiver.aircraft, h_t, V_t, wind_ned_mps=w0, density_model=rho_model,
                    ac=ac_true, ac_data=data)
    x0 = tr.state()
    dcm_body_to_ned(x0[6:10], C)
    x0[0:3] = place(setup.drogue_settled)
    setup.trim, setup.x0, setup.u0 = tr, x0, tr.controls()
    setup.station_yz = (x0[1:3]).copy()
    setup.probe_off = (C @ probe_b)[1:3].copy()
    rng = np.random.default_rng([scn.flows.seed, 7])  # sensor stream, apart from turbulence
    s = scn.sensors
    if s.position_noise_m > 0 or s.rate_noise_radps > 0:
        setup.noise = rng.standard_normal((n_steps + 1, 6)) * np.r_[[s.position_noise_m] * 3,
                                                                    [s.rate_noise_radps] * 3]
    return setup


def _geometry(aircraft: str) -> dict:
    from .datafiles import read_data

    return read_data("aircraft", f"{aircraft}-geometry")


def station_wind(setup: Setup, x: np.ndarray) -> np.ndarray:
    """Steady effective wind (no turbulence) over the receiver at state x, t = 0."""
    fp = setup.fp.copy()
    fp[0] = 0.0
    C = np.zeros((3, 3))
    dcm_body_to_ned(x[6:10], C)
    out = [np.zeros(3) for _ in range(5)]
    pts, wts, groups, samples = setup.sample_pts
    receiver_wind(x[0:3], C, setup.tanker0, fp, 0.0, 1.0, np.zeros((2, 6)), setup.wake_p, pts, wts,
                  groups, samples, np.zeros((3, 3)), out[0], np.zeros(6), out[1], out[2], out[3])
    return out[2]


def _settle(setup: Setup, x0: np.ndarray) -> np.ndarray:
    """Hose positions after settle_s of steady flows with the receiver held at x0 (relative)."""
    scn = setup.scenario
    dt = scn.timing.dt_s
    n = int(round(scn.hose.settle_s / dt))
    fp = setup.fp.copy()
    fp[0] = 0.0
    hpos, hvel = setup.hose_pos.copy(), setup.hose_vel.copy()
    log, status = _run_open(setup, x0, fp, n, hpos, hvel, hold_receiver=True)
    # back to the time-0 frame: the tanker has moved V t north
    hpos[:, 0] -= scn.tanker.speed_mps * n * dt
    return hpos


def _run_open(setup, x0, fp, n, hpos, hvel, hold_receiver):
    """Hose (and receiver) without control: the receiver flies its trim, in formation."""
    scn = setup.scenario
    dt = scn.timing.dt_s
    log = np.zeros((n + 1, LOG_SIZE))
    status = np.zeros(2, dtype=np.int64)
    x = x0.copy()
    cs = np.zeros(CS_SIZE)
    gx0, gdx, gtable = setup.gust
    pts, wts, groups, samples = setup.sample_pts
    lo, hi, tau = setup.act
    u = setup.u0.copy()
    run_loop(n, dt, scn.timing.hose_substeps, 1e9, scn.tanker.speed_mps, setup.tanker0,
             setup.pod_off, x, u, hpos, hvel, setup.hose_p, hose_workspace(hpos.shape[0] - 1),
             setup.ac_true, setup.ac_ctrl, G0, setup.rho_model, fp, gx0, gdx, gtable,
             setup.wake_p, setup.bow_p, pts, wts, groups, samples, setup.cp, cs,
             np.zeros(W_SIZE), lo, hi, tau, np.zeros(4), setup.station_yz, scn.tanker.speed_mps,
             setup.probe_off.copy(), 0.0, np.zeros((n + 1, 6)), not hold_receiver, log, status)
    return log, status


@dataclass
class RunResult:
    setup: Setup
    log: np.ndarray
    rows: int
    diverged: bool
    reason: str
    divergence_time_s: float | None
    sat_time: np.ndarray
    controller: str

    def column(self, name: str) -> np.ndarray:
        i, n, _, _ = LOG[name]
        return self.log[: self.rows, i:i + n] if n > 1 else self.log[: self.rows, i]


def simulate(scn: Scenario, kind: str | None = None, setup: Setup | None = None) -> RunResult:
    """Run one docking simulation of the scenario with controller ``kind`` (default: scenario's)."""
    kind = kind or scn.controller.kind
    if kind not in ("bhosm", "flc"):
        raise ValueError(f"controller = {kind!r} is unknown; allowed: bhosm, flc")
    setup = setup or build(scn, kind)
    setup.cp = controller_params(scn, kind)
    n = setup.n_steps
    log = np.zeros((n + 1, LOG_SIZE))
    status = np.zeros(2, dtype=np.int64)
    x = setup.x0.copy()
    u = setup.u0.copy()
    hpos, hvel = setup.hose_pos.copy(), setup.hose_vel.copy()
    cs = np.zeros(CS_SIZE)
    fs = np.zeros(FS_SIZE)
    w0 = station_wind(setup, x)
    C = np.zeros((3, 3))
    dcm_body_to_ned(x[6:10], C)
    flight_state_from(x, w0, C, fs)
    fhat0 = np.zeros(PD_SIZE)
    rho_c = float(density(x[2], setup.rho_model))
    lumped_disturbances(x, u, np.zeros(3), np.zeros(3), rho_c, G0, setup.ac_ctrl, np.zeros(64),
                        np.zeros(FS_SIZE), fhat0)
    controller_init(x, fs, fhat0, cs)
    gx0, gdx, gtable = setup.gust
    pts, wts, groups, samples = setup.sample_pts
    lo, hi, tau = setup.act
    sat = np.zeros(4)
    run_loop(n, scn.timing.dt_s, scn.timing.hose_substeps, scn.timing.track_start_s,
             scn.tanker.speed_mps, setup.tanker0, setup.pod_off, x, u, hpos, hvel, setup.hose_p,
             hose_workspace(hpos.shape[0] - 1), setup.ac_true, setup.ac_ctrl, G0, setup.rho_model,
             setup.fp, gx0, gdx, gtable, setup.wake_p, setup.bow_p, pts, wts, groups, samples,
             setup.cp, cs, np.zeros(W_SIZE), lo, hi, tau, sat, setup.station_yz,
             scn.tanker.speed_mps, setup.probe_off.copy(), scn.controller.gains.probe_arm_tau_s,
             setup.noise, True, log, status)
    rows, code = int(status[0]), int(status[1])
    reason, t_div = "", None
    if code:
        t_div = float(log[rows - 1, L_T])
        reason = (f"diverged at t = {t_div:.2f} s: {DIVERGENCE_REASONS[code]} "
                  f"(state {DIVERGENCE_STATE[code]})")
    return RunResult(setup, log, rows, bool(code), reason, t_div, sat, kind)


def simulate_drogue(scn: Scenario, duration_s: float | None = None) -> dict:
    """The hose-drogue alone in the scenario's flows, the receiver held at its pre-contact
    station (for the bow wave). Returns time, drogue positions (NED) and the log."""
    duration_s = scn.timing.duration_s if duration_s is None else float(duration_s)
    if not duration_s > 0:
        raise ValueError(f"duration_s = {duration_s} must be > 0")
    if duration_s > scn.timing.duration_s:  # the gust field must cover the longer run
        scn = scn.with_updates(timing={"duration_s": duration_s})
    setup = build(scn)
    n = int(round(duration_s / scn.timing.dt_s))
    hpos, hvel = setup.hose_pos.copy(), setup.hose_vel.copy()
    log, status = _run_open(setup, setup.x0, setup.fp, n, hpos, hvel, hold_receiver=True)
    rows = int(status[0])
    return {"t": log[:rows, L_T], "drogue": log[:rows, L_DROGUE:L_DROGUE + 3],
            "wind_drogue": log[:rows, L_WDRO:L_WDRO + 3], "setup": setup,
            "diverged": bool(status[1]), "reason": DIVERGENCE_REASONS[int(status[1])]}


def drogue_statistics(t: np.ndarray, drogue: np.ndarray, t0: float = 30.0) -> dict:
    """Ranges, standard deviations and means of the drogue centre over t >= t0 (NED, m)."""
    m = t >= t0 - 1e-9
    if np.count_nonzero(m) < 2:
        raise ValueError(f"fewer than two samples after t0 = {t0} s")
    y, z = drogue[m, 1], drogue[m, 2]
    return {"y_range_m": float(np.ptp(y)), "z_range_m": float(np.ptp(z)),
            "y_std_m": float(np.std(y)), "z_std_m": float(np.std(z)),
            "mean_y_m": float(np.mean(y)), "mean_z_m": float(np.mean(z)),
            "window_s": [float(t[m][0]), float(t[m][-1])]}
