"""Truth plant: flat-earth, NED, body-axis 6-DOF rigid body flying in a uniform wind.

State x (13): [xn, yn, zn, u, v, w, q0, q1, q2, q3, p, q, r] -- NED position (m), inertial
velocity in body axes (m/s), attitude quaternion (body -> NED), body rates (rad/s).
Input u (4): [da, de, dr, dT]. Wind: uniform NED velocity W (m/s) and wind-induced body rates
(pw, qw, rw) entering the damping terms (Etkin sec. 7.8). Equations (Stevens & Lewis 3rd ed.
sec. 1.7, flat earth):

    d(p_ned)/dt = C v_b,    d(v_b)/dt = F/m + C^T [0, 0, g] - w x v_b
    dq/dt = 1/2 q (x) [0, w],    J dw/dt = M - w x J w

The aerodynamic forces use the air-relative velocity v_b - C^T W.
"""

from __future__ import annotations

import numpy as np
from numba import njit

from .aircraft import AC_IX, AC_IXZ, AC_IY, AC_IZ, AC_M, forces_moments
from .frames import dcm_body_to_ned

NX = 13
IX_POS, IX_VEL, IX_QUAT, IX_RATE = 0, 3, 6, 10


@njit(cache=True)
def body_air_velocity(x, wind_ned, C, out):
    """Air-relative velocity in body axes v_b - C^T W."""
    for i in range(3):
        out[i] = x[IX_VEL + i] - (C[0, i] * wind_ned[0] + C[1, i] * wind_ned[1] + C[2, i] * wind_ned[2])


@njit(cache=True)
def rigid_body_rhs(x, F, M, m, ac, g, C, xdot):
    """Derivatives of the rigid-body state under body force F, body moment M and gravity g."""
    u, v, w = x[3], x[4], x[5]
    q0, q1, q2, q3 = x[6], x[7], x[8], x[9]
    p, q, r = x[10], x[11], x[12]
    for i in range(3):
        xdot[i] = C[i, 0] * u + C[i, 1] * v + C[i, 2] * w
    xdot[3] = F[0] / m + C[2, 0] * g - (q * w - r * v)
    xdot[4] = F[1] / m + C[2, 1] * g - (r * u - p * w)
    xdot[5] = F[2] / m + C[2, 2] * g - (p * v - q * u)
    xdot[6] = 0.5 * (-q1 * p - q2 * q - q3 * r)
    xdot[7] = 0.5 * (q0 * p + q2 * r - q3 * q)
    xdot[8] = 0.5 * (q0 * q - q1 * r + q3 * p)
    xdot[9] = 0.5 * (q0 * r + q1 * q - q2 * p)
    ix, iy, iz, ixz = ac[AC_IX], ac[AC_IY], ac[AC_IZ], ac[AC_IXZ]
    # J = [[ix, 0, -ixz], [0, iy, 0], [-ixz, 0, iz]]; solve J wdot = M - w x J w.
    hx = ix * p - ixz * r
    hy = iy * q
    hz = iz * r - ixz * p
    bx = M[0] - (q * hz - r * hy)
    by = M[1] - (r * hx - p * hz)
    bz = M[2] - (p * hy - q * hx)
    det = ix * iz - ixz * ixz
    xdot[10] = (iz * bx + ixz * bz) / det
    xdot[11] = by / iy
    xdot[12] = (ixz * bx + ix * bz) / det


@njit(cache=True)
def plant_rhs(x, u, wind_ned, wind_rates, rho, g, ac, work, xdot):
    """Full plant derivative xdot = f(x, u, W, wind rates) (see module docstring).

    work: float64 scratch of at least 24 entries.
    """
    C = work[:9].reshape((3, 3))
    dcm_body_to_ned(x[IX_QUAT:IX_QUAT + 4], C)
    va = work[9:12]
    body_air_velocity(x, wind_ned, C, va)
    F = work[12:15]
    M = work[15:18]
    coef = work[18:24]
    forces_moments(va[0], va[1], va[2], x[10], x[11], x[12], wind_rates[0], wind_rates[1],
                   wind_rates[2], u, rho, ac, coef, F, M)
    rigid_body_rhs(x, F, M, ac[AC_M], ac, g, C, xdot)


@njit(cache=True)
def plant_rk4_step(x, u, wind_ned, wind_rates, rho, g, ac, dt, work):
    """Advance x in place by one classical RK4 step of size dt (inputs held), renormalising q.

    work: float64 scratch of at least 5*13 + 24 entries.
    """
    k1 = work[0:13]
    k2 = work[13:26]
    k3 = work[26:39]
    k4 = work[39:52]
    xs = work[52:65]
    scratch = work[65:89]
    plant_rhs(x, u, wind_ned, wind_rates, rho, g, ac, scratch, k1)
    for i in range(NX):
        xs[i] = x[i] + 0.5 * dt * k1[i]
    plant_rhs(xs, u, wind_ned, wind_rates, rho, g, ac, scratch, k2)
    for i in range(NX):
        xs[i] = x[i] + 0.5 * dt * k2[i]
    plant_rhs(xs, u, wind_ned, wind_rates, rho, g, ac, scratch, k3)
    for i in range(NX):
        xs[i] = x[i] + dt * k3[i]
    plant_rhs(xs, u, wind_ned, wind_rates, rho, g, ac, scratch, k4)
    for i in range(NX):
        x[i] += dt / 6.0 * (k1[i] + 2.0 * k2[i] + 2.0 * k3[i] + k4[i])
    n = np.sqrt(x[6] ** 2 + x[7] ** 2 + x[8] ** 2 + x[9] ** 2)
    for i in range(4):
        x[IX_QUAT + i] /= n


PLANT_WORK = 89


def plant_workspace() -> np.ndarray:
    """Scratch array for :func:`plant_rk4_step` (and :func:`plant_rhs`)."""
    return np.zeros(PLANT_WORK)
