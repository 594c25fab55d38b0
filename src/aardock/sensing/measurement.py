"""The measurement record: what a controller receives, and its flight state from it.

A controller never reads the truth. It gets one ``MEASUREMENT`` record per sample, made by the
sensing stage (``sensing.sensors``) from the true state: INS/GPS position and body-axis
velocity, attitude, IMU body rates, air data (true airspeed, alpha, beta), relative
navigation to the drogue (drogue centre minus probe tip, NED) and the IMU's specific force.
Its flight state (the paper's wind-axis variables, eqs 2-5) is computed from these; the wind it
needs is *estimated* from them: w = C_bn (v_ground,body - v_air,body) with
v_air,body = V [cos a cos b, sin b, sin a cos b] (Stevens & Lewis eq 2.3-6), never taken from
the flow field.
"""

from __future__ import annotations

import math

from ..compiled import kernel
from ..receiver.flightpath import flight_state_from
from ..receiver.frames import dcm_body_to_ned
from ..records import Field, dtype_of

MEASUREMENT_FIELDS = (
    Field("t", (), "s", "time of the sample"),
    Field("position_ned", (3,), "m", "INS/GPS position of the CG, NED"),
    Field("velocity_ned", (3,), "m/s", "INS/GPS inertial velocity of the CG, NED"),
    Field("velocity_body", (3,), "m/s", "INS velocity resolved in body axes with the measured attitude"),
    Field("attitude_quat", (4,), "1", "attitude quaternion body -> NED"),
    Field("body_rates", (3,), "rad/s", "IMU body rates p, q, r"),
    Field("airspeed_mps", (), "m/s", "air data: true airspeed"),
    Field("alpha_rad", (), "rad", "air data: angle of attack"),
    Field("beta_rad", (), "rad", "air data: sideslip"),
    Field("drogue_rel_ned", (3,), "m", "relative navigation: drogue centre minus probe tip, NED"),
    Field("wind_estimate_ned", (3,), "m/s", "wind estimated from INS and air data (derived)"),
    Field("drogue_vel_ned", (3,), "m/s", "drogue centre velocity, NED: the navigation filter's estimate "
          "(no sensor measures it: 0 with the filter off)"),
    Field("drogue_acc_ned", (3,), "m/s^2", "drogue centre acceleration, NED: the navigation filter's "
          "estimate ([navigation] drogue_accel_model; 0 with the filter off)"),
    Field("specific_force_body", (3,), "m/s^2", "IMU accelerometers: specific force, body axes"),
)
MEASUREMENT = dtype_of(MEASUREMENT_FIELDS)


@kernel
def measured_flight_state(meas, xm, C, fs):
    """From a measurement record: the 13-element plant-state vector xm [n, e, d, u, v, w,
    q0..q3, p, q, r], the body -> NED DCM C, the estimated wind (into meas) and the flight
    state fs (FS_* layout of ``flightpath``) with V, alpha, beta as measured by air data."""
    for i in range(3):
        xm[i] = meas.position_ned[i]
        xm[3 + i] = meas.velocity_body[i]
        xm[10 + i] = meas.body_rates[i]
    for i in range(4):
        xm[6 + i] = meas.attitude_quat[i]
    dcm_body_to_ned(xm[6:10], C)
    V, a, b = meas.airspeed_mps, meas.alpha_rad, meas.beta_rad
    ca, sa, cb, sb = math.cos(a), math.sin(a), math.cos(b), math.sin(b)
    du = xm[3] - V * ca * cb
    dv = xm[4] - V * sb
    dw = xm[5] - V * sa * cb
    w = meas.wind_estimate_ned
    for i in range(3):
        w[i] = C[i, 0] * du + C[i, 1] * dv + C[i, 2] * dw
    flight_state_from(xm, w, C, fs)
