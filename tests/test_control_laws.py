"""The control laws of the split controllers, each against an independent computation.

FLC's linear rate loop (eq 48), BHOSM's super-twisting rate loop (eq 23), the super-twisting
observer (eqs 16-28), the step the observers and the super-twisting integral advance with, the
back-stepping cross terms (Lyapunov argument of ``cascade``'s docstring) and the controller
registry. Records are length-1 structured arrays; compiled functions take ``rec[0]``.
"""

from __future__ import annotations

import math
import types

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from numba import from_dtype, njit, typeof
from scipy.linalg import expm

from aardock.control import bhosm, cascade, flc, registry
from aardock.control.hosmo import hosmo_step
from aardock.sensing.measurement import MEASUREMENT

RHO = 0.59  # kg/m3, about the density at the docking altitude (7 km)

# ---- finite-time estimate of the super-twisting algorithm -------------------------------------
# Normalised super-twisting system (L = 1, Levant's gains k1 = 1.5 sqrt(L), k2 = 1.1 L):
#     x1' = -k1 sig(x1)^1/2 + x2,   x2' = -k2 sign(x1) + delta,   |delta| <= C_ST = 0.5 L.
# With zeta = [sig(x1)^1/2, x2] (Moreno & Osorio, IEEE TAC 57(4), 2012),
#     zeta' = (A zeta + B dtil) / |zeta1|,  A = [[-k1/2, 1/2], [-k2, 0]],  B = [0, 1]^T,
# where dtil = |zeta1| delta satisfies dtil^2 <= C_ST^2 zeta1^2. For V = zeta^T P zeta the
# S-procedure with multiplier theta gives, whenever
#     M = [[A^T P + P A + theta C_ST^2 e1 e1^T, P B], [B^T P, -theta]]  is negative definite,
#     dV/dt <= lambda_max(M) |zeta|^2 / |zeta1| <= -q |zeta| <= -q sqrt(V / lambda_max(P)),
# q = -lambda_max(M), so V reaches 0 (x1 = x2 = 0 exactly) before T = 2 sqrt(V0 lambda_max(P)) / q.
# (P, theta) below were found offline by a Nelder-Mead search minimising T for zeta0 = [1, 0.2];
# the test re-checks that they form a certificate. A system with gains 1.5 sqrt(L), 1.1 L and
# |delta| <= 0.5 L maps onto this one by x -> x / L (time unchanged).
ST_K1, ST_K2, C_ST = 1.5, 1.1, 0.5
ST_P = np.array([[1.0, -0.34], [-0.34, 0.59]])
ST_THETA = 2.13


def st_settling_bound(zeta0: np.ndarray) -> float:
    """Upper bound of the super-twisting settling time from zeta0 (normalised, see above)."""
    A = np.array([[-ST_K1 / 2.0, 0.5], [-ST_K2, 0.0]])
    B = np.array([[0.0], [1.0]])
    e1 = np.array([[1.0], [0.0]])
    P = ST_P
    M = np.block([[A.T @ P + P @ A + ST_THETA * C_ST**2 * (e1 @ e1.T), P @ B],
                  [B.T @ P, -np.array([[ST_THETA]])]])
    lam_p = np.linalg.eigvalsh(P)
    lam_m = np.linalg.eigvalsh(M)
    assert lam_p.min() > 0.0 and lam_m.max() < 0.0, "not a Lyapunov certificate"
    return 2.0 * math.sqrt(float(zeta0 @ P @ zeta0) * lam_p.max()) / -lam_m.max()


def settle_time(t: np.ndarray, err: np.ndarray, bound: float) -> float:
    """First time after which |err| stays below bound (inf if it never settles)."""
    above = np.nonzero(np.abs(err) >= bound)[0]
    if above.size == 0:
        return float(t[0])
    if above[-1] == t.size - 1:
        return math.inf
    return float(t[above[-1] + 1])


def test_super_twisting_certificate_is_valid():
    """The (P, theta) pair used for the finite-time estimates really is a certificate."""
    T = st_settling_bound(np.array([1.0, 0.2]))
    assert 5.0 < T < 20.0  # 13.0 s for zeta0 = [1, 0.2]


# ---- 1. FLC rate loop (eq 48) -------------------------------------------------------------
B4_TEST = np.array([[2.0, 0.3, -0.1], [0.1, -1.5, 0.2], [0.4, 0.05, 3.0]])
H4_TEST = np.array([8.0, 5.0, 3.0])


def _flc_records(filtered=1.0):
    p = np.zeros(1, flc.PARAMS)
    s = np.zeros(1, cascade.CASCADE_STATE)
    p[0]["H"][8:11] = H4_TEST
    p[0]["filtered_errors"] = filtered
    s[0]["B4"] = B4_TEST
    return p, s


def test_flc_rate_law_is_eq48_on_a_known_affine_loop():
    """u = B4^-1 (-F4^ + dnu3/dt - H4 (X4 - nu3)) exactly, and on dX4/dt = F4 + B4 u with the
    true F4 = F4^ the rate error decays as exp(-H4 t) per axis."""
    p, s = _flc_records()
    r = s[0]
    F4 = np.array([0.7, -1.2, 0.4])
    dnu3 = np.array([0.05, -0.02, 0.1])
    X4 = np.array([0.1, -0.05, 0.02])
    nu3 = np.array([-0.03, 0.04, 0.0])
    r["fh"][8:11], r["nu3_rate"], r["X"][8:11], r["td1"][8:11] = F4, dnu3, X4, nu3
    r["cmd"][8:11] = [9.0, 9.0, 9.0]  # raw command: must be ignored with filtered errors
    u = np.zeros(4)
    flc.rate_law(p[0], r, u)
    expected = np.linalg.solve(B4_TEST, -F4 + dnu3 - H4_TEST * (X4 - nu3))
    np.testing.assert_allclose(u[:3], expected, rtol=1e-12, atol=1e-12)
    assert u[3] == 0.0  # the throttle is not the rate loop's

    # unfiltered errors use the raw command s.cmd
    p[0]["filtered_errors"] = 0.0
    flc.rate_law(p[0], r, u)
    expected = np.linalg.solve(B4_TEST, -F4 + dnu3 - H4_TEST * (X4 - r["cmd"][8:11]))
    np.testing.assert_allclose(u[:3], expected, rtol=1e-12, atol=1e-12)
    p[0]["filtered_errors"] = 1.0

    # closed loop, RK4 with the law evaluated at every stage; nu3(t) = nu3_0 + dnu3 t
    def rhs(t, x):
        r["X"][8:11] = x
        r["td1"][8:11] = nu3 + dnu3 * t
        flc.rate_law(p[0], r, u)
        return F4 + B4_TEST @ u[:3]

    dt, n = 1e-3, 500
    x, t = X4.copy(), 0.0
    e0 = X4 - nu3
    worst = 0.0
    for _ in range(n):
        k1 = rhs(t, x)
        k2 = rhs(t + dt / 2, x + dt / 2 * k1)
        k3 = rhs(t + dt / 2, x + dt / 2 * k2)
        k4 = rhs(t + dt, x + dt * k3)
        x = x + dt / 6 * (k1 + 2 * k2 + 2 * k3 + k4)
        t += dt
        e = x - (nu3 + dnu3 * t)
        worst = max(worst, float(np.max(np.abs(e - e0 * np.exp(-H4_TEST * t)))))
    assert worst < 1e-10  # RK4 truncation at H4 dt = 8e-3: 1.6e-12 measured
    e_end = x - (nu3 + dnu3 * t)
    np.testing.assert_allclose(e_end, e0 * np.exp(-H4_TEST * t), rtol=1e-9)
    assert np.all(np.abs(e_end) < np.abs(e0) * 0.25)  # it really decayed (t = 0.5 s)


# ---- 2. BHOSM super-twisting rate loop (eq 23) ------------------------------------------------
def disturbance(t):
    """True F4 unknown to the law; |dd/dt| <= 0.5 = 0.5 L per axis."""
    return np.array([0.2 + 0.5 * math.sin(t), -0.3 + 0.25 * math.cos(2.0 * t), 0.4 * math.sin(0.5 * t)])


def test_bhosm_rate_law_super_twisting_converges_in_finite_time():
    """B4 = I, F4^ = 0, dnu3/dt = 0, no cross term: u = -w4, so the rate error obeys
    de/dt = d(t) - b sig(e)^1/2 - z with z' = a sign(e): a perturbed super-twisting system in
    (e, d - z). With L = 1 (a = 1.1, b = 1.5) and |dd/dt| <= 0.5 L, |e| falls from 1 below
    1e-3 (dt = 1e-3) before the Lyapunov bound, and stays; z tracks d(t) to O(a dt)."""
    L = 1.0
    dt = 1e-3
    p = np.zeros(1, bhosm.PARAMS)
    s = np.zeros(1, cascade.CASCADE_STATE)
    p[0]["st_a"] = 1.1 * L
    p[0]["st_b"] = 1.5 * math.sqrt(L)
    p[0]["dt_s"] = dt
    p[0]["td_h_s"] = 0.04  # must not matter
    p[0]["filtered_errors"] = 1.0
    r = s[0]
    r["B4"] = np.eye(3)
    ref = np.array([0.01, -0.02, 0.03])
    r["td1"][8:11] = ref
    e0 = np.array([1.0, -1.0, 1.0])
    x = ref + e0
    u = np.zeros(4)

    # first call: w4 = b sig(e)^1/2 + 0 (integral not yet advanced)
    r["X"][8:11] = x
    bhosm.rate_law(p[0], r, False, u)
    np.testing.assert_allclose(u[:3], -1.5 * np.sign(e0) * np.sqrt(np.abs(e0)), rtol=1e-14)
    r["st_int"] = 0.0

    zeta0 = [np.array([math.copysign(math.sqrt(abs(e0[i]) / L), e0[i]), disturbance(0.0)[i] / L])
             for i in range(3)]
    T_bound = [st_settling_bound(z) for z in zeta0]
    t_end = max(T_bound) + 3.0
    n = int(round(t_end / dt))
    t = np.arange(n + 1) * dt
    E = np.zeros((n + 1, 3))
    Z = np.zeros((n + 1, 3))
    D = np.zeros((n + 1, 3))
    E[0], D[0] = e0, disturbance(0.0)
    for k in range(n):
        r["X"][8:11] = x
        bhosm.rate_law(p[0], r, False, u)
        x = x + dt * (disturbance(t[k]) + u[:3])  # plant dX4/dt = F4 + B4 u, forward Euler
        E[k + 1], Z[k + 1], D[k + 1] = x - ref, r["st_int"], disturbance(t[k + 1])
    for i in range(3):
        T_settle = settle_time(t, E[:, i], 1e-3)
        # measured 1.36, 1.39, 1.55 s against bounds of 13.0, 13.6, 13.8 s
        assert T_settle < T_bound[i], (i, T_settle, T_bound[i])
        after = t >= T_bound[i]
        # discrete super-twisting accuracy: |e| = O(dt^2), |z - d| = O(dt)
        assert np.max(np.abs(E[after, i])) < 10 * L * dt**2  # measured ~3e-6
        assert np.max(np.abs(Z[after, i] - D[after, i])) < 5 * 1.1 * L * dt  # measured ~3e-3


# ---- 3. super-twisting observer -------------------------------------------------------------
def _run_observer(gamma, dt, t_end, x0):
    """x' = F(t) + b u(t), F = 0.5 + sin t, b u held over each step (zero-order hold), the plant
    integrated exactly; returns t, Fhat - F, Xhat - x."""
    n = int(round(t_end / dt))
    t = np.arange(n + 1) * dt
    x, xhat, fhat = np.array([x0]), np.zeros(1), np.zeros(1)
    g, bu = np.array([gamma]), np.zeros(1)
    f_err = np.zeros(n + 1)
    x_err = np.zeros(n + 1)
    f_err[0], x_err[0] = -0.5, -x0
    for k in range(n):
        bu[0] = 0.8 * math.cos(2.0 * t[k])
        hosmo_step(xhat, fhat, x, bu, g, dt)
        x[0] += 0.5 * dt - (math.cos(t[k + 1]) - math.cos(t[k])) + dt * bu[0]
        f_err[k + 1] = fhat[0] - (0.5 + math.sin(t[k + 1]))
        x_err[k + 1] = xhat[0] - x[0]
    return t, f_err, x_err


@pytest.mark.parametrize("dt", [1e-3, 4e-3])
def test_super_twisting_observer_converges_in_finite_time_on_a_double_integrator(dt):
    """Observer errors (x - xhat, F - fhat) / Gamma form the normalised super-twisting system
    with |delta| = |dF/dt| / Gamma <= 0.5 for Gamma = 2; after the Lyapunov settling bound
    |fhat - F| <= 4 (1.1 Gamma dt) and |xhat - x| <= 5 Gamma dt^2 (Levant: O(dt), O(dt^2))."""
    gamma, x0 = 2.0, 1.0
    zeta0 = np.array([math.sqrt(x0 / gamma), 0.5 / gamma])
    T_bound = st_settling_bound(zeta0)
    t, f_err, x_err = _run_observer(gamma, dt, T_bound + 5.0, x0)
    after = t >= T_bound
    tol = 4.0 * 1.1 * gamma * dt
    assert np.max(np.abs(f_err[after])) < tol  # measured 2.6 (1.1 Gamma dt) at both steps
    assert np.max(np.abs(x_err[after])) < 5.0 * gamma * dt**2  # measured 2.9, 2.6 (Gamma dt^2)
    assert settle_time(t, f_err, tol) < T_bound  # measured 1.06 s, 1.05 s vs bound 8.9 s
    assert abs(f_err[0]) == 0.5  # it really started wrong


# ---- 4. the observers' and the super-twisting integral's step ---------------------------------
def _level_flight_state(ac, s, vk=200.0):
    """Level, wings-level flight at alpha_k = alpha_0 (virtual input t = 0), chi = gamma = 0."""
    alpha0 = -ac.cL0 / ac.cLa
    fs = s["fs"]
    for name in fs.dtype.names:
        fs[name] = 0.0
    fs["Vk"], fs["airspeed"] = vk, vk
    fs["alpha_k"] = alpha0
    s["xm"][:] = 0.0
    s["xm"][6] = 1.0
    return alpha0


RAMP_IDX = np.array([0, 1, 2, 8, 9, 10])  # Vk, y, z, p, q, r: loops with no input term here
RAMP_SLOPE = np.array([0.5, 3.0, -2.0, 0.05, -0.02, 0.03])  # their true F = dX/dt
RAMP_X0 = np.array([200.0, 1.0, -7000.0, 0.01, 0.0, -0.01])


def _ramp_observer(ac, substeps, sample_dt, dt_s, td_h_s, n=400):
    """Feed cascade.observer_update n + 1 samples, sample_dt apart, of loop states ramping at
    RAMP_SLOPE with u = 0 in level flight at t = 0; returns (fhat history, Gamma, B3)."""
    p = np.zeros(1, flc.PARAMS)
    s = np.zeros(1, cascade.CASCADE_STATE)
    r = s[0]
    alpha0 = _level_flight_state(ac, r)
    ca, sa = math.cos(alpha0), math.sin(alpha0)
    B3 = np.array([[0.0, 1.0, 0.0], [sa, 0.0, -ca], [ca, 0.0, sa]])  # eq 4 at beta_k = 0
    gam = np.zeros(11)
    gam[RAMP_IDX] = 4.0 * np.abs(RAMP_SLOPE)
    gam[5:8] = 4.0 * np.abs(B3 @ RAMP_SLOPE[3:]) + 1e-3  # F3 = -B3 X4(t) ramps
    p[0]["Gamma"] = gam
    p[0]["dt_s"], p[0]["td_h_s"] = dt_s, td_h_s
    p[0]["observer_substeps"] = substeps
    p[0]["observer_phi"] = 0.0
    u = np.zeros(4)

    def set_sample(k):
        xk = RAMP_X0 + RAMP_SLOPE * k * sample_dt
        r["fs"]["Vk"] = r["fs"]["airspeed"] = xk[0]
        r["xm"][1], r["xm"][2] = xk[1], xk[2]
        r["xm"][10:13] = xk[3:]
        return xk

    set_sample(0)
    cascade.measured_loop_states(r["fs"], r["xm"], r["xhat"])  # observers start at the measurement
    fh = np.zeros((n + 1, 11))
    for k in range(n + 1):
        xk = set_sample(k)
        cascade.observer_update(p[0], r, u, RHO, ac)
        fh[k] = r["fhat"]
        # the input terms the observer used are the ones assumed here
        np.testing.assert_allclose(r["bu"][[0, 1, 2, 3, 4, 8, 9, 10]], 0.0, atol=1e-12)
        np.testing.assert_allclose(r["bu"][5:8], B3 @ xk[3:], atol=1e-12)
    return fh, gam, B3


@pytest.mark.parametrize("substeps", [1, 4])
def test_observer_integrates_with_the_controller_step_not_the_td_step(ac, substeps):
    """observer_update on samples dt_s = 0.02 apart (td_h_s = 0.04) of loop states ramping at
    rates F with no input (u = 0, chi = gamma = 0, t = 0: the B terms of Vk, y, z, p, q, r
    vanish; those of alpha_k, beta_k, mu are B3 X4, computed here from eq 4). Every fhat
    converges to its loop's true F = dX/dt - B u, to within the discrete sign's chatter
    c = 1.1 Gamma dt / substeps. An observer integrating with 2 dt_s (the old bug: td_h_s)
    converges to F / 2 instead, shown by handing it dt_s = 0.04 on the same samples."""
    dt, h, n = 0.02, 0.04, 400  # 8 s
    fh, gam, B3 = _ramp_observer(ac, substeps, dt, dt, h, n)
    last = fh[-50:]  # the last second: mean over the sign chatter, and its extent
    for i, F in zip(RAMP_IDX, RAMP_SLOPE, strict=True):
        c = 1.1 * gam[i] * dt / substeps
        assert c < 0.1 * abs(F)
        assert abs(last[:, i].mean() - F) < 0.5 * c, (i, last[:, i].mean(), F)  # measured 0.38 c, 0.23 c
        assert np.max(np.abs(last[:, i] - F)) < 2.0 * c  # measured 1.4 c, 1.5 c
    # attitude loops: X3 constant, so F3 = -B3 X4(t), a ramp, estimated at the sample times
    tk = np.arange(n - 49, n + 1) * dt
    F3 = -(B3 @ (RAMP_X0[3:, None] + RAMP_SLOPE[3:, None] * tk[None, :])).T
    for j in range(3):
        c = 1.1 * gam[5 + j] * dt / substeps
        assert np.max(np.abs(last[:, 5 + j] - F3[:, j])) < 3.0 * c, j  # measured 1.9 c - 2.0 c

    # the same samples, integrated with twice the sample step: fhat -> F / 2
    fh2, _, _ = _ramp_observer(ac, substeps, dt, 2.0 * dt, h, n)
    half = fh2[-50:, RAMP_IDX].mean(axis=0)
    np.testing.assert_allclose(half, RAMP_SLOPE / 2.0, rtol=0.1)


def test_super_twisting_integral_advances_with_the_controller_step():
    """One bhosm.rate_law call adds dt_s a sign(e4) to st_int (not td_h_s a sign(e4)) and uses
    the integral from before the call in w4 (forward Euler)."""
    p = np.zeros(1, bhosm.PARAMS)
    s = np.zeros(1, cascade.CASCADE_STATE)
    r = s[0]
    p[0]["dt_s"], p[0]["td_h_s"] = 0.02, 0.04
    p[0]["st_a"] = [1.1, 2.2, 3.3]
    p[0]["st_b"] = [1.5, 1.5, 1.5]
    p[0]["filtered_errors"] = 1.0
    r["B4"] = np.eye(3)
    r["td1"][8:11] = [0.1, 0.2, 0.3]
    r["X"][8:11] = [0.5, -0.1, 0.3]  # e4 = [+0.4, -0.3, 0]
    r["st_int"] = [0.01, -0.02, 0.03]
    u = np.zeros(4)
    bhosm.rate_law(p[0], r, False, u)
    np.testing.assert_allclose(r["st_int"], [0.01 + 0.02 * 1.1, -0.02 - 0.02 * 2.2, 0.03], rtol=0, atol=1e-15)
    e4 = np.array([0.4, -0.3, 0.0])
    w4 = 1.5 * np.sign(e4) * np.sqrt(np.abs(e4)) + np.array([0.01, -0.02, 0.03])
    np.testing.assert_allclose(u[:3], -w4, rtol=1e-12, atol=1e-15)


# ---- 5. back-stepping cross terms --------------------------------------------------------------
VK = 200.0  # m/s: B1 = Vk (lateral channel)


def two_loop_matrix(H1, H2, B1, cross):
    """Closed-loop error dynamics of the two-loop scalar cascade (see the test below)."""
    return np.array([[-H1, B1], [-(1.0 / B1 if cross else 0.0), -H2]])


@settings(max_examples=60, deadline=None)
@given(e1=st.floats(-50.0, 50.0), e2=st.floats(-0.2, 0.2), H1=st.floats(0.05, 5.0), H2=st.floats(0.05, 10.0))
def test_backstepping_cross_terms_make_the_lyapunov_function_decrease(e1, e2, H1, H2):
    """Two loops (y -> chi), exact disturbance cancellation:

        y'   = F1 + B1 chi,             B1 = Vk
        chi' = F2 + B2 t
        nu1  = B1^-1 (-F1 + dy*/dt - H1 e1),            e1 = y - y*,  e2 = chi - nu1
        t    = B2^-1 (-F2 + dnu1/dt - H2 e2 - c2),      c2 = B1^T e1 / |B1|^2 = e1 / B1
    give
        e1' = F1 + B1 (e2 + nu1) - dy*/dt = -H1 e1 + B1 e2
        e2' = F2 + B2 t - dnu1/dt          = -H2 e2 - e1 / B1.
    With V = w1/2 e1^2 + w2/2 e2^2, w2 = w1 B1^2:
        V' = -H1 w1 e1^2 + w1 B1 e1 e2 - H2 w2 e2^2 - w1 B1^2 e1 e2 / B1 = -H1 w1 e1^2 - H2 w2 e2^2,
    negative for any gains H1, H2 > 0. Without c2, V' = -H1 w1 e1^2 - H2 w2 e2^2 + w1 B1 e1 e2,
    which in (e1, B1 e2) is indefinite when 4 H1 H2 < 1; at e2 = e1 / (2 H2 B1) it equals
    w1 e1^2 (1 / (4 H2) - H1)."""
    w1 = 1.0
    w2 = w1 * VK**2

    def V(e):
        return 0.5 * w1 * e[0] ** 2 + 0.5 * w2 * e[1] ** 2

    e = np.array([e1, e2])
    A = two_loop_matrix(H1, H2, VK, cross=True)
    de = A @ e
    dV = w1 * e[0] * de[0] + w2 * e[1] * de[1]
    expected = -H1 * w1 * e1**2 - H2 * w2 * e2**2
    assert dV == pytest.approx(expected, rel=1e-9, abs=1e-9 * (1.0 + abs(w1 * VK * e1 * e2)))
    # V decreases monotonically along the exact solution e(t) = expm(A t) e0
    step = expm(A * 0.1)
    Vs = [V(e)]
    x = e
    for _ in range(50):  # t = 0 .. 5 s
        x = step @ x
        Vs.append(V(x))
    assert np.all(np.diff(Vs) <= 1e-9 * Vs[0] + 1e-300)

    # without the cross term, V' > 0 for some errors whenever 4 H1 H2 < 1
    A0 = two_loop_matrix(H1, H2, VK, cross=False)
    e_bad = np.array([1.0, 1.0 / (2.0 * H2 * VK)])
    de0 = A0 @ e_bad
    dV0 = w1 * e_bad[0] * de0[0] + w2 * e_bad[1] * de0[1]
    assert dV0 == pytest.approx(w1 * (1.0 / (4.0 * H2) - H1), rel=1e-9, abs=1e-12)
    if 4.0 * H1 * H2 < 1.0 - 1e-9:  # (at 4 H1 H2 = 1 - 2e-16, dV0 ~ 1e-15 rounds to 0)
        assert dV0 > 0.0


def test_without_cross_terms_the_lyapunov_function_can_increase():
    """Gains with 4 H1 H2 < 1 (H1 = H2 = 0.3): from e = [1, 1 / (2 H2 Vk)], V rises at first
    without c2 and falls with it. The weight matters too: at Table 1 gains (H1 = 1, H2 = 2,
    4 H1 H2 = 8) the weighted V falls even without c2, but the unweighted V (w2 = w1) with the
    scaled c2 = e1 / B1 rises (V' = -H1 e1^2 - H2 e2^2 + (B1 - 1/B1) e1 e2), whereas the paper's
    c2 = B1^T e1 is its matching cross term."""
    H1, H2 = 0.3, 0.3
    w1, w2 = 1.0, VK**2
    e0 = np.array([1.0, 1.0 / (2.0 * H2 * VK)])
    ts = np.linspace(0.0, 0.5, 11)
    for cross, rising in ((False, True), (True, False)):
        A = two_loop_matrix(H1, H2, VK, cross)
        Vs = np.array([0.5 * w1 * x[0] ** 2 + 0.5 * w2 * x[1] ** 2 for x in (expm(A * t) @ e0 for t in ts)])
        assert bool(Vs[1] > Vs[0]) is rising, (cross, Vs[:3])

    H1, H2 = 1.0, 2.0
    e_w = np.array([1.0, 1.0 / (2.0 * H2 * VK)])  # worst case of the weighted V without c2
    e_u = np.array([1.0, 0.05])  # 1 m, 3 deg
    for A, w2, e, rising in ((two_loop_matrix(H1, H2, VK, cross=False), VK**2, e_w, False),
                             (two_loop_matrix(H1, H2, VK, cross=True), 1.0, e_u, True),
                             (np.array([[-H1, VK], [-VK, -H2]]), 1.0, e_u, False)):  # paper: c2 = B1 e1
        de = A @ e
        dV = w1 * e[0] * de[0] + w2 * e[1] * de[1]
        assert bool(dV > 0.0) is rising, (A, w2, dV)


def _outer_loop_records(ac, params=bhosm.PARAMS):
    p = np.zeros(1, params)
    s = np.zeros(1, cascade.CASCADE_STATE)
    q = p[0]
    q["H"] = [1.2, 1.0, 1.0, 2.0, 2.0, 3.0, 3.0, 3.0, 8.0, 8.0, 8.0]
    q["r"] = [5.0, 1.0, 1.0, 4.0, 4.0, 10.0, 10.0, 10.0, 20.0, 20.0, 20.0]
    q["dt_s"] = q["td_h_s"] = 0.02
    q["td_h0_s"] = q["td_h0_ref_s"] = 0.06
    q["mu_max_rad"], q["alpha_max_rad"] = math.radians(60.0), math.radians(15.0)
    q["filtered_errors"], q["feedforward"] = 1.0, 1.0
    q["r_acc"], q["r_jerk"] = 1.0, 1.0
    q["t2_min_rad"] = -1e9
    r = s[0]
    fs = r["fs"]
    fs["Vk"] = fs["airspeed"] = VK
    fs["alpha_k"] = 0.04
    fs["mu"] = 0.1
    fs["gamma"] = 0.01
    fs["chi"] = 0.02
    r["xm"][6] = 1.0
    r["xm"][1], r["xm"][2] = 3.0, -7001.5  # y, z
    r["yz_ref"] = [2.5, -7000.0]  # e1 = [0.5, -1.5]
    r["yz_target"] = r["yz_ref"]
    r["fhat"] = r["fprev"] = np.linspace(-0.01, 0.01, 11)
    return p, s


def test_outer_loops_cross_terms_are_the_weighted_lyapunov_cross_terms(ac):
    """cascade.outer_loops with and without cross terms on the same state: the change of the
    virtual input is t_cross - t_plain = -B2^-1 c2 with c2 = B1^T e1 / |B1|^2 (B1 = diag(Vk, -Vk)),
    and the attitude cross term is c3 = (B2 J)^T e2 / |B2 J|_2^2 with J = dt/d(alpha_k, beta_k, mu)
    (here by finite differences of t = (alpha_k - alpha_0) [sin mu, cos mu])."""
    p, s = _outer_loop_records(ac)
    outs = {}
    for cross in (False, True):
        sc = s.copy()
        out = np.zeros(1, cascade.CASCADE_OUTPUT)
        u = np.zeros(4)
        cascade.outer_loops(p[0], sc[0], True, VK, RHO, ac, cross, u, out[0])
        outs[cross] = (out[0], sc[0])
    o0, s0 = outs[False]
    o1, s1 = outs[True]
    np.testing.assert_array_equal([o0["cross_alpha_k"], o0["cross_beta_k"], o0["cross_mu"]], 0.0)
    # independent B1, B2 (affine.py docstring)
    gam = s["fs"][0]["gamma"]
    B1 = np.array([VK, -VK])
    k2 = 0.5 * RHO * VK**2 * ac.wing_area_m2 * ac.cLa / (ac.mass_kg * VK)
    B2 = np.array([k2 / math.cos(gam), k2])
    np.testing.assert_allclose(s1["B1"], B1, rtol=1e-14)
    np.testing.assert_allclose(s1["B2"], B2, rtol=1e-12)
    e1 = np.array([o1["err_y"], o1["err_z"]])
    np.testing.assert_allclose(e1, [0.5, -1.5], atol=1e-9)
    c2 = B1 * e1 / B1**2
    dt_ = np.array([o1["t1_cmd"] - o0["t1_cmd"], o1["t2_cmd"] - o0["t2_cmd"]])
    np.testing.assert_allclose(dt_, -c2 / B2, rtol=1e-9)
    # c3 against the numerical Jacobian of the virtual input
    alpha0 = -ac.cL0 / ac.cLa
    ak, mu = s["fs"][0]["alpha_k"], s["fs"][0]["mu"]

    def t_of(a, b, m):
        return np.array([(a - alpha0) * math.sin(m), (a - alpha0) * math.cos(m)])

    eps = 1e-7
    J = np.column_stack([(t_of(ak + eps, 0, mu) - t_of(ak - eps, 0, mu)) / (2 * eps), np.zeros(2),
                         (t_of(ak, 0, mu + eps) - t_of(ak, 0, mu - eps)) / (2 * eps)])
    BJ = np.diag(B2) @ J
    e2 = np.array([o1["err_chi"], o1["err_gamma"]])
    c3 = BJ.T @ e2 / np.linalg.norm(BJ, 2) ** 2
    np.testing.assert_allclose([o1["cross_alpha_k"], o1["cross_beta_k"], o1["cross_mu"]], c3,
                               rtol=1e-6, atol=1e-12)
    assert np.linalg.norm(c3) > 0.0
    assert ac.chord_m > 0.0  # the aircraft record is the real one


# ---- 6. registry ----------------------------------------------------------------------------
def _measurement(vk=200.0, alpha=0.04):
    """Level flight at pitch = alpha, wings level, heading north, at 7 km."""
    m = np.zeros(1, MEASUREMENT)
    r = m[0]
    r["position_ned"] = [0.0, 0.0, -7000.0]
    r["velocity_body"] = [vk * math.cos(alpha), 0.0, vk * math.sin(alpha)]
    r["attitude_quat"] = [math.cos(alpha / 2), 0.0, math.sin(alpha / 2), 0.0]
    r["airspeed_mps"], r["alpha_rad"] = vk, alpha
    r["drogue_rel_ned"] = [30.0, 0.2, -0.1]
    return m


# The direct calls go through njit wrappers too: calling bhosm/flc.init or .step from Python
# segfaults when the on-disk cache entry was written by the registry's overload (see the report
# on registry.py: both compile the same py_func under the same cache key).
@njit
def _dispatch(p, s, meas, u0, u_applied, station_yz, rho, g, ac, u_out, out):
    registry.controller_init(p, s, meas, u0, rho, g, ac)
    registry.controller_step(p, s, meas, u_applied, True, station_yz, 200.0, rho, ac, u_out, out)


@njit
def _direct_bhosm(p, s, meas, u0, u_applied, station_yz, rho, g, ac, u_out, out):
    bhosm.init(p, s, meas, u0, rho, g, ac)
    bhosm.step(p, s, meas, u_applied, True, station_yz, 200.0, rho, ac, u_out, out)


@njit
def _direct_flc(p, s, meas, u0, u_applied, station_yz, rho, g, ac, u_out, out):
    flc.init(p, s, meas, u0, rho, g, ac)
    flc.step(p, s, meas, u_applied, True, station_yz, 200.0, rho, ac, u_out, out)


@pytest.mark.parametrize("name", ["bhosm", "flc"])
def test_registry_dispatches_to_each_shipped_controller(ac, name):
    """names() lists the shipped controllers; the compiled dispatch picks, by the PARAMS dtype,
    the controller's own init/step: same outputs as calling the module's functions directly."""
    shipped = {"adrc", "bhosm", "flc", "lqr"}
    assert set(registry.names()[:4]) == shipped  # shipped first
    mod = {"bhosm": bhosm, "flc": flc}[name]
    spec = registry.get(name)
    assert spec.shipped and spec.step is mod.step and spec.init is mod.init and spec.params == mod.PARAMS
    assert registry.get(mod) is spec
    assert registry._resolve(from_dtype(mod.PARAMS), "step") is mod.step
    assert registry._resolve(typeof(np.zeros(1, mod.PARAMS)), "init") is mod.init

    p = _outer_loop_records(ac, mod.PARAMS)[0]
    if name == "bhosm":
        p[0]["st_a"], p[0]["st_b"], p[0]["cross_terms"] = 1.1, 1.5, 1.0
    p[0]["Gamma"] = 0.1
    p[0]["observer_substeps"] = 1
    meas = _measurement()
    u0 = np.array([0.0, -0.02, 0.0, 0.4])
    u_applied = np.array([0.001, -0.021, 0.002, 0.41])
    station = np.array([0.0, 0.0])
    results = []
    for direct in (True, False):
        s = np.zeros(1, mod.STATE)
        out = np.zeros(1, mod.OUTPUT)
        u = np.zeros(4)
        m = meas.copy()
        run = ({"bhosm": _direct_bhosm, "flc": _direct_flc}[name]) if direct else _dispatch
        run(p[0], s[0], m[0], u0, u_applied, station, RHO, 9.80665, ac, u, out[0])
        results.append((u, out, s))
    (u_d, out_d, s_d), (u_r, out_r, s_r) = results
    assert np.all(np.isfinite(u_d)) and np.any(u_d != 0.0)
    np.testing.assert_array_equal(u_r, u_d)
    assert out_r.tobytes() == out_d.tobytes()
    assert s_r.tobytes() == s_d.tobytes()


def test_registry_refuses_duplicate_params_dtype_and_missing_members():
    """register raises ValueError naming the problem, and leaves the registry unchanged."""
    before = registry.names()

    def fake(name, **over):
        members = dict(NAME=name, PARAMS=np.dtype([("only_mine", "f8")]), STATE=flc.STATE, OUTPUT=flc.OUTPUT,
                       build_params=lambda scn: None, init=flc.init, step=flc.step)
        members.update(over)
        return types.SimpleNamespace(**{k: v for k, v in members.items() if v is not None})

    attempts = [
        (fake("no_step_ctrl", step=None), r"lacks step"),
        (fake("no_members_ctrl", step=None, init=None, OUTPUT=None), r"lacks OUTPUT, init, step"),
        (fake("plain_step_ctrl", step=lambda *a: None), r"step must be a numba @njit function"),
        (fake("plain_init_ctrl", init=flc.init.py_func), r"init must be a numba @njit function"),
        (fake("dup_params_ctrl", PARAMS=flc.PARAMS), r"PARAMS dtype equals 'flc'"),
        (fake("dup_params_copy_ctrl", PARAMS=np.dtype(flc.PARAMS.descr)), r"PARAMS dtype equals 'flc'"),
        (fake("flc"), r"'flc' is already registered"),
        (fake("not an identifier"), r"must be an identifier"),
    ]
    try:
        for obj, message in attempts:
            with pytest.raises(ValueError, match=message):
                registry.register(obj)
            assert registry.names() == before
    finally:
        for n in set(registry.names()) - set(before):
            registry.unregister(n)
    assert registry.names() == before
    # shipped controllers cannot be unregistered
    registry.unregister("flc")
    assert registry.names() == before
