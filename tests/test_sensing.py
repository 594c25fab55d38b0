"""The sensing stage: ideal sensors reproduce the truth; noise, bias, latency and update rate
of a long record match their configured values."""

from __future__ import annotations

import numpy as np
import pytest

from aardock.sensing.measurement import MEASUREMENT
from aardock.sensing.sensors import N_TRUTH, SENSOR_NAMES, sense, sensor_noise, sensor_params, store_truth


def _scn(**sensors):
    from aardock.io.scenario import load_scenario

    return load_scenario("case1-light").with_updates(sensors=sensors)


def _record(scn, n, signal):
    """Feed a known truth signal (n steps) through the sensing stage; returns the measurements."""
    sp = sensor_params(scn, scn.timing.dt_s, 9.80665)
    noise = sensor_noise(sp, n, scn.flows.seed)
    ring = np.zeros((int(sp[0]["delay_steps"].max()) + 1, N_TRUTH))
    meas = np.zeros(1, MEASUREMENT)
    out = np.zeros((n, 3))
    x = np.zeros(13)
    x[6] = 1.0
    for k in range(n):
        x[0:3] = signal[k]
        store_truth(sp[0], ring, k, x, 200.0, 0.01, 0.0, np.zeros(3))
        sense(sp[0], ring, k, k * scn.timing.dt_s, noise, meas[0])
        out[k] = meas[0]["position_ned"]
    return out


def test_ideal_sensors_return_the_truth_exactly():
    scn = _scn()
    assert scn.sensors.ideal
    sig = np.random.default_rng(3).standard_normal((200, 3))
    np.testing.assert_array_equal(_record(scn, 200, sig), sig)


def test_noise_and_bias_statistics_match_the_configuration():
    scn = _scn(ins_position={"noise": [0.1, 0.2, 0.05], "bias": [0.5, -0.3, 0.0]})
    n = 20000
    y = _record(scn, n, np.zeros((n, 3)))
    np.testing.assert_allclose(y.mean(axis=0), [0.5, -0.3, 0.0], atol=4 * 0.2 / np.sqrt(n))
    np.testing.assert_allclose(y.std(axis=0), [0.1, 0.2, 0.05], rtol=0.03)


def test_latency_delays_by_whole_steps_and_rate_holds_between_updates():
    scn = _scn(ins_position={"delay_s": 0.06, "rate_hz": 10.0})  # 3 steps late, every 5 steps
    n = 100
    sig = np.repeat(np.arange(n, dtype=float)[:, None], 3, axis=1)
    y = _record(scn, n, sig)[:, 0]
    for k in range(n):
        last_update = k - k % 5
        assert y[k] == max(0, last_update - 3), k


def test_every_sensor_is_named_in_the_scenario():
    scn = _scn()
    for name in SENSOR_NAMES:
        assert getattr(scn.sensors, name).delay_s == 0.0


def test_controller_wind_comes_from_measurements_not_the_flow_field(short_light):
    """With ideal sensors the controller's wind estimate (INS and air data) equals the true wind
    to round-off; with a biased air-data alpha it does not (so it is not the truth passed in)."""
    from aardock.sim import simulate

    res = simulate(short_light, "bhosm")
    w, west = res.column("wind"), res.column("wind_estimate")
    assert np.max(np.abs(w - west)) < 1e-9
    biased = short_light.with_updates(sensors={"air_data": {"bias": [0.0, 0.002, 0.0]}})
    res_b = simulate(biased, "bhosm")
    assert np.max(np.abs(res_b.column("wind") - res_b.column("wind_estimate"))) > 0.2


def test_bias_random_walk_grows_as_w_squared_t():
    """var(b(t)) = w^2 t for a random walk of intensity w (units/sqrt(s)): over many
    independent seeds, the spread of the error at time t matches, and its mean stays 0."""
    w, n = 0.02, 501
    ends, mids = [], []
    for seed in range(400):
        scn = _scn(ins_position={"bias_walk": [w, 0.0, 0.0]}).with_updates(flows={"seed": seed})
        y = _record(scn, n, np.zeros((n, 3)))[:, 0]
        ends.append(y[-1])
        mids.append(y[250])
        assert y[0] == 0.0
    dt = 0.02
    for vals, k in ((ends, n - 1), (mids, 250)):
        expected = w * np.sqrt(k * dt)
        assert np.std(vals) == pytest.approx(expected, rel=0.1)
        assert abs(np.mean(vals)) < 4 * expected / np.sqrt(400)


def test_first_order_lag_follows_the_exact_discrete_response():
    """A step through a first-order lag tau, sampled each dt: y_k = 1 - exp(-k dt / tau)
    (the exact response of the lag to a held input), independent of the code's recursion."""
    scn = _scn(ins_position={"lag_s": [0.1, 0.5, 0.0]})
    n = 100
    sig = np.ones((n, 3))
    sig[0] = 0.0  # steady at 0 before the step
    y = _record(scn, n, sig)
    k = np.arange(n)
    dt = scn.timing.dt_s
    for c, tau in ((0, 0.1), (1, 0.5)):
        expected = np.where(k == 0, 0.0, 1.0 - np.exp(-k * dt / tau))
        np.testing.assert_allclose(y[:, c], expected, atol=1e-12)
    np.testing.assert_array_equal(y[:, 2], sig[:, 2])


def test_relative_navigation_noise_grows_with_range():
    """sigma = noise + noise_per_m * range: at two ranges the measured spread matches."""
    from aardock.sensing.sensors import N_CHANNELS

    scn = _scn(relative_navigation={"noise": [0.01, 0.01, 0.01], "noise_per_m": 0.002})
    sp = sensor_params(scn, scn.timing.dt_s, 9.80665)
    n = 20000
    noise = sensor_noise(sp, n, 4)
    assert noise.shape[1] == N_CHANNELS + 3
    for rng_m in (2.0, 20.0):
        ring = np.zeros((1, N_TRUTH))
        meas = np.zeros(1, MEASUREMENT)
        x = np.zeros(13)
        x[6] = 1.0
        rel = np.array([rng_m, 0.0, 0.0])
        out = np.zeros((n, 3))
        for k in range(n):
            store_truth(sp[0], ring, k, x, 200.0, 0.0, 0.0, rel)
            sense(sp[0], ring, k, 0.0, noise, meas[0])
            out[k] = meas[0]["drogue_rel_ned"] - rel
        np.testing.assert_allclose(out.std(axis=0), 0.01 + 0.002 * rng_m, rtol=0.03)


def test_sensor_model_file_values_and_scenario_overrides():
    import aardock.sensing.spec as spec

    scn = _scn(model="realistic-receiver", air_data={"delay_s": 0.1})
    base = spec.load_sensor_data("realistic-receiver")
    assert scn.sensors.air_data.delay_s == 0.1
    assert scn.sensors.air_data.noise == base["air_data"].noise
    assert scn.sensors.relative_navigation == base["relative_navigation"]
    assert not scn.sensors.ideal


@pytest.mark.parametrize("bad, msg", [
    ({"model": "nope"}, "unknown sensor model 'nope'"),
    ({"attitude": {"lag_s": [0.1, 0, 0]}}, "attitude.lag_s"),
    ({"imu_rates": {"noise_per_m": 0.1}}, "imu_rates.noise_per_m"),
    ({"air_data": {"lag_s": [-1, 0, 0]}}, "lag_s must be >= 0"),
])
def test_bad_sensor_settings_are_named(bad, msg):
    with pytest.raises(ValueError, match=msg.replace(".", r"\.").replace("(", r"\(")):
        _scn(**bad)


def test_attitude_error_tilts_the_body_velocity_but_not_the_ned_velocity():
    """A GPS-aided INS measures the NED velocity; its body-axis velocity is that vector resolved
    with its own attitude. With only a heading bias, C(q_meas) v_body_meas must give the true
    NED velocity back (round-off), while v_body_meas differs from the true body velocity by the
    bias rotation: for a 1e-3 rad heading error at 200 m/s, a 0.2 m/s side component. (Before,
    the body velocity was measured and rotated with the biased attitude, so the controller saw
    a 0.2 m/s cross-track velocity that does not exist.)"""
    from aardock.receiver.frames import dcm_body_to_ned, quat_from_euler

    psi_err = 1e-3
    scn = _scn(attitude={"bias": [0.0, 0.0, psi_err]})
    sp = sensor_params(scn, scn.timing.dt_s, 9.80665)
    noise = sensor_noise(sp, 1, scn.flows.seed)
    ring = np.zeros((int(sp[0]["delay_steps"].max()) + 1, N_TRUTH))
    meas = np.zeros(1, MEASUREMENT)
    x = np.zeros(13)
    quat_from_euler(0.05, 0.03, 0.4, x[6:10])
    x[3:6] = [199.0, 1.5, 9.0]
    store_truth(sp[0], ring, 0, x, 200.0, 0.045, 0.0, np.zeros(3))
    sense(sp[0], ring, 0, 0.0, noise, meas[0])
    C_true, C_meas = np.zeros((3, 3)), np.zeros((3, 3))
    dcm_body_to_ned(x[6:10], C_true)
    dcm_body_to_ned(meas[0]["attitude_quat"], C_meas)
    v_ned = C_true @ x[3:6]
    np.testing.assert_allclose(meas[0]["velocity_ned"], v_ned, atol=1e-12)
    np.testing.assert_allclose(C_meas @ meas[0]["velocity_body"], v_ned, atol=1e-11)
    side = np.linalg.norm(meas[0]["velocity_body"] - x[3:6])
    assert side == pytest.approx(psi_err * np.linalg.norm(x[3:6]), rel=0.05)


def test_late_ned_velocity_resolved_with_the_latest_attitude_is_the_current_body_velocity():
    """Why the body-axis velocity combines the latest NED velocity with the latest attitude: a
    receiver pitching at 0.2 rad/s in straight flight (constant NED velocity), the INS velocity
    40 ms late at 25 Hz. Resolved with the current attitude, the late NED velocity gives the
    current body velocity exactly (the velocity has not turned); resolved with the attitude of
    its own epoch it would lag the body's rotation by up to 60 ms, V q 0.06 = 2.4 m/s here."""
    from aardock.receiver.frames import dcm_body_to_ned, quat_from_euler

    scn = _scn(ins_velocity={"delay_s": 0.04, "rate_hz": 25.0})
    dt = scn.timing.dt_s
    sp = sensor_params(scn, dt, 9.80665)
    noise = sensor_noise(sp, 1, scn.flows.seed)
    ring = np.zeros((int(sp[0]["delay_steps"].max()) + 1, N_TRUTH))
    meas = np.zeros(1, MEASUREMENT)
    v_ned = np.array([200.0, 3.0, -1.0])
    x, C = np.zeros(13), np.zeros((3, 3))
    quats, worst_epoch = [], 0.0
    for k in range(60):
        quat_from_euler(0.02, 0.03 + 0.2 * k * dt, 0.1, x[6:10])
        dcm_body_to_ned(x[6:10], C)
        x[3:6] = C.T @ v_ned
        quats.append(x[6:10].copy())
        store_truth(sp[0], ring, k, x, 200.0, 0.04, 0.0, np.zeros(3))
        sense(sp[0], ring, k, k * dt, noise, meas[0])
        if k >= 5:
            np.testing.assert_allclose(meas[0]["velocity_body"], x[3:6], atol=1e-9)
            epoch = k - k % 2 - 2  # the held sample's epoch: refreshed every 2 steps, 2 steps late
            dcm_body_to_ned(quats[epoch], C)
            worst_epoch = max(worst_epoch, float(np.linalg.norm(C.T @ v_ned - x[3:6])))
    assert worst_epoch > 1.5


def test_the_accelerometers_draw_from_a_stream_of_their_own():
    """Adding the accelerometers' noise and bias walk leaves every other sensor's pre-drawn errors
    (stream (seed, 7)) bitwise as they were; the accelerometers' own columns come from stream
    (seed, 8) and have the stated sigma."""
    from aardock.sensing.sensors import N_CHANNELS, SENSOR_NAMES

    others = _scn(ins_velocity={"noise": [0.01] * 3, "bias_walk": [0.001] * 3},
                  relative_navigation={"noise": [0.02] * 3, "noise_per_m": 0.001})
    accel = others.with_updates(sensors={"imu_accel": {"noise": [1e-3] * 3, "bias_walk": [1e-4] * 3}})
    a = sensor_noise(sensor_params(others, 0.02, 9.80665), 5000, 11)
    b = sensor_noise(sensor_params(accel, 0.02, 9.80665), 5000, 11)
    i = 3 * SENSOR_NAMES.index("imu_accel")
    keep = np.r_[0:i, N_CHANNELS:N_CHANNELS + 3]
    np.testing.assert_array_equal(a[:, keep], b[:, keep])
    # and they are the draws of the six sensors before the accelerometers were added, rebuilt here
    # from stream (seed, 7) alone: 18 unit columns, then 18 walk steps
    sp = sensor_params(others, 0.02, 9.80665)[0]
    rng7 = np.random.default_rng([11, 7])
    unit7 = rng7.standard_normal((5000, i))
    steps7 = rng7.standard_normal((5000, i))
    steps7[0] = 0.0
    old = unit7 * sp["sigma"][:i] + np.cumsum(steps7, axis=0) * (sp["bias_walk"][:i] * np.sqrt(0.02))
    np.testing.assert_array_equal(b[:, :i], old)
    np.testing.assert_array_equal(b[:, N_CHANNELS:], unit7[:, 15:18])
    assert np.all(a[:, i:i + 3] == 0.0)
    rng = np.random.default_rng([11, 8])
    unit = rng.standard_normal((5000, 3))
    steps = rng.standard_normal((5000, 3))
    steps[0] = 0.0  # the walk starts at 0
    walk = np.cumsum(steps, axis=0) * 1e-4 * np.sqrt(0.02)
    np.testing.assert_allclose(b[:, i:i + 3], unit * 1e-3 + walk, rtol=0, atol=1e-15)


def test_the_accelerometers_report_the_velocity_increment_over_their_own_sample():
    """At dt = 0.01 s with 50 Hz accelerometers (a sample every h = 2 steps) the specific force
    of a sample is the increment over those two steps: v_(k-2) + 2 dt (C_k f_k + g) = v_k on a
    turning, climbing trajectory (the aided velocity integrates it over the filter's 20 ms step);
    the increment over the last step alone would miss it by the velocity's curvature."""
    from aardock.receiver.frames import dcm_body_to_ned, quat_from_euler
    from aardock.sensing.sensors import ring_size

    dt, g = 0.01, 9.80665
    scn = _scn(imu_accel={"rate_hz": 50.0}).with_updates(timing={"dt_s": dt})
    sp = sensor_params(scn, dt, g)
    assert sp[0]["hold_steps"][6] == 2
    noise = sensor_noise(sp, 1, scn.flows.seed)
    ring = np.zeros((ring_size(sp), N_TRUTH))
    meas = np.zeros(1, MEASUREMENT)
    n = 400
    t = np.arange(n) * dt
    v = np.stack([200.0 + 2.0 * np.sin(0.7 * t), 15.0 * np.sin(0.9 * t), -3.0 * np.cos(1.1 * t)], axis=1)
    x, C = np.zeros(13), np.zeros((3, 3))
    worst, last_step = 0.0, 0.0
    for k in range(n):
        quat_from_euler(0.5 * np.sin(0.9 * t[k]), 0.05, 0.3 * t[k] / 30, x[6:10])
        dcm_body_to_ned(x[6:10], C)
        x[3:6] = C.T @ v[k]
        store_truth(sp[0], ring, k, x, 200.0, 0.01, 0.0, np.zeros(3))
        sense(sp[0], ring, k, t[k], noise, meas[0])
        if k >= 2 and k % 2 == 0:
            a = C @ meas[0]["specific_force_body"] + np.array([0.0, 0.0, g])
            worst = max(worst, float(np.max(np.abs(v[k - 2] + 2 * dt * a - v[k]))))
            # the one-step increment (v_k - v_(k-1)) / dt integrated over the two steps misses by
            # the second difference of the velocity
            last_step = max(last_step, float(np.max(np.abs(v[k] - 2 * v[k - 1] + v[k - 2]))))
    assert worst < 1e-9
    assert last_step > 1e-4  # a miss the check above would have seen
