"""The sensing stage: truth -> measurement record, per sensor noise, bias, delay and rate.

Seven sensors, three channels each (``SENSOR_NAMES``): INS/GPS position [m], INS/GPS NED
velocity [m/s] (resolved in body axes with the *measured* attitude, as an INS computes it, so
that an attitude error tilts the body-axis velocity but leaves the GPS-aided NED velocity
alone: Groves, Principles of GNSS, Inertial, and Multisensor Integrated Navigation Systems,
2nd ed., 2013: its INS error model keeps velocity and attitude errors as separate states), attitude
[rad, a small rotation vector applied to the true quaternion],
IMU body rates [rad/s], air data [airspeed m/s, alpha rad, beta rad], relative navigation to
the drogue [m, NED] and the IMU's accelerometers [specific force, body axes, m/s^2]. The true
specific force of step k is the inertial acceleration over the accelerometers' sample interval
(h = their hold_steps steps) less gravity, resolved in the body axes of step k,

    f_k = C_k^T ((v_k - v_(k-h)) / (h dt) - g),   g = [0, 0, g] (NED),

the velocity increment an integrating (delta-v) accelerometer reports over its sample interval
(Groves 2013, sec. 4.1: the IMU outputs specific-force increments; the attitude's turn within
one interval, sculling, is left out), so that v_(k-h) + h dt (C_k f_k + g) is v_k exactly (at
the realistic 50 Hz and dt = 0.02 s, h = 1: over the step). Each
sensor's output is

    y_k = s_f(t_k - delay) + bias + b_k + (sigma + kappa r) n_k,   n_k ~ N(0, 1),

refreshed every ``hold_steps`` steps and held in between (a zero-order hold at the sensor's own
update rate). s_f is the true signal through an optional first-order lag (time constant tau,
discretised exactly for a signal held over the step: s_f,k = a s_f,k-1 + (1 - a) s_k,
a = exp(-dt/tau)); b_k is a bias random walk, b_k = w sqrt(dt) sum_j m_j with m_j ~ N(0, 1), so
that var(b) grows as w^2 t; kappa r is the relative-navigation noise growing with the range r
to the drogue. The draws n and m are made once per run from the scenario seed (stream (seed, 7);
the accelerometers, added later, draw from a stream of their own, (seed, 8), so that the other
sensors' errors are those they had before) and tabulated with the walk already summed
(``sensor_noise``). The table has a row per controller sample, not per step: the output of
step k draws row k // noise_every (``noise_every`` = the loop steps per controller sample, 1 in
every shipped scenario), so a run at half the step with the same controller rate meets the same
draws at the same times (the dt test's realistic world), and the walk's increments are those of
the controller's period. With every term zero (the
default) the sensor is ideal: the paper's world. Delays are whole steps, kept in a ring buffer
of the (lagged) true signals; nothing is allocated in the loop.
"""

from __future__ import annotations

import math

import numpy as np

from ..compiled import kernel
from ..records import Field, dtype_of

SENSOR_NAMES = ("ins_position", "ins_velocity", "attitude", "imu_rates", "air_data",
                "relative_navigation", "imu_accel")
N_SENSORS = 7
N_CHANNELS = 3 * N_SENSORS
# truth row layout in the ring buffer: position 3, NED velocity 3, quaternion 4, rates 3,
# air data 3, drogue relative 3, specific force 3 (body), then the unlagged NED velocity 3 that
# the next step's specific force differences against
N_TRUTH = 25
_TRUTH_START = (0, 3, 6, 10, 13, 16, 19)
_RAW_VELOCITY = 22

# the relative-navigation sensor's channels (its noise grows with range)
REL_NAV = 5
REL_NAV_CHANNELS = slice(3 * REL_NAV, 3 * REL_NAV + 3)
ACCEL = 6
# the channels drawn from stream (seed, 7), as before the accelerometers were added
_FIRST_CHANNELS = 3 * ACCEL
# noise table columns: N_CHANNELS additive errors (walk + sigma n), then the 3 unit draws n of
# the relative-navigation channels (scaled by kappa r in the loop)
N_NOISE_COLUMNS = N_CHANNELS + 3

SENSOR_PARAMS = dtype_of((
    Field("sigma", (N_CHANNELS,), "sensor", "noise standard deviation per channel"),
    Field("bias", (N_CHANNELS,), "sensor", "constant bias per channel"),
    Field("bias_walk", (N_CHANNELS,), "sensor/s^0.5", "bias random-walk intensity per channel"),
    Field("lag_coef", (N_CHANNELS,), "1", "first-order lag factor exp(-dt/tau) per channel (0: none)"),
    Field("noise_per_m", (), "1", "relative-navigation noise sigma per metre of range"),
    Field("dt_s", (), "s", "step of the sensing stage"),
    Field("g_mps2", (), "m/s^2", "gravity, for the accelerometers' specific force"),
    Field("delay_steps", (N_SENSORS,), "1", "latency in controller steps", "i8"),
    Field("hold_steps", (N_SENSORS,), "1", "update period in controller steps (>= 1)", "i8"),
    Field("noise_every", (), "1", "loop steps per row of the noise table (the controller's sample)", "i8"),
))


def sensor_params(scn, dt_s: float, g_mps2: float, noise_every: int = 1) -> np.ndarray:
    """The sensor record from the scenario's ``sensors`` section (see config.Sensors);
    ``noise_every``: loop steps per row of the noise table (the module docstring)."""
    if isinstance(noise_every, bool) or not isinstance(noise_every, int) or noise_every < 1:
        raise ValueError(f"noise_every = {noise_every!r} must be an integer >= 1 (loop steps per controller sample)")
    rec = np.zeros(1, SENSOR_PARAMS)
    r = rec[0]
    r["dt_s"] = dt_s
    r["noise_every"] = noise_every
    r["g_mps2"] = g_mps2
    for i, name in enumerate(SENSOR_NAMES):
        ch = getattr(scn.sensors, name)
        c = slice(3 * i, 3 * i + 3)
        r["sigma"][c] = ch.noise
        r["bias"][c] = ch.bias
        r["bias_walk"][c] = ch.bias_walk
        r["lag_coef"][c] = [math.exp(-dt_s / tau) if tau > 0 else 0.0 for tau in ch.lag_s]
        r["delay_steps"][i] = int(round(ch.delay_s / dt_s))
        r["hold_steps"][i] = 1 if ch.rate_hz is None else max(1, int(round(1.0 / (ch.rate_hz * dt_s))))
    r["noise_per_m"] = scn.sensors.relative_navigation.noise_per_m
    return rec


def noise_rows(rec: np.ndarray, n_steps: int) -> int:
    """Rows of the noise table for a run of n_steps steps (steps 0..n_steps)."""
    return n_steps // int(rec[0]["noise_every"]) + 1


def sensor_noise(rec: np.ndarray, n_rows: int, seed: int) -> np.ndarray:
    """The pre-drawn error table, (n_rows, N_NOISE_COLUMNS): per channel the bias walk (already
    summed, increments of the row's period noise_every dt) plus sigma n, then the
    relative-navigation unit draws n (see the module docstring).
    Streams of their own, (seed, 7) and for the accelerometers (seed, 8), apart from the
    turbulence. A single zero row when no sensor
    has noise or a bias walk (the loop then reads row 0 throughout)."""
    r = rec[0]
    sigma, walk = r["sigma"], r["bias_walk"]
    if not (np.any(sigma > 0) or np.any(walk > 0) or r["noise_per_m"] > 0):
        return np.zeros((1, N_NOISE_COLUMNS))
    table = np.empty((n_rows, N_NOISE_COLUMNS))
    sqdt = math.sqrt(r["dt_s"] * r["noise_every"])
    for stream, cols in ((7, slice(0, _FIRST_CHANNELS)), (8, slice(_FIRST_CHANNELS, N_CHANNELS))):
        rng = np.random.default_rng([seed, stream])
        n = cols.stop - cols.start
        unit = rng.standard_normal((n_rows, n))
        table[:, cols] = unit * sigma[cols]
        if stream == 7:
            table[:, N_CHANNELS:] = unit[:, REL_NAV_CHANNELS]
        if np.any(walk[cols] > 0):
            steps = rng.standard_normal((n_rows, n))
            steps[0] = 0.0
            table[:, cols] += np.cumsum(steps, axis=0) * (walk[cols] * sqdt)
    return table


def ring_size(rec: np.ndarray) -> int:
    """Rows of the truth ring buffer: the longest delay plus one, and at least the accelerometers'
    sample interval (the raw velocity their specific force differences against)."""
    r = rec[0]
    return max(int(r["delay_steps"].max()) + 1, int(r["hold_steps"][ACCEL]))


@kernel
def _lagged(p, prev, c, value, first):
    """One step of channel c's first-order lag from the previous ring row (none: the value)."""
    a = p.lag_coef[c]
    if a == 0.0 or first:
        return value
    return a * prev + (1.0 - a) * value


@kernel
def store_truth(p, ring, k, x, airspeed, alpha, beta, drogue_rel):
    """Write the true signals of step k, through each channel's lag, into the ring buffer row
    k mod len(ring). Step 0 starts every lag at its input (a run starts in steady flight).
    Attitude has no lag (the quaternion is not filtered channel by channel)."""
    n = ring.shape[0]
    prev = ring[(k - 1) % n]
    row = ring[k % n]
    first = k == 0
    for i in range(3):
        row[i] = _lagged(p, prev[i], i, x[i], first)
    q0, q1, q2, q3 = x[6], x[7], x[8], x[9]
    u, v, w = x[3], x[4], x[5]
    vn = (q0 * q0 + q1 * q1 - q2 * q2 - q3 * q3) * u + 2.0 * (q1 * q2 - q0 * q3) * v + 2.0 * (q1 * q3 + q0 * q2) * w
    ve = 2.0 * (q1 * q2 + q0 * q3) * u + (q0 * q0 - q1 * q1 + q2 * q2 - q3 * q3) * v + 2.0 * (q2 * q3 - q0 * q1) * w
    vd = 2.0 * (q1 * q3 - q0 * q2) * u + 2.0 * (q2 * q3 + q0 * q1) * v + (q0 * q0 - q1 * q1 - q2 * q2 + q3 * q3) * w
    row[3] = _lagged(p, prev[3], 3, vn, first)
    row[4] = _lagged(p, prev[4], 4, ve, first)
    row[5] = _lagged(p, prev[5], 5, vd, first)
    # specific force over the accelerometers' sample interval (module docstring; the raw velocity
    # of step k - h is read before row k is written, so a ring of h rows holds it); step 0
    # starts in steady flight, a = 0
    if first:
        an, ae, ad = 0.0, 0.0, 0.0
    else:
        h = p.hold_steps[ACCEL]
        j = k - h if k >= h else 0
        old = ring[j % n]
        span = (k - j) * p.dt_s
        an = (vn - old[_RAW_VELOCITY]) / span
        ae = (ve - old[_RAW_VELOCITY + 1]) / span
        ad = (vd - old[_RAW_VELOCITY + 2]) / span
    ad -= p.g_mps2
    row[_RAW_VELOCITY], row[_RAW_VELOCITY + 1], row[_RAW_VELOCITY + 2] = vn, ve, vd
    fx = (q0 * q0 + q1 * q1 - q2 * q2 - q3 * q3) * an + 2.0 * (q1 * q2 + q0 * q3) * ae + 2.0 * (q1 * q3 - q0 * q2) * ad
    fy = 2.0 * (q1 * q2 - q0 * q3) * an + (q0 * q0 - q1 * q1 + q2 * q2 - q3 * q3) * ae + 2.0 * (q2 * q3 + q0 * q1) * ad
    fz = 2.0 * (q1 * q3 + q0 * q2) * an + 2.0 * (q2 * q3 - q0 * q1) * ae + (q0 * q0 - q1 * q1 - q2 * q2 + q3 * q3) * ad
    row[19] = _lagged(p, prev[19], 18, fx, first)
    row[20] = _lagged(p, prev[20], 19, fy, first)
    row[21] = _lagged(p, prev[21], 20, fz, first)
    for i in range(4):
        row[6 + i] = x[6 + i]
    for i in range(3):
        row[10 + i] = _lagged(p, prev[10 + i], 9 + i, x[10 + i], first)
        row[16 + i] = _lagged(p, prev[16 + i], 15 + i, drogue_rel[i], first)
    row[13] = _lagged(p, prev[13], 12, airspeed, first)
    row[14] = _lagged(p, prev[14], 13, alpha, first)
    row[15] = _lagged(p, prev[15], 14, beta, first)


@kernel
def _rotate_small(q, rx, ry, rz, out):
    """out = q * dq(r): the quaternion q rotated by the small body-axis rotation vector r [rad]."""
    ang = math.sqrt(rx * rx + ry * ry + rz * rz)
    if ang > 0.0:
        s = math.sin(0.5 * ang) / ang
        w, x, y, z = math.cos(0.5 * ang), rx * s, ry * s, rz * s
    else:
        w, x, y, z = 1.0, 0.0, 0.0, 0.0
    out[0] = q[0] * w - q[1] * x - q[2] * y - q[3] * z
    out[1] = q[0] * x + q[1] * w + q[2] * z - q[3] * y
    out[2] = q[0] * y - q[1] * z + q[2] * w + q[3] * x
    out[3] = q[0] * z + q[1] * y - q[2] * x + q[3] * w


@kernel
def sense(p, ring, k, t, noise, meas):
    """Update the measurement record at step k from the ring buffer (after ``store_truth``).

    A sensor refreshes when k is a multiple of its hold_steps and otherwise keeps its last
    output. noise: (rows, N_NOISE_COLUMNS) pre-drawn noise; a single row means noise-free.
    """
    n = ring.shape[0]
    nk = k // p.noise_every if noise.shape[0] > 1 else 0
    for s in range(N_SENSORS):
        if k % p.hold_steps[s] != 0:
            continue
        j = k - p.delay_steps[s]
        if j < 0:
            j = 0
        row = ring[j % n]
        c = 3 * s
        e0 = p.bias[c] + noise[nk, c]
        e1 = p.bias[c + 1] + noise[nk, c + 1]
        e2 = p.bias[c + 2] + noise[nk, c + 2]
        if s == REL_NAV and p.noise_per_m > 0.0:
            k_r = p.noise_per_m * np.sqrt(row[16] ** 2 + row[17] ** 2 + row[18] ** 2)
            e0 += k_r * noise[nk, N_CHANNELS]
            e1 += k_r * noise[nk, N_CHANNELS + 1]
            e2 += k_r * noise[nk, N_CHANNELS + 2]
        if s == 0:
            meas.position_ned[0], meas.position_ned[1], meas.position_ned[2] = row[0] + e0, row[1] + e1, row[2] + e2
        elif s == 1:
            meas.velocity_ned[0], meas.velocity_ned[1], meas.velocity_ned[2] = row[3] + e0, row[4] + e1, row[5] + e2
        elif s == 2:
            _rotate_small(row[6:10], e0, e1, e2, meas.attitude_quat)
        elif s == 3:
            meas.body_rates[0], meas.body_rates[1], meas.body_rates[2] = row[10] + e0, row[11] + e1, row[12] + e2
        elif s == 4:
            meas.airspeed_mps, meas.alpha_rad, meas.beta_rad = row[13] + e0, row[14] + e1, row[15] + e2
        elif s == REL_NAV:
            for i in range(3):
                meas.drogue_rel_ned[i] = row[16 + i] + (e0 if i == 0 else (e1 if i == 1 else e2))
        else:
            f = meas.specific_force_body
            f[0], f[1], f[2] = row[19] + e0, row[20] + e1, row[21] + e2
    # the body-axis velocity: the latest NED velocity resolved with the latest measured attitude,
    # v_b = C^T v_n, as the navigation computer combines the INS's newest outputs. The velocity's
    # direction turns slowly (path rates of a few 0.01 rad/s) while the body rotates fast, so this
    # is the better estimate of the *current* body velocity (alpha_k, beta_k): exact for a
    # constant NED velocity whatever the body does, where the attitude of the velocity's own,
    # older epoch lags the rotation by the latency (tests/test_sensing.py, "late_ned_velocity");
    # and C v_b gives the NED velocity back, so chi and gamma stay consistent with it
    q0, q1, q2, q3 = meas.attitude_quat[0], meas.attitude_quat[1], meas.attitude_quat[2], meas.attitude_quat[3]
    vn, ve, vd = meas.velocity_ned[0], meas.velocity_ned[1], meas.velocity_ned[2]
    meas.velocity_body[0] = ((q0 * q0 + q1 * q1 - q2 * q2 - q3 * q3) * vn + 2.0 * (q1 * q2 + q0 * q3) * ve
                             + 2.0 * (q1 * q3 - q0 * q2) * vd)
    meas.velocity_body[1] = (2.0 * (q1 * q2 - q0 * q3) * vn + (q0 * q0 - q1 * q1 + q2 * q2 - q3 * q3) * ve
                             + 2.0 * (q2 * q3 + q0 * q1) * vd)
    meas.velocity_body[2] = (2.0 * (q1 * q3 + q0 * q2) * vn + 2.0 * (q2 * q3 - q0 * q1) * ve
                             + (q0 * q0 - q1 * q1 - q2 * q2 + q3 * q3) * vd)
    meas.t = t
