"""The LQR docking controller (``control.lqr``): its design (linearisation, discretisation with
delay, Riccati gain), its compiled law, a still-air docking run and its scenario section."""

from __future__ import annotations

import math

import numpy as np
import pytest
from numba import njit
from scipy.integrate import solve_ivp

from aardock.control import lqr, registry
from aardock.io.results import metrics_of
from aardock.io.scenario import load_scenario
from aardock.receiver.aircraft import max_thrust
from aardock.receiver.frames import dcm_body_to_ned, quat_from_euler
from aardock.sensing.measurement import MEASUREMENT
from aardock.sim import simulate


@pytest.fixture(scope="module")
def light():
    return load_scenario("case1-light")


@pytest.fixture(scope="module")
def design_light(light):
    return lqr.design(light)


def _riccati_by_value_iteration(A, B, Q, R, tol=1e-11, max_iter=500_000):
    """P of the discrete LQR by iterating the Riccati difference equation from P = 0 (the
    finite-horizon costs, which converge to the stationary solution; Bertsekas, Dynamic
    Programming and Optimal Control, vol. 1, ch. 4, linear-quadratic problems), and its gain K."""
    P = np.zeros_like(Q)
    for _ in range(max_iter):
        G = np.linalg.solve(R + B.T @ P @ B, B.T @ P @ A)
        P_new = Q + A.T @ P @ (A - B @ G)
        P_new = 0.5 * (P_new + P_new.T)
        if np.max(np.abs(P_new - P)) <= tol * np.max(np.abs(P_new)):
            P = P_new
            break
        P = P_new
    else:
        raise AssertionError("value iteration did not converge")
    return P, np.linalg.solve(R + B.T @ P @ B, B.T @ P @ A)


# ---- 1. the design: stable, and K is the Riccati gain ---------------------------------------
@pytest.mark.parametrize("name", ["case1-light", "case1-light-real"])
def test_closed_loop_is_stable_and_gain_solves_the_riccati_equation(name):
    """All |eig(Aa - Ba K)| < 1, and K equals the gain of the Riccati difference equation
    iterated to convergence (independent of scipy's DARE solver). The realistic scenario (50 Hz,
    one frame of delay) has the four past commands as extra states."""
    scn = load_scenario(name)
    d = lqr.design(scn)
    assert d.n_delay == (1 if name.endswith("-real") else 0)
    assert d.K.shape == (4, lqr.N_X + lqr.N_I + 4 * d.n_delay)
    assert d.dt_s == scn.control_dt_s
    rho = np.max(np.abs(np.linalg.eigvals(d.Aa - d.Ba @ d.K)))
    assert rho < 1.0
    # the open loop is not stable (integrators, heading, lateral position)
    assert np.max(np.abs(np.linalg.eigvals(d.Aa))) >= 1.0 - 1e-12
    P, K = _riccati_by_value_iteration(d.Aa, d.Ba, d.Q, d.R)
    np.testing.assert_allclose(d.K, K, rtol=1e-5, atol=1e-7 * np.max(np.abs(K)))
    np.testing.assert_allclose(d.P, P, rtol=1e-5, atol=1e-7 * np.max(np.abs(P)))
    # the packed record carries K and leaves the unused columns zero
    p = lqr.params_of(d)[0]
    np.testing.assert_array_equal(p["K"][:, :d.K.shape[1]], d.K)
    assert not np.any(p["K"][:, d.K.shape[1]:])
    assert p["n_z"] == d.K.shape[1] and p["n_delay"] == d.n_delay


@pytest.mark.parametrize("T, delay", [(0.02, 0.0), (0.02, 0.02), (0.04, 0.02), (0.02, 0.05)])
def test_augmented_system_matches_direct_integration(design_light, T, delay):
    """One step of the augmented system against solve_ivp of dx/dt = A x + B u(t) with the
    command of sample j applied from j T + delay (whole and fractional delays)."""
    d = design_light
    Aa, Ba, m = lqr.augmented_system(d.A, d.B, d.c_vk, T, delay)
    assert m == math.ceil(delay / T - 1e-9)
    rng = np.random.default_rng(7)
    x0 = rng.normal(size=lqr.N_X) * 0.1
    xi0 = rng.normal(size=lqr.N_I)
    past = rng.normal(size=(m, 4)) * 0.01       # u_(k-1) .. u_(k-m)
    u_k = rng.normal(size=4) * 0.01
    z = np.r_[x0, xi0, past.ravel()]
    z1 = Aa @ z + Ba @ u_k
    cmds = {0: u_k} | {j + 1: past[j] for j in range(m)}  # u_(k-j)

    def applied(t):  # latest sample j with (k - j) T + delay <= k T + t, here k = 0
        j = min(j for j in cmds if -j * T + delay <= t + 1e-12)
        return cmds[j]

    breaks = sorted({0.0, T} | {(-j * T + delay) for j in cmds if 0.0 < -j * T + delay < T})
    x = x0.copy()
    for a, b in zip(breaks[:-1], breaks[1:], strict=True):
        u = applied(0.5 * (a + b))
        sol = solve_ivp(lambda t, y, u=u: d.A @ y + d.B @ u, (a, b), x, rtol=1e-12, atol=1e-14,
                        method="DOP853")
        x = sol.y[:, -1]
    np.testing.assert_allclose(z1[:lqr.N_X], x, rtol=1e-8, atol=1e-11)
    iy, iz = lqr.X_NAMES.index("y"), lqr.X_NAMES.index("z")
    np.testing.assert_allclose(z1[lqr.N_X:lqr.N_X + 3],
                               xi0 + T * np.array([x0[iy], x0[iz], d.c_vk @ x0]), rtol=1e-12)
    if m:
        np.testing.assert_array_equal(z1[lqr.N_X + 3:lqr.N_X + 7], u_k)  # u_k becomes u_(k-1)
        for j in range(1, m):
            np.testing.assert_array_equal(z1[lqr.N_X + 3 + 4 * j:lqr.N_X + 7 + 4 * j], past[j - 1])


def test_delay_beyond_the_design_is_a_clear_error(light):
    scn = light.with_updates(controller={"rate_hz": 50.0, "computation_delay_s": 0.2})
    with pytest.raises(ValueError, match="computation_delay_s"):
        lqr.build_params(scn)


# ---- 2. the linearisation against analytic entries ------------------------------------------
def test_linearisation_matches_analytic_entries(design_light, light):
    """The trim is an equilibrium of the model, and entries of A, B, c_Vk equal their closed
    forms: dq/dt per elevator = qbar S c cm_de / Iy, du/dt per throttle = Tmax cos(sigma) / m,
    dy_p/dt per psi = Vk (the ground velocity turned), dphi/dt per p = 1, dVk/dv_b = the unit
    ground velocity in body axes, and the probe lever arm in dy_p/dt per r (= x_p cos(psi))."""
    d, ac = design_light, design_light.ac
    model = lqr._Model(ac, d.rho, 9.80665, d.wind_ned)
    f0 = model.rhs(d.x_trim, d.u_trim)
    assert np.max(np.abs(f0)) < 1e-6
    ix = {n: i for i, n in enumerate(lqr.X_NAMES)}
    V = light.tanker.speed_mps  # still air: airspeed = ground speed
    qbar = 0.5 * d.rho * V * V
    np.testing.assert_allclose(d.B[ix["q"], 1], qbar * ac.wing_area_m2 * ac.chord_m * ac.cmde / ac.iy_kgm2,
                               rtol=1e-6)
    np.testing.assert_allclose(d.B[ix["u"], 3], max_thrust(d.rho, ac) * math.cos(ac.sigma_rad) / ac.mass_kg,
                               rtol=1e-6)
    np.testing.assert_allclose(d.A[ix["y"], ix["psi"]], V, rtol=1e-6)
    np.testing.assert_allclose(d.A[ix["phi"], ix["p"]], 1.0, rtol=1e-8)
    th = d.trim.theta_rad
    np.testing.assert_allclose(d.c_vk[[ix["u"], ix["v"], ix["w"]]], [math.cos(th), 0.0, math.sin(th)],
                               atol=1e-8)
    np.testing.assert_allclose(d.A[ix["y"], ix["r"]], ac.probe_body_m[0] * math.cos(d.trim.psi_rad),
                               rtol=1e-6)
    # surfaces do not move the kinematic rows; no position dependence of the dynamics
    assert np.all(d.B[ix["phi"]:, :] == 0.0)
    assert np.all(d.A[:, ix["y"]] == 0.0) and np.all(d.A[:, ix["z"]] == 0.0)


def test_controller_model_is_the_nominal_record_not_the_dispersed_truth(light):
    """The design uses the nominal aircraft record: a dispersed truth plant leaves K unchanged."""
    base = lqr.design(light)
    disp = lqr.design(light.with_updates(dispersion={"mass_scale": 1.2, "aero_scale": 0.9}))
    np.testing.assert_array_equal(base.K, disp.K)


# ---- the compiled law -----------------------------------------------------------------------
@njit
def _run_steps(p, s, meas, u0, tracking, station, vk_ref, rho, ac, u_out, out, n):
    """init, then n samples on the same measurement (wrapped: see test_control_laws)."""
    lqr.init(p, s, meas, u0, rho, 9.80665, ac)
    for _ in range(n):
        lqr.step(p, s, meas, u0, tracking, station, vk_ref, rho, ac, u_out, out)


@njit
def _one_step(p, s, meas, u0, tracking, station, vk_ref, rho, ac, u_out, out):
    lqr.step(p, s, meas, u0, tracking, station, vk_ref, rho, ac, u_out, out)


def _trim_measurement(d, e_y, e_z, psi_offset=0.0):
    m = np.zeros(1, MEASUREMENT)
    r = m[0]
    r["position_ned"] = [0.0, 3.0, -7010.0]
    r["velocity_body"] = d.x_trim[0:3]
    q = np.zeros(4)
    quat_from_euler(0.0, d.trim.theta_rad, d.trim.psi_rad + psi_offset, q)
    r["attitude_quat"] = q
    r["airspeed_mps"], r["alpha_rad"] = d.trim.speed_mps, d.trim.alpha_rad
    r["drogue_rel_ned"] = [-10.0, -e_y, -e_z]  # drogue minus probe: error = probe - drogue
    return m


def test_step_is_u_trim_minus_K_z_with_bumpless_start_and_integration(design_light):
    """First sample: the integrators make the command the actuators' start u0 in least squares
    (numpy lstsq, independent of the compiled 3 x 3 solve); each sample then integrates the
    errors and commands u* - K z, z from the measurement (computed here in numpy)."""
    d = design_light
    p = lqr.params_of(d)
    s, out = np.zeros(1, lqr.STATE), np.zeros(1, lqr.OUTPUT)
    u0 = d.u_trim + np.array([0.01, -0.005, 0.002, 0.03])
    ey, ez = 0.2, -0.1
    meas = _trim_measurement(d, ey, ez, psi_offset=0.003)
    u = np.zeros(4)
    station = np.array([3.0, -7010.0])
    _run_steps(p[0], s[0], meas[0], u0, True, station, d.trim.speed_mps, d.rho, d.ac, u, out[0], 1)
    nx, K = lqr.N_X, d.K
    z0 = np.zeros(K.shape[1])
    z0[lqr.X_NAMES.index("psi")] = 0.003
    z0[lqr.X_NAMES.index("y")], z0[lqr.X_NAMES.index("z")] = ey, ez
    u_free = d.u_trim - K @ z0
    KI = K[:, nx:nx + 3]
    xi, *_ = np.linalg.lstsq(KI, u_free - u0, rcond=None)
    np.testing.assert_allclose(u, u_free - KI @ xi, rtol=1e-9, atol=1e-12)
    assert np.linalg.norm(u - u0) < np.linalg.norm(u_free - u0)  # the start is bumpless-er
    np.testing.assert_allclose([out[0]["err_y"], out[0]["err_z"]], [ey, ez], atol=1e-9)
    assert abs(out[0]["err_Vk"]) < 1e-9
    dt = d.dt_s
    xi1 = xi + dt * np.array([ey, ez, 0.0])
    np.testing.assert_allclose(s[0]["xi"], xi1, rtol=1e-9, atol=1e-12)
    # a second sample with a new error: the command is u* - K z, the integrators advance
    meas2 = _trim_measurement(d, 0.05, 0.02, psi_offset=0.003)
    _one_step(p[0], s[0], meas2[0], u0, True, station, d.trim.speed_mps, d.rho, d.ac, u, out[0])
    z = z0.copy()
    z[lqr.X_NAMES.index("y")], z[lqr.X_NAMES.index("z")] = 0.05, 0.02
    z[nx:nx + 3] = xi1
    np.testing.assert_allclose(u, d.u_trim - K @ z, rtol=1e-9, atol=1e-12)
    np.testing.assert_allclose(s[0]["xi"], xi1 + dt * np.array([0.05, 0.02, 0.0]), rtol=1e-9, atol=1e-12)
    assert out[0]["saturated"] == 0 and out[0]["frozen"] == 0


def test_saturation_clips_the_surfaces_and_freezes_the_integrators_driving_it(design_light):
    """A 50 m lateral error saturates the aileron: the command is clipped to the limit, and an
    integrator is frozen exactly when its increment pushes a saturated command further out."""
    d = design_light
    p = lqr.params_of(d)
    s, out = np.zeros(1, lqr.STATE), np.zeros(1, lqr.OUTPUT)
    u = np.zeros(4)
    station = np.array([3.0, -7010.0])
    _run_steps(p[0], s[0], _trim_measurement(d, 0.0, 0.0)[0], d.u_trim, True, station, d.trim.speed_mps,
               d.rho, d.ac, u, out[0], 1)
    xi_before = s[0]["xi"].copy()
    ey, ez = 50.0, 0.05
    _one_step(p[0], s[0], _trim_measurement(d, ey, ez)[0], d.u_trim, True, station, d.trim.speed_mps,
              d.rho, d.ac, u, out[0])
    z = np.zeros(d.K.shape[1])
    z[lqr.X_NAMES.index("y")], z[lqr.X_NAMES.index("z")] = ey, ez
    z[lqr.N_X:lqr.N_X + 3] = xi_before
    raw = d.u_trim - d.K @ z
    np.testing.assert_allclose(u, np.clip(raw, d.lo, d.hi), rtol=1e-12)
    sat = (raw > d.hi) | (raw < d.lo)
    assert sat[0] and out[0]["saturated"] == sat.sum()
    excess = np.sign(raw - np.clip(raw, d.lo, d.hi))
    inc = d.dt_s * np.array([ey, ez, 0.0])
    frozen = [any(sat[j] and np.sign(-d.K[j, lqr.N_X + i] * inc[i]) == excess[j] for j in range(4))
              for i in range(3)]
    assert frozen[0]  # the lateral integrator would drive the aileron further
    expected = xi_before + np.where(frozen, 0.0, inc)
    np.testing.assert_allclose(s[0]["xi"], expected, rtol=1e-12, atol=1e-15)
    assert out[0]["frozen"] == sum(frozen)


def test_holding_the_station_uses_the_cg_station_and_the_latched_arm(design_light):
    """Before tracking the probe error is CG + arm - (station + arm latched at the first
    sample); the relative navigation is ignored."""
    d = design_light
    p = lqr.params_of(d)
    s, out = np.zeros(1, lqr.STATE), np.zeros(1, lqr.OUTPUT)
    u = np.zeros(4)
    station = np.array([2.5, -7010.2])
    meas = _trim_measurement(d, 4.0, 4.0)  # a drogue far away: not followed
    _run_steps(p[0], s[0], meas[0], d.u_trim, False, station, d.trim.speed_mps, d.rho, d.ac, u,
               out[0], 2)
    np.testing.assert_allclose([out[0]["err_y"], out[0]["err_z"]], [3.0 - 2.5, -7010.0 + 7010.2],
                               atol=1e-9)
    np.testing.assert_allclose([out[0]["cmd_y"], out[0]["cmd_z"]], station)


def test_the_arm_is_latched_when_station_keeping_begins_not_when_the_station_moves(design_light):
    """Station keeping holds the arm latched at its start (the first sample, or a sample where
    tracking stops, e.g. a capture): a station that moves (aligned with the drogue) and an
    attitude that changes leave it alone; tracking -> not tracking latches the arm of that
    moment."""
    d = design_light
    p = lqr.params_of(d)
    s, out = np.zeros(1, lqr.STATE), np.zeros(1, lqr.OUTPUT)
    u = np.zeros(4)
    meas = _trim_measurement(d, 4.0, 4.0)
    station = np.array([2.5, -7010.2])
    _run_steps(p[0], s[0], meas[0], d.u_trim, False, station, d.trim.speed_mps, d.rho, d.ac, u, out[0], 1)
    arm0 = s[0]["arm_hold"].copy()
    pitched = _trim_measurement(d, 4.0, 4.0)
    q = np.zeros(4)
    quat_from_euler(0.05, d.trim.theta_rad + 0.05, d.trim.psi_rad, q)
    pitched[0]["attitude_quat"] = q
    moved = np.array([2.6, -7010.1])
    _one_step(p[0], s[0], pitched[0], d.u_trim, False, moved, d.trim.speed_mps, d.rho, d.ac, u, out[0])
    np.testing.assert_array_equal(s[0]["arm_hold"], arm0)
    _one_step(p[0], s[0], pitched[0], d.u_trim, True, moved, d.trim.speed_mps, d.rho, d.ac, u, out[0])
    np.testing.assert_array_equal(s[0]["arm_hold"], arm0)
    _one_step(p[0], s[0], pitched[0], d.u_trim, False, moved, d.trim.speed_mps, d.rho, d.ac, u, out[0])
    C = np.zeros((3, 3))
    dcm_body_to_ned(q, C)
    arm_now = (C @ np.asarray(d.ac.probe_body_m))[1:3]
    assert np.max(np.abs(arm_now - arm0)) > 0.1  # the two attitudes' arms differ
    np.testing.assert_allclose(s[0]["arm_hold"], arm_now, atol=1e-12)


# ---- 3. a docking run in still air ----------------------------------------------------------
def test_still_air_run_keeps_the_probe_within_R0(light):
    """case1-light without turbulence (wake and bow wave on): the probe stays within the
    docking radius R0 = 0.3 m over the metrics window, no divergence."""
    assert "lqr" in registry.names()
    scn = light.with_updates(flows={"turbulence": "none"})
    m = metrics_of(simulate(scn, "lqr", log=False))
    assert not m["diverged"], m["reason"]
    assert m["R_max_m"] <= 0.3
    assert m["time_outside_R0_s"] == 0.0


# ---- 4. the scenario section ----------------------------------------------------------------
@pytest.mark.parametrize("field, value", [("position_m", -1.0), ("attitude_deg", 0.0), ("throttle", 2.0),
                                          ("integral_time_s", math.inf), ("rudder_deg", "5"),
                                          ("no_such_weight", 1.0)])
def test_bad_weight_is_a_one_line_error_naming_the_field(light, field, value):
    with pytest.raises(ValueError) as exc:
        light.with_updates(controller={"lqr": {field: value}})
    lines = [ln for ln in str(exc.value).splitlines() if f"controller.lqr.{field}" in ln]
    assert len(lines) == 1, str(exc.value)
    assert len(str(exc.value).splitlines()) == 2  # the header and that line


def test_weights_change_the_gain(light):
    """A weight reaches K: a tighter position excursion raises the position gains."""
    base = lqr.design(light)
    tight = lqr.design(light.with_updates(controller={"lqr": {"position_m": 0.1}}))
    iy = lqr.X_NAMES.index("y")
    assert abs(tight.K[0, iy]) > 1.5 * abs(base.K[0, iy])
