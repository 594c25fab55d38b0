"""ADRC: linear active disturbance rejection control on the paper's cascade.

Su et al.'s earlier docking design (their ref [9]: Su, Wang, Yao, Huang, Qin, Aerosp. Sci.
Technol. 61, 2017) closes all five loops by feedback linearisation with Han's TDs and an
extended state observer (ESO) per loop; Su et al. 2018 (sec. 4) keep its FL laws and TDs, swap
the ESO for their HOSMO and call the result FLC (eq 48). This controller is that design with
the ESO put back, in its linear, bandwidth-parametrised form (Gao 2003, "Scaling and
bandwidth-parameterization based controller tuning", ACC): the cascade of ``control.cascade``
(eq 12, TDs, the eq-8 map of t* into [alpha*, 0, mu*], no back-stepping cross terms), with

- per loop component x' = F + b u (the affine split of eqs 6-8, b u from ``receiver.affine``),
  a second-order linear ESO in place of the super-twisting observer:

      x^' = b u + F^ + 2 w_o (x - x^),      F^' = w_o^2 (x - x^)

  (Gao's observer gains beta_1 = 2 w_o, beta_2 = w_o^2: both poles at -w_o). Its estimation
  errors ex = x - x^, eF = F - F^ obey ex' = eF - 2 w_o ex, eF' = dF/dt - w_o^2 ex, i.e. the
  characteristic polynomial s^2 + 2 w_o s + w_o^2 = (s + w_o)^2, driven by dF/dt only.
- per loop the linear law on the controller bandwidth w_c, u = b^-1 (-F^ + x*' - w_c e)
  (eqs 14, 17, 20, 26 and 48 with H = w_c and no cross terms): with F^ = F the error obeys
  e' = -w_c e. Every loop of the cascade is first order in its own virtual input, so no loop
  needs the PD form of a second-order channel.

Discretisation of the ESO (exact, first-order hold): over a controller step h the observer is
the linear system z' = A z + G w(t), z = [x^, F^], w = [x, b u],

      A = [[-2 w_o, 1], [-w_o^2, 0]],   G = [[2 w_o, 1], [w_o^2, 0]],

and with w linear between its samples w0 (step k-1) and w1 (step k),

      z1 = Phi z0 + (Gam0 - Gam1 / h) w0 + (Gam1 / h) w1,
      Phi = e^(A h),  Gam0 = int_0^h e^(A s) ds G,  Gam1 = int_0^h e^(A s) (h - s) ds G,

(variation of constants with w(t) = w0 + (w1 - w0) t / h; substitute s = h - t). The three
matrices are the blocks of exp([[A, G, 0], [0, 0, I], [0, 0, 0]] h) (Van Loan 1978) and are
computed once per loop when the parameter record is built. The hold is exact for the signals
the loops see between samples up to their curvature: the measured x and the state-driven
inputs B1 X2, B2 t, B3 X4 are interpolated between samples; the actuated inputs (throttle
and surfaces) are held over the step by the actuators (u_applied), so their b u runs from
b(X_(k-1)) u_applied to b(X_k) u_applied. The estimate is stable for every w_o h (its poles are
e^(-w_o h)), so no substeps are needed.

Bandwidths: ``[controller.adrc]`` (``control.adrc_gains``), one w_c and one w_o per loop
(Vk, X1, X2, X3, X4); by default w_c = the scenario's H gain of that loop and w_o = 4 w_c.
"""

from __future__ import annotations

import numpy as np
from scipy.linalg import expm

from ..compiled import kernel
from ..records import Field, dtype_of
from . import cascade
from .adrc_gains import LOOPS, WO_MAX
from .cascade import CASCADE_OUTPUT, CASCADE_PARAM_FIELDS, CASCADE_STATE_FIELDS, N_LOOP
from .flc import rate_law

NAME = "adrc"
PARAMS = dtype_of(CASCADE_PARAM_FIELDS + (
    Field("wo", (N_LOOP,), "1/s", "ESO bandwidths [Vk, X1(2), X2(2), X3(3), X4(3)] (H holds w_c)"),
    Field("eso_phi", (N_LOOP, 2, 2), "", "ESO transition e^(A h), state [x^, F^]"),
    Field("eso_w0", (N_LOOP, 2, 2), "", "ESO input matrix of the previous sample [x, b u]"),
    Field("eso_w1", (N_LOOP, 2, 2), "", "ESO input matrix of the current sample [x, b u]"),
))
# own fields first: a record that only appends fields to CASCADE_STATE would be taken by numba for
# a subtype of it (an experimental feature, with a warning) instead of a record of its own
STATE = dtype_of((
    Field("bu_start", (N_LOOP,), "loop/s", "b u at the start of the step (previous sample's b)"),
    Field("B4_prev", (3, 3), "", "B4 at the previous sample"),
    Field("bvk_prev", (), "m/s2", "BVk at the previous sample"),
) + CASCADE_STATE_FIELDS)
OUTPUT = CASCADE_OUTPUT  # fhat_*: the ESO estimates



def eso_matrices(wo: float, h: float) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """(Phi, W0, W1) of the exactly discretised ESO with bandwidth wo over a step h, first-order
    hold: z_k = Phi z_(k-1) + W0 w_(k-1) + W1 w_k, z = [x^, F^], w = [x, b u] (module docstring)."""
    A = np.array([[-2.0 * wo, 1.0], [-wo * wo, 0.0]])
    G = np.array([[2.0 * wo, 1.0], [wo * wo, 0.0]])
    M = np.zeros((6, 6))
    M[0:2, 0:2] = A
    M[0:2, 2:4] = G
    M[2:4, 4:6] = np.eye(2)
    E = expm(M * h)
    phi, gam0, gam1 = E[0:2, 0:2], E[0:2, 2:4], E[0:2, 4:6]
    return phi, gam0 - gam1 / h, gam1 / h


def bandwidths(scn) -> tuple[list[float], list[float]]:
    """Per-loop (w_c, w_o) [Vk, X1, X2, X3, X4] from ``[controller.adrc]`` and, for the w_c not
    given, the scenario's H gains. Raises ValueError naming controller.adrc.wo_ratio when a
    derived w_o exceeds the observer bound."""
    a, g = scn.controller.adrc, scn.controller.gains
    H = (g.H_vk, g.H1, g.H2, g.H3, g.H4)
    wc, wo = [], []
    for loop, h_gain in zip(LOOPS, H, strict=True):
        c = getattr(a, f"wc{loop}")
        c = h_gain if c is None else c
        if c <= 0.0:
            raise ValueError(f"controller.adrc.wc{loop}: the bandwidth must be > 0; the scenario's "
                             f"H gain of that loop is {h_gain:g} (give wc{loop})")
        o = getattr(a, f"wo{loop}")
        if o is None:
            o = a.wo_ratio * c
            if o > WO_MAX:
                raise ValueError(f"controller.adrc.wo_ratio: wo_ratio * w_c = {o:g} rad/s on loop "
                                 f"{loop.strip('_')} exceeds {WO_MAX:g} rad/s (give wo{loop})")
        wc.append(c)
        wo.append(o)
    return wc, wo


def build_params(scn) -> np.ndarray:
    """ADRC parameter record: the cascade's shared fields (TDs, limits, eq 12) from the scenario's
    gains, H replaced by the bandwidths w_c, and the ESO matrices of each loop at the controller
    step."""
    rec = np.zeros(1, PARAMS)
    r = rec[0]
    cascade.cascade_params(r, scn, scn.control_dt_s)
    wc, wo = bandwidths(scn)
    per = [0, 1, 1, 2, 2, 3, 3, 3, 4, 4, 4]  # loop of each component
    r["H"] = [wc[j] for j in per]
    r["wo"] = [wo[j] for j in per]
    r["Gamma"] = 0.0  # unused: no super-twisting observer
    r["observer_phi"] = 0.0
    for i, j in enumerate(per):
        r["eso_phi"][i], r["eso_w0"][i], r["eso_w1"][i] = eso_matrices(wo[j], scn.control_dt_s)
    return rec


@kernel
def eso_step(phi, w0, w1, xhat, fhat, x0, bu0, x1, bu1):
    """One exact step of one ESO: returns (x^, F^) at step k from step k-1 (``eso_matrices``)."""
    xn = (phi[0, 0] * xhat + phi[0, 1] * fhat + w0[0, 0] * x0 + w0[0, 1] * bu0
          + w1[0, 0] * x1 + w1[0, 1] * bu1)
    fn = (phi[1, 0] * xhat + phi[1, 1] * fhat + w0[1, 0] * x0 + w0[1, 1] * bu0
          + w1[1, 0] * x1 + w1[1, 1] * bu1)
    return xn, fn


@kernel
def eso_update(p, s, u_applied, rho, ac):
    """Advance every ESO from the previous sample to this one (call after
    ``cascade.read_measurement``, before the laws; u_applied: the input held over the step).

    b u per loop as in ``cascade.observer_update`` (B1 X2, B2 t, B3 X4, B4 Uact, BVk dT at the
    measured state); the actuated channels start the step at the previous sample's b times
    u_applied. Sets fprev = fhat: ``cascade.outer_loops`` feeds the laws the two-step mean
    (fhat + fprev) / 2, which nulls the super-twisting observer's Nyquist chatter; the linear
    ESO has none, so the laws get the current estimate.
    """
    X, B4, bu, b0 = s.X, s.B4, s.bu, s.bu_start
    cascade.measured_loop_states(s.fs, s.xm, X)
    ready = s.observer_ready != 0.0
    for i in range(N_LOOP):
        b0[i] = s.buprev[i]
    if ready:  # actuated channels: the held input with the previous sample's b
        b0[0] = s.bvk_prev * u_applied[3]
        for i in range(3):
            b0[8 + i] = (s.B4_prev[i, 0] * u_applied[0] + s.B4_prev[i, 1] * u_applied[1]
                         + s.B4_prev[i, 2] * u_applied[2])
    bvk = cascade.loop_inputs(s, u_applied, rho, ac)
    if ready:
        for i in range(N_LOOP):
            s.xhat[i], s.fhat[i] = eso_step(p.eso_phi[i], p.eso_w0[i], p.eso_w1[i], s.xhat[i],
                                            s.fhat[i], s.xprev[i], b0[i], X[i], bu[i])
    for i in range(N_LOOP):
        s.xprev[i] = X[i]
        s.buprev[i] = bu[i]
        s.fprev[i] = s.fhat[i]
    for i in range(3):
        for j in range(3):
            s.B4_prev[i, j] = B4[i, j]
    s.bvk_prev = bvk
    s.observer_ready = 1.0


@kernel
def init(p, s, meas, u0, rho, g, ac):
    """Start from the first measurement (``cascade.cascade_init``: x^ at the measured state,
    F^ at the model's lumped terms for the trim controls)."""
    cascade.cascade_init(p, s, meas, u0, rho, g, ac)
    for i in range(N_LOOP):
        s.bu_start[i] = 0.0
    for i in range(3):
        for j in range(3):
            s.B4_prev[i, j] = 0.0
    s.bvk_prev = 0.0


@kernel
def step(p, s, meas, u_applied, tracking, station_yz, vk_ref, rho, ac, u_out, out):
    """One ADRC sample: ESOs, eq-12 command, outer loops and rate loop on w_c (no cross terms)."""
    cascade.read_measurement(meas, s)
    eso_update(p, s, u_applied, rho, ac)
    cascade.docking_reference(p, s, meas, ac, tracking, station_yz)
    cascade.outer_loops(p, s, tracking, vk_ref, rho, ac, False, u_out, out)
    rate_law(p, s, u_out)
    cascade.log_estimates(s, out)
