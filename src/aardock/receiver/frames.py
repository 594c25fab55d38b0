"""Rotations between body and inertial (NED) axes; Euler angles and quaternions.

Quaternion q = [q0, q1, q2, q3] (scalar first) rotating body vectors into NED:
v_ned = C(q) v_body, with the 3-2-1 (yaw psi, pitch theta, roll phi) Euler sequence
(Stevens & Lewis, Aircraft Control and Simulation, 3rd ed., eqs 1.3-33 and 1.8-16).
"""

from __future__ import annotations

import math

from ..compiled import kernel


@kernel
def dcm_body_to_ned(q, out):
    """Direction-cosine matrix C (3x3) with v_ned = C v_body, from a unit quaternion."""
    q0, q1, q2, q3 = q[0], q[1], q[2], q[3]
    out[0, 0] = q0 * q0 + q1 * q1 - q2 * q2 - q3 * q3
    out[0, 1] = 2.0 * (q1 * q2 - q0 * q3)
    out[0, 2] = 2.0 * (q1 * q3 + q0 * q2)
    out[1, 0] = 2.0 * (q1 * q2 + q0 * q3)
    out[1, 1] = q0 * q0 - q1 * q1 + q2 * q2 - q3 * q3
    out[1, 2] = 2.0 * (q2 * q3 - q0 * q1)
    out[2, 0] = 2.0 * (q1 * q3 - q0 * q2)
    out[2, 1] = 2.0 * (q2 * q3 + q0 * q1)
    out[2, 2] = q0 * q0 - q1 * q1 - q2 * q2 + q3 * q3


@kernel
def quat_from_euler(phi, theta, psi, out):
    """Unit quaternion of the 3-2-1 Euler angles (roll phi, pitch theta, yaw psi), rad."""
    cr, sr = math.cos(0.5 * phi), math.sin(0.5 * phi)
    cp, sp = math.cos(0.5 * theta), math.sin(0.5 * theta)
    cy, sy = math.cos(0.5 * psi), math.sin(0.5 * psi)
    out[0] = cr * cp * cy + sr * sp * sy
    out[1] = sr * cp * cy - cr * sp * sy
    out[2] = cr * sp * cy + sr * cp * sy
    out[3] = cr * cp * sy - sr * sp * cy


@kernel
def euler_from_quat(q):
    """3-2-1 Euler angles (phi, theta, psi) in rad from a unit quaternion."""
    q0, q1, q2, q3 = q[0], q[1], q[2], q[3]
    phi = math.atan2(2.0 * (q0 * q1 + q2 * q3), 1.0 - 2.0 * (q1 * q1 + q2 * q2))
    s = 2.0 * (q0 * q2 - q3 * q1)
    s = min(1.0, max(-1.0, s))
    theta = math.asin(s)
    psi = math.atan2(2.0 * (q0 * q3 + q1 * q2), 1.0 - 2.0 * (q2 * q2 + q3 * q3))
    return phi, theta, psi


@kernel
def probe_position(pos_cg, C, probe_body, out):
    """Probe tip in NED: p_p = p_b + R_I/B p_bp (paper eqs 1 and 9)."""
    for i in range(3):
        out[i] = pos_cg[i] + C[i, 0] * probe_body[0] + C[i, 1] * probe_body[1] + C[i, 2] * probe_body[2]
