"""Truth plant: flat-earth, NED, body-axis 6-DOF rigid body flying in a uniform wind.

State x (13): [xn, yn, zn, u, v, w, q0, q1, q2, q3, p, q, r] -- NED position (m), inertial
velocity in body axes (m/s), attitude quaternion (body -> NED), body rates (rad/s).
Input u (4): [da, de, dr, dT]. Wind: uniform NED velocity W (m/s) and wind-induced body rates
(pw, qw, rw) entering the damping terms (Etkin sec. 7.8). Equations (Stevens & Lewis 3rd ed.
sec. 1.7, flat earth):

    d(p_ned)/dt = C v_b,    d(v_b)/dt = F/m + C^T [0, 0, g] - w x v_b
    dq/dt = 1/2 q (x) [0, w],    J dw/dt = M - w x J w

The aerodynamic forces use the air-relative velocity v_b - C^T W.

Full aerodynamics adds Roskam's alpha-dot terms (``alpha_dot_terms``): lift and pitching moment
proportional to d(alpha)/dt, which itself depends on the lift, solved in closed form.
"""

from __future__ import annotations

import numpy as np

from ..compiled import kernel
from .aircraft import air_data, forces_moments_at, max_thrust

NX = 13
IX_POS, IX_VEL, IX_QUAT, IX_RATE = 0, 3, 6, 10


@kernel
def body_air_velocity(x, wind_ned, C, out):
    """Air-relative velocity in body axes v_b - C^T W."""
    for i in range(3):
        out[i] = x[IX_VEL + i] - (C[0, i] * wind_ned[0] + C[1, i] * wind_ned[1] + C[2, i] * wind_ned[2])


@kernel
def alpha_dot_terms(ua, va, wa, dua0, dwa0, rho, ac):
    """Roskam's alpha-dot lift and moment: (dFx, dFz, dM, alpha_dot) in body axes, N and N m.

    Derivation. alpha = atan2(wa, ua), so alpha_dot = (ua dwa - wa dua) / (ua^2 + wa^2). The
    extra lift dL = Q S cLad alpha_dot c/(2V) acts along (sin a, 0, -cos a) in body axes, i.e.
    along (wa, 0, -ua)/Vxz with Vxz^2 = ua^2 + wa^2, so it adds dL/(m Vxz) (wa, -ua) to
    (dua, dwa), and hence -dL/(m Vxz) to alpha_dot. With alpha_dot0 the rate without it (dua0,
    dwa0: the air-relative body accelerations of every other force),

        alpha_dot = alpha_dot0 / (1 + Q S c cLad / (2 m V Vxz)),

    exact, no iteration or lagged derivative. dM = Q S c cmad alpha_dot c/(2V). The wind is
    treated as frozen over the derivative (d(C^T W)/dt = -w x C^T W), so the gust's own time
    change enters through the wind-rate terms, not through alpha_dot (see ``plant_rhs``).
    """
    V, alpha, beta = air_data(ua, va, wa)
    vxz2 = ua * ua + wa * wa
    if V < 1e-3 or vxz2 < 1e-6:
        return 0.0, 0.0, 0.0, 0.0
    vxz = np.sqrt(vxz2)
    qs = 0.5 * rho * V * V * ac.wing_area_m2
    half_c = 0.5 * ac.chord_m / V
    ad0 = (ua * dwa0 - wa * dua0) / vxz2
    ad = ad0 / (1.0 + qs * ac.cLad * half_c / (ac.mass_kg * vxz))
    dL = qs * ac.cLad * ad * half_c
    return dL * wa / vxz, -dL * ua / vxz, qs * ac.chord_m * ac.cmad * ad * half_c, ad


@kernel
def plant_rhs(x, u, wind_ned, wind_rates, rho, g, ac, work, xdot):
    """Full plant derivative xdot = f(x, u, W, wind rates) (see module docstring).

    Written with scalars (no temporary arrays): the DCM of the quaternion, the body air
    velocity, the App. A forces and Euler's equations J dw/dt = M - w x J w. work is unused
    (kept for a uniform signature).
    """
    plant_rhs_at(x, u, wind_ned, wind_rates, rho, max_thrust(rho, ac), g, ac, xdot)


@kernel
def plant_rhs_at(x, u, wind_ned, wind_rates, rho, t_max, g, ac, xdot):
    """``plant_rhs`` with the maximum thrust t_max = ``max_thrust(rho, ac)`` (N) given (the RK4
    stages share rho, so it is computed once per step)."""
    u_, v_, w_ = x[3], x[4], x[5]
    q0, q1, q2, q3 = x[6], x[7], x[8], x[9]
    p, q, r = x[10], x[11], x[12]
    c00 = q0 * q0 + q1 * q1 - q2 * q2 - q3 * q3
    c01 = 2.0 * (q1 * q2 - q0 * q3)
    c02 = 2.0 * (q1 * q3 + q0 * q2)
    c10 = 2.0 * (q1 * q2 + q0 * q3)
    c11 = q0 * q0 - q1 * q1 + q2 * q2 - q3 * q3
    c12 = 2.0 * (q2 * q3 - q0 * q1)
    c20 = 2.0 * (q1 * q3 - q0 * q2)
    c21 = 2.0 * (q2 * q3 + q0 * q1)
    c22 = q0 * q0 - q1 * q1 - q2 * q2 + q3 * q3
    W0, W1, W2 = wind_ned[0], wind_ned[1], wind_ned[2]
    ua = u_ - (c00 * W0 + c10 * W1 + c20 * W2)
    va = v_ - (c01 * W0 + c11 * W1 + c21 * W2)
    wa = w_ - (c02 * W0 + c12 * W1 + c22 * W2)
    fx, fy, fz, ml, mm, mn = forces_moments_at(ua, va, wa, p, q, r, wind_rates[0], wind_rates[1],
                                               wind_rates[2], u, rho, t_max, ac)
    m = ac.mass_kg
    xdot[0] = c00 * u_ + c01 * v_ + c02 * w_
    xdot[1] = c10 * u_ + c11 * v_ + c12 * w_
    xdot[2] = c20 * u_ + c21 * v_ + c22 * w_
    xdot[3] = fx / m + c20 * g - (q * w_ - r * v_)
    xdot[4] = fy / m + c21 * g - (r * u_ - p * w_)
    xdot[5] = fz / m + c22 * g - (p * v_ - q * u_)
    if ac.cLad != 0.0 or ac.cmad != 0.0:
        # air-relative acceleration with the wind frozen: d(v_a)/dt = dv_b/dt + w x (C^T W)
        wbx, wby, wbz = u_ - ua, v_ - va, w_ - wa
        dua0 = xdot[3] + (q * wbz - r * wby)
        dwa0 = xdot[5] + (p * wby - q * wbx)
        dfx, dfz, dmm, _ = alpha_dot_terms(ua, va, wa, dua0, dwa0, rho, ac)
        xdot[3] += dfx / m
        xdot[5] += dfz / m
        mm += dmm
    xdot[6] = 0.5 * (-q1 * p - q2 * q - q3 * r)
    xdot[7] = 0.5 * (q0 * p + q2 * r - q3 * q)
    xdot[8] = 0.5 * (q0 * q - q1 * r + q3 * p)
    xdot[9] = 0.5 * (q0 * r + q1 * q - q2 * p)
    ix, iy, iz, ixz = ac.ix_kgm2, ac.iy_kgm2, ac.iz_kgm2, ac.ixz_kgm2
    # J = [[ix, 0, -ixz], [0, iy, 0], [-ixz, 0, iz]]; solve J wdot = M - w x J w.
    hx = ix * p - ixz * r
    hy = iy * q
    hz = iz * r - ixz * p
    bx = ml - (q * hz - r * hy)
    by = mm - (r * hx - p * hz)
    bz = mn - (p * hy - q * hx)
    det = ix * iz - ixz * ixz
    xdot[10] = (iz * bx + ixz * bz) / det
    xdot[11] = by / iy
    xdot[12] = (ixz * bx + ix * bz) / det


@kernel
def plant_rk4_step(x, u, wind_ned, wind_rates, rho, g, ac, dt, work):
    """Advance x in place by one classical RK4 step of size dt (inputs held), renormalising q.

    work: float64 scratch of at least 5*13 entries (``PLANT_WORK`` keeps 24 more, unused).
    """
    k1 = work[0:13]
    k2 = work[13:26]
    k3 = work[26:39]
    k4 = work[39:52]
    xs = work[52:65]
    t_max = max_thrust(rho, ac)
    plant_rhs_at(x, u, wind_ned, wind_rates, rho, t_max, g, ac, k1)
    for i in range(NX):
        xs[i] = x[i] + 0.5 * dt * k1[i]
    plant_rhs_at(xs, u, wind_ned, wind_rates, rho, t_max, g, ac, k2)
    for i in range(NX):
        xs[i] = x[i] + 0.5 * dt * k2[i]
    plant_rhs_at(xs, u, wind_ned, wind_rates, rho, t_max, g, ac, k3)
    for i in range(NX):
        xs[i] = x[i] + dt * k3[i]
    plant_rhs_at(xs, u, wind_ned, wind_rates, rho, t_max, g, ac, k4)
    for i in range(NX):
        x[i] += dt / 6.0 * (k1[i] + 2.0 * k2[i] + 2.0 * k3[i] + k4[i])
    n = np.sqrt(x[6] ** 2 + x[7] ** 2 + x[8] ** 2 + x[9] ** 2)
    for i in range(4):
        x[IX_QUAT + i] /= n


PLANT_WORK = 89


def plant_workspace() -> np.ndarray:
    """Scratch array for :func:`plant_rk4_step` (and :func:`plant_rhs`)."""
    return np.zeros(PLANT_WORK)
