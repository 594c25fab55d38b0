"""Contact geometry of the probe tip and the drogue's coupling plane (compiled).

Drogue axis: the unit vector of the last hose link, u = (x_N - x_{N-1}) / |x_N - x_{N-1}|
(pointing aft, away from the tanker). Coupling plane: the plane through the drogue centre x_N
normal to u. With the probe tip p,

    s = (p - x_N) . u               signed distance of the tip from the plane [m]
                                    (> 0: behind the drogue, approaching; <= 0: through it)
    r = (p - x_N) - s u             radial vector from the drogue axis, in the plane [m]

Contact is the crossing s_(k-1) > 0 >= s_k between two steps. With the states linear over the
step, the crossing lies at the fraction f = s_(k-1) / (s_(k-1) - s_k) of it: time
t_c = t_(k-1) + f dt, radial vector r_c = (1 - f) r_(k-1) + f r_k, radial miss |r_c|, closing
speed (s_(k-1) - s_k) / dt along the axis. The relative angle at contact is the angle between
the probe's axis (body x) and the drogue's forward axis -u. Plane components of r_c:
e_h = (u x e_down) / |u x e_down| (about east for a drogue trailing north-aft), e_v = e_h x u
(about down); miss_y = r_c . e_h, miss_z = r_c . e_v.

Outcome of a crossing (``classify``): captured if |r_c| <= the throat's capture radius; a rim
strike or canopy hit if it lies between the capture radius and the canopy radius; a miss
beyond the canopy.
"""

from __future__ import annotations

import math

from ..compiled import kernel

OUT_NONE = 0        # no outcome yet (the attempt is still running)
OUT_CAPTURED = 1    # through the plane within the capture radius
OUT_RIM = 2         # through the plane between the capture and the canopy radius
OUT_MISSED = 3      # through the plane outside the canopy
OUT_ABORTED = 4     # breakaway before contact: the y-z error exceeded the abort bound
OUT_UNFINISHED = 5  # the run ended during the closure
OUTCOME_NAMES = {OUT_NONE: "none", OUT_CAPTURED: "captured", OUT_RIM: "rim", OUT_MISSED: "missed",
                 OUT_ABORTED: "aborted", OUT_UNFINISHED: "unfinished"}


@kernel
def coupling_geometry(probe, drogue, prev_node, axis, radial):
    """Signed distance s [m] of the probe tip from the coupling plane; fills axis (3,) with the
    drogue axis u and radial (3,) with r = (p - x_N) - s u (module docstring)."""
    ax = drogue[0] - prev_node[0]
    ay = drogue[1] - prev_node[1]
    az = drogue[2] - prev_node[2]
    m = math.sqrt(ax * ax + ay * ay + az * az)
    axis[0], axis[1], axis[2] = ax / m, ay / m, az / m
    dx = probe[0] - drogue[0]
    dy = probe[1] - drogue[1]
    dz = probe[2] - drogue[2]
    s = dx * axis[0] + dy * axis[1] + dz * axis[2]
    radial[0] = dx - s * axis[0]
    radial[1] = dy - s * axis[1]
    radial[2] = dz - s * axis[2]
    return s


@kernel
def crossing_fraction(s_prev, s_now):
    """Fraction f in (0, 1] of the step at which s crosses 0 (s linear over the step), or -1
    when the step is no crossing s_prev > 0 >= s_now."""
    if s_prev > 0.0 and s_now <= 0.0:
        return s_prev / (s_prev - s_now)
    return -1.0


@kernel
def classify(miss_m, capture_radius_m, canopy_radius_m):
    """Outcome code of a crossing at radial miss miss_m [m]."""
    if miss_m <= capture_radius_m:
        return OUT_CAPTURED
    if miss_m <= canopy_radius_m:
        return OUT_RIM
    return OUT_MISSED


@kernel
def plane_components(axis, rx, ry, rz):
    """(miss_y, miss_z) [m]: the radial vector on the plane axes e_h = u x e_down / |.| and
    e_v = e_h x u (module docstring)."""
    hx, hy = axis[1], -axis[0]  # u x (0, 0, 1)
    hm = math.sqrt(hx * hx + hy * hy)
    hx, hy = hx / hm, hy / hm
    vx = hy * axis[2]  # e_h x u with e_h = (hx, hy, 0)
    vy = -hx * axis[2]
    vz = hx * axis[1] - hy * axis[0]
    return rx * hx + ry * hy, rx * vx + ry * vy + rz * vz


@kernel
def contact_angle(axis, C):
    """Angle [rad] between the probe's axis (body x in NED: C[:, 0]) and the drogue's forward
    axis -u."""
    c = -(axis[0] * C[0, 0] + axis[1] * C[1, 0] + axis[2] * C[2, 0])
    return math.acos(min(1.0, max(-1.0, c)))


@kernel
def probe_velocity(x, C, probe_body, out):
    """Inertial velocity [m/s, NED] of the probe tip: C (v_b + omega x r_p), with v_b = x[3:6]
    and omega = x[10:13] (body axes), r_p the tip in body axes."""
    p, q, r = x[10], x[11], x[12]
    bx = x[3] + q * probe_body[2] - r * probe_body[1]
    by = x[4] + r * probe_body[0] - p * probe_body[2]
    bz = x[5] + p * probe_body[1] - q * probe_body[0]
    for i in range(3):
        out[i] = C[i, 0] * bx + C[i, 1] * by + C[i, 2] * bz


@kernel
def hose_shape(pos, length):
    """(slack measure, deflection) of a hose: length minus the chord |x_N - x_0| [m], and the
    largest distance of a node from the chord line [m] (the hose's transverse excursion)."""
    n = pos.shape[0] - 1
    cx = pos[n, 0] - pos[0, 0]
    cy = pos[n, 1] - pos[0, 1]
    cz = pos[n, 2] - pos[0, 2]
    chord = math.sqrt(cx * cx + cy * cy + cz * cz)
    ux, uy, uz = cx / chord, cy / chord, cz / chord
    dmax = 0.0
    for j in range(1, n):
        dx = pos[j, 0] - pos[0, 0]
        dy = pos[j, 1] - pos[0, 1]
        dz = pos[j, 2] - pos[0, 2]
        a = dx * ux + dy * uy + dz * uz
        ex, ey, ez = dx - a * ux, dy - a * uy, dz - a * uz
        d = math.sqrt(ex * ex + ey * ey + ez * ez)
        if d > dmax:
            dmax = d
    return length - chord, dmax
