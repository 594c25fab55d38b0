"""The navigation filter: measurement record in, filtered measurement record out.

Shared by every controller (the loop runs it between the sensing stage and the controller), so
a comparison of controllers in the realistic world compares control laws, not how each copes
with raw sensor data. Off (``[navigation] filter = "none"``, the paper's world) it copies the
measurement unchanged. On (``"kalman"``) it replaces two fields:

**CG position** (``position_ned``): a complementary filter of the INS velocity (smooth, current)
and the INS position (noisy, late, held): with v_ned the INS's NED velocity,

    p^_k = p^_(k-1) + dt v_ned,   and at each new position sample y (delay d steps, hold h):
    p^_k += g (y - p^_(k-d)),      g = k_p h dt,

i.e. a first-order crossover at k_p rad/s between the two sensors, the residual formed against
the estimate of the time the sample was taken (kept in a ring of past estimates).

**CG velocity** (``velocity_ned``, ``velocity_body``; only with ``velocity_crossover_radps`` =
k_v > 0): the same complementary filter one derivative down, between the accelerometers'
specific force f (body axes, resolved with the measured attitude C) and the INS velocity:

    v^_k = v^_(k-1) + dt (C f_k + g),   and at each new velocity sample y (delay d, hold h):
    v^_k += k_v h dt (y - v^_(k-d)).

The INS velocity's white noise then reaches the controller filtered to below k_v, and the
position filter propagates with v^. A constant error of the acceleration C f + g leaves a steady
velocity error of that error over k_v: an accelerometer bias b gives b / k_v, an attitude error
d_theta tilts gravity into g d_theta / k_v (with the realistic sensors' 0.01 deg, 1.7e-3 m/s^2,
seven times the 25 micro-g bias, so 1.7 mm/s at k_v = 1 rad/s). Off, the INS velocity passes as
measured.

**Drogue** (``drogue_rel_ned``): per NED axis a constant-velocity Kalman filter of the drogue's
absolute position, white acceleration of spectral density q (Bar-Shalom, Li & Kirubarajan,
*Estimation with Applications to Tracking and Navigation*, sec. 6.2.2):

    F = [[1, dt], [0, 1]],   Q = q [[dt^3/3, dt^2/2], [dt^2/2, dt]].

A relative-navigation sample taken tau = d dt ago is the drogue at t - tau, i.e. the probe's
estimated position then plus the measured relative vector. Under the model with no noise
x(t - tau) = F(-tau) x(t), so the sample updates the current state with H = [1, -tau] and
R = sigma^2 (the delayed-measurement update without a state history). The controller receives
drogue^(t) - probe^(t), and the filter's drogue velocity (``drogue_vel_ned``, the second state;
a cascade controller uses it with ``[controller.gains] drogue_rate = "navigation"``). The filter
uses the sensors' nominal specification (latency, rate, noise: the scenario's ``[sensors]``),
never the truth.

**Drogue acceleration** (``drogue_acc_ned``): beside it, on the same samples, a Kalman filter
per NED axis of a four-state linear model of the drogue (``drogue_acceleration_model``,
discretised exactly), updated with the delayed sample's row H (x(t - tau) = e^(-A tau) x(t),
the first row). ``[navigation] drogue_accel_model``:

- "pendulum": the drogue a lightly damped oscillator about a centre c that moves with the
  formation, driven by white forcing: dv/dt = -w^2 (p - c) - 2 z w (v - c') + forcing, whose
  acceleration estimate is the model's -w^2 (p^ - c^) - 2 z w (v^ - c'^) (no differentiation
  of the noisy measurement). The trailed hose-drogue swings at its own pendulum mode, and
  turbulence drives it there: in our hose model a least-squares fit of a = c0 + c1 p + c2 v to
  the drogue's sideways and vertical motion in moderate turbulence explains about half of its
  acceleration's variance (``Navigation`` gives the fit behind w; the test refits it).
- "constant-acceleration": white jerk of density q_j (the Wiener-process acceleration model,
  Bar-Shalom, Li & Kirubarajan sec. 6.2.3), whose third state is the acceleration.

A cascade controller feeds the estimate forward with ``[controller.gains] drogue_accel =
"navigation"`` (instead of differentiating the filter's velocity, which steps at each
relative-navigation sample, with a TD). It delivers only the acceleration: the position and
velocity the controllers receive stay the constant-velocity filter's, so a controller that does
not ask for the acceleration flies exactly as without it.
"""

from __future__ import annotations

import numpy as np

from ..compiled import kernel
from ..receiver.frames import dcm_body_to_ned
from ..records import Field, dtype_of

# ring of past estimates: the longest latency the filter compensates, in filter steps (the
# controller's samples: the filter steps with the controller, ``navigation_params``)
HISTORY = 32
N_ACC = 4  # states of the drogue acceleration model per axis (drogue_acceleration_model)

NAV_PARAMS = dtype_of((
    Field("enabled", (), "1", "1: filter on; 0: the measurement passes unchanged"),
    Field("dt_s", (), "s", "step of the filter (the controller's sample period)"),
    Field("every_steps", (), "1", "loop steps per filter step (the controller's, filter on; 1 off)", "i8"),
    Field("k_position", (), "rad/s", "crossover of the CG-position complementary filter"),
    Field("position_delay_steps", (), "1", "nominal INS-position latency", "i8"),
    Field("position_hold_steps", (), "1", "nominal INS-position update period (>= 1)", "i8"),
    Field("rel_delay_steps", (), "1", "nominal relative-navigation latency", "i8"),
    Field("rel_hold_steps", (), "1", "nominal relative-navigation update period (>= 1)", "i8"),
    Field("accel_psd", (), "m2/s3", "white-acceleration spectral density q of the drogue model"),
    Field("acc_F", (3, N_ACC, N_ACC), "", "per NED axis: one-step transition of the drogue acceleration model"),
    Field("acc_Q", (3, N_ACC, N_ACC), "", "per NED axis: its one-step process-noise covariance"),
    Field("acc_H", (3, N_ACC), "", "per NED axis: the delayed sample's row, p(t - tau) = H x(t) (first row of "
          "e^(-A tau))"),
    Field("acc_C", (3, N_ACC), "", "per NED axis: the acceleration as a row of the state, a = C x"),
    Field("acc_init", (3,), "", "the last two states at the first sample, per unit of the drogue position and "
          "velocity (0 or 1)"),
    Field("acc_P0", (3, N_ACC), "", "per NED axis: the diagonal of the covariance at the first sample"),
    Field("rel_sigma_m", (3,), "m", "nominal relative-navigation noise sigma per NED axis"),
    Field("probe_body_m", (3,), "m", "probe tip in body axes (the controller's aircraft data)"),
    Field("station_tau_s", (), "s", "pre-contact station alignment time constant (0: fixed NED station)"),
    Field("k_velocity", (), "rad/s", "crossover of the accelerometer-aided velocity filter (0: off)"),
    Field("velocity_delay_steps", (), "1", "nominal INS-velocity latency", "i8"),
    Field("velocity_hold_steps", (), "1", "nominal INS-velocity update period (>= 1)", "i8"),
    Field("g_mps2", (), "m/s^2", "gravity (specific force to acceleration)"),
))

NAV_STATE = dtype_of((
    Field("k", (), "1", "samples filtered so far", "i8"),
    Field("position", (3,), "m", "estimated CG position, NED"),
    Field("position_history", (HISTORY, 3), "m", "past CG-position estimates (ring)"),
    Field("probe_history", (HISTORY, 3), "m", "past probe-tip estimates (ring)"),
    Field("drogue", (3, 2), "m, m/s", "drogue position and velocity per NED axis"),
    Field("drogue_cov", (3, 2, 2), "", "drogue covariance per NED axis"),
    Field("drogue_acc_x", (3, N_ACC), "m, m/s, *", "state of the drogue acceleration model per NED axis: "
          "position, velocity, then the acceleration (constant acceleration; the last state unused) or the "
          "swing's centre and its velocity (pendulum)"),
    Field("drogue_acc_cov", (3, N_ACC, N_ACC), "", "its covariance per NED axis"),
    Field("acc_scratch", (N_ACC, N_ACC), "", "scratch: F P"),
    Field("acc_x_scratch", (N_ACC,), "", "scratch: F x, then P H^T"),
    Field("C", (3, 3), "1", "scratch: body -> NED DCM"),
    Field("v_ned", (3,), "m/s", "scratch: INS velocity in NED"),
    Field("a_ned", (3,), "m/s^2", "scratch: specific force in NED plus gravity"),
    Field("probe", (3,), "m", "scratch: estimated probe tip"),
    Field("station_arm", (2,), "m", "y-z of the probe arm R_IB p_bp latched at the first aligned sample"),
    Field("station_arm_set", (), "1", "1 once station_arm is latched"),
    Field("velocity", (3,), "m/s", "accelerometer-aided CG velocity, NED (k_velocity > 0)"),
    Field("velocity_history", (HISTORY, 3), "m/s", "past aided-velocity estimates (ring)"),
))


def navigation_params(scn, loop_dt_s: float, probe_body_m, g_mps2: float) -> np.ndarray:
    """The filter record from the scenario's ``[navigation]`` and nominal ``[sensors]``. The
    filter steps with the controller's sample (``scn.control_every`` loop steps of
    ``loop_dt_s``; the loop runs it at those steps only), so its delays and holds are counted in
    controller samples (the scenario checks that they are whole ones) and a run at half the
    step with the same controller rate filters the same samples. Off, it copies the
    measurement at every step."""
    rec = np.zeros(1, NAV_PARAMS)
    r = rec[0]
    nav, sen = scn.navigation, scn.sensors
    r["enabled"] = 1.0 if nav.filter == "kalman" else 0.0
    every = scn.control_every if nav.filter == "kalman" else 1
    r["every_steps"] = every
    dt_s = every * loop_dt_s
    r["dt_s"] = dt_s

    def steps(ch):
        hold = 1 if ch.rate_hz is None else max(1, int(round(1.0 / (ch.rate_hz * dt_s))))
        return int(round(ch.delay_s / dt_s)), hold

    r["position_delay_steps"], r["position_hold_steps"] = steps(sen.ins_position)
    r["rel_delay_steps"], r["rel_hold_steps"] = steps(sen.relative_navigation)
    r["velocity_delay_steps"], r["velocity_hold_steps"] = steps(sen.ins_velocity)
    r["k_velocity"] = nav.velocity_crossover_radps
    r["g_mps2"] = g_mps2
    for name in ("position_delay_steps", "rel_delay_steps"):
        if r[name] >= HISTORY:
            raise ValueError(f"navigation filter: a sensor latency of {r[name]} steps exceeds the "
                             f"{HISTORY - 1} steps it can compensate")
    if nav.velocity_crossover_radps > 0.0:
        acc = sen.imu_accel
        accel_loop_hold = 1 if acc.rate_hz is None else max(1, int(round(1.0 / (acc.rate_hz * loop_dt_s))))
        _check_aiding(nav, sen, r, dt_s, accel_loop_hold, every)
    gain = nav.position_crossover_radps * r["position_hold_steps"] * dt_s
    if nav.filter == "kalman" and gain >= 1.0:  # the same first-order step as the velocity's
        raise ValueError(f"navigation.position_crossover_radps = {nav.position_crossover_radps:g} with the INS "
                         f"position every {r['position_hold_steps']} steps of {dt_s:g} s gives a correction "
                         f"gain of {gain:.3g}; it must be < 1 (a lower crossover)")
    r["k_position"] = nav.position_crossover_radps
    r["accel_psd"] = nav.drogue_accel_psd
    rel = sen.relative_navigation
    r["rel_sigma_m"] = [max(s + rel.noise_per_m * scn.receiver.probe_standoff_m, nav.min_rel_sigma_m)
                        for s in rel.noise]
    r["probe_body_m"] = probe_body_m
    tau = r["rel_delay_steps"] * dt_s
    for i in range(3):
        r["acc_F"][i], r["acc_Q"][i], r["acc_H"][i], r["acc_C"][i], r["acc_init"][i], r["acc_P0"][i] = \
            drogue_acceleration_model(nav, i, dt_s, tau, float(r["rel_sigma_m"][i]))
    r["station_tau_s"] = nav.station_align_tau_s
    return rec


def _check_aiding(nav, sen, r, dt_s: float, accel_loop_hold: int, every: int) -> None:
    """What the accelerometer-aided velocity assumes, checked before a run: the INS velocity's
    latency within the ring, a discrete correction gain k_v h dt below 1 (at 1 or more the filter
    overshoots every sample: it is a stable first-order lag only below 1), and accelerometers
    whose sample interval is the filter's step (``accel_loop_hold``, in loop steps, equal to
    ``every``, the loop steps per filter step), unlagged and current: the propagation integrates
    each filter step's sample once, and a delta-v sample over another interval, a late or a
    lagged one would not integrate back to the velocity."""
    if r["velocity_delay_steps"] >= HISTORY:
        raise ValueError(f"sensors.ins_velocity.delay_s = {sen.ins_velocity.delay_s:g} s is "
                         f"{r['velocity_delay_steps']} steps: the aided velocity compensates at most "
                         f"{HISTORY - 1}")
    gain = nav.velocity_crossover_radps * r["velocity_hold_steps"] * dt_s
    if gain >= 1.0:
        raise ValueError(f"navigation.velocity_crossover_radps = {nav.velocity_crossover_radps:g} with the INS "
                         f"velocity every {r['velocity_hold_steps']} steps of {dt_s:g} s gives a correction "
                         f"gain of {gain:.3g}; it must be < 1 (a lower crossover)")
    acc = sen.imu_accel
    if acc.delay_s != 0.0 or accel_loop_hold != every or any(t != 0.0 for t in acc.lag_s):
        rates = f"rate_hz = {1.0 / dt_s:g}" + (" or none" if every == 1 else "")
        raise ValueError("sensors.imu_accel: the aided velocity (navigation.velocity_crossover_radps > 0) needs "
                         f"the accelerometers at the filter's step, the controller's sample ({rates}), with "
                         f"delay_s = 0 and lag_s = 0, got rate_hz = {acc.rate_hz}, delay_s = {acc.delay_s:g}, "
                         f"lag_s = {list(acc.lag_s)}")


def new_navigation_state() -> np.ndarray:
    """A zeroed filter state (length-1 record array); the first sample initialises it."""
    return np.zeros(1, NAV_STATE)


@kernel
def _probe(s, p, out):
    C = s.C
    for i in range(3):
        out[i] = s.position[i] + C[i, 0] * p.probe_body_m[0] + C[i, 1] * p.probe_body_m[1] + \
            C[i, 2] * p.probe_body_m[2]


@kernel
def _aided_velocity(p, s, meas, k):
    """One step of the accelerometer-aided velocity (module docstring) into s.velocity: started
    at the first sample's INS velocity (a run starts in steady flight), then propagated with the
    specific force resolved in NED, and corrected by each new INS velocity sample against the
    estimate of the time it was taken."""
    dt = p.dt_s
    C = s.C
    f = meas.specific_force_body
    if k == 0:
        for i in range(3):
            s.velocity[i] = meas.velocity_ned[i]
        for j in range(HISTORY):
            for i in range(3):
                s.velocity_history[j, i] = s.velocity[i]
        return
    a = s.a_ned
    for i in range(3):
        a[i] = C[i, 0] * f[0] + C[i, 1] * f[1] + C[i, 2] * f[2] + (p.g_mps2 if i == 2 else 0.0)
    _complementary_step(s.velocity, s.velocity_history, a, meas.velocity_ned, k, dt, p.k_velocity,
                        p.velocity_hold_steps, p.velocity_delay_steps)


@kernel
def _complementary_step(est, history, rate, y, k, dt, k_c, hold, delay):
    """One step of a first-order complementary filter (module docstring): propagate ``est`` with
    ``rate``, keep it in the ring ``history`` (before the correction, so that a zero-latency
    sample is compared with the current prediction, not with the estimate HISTORY steps old that
    the slot held until the end of the step), and at a new sample y (every ``hold`` steps,
    ``delay`` steps late) move it by k_c hold dt of the residual against the estimate of the time
    the sample was taken; the ring then keeps the corrected estimate, the one later samples are
    compared with."""
    for i in range(3):
        est[i] += dt * rate[i]
        history[k % HISTORY, i] = est[i]
    if k % hold == 0:
        g = k_c * hold * dt
        old = history[(k - delay) % HISTORY]
        for i in range(3):
            est[i] += g * (y[i] - old[i])
        for i in range(3):
            history[k % HISTORY, i] = est[i]


@kernel
def navigate(p, s, meas, out):
    """Filter one controller sample: ``out`` (a MEASUREMENT) from ``meas`` (see the docstring).

    Call once per controller sample, in order; ``meas`` must be the sensing stage's record of
    this sample. With the filter off, out is an exact copy of meas.
    """
    out.t = meas.t
    for i in range(3):
        out.velocity_body[i] = meas.velocity_body[i]
        out.velocity_ned[i] = meas.velocity_ned[i]
        out.body_rates[i] = meas.body_rates[i]
        out.position_ned[i] = meas.position_ned[i]
        out.drogue_rel_ned[i] = meas.drogue_rel_ned[i]
        out.wind_estimate_ned[i] = meas.wind_estimate_ned[i]
        out.drogue_vel_ned[i] = meas.drogue_vel_ned[i]
        out.drogue_acc_ned[i] = meas.drogue_acc_ned[i]
        out.specific_force_body[i] = meas.specific_force_body[i]
    for i in range(4):
        out.attitude_quat[i] = meas.attitude_quat[i]
    out.airspeed_mps, out.alpha_rad, out.beta_rad = meas.airspeed_mps, meas.alpha_rad, meas.beta_rad
    if p.enabled == 0.0:
        return
    dt = p.dt_s
    k = s.k
    dcm_body_to_ned(meas.attitude_quat, s.C)
    v = s.v_ned
    for i in range(3):
        v[i] = meas.velocity_ned[i]
    if p.k_velocity > 0.0:
        _aided_velocity(p, s, meas, k)
        C = s.C
        for i in range(3):
            v[i] = s.velocity[i]
            out.velocity_ned[i] = v[i]
        for i in range(3):  # v_b = C^T v_n with the measured attitude, as the sensing stage does
            out.velocity_body[i] = C[0, i] * v[0] + C[1, i] * v[1] + C[2, i] * v[2]
    tau = p.rel_delay_steps * dt
    probe = s.probe
    if k == 0:
        # start: the sample is d steps old; move it forward along the velocity
        for i in range(3):
            s.position[i] = meas.position_ned[i] + v[i] * p.position_delay_steps * dt
        _probe(s, p, probe)
        for j in range(HISTORY):
            for i in range(3):
                s.position_history[(-j) % HISTORY, i] = s.position[i] - v[i] * j * dt
                s.probe_history[(-j) % HISTORY, i] = probe[i] - v[i] * j * dt
        for i in range(3):
            vi = v[i]
            s.drogue[i, 0] = probe[i] + meas.drogue_rel_ned[i]  # the sample moved forward by tau
            s.drogue[i, 1] = vi
            s.drogue_cov[i, 0, 0] = p.rel_sigma_m[i] ** 2
            s.drogue_cov[i, 0, 1] = 0.0
            s.drogue_cov[i, 1, 0] = 0.0
            s.drogue_cov[i, 1, 1] = 1.0
            x = s.drogue_acc_x[i]
            x[0], x[1] = s.drogue[i, 0], vi
            x[2], x[3] = p.acc_init[i] * s.drogue[i, 0], p.acc_init[i] * vi
            for a in range(N_ACC):
                for b in range(N_ACC):
                    s.drogue_acc_cov[i, a, b] = p.acc_P0[i, a] if a == b else 0.0
    else:
        # propagate the CG position with the INS velocity, then correct with a new sample
        _complementary_step(s.position, s.position_history, v, meas.position_ned, k, dt, p.k_position,
                            p.position_hold_steps, p.position_delay_steps)
        _probe(s, p, probe)
        for i in range(3):
            s.probe_history[k % HISTORY, i] = probe[i]
        # drogue: predict one step (constant velocity, white acceleration)
        q = p.accel_psd
        q11, q12, q22 = q * dt ** 3 / 3.0, q * dt * dt / 2.0, q * dt
        for i in range(3):
            x0, x1 = s.drogue[i, 0], s.drogue[i, 1]
            s.drogue[i, 0] = x0 + dt * x1
            P = s.drogue_cov[i]
            p00 = P[0, 0] + dt * (P[0, 1] + P[1, 0]) + dt * dt * P[1, 1] + q11
            p01 = P[0, 1] + dt * P[1, 1] + q12
            p11 = P[1, 1] + q22
            P[0, 0], P[0, 1], P[1, 0], P[1, 1] = p00, p01, p01, p11
        if k % p.rel_hold_steps == 0:
            past = s.probe_history[(k - p.rel_delay_steps) % HISTORY]
            for i in range(3):
                z = past[i] + meas.drogue_rel_ned[i]
                P = s.drogue_cov[i]
                # H = [1, -tau]
                ph0 = P[0, 0] - tau * P[0, 1]
                ph1 = P[1, 0] - tau * P[1, 1]
                S = ph0 - tau * ph1 + p.rel_sigma_m[i] ** 2
                k0, k1 = ph0 / S, ph1 / S
                innov = z - (s.drogue[i, 0] - tau * s.drogue[i, 1])
                s.drogue[i, 0] += k0 * innov
                s.drogue[i, 1] += k1 * innov
                # P = (I - K H) P, with H P = [ph0, ph1]
                p00 = P[0, 0] - k0 * ph0
                p01 = P[0, 1] - k0 * ph1
                p11 = P[1, 1] - k1 * ph1
                P[0, 0], P[0, 1], P[1, 0], P[1, 1] = p00, p01, p01, p11
        _drogue_acceleration_step(p, s, meas, k)
    for i in range(3):
        s.position_history[k % HISTORY, i] = s.position[i]
        s.probe_history[k % HISTORY, i] = probe[i]
        out.position_ned[i] = s.position[i]
        out.drogue_rel_ned[i] = s.drogue[i, 0] - probe[i]
        out.drogue_vel_ned[i] = s.drogue[i, 1]
        x, C = s.drogue_acc_x[i], p.acc_C[i]
        acc = 0.0
        for a in range(N_ACC):
            acc += C[a] * x[a]
        out.drogue_acc_ned[i] = acc
    s.k = k + 1


@kernel
def _drogue_acceleration_step(p, s, meas, k):
    """One step of the drogue acceleration filter (module docstring), per NED axis: predict with
    the model's F and Q, then, at a new relative-navigation sample (the one the constant-velocity
    filter takes, against the same probe estimate of its time), update with its delayed-sample
    row H."""
    fx, FP = s.acc_x_scratch, s.acc_scratch
    for i in range(3):
        F, Q, x, P = p.acc_F[i], p.acc_Q[i], s.drogue_acc_x[i], s.drogue_acc_cov[i]
        for a in range(N_ACC):
            fx[a] = 0.0
            for c in range(N_ACC):
                fx[a] += F[a, c] * x[c]
            for b in range(N_ACC):
                FP[a, b] = 0.0
                for c in range(N_ACC):
                    FP[a, b] += F[a, c] * P[c, b]
        for a in range(N_ACC):  # (F P) F^T + Q on the upper triangle, mirrored: P stays symmetric
            x[a] = fx[a]
            for b in range(a, N_ACC):
                v = Q[a, b]
                for c in range(N_ACC):
                    v += FP[a, c] * F[b, c]
                P[a, b] = v
                P[b, a] = v
    if k % p.rel_hold_steps != 0:
        return
    past = s.probe_history[(k - p.rel_delay_steps) % HISTORY]
    ph = s.acc_x_scratch
    for i in range(3):
        H, x, P = p.acc_H[i], s.drogue_acc_x[i], s.drogue_acc_cov[i]
        S = p.rel_sigma_m[i] ** 2
        pred = 0.0
        for a in range(N_ACC):  # P H^T, H P H^T + R, H x
            ph[a] = 0.0
            for c in range(N_ACC):
                ph[a] += P[a, c] * H[c]
            S += H[a] * ph[a]
            pred += H[a] * x[a]
        innov = past[i] + meas.drogue_rel_ned[i] - pred
        for a in range(N_ACC):
            x[a] += ph[a] / S * innov
        for a in range(N_ACC):  # P - K (H P), K = P H^T / S, H P = (P H^T)^T; symmetric as above
            for b in range(a, N_ACC):
                P[a, b] -= ph[a] * ph[b] / S
                P[b, a] = P[a, b]


def drogue_acceleration_model(nav, axis: int, dt: float, tau: float, sigma: float):
    """(F, Q, H, C, init, P0) of the drogue acceleration filter on NED axis ``axis`` (module
    docstring), four states: the continuous model dx/dt = A x + w, E[w w^T] = G delta,
    discretised exactly by Van Loan's method (C. F. Van Loan, Computing integrals involving the
    matrix exponential, IEEE TAC 23(3), 1978: exp([[-A, G], [0, A^T]] dt) gives F = e^(A dt) and
    Q = F times its upper right block), the delayed sample's row H = first row of e^(-A tau), the
    acceleration row C (the model's dv/dt without its noise), the weight ``init`` of the position
    and velocity in the last two states at the first sample, and the first covariance's diagonal
    P0 (sigma: the sample's noise).

    "constant-acceleration": x = [p, v, a, -], white jerk of density q_j:
    A = [[0, 1, 0, 0], [0, 0, 1, 0], 0, 0], G = diag(0, 0, q_j, 0), C = [0, 0, 1, 0]; the unused
    fourth state stays 0 (no dynamics, noise or first variance).
    "pendulum": x = [p, v, c, c'], the drogue a damped oscillator about a centre c that moves with
    the formation (white centre acceleration of density q_c): the swing e = p - c obeys
    e'' = -w^2 e - 2 z w e' + f (white forcing of density q_f) and c'' = g_c, so
    v' = -w^2 (p - c) - 2 z w (v - c') + f + g_c:
    A = [[0, 1, 0, 0], [-w^2, -2 z w, w^2, 2 z w], [0, 0, 0, 1], 0], G = [[0, 0, 0, 0],
    [0, q_f + q_c, 0, q_c], [0, 0, 0, 0], [0, q_c, 0, q_c]], C = the second row of A. The centre
    starts at the position and moving at the velocity (the drogue trails at the formation's
    speed, so its mean velocity is the centre's, not a swing).

    ASSUMPTION (P0): the position to the sample's noise, every velocity to 1 m/s and the
    acceleration to 1 m/s^2 (1-sigma): loose enough that the first seconds of samples set them."""
    from scipy.linalg import expm

    A, G = np.zeros((N_ACC, N_ACC)), np.zeros((N_ACC, N_ACC))
    A[0, 1] = 1.0
    if nav.drogue_accel_model == "constant-acceleration":
        A[1, 2] = 1.0
        G[2, 2] = nav.drogue_jerk_psd
        C, init, P0 = A[1].copy(), 0.0, np.array([sigma * sigma, 1.0, 1.0, 0.0])
    else:
        w, z = nav.drogue_mode_radps[axis], nav.drogue_mode_damping
        A[1] = [-w * w, -2.0 * z * w, w * w, 2.0 * z * w]
        A[2, 3] = 1.0
        qf, qc = nav.drogue_forcing_psd, nav.drogue_centre_psd
        G[1, 1], G[1, 3], G[3, 1], G[3, 3] = qf + qc, qc, qc, qc
        C, init, P0 = A[1].copy(), 1.0, np.array([sigma * sigma, 1.0, sigma * sigma, 1.0])
    n = N_ACC
    M = np.zeros((2 * n, 2 * n))
    M[:n, :n], M[:n, n:], M[n:, n:] = -A, G, A.T
    E = expm(M * dt)
    F = E[n:, n:].T
    Q = F @ E[:n, n:]
    return F, 0.5 * (Q + Q.T), expm(-A * tau)[0], C, init, P0


@kernel
def align_station(p, s, meas, station):
    """Move the pre-contact CG station (y, z) one step towards the drogue as the receiver sees
    it (``Navigation.station_align_tau_s`` says when and why; a no-op at tau = 0). Called at
    each filter step before tracking, with the filter's step p.dt_s.

    The drogue as the receiver sees it is d^ = p^_CG + R^_IB p_bp + r (position estimate,
    probe arm at the measured attitude, measured drogue-minus-probe vector; with docking on, r
    points at the aim point, so the station lines up with the aim offset). An error e_p of the
    position estimate enters p^_CG alone, so the true probe of a receiver flying the command
    d^ - arm sits on the drogue whatever e_p is: that error cancels, as in tracking (eq 12);
    an attitude error still moves the probe by the arm's error, as it does in tracking. The arm
    subtracted is held, latched from the measured attitude at the first sample (the receiver
    knows only its measurement, not its true trim): with the current arm the command would move
    with the pitch and bank it makes the receiver fly (the loop eq 12's low-passed arm also
    breaks). Backward-Euler first-order low-pass with time constant tau, started at the given
    station, so that the drogue's turbulent motion is averaged out:

        station += dt / (tau + dt) (d^ - arm_held - station)    (y-z components).
    """
    if p.station_tau_s <= 0.0:
        return
    C = s.C
    dcm_body_to_ned(meas.attitude_quat, C)
    kf = p.dt_s / (p.station_tau_s + p.dt_s)
    for i in range(2):
        j = 1 + i
        arm = C[j, 0] * p.probe_body_m[0] + C[j, 1] * p.probe_body_m[1] + C[j, 2] * p.probe_body_m[2]
        if s.station_arm_set == 0.0:
            s.station_arm[i] = arm
        target = meas.position_ned[j] + arm + meas.drogue_rel_ned[j] - s.station_arm[i]
        station[i] += kf * (target - station[i])
    s.station_arm_set = 1.0


def steady_state_gain(dt: float, q: float, sigma: float, tau: float):
    """The steady-state a-priori covariance of one drogue axis from the discrete algebraic
    Riccati equation (scipy), for the tests: an independent computation of what the filter's
    recursion must converge to (every step updated, hold = 1)."""
    from scipy.linalg import solve_discrete_are

    F = np.array([[1.0, dt], [0.0, 1.0]])
    Q = q * np.array([[dt ** 3 / 3, dt * dt / 2], [dt * dt / 2, dt]])
    H = np.array([[1.0, -tau]])
    return solve_discrete_are(F.T, H.T, Q, np.array([[sigma * sigma]]))

