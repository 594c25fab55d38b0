"""BHOSM: back-stepping high-order sliding-mode docking control (Su et al. 2018, eqs 12-28).

The cascade of ``control.cascade`` with the back-stepping cross terms c2, c3, c4 and, in the
rate loop, the super-twisting law (eq 23):

    Uact = B4^-1 (-F4^ + dnu3/dt - w4 - c4),   w4 = b sig(e4)^1/2 + integral a sign(e4) dt,

with a = 1.1 L, b = 1.5 sqrt(L) (Levant 1998; L = ``st_L``) and the cross term
c4 = B3^T e3 / (|B3|_F^2 / 3) (|B3|_F ~ sqrt(3) for the near-orthogonal B3).
"""

from __future__ import annotations

import math

import numpy as np

from ..compiled import kernel
from ..records import Field, dtype_of
from . import cascade
from .cascade import CASCADE_OUTPUT, CASCADE_PARAM_FIELDS, CASCADE_STATE
from .linalg3 import solve3
from .smc import sgn, sig

NAME = "bhosm"
PARAMS = dtype_of(CASCADE_PARAM_FIELDS + (
    Field("st_a", (3,), "rad/s3", "super-twisting integral gains a = 1.1 L"),
    Field("st_b", (3,), "rad^0.5/s^1.5", "super-twisting proportional gains b = 1.5 sqrt(L)"),
    Field("cross_terms", (), "1", "1: back-stepping cross terms on (ablation switch)"),
    Field("st_boundary", (), "rad/s", "boundary layer of the super-twisting law (0: the paper's law)"),
    Field("st_implicit", (), "1", "1: implicit discretisation of the super-twisting law"),
))
STATE = CASCADE_STATE
OUTPUT = CASCADE_OUTPUT


def build_params(scn) -> np.ndarray:
    """BHOSM parameter record from the scenario's gains (Table 1, decoded in the guide)."""
    rec = np.zeros(1, PARAMS)
    cascade.cascade_params(rec[0], scn, scn.control_dt_s)
    L = scn.controller.gains.st_L
    rec[0]["st_a"] = 1.1 * L
    rec[0]["st_b"] = 1.5 * math.sqrt(L)
    rec[0]["cross_terms"] = 1.0 if scn.controller.gains.cross_terms else 0.0
    rec[0]["st_boundary"] = scn.controller.gains.st_boundary_radps
    rec[0]["st_implicit"] = 1.0 if scn.controller.gains.st_discretization == "implicit" else 0.0
    return rec


@kernel
def super_twisting_terms(e, phi):
    """(sig(e)^1/2, sign(e)) of the super-twisting law, or inside a boundary layer |e| < phi
    their continuous replacements (e / sqrt(phi), e / phi), which meet the exact ones at
    |e| = phi (Slotine & Li, Applied Nonlinear Control, sec. 7.3, applied to both terms)."""
    if phi > 0.0 and abs(e) < phi:
        return e / phi ** 0.5, e / phi
    return sig(e, 0.5), sgn(e)


@kernel
def implicit_super_twisting(e, z, a, b, h):
    """One step of the implicitly discretised super-twisting law; returns (w, z_next).

    Continuous law (the rate loop's error e, driven as de/dt = -w + disturbance):
    w = b sig(e)^1/2 + z, dz/dt = a sign(e). Implicit Euler (Brogliato, Polyakov & Efimov,
    "The implicit discretization of the super-twisting sliding-mode control algorithm", IEEE
    TAC 65(8), 2020) evaluates both switching terms at the predicted next error of the
    nominal loop, e+ = e - h w, with the set-valued sign zeta in Sgn(e+) and z+ = z + h a zeta:

        e+ = x - h b sqrt|e+| zeta - h^2 a zeta,   x = e - h z.

    If |x| <= h^2 a the solution is e+ = 0 with zeta = x / (h^2 a) in [-1, 1]; otherwise
    zeta = sign(x) and r = sqrt|e+| solves r^2 + h b r - (|x| - h^2 a) = 0,
    r = 2 (|x| - h^2 a) / (sqrt(h^2 b^2 + 4 (|x| - h^2 a)) + h b) (the form without
    cancellation). Then w = b r zeta + z+, exactly (e - e+) / h.

    The prediction knows only the law itself: in the rate loop the disturbance left after the
    observer's cancellation and the cross term c4 are not in it. Under a constant disturbance
    d the loop settles with w = d, constant from step to step (forward Euler keeps a sign
    chattering of order h a in w), and a steady error h d, where forward Euler's error is of
    order h^2 a: the implicit law is smoother, not closer (units: e rad/s, z and w rad/s^2,
    a rad/s^3, b rad^1/2/s^3/2).
    """
    x = e - h * z
    thr = h * h * a
    if abs(x) <= thr:
        zeta = x / thr if thr > 0.0 else 0.0
        r = 0.0
    else:
        zeta = 1.0 if x > 0.0 else -1.0
        excess = abs(x) - thr
        r = 2.0 * excess / (math.sqrt(h * h * b * b + 4.0 * excess) + h * b)
    z_next = z + h * a * zeta
    return b * r * zeta + z_next, z_next


@kernel
def rate_law(p, s, cross, u_out):
    """Eq 23: the super-twisting rate loop (after ``cascade.outer_loops``)."""
    X, B3, B4, v3, v3b, e3 = s.X, s.B3, s.B4, s.v3, s.v3b, s.e3
    ref = s.td1 if p.filtered_errors != 0.0 else s.cmd
    nb = 0.0
    for i in range(3):
        for j in range(3):
            nb += B3[i, j] ** 2
    nb /= 3.0
    for i in range(3):
        c4 = 0.0
        if cross:  # with the command filter, of the compensated error v3 = e3 - xi3 (Farrell)
            c4 = (B3[0, i] * e3[0] + B3[1, i] * e3[1] + B3[2, i] * e3[2]) / nb
            if p.cf_on != 0.0:
                c4 -= (B3[0, i] * s.xi3[0] + B3[1, i] * s.xi3[1] + B3[2, i] * s.xi3[2]) / nb
        e4 = X[8 + i] - ref[8 + i]
        if p.st_implicit != 0.0:
            w4, s.st_int[i] = implicit_super_twisting(e4, s.st_int[i], p.st_a[i], p.st_b[i], p.dt_s)
        else:
            root, sign = super_twisting_terms(e4, p.st_boundary)
            w4 = p.st_b[i] * root + s.st_int[i]
            s.st_int[i] += p.dt_s * p.st_a[i] * sign
        v3b[i] = -s.fh[8 + i] + s.nu3_rate[i] - w4 - c4
    solve3(B4, v3b, v3)
    u_out[0], u_out[1], u_out[2] = v3[0], v3[1], v3[2]
    if p.cf_on != 0.0:
        cascade.command_filter(p, s, u_out)


@kernel
def init(p, s, meas, u0, rho, g, ac):
    """Start the controller from the first measurement (see ``cascade.cascade_init``)."""
    cascade.cascade_init(p, s, meas, u0, rho, g, ac)


@kernel
def step(p, s, meas, u_applied, tracking, station_yz, vk_ref, rho, ac, u_out, out):
    """One BHOSM sample: observers, eq-12 command, outer loops, super-twisting rate loop."""
    cross = p.cross_terms != 0.0
    cascade.read_measurement(meas, s)
    cascade.observer_update(p, s, u_applied, rho, ac)
    cascade.docking_reference(p, s, meas, ac, tracking, station_yz)
    cascade.outer_loops(p, s, tracking, vk_ref, rho, ac, cross, u_out, out)
    rate_law(p, s, cross, u_out)
    cascade.log_estimates(s, out)
