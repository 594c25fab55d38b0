"""The back-stepping cascade shared by BHOSM and FLC (Su et al. 2018, eqs 12-28 and 48).

Loops, all with Han's TD for command derivatives and a super-twisting HOSMO for each lumped
disturbance (layout [Vk, y, z, chi, gamma, alpha_k, beta_k, mu, p, q, r], as PD_* of
``flightpath``):

    nu1  = B1^-1 (-F1^ + dX1*/dt - H1 e1)                          X2 command   (14)
    t*   = B2^-1 (-F2^ + dnu1/dt - H2 e2 - c2)                     virtual input (17)
    X3*  = [alpha_0 + sign(t2*) |t*|, 0, atan(t1*/t2*)]             (eq 8 map)
    nu3  = B3^-1 (-F3^ + dX3*/dt - H3 e3 - c3)                     X4 command   (20)
    Uact = B4^-1 (-F4^ + dnu3/dt - w4 - c4)                        surfaces     (23)
    dT   = BVk^-1 (-fVk^ + dVk*/dt - HVk eVk)                      throttle     (26)

BHOSM: rate law w4 = b sig(e4)^1/2 + integral a sign(e4) dt (super-twisting) and the back-stepping
cross terms c_(i+1) = (B_i J_i)^T e_i / |B_i J_i|^2 (J_2 = dt/dX3, the map of the 3-D attitude
error into the 2-D virtual input; J_1 = J_3 = I). These are the Lyapunov cross terms of
V = sum_i (w_i/2)|e_i|^2 with scalar weights w_(i+1) = w_i |B_i J_i|^2: the paper's unweighted
-B_i^T e_i (w_i = 1) couples e1 and e2 at Vk = 200 rad/s, far beyond the inner loops. FLC
(eq 48): w4 = H4 e4 and no cross terms.

Command filtering: every command nu_i passes through its TD, and the next loop's error uses the
TD's filtered command x1 with its derivative x2 (command-filtered back-stepping, Farrell et al.,
IEEE TAC 54(6), 2009). Using the raw nu_i instead passes the observers' sign chattering straight
into the next loop: mu* = atan(t1*/t2*) amplifies t1* by 1/(alpha - alpha_0) ~ 27, and that
made both schemes unstable on this aircraft.

Before tracking starts the same laws hold the pre-contact station (a fixed y-z command).
"""

from __future__ import annotations

import math

from numba import njit

from ..affine import loop_matrices, virtual_input, zero_lift_alpha
from ..flightpath import FS_ALPHA_K, FS_BETA, FS_BETA_K, FS_CHI, FS_GAMMA, FS_MU, FS_VK
from .hosmo import hosmo_step_bl
from .linalg3 import solve3
from .smc import sgn, sig
from .td import td_step

N_LOOP = 11  # [Vk, y, z, chi, gamma, alpha, beta, mu, p, q, r]

# controller parameter record
CP_H = 0            # 11 loop gains (H4 only used by FLC)
CP_GAMMA = 11       # 11 HOSMO gains
CP_R = 22           # 11 TD speed factors, command layout [Vk*, y*, z*, nu1(2), X3*(3), nu3(3)]
CP_TD_H = 33
CP_TD_H0 = 34
CP_A = 35           # 3 super-twisting integral gains
CP_B = 38           # 3 super-twisting proportional gains
CP_MODE = 41        # 0 = BHOSM, 1 = FLC
CP_MU_MAX = 42      # bank command limit (rad)
CP_ALPHA_MAX = 43   # angle-of-attack command limit (rad)
CP_CROSS = 44       # 1 = back-stepping cross terms on (BHOSM), 0 = off
CP_COORD = 45       # 1 = command zero aerodynamic sideslip, 0 = zero path sideslip beta_k
CP_FILTERED = 46    # 1 = loop errors against the TD-filtered command x1, 0 = the raw command
CP_FF = 47          # weight of the TD derivatives of the inner virtual commands (1 = paper)
CP_DERIV = 48       # inner command derivatives: 0 = TD (paper), 1 = model-based
CP_OBS_SUB = 49     # observer substeps per controller step (1 = plain forward Euler)
CP_REF_ORDER = 50   # drogue-command derivatives beyond the first fed forward (0, 1 = acc, 2 = +jerk)
CP_R_ACC = 51       # TD speed factor of the acceleration stage [m/s^3]
CP_R_JERK = 52      # TD speed factor of the jerk stage [m/s^4]
CP_TD_H0_REF = 53   # h0 of the drogue-command TD chain [s]
CP_OBS_PHI = 54     # 11 observer boundary layers (0 = plain super-twisting, the paper)
CP_T2_MIN = 65      # floor of t2* (rad; -1e9 = none, the paper)
CP_SIZE = 66
MODE_BHOSM, MODE_FLC = 0, 1

# controller state record
CS_TD1 = 0          # 11 TD positions
CS_TD2 = 11         # 11 TD derivatives
CS_XHAT = 22        # 11 observer states
CS_FHAT = 33        # 11 disturbance estimates
CS_INT = 44         # 3 super-twisting integral states
CS_READY = 47       # 1 when initialised
CS_FPREV = 48       # 11 previous disturbance estimates (for the two-step mean)
CS_XPREV = 59       # 11 loop states at the previous step
CS_BUPREV = 70      # 11 B u at the previous step
CS_OBS = 81         # 1 once the observers have a previous step
CS_ACC = 82         # 3 spare
CS_RA1 = 85         # 2 acceleration-stage TD positions (track the y, z velocity estimates)
CS_RA2 = 87         # 2 drogue acceleration estimates
CS_RJ1 = 89         # 2 jerk-stage TD positions (track the acceleration estimates)
CS_RJ2 = 91         # 2 drogue jerk estimates
CS_SIZE = 93

# controller output record (logged)
CO_CMD = 0          # 11 commands [Vk*, y*, z*, nu1(2), X3*(3), nu3(3)]
CO_ERR = 11         # 11 errors in the loop layout
CO_T = 22           # 2 measured virtual input t
CO_TSTAR = 24       # 2 commanded t*
CO_DX3C = 26        # 3 attitude command rates used (dX3*/dt)
CO_C3 = 29          # 3 attitude cross terms c3
CO_SIZE = 32

# work layout
W_X = 0             # 11 measured loop states
W_CMD = 11          # 11 raw commands
W_B1, W_B2 = 22, 24
W_B3, W_B4 = 26, 35  # 9 each
W_C = 44            # 9 inertia coefficients
W_V3 = 53           # 3 vector scratch
W_V3B = 56
W_T = 59            # 2
W_BU = 61           # 11 B u for the observer
W_FH = 72           # 11 disturbance estimates used by the laws
W_E3 = 83           # 3 attitude errors
W_DX3C = 86         # 3 attitude command rates
W_XI = 89           # 11 interpolated measurement (observer substeps)
W_BUI = 100         # 11 interpolated B u
W_RACC = 111        # 2 TD speed factors of the reference chain
W_SIZE = 113


@njit(cache=True)
def measured_loop_states(fs, x, out):
    """Loop states [Vk, y, z, chi, gamma, alpha_k, beta_k, mu, p, q, r] from measurements."""
    out[0], out[1], out[2] = fs[FS_VK], x[1], x[2]
    out[3], out[4] = fs[FS_CHI], fs[FS_GAMMA]
    out[5], out[6], out[7] = fs[FS_ALPHA_K], fs[FS_BETA_K], fs[FS_MU]
    out[8], out[9], out[10] = x[10], x[11], x[12]


@njit(cache=True)
def _t_jacobian_cross(fs, ac, B2, e2, out3):
    """c3 = (B2 J)^T e2 / |B2 J|^2 with J = dt/d[alpha, beta, mu] (2 x 3, beta column zero)."""
    a = fs[FS_ALPHA_K] - zero_lift_alpha(ac)
    sm, cm = math.sin(fs[FS_MU]), math.cos(fs[FS_MU])
    # M = B2 J = [[B2_0 sm, 0, B2_0 a cm], [B2_1 cm, 0, -B2_1 a sm]]
    m00, m02 = B2[0] * sm, B2[0] * a * cm
    m10, m12 = B2[1] * cm, -B2[1] * a * sm
    # largest eigenvalue of M M^T (2 x 2) = squared spectral norm
    p, q, r = m00 * m00 + m02 * m02, m00 * m10 + m02 * m12, m10 * m10 + m12 * m12
    lam = 0.5 * (p + r) + math.sqrt(0.25 * (p - r) ** 2 + q * q)
    out3[0] = (m00 * e2[0] + m10 * e2[1]) / lam
    out3[1] = 0.0
    out3[2] = (m02 * e2[0] + m12 * e2[1]) / lam


@njit(cache=True)
def controller_init(x, fs, fhat0, cs):
    """Start the observers at the measured state with the model's disturbance estimate fhat0."""
    X = cs[CS_TD1:CS_TD1 + N_LOOP]  # reuse as scratch
    measured_loop_states(fs, x, cs[CS_XHAT:CS_XHAT + N_LOOP])
    for i in range(N_LOOP):
        cs[CS_FHAT + i] = fhat0[i]
        cs[CS_FPREV + i] = fhat0[i]
        cs[CS_TD2 + i] = 0.0
        X[i] = 0.0
    for i in range(3):
        cs[CS_INT + i] = 0.0
    cs[CS_READY] = 0.0  # TDs start on the first command


@njit(cache=True)
def controller_step(x, fs, target_yz, ref_yz, tracking, vk_ref, rho, ac, cp, cs, work, u_out, co):
    """One controller step: measured plant state x, flight state fs, y-z target of the CG,
    ground-speed reference -> commands u_out = [da, de, dr, dT] (before actuators); co logs.

    ref_yz is the drogue-based CG command at every step and tracking (bool) says whether the
    controller follows it (else it holds target_yz, the pre-contact station). The drogue TD
    chain always runs on ref_yz, so that at the start of tracking its velocity, acceleration
    and jerk estimates are already settled (a TD started at the station sees the moving drogue
    as a step and its derivative transient commanded 40 deg of bank at t = 30 s).

    Derivatives of the exogenous commands (drogue y, z and Vk*) always come from Han's TD.
    Derivatives of the inner virtual commands nu1, t*, nu3 come from their TDs (CP_DERIV = 0,
    the paper) or from the model (CP_DERIV = 1): the command is a known function of the loop
    errors, and each error's rate is estimated from its loop's own model, dX/dt ~ F^ + B u,
    so that (dropping the second derivatives of the filtered drogue command and of F^, B)
        dnu1/dt = B1^-1 (d2X1*/dt2 - H1 (dX1^/dt - dX1*/dt))
        dt*/dt  = B2^-1 (d2nu1/dt2 - H2 (dX2^/dt - dnu1/dt) - dc2/dt)
        dnu3/dt = B3^-1 (-H3 (dX3^/dt - dX3*/dt))
    """
    X = work[W_X:W_X + N_LOOP]
    cmd = work[W_CMD:W_CMD + N_LOOP]
    B1, B2 = work[W_B1:W_B1 + 2], work[W_B2:W_B2 + 2]
    B3 = work[W_B3:W_B3 + 9].reshape((3, 3))
    B4 = work[W_B4:W_B4 + 9].reshape((3, 3))
    v3, v3b, tm = work[W_V3:W_V3 + 3], work[W_V3B:W_V3B + 3], work[W_T:W_T + 2]
    e3 = work[W_E3:W_E3 + 3]
    dX3c = work[W_DX3C:W_DX3C + 3]
    measured_loop_states(fs, x, X)
    bvk = loop_matrices(fs, rho, ac, work[W_C:W_C + 9], B1, B2, B3, B4)
    virtual_input(fs, ac, tm)
    # two-step mean of the estimates: nulls the period-2 (Nyquist) chattering of the discrete
    # sign in dFhat/dt, which mu* = atan(t1/t2) would otherwise amplify
    fh = work[W_FH:W_FH + N_LOOP]
    for i in range(N_LOOP):
        fh[i] = 0.5 * (cs[CS_FHAT + i] + cs[CS_FPREV + i])
    td1 = cs[CS_TD1:CS_TD1 + N_LOOP]
    td2 = cs[CS_TD2:CS_TD2 + N_LOOP]
    rr = cp[CP_R:CP_R + N_LOOP]
    H = cp[CP_H:CP_H + N_LOOP]
    h, h0 = cp[CP_TD_H], cp[CP_TD_H0]
    bhosm = cp[CP_MODE] == MODE_BHOSM
    cross = cp[CP_CROSS] != 0.0
    model_d = cp[CP_DERIV] != 0.0
    ff = cp[CP_FF]
    first = cs[CS_READY] == 0.0
    ref = td1 if cp[CP_FILTERED] != 0.0 else cmd
    # ---- exogenous commands (TD) -----------------------------------------------------------
    cmd[0], cmd[1], cmd[2] = vk_ref, ref_yz[0], ref_yz[1]
    if first:
        for i in range(3):
            td1[i] = cmd[i]
            td2[i] = 0.0
            cs[CS_ACC + i] = 0.0
    h0r = cp[CP_TD_H0_REF]
    td_step(td1[0:3], td2[0:3], cmd[0:3], rr[0:3], h, h0r)
    # Higher derivatives of the drogue command. The TD's own acceleration fhan is bang-bang
    # (+-r1) whenever the drogue moves, so it is not fed forward; instead a second TD tracks the
    # velocity estimate td2 (its x2 is d2X1*/dt2) and a third tracks that (its x2 is d3X1*/dt3).
    # The bank command is set by the drogue's lateral acceleration (tan mu ~ a_y / g) and the
    # roll-rate command by its jerk, so without them dnu1/dt and dt*/dt miss the terms that
    # dominate them (the drogue accelerates at up to 2-4 m/s^2 in these scenarios).
    ra1, ra2 = cs[CS_RA1:CS_RA1 + 2], cs[CS_RA2:CS_RA2 + 2]
    rj1, rj2 = cs[CS_RJ1:CS_RJ1 + 2], cs[CS_RJ2:CS_RJ2 + 2]
    order = int(cp[CP_REF_ORDER])
    if first:
        for i in range(2):
            ra1[i] = td2[1 + i]
            ra2[i] = 0.0
            rj1[i] = 0.0
            rj2[i] = 0.0
    racc = work[W_RACC:W_RACC + 2]
    racc[0], racc[1] = cp[CP_R_ACC], cp[CP_R_ACC]
    td_step(ra1, ra2, td2[1:3], racc, h, h0r)
    racc[0], racc[1] = cp[CP_R_JERK], cp[CP_R_JERK]
    td_step(rj1, rj2, ra2, racc, h, h0r)
    acc_y, acc_z = 0.0, 0.0
    jrk_y, jrk_z = 0.0, 0.0
    if order >= 1:
        acc_y, acc_z = ra2[0], ra2[1]
    if order >= 2:
        jrk_y, jrk_z = rj2[0], rj2[1]
    vel_y, vel_z = td2[1], td2[2]
    pos_y, pos_z = td1[1], td1[2]
    if cp[CP_FILTERED] == 0.0:
        pos_y, pos_z = cmd[1], cmd[2]
    if not tracking:  # hold the station: fixed command, no feedforward
        pos_y, pos_z = target_yz[0], target_yz[1]
        vel_y, vel_z, acc_y, acc_z, jrk_y, jrk_z = 0.0, 0.0, 0.0, 0.0, 0.0, 0.0
    # ---- ground speed (26) ------------------------------------------------------------------
    e_vk = X[0] - td1[0]
    u_out[3] = (-fh[0] + td2[0] - H[0] * e_vk) / bvk
    # ---- position loop (14) -----------------------------------------------------------------
    # position error against the filtered (paper) or the raw drogue command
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
    # mu* = atan(t1/t2) is singular (bank swings of +-60 deg on a small t2*)
    t2_clamped = t2 < cp[CP_T2_MIN]
    if t2_clamped:
        t2 = cp[CP_T2_MIN]
    a_bar = math.sqrt(t1 * t1 + t2 * t2)
    if t2 < 0.0:
        a_bar = -a_bar
    mu_c = math.atan(t1 / t2) if t2 != 0.0 else math.copysign(0.5 * math.pi, t1)
    mu_c = min(cp[CP_MU_MAX], max(-cp[CP_MU_MAX], mu_c))
    alpha_c = zero_lift_alpha(ac) + a_bar
    alpha_c = min(cp[CP_ALPHA_MAX], max(-cp[CP_ALPHA_MAX], alpha_c))
    # beta: zero path sideslip (paper) or zero aerodynamic sideslip: beta_k* = beta_k - beta
    beta_c = 0.0
    if cp[CP_COORD] != 0.0:
        beta_c = fs[FS_BETA_K] - fs[FS_BETA]
    cmd[5], cmd[6], cmd[7] = alpha_c, beta_c, mu_c
    if first:
        td1[5], td1[6], td1[7] = cmd[5], cmd[6], cmd[7]
    td_step(td1[5:8], td2[5:8], cmd[5:8], rr[5:8], h, h0)
    if model_d:
        dX2c, dX2g = fh[3] + B2[0] * tm[0], fh[4] + B2[1] * tm[1]  # model rate of X2
        # d2nu1/dt2 ~ -H1 (dX2^/dt - d2X1*/dt2 / B1); dc2/dt = (dX1^/dt - dX1*/dt) / B1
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
        dX3c[1] = 0.0
        dX3c[2] = (t2 * dt1 - t1 * dt2) / a2 if a2 > 0.0 else 0.0
    else:
        for i in range(3):
            dX3c[i] = ff * td2[5 + i]
    # ---- attitude loop (20) -----------------------------------------------------------------
    for i in range(3):
        e3[i] = X[5 + i] - ref[5 + i]
    if cross:
        _t_jacobian_cross(fs, ac, B2, (e2c, e2g), v3)
    else:
        v3[0], v3[1], v3[2] = 0.0, 0.0, 0.0
    for i in range(3):
        co[CO_C3 + i] = v3[i]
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
        solve3(B3, v3b, v3)  # dnu3/dt
    else:
        for i in range(3):
            v3[i] = ff * td2[8 + i]
    # ---- rate loop (23) / FLC (48) ----------------------------------------------------------
    if bhosm:
        # c4 = B3^T e3 / (|B3|_F^2 / 3): |B3|_F ~ sqrt(3) for the near-orthogonal B3
        nb = 0.0
        for i in range(9):
            nb += work[W_B3 + i] ** 2
        nb /= 3.0
        for i in range(3):
            c4 = 0.0
            if cross:
                c4 = (B3[0, i] * e3[0] + B3[1, i] * e3[1] + B3[2, i] * e3[2]) / nb
            s = X[8 + i] - ref[8 + i]
            w4 = cp[CP_B + i] * sig(s, 0.5) + cs[CS_INT + i]
            cs[CS_INT + i] += h * cp[CP_A + i] * sgn(s)
            v3b[i] = -fh[8 + i] + v3[i] - w4 - c4
    else:
        for i in range(3):
            v3b[i] = -fh[8 + i] + v3[i] - H[8 + i] * (X[8 + i] - ref[8 + i])
    solve3(B4, v3b, v3)
    u_out[0], u_out[1], u_out[2] = v3[0], v3[1], v3[2]
    cs[CS_READY] = 1.0
    for i in range(N_LOOP):
        co[CO_CMD + i] = cmd[i]
        co[CO_ERR + i] = X[i] - ref[i]
    co[CO_ERR], co[CO_ERR + 1], co[CO_ERR + 2] = e_vk, e1y, e1z
    co[CO_T], co[CO_T + 1] = tm[0], tm[1]
    co[CO_TSTAR], co[CO_TSTAR + 1] = t1, t2
    for i in range(3):
        co[CO_DX3C + i] = dX3c[i]


@njit(cache=True)
def observer_update(x, fs, u_applied, rho, ac, cp, cs, work):
    """Advance every HOSMO from the previous step to this one (eqs 16, 19, 22, 25, 28).

    Call at step k, before ``controller_step``, with the inputs applied over [k-1, k]. The
    observers' input terms B1 X2, B2 t, B3 X4, B4 Uact and BVk dT are integrated with the
    trapezoid rule over the step (the states in them move within the step: at 20 ms a
    rectangle rule on B2 t injects a term proportional to dt/dt into F2^ that fed a roll limit
    cycle). The observer runs CP_OBS_SUB substeps per controller step on the measurement
    interpolated linearly between the two samples: the discrete sign in dF^/dt chatters by
    1.1 Gamma h per step, so substeps shrink that chatter by their number (at h = 20 ms the
    chatter of F2^, amplified by 1/(alpha - alpha_0) into mu*, was the largest roll disturbance).
    """
    X = work[W_X:W_X + N_LOOP]
    B1, B2 = work[W_B1:W_B1 + 2], work[W_B2:W_B2 + 2]
    B3 = work[W_B3:W_B3 + 9].reshape((3, 3))
    B4 = work[W_B4:W_B4 + 9].reshape((3, 3))
    tm = work[W_T:W_T + 2]
    bu = work[W_BU:W_BU + N_LOOP]
    measured_loop_states(fs, x, X)
    bvk = loop_matrices(fs, rho, ac, work[W_C:W_C + 9], B1, B2, B3, B4)
    virtual_input(fs, ac, tm)
    bu[0] = bvk * u_applied[3]
    bu[1], bu[2] = B1[0] * X[3], B1[1] * X[4]
    bu[3], bu[4] = B2[0] * tm[0], B2[1] * tm[1]
    for i in range(3):
        bu[5 + i] = B3[i, 0] * X[8] + B3[i, 1] * X[9] + B3[i, 2] * X[10]
        bu[8 + i] = B4[i, 0] * u_applied[0] + B4[i, 1] * u_applied[1] + B4[i, 2] * u_applied[2]
    xprev = cs[CS_XPREV:CS_XPREV + N_LOOP]
    buprev = cs[CS_BUPREV:CS_BUPREV + N_LOOP]
    if cs[CS_OBS] != 0.0:
        xi = work[W_XI:W_XI + N_LOOP]
        bui = work[W_BUI:W_BUI + N_LOOP]
        nsub = int(cp[CP_OBS_SUB])
        for i in range(N_LOOP):
            cs[CS_FPREV + i] = cs[CS_FHAT + i]
        for j in range(nsub):
            f0 = j / nsub
            f1 = (j + 0.5) / nsub
            for i in range(N_LOOP):
                xi[i] = xprev[i] + (X[i] - xprev[i]) * f0
                bui[i] = buprev[i] + (bu[i] - buprev[i]) * f1
            hosmo_step_bl(cs[CS_XHAT:CS_XHAT + N_LOOP], cs[CS_FHAT:CS_FHAT + N_LOOP], xi, bui,
                          cp[CP_GAMMA:CP_GAMMA + N_LOOP], cp[CP_OBS_PHI:CP_OBS_PHI + N_LOOP],
                          cp[CP_TD_H] / nsub)
    for i in range(N_LOOP):
        xprev[i] = X[i]
        buprev[i] = bu[i]
    cs[CS_OBS] = 1.0
