"""The back-stepping cascade shared by BHOSM and FLC (Su et al. 2018, eqs 12-28 and 48).

Loops, all with Han's TD for command derivatives (the drogue command's rate from the navigation
filter instead with ``drogue_rate = "navigation"``) and a super-twisting HOSMO for each lumped
disturbance (layout [Vk, y, z, chi, gamma, alpha_k, beta_k, mu, p, q, r], as PD_* of
``flightpath``):

    nu1  = B1^-1 (-F1^ + dX1*/dt - H1 e1)                          X2 command   (14)
    t*   = B2^-1 (-F2^ + dnu1/dt - H2 e2 - c2)                     virtual input (17)
    X3*  = [alpha_0 + sign(t2*) |t*|, 0, atan(t1*/t2*)]             (eq 8 map)
    nu3  = B3^-1 (-F3^ + dX3*/dt - H3 e3 - c3)                     X4 command   (20)
    Uact = B4^-1 (-F4^ + dnu3/dt - w4 - c4)                        surfaces     (23)
    dT   = BVk^-1 (-fVk^ + dVk*/dt - HVk eVk)                      throttle     (26)

This module holds everything above the rate loop (``outer_loops``), the observers
(``observer_update``), the eq-12 docking command (``docking_reference``) and the records they
share. The rate-loop law w4 is the controller's own: ``control.bhosm`` (super-twisting, with the
back-stepping cross terms) and ``control.flc`` (eq 48, w4 = H4 e4, no cross terms).

Cross terms c_(i+1) = (B_i J_i)^T e_i / |B_i J_i|^2 (J_2 = dt/dX3, the map of the 3-D attitude
error into the 2-D virtual input; J_1 = J_3 = I) are the Lyapunov cross terms of
V = sum_i (w_i/2)|e_i|^2 with scalar weights w_(i+1) = w_i |B_i J_i|^2: the paper's unweighted
-B_i^T e_i (w_i = 1) couples e1 and e2 at Vk = 200 rad/s, far beyond the inner loops.

Command filtering: every command nu_i passes through its TD, and the next loop's error uses the
TD's filtered command x1 with its derivative x2 (command-filtered back-stepping, Farrell et al.,
IEEE TAC 54(6), 2009). Using the raw nu_i instead passes the observers' sign chattering straight
into the next loop: mu* = atan(t1*/t2*) amplifies t1* by 1/(alpha - alpha_0) ~ 27.

Records (NumPy structured dtypes, read by field name in compiled code, so that a misspelt field
is a compile-time error): ``CASCADE_PARAM_FIELDS`` (the gains every cascade controller carries),
``CASCADE_STATE`` (TDs, observers, super-twisting integrals and per-step scratch) and
``CASCADE_OUTPUT`` (the logged commands, errors and estimates).
"""

from __future__ import annotations

import math

import numpy as np

from ..compiled import kernel
from ..receiver.affine import loop_matrices, lumped_disturbances, virtual_input, zero_lift_alpha
from ..receiver.flightpath import FLIGHT_STATE
from ..records import Field, dtype_of
from ..sensing.measurement import measured_flight_state
from .hosmo import hosmo_step_bl
from .linalg3 import solve3
from .td import td_step

N_LOOP = 11  # [Vk, y, z, chi, gamma, alpha_k, beta_k, mu, p, q, r]
LOOP_NAMES = ("Vk", "y", "z", "chi", "gamma", "alpha_k", "beta_k", "mu", "p", "q", "r")
LOOP_UNITS = ("m/s", "m", "m", "rad", "rad", "rad", "rad", "rad", "rad/s", "rad/s", "rad/s")
FHAT_UNITS = ("m/s2", "m/s", "m/s", "rad/s", "rad/s", "rad/s", "rad/s", "rad/s", "rad/s2",
              "rad/s2", "rad/s2")

# ---- records -----------------------------------------------------------------------------
CASCADE_PARAM_FIELDS = (
    Field("H", (N_LOOP,), "1/s", "loop gains [HVk, H1(2), H2(2), H3(3), H4(3)] (H4: FLC only)"),
    Field("Gamma", (N_LOOP,), "loop/s2", "HOSMO gains (bound of dF/dt)"),
    Field("r", (N_LOOP,), "cmd/s2", "TD speed factors [Vk*, y*, z*, nu1(2), X3*(3), nu3(3)]"),
    Field("dt_s", (), "s", "controller sample step (observers, super-twisting integral)"),
    Field("td_h_s", (), "s", "TD sampling step h"),
    Field("td_h0_s", (), "s", "TD filter factor h0 of the inner commands"),
    Field("td_h0_ref_s", (), "s", "h0 of the drogue-command TD chain"),
    Field("mu_max_rad", (), "rad", "bank command limit"),
    Field("alpha_max_rad", (), "rad", "angle-of-attack command limit"),
    Field("coordinated", (), "1", "1: command zero aerodynamic sideslip; 0: zero path sideslip"),
    Field("filtered_errors", (), "1", "1: loop errors against the TD-filtered command x1"),
    Field("feedforward", (), "1", "weight of the TD derivatives of the inner commands"),
    Field("model_derivatives", (), "1", "1: inner command derivatives from the loop models"),
    Field("observer_substeps", (), "1", "observer substeps per controller step", "i8"),
    Field("ref_order", (), "1", "drogue derivatives beyond the first fed forward (0-2)", "i8"),
    Field("r_acc", (), "m/s3", "TD speed factor of the drogue acceleration stage"),
    Field("r_jerk", (), "m/s4", "TD speed factor of the drogue jerk stage"),
    Field("observer_phi", (N_LOOP,), "loop", "observer boundary layers (0: plain super-twisting)"),
    Field("t2_min_rad", (), "rad", "floor of t2* (-1e9: none)"),
    Field("probe_arm_tau_s", (), "s", "low-pass time constant of R_IB p_bp in eq 12"),
    Field("drogue_rate_nav", (), "1", "1: drogue command position and rate from the navigation filter; 0: TD"),
    Field("cf_on", (), "1", "1: command-filtered back-stepping at the surfaces"),
    Field("cf_lo", (3,), "rad", "surface command lower limits known to the command filter"),
    Field("cf_hi", (3,), "rad", "surface command upper limits known to the command filter"),
    Field("cf_rate", (3,), "rad/s", "surface command rate limits known to the command filter"),
    Field("cf_gain", (), "1/s", "decay rate K of the rate-loop compensating signal"),
    Field("drogue_rate_weight", (), "1", "weight w of the drogue command's rate fed forward in eq 14 (1: the paper)"),
    Field("point_gain", (), "1", "weight k of the probe's lateral error taken up by sideslip (0: the paper)"),
    Field("point_max_rad", (), "rad", "magnitude limit of the sideslip-pointing command"),
    Field("drogue_acc_nav", (), "1", "1: the drogue acceleration fed forward from the navigation filter; 0: TD"),
)

CASCADE_STATE_FIELDS = (
    Field("td1", (N_LOOP,), "cmd", "TD positions"),
    Field("td2", (N_LOOP,), "cmd/s", "TD derivatives"),
    Field("xhat", (N_LOOP,), "loop", "observer states"),
    Field("fhat", (N_LOOP,), "loop/s", "disturbance estimates"),
    Field("fprev", (N_LOOP,), "loop/s", "disturbance estimates at the previous step"),
    Field("st_int", (3,), "rad/s2", "super-twisting integral states (BHOSM)"),
    Field("ready", (), "1", "1 once the TDs have their first command"),
    Field("observer_ready", (), "1", "1 once the observers have a previous step"),
    Field("xprev", (N_LOOP,), "loop", "loop states at the previous step"),
    Field("buprev", (N_LOOP,), "loop/s", "B u at the previous step"),
    Field("ra1", (2,), "m/s", "acceleration-stage TD positions"),
    Field("ra2", (2,), "m/s2", "drogue acceleration estimates"),
    Field("rj1", (2,), "m/s2", "jerk-stage TD positions"),
    Field("rj2", (2,), "m/s3", "drogue jerk estimates"),
    Field("probe_arm_yz", (2,), "m", "low-passed y, z of R_IB p_bp"),
    Field("cf_u", (3,), "rad", "last surface command out of the command filter"),
    Field("xi4", (3,), "rad/s", "compensating signal of the rate loop (command filter)"),
    Field("xi3", (3,), "rad", "compensating signal of the attitude loop (command filter)"),
    # per-step scratch (no allocation in the loop)
    Field("xm", (13,), "", "measured plant-state vector"),
    Field("fs", (), "", "measured flight state", FLIGHT_STATE),
    Field("C", (3, 3), "1", "measured body -> NED DCM"),
    Field("X", (N_LOOP,), "loop", "measured loop states"),
    Field("cmd", (N_LOOP,), "cmd", "raw commands"),
    Field("B1", (2,), "", "B1 diagonal"),
    Field("B2", (2,), "", "B2 diagonal"),
    Field("B3", (3, 3), "", "B3"),
    Field("B4", (3, 3), "", "B4"),
    Field("inertia_c", (9,), "", "inertia coefficients c1..c9"),
    Field("v3", (3,), "", "scratch"),
    Field("v3b", (3,), "", "scratch"),
    Field("tm", (2,), "rad", "measured virtual input t"),
    Field("bu", (N_LOOP,), "loop/s", "B u for the observer"),
    Field("fh", (N_LOOP,), "loop/s", "disturbance estimates used by the laws"),
    Field("e3", (3,), "rad", "attitude errors"),
    Field("dX3c", (3,), "rad/s", "attitude command rates"),
    Field("nu3_rate", (3,), "rad/s2", "dnu3/dt used by the rate loop"),
    Field("xi", (N_LOOP,), "loop", "interpolated measurement (observer substeps)"),
    Field("bui", (N_LOOP,), "loop/s", "interpolated B u"),
    Field("racc", (2,), "", "TD speed factors of the reference chain"),
    Field("yz_target", (2,), "m", "CG y-z command used this step"),
    Field("yz_ref", (2,), "m", "drogue-based CG command (eq 12)"),
    Field("yz_ref_acc", (2,), "m/s2", "acceleration of the eq-12 command from the navigation filter's drogue "
          "acceleration (used with drogue_acc_nav only)"),
    Field("yz_ref_rate", (2,), "m/s", "rate of yz_ref from the navigation filter's drogue velocity "
          "(used with drogue_rate_nav only; without the filter it holds minus the arm low-pass rate)"),
    Field("work64", (64,), "", "scratch of the model's lumped terms"),
    Field("fs_model", (), "", "flight state scratch of the model's lumped terms", FLIGHT_STATE),
)
CASCADE_STATE = dtype_of(CASCADE_STATE_FIELDS)

CASCADE_OUTPUT_FIELDS = (
    [Field(f"cmd_{n}", (), u, f"command of loop state {n}") for n, u in zip(LOOP_NAMES, LOOP_UNITS, strict=True)]
    + [Field(f"err_{n}", (), u, f"loop error of {n}") for n, u in zip(LOOP_NAMES, LOOP_UNITS, strict=True)]
    + [Field("t1", (), "rad", "virtual input t1"), Field("t2", (), "rad", "virtual input t2"),
       Field("t1_cmd", (), "rad", "commanded t1"), Field("t2_cmd", (), "rad", "commanded t2")]
    + [Field(f"cmd_rate_{n}", (), "rad/s", f"commanded rate of {n} used by the attitude loop")
       for n in ("alpha_k", "beta_k", "mu")]
    + [Field(f"cross_{n}", (), "rad/s", f"back-stepping cross term c3, {n} row")
       for n in ("alpha_k", "beta_k", "mu")]
    + [Field(f"fhat_{n}", (), u, f"HOSMO disturbance estimate, loop state {n}")
       for n, u in zip(LOOP_NAMES, FHAT_UNITS, strict=True)]
    + [Field(f"drogue_acc_{src}_{ax}", (), "m/s2", f"acceleration of the eq-12 command, {ax}, {what}, fed "
             "forward when it is the configured source and ref_order >= 1")
       for src, what in (("td", "from the TD on the command's rate"),
                         ("nav", "from the navigation filter's drogue acceleration (0 with the filter off) less the "
                          "low-passed arm's"))
       for ax in ("y", "z")]
)
CASCADE_OUTPUT = dtype_of(CASCADE_OUTPUT_FIELDS)


def cascade_params(record, scn, dt_s: float) -> None:
    """Fill the shared cascade fields of a parameter record from the scenario's gains.

    Table 1 layout decoded in the reading guide: one gain per loop, repeated over its
    components. The TD step h defaults to the controller step dt_s.
    """
    g = scn.controller.gains
    record["H"] = [g.H_vk, g.H1, g.H1, g.H2, g.H2, g.H3, g.H3, g.H3, g.H4, g.H4, g.H4]
    record["Gamma"] = [g.Gamma_vk, g.Gamma1, g.Gamma1, g.Gamma2, g.Gamma2, g.Gamma3, g.Gamma3,
                       g.Gamma3, g.Gamma4, g.Gamma4, g.Gamma4]
    record["r"] = [g.r_vk, g.r1, g.r1, g.r2, g.r2, g.r3, g.r3, g.r3, g.r4, g.r4, g.r4]
    h = g.td_h_s or dt_s
    record["dt_s"] = dt_s
    record["td_h_s"] = h
    record["td_h0_s"] = g.td_h0_factor * h
    record["td_h0_ref_s"] = (g.td_h0_ref_factor or g.td_h0_factor) * h
    record["mu_max_rad"] = math.radians(g.mu_max_deg)
    record["alpha_max_rad"] = math.radians(g.alpha_max_deg)
    record["coordinated"] = 1.0 if g.coordinated else 0.0
    record["filtered_errors"] = 1.0 if g.filtered_errors else 0.0
    record["feedforward"] = g.feedforward
    record["model_derivatives"] = 1.0 if g.derivatives == "model" else 0.0
    record["observer_substeps"] = g.observer_substeps
    record["ref_order"] = g.ref_order
    record["r_acc"], record["r_jerk"] = g.r_acc, g.r_jerk
    record["t2_min_rad"] = -1e9 if g.t2_min_deg is None else math.radians(g.t2_min_deg)
    record["probe_arm_tau_s"] = g.probe_arm_tau_s
    record["drogue_rate_nav"] = 1.0 if g.drogue_rate == "navigation" else 0.0
    record["cf_on"] = 1.0 if g.command_filter else 0.0
    record["cf_gain"] = g.cf_gain_radps
    record["drogue_rate_weight"] = g.drogue_rate_weight
    record["point_gain"] = g.sideslip_pointing
    record["point_max_rad"] = math.radians(g.sideslip_pointing_max_deg)
    record["drogue_acc_nav"] = 1.0 if g.drogue_accel == "navigation" else 0.0
    if g.command_filter:
        from ..receiver.aircraft import load_aircraft
        from ..sim.build import actuator_arrays

        lo, hi, _, _, rate = actuator_arrays(scn, load_aircraft(scn.receiver.aircraft))
        record["cf_lo"], record["cf_hi"] = lo[:3], hi[:3]
        record["cf_rate"] = np.minimum(rate[:3], 1e6)  # no rate limit: 1e6 rad/s, never reached
    bw = g.observer_bandwidths
    bw11 = [bw[0], bw[1], bw[1], bw[2], bw[2], bw[3], bw[3], bw[3], bw[4], bw[4], bw[4]]
    gam = record["Gamma"]
    record["observer_phi"] = [1.1 * gam[i] / (w * w) if w > 0 else 0.0 for i, w in enumerate(bw11)]


# ---- compiled pieces ---------------------------------------------------------------------
@kernel
def measured_loop_states(fs, x, out):
    """Loop states [Vk, y, z, chi, gamma, alpha_k, beta_k, mu, p, q, r] from measurements."""
    out[0], out[1], out[2] = fs.Vk, x[1], x[2]
    out[3], out[4] = fs.chi, fs.gamma
    out[5], out[6], out[7] = fs.alpha_k, fs.beta_k, fs.mu
    out[8], out[9], out[10] = x[10], x[11], x[12]


@kernel
def t_jacobian_cross(fs, ac, B2, e2c, e2g, out3):
    """c3 = (B2 J)^T e2 / |B2 J|^2 with J = dt/d[alpha, beta, mu] (2 x 3, beta column zero)."""
    a = fs.alpha_k - zero_lift_alpha(ac)
    sm, cm = math.sin(fs.mu), math.cos(fs.mu)
    # M = B2 J = [[B2_0 sm, 0, B2_0 a cm], [B2_1 cm, 0, -B2_1 a sm]]
    m00, m02 = B2[0] * sm, B2[0] * a * cm
    m10, m12 = B2[1] * cm, -B2[1] * a * sm
    # largest eigenvalue of M M^T (2 x 2) = squared spectral norm
    p, q, r = m00 * m00 + m02 * m02, m00 * m10 + m02 * m12, m10 * m10 + m12 * m12
    lam = 0.5 * (p + r) + math.sqrt(0.25 * (p - r) ** 2 + q * q)
    out3[0] = (m00 * e2c + m10 * e2g) / lam
    out3[1] = 0.0
    out3[2] = (m02 * e2c + m12 * e2g) / lam


@kernel
def read_measurement(meas, s):
    """Fill the state's measured plant vector, DCM and flight state from the measurement."""
    measured_flight_state(meas, s.xm, s.C, s.fs)


@kernel
def cascade_init(p, s, meas, u0, rho, g, ac):
    """Start the observers at the measured state, each disturbance estimate at the model's
    lumped term (App. B) for the trim controls u0 in still air."""
    read_measurement(meas, s)
    measured_loop_states(s.fs, s.xm, s.xhat)
    for i in range(3):
        s.v3[i] = 0.0
    lumped_disturbances(s.xm, u0, s.v3, s.v3, rho, g, ac, s.work64, s.fs_model, s.fhat)
    for i in range(N_LOOP):
        s.fprev[i] = s.fhat[i]
        s.td1[i] = 0.0
        s.td2[i] = 0.0
    for i in range(3):
        s.st_int[i] = 0.0
        s.xi4[i] = 0.0
        s.xi3[i] = 0.0
        s.cf_u[i] = u0[i]  # the filter starts from the trim surfaces
    s.ready = 0.0  # TDs start on the first command
    s.observer_ready = 0.0
    C = s.C
    for i in range(2):
        j = 1 + i
        s.probe_arm_yz[i] = C[j, 0] * ac.probe_body_m[0] + C[j, 1] * ac.probe_body_m[1] + C[j, 2] * ac.probe_body_m[2]


@kernel
def docking_reference(p, s, meas, ac, tracking, station_yz):
    """Eq 12: CG command = drogue - R_IB p_bp, with R_IB p_bp low-passed (time constant
    probe_arm_tau_s; 0 = the arm at the start of the run, held). The drogue comes from the relative-navigation
    measurement (drogue minus probe tip) and the probe from the measured position and attitude.
    Before tracking the command is the pre-contact station. Fills s.yz_ref and s.yz_target, and
    s.yz_ref_rate = v_drogue - d(arm_lp)/dt from the navigation filter's drogue velocity (the
    low-pass's own rate: (arm - arm_lp) / tau; 0 for a held arm), and s.yz_ref_acc = a_drogue -
    d2(arm_lp)/dt2 from the filter's drogue acceleration (d2(arm_lp)/dt2 = (d(arm)/dt - (arm - arm_lp) / tau)
    / tau, d(arm)/dt = R_IB (omega x p_bp) with the measured body rates; 0 for a held arm).
    """
    C = s.C
    for i in range(2):
        j = 1 + i
        arm = C[j, 0] * ac.probe_body_m[0] + C[j, 1] * ac.probe_body_m[1] + C[j, 2] * ac.probe_body_m[2]
        arm_rate = 0.0
        if p.probe_arm_tau_s > 0.0:
            kf = p.dt_s / (p.probe_arm_tau_s + p.dt_s)
            s.probe_arm_yz[i] += kf * (arm - s.probe_arm_yz[i])
            arm_rate = (arm - s.probe_arm_yz[i]) / p.probe_arm_tau_s
        drogue = s.xm[j] + arm + meas.drogue_rel_ned[j]
        s.yz_ref[i] = drogue - s.probe_arm_yz[i]
        s.yz_ref_rate[i] = meas.drogue_vel_ned[j] - arm_rate
        # the command's acceleration: the drogue's less the low-passed arm's, d/dt of its rate
        # (arm - arm_lp) / tau, with d(arm)/dt = R_IB (omega x p_bp) from the measured rates
        arm_lp_acc = 0.0
        if p.probe_arm_tau_s > 0.0:
            pb, w = ac.probe_body_m, s.xm[10:13]
            wx = w[1] * pb[2] - w[2] * pb[1]
            wy = w[2] * pb[0] - w[0] * pb[2]
            wz = w[0] * pb[1] - w[1] * pb[0]
            arm_dot = C[j, 0] * wx + C[j, 1] * wy + C[j, 2] * wz
            arm_lp_acc = (arm_dot - arm_rate) / p.probe_arm_tau_s
        s.yz_ref_acc[i] = meas.drogue_acc_ned[j] - arm_lp_acc
        s.yz_target[i] = s.yz_ref[i] if tracking else station_yz[i]


@kernel
def loop_inputs(s, u_applied, rho, ac):
    """The input term B u of every loop at this sample, into s.bu (after
    ``measured_loop_states``): B1 X2, B2 t, B3 X4 from the measured states, BVk dT and B4 Uact
    from the applied inputs. Fills s.B1..s.B4 and s.tm; returns BVk."""
    X, B1, B2, B3, B4, tm, bu = s.X, s.B1, s.B2, s.B3, s.B4, s.tm, s.bu
    bvk = loop_matrices(s.fs, rho, ac, s.inertia_c, B1, B2, B3, B4)
    virtual_input(s.fs, ac, tm)
    bu[0] = bvk * u_applied[3]
    bu[1], bu[2] = B1[0] * X[3], B1[1] * X[4]
    bu[3], bu[4] = B2[0] * tm[0], B2[1] * tm[1]
    for i in range(3):
        bu[5 + i] = B3[i, 0] * X[8] + B3[i, 1] * X[9] + B3[i, 2] * X[10]
        bu[8 + i] = B4[i, 0] * u_applied[0] + B4[i, 1] * u_applied[1] + B4[i, 2] * u_applied[2]
    return bvk


@kernel
def observer_update(p, s, u_applied, rho, ac):
    """Advance every HOSMO from the previous step to this one (eqs 16, 19, 22, 25, 28).

    Call at step k, after ``read_measurement`` and before the laws, with the inputs applied over
    [k-1, k]. The input terms B1 X2, B2 t, B3 X4, B4 Uact and BVk dT are integrated with the
    trapezoid rule over the step; the observer runs ``observer_substeps`` substeps of
    dt / substeps on the measurement interpolated linearly between the two samples (the
    discrete sign in dF^/dt chatters by 1.1 Gamma h per step, so substeps shrink that chatter).
    The step is the controller's sample step dt_s, not the TD's h.
    """
    X, bu = s.X, s.bu
    measured_loop_states(s.fs, s.xm, X)
    loop_inputs(s, u_applied, rho, ac)
    if s.observer_ready != 0.0:
        nsub = p.observer_substeps
        for i in range(N_LOOP):
            s.fprev[i] = s.fhat[i]
        for j in range(nsub):
            f0 = j / nsub
            f1 = (j + 0.5) / nsub
            for i in range(N_LOOP):
                s.xi[i] = s.xprev[i] + (X[i] - s.xprev[i]) * f0
                s.bui[i] = s.buprev[i] + (bu[i] - s.buprev[i]) * f1
            hosmo_step_bl(s.xhat, s.fhat, s.xi, s.bui, p.Gamma, p.observer_phi, p.dt_s / nsub)
    for i in range(N_LOOP):
        s.xprev[i] = X[i]
        s.buprev[i] = bu[i]
    s.observer_ready = 1.0


@kernel
def sideslip_pointing(p, s, ac, e1y):
    """The sideslip that points the probe at the drogue (a departure from the paper, whose
    beta_k* is 0; ``Gains.sideslip_pointing`` says why), added to beta_k* [rad].

    The probe tip sits l = probe_body_m[0] ahead of the CG, so a heading change dpsi at a fixed
    course moves it sideways by -l dpsi (NED y, flying north) without moving the CG, and at a
    fixed course the path sideslip is beta_k = chi - psi (beta_k > 0: the velocity comes from
    the right of the nose). The probe's lateral error is the CG's plus that of the arm not yet
    taken into eq 12's command (its low-pass lags the attitude):

        e_py = (y - y*) + (R_IB p_bp - (R_IB p_bp)_lp)_y,   beta_point = sat(k e_py / l, beta_max),

    so k = 1 would point the probe's whole lateral error away at once; the bank loop moves the
    CG as before, eq 12's low-pass then takes the pointed arm into the CG command, and
    beta_point returns to 0 as the probe's error does. Flying north (the tanker's track) the
    NED y error is the lateral one. Measured in docs/LATERAL-TRACKING.md: a variant, which no
    shipped set flies."""
    C = s.C
    pb = ac.probe_body_m
    arm_y = C[1, 0] * pb[0] + C[1, 1] * pb[1] + C[1, 2] * pb[2]
    e_py = e1y + arm_y - s.probe_arm_yz[0]
    b = p.point_gain * e_py / pb[0]
    return min(p.point_max_rad, max(-p.point_max_rad, b))


@kernel
def outer_loops(p, s, tracking, vk_ref, rho, ac, cross, u_out, out):
    """Every loop above the rate loop, for the measured state already read into s.

    Fills u_out[3] (throttle, eq 26), the rate command nu3 (filtered: s.td1[8:11], raw:
    s.cmd[8:11]) and its derivative s.nu3_rate, the attitude error s.e3, B3/B4 in s, and the
    logged outputs. cross (bool) switches the back-stepping cross terms c2, c3.

    Derivatives of the exogenous commands (drogue y, z and Vk*) come from Han's TD, except with
    drogue_rate_nav = 1: then the drogue command's position is the eq-12 command itself (no TD
    filtering, whatever filtered_errors says) and its rate s.yz_ref_rate, from the navigation
    filter's drogue velocity (``docking_reference``); the acceleration and jerk TD chain then
    runs on that rate, which steps at each relative-navigation update (so ref_order >= 1 feeds
    those steps forward, differentiated). With drogue_acc_nav = 1 the acceleration fed forward
    (ref_order >= 1), and the jerk stage's input, is the navigation filter's instead
    (``docking_reference``'s yz_ref_acc; docs/DROGUE-ACCELERATION.md measures both sources).
    The drogue command's rate is fed forward weighted by drogue_rate_weight w (eq 14 has w = 1):

        nu1 = B1^-1 (-F1^ + w dX1*/dt - H1 e1),

    and the same w dX1*/dt in the model derivative of nu1 below; w < 1 trades the tracking lag
    (1 - w) |dX1*/dt| / H1 of a drogue in steady motion against the noise and lag of the rate
    estimate (the navigation filter's, in the realistic world).
    Derivatives of the inner virtual commands nu1, t*, nu3 come from their TDs
    (model_derivatives = 0, the paper) or from the model (1): each command is a known function
    of the loop errors, and each error's rate is estimated from its loop's own model,
    dX/dt ~ F^ + B u, so that (dropping the second derivatives of the filtered drogue command
    and of F^, B)
        dnu1/dt = B1^-1 (d2X1*/dt2 - H1 (dX1^/dt - dX1*/dt))
        dt*/dt  = B2^-1 (d2nu1/dt2 - H2 (dX2^/dt - dnu1/dt) - dc2/dt)
        dnu3/dt = B3^-1 (-H3 (dX3^/dt - dX3*/dt))
    The drogue TD chain always runs on the eq-12 command s.yz_ref, so that at the start of
    tracking its velocity, acceleration and jerk estimates are already settled.
    """
    X, cmd, B1, B2, B3, B4 = s.X, s.cmd, s.B1, s.B2, s.B3, s.B4
    v3, v3b, tm, e3, dX3c = s.v3, s.v3b, s.tm, s.e3, s.dX3c
    fs = s.fs
    measured_loop_states(fs, s.xm, X)
    bvk = loop_matrices(fs, rho, ac, s.inertia_c, B1, B2, B3, B4)
    virtual_input(fs, ac, tm)
    # two-step mean of the estimates: nulls the period-2 (Nyquist) chattering of the discrete
    # sign in dFhat/dt, which mu* = atan(t1/t2) would otherwise amplify
    fh = s.fh
    for i in range(N_LOOP):
        fh[i] = 0.5 * (s.fhat[i] + s.fprev[i])
    td1, td2, rr, H = s.td1, s.td2, p.r, p.H
    h, h0 = p.td_h_s, p.td_h0_s
    model_d = p.model_derivatives != 0.0
    ff = p.feedforward
    first = s.ready == 0.0
    filtered = p.filtered_errors != 0.0
    ref = td1 if filtered else cmd
    # ---- exogenous commands (TD) -----------------------------------------------------------
    cmd[0], cmd[1], cmd[2] = vk_ref, s.yz_ref[0], s.yz_ref[1]
    if first:
        for i in range(3):
            td1[i] = cmd[i]
            td2[i] = 0.0
    h0r = p.td_h0_ref_s
    td_step(td1[0:3], td2[0:3], cmd[0:3], rr[0:3], h, h0r)
    # Higher derivatives of the drogue command: the TD's own acceleration fhan is bang-bang, so a
    # second TD tracks the velocity estimate td2 (its x2 is d2X1*/dt2) and a third tracks that
    # (its x2 is d3X1*/dt3). The bank command is set by the drogue's lateral acceleration
    # (tan mu ~ a_y / g) and the roll-rate command by its jerk.
    ra1, ra2, rj1, rj2 = s.ra1, s.ra2, s.rj1, s.rj2
    order = p.ref_order
    if first:
        for i in range(2):
            ra1[i] = td2[1 + i]
            ra2[i] = 0.0
            rj1[i] = 0.0
            rj2[i] = 0.0
    racc = s.racc
    racc[0], racc[1] = p.r_acc, p.r_acc
    if p.drogue_rate_nav != 0.0:
        if first:
            for i in range(2):
                ra1[i] = s.yz_ref_rate[i]
        td_step(ra1, ra2, s.yz_ref_rate, racc, h, h0r)
    else:
        td_step(ra1, ra2, td2[1:3], racc, h, h0r)
    # the jerk stage differentiates the acceleration fed forward: the TD's or the filter's
    acc_src = s.yz_ref_acc if p.drogue_acc_nav != 0.0 else ra2
    if first and p.drogue_acc_nav != 0.0:
        for i in range(2):
            rj1[i] = acc_src[i]
    racc[0], racc[1] = p.r_jerk, p.r_jerk
    td_step(rj1, rj2, acc_src, racc, h, h0r)
    acc_y, acc_z = 0.0, 0.0
    jrk_y, jrk_z = 0.0, 0.0
    if order >= 1:
        acc_y, acc_z = acc_src[0], acc_src[1]
    if order >= 2:
        jrk_y, jrk_z = rj2[0], rj2[1]
    vel_y, vel_z = td2[1], td2[2]
    pos_y, pos_z = td1[1], td1[2]
    if not filtered:
        pos_y, pos_z = cmd[1], cmd[2]
    if p.drogue_rate_nav != 0.0:  # the navigation filter's drogue state, without the TD's lag
        pos_y, pos_z = cmd[1], cmd[2]
        vel_y, vel_z = s.yz_ref_rate[0], s.yz_ref_rate[1]
    # the drogue command's rate enters eq 14 (and the model derivative of nu1) weighted by w
    w_rate = p.drogue_rate_weight
    vel_y, vel_z = w_rate * vel_y, w_rate * vel_z
    if not tracking:  # hold the station: fixed command, no feedforward
        pos_y, pos_z = s.yz_target[0], s.yz_target[1]
        vel_y, vel_z, acc_y, acc_z, jrk_y, jrk_z = 0.0, 0.0, 0.0, 0.0, 0.0, 0.0
    # ---- ground speed (26) ------------------------------------------------------------------
    e_vk = X[0] - td1[0]
    u_out[3] = (-fh[0] + td2[0] - H[0] * e_vk) / bvk
    # ---- position loop (14) -----------------------------------------------------------------
    e1y, e1z = X[1] - pos_y, X[2] - pos_z
    cmd[3] = (-fh[1] + vel_y - H[1] * e1y) / B1[0]
    cmd[4] = (-fh[2] + vel_z - H[2] * e1z) / B1[1]
    dX1y, dX1z = fh[1] + B1[0] * X[3], fh[2] + B1[1] * X[4]  # model rate of X1
    if first:
        td1[3], td1[4] = cmd[3], cmd[4]
    td_step(td1[3:5], td2[3:5], cmd[3:5], rr[3:5], h, h0)
    if model_d:
        dnu1c = (acc_y - H[1] * (dX1y - vel_y)) / B1[0]
        dnu1g = (acc_z - H[2] * (dX1z - vel_z)) / B1[1]
    else:
        dnu1c, dnu1g = ff * td2[3], ff * td2[4]
    # ---- flight-path loop (17) --------------------------------------------------------------
    e2c, e2g = X[3] - ref[3], X[4] - ref[4]
    c2c, c2g = 0.0, 0.0
    if cross:
        c2c, c2g = e1y / B1[0], e1z / B1[1]  # B1^T e1 / |B1|^2 = B1^-1 e1 (B1 diagonal, |B1| = Vk)
    t1 = (-fh[3] + dnu1c - H[3] * e2c - c2c) / B2[0]
    t2 = (-fh[4] + dnu1g - H[4] * e2g - c2g) / B2[1]
    # load-factor floor: t2 = (alpha - alpha_0) cos mu ~ normal load factor; near t2 = 0 the map
    # mu* = atan(t1/t2) is singular
    t2_clamped = t2 < p.t2_min_rad
    if t2_clamped:
        t2 = p.t2_min_rad
    a_bar = math.sqrt(t1 * t1 + t2 * t2)
    if t2 < 0.0:
        a_bar = -a_bar
    mu_c = math.atan(t1 / t2) if t2 != 0.0 else math.copysign(0.5 * math.pi, t1)
    mu_c = min(p.mu_max_rad, max(-p.mu_max_rad, mu_c))
    alpha_c = zero_lift_alpha(ac) + a_bar
    alpha_c = min(p.alpha_max_rad, max(-p.alpha_max_rad, alpha_c))
    # beta: zero path sideslip (paper) or zero aerodynamic sideslip: beta_k* = beta_k - beta
    beta_c = 0.0
    if p.coordinated != 0.0:
        beta_c = fs.beta_k - fs.beta
    if p.point_gain > 0.0:
        beta_c += sideslip_pointing(p, s, ac, e1y)
    cmd[5], cmd[6], cmd[7] = alpha_c, beta_c, mu_c
    if first:
        td1[5], td1[6], td1[7] = cmd[5], cmd[6], cmd[7]
    td_step(td1[5:8], td2[5:8], cmd[5:8], rr[5:8], h, h0)
    if model_d:
        dX2c, dX2g = fh[3] + B2[0] * tm[0], fh[4] + B2[1] * tm[1]  # model rate of X2
        ddnu1c = jrk_y / B1[0] - H[1] * (dX2c - acc_y / B1[0])
        ddnu1g = jrk_z / B1[1] - H[2] * (dX2g - acc_z / B1[1])
        dt1 = (ddnu1c - H[3] * (dX2c - dnu1c)) / B2[0]
        dt2 = (ddnu1g - H[4] * (dX2g - dnu1g)) / B2[1]
        if cross:
            dt1 -= (dX1y - vel_y) / B1[0] / B2[0]
            dt2 -= (dX1z - vel_z) / B1[1] / B2[1]
        if t2_clamped:
            dt2 = 0.0
        a2 = t1 * t1 + t2 * t2
        dX3c[0] = (t1 * dt1 + t2 * dt2) / a_bar if a_bar != 0.0 else 0.0
        dX3c[1] = 0.0  # the paper's beta_k* is 0; the pointing term's rate is not fed forward here
        dX3c[2] = (t2 * dt1 - t1 * dt2) / a2 if a2 > 0.0 else 0.0
    else:
        for i in range(3):
            dX3c[i] = ff * td2[5 + i]
    # ---- attitude loop (20) -----------------------------------------------------------------
    for i in range(3):
        e3[i] = X[5 + i] - ref[5 + i]
    if cross:
        t_jacobian_cross(fs, ac, B2, e2c, e2g, v3)
    else:
        v3[0], v3[1], v3[2] = 0.0, 0.0, 0.0
    out.cross_alpha_k, out.cross_beta_k, out.cross_mu = v3[0], v3[1], v3[2]
    for i in range(3):
        v3b[i] = -fh[5 + i] + dX3c[i] - H[5 + i] * e3[i] - v3[i]
    solve3(B3, v3b, v3)
    cmd[8], cmd[9], cmd[10] = v3[0], v3[1], v3[2]
    if first:
        td1[8], td1[9], td1[10] = cmd[8], cmd[9], cmd[10]
    td_step(td1[8:11], td2[8:11], cmd[8:11], rr[8:11], h, h0)
    if model_d:
        for i in range(3):  # dX3^/dt = F3^ + B3 X4
            v3b[i] = -H[5 + i] * (fh[5 + i] + B3[i, 0] * X[8] + B3[i, 1] * X[9]
                                  + B3[i, 2] * X[10] - dX3c[i])
        solve3(B3, v3b, s.nu3_rate)
    else:
        for i in range(3):
            s.nu3_rate[i] = ff * td2[8 + i]
    s.ready = 1.0
    # ---- logged outputs ---------------------------------------------------------------------
    out.cmd_Vk, out.cmd_y, out.cmd_z, out.cmd_chi = cmd[0], cmd[1], cmd[2], cmd[3]
    out.cmd_gamma, out.cmd_alpha_k, out.cmd_beta_k, out.cmd_mu = cmd[4], cmd[5], cmd[6], cmd[7]
    out.cmd_p, out.cmd_q, out.cmd_r = cmd[8], cmd[9], cmd[10]
    out.err_Vk, out.err_y, out.err_z = e_vk, e1y, e1z
    out.err_chi, out.err_gamma = X[3] - ref[3], X[4] - ref[4]
    out.err_alpha_k, out.err_beta_k, out.err_mu = X[5] - ref[5], X[6] - ref[6], X[7] - ref[7]
    out.err_p, out.err_q, out.err_r = X[8] - ref[8], X[9] - ref[9], X[10] - ref[10]
    out.t1, out.t2, out.t1_cmd, out.t2_cmd = tm[0], tm[1], t1, t2
    out.cmd_rate_alpha_k, out.cmd_rate_beta_k, out.cmd_rate_mu = dX3c[0], dX3c[1], dX3c[2]
    out.drogue_acc_td_y, out.drogue_acc_td_z = ra2[0], ra2[1]
    out.drogue_acc_nav_y, out.drogue_acc_nav_z = s.yz_ref_acc[0], s.yz_ref_acc[1]


@kernel
def command_filter(p, s, u_out):
    """Command-filtered back-stepping at the surfaces (Farrell, Polycarpou, Sharma & Dong,
    IEEE TAC 54(6) 1391-1395, 2009, eqs 8-13), for the rate-loop command u_c in u_out[0:3].

    The filter: u = sat_[lo, hi](u_prev + sat_[-R dt, R dt](u_c - u_prev)), the servo data's
    magnitude and rate limits applied per sample (dt = p.dt_s), starting from the trim surfaces.
    Farrell's compensating signals (his xi_i, with the compensated errors v_i = e_i - xi_i):

        d xi4/dt = -K xi4 + B4 (u - u_c)        (rate loop; K its linear gain, cf_gain)
        d xi3/dt = -H3 xi3 + B3 xi4             (attitude loop)

    integrated over the sample exactly for the decay and with the input held (zero-order hold).
    As in Farrell's scheme each loop's own feedback keeps its uncompensated error e_i; the
    compensated error enters only the back-stepping cross term of the loop below it (BHOSM's
    c4 uses v3 = e3 - xi3), which makes v_i' = -k_i v_i + B_i v_(i+1) - B_(i-1)^T v_(i-1) hold
    whatever the limits do. The command-filter difference of the TDs (x_c - x_0 of the
    intermediate commands) is not included: only the surface limits are compensated. With no
    limit active u = u_c, the forcing is zero and xi stays 0: the law is the uncompensated one
    exactly. FLC has no cross terms, so there the filter only limits the command. Writes u into
    u_out[0:3].
    """
    dt = p.dt_s
    B3, B4, dv = s.B3, s.B4, s.v3b
    for i in range(3):
        uc = u_out[i]
        prev = s.cf_u[i]
        lim = p.cf_rate[i] * dt
        u = uc  # within the rate limit the command passes exactly (no round-off in xi)
        if uc - prev > lim:
            u = prev + lim
        elif uc - prev < -lim:
            u = prev - lim
        u = min(p.cf_hi[i], max(p.cf_lo[i], u))
        dv[i] = u - uc
        s.cf_u[i] = u
        u_out[i] = u
    k = p.cf_gain
    a4 = math.exp(-k * dt)
    b4 = (1.0 - a4) / k
    for i in range(3):
        f3 = B3[i, 0] * s.xi4[0] + B3[i, 1] * s.xi4[1] + B3[i, 2] * s.xi4[2]
        h3 = p.H[5 + i]
        a3 = math.exp(-h3 * dt)
        s.xi3[i] = a3 * s.xi3[i] + ((1.0 - a3) / h3 if h3 > 0.0 else dt) * f3
    for i in range(3):
        f4 = B4[i, 0] * dv[0] + B4[i, 1] * dv[1] + B4[i, 2] * dv[2]
        s.xi4[i] = a4 * s.xi4[i] + b4 * f4


@kernel
def log_estimates(s, out):
    """Copy the disturbance estimates into the logged output record."""
    out.fhat_Vk, out.fhat_y, out.fhat_z = s.fhat[0], s.fhat[1], s.fhat[2]
    out.fhat_chi, out.fhat_gamma = s.fhat[3], s.fhat[4]
    out.fhat_alpha_k, out.fhat_beta_k, out.fhat_mu = s.fhat[5], s.fhat[6], s.fhat[7]
    out.fhat_p, out.fhat_q, out.fhat_r = s.fhat[8], s.fhat[9], s.fhat[10]


def new_state() -> np.ndarray:
    """A zeroed cascade state record (shape (1,), passed to compiled code as an array)."""
    return np.zeros(1, CASCADE_STATE)
