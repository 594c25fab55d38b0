"""The navigation filter (sensing.navigation): off it is an exact copy; on, its CG-position
filter and drogue Kalman filter behave as their equations say, checked against independent
computations (the steady-state variance of a first-order filter, the discrete Riccati
equation, the latency they remove)."""

from __future__ import annotations

import numpy as np
import pytest

from aardock.io.scenario import load_scenario
from aardock.sensing.measurement import MEASUREMENT
from aardock.sensing.navigation import (
    drogue_acceleration_model,
    navigate,
    navigation_params,
    new_navigation_state,
    steady_state_gain,
)

DT = 0.02


def _scn(**sensors):
    return load_scenario("case1-light").with_updates(navigation={"filter": "kalman"}, sensors=sensors)


def _feed(scn, truth_pos, truth_drogue, meas_pos, meas_rel, v_ned):
    """Run the filter over a record; level attitude (body = NED), probe at the CG."""
    p = navigation_params(scn, DT, np.zeros(3), 9.80665)
    s = new_navigation_state()
    m = np.zeros(1, MEASUREMENT)
    out = np.zeros(1, MEASUREMENT)
    m[0]["attitude_quat"] = [1.0, 0.0, 0.0, 0.0]
    n = len(truth_pos)
    est_pos, est_drogue = np.zeros((n, 3)), np.zeros((n, 3))
    for k in range(n):
        m[0]["position_ned"] = meas_pos[k]
        m[0]["velocity_body"] = v_ned[k]
        m[0]["velocity_ned"] = v_ned[k]
        m[0]["drogue_rel_ned"] = meas_rel[k]
        navigate(p[0], s[0], m[0], out[0])
        est_pos[k] = out[0]["position_ned"]
        est_drogue[k] = out[0]["position_ned"] + out[0]["drogue_rel_ned"]
    return est_pos, est_drogue, s


def _held_delayed(x, delay, hold):
    """What the sensing stage delivers: x late by delay steps, refreshed every hold steps."""
    n = len(x)
    y = np.empty_like(x)
    for k in range(n):
        j = max(0, (k - k % hold) - delay)
        y[k] = x[j]
    return y


def test_off_is_an_exact_copy():
    scn = load_scenario("case1-light")
    p = navigation_params(scn, DT, np.zeros(3), 9.80665)
    s, m, out = new_navigation_state(), np.zeros(1, MEASUREMENT), np.zeros(1, MEASUREMENT)
    rng = np.random.default_rng(1)
    for name in MEASUREMENT.names:
        m[0][name] = rng.standard_normal(m[0][name].shape)
    navigate(p[0], s[0], m[0], out[0])
    assert out.tobytes() == m.tobytes()


def test_position_filter_removes_latency_and_noise_as_a_first_order_filter():
    """Straight flight at 200 m/s north: the INS position is 1 step late, at 25 Hz, with 5 cm
    noise. The filter's error has no bias (the latency is compensated: 4 m at this speed)
    and the variance of a first-order filter with gain g per sample, sigma^2 g / (2 - g)."""
    sigma = 0.05
    scn = _scn(ins_position={"noise": [sigma] * 3, "delay_s": 0.02, "rate_hz": 25.0})
    n = 100000
    t = np.arange(n) * DT
    truth = np.stack([200.0 * t, 0.3 * t, np.full(n, -7000.0)], axis=1)
    v = np.tile([200.0, 0.3, 0.0], (n, 1))
    meas = _held_delayed(truth, 1, 2) + np.random.default_rng(3).standard_normal((n, 3)) * sigma
    est, _, _ = _feed(scn, truth, truth, meas, np.zeros((n, 3)), v)
    err = (est - truth)[2000:]
    g = 0.5 * 2 * DT  # k_p h dt
    assert np.abs(err.mean(axis=0)).max() < 3 * sigma * np.sqrt(g / (2 - g)) / np.sqrt(len(err) / 200)
    np.testing.assert_allclose(err.std(axis=0), sigma * np.sqrt(g / (2 - g)), rtol=0.1)
    # the raw measurement is 4 m behind along track; the estimate is not
    assert abs((meas - truth)[2000:, 0].mean()) > 3.9


def test_drogue_filter_converges_to_the_riccati_covariance():
    """Every-step updates: the filter's covariance after a long record equals the a-priori
    steady state of the discrete algebraic Riccati equation, updated once (scipy, independent)."""
    scn = _scn(relative_navigation={"noise": [0.02] * 3, "delay_s": 0.06})
    n = 3000
    zeros = np.zeros((n, 3))
    _, _, s = _feed(scn, zeros, zeros, zeros, zeros, zeros)
    tau = 3 * DT
    P_prior = steady_state_gain(DT, 1.0, 0.02, tau)
    H = np.array([[1.0, -tau]])
    S = (H @ P_prior @ H.T)[0, 0] + 0.02 ** 2
    P_post = P_prior - P_prior @ H.T @ H @ P_prior / S
    np.testing.assert_allclose(s[0]["drogue_cov"][1], P_post, rtol=1e-6)


def test_drogue_filter_removes_the_relative_navigation_latency():
    """A drogue swinging 0.5 m at 0.3 Hz, seen 60 ms late at 25 Hz with 2 cm noise: the
    filtered drogue tracks the true one at the current time far better than the raw sample."""
    scn = _scn(relative_navigation={"noise": [0.02] * 3, "delay_s": 0.06, "rate_hz": 25.0})
    n = 10000
    t = np.arange(n) * DT
    drogue = np.stack([200.0 * t + 2.0, 0.5 * np.sin(2 * np.pi * 0.3 * t), 0.3 * np.cos(2 * np.pi * 0.2 * t)], 1)
    cg = np.stack([200.0 * t, np.zeros(n), np.zeros(n)], 1)
    v = np.tile([200.0, 0.0, 0.0], (n, 1))
    rel = _held_delayed(drogue - cg, 3, 2) + np.random.default_rng(5).standard_normal((n, 3)) * 0.02
    _, est, _ = _feed(scn, cg, drogue, cg, rel, v)
    raw = cg + rel

    def best_lag(x):
        """The shift (steps) that best aligns x with the true drogue (least squares)."""
        costs = [np.mean((x[1000:, 1] - drogue[1000 - j:n - j, 1]) ** 2) for j in range(10)]
        return int(np.argmin(costs))

    assert best_lag(raw) >= 3          # 60 ms plus half a 25 Hz hold
    assert best_lag(est) <= 1
    raw_err, err = (raw - drogue)[1000:, 1:], (est - drogue)[1000:, 1:]
    assert np.sqrt((err ** 2).mean()) < 0.7 * np.sqrt((raw_err ** 2).mean())


def test_the_filter_steps_with_the_controller():
    """The filter runs at the controller's sample: a sensor it corrects with must deliver on its
    steps (latency and period whole samples), named in the error; at half the loop step with the
    same controller rate the filter keeps the step of the controller's sample."""
    with pytest.raises(ValueError, match=r"sensors.ins_position.delay_s = 0.02 must be a multiple of the "
                       r"controller's sample, 0.04 s \(0, 0.04, 0.08, ...\) \(controller.rate_hz = 25; "):
        load_scenario("case1-light-real").with_updates(controller={"rate_hz": 25.0})
    with pytest.raises(ValueError, match=r"sensors.relative_navigation.rate_hz = 100 must be 50 Hz divided by "
                       r"1, 2, 3, ..."):
        load_scenario("case1-light-real").with_updates(sensors={"relative_navigation": {"rate_hz": 100.0}})
    # the aided velocity integrates the accelerometers over the filter's step: a faster accelerometer
    # (its delta-v over 10 ms integrated over the 20 ms step) is refused before the run
    from aardock.sim import build

    fast = load_scenario("case1-light-real").with_updates(timing={"dt_s": 0.01},
                                                         sensors={"imu_accel": {"rate_hz": 100.0}})
    with pytest.raises(ValueError, match=r"sensors.imu_accel: the aided velocity .* needs the accelerometers at "
                       r"the filter's step, the controller's sample \(rate_hz = 50\)"):
        build(fast)
    a, b = (build(load_scenario("case1-light-real").with_updates(timing={"dt_s": dt})) for dt in (0.02, 0.01))
    for w, every in ((a.world, 1), (b.world, 2)):
        assert w.nav_params[0]["every_steps"] == every and w.nav_params[0]["dt_s"] == pytest.approx(0.02)
    for name in ("rel_delay_steps", "rel_hold_steps", "position_delay_steps", "position_hold_steps"):
        assert a.world.nav_params[0][name] == b.world.nav_params[0][name], name
    # the sensor noise is drawn per controller sample: the same table at either step
    np.testing.assert_array_equal(a.noise, b.noise)


@pytest.mark.parametrize("pos_delay_s, rel_delay_s", [(0.0, 0.0), (0.0, 0.06), (0.02, 0.0), (0.02, 0.06)])
def test_exact_samples_give_the_truth_at_any_latency(pos_delay_s, rel_delay_s):
    """Straight flight at 200 m/s with a crosswind drift and a drogue flying with the receiver:
    noise-free samples, each as late as its channel's nominal latency says (zero included),
    give the true CG and drogue positions. A zero-latency sample is compared with this step's
    prediction; it used to meet the ring slot of HISTORY steps earlier, which put the CG
    estimate 128 m ahead along track and the drogue estimate (and the drogue-relative vector the
    controllers use) 128 m behind, with 0.64 s of the receiver's motion across the track."""
    scn = _scn(ins_position={"noise": [0.0] * 3, "bias": [0.0] * 3, "bias_walk": [0.0] * 3,
                             "delay_s": pos_delay_s, "rate_hz": None},
               relative_navigation={"noise": [0.02] * 3, "bias": [0.0] * 3, "bias_walk": [0.0] * 3,
                                    "noise_per_m": 0.0, "delay_s": rel_delay_s, "rate_hz": None})
    n = 500
    t = np.arange(n) * DT
    vel = np.array([200.0, 1.5, -0.4])
    cg = t[:, None] * vel + [0.0, 0.0, -7000.0]
    drogue = cg + [12.0, 0.5, -0.3]
    v = np.tile(vel, (n, 1))
    meas = cg - pos_delay_s * vel            # the CG as it was when sampled
    rel = drogue - cg                        # the drogue flies with the receiver
    est, est_drogue, _ = _feed(scn, cg, drogue, meas, rel, v)
    np.testing.assert_allclose(est[100:], cg[100:], atol=1e-6)
    np.testing.assert_allclose(est_drogue[100:], drogue[100:], atol=1e-6)


def test_the_drogue_velocity_estimate_converges_to_the_truth_and_lags_a_sinusoid_as_the_filter_says():
    """The filter's second state, handed to the controllers as ``drogue_vel_ned``.

    (a) A drogue drifting off the receiver at a constant 0.3 m/s right and 0.2 m/s up, exact
    samples 3 steps late: the constant-velocity model holds exactly, so the estimate converges
    to the true velocity (the error decays as the closed-loop filter's eigenvalues say).
    (b) A drogue swinging sideways, a sin(w t): in steady state the estimate is the true
    velocity through the filter's own transfer function. Independent computation: the
    steady-state Kalman gain from the discrete Riccati equation (``steady_state_gain``) and the
    frequency response of x_k = (I - K H) F x_(k-1) + K z_k at w."""
    scn = _scn(ins_position={"noise": [0.0] * 3, "bias": [0.0] * 3, "bias_walk": [0.0] * 3,
                             "delay_s": 0.02, "rate_hz": None},
               relative_navigation={"noise": [0.02] * 3, "bias": [0.0] * 3, "bias_walk": [0.0] * 3,
                                    "noise_per_m": 0.0, "delay_s": 0.06, "rate_hz": None})
    p = navigation_params(scn, DT, np.zeros(3), 9.80665)
    vel = np.array([200.0, 1.5, -0.4])
    n = 3000
    t = np.arange(n) * DT
    for case in ("drift", "swing"):
        amp, w = 0.5, 2.0
        if case == "drift":
            rel_v = np.array([0.0, 0.3, -0.2])
            rel = np.array([12.0, 0.5, -0.3]) + t[:, None] * rel_v
            true_v = np.tile(vel + rel_v, (n, 1))
        else:
            rel = np.tile([12.0, 0.5, -0.3], (n, 1))
            rel[:, 1] += amp * np.sin(w * t)
            true_v = np.tile(vel, (n, 1))
            true_v[:, 1] += amp * w * np.cos(w * t)
        cg = t[:, None] * vel + [0.0, 0.0, -7000.0]
        drogue = cg + rel
        s, m, out = new_navigation_state(), np.zeros(1, MEASUREMENT), np.zeros(1, MEASUREMENT)
        m[0]["attitude_quat"] = [1.0, 0.0, 0.0, 0.0]
        est_v = np.zeros((n, 3))
        for k in range(n):
            j = max(0, k - 1)   # INS position 1 step late
            r = max(0, k - 3)   # relative navigation 3 steps late
            m[0]["position_ned"] = cg[j]
            m[0]["velocity_body"] = m[0]["velocity_ned"] = vel
            m[0]["drogue_rel_ned"] = drogue[r] - cg[r]
            navigate(p[0], s[0], m[0], out[0])
            est_v[k] = out[0]["drogue_vel_ned"]
        if case == "drift":
            np.testing.assert_allclose(est_v[-500:], true_v[-500:], rtol=0, atol=1e-6)
            continue
        # steady-state response of the one-axis filter to a measurement a sin(w t) (latency
        # compensated, so the measurement at t is the drogue at t in the model)
        tau, sig = 3 * DT, p[0]["rel_sigma_m"][1]
        P = steady_state_gain(DT, p[0]["accel_psd"], sig, tau)  # a-priori covariance
        F = np.array([[1.0, DT], [0.0, 1.0]])
        H = np.array([[1.0, -tau]])
        K = P @ H.T / (H @ P @ H.T + sig * sig)
        A = (np.eye(2) - K @ H) @ F
        zz = np.exp(1j * w * DT)
        # x_k = A x_(k-1) + K z_k  ->  X = (I - A z^-1)^-1 K Z; the sample at step k is the drogue
        # at k - 3 moved forward by the model (H), i.e. Z = amp e^{-3 i w dt} per unit drogue swing
        G = np.linalg.solve(np.eye(2) - A / zz, K)[1, 0] * np.exp(-1j * w * tau)
        expect = 1.5 + amp * np.abs(G) * np.sin(w * t + np.angle(G))
        np.testing.assert_allclose(est_v[-1000:, 1], expect[-1000:], rtol=0, atol=1e-3)
        # and the lag it has is a fraction of the swing: the estimate is worth using
        assert np.max(np.abs(est_v[-1000:, 1] - true_v[-1000:, 1])) < 0.3 * amp * w


# ---- pre-contact station alignment (navigation.align_station) --------------------------------
def _align_params(tau, probe=(0.0, 0.0, 0.0)):
    scn = load_scenario("case1-light").with_updates(navigation={"station_align_tau_s": tau})
    return navigation_params(scn, DT, np.array(probe), 9.80665)


def test_station_alignment_is_a_first_order_lag_onto_the_seen_drogue():
    from aardock.sensing.navigation import align_station

    tau, n = 5.0, 400
    p, s, m = _align_params(tau), new_navigation_state(), np.zeros(1, MEASUREMENT)
    m[0]["attitude_quat"] = [1.0, 0.0, 0.0, 0.0]
    m[0]["position_ned"] = [0.0, 2.0, -7000.0]
    m[0]["drogue_rel_ned"] = [10.0, 0.3, -0.1]   # the drogue seen 0.3 m right, 0.1 m up
    station = np.array([2.0, -7000.0])
    for _ in range(n):
        align_station(p[0], s[0], m[0], station)
    target = np.array([2.3, -7000.1])
    # the backward-Euler lag's exact response to a step, and within 1e-3 of the continuous one
    a = tau / (tau + DT)
    expect = target + (np.array([2.0, -7000.0]) - target) * a ** n
    np.testing.assert_allclose(station, expect, rtol=0, atol=1e-9)
    cont = target + (np.array([2.0, -7000.0]) - target) * np.exp(-n * DT / tau)
    np.testing.assert_allclose(station, cont, rtol=0, atol=1e-3 * 0.3)
    # tau = 0: the fixed station of the paper
    p0, st0 = _align_params(0.0), np.array([2.0, -7000.0])
    align_station(p0[0], s[0], m[0], st0)
    assert st0.tolist() == [2.0, -7000.0]


def test_station_alignment_holds_the_first_measured_arm_not_the_current_one():
    """The target is the seen drogue minus the arm latched from the first measured attitude: a
    later pitch changes the seen drogue (the probe moves with it) by exactly the arm's change, so
    the target does not move with the receiver's own attitude."""
    from aardock.sensing.navigation import align_station

    def quat(th):  # nose up by th
        return [np.cos(th / 2), 0.0, np.sin(th / 2), 0.0]

    probe = (8.0, 0.5, -1.0)
    p = _align_params(1e-9, probe=probe)  # tau ~ 0+: each step lands on the target
    s, m = new_navigation_state(), np.zeros(1, MEASUREMENT)
    m[0]["position_ned"] = [0.0, 0.0, 0.0]
    m[0]["attitude_quat"] = quat(0.0)
    m[0]["drogue_rel_ned"] = [5.0, 0.0, 0.0]  # the probe on the drogue: y = 0.5, z = -1
    station = np.array([0.3, 0.3])
    align_station(p[0], s[0], m[0], station)
    np.testing.assert_allclose(station, [0.0, 0.0], atol=1e-7)  # CG station: the CG itself
    th = 0.1  # the receiver pitches 0.1 rad up; the CG and the drogue stay where they are
    arm_z = -8.0 * np.sin(th) - 1.0 * np.cos(th)
    m[0]["attitude_quat"] = quat(th)
    m[0]["drogue_rel_ned"] = [5.0, 0.0, -1.0 - arm_z]
    align_station(p[0], s[0], m[0], station)
    np.testing.assert_allclose(station, [0.0, 0.0], atol=1e-7)
    np.testing.assert_allclose(s[0]["station_arm"], [0.5, -1.0], atol=1e-12)


def test_aligned_station_removes_the_position_estimates_bias_at_the_start_of_tracking():
    """Closed loop, calm air, every sensor ideal but a 0.25 m bias of the INS position in y and
    z (the realistic world's aligned station against the paper's fixed one): at the start of
    tracking the true probe is off the drogue by about the bias with the fixed station, and
    by less than a fifth of it with the aligned one."""
    from aardock.sim import simulate

    ideal = {"noise": [0.0] * 3, "bias": [0.0] * 3, "bias_walk": [0.0] * 3, "delay_s": 0.0,
             "rate_hz": None, "lag_s": [0.0] * 3}
    ch = {c: ideal for c in ("ins_velocity", "imu_rates", "air_data", "relative_navigation")}
    ch["relative_navigation"] = ideal | {"noise_per_m": 0.0}
    ch["attitude"] = {k: v for k, v in ideal.items() if k != "lag_s"}
    ch["ins_position"] = ideal | {"bias": [0.0, 0.25, 0.25]}
    err = {}
    for tau in (0.0, 5.0):
        scn = load_scenario("still-air-real").with_updates(
            sensors=ch, navigation={"station_align_tau_s": tau},
            timing={"duration_s": 30.0, "track_start_s": 29.99, "metrics_start_s": 0.0})
        r = simulate(scn, "lqr")
        assert not r.diverged
        e = r.column("e_yz")[-2]  # the last sample of station keeping
        err[tau] = float(np.hypot(*e))
    bias = 0.25 * np.sqrt(2.0)
    assert abs(err[0.0] - bias) < 0.25 * bias
    assert err[5.0] < 0.2 * bias


# ---- accelerometer-aided velocity (navigation._aided_velocity) --------------------------------
def _quat(phi, theta, psi):
    """Body -> NED quaternion of Euler angles (roll, pitch, yaw), Stevens & Lewis eq 1.8-17."""
    c, s = np.cos(0.5 * np.array([phi, theta, psi])), np.sin(0.5 * np.array([phi, theta, psi]))
    return np.array([c[0] * c[1] * c[2] + s[0] * s[1] * s[2], s[0] * c[1] * c[2] - c[0] * s[1] * s[2],
                     c[0] * s[1] * c[2] + s[0] * c[1] * s[2], c[0] * c[1] * s[2] - s[0] * s[1] * c[2]])


def _aided_run(scn, v_ned, quats):
    """The sensing stage and the filter over a trajectory given by its NED velocity and attitude
    per step: (the aided NED velocity the controller receives, the INS velocity as measured)."""
    from aardock.receiver.frames import dcm_body_to_ned
    from aardock.sensing.sensors import N_TRUTH, sense, sensor_noise, sensor_params, store_truth

    n = len(v_ned)
    sp = sensor_params(scn, DT, 9.80665)
    noise = sensor_noise(sp, n, 3)
    ring = np.zeros((int(sp[0]["delay_steps"].max()) + 1, N_TRUTH))
    p = navigation_params(scn, DT, np.zeros(3), 9.80665)
    s, m, out = new_navigation_state(), np.zeros(1, MEASUREMENT), np.zeros(1, MEASUREMENT)
    x, C = np.zeros(13), np.zeros((3, 3))
    est, raw = np.zeros((n, 3)), np.zeros((n, 3))
    for k in range(n):
        x[6:10] = quats[k]
        dcm_body_to_ned(x[6:10], C)
        x[3:6] = C.T @ v_ned[k]
        store_truth(sp[0], ring, k, x, 200.0, 0.0, 0.0, np.zeros(3))
        sense(sp[0], ring, k, k * DT, noise, m[0])
        navigate(p[0], s[0], m[0], out[0])
        est[k], raw[k] = out[0]["velocity_ned"], m[0]["velocity_ned"]
    return est, raw, noise


def _aided(kv=1.0, **sensors):
    return _scn(**sensors).with_updates(navigation={"velocity_crossover_radps": kv})


def test_the_specific_force_integrates_back_to_the_velocity():
    """With ideal sensors, v_(k-1) + dt (C_k f_k + g) is v_k: the accelerometers' truth is the
    velocity increment over the step (sensing.sensors), so the aided velocity is the true one
    through a turning, rolling, climbing trajectory, whatever the crossover."""
    n = 1500
    t = np.arange(n) * DT
    v = np.stack([200.0 + 2.0 * np.sin(0.7 * t), 15.0 * np.sin(0.3 * t), -3.0 * np.cos(1.1 * t)], axis=1)
    q = np.array([_quat(0.5 * np.sin(0.9 * tk), 0.05 + 0.1 * np.sin(0.4 * tk), 0.3 * tk / 30) for tk in t])
    for kv in (0.2, 2.0):
        est, _, _ = _aided_run(_aided(kv), v, q)
        np.testing.assert_allclose(est, v, rtol=0, atol=1e-9)


def test_the_aided_velocity_filters_the_ins_noise_as_a_first_order_lag():
    """White INS-velocity noise (every step, no latency) against ideal accelerometers: the
    estimate's error is that noise through e_k = (1 - g) e_(k-1) + g n_k, g = k_v dt, computed
    here independently with scipy.signal.lfilter, and its variance g sigma^2 / (2 - g) is a
    small part of sigma^2."""
    from scipy.signal import lfilter

    sigma, kv, n = 0.01, 1.0, 6000
    scn = _aided(kv, ins_velocity={"noise": [sigma] * 3})
    v = np.tile([200.0, 1.0, -0.5], (n, 1))
    est, raw, noise = _aided_run(scn, v, np.tile(_quat(0.1, 0.05, 0.2), (n, 1)))
    g = kv * DT
    e = noise[:, 3:6]  # the filter starts at the first sample, error included
    expect = lfilter([g], [1.0, -(1.0 - g)], e[1:], axis=0, zi=((1 - g) * e[0])[None, :])[0]
    np.testing.assert_allclose(est[1:] - v[1:], expect, rtol=0, atol=1e-9)
    ratio = np.var(est[1000:] - v[1000:]) / np.var(raw[1000:] - v[1000:])
    assert ratio == pytest.approx(g / (2 - g), rel=0.25)
    assert ratio < 0.02


def test_the_aided_velocity_removes_the_ins_latency_and_settles_on_the_bias():
    """A velocity ramp measured 2 steps late and held for 2: the aided estimate has no lag (the
    residual is formed against the estimate of the sample's time), where the INS velocity lags
    by a d dt; an accelerometer bias b leaves the steady error b / k_v just after each correction
    (per hold of h steps the error grows by h dt b and the correction takes k_v h dt e off it) and
    dt b more one step later."""
    kv, n, a = 0.5, 4000, 0.8
    ins = {"delay_s": 2 * DT, "rate_hz": 25.0}
    t = np.arange(n) * DT
    v = np.stack([200.0 + a * t, np.zeros(n), np.zeros(n)], axis=1)
    q = np.tile(_quat(0.0, 0.0, 0.0), (n, 1))
    est, raw, _ = _aided_run(_aided(kv, ins_velocity=ins), v, q)
    np.testing.assert_allclose(est, v, rtol=0, atol=1e-9)
    assert np.max(np.abs(raw[100:, 0] - v[100:, 0])) >= a * 2 * DT - 1e-9
    b = 2.5e-4  # 25 micro-g
    est, _, _ = _aided_run(_aided(kv, ins_velocity=ins, imu_accel={"bias": [b, 0.0, 0.0]}), v, q)
    # step n - 2 = 3998 has a new sample (every 2 steps), step n - 1 does not
    assert est[-2, 0] - v[-2, 0] == pytest.approx(b / kv, rel=1e-6)
    assert est[-1, 0] - v[-1, 0] == pytest.approx(b / kv + DT * b, rel=1e-6)


def test_aiding_needs_the_navigation_filter():
    with pytest.raises(ValueError, match="velocity_crossover_radps = 1 needs filter"):
        load_scenario("case1-light").with_updates(navigation={"velocity_crossover_radps": 1.0})


def test_a_run_with_the_aided_velocity_flies_and_moves_its_aileron_less_in_calm_air():
    """The whole loop with the aided velocity on (the position filter then propagates with it):
    the tuned realistic BHOSM in calm air completes, and its aileron moves less over the
    tracking window than with the INS velocity as measured, whose noise the course observer
    differentiates (docs/REALISTIC-LIMITS.md)."""
    from aardock.sim import simulate

    ctrl = load_scenario("case2-moderate-real-bhosm-tuned").model_dump(exclude_unset=True)["controller"]
    calm = load_scenario("still-air-real").with_updates(controller=ctrl, timing={"duration_s": 45.0})
    pp = {}
    for kv in (0.0, 1.0):
        res = simulate(calm.with_updates(navigation={"velocity_crossover_radps": kv}), "bhosm")
        assert not res.diverged
        ail = res.column("u_act")[:, 0]
        pp[kv] = float(np.ptp(ail[res.column("t") >= 30.0]))
    assert pp[1.0] < 0.6 * pp[0.0], pp


def test_constant_acceleration_model_is_the_closed_form():
    """The white-jerk model as the filter discretises it (Van Loan's matrix exponential) equals
    its closed form (Bar-Shalom, Li & Kirubarajan sec. 6.2.3), and the delayed-sample row is the
    Taylor row [1, -tau, tau^2/2]: an independent computation of F, Q and H. Its unused fourth
    state has no dynamics, noise or first variance."""
    q, tau = 3.0, 3 * DT
    nav = _scn().with_updates(navigation={"drogue_accel_model": "constant-acceleration",
                                          "drogue_jerk_psd": q}).navigation
    F, Q, H, C, init, P0 = drogue_acceleration_model(nav, 1, DT, tau, 0.02)
    d = DT
    np.testing.assert_allclose(F[:3, :3], [[1, d, d * d / 2], [0, 1, d], [0, 0, 1]], rtol=1e-12, atol=1e-15)
    closed = q * np.array([[d ** 5 / 20, d ** 4 / 8, d ** 3 / 6], [d ** 4 / 8, d ** 3 / 3, d * d / 2],
                           [d ** 3 / 6, d * d / 2, d]])
    np.testing.assert_allclose(Q[:3, :3], closed, rtol=1e-9, atol=1e-20)
    np.testing.assert_allclose(H[:3], [1.0, -tau, tau * tau / 2], rtol=1e-12)
    assert list(C) == [0.0, 0.0, 1.0, 0.0] and init == 0.0
    assert F[3, 3] == 1.0 and not F[3, :3].any() and not F[:3, 3].any() and not Q[3].any() and P0[3] == 0.0


def _pendulum_matrices(nav, axis):
    w, z = nav.drogue_mode_radps[axis], nav.drogue_mode_damping
    A = np.array([[0.0, 1.0, 0.0, 0.0], [-w * w, -2 * z * w, w * w, 2 * z * w], [0.0, 0.0, 0.0, 1.0],
                  [0.0, 0.0, 0.0, 0.0]])
    qf, qc = nav.drogue_forcing_psd, nav.drogue_centre_psd
    G = np.array([[0.0, 0.0, 0.0, 0.0], [0.0, qf + qc, 0.0, qc], [0.0, 0.0, 0.0, 0.0], [0.0, qc, 0.0, qc]])
    return A, G


def test_pendulum_model_is_its_differential_equation_integrated():
    """The pendulum model against independent integrations of its differential equation: F
    column by column as the free response over one step (scipy's solve_ivp, not a matrix
    exponential), Q as the integral of F(s) G F(s)^T over the step (adaptive quadrature), and
    the delayed-sample row H as the one that reads the position tau ago, H F(tau) = [1, 0, 0, 0]."""
    from scipy.integrate import quad_vec, solve_ivp

    nav = _scn().navigation
    tau = 3 * DT
    F, Q, H, C, init, _ = drogue_acceleration_model(nav, 1, DT, tau, 0.02)
    A, G = _pendulum_matrices(nav, 1)

    def flow(t_end, x0):
        return solve_ivp(lambda t, x: A @ x, (0.0, t_end), x0, rtol=1e-12, atol=1e-14).y[:, -1]

    F_ode = np.stack([flow(DT, e) for e in np.eye(4)], axis=1)
    np.testing.assert_allclose(F, F_ode, rtol=1e-8, atol=1e-12)
    Qint, _ = quad_vec(lambda u: (P := np.stack([flow(u, e) for e in np.eye(4)], axis=1)) @ G @ P.T
                       if u > 0 else G * 0.0, 0.0, DT, epsabs=1e-16, epsrel=1e-8)
    np.testing.assert_allclose(Q, Qint, rtol=1e-5, atol=1e-16)
    F_tau = np.stack([flow(tau, e) for e in np.eye(4)], axis=1)
    np.testing.assert_allclose(H @ F_tau, [1.0, 0.0, 0.0, 0.0], atol=1e-10)
    np.testing.assert_allclose(C, A[1])
    assert init == 1.0


@pytest.mark.parametrize("model", ["constant-acceleration", "pendulum"])
def test_drogue_acceleration_filter_converges_to_the_riccati_covariance(model):
    """Every-step updates: the acceleration filter's covariance after a long record is the
    Riccati steady state of its model (scipy's solver, independent of the filter's recursion),
    updated once with its delayed-sample row (the constant-acceleration model on its three
    states; its fourth stays 0)."""
    from scipy.linalg import solve_discrete_are

    sigma, tau = 0.02, 3 * DT
    scn = _scn(relative_navigation={"noise": [sigma] * 3, "delay_s": tau}).with_updates(
        navigation={"drogue_accel_model": model, "drogue_jerk_psd": 3.0})
    n = 20000
    zeros = np.zeros((n, 3))
    _, _, s = _feed(scn, zeros, zeros, zeros, zeros, zeros)
    F, Q, h, _, _, _ = drogue_acceleration_model(scn.navigation, 1, DT, tau, sigma)
    m = 3 if model == "constant-acceleration" else 4
    F, Q, H = F[:m, :m], Q[:m, :m], h[None, :m]
    P_prior = solve_discrete_are(F.T, H.T, Q, np.array([[sigma * sigma]]))
    S = (H @ P_prior @ H.T)[0, 0] + sigma ** 2
    P_post = P_prior - P_prior @ H.T @ H @ P_prior / S
    np.testing.assert_allclose(s[0]["drogue_acc_cov"][1][:m, :m], P_post, rtol=1e-6, atol=1e-14)


def _acceleration_estimate(scn, cg, v, rel):
    p = navigation_params(scn, DT, np.zeros(3), 9.80665)
    s = new_navigation_state()
    m, out = np.zeros(1, MEASUREMENT), np.zeros(1, MEASUREMENT)
    m[0]["attitude_quat"] = [1.0, 0.0, 0.0, 0.0]
    est = np.zeros((len(cg), 3))
    for k in range(len(cg)):
        m[0]["position_ned"], m[0]["velocity_body"], m[0]["velocity_ned"] = cg[k], v[k], v[k]
        m[0]["drogue_rel_ned"] = rel[k]
        navigate(p[0], s[0], m[0], out[0])
        est[k] = out[0]["drogue_acc_ned"]
    return est


def test_drogue_acceleration_filter_recovers_a_constant_acceleration_through_the_latency():
    """A drogue accelerating at 0.8 m/s^2 sideways and -0.3 m/s^2 down, seen 60 ms late at
    25 Hz without noise: the white-jerk model is exact for it, so the estimate converges to the
    true acceleration; and the constant-velocity filter's outputs do not depend on the
    acceleration model."""
    scn = _scn(relative_navigation={"noise": [0.0] * 3, "delay_s": 0.06, "rate_hz": 25.0}).with_updates(
        navigation={"drogue_accel_model": "constant-acceleration"})
    n = 3000
    t = np.arange(n) * DT
    acc = np.array([0.0, 0.8, -0.3])
    drogue = np.stack([200.0 * t + 2.0, 0.5 * acc[1] * t * t, 0.5 * acc[2] * t * t], 1)
    cg = np.stack([200.0 * t, np.zeros(n), np.zeros(n)], 1)
    v = np.tile([200.0, 0.0, 0.0], (n, 1))
    rel = _held_delayed(drogue - cg, 3, 2)
    est = _acceleration_estimate(scn, cg, v, rel)
    np.testing.assert_allclose(est[-500:], np.tile(acc, (500, 1)), atol=1e-3)
    _, d1, _ = _feed(scn, cg, drogue, cg, rel, v)
    _, d2, _ = _feed(scn.with_updates(navigation={"drogue_accel_model": "pendulum"}), cg, drogue, cg, rel, v)
    assert np.array_equal(d1, d2)


@pytest.mark.parametrize("heading", ["north", "east"])
def test_pendulum_filter_recovers_the_swing_of_its_own_mode(heading):
    """A drogue trailing at 200 m/s (north or east) and swinging 0.2 m sideways and 0.1 m
    vertically at the model's own undamped modes about an offset centre, seen 60 ms late at
    25 Hz without noise: the model is exact, so the estimate converges to the true
    acceleration -w^2 (p - c) across the track and vertically, with no delay, and to 0 along
    the track (the formation's speed is the centre's, not a swing)."""
    scn = _scn(relative_navigation={"noise": [0.0] * 3, "delay_s": 0.06, "rate_hz": 25.0}).with_updates(
        navigation={"drogue_mode_damping": 0.0})
    w = np.array(scn.navigation.drogue_mode_radps)
    n = 6000
    t = np.arange(n) * DT
    along, across = (0, 1) if heading == "north" else (1, 0)
    amp = np.zeros(3)
    amp[across], amp[2] = 0.2, 0.1
    drogue = np.zeros((n, 3))
    drogue[:, along] = 200.0 * t + 2.0
    drogue[:, across] = 0.5 + amp[across] * np.sin(w[across] * t)
    drogue[:, 2] = -0.3 + amp[2] * np.cos(w[2] * t)
    acc = np.zeros((n, 3))
    acc[:, across] = -(w[across] ** 2) * (drogue[:, across] - 0.5)
    acc[:, 2] = -(w[2] ** 2) * (drogue[:, 2] + 0.3)
    cg = np.zeros((n, 3))
    cg[:, along] = 200.0 * t
    v = np.zeros((n, 3))
    v[:, along] = 200.0
    est = _acceleration_estimate(scn, cg, v, _held_delayed(drogue - cg, 3, 2))
    for ax in (across, 2):
        err = est[-1000:, ax] - acc[-1000:, ax]
        assert np.sqrt(np.mean(err ** 2)) < 0.02 * amp[ax] * w[ax] ** 2
    assert np.abs(est[-1000:, along]).max() < 1e-3


def test_the_pendulum_mode_is_that_of_the_hose_drogue_model():
    """The data's drogue mode against the simulated drogue: a least-squares fit of
    a = c0 + c1 p + c2 v to the true drogue motion of three case2-moderate-real runs pooled
    (turbulence seeds 6030-6032, none of those the value was read from, 6000-6002) finds
    w = sqrt(-c1) within 10 % of it, sideways and vertically."""
    import aardock

    nav = load_scenario("case2-moderate-real").navigation
    rows = {1: [], 2: []}
    for seed in (6030, 6031, 6032):
        scn = load_scenario("case2-moderate-real-bhosm-tuned").with_updates(flows={"seed": seed})
        ds = aardock.simulate(scn, "bhosm")
        t = ds["time"].values
        m = t >= 20.0
        for ax, col in ((1, "drogue_east"), (2, "drogue_down")):
            x = ds[col].values
            dx = np.gradient(x, DT)
            a = np.gradient(dx, DT)
            # one offset per run (each run its own centre), one mode for all
            rows[ax].append((x[m] - x[m].mean(), dx[m], a[m] - a[m].mean()))
    for ax in (1, 2):
        X = np.concatenate([np.stack([p, v], 1) for p, v, _ in rows[ax]])
        y = np.concatenate([a for _, _, a in rows[ax]])
        c, *_ = np.linalg.lstsq(X, y, rcond=None)
        assert abs(np.sqrt(-c[0]) / nav.drogue_mode_radps[ax] - 1.0) < 0.10, (ax, np.sqrt(-c[0]))
