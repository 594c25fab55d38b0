"""The controller's view of the aircraft: flight-path and flow angles and the wind-axis
equations (Su et al. 2018, eqs 2-5), re-derived exactly (no small-angle wind terms).

Frames: the path frame P = R_y(gamma) R_z(chi) NED has x along the ground velocity; the kinematic
frame K = R_x(mu) P; body axes follow from K by the path flow angles (alpha_k, beta_k) as body
follows wind axes in Stevens & Lewis eq 2.3-2: v_K = C(alpha_k, beta_k) v_b with
C = [[ca cb, sb, sa cb], [-ca sb, cb, -sa sb], [-sa, 0, ca]]. Airspeed-based alpha, beta come
from the air-relative velocity; alpha_w = alpha - alpha_k, beta_w = beta - beta_k (paper App. A).

Derivation of eq 3 (translational, m a = F + m g): with F_K = C F_body (aero + thrust),
F_P = R_x(mu)^T F_K and a_P = [dVk, Vk cos(gamma) dchi, -Vk dgamma]:

    dVk    = F_Kx / m - g sin(gamma)
    dchi   = (cos(mu) F_Ky - sin(mu) F_Kz) / (m Vk cos(gamma))
    dgamma = -((sin(mu) F_Ky + cos(mu) F_Kz) / m + g cos(gamma)) / Vk

Eq 4 (rotational kinematics): omega_body = omega_(body/K) + C^T omega_(K/NED) with
omega_(body/K) = [sa db, da, -ca db] and omega_(K/NED) = [dmu - sg dchi, cm dg + sm cg dchi,
-sm dg + cm cg dchi] gives

    dalpha = q - tan(b)(p ca + r sa) - (cm dgamma + sm cg dchi) / cb
    dbeta  = p sa - r ca - sm dgamma + cm cg dchi
    dmu    = (p ca + r sa + dgamma sb cm + dchi (sg cb + sb sm cg)) / cb

Eq 5 (Euler's equations with Ixz, Stevens & Lewis eq 1.7-12 coefficients c1..c9).
"""

from __future__ import annotations

import math

import numpy as np

from ..compiled import kernel
from ..records import Field, dtype_of
from .aircraft import forces_moments
from .frames import dcm_body_to_ned, euler_from_quat
from .plant import IX_QUAT, body_air_velocity

# the flight-state record: the paper's wind-axis variables and the Euler angles
FLIGHT_STATE_FIELDS = (
    Field("Vk", (), "m/s", "ground speed"),
    Field("gamma", (), "rad", "flight-path angle"),
    Field("chi", (), "rad", "ground-track angle"),
    Field("alpha_k", (), "rad", "path angle of attack"),
    Field("beta_k", (), "rad", "path sideslip"),
    Field("mu", (), "rad", "bank about the velocity"),
    Field("airspeed", (), "m/s", "true airspeed"),
    Field("alpha", (), "rad", "angle of attack"),
    Field("beta", (), "rad", "sideslip"),
    Field("alpha_w", (), "rad", "wind part of alpha"),
    Field("beta_w", (), "rad", "wind part of beta"),
    Field("phi", (), "rad", "roll angle"),
    Field("theta", (), "rad", "pitch angle"),
    Field("psi", (), "rad", "yaw angle"),
)
FLIGHT_STATE = dtype_of(FLIGHT_STATE_FIELDS)


def new_flight_state() -> np.record:
    """A zeroed flight-state record (``np.record``: fields by name in Python and compiled code)."""
    return np.zeros(1, FLIGHT_STATE).view(np.recarray)[0]


@kernel
def flight_state_vector(fs, out):
    """Copy the flight-state record into a float vector in FLIGHT_STATE_FIELDS order (logs)."""
    out[0], out[1], out[2], out[3], out[4] = fs.Vk, fs.gamma, fs.chi, fs.alpha_k, fs.beta_k
    out[5], out[6], out[7], out[8], out[9] = fs.mu, fs.airspeed, fs.alpha, fs.beta, fs.alpha_w
    out[10], out[11], out[12], out[13] = fs.beta_w, fs.phi, fs.theta, fs.psi

# path-state derivative layout: [Vk, y, z, chi, gamma, alpha_k, beta_k, mu, p, q, r]
PD_VK, PD_Y, PD_Z, PD_CHI, PD_GAMMA, PD_ALPHA, PD_BETA, PD_MU, PD_P, PD_Q, PD_R = range(11)
PD_SIZE = 11


@kernel
def kinematic_dcm(alpha, beta, out):
    """C(alpha, beta): body -> wind (or kinematic) axes, Stevens & Lewis eq 2.3-2."""
    ca, sa, cb, sb = math.cos(alpha), math.sin(alpha), math.cos(beta), math.sin(beta)
    out[0, 0], out[0, 1], out[0, 2] = ca * cb, sb, sa * cb
    out[1, 0], out[1, 1], out[1, 2] = -ca * sb, cb, -sa * sb
    out[2, 0], out[2, 1], out[2, 2] = -sa, 0.0, ca


@kernel
def flight_state_from(x, wind_ned, C, out):
    """Fill the flight-state record (FLIGHT_STATE) from the plant state, wind and body->NED DCM C."""
    u, v, w = x[3], x[4], x[5]
    vn = C[0, 0] * u + C[0, 1] * v + C[0, 2] * w
    ve = C[1, 0] * u + C[1, 1] * v + C[1, 2] * w
    vd = C[2, 0] * u + C[2, 1] * v + C[2, 2] * w
    vk = math.sqrt(vn * vn + ve * ve + vd * vd)
    gam = math.asin(-vd / vk)
    chi = math.atan2(ve, vn)
    ak = math.atan2(w, u)
    bk = math.asin(v / vk)
    # R_x(mu) = C(ak, bk) C^T P^T; only its (1,2) and (2,2) entries are needed.
    ca, sa, cb, sb = math.cos(ak), math.sin(ak), math.cos(bk), math.sin(bk)
    cg, sg, cc, sc = math.cos(gam), math.sin(gam), math.cos(chi), math.sin(chi)
    # P^T columns: y_P = [-sc, cc, 0], z_P = [sg cc, sg sc, cg] (NED)
    yk1 = -ca * sb
    yk2 = cb
    yk3 = -sa * sb
    zk1 = -sa
    zk3 = ca
    # y_K and z_K rows of C(ak,bk) expressed in NED: row . C^T
    ykn = (yk1 * C[0, 0] + yk2 * C[0, 1] + yk3 * C[0, 2],
           yk1 * C[1, 0] + yk2 * C[1, 1] + yk3 * C[1, 2],
           yk1 * C[2, 0] + yk2 * C[2, 1] + yk3 * C[2, 2])
    zkn = (zk1 * C[0, 0] + zk3 * C[0, 2], zk1 * C[1, 0] + zk3 * C[1, 2], zk1 * C[2, 0] + zk3 * C[2, 2])
    # R_x(mu)[1,2] = y_K . z_P = sin(mu); R_x(mu)[2,2] = z_K . z_P = cos(mu)
    smu = ykn[0] * sg * cc + ykn[1] * sg * sc + ykn[2] * cg
    cmu = zkn[0] * sg * cc + zkn[1] * sg * sc + zkn[2] * cg
    out.Vk, out.gamma, out.chi = vk, gam, chi
    out.alpha_k, out.beta_k, out.mu = ak, bk, math.atan2(smu, cmu)
    ua = u - (C[0, 0] * wind_ned[0] + C[1, 0] * wind_ned[1] + C[2, 0] * wind_ned[2])
    va = v - (C[0, 1] * wind_ned[0] + C[1, 1] * wind_ned[1] + C[2, 1] * wind_ned[2])
    wa = w - (C[0, 2] * wind_ned[0] + C[1, 2] * wind_ned[1] + C[2, 2] * wind_ned[2])
    V = math.sqrt(ua * ua + va * va + wa * wa)
    out.airspeed = V
    out.alpha = math.atan2(wa, ua)
    out.beta = math.asin(va / V)
    out.alpha_w = out.alpha - ak
    out.beta_w = out.beta - bk
    phi, theta, psi = euler_from_quat(x[IX_QUAT:IX_QUAT + 4])
    out.phi, out.theta, out.psi = phi, theta, psi


@kernel
def flight_state(x, wind_ned, work, out):
    """Flight-state record from the plant state and wind (work: >= 9 floats scratch)."""
    C = work[:9].reshape((3, 3))
    dcm_body_to_ned(x[IX_QUAT:IX_QUAT + 4], C)
    flight_state_from(x, wind_ned, C, out)


@kernel
def inertia_coefficients(ac, c):
    """Stevens & Lewis eq 1.7-12 coefficients c1..c9 (c[0..8]) of Euler's equations with Ixz."""
    ix, iy, iz, ixz = ac.ix_kgm2, ac.iy_kgm2, ac.iz_kgm2, ac.ixz_kgm2
    gam = ix * iz - ixz * ixz
    c[0] = ((iy - iz) * iz - ixz * ixz) / gam
    c[1] = (ix - iy + iz) * ixz / gam
    c[2] = iz / gam
    c[3] = ixz / gam
    c[4] = (iz - ix) / iy
    c[5] = ixz / iy
    c[6] = 1.0 / iy
    c[7] = (ix * (ix - iy) + ixz * ixz) / gam
    c[8] = ix / gam


@kernel
def rate_dynamics(p, q, r, M, c, out):
    """Eq 5: [dp, dq, dr] from body rates and body moments M via c1..c9."""
    out[0] = (c[0] * r + c[1] * p) * q + c[2] * M[0] + c[3] * M[2]
    out[1] = c[4] * p * r - c[5] * (p * p - r * r) + c[6] * M[1]
    out[2] = (c[7] * p - c[1] * r) * q + c[3] * M[0] + c[8] * M[2]


@kernel
def attitude_kinematics(alpha, beta, mu, gamma, p, q, r, dchi, dgamma, out):
    """Eq 4: [dalpha_k, dbeta_k, dmu] from body rates and the path rates (see module docstring)."""
    ca, sa, cb, sb = math.cos(alpha), math.sin(alpha), math.cos(beta), math.sin(beta)
    cm, sm, cg, sg = math.cos(mu), math.sin(mu), math.cos(gamma), math.sin(gamma)
    out[0] = q - sb / cb * (p * ca + r * sa) - (cm * dgamma + sm * cg * dchi) / cb
    out[1] = p * sa - r * ca - sm * dgamma + cm * cg * dchi
    out[2] = (p * ca + r * sa + dgamma * sb * cm + dchi * (sg * cb + sb * sm * cg)) / cb


@kernel
def body_forces(x, u, wind_ned, wind_rates, rho, ac, work, F, M):
    """Aerodynamic + thrust force and moment in body axes at the plant state (work >= 18)."""
    C = work[:9].reshape((3, 3))
    dcm_body_to_ned(x[IX_QUAT:IX_QUAT + 4], C)
    va = work[9:12]
    body_air_velocity(x, wind_ned, C, va)
    F[0], F[1], F[2], M[0], M[1], M[2] = forces_moments(
        va[0], va[1], va[2], x[10], x[11], x[12], wind_rates[0], wind_rates[1], wind_rates[2], u,
        rho, ac)


@kernel
def path_frame_forces(fs, F, Ck, out):
    """Body force F rotated into the kinematic frame K: out = C(alpha_k, beta_k) F."""
    kinematic_dcm(fs.alpha_k, fs.beta_k, Ck)
    for i in range(3):
        out[i] = Ck[i, 0] * F[0] + Ck[i, 1] * F[1] + Ck[i, 2] * F[2]


@kernel
def wind_axis_rhs(x, u, wind_ned, wind_rates, rho, g, ac, work, fs, out):
    """Derivatives of [Vk, y, z, chi, gamma, alpha_k, beta_k, mu, p, q, r] from eqs 1-5.

    Independent of the body-axis plant's integration form: forces are rotated into the
    kinematic frame (eq 3), angles follow eq 4 and rates eq 5. work >= 48 floats; fs receives
    the flight state.
    """
    F = work[18:21]
    M = work[21:24]
    body_forces(x, u, wind_ned, wind_rates, rho, ac, work, F, M)
    flight_state(x, wind_ned, work[24:33], fs)
    Fk = work[33:36]
    path_frame_forces(fs, F, work[36:45].reshape((3, 3)), Fk)
    m = ac.mass_kg
    vk, gam, chi, mu = fs.Vk, fs.gamma, fs.chi, fs.mu
    cm, sm = math.cos(mu), math.sin(mu)
    out[PD_VK] = Fk[0] / m - g * math.sin(gam)
    out[PD_Y] = vk * math.cos(gam) * math.sin(chi)
    out[PD_Z] = -vk * math.sin(gam)
    out[PD_CHI] = (cm * Fk[1] - sm * Fk[2]) / (m * vk * math.cos(gam))
    out[PD_GAMMA] = -((sm * Fk[1] + cm * Fk[2]) / m + g * math.cos(gam)) / vk
    attitude_kinematics(fs.alpha_k, fs.beta_k, mu, gam, x[10], x[11], x[12],
                        out[PD_CHI], out[PD_GAMMA], out[PD_ALPHA:PD_MU + 1])
    c = work[36:45]
    inertia_coefficients(ac, c)
    rate_dynamics(x[10], x[11], x[12], M, c, out[PD_P:PD_R + 1])
