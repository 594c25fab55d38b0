"""Affine cascade of Su et al. 2018 (eqs 6-8, App. B), re-derived on the exact eqs 2-5.

    dVk = fVk + BVk dT                 BVk = Tmax cos(alpha_k + sigma) cos(beta_k) / m
    dX1 = F1 + B1 X2,  X1 = [y, z]     B1 = diag(Vk, -Vk)
    dX2 = F2 + B2 t,   X2 = [chi, gamma], t = [a sin mu, a cos mu], a = alpha_k - alpha_0
                                       B2 = Q S cLa / (m Vk) diag(1 / cos gamma, 1)
    dX3 = F3 + B3 X4,  X3 = [alpha_k, beta_k, mu], X4 = [p, q, r]   B3 from eq 4
    dX4 = F4 + B4 Uact, Uact = [da, de, dr]                         B4 = Q S (inertia mix) (b, c) c_delta

The flow angles in X3 are the path (ground-velocity) angles alpha_k, beta_k, so eq 4 is exact and
every wind effect (alpha_w, beta_w, the wind-rate damping, the part of lift that acts along the
air-relative rather than the ground-relative normal) sits in the lumped disturbances F_i, as the
paper intends. Q is the dynamic pressure of the measured airspeed.

Deviation from the paper: t measures the angle of attack from the zero-lift line,
alpha_0 = -cL0/cLa, so that lift Q S cLa (alpha_k - alpha_0) is exactly linear in t. With the
paper's t = alpha [sin mu, cos mu] the constant lift Q S cL0 would rotate with mu inside F2, so
the "disturbance" would depend on the control itself (cL0 = 0.13 is most of the Learjet's cruise
lift).
"""

from __future__ import annotations

import math

from ..compiled import kernel
from .aircraft import (
    max_thrust,
)
from .flightpath import (
    PD_ALPHA,
    PD_CHI,
    PD_GAMMA,
    PD_MU,
    PD_P,
    PD_R,
    PD_VK,
    PD_Y,
    PD_Z,
    attitude_kinematics,
    body_forces,
    flight_state,
    inertia_coefficients,
    path_frame_forces,
    rate_dynamics,
)


@kernel
def zero_lift_alpha(ac):
    """alpha_0 = -cL0 / cLa (rad), the angle of attack of zero lift."""
    return -ac.cL0 / ac.cLa


@kernel
def virtual_input(fs, ac, out):
    """t = (alpha_k - alpha_0) [sin mu, cos mu] (eq 6 with the zero-lift reference)."""
    a = fs.alpha_k - zero_lift_alpha(ac)
    out[0] = a * math.sin(fs.mu)
    out[1] = a * math.cos(fs.mu)


@kernel
def loop_matrices(fs, rho, ac, c, B1, B2, B3, B4):
    """Input matrices of the cascade at the flight state fs; returns BVk.

    B1, B2: diagonals (2,), B3, B4: (3, 3); c: scratch (9,) for the inertia coefficients.
    """
    m = ac.mass_kg
    vk, gam = fs.Vk, fs.gamma
    ak, bk = fs.alpha_k, fs.beta_k
    qs = 0.5 * rho * fs.airspeed ** 2 * ac.wing_area_m2
    B1[0], B1[1] = vk, -vk
    k2 = qs * ac.cLa / (m * vk)
    B2[0], B2[1] = k2 / math.cos(gam), k2
    ca, sa, cb, sb = math.cos(ak), math.sin(ak), math.cos(bk), math.sin(bk)
    B3[0, 0], B3[0, 1], B3[0, 2] = -ca * sb / cb, 1.0, -sa * sb / cb
    B3[1, 0], B3[1, 1], B3[1, 2] = sa, 0.0, -ca
    B3[2, 0], B3[2, 1], B3[2, 2] = ca / cb, 0.0, sa / cb
    inertia_coefficients(ac, c)
    lb, mc = qs * ac.span_m, qs * ac.chord_m
    B4[0, 0] = lb * (c[2] * ac.clda + c[3] * ac.cnda)
    B4[0, 1] = 0.0
    B4[0, 2] = lb * (c[2] * ac.cldr + c[3] * ac.cndr)
    B4[1, 0], B4[1, 1], B4[1, 2] = 0.0, mc * c[6] * ac.cmde, 0.0
    B4[2, 0] = lb * (c[3] * ac.clda + c[8] * ac.cnda)
    B4[2, 1] = 0.0
    B4[2, 2] = lb * (c[3] * ac.cldr + c[8] * ac.cndr)
    return max_thrust(rho, ac) * math.cos(ak + ac.sigma_rad) * cb / m


@kernel
def lumped_disturbances(x, u, wind_ned, wind_rates, rho, g, ac, work, fs, out):
    """Explicit lumped terms [fVk, F1(2), F2(2), F3(3), F4(3)] in the PD_* layout (App. B).

    fVk and F4 are the derivatives with the input set to zero (the loops are affine in dT and
    Uact); F2 removes the lift part Q S cLa alpha_k from the kinematic-frame normal force; F3 is
    eq 4 without the body-rate terms. work >= 60 floats.
    """
    m = ac.mass_kg
    u0 = work[48:52]
    u0[0], u0[1], u0[2], u0[3] = u[0], u[1], u[2], 0.0
    F = work[52:55]
    M = work[55:58]
    body_forces(x, u0, wind_ned, wind_rates, rho, ac, work, F, M)
    flight_state(x, wind_ned, work[18:27], fs)
    Fk = work[27:30]
    path_frame_forces(fs, F, work[30:39].reshape((3, 3)), Fk)
    vk, gam, chi, mu = fs.Vk, fs.gamma, fs.chi, fs.mu
    out[PD_VK] = Fk[0] / m - g * math.sin(gam)
    out[PD_Y] = vk * math.cos(gam) * math.sin(chi) - vk * chi
    out[PD_Z] = -vk * math.sin(gam) + vk * gam
    # full-force path rates (thrust included: it is not an input of the X2 loop)
    T = max_thrust(rho, ac) * u[3]
    Ck = work[30:39].reshape((3, 3))
    tb0, tb2 = T * ac.cos_sigma, -T * ac.sin_sigma
    fy = Fk[1] + Ck[1, 0] * tb0 + Ck[1, 2] * tb2
    fz = Fk[2] + Ck[2, 0] * tb0 + Ck[2, 2] * tb2
    cm, sm = math.cos(mu), math.sin(mu)
    lift_lin = 0.5 * rho * fs.airspeed ** 2 * ac.wing_area_m2 * ac.cLa * (fs.alpha_k - zero_lift_alpha(ac))
    dchi = (cm * fy - sm * fz) / (m * vk * math.cos(gam))
    dgam = -((sm * fy + cm * fz) / m + g * math.cos(gam)) / vk
    out[PD_CHI] = (cm * fy - sm * (fz + lift_lin)) / (m * vk * math.cos(gam))
    out[PD_GAMMA] = -((sm * fy + cm * (fz + lift_lin)) / m + g * math.cos(gam)) / vk
    attitude_kinematics(fs.alpha_k, fs.beta_k, mu, gam, 0.0, 0.0, 0.0, dchi, dgam,
                        out[PD_ALPHA:PD_MU + 1])
    # moments with the surfaces at zero
    u0[0], u0[1], u0[2], u0[3] = 0.0, 0.0, 0.0, u[3]
    body_forces(x, u0, wind_ned, wind_rates, rho, ac, work, F, M)
    c = work[39:48]
    inertia_coefficients(ac, c)
    rate_dynamics(x[10], x[11], x[12], M, c, out[PD_P:PD_R + 1])
