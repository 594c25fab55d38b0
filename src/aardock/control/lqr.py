"""LQR: linear-quadratic docking control with integral action (the standard AAR design).

A single linear state feedback, designed once at build time on the linearisation of the
controller's own aircraft model (App. A, the nominal record, never the truth plant's) at the
scenario's trim; no gain scheduling.

Model. The 6-DOF body-axis plant of ``receiver.plant`` (Stevens & Lewis, Aircraft Control and
Simulation, 3rd ed., sec. 1.7, flat earth) written in a minimal state

    x = [u, v, w, p, q, r, phi, theta, psi, y_p, z_p]

(body velocity, body rates, 3-2-1 Euler angles, and the probe tip's east and down position)
with the 3-2-1 Euler kinematic equations (Stevens & Lewis, sec. 1.4)

    dphi   = p + tan(theta) (q sin(phi) + r cos(phi))
    dtheta = q cos(phi) - r sin(phi)
    dpsi   = (q sin(phi) + r cos(phi)) / cos(theta)

and the probe kinematics d(p_p)/dt = C (v_b + omega x p_bp) (paper eqs 1 and 9 differentiated,
p_bp fixed in the body), its east and down rows. North position is left out (nothing depends
on it; the along-track motion is the ground speed Vk = |C v_b|, an output). The density is held
at the tanker's altitude (0.3 m of height changes it by 3e-5 relative). The plant derivative
f(x, u) (forces and moments of ``receiver.aircraft.forces_moments`` in the scenario's steady
wind) is differentiated by central differences about the trim (``receiver.trim.trim_level``
of the controller's record at the tanker's altitude and speed),

    A_ij = (f_i(x* + h_j e_j, u*) - f_i(x* - h_j e_j, u*)) / (2 h_j),   B likewise,

with h_j = 6e-6 (1 + |x*_j|) (about eps^(1/3) of the variable's scale, the step that balances
truncation O(h^2) against rounding O(eps/h)).

Discrete design at the controller's sample period T (``scn.control_dt_s``). Zero-order hold
(Franklin, Powell & Workman, Digital Control of Dynamic Systems, 3rd ed., ch. 4):
Ad = e^(A T), Gamma(h) = int_0^h e^(A s) ds B, both from one matrix exponential,
expm([[A, B], [0, 0]] h) = [[e^(A h), Gamma(h)], [0, I]]. A computation delay tau (the
scenario's ``computation_delay_s``) = n T + f T (0 <= f < 1) applies u_(k-n-1) over the first
f T of each period and u_(k-n) over the rest (the same book's delayed-input equivalent, ch. 4):

    x_(k+1) = Ad x_k + e^(A (1-f) T) Gamma(f T) u_(k-n-1) + Gamma((1-f) T) u_(k-n),

and the past commands u_(k-1) .. u_(k-m) (m = n + [f > 0], at most MAX_DELAY_SAMPLES) become
states. Integral action (the servo augmentation of the same book's state-space design):
three integrators of the probe y, z error and of the ground-speed error, updated as the code
updates them (forward Euler), xi_(k+1) = xi_k + T [y_p, z_p, c_Vk x]_k, with c_Vk = dVk/dx (central differences). The
augmented state z = [x - x*, xi, u_(k-1) - u*, ..., u_(k-m) - u*] has

    z_(k+1) = Aa z_k + Ba (u_k - u*),

and the discrete LQR gain minimises sum z' Q z + (u - u*)' R (u - u*):
P = Aa' P Aa - Aa' P Ba (R + Ba' P Ba)^-1 Ba' P Aa + Q (``scipy.linalg.solve_discrete_are``),
K = (R + Ba' P Ba)^-1 Ba' P Aa. Q and R are diagonal by Bryson's rule from the scenario's
``[controller.lqr]`` excursions (``control.lqr_gains``), plus the ground-speed output weight
c_Vk' c_Vk / Vk_max^2; the past-command states are not weighted.

Law (each sample): u = clip(u* - K z, lo, hi), the limits of the scenario's actuators.
Measured state: velocity_body, body_rates, the Euler angles of attitude_quat against the trim
(psi wrapped to +-pi); the body-velocity reference is the trim's scaled by Vk_ref / Vk* (so a
commanded ground speed other than the trim's is not fought by the velocity feedback). Probe
error: the CG command is eq 12 exactly as ``cascade.docking_reference`` builds it, drogue =
measured CG + R_IB p_bp + drogue_rel, command = drogue - R_IB p_bp, with the current arm (the
design's position state is the probe itself, whose attitude dependence the model holds, so no
low-pass of the arm is needed): e = y_cg - command = probe - drogue = -drogue_rel. Before
``tracking`` the probe command is the CG station plus the arm latched when station keeping
began (the first sample, or a sample where tracking stops, e.g. at a docking capture), so that a
station that moves slowly (aligned with the drogue, ``Navigation.station_align_tau_s``) keeps the
arm it started with. Anti-windup by conditional integration
(Astrom & Hagglund, Advanced PID Control, 2006, ch. 3, integrator windup): integrator i is
frozen in a sample when some command u_j is beyond its limit and the integrator's increment
would drive u_j further out (-K_(j,i) T e_i has the sign of the excess). Start: the past-command states hold
the trim controls the actuators start at, and the integrators are set so that the first
command equals those controls in least squares (bumpless start: the controller's trim differs
from the truth's in the tanker's wake).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from scipy.linalg import expm, solve_discrete_are

from ..compiled import kernel
from ..receiver.aircraft import aircraft_params, load_aircraft
from ..receiver.atmosphere import G0
from ..receiver.frames import dcm_body_to_ned, euler_from_quat, quat_from_euler
from ..receiver.plant import NX, plant_rhs, plant_workspace
from ..receiver.trim import trim_level
from ..records import Field, dtype_of
from .linalg3 import solve3

NAME = "lqr"

X_NAMES = ("u", "v", "w", "p", "q", "r", "phi", "theta", "psi", "y", "z")
N_X = len(X_NAMES)              # physical perturbation states
INT_NAMES = ("int_y", "int_z", "int_vk")
N_I = len(INT_NAMES)            # integrators
N_U = 4                         # [aileron, elevator, rudder, throttle]
MAX_DELAY_SAMPLES = 4           # past commands the design can hold as states
N_Z_MAX = N_X + N_I + N_U * MAX_DELAY_SAMPLES
FD_REL_STEP = 6e-6              # central-difference step, relative to 1 + |x|

PARAMS_FIELDS = (
    Field("K", (N_U, N_Z_MAX), "SI", "LQR gain on z = [x - x*, xi, past commands - u*] (unused columns 0)"),
    Field("n_z", (), "1", "used columns of K", "i8"),
    Field("n_delay", (), "1", "past-command states m", "i8"),
    Field("u_trim", (N_U,), "rad, 1", "trim controls u* of the controller's model"),
    Field("v_trim_body", (3,), "m/s", "trim body velocity u*, v*, w*"),
    Field("euler_trim", (3,), "rad", "trim phi*, theta*, psi*"),
    Field("vk_trim_mps", (), "m/s", "trim ground speed Vk*"),
    Field("u_lo", (N_U,), "rad, 1", "lower command limits (the scenario's actuators)"),
    Field("u_hi", (N_U,), "rad, 1", "upper command limits"),
    Field("dt_s", (), "s", "controller sample period T"),
)
PARAMS = dtype_of(PARAMS_FIELDS)

STATE_FIELDS = (
    Field("z", (N_Z_MAX,), "SI", "augmented perturbation state (this sample)"),
    Field("xi", (N_I,), "m s, m", "integrators of e_y, e_z (m s) and e_Vk (m)"),
    Field("u_past", (MAX_DELAY_SAMPLES, N_U), "rad, 1", "past commands u_(k-1) .. u_(k-m) minus u*"),
    Field("arm_hold", (2,), "m", "y, z of R_IB p_bp latched when station keeping began"),
    Field("was_tracking", (), "1", "1: the previous sample tracked the drogue"),
    Field("u0", (N_U,), "rad, 1", "the actuators' start (the truth's trim controls)"),
    Field("started", (), "1", "1 after the first sample"),
    Field("u_raw", (N_U,), "rad, 1", "unclipped command (scratch)"),
    Field("C", (3, 3), "1", "measured body -> NED DCM (scratch)"),
    Field("e", (N_I,), "m, m/s", "integrated errors (scratch)"),
    Field("M3", (3, 3), "", "normal-equation matrix of the bumpless start (scratch)"),
    Field("b3", (3,), "", "right-hand side of the bumpless start (scratch)"),
)
STATE = dtype_of(STATE_FIELDS)

OUTPUT_FIELDS = (
    Field("err_y", (), "m", "probe y error to the drogue (or to the station)"),
    Field("err_z", (), "m", "probe z error"),
    Field("err_Vk", (), "m/s", "ground-speed error"),
    Field("int_y", (), "m s", "integral of err_y"),
    Field("int_z", (), "m s", "integral of err_z"),
    Field("int_Vk", (), "m", "integral of err_Vk"),
    Field("cmd_y", (), "m", "CG y command (eq 12, or the station)"),
    Field("cmd_z", (), "m", "CG z command"),
    Field("cmd_aileron", (), "rad", "aileron command (clipped)"),
    Field("cmd_elevator", (), "rad", "elevator command (clipped)"),
    Field("cmd_rudder", (), "rad", "rudder command (clipped)"),
    Field("cmd_throttle", (), "1", "throttle command (clipped)"),
    Field("saturated", (), "1", "number of commands beyond their limits"),
    Field("frozen", (), "1", "number of integrators frozen by the anti-windup"),
    Field("d_phi", (), "rad", "roll perturbation"),
    Field("d_theta", (), "rad", "pitch perturbation"),
    Field("d_psi", (), "rad", "yaw perturbation"),
)
OUTPUT = dtype_of(OUTPUT_FIELDS)


# ---- design (Python) -----------------------------------------------------------------------
@dataclass(frozen=True)
class Design:
    """The LQR design of a scenario: the linear model, the weights and the gain."""

    A: np.ndarray          # continuous A (N_X x N_X)
    B: np.ndarray          # continuous B (N_X x N_U)
    c_vk: np.ndarray       # dVk/dx (N_X,)
    Aa: np.ndarray         # discrete augmented A (n_z x n_z)
    Ba: np.ndarray         # discrete augmented B (n_z x N_U)
    Q: np.ndarray
    R: np.ndarray
    P: np.ndarray          # Riccati solution
    K: np.ndarray          # gain (N_U x n_z)
    x_trim: np.ndarray     # trim of the minimal state
    u_trim: np.ndarray
    trim: object           # receiver.trim.Trim of the controller's model
    dt_s: float
    n_delay: int
    rho: float
    wind_ned: np.ndarray
    ac: object             # the controller's aircraft record
    lo: np.ndarray
    hi: np.ndarray


class _Model:
    """f(x, u) of the minimal state (module docstring) for one aircraft record and condition."""

    def __init__(self, ac, rho: float, g: float, wind_ned):
        self.ac, self.rho, self.g = ac, rho, g
        self.wind = np.asarray(wind_ned, dtype=float)
        self.work, self.x13, self.xdot = plant_workspace(), np.zeros(NX), np.zeros(NX)
        self.q, self.C = np.zeros(4), np.zeros((3, 3))
        self.probe = np.asarray(ac.probe_body_m, dtype=float).copy()

    def _full_state(self, x):
        x13 = self.x13
        x13[:] = 0.0
        x13[3:6] = x[0:3]
        x13[10:13] = x[3:6]
        quat_from_euler(x[6], x[7], x[8], self.q)
        x13[6:10] = self.q
        dcm_body_to_ned(self.q, self.C)
        return x13

    def rhs(self, x, u) -> np.ndarray:
        """dx/dt of the minimal state."""
        x13 = self._full_state(x)
        plant_rhs(x13, np.asarray(u, dtype=float), self.wind, np.zeros(3), self.rho, self.g, self.ac,
                  self.work, self.xdot)
        p, q, r = x[3:6]
        phi, theta = x[6], x[7]
        sp, cp, tt, ct = math.sin(phi), math.cos(phi), math.tan(theta), math.cos(theta)
        vp = self.C @ (x[0:3] + np.cross(x[3:6], self.probe))
        return np.r_[self.xdot[3:6], self.xdot[10:13], p + tt * (q * sp + r * cp),
                     q * cp - r * sp, (q * sp + r * cp) / ct, vp[1], vp[2]]

    def ground_speed(self, x) -> float:
        """Vk = |C v_b|."""
        self._full_state(x)
        return float(np.linalg.norm(self.C @ x[0:3]))


def _central_jacobian(fun, x0, steps) -> np.ndarray:
    """d fun / d x at x0 by central differences with per-variable steps."""
    cols = []
    for j, h in enumerate(steps):
        xp, xm = x0.copy(), x0.copy()
        xp[j] += h
        xm[j] -= h
        cols.append((np.atleast_1d(fun(xp)) - np.atleast_1d(fun(xm))) / (2.0 * h))
    return np.column_stack(cols)


def linearise(model: _Model, x0, u0):
    """(A, B, c_vk) of the minimal state at (x0, u0) by central differences."""
    x0, u0 = np.asarray(x0, float), np.asarray(u0, float)
    A = _central_jacobian(lambda x: model.rhs(x, u0), x0, FD_REL_STEP * (1.0 + np.abs(x0)))
    B = _central_jacobian(lambda u: model.rhs(x0, u), u0, FD_REL_STEP * (1.0 + np.abs(u0)))
    c_vk = _central_jacobian(model.ground_speed, x0, FD_REL_STEP * (1.0 + np.abs(x0)))[0]
    return A, B, c_vk


def zoh(A, B, h: float):
    """(e^(A h), Gamma(h) = int_0^h e^(A s) ds B) from expm([[A, B], [0, 0]] h)."""
    n, m = B.shape
    M = np.zeros((n + m, n + m))
    M[:n, :n], M[:n, n:] = A, B
    E = expm(M * h)
    return E[:n, :n], E[:n, n:]


def augmented_system(A, B, c_vk, T: float, delay_s: float):
    """(Aa, Ba, m): the discrete augmented system of the module docstring, m past commands."""
    n_full = int(math.floor(delay_s / T + 1e-9))
    f = delay_s / T - n_full
    if f < 1e-9:
        f = 0.0
    m = n_full + (1 if f > 0.0 else 0)
    if m > MAX_DELAY_SAMPLES:
        raise ValueError(f"controller.computation_delay_s = {delay_s} s is {delay_s / T:g} controller "
                         f"samples; the lqr design holds at most {MAX_DELAY_SAMPLES}")
    Ad, _ = zoh(A, B, T)
    G = {}  # past index j (u_(k-j)) -> its matrix in x_(k+1)
    if f == 0.0:
        G[n_full] = zoh(A, B, T)[1]
    else:
        E_late, G_late = zoh(A, B, (1.0 - f) * T)
        G[n_full] = G_late
        G[n_full + 1] = E_late @ zoh(A, B, f * T)[1]
    nz = N_X + N_I + N_U * m
    Aa, Ba = np.zeros((nz, nz)), np.zeros((nz, N_U))
    Aa[:N_X, :N_X] = Ad
    iy, iz = X_NAMES.index("y"), X_NAMES.index("z")
    C_I = np.zeros((N_I, N_X))
    C_I[0, iy], C_I[1, iz], C_I[2] = 1.0, 1.0, c_vk
    Aa[N_X:N_X + N_I, :N_X] = T * C_I
    Aa[N_X:N_X + N_I, N_X:N_X + N_I] = np.eye(N_I)

    def slot(j):  # columns of u_(k-j), j >= 1
        s0 = N_X + N_I + N_U * (j - 1)
        return slice(s0, s0 + N_U)

    for j, Gj in G.items():
        if j == 0:
            Ba[:N_X] += Gj
        else:
            Aa[:N_X, slot(j)] += Gj
    if m >= 1:
        Ba[slot(1)] = np.eye(N_U)
    for j in range(2, m + 1):
        Aa[slot(j), slot(j - 1)] = np.eye(N_U)
    return Aa, Ba, m


def weights(gains, c_vk, m: int):
    """Bryson's rule: Q, R diagonal 1/x_max^2 (module docstring), + c_vk' c_vk / Vk_max^2."""
    att, rate = math.radians(gains.attitude_deg), math.radians(gains.rate_dps)
    xmax = [gains.velocity_mps] * 3 + [rate] * 3 + [att] * 3 + [gains.position_m] * 2
    imax = [gains.position_m * gains.integral_time_s] * 2 + [gains.ground_speed_mps * gains.integral_time_s]
    q = np.r_[1.0 / np.square(xmax), 1.0 / np.square(imax), np.zeros(N_U * m)]
    Q = np.diag(q)
    Q[:N_X, :N_X] += np.outer(c_vk, c_vk) / gains.ground_speed_mps ** 2
    umax = [math.radians(gains.aileron_deg), math.radians(gains.elevator_deg),
            math.radians(gains.rudder_deg), gains.throttle]
    R = np.diag(1.0 / np.square(umax))
    return Q, R


def dlqr(Aa, Ba, Q, R):
    """(K, P) of the discrete LQR (scipy's DARE solver)."""
    P = solve_discrete_are(Aa, Ba, Q, R)
    K = np.linalg.solve(R + Ba.T @ P @ Ba, Ba.T @ P @ Aa)
    return K, P


def design(scn) -> Design:
    """The LQR design of a scenario (module docstring): trim and linearise the controller's
    model, discretise at the controller's period with its computation delay, solve the DARE."""
    from ..sim.build import actuator_arrays

    data = load_aircraft(scn.receiver.aircraft)
    ac = aircraft_params(data)
    rho_model = 1 if scn.receiver.density_model == "exponential" else 0
    wind = np.asarray(scn.flows.steady_wind_ned_mps, dtype=float)
    tr = trim_level(scn.receiver.aircraft, scn.tanker.altitude_m, scn.tanker.speed_mps, wind_ned_mps=wind,
                    density_model=rho_model, ac=ac, ac_data=data, g=G0)
    x13 = tr.state()
    x0 = np.r_[x13[3:6], 0.0, 0.0, 0.0, 0.0, tr.theta_rad, tr.psi_rad, 0.0, 0.0]
    u0 = tr.controls()
    model = _Model(ac, tr.rho_kgm3, G0, wind)
    A, B, c_vk = linearise(model, x0, u0)
    T = scn.control_dt_s
    Aa, Ba, m = augmented_system(A, B, c_vk, T, scn.command_delay_steps * scn.timing.dt_s)
    Q, R = weights(scn.controller.lqr, c_vk, m)
    K, P = dlqr(Aa, Ba, Q, R)
    lo, hi = actuator_arrays(scn, data)[:2]
    return Design(A, B, c_vk, Aa, Ba, Q, R, P, K, x0, u0, tr, T, m, tr.rho_kgm3, wind, ac, lo, hi)


def params_of(d: Design) -> np.ndarray:
    """The PARAMS record of a design."""
    rec = np.zeros(1, PARAMS)
    p = rec[0]
    nz = d.K.shape[1]
    p["K"][:, :nz] = d.K
    p["n_z"], p["n_delay"] = nz, d.n_delay
    p["u_trim"] = d.u_trim
    p["v_trim_body"] = d.x_trim[0:3]
    p["euler_trim"] = d.x_trim[6:9]
    p["vk_trim_mps"] = d.trim.speed_mps
    p["u_lo"], p["u_hi"] = d.lo, d.hi
    p["dt_s"] = d.dt_s
    return rec


def build_params(scn) -> np.ndarray:
    """LQR parameter record of a scenario (``design``, then ``params_of``)."""
    return params_of(design(scn))


# ---- compiled law --------------------------------------------------------------------------
@kernel
def _wrap(a):
    """An angle in [-pi, pi)."""
    return (a + math.pi) % (2.0 * math.pi) - math.pi


@kernel
def _arm_yz(C, probe_b, i):
    """Row 1 + i (east, down) of R_IB p_bp."""
    j = 1 + i
    return C[j, 0] * probe_b[0] + C[j, 1] * probe_b[1] + C[j, 2] * probe_b[2]


@kernel
def _fill_state(p, s, meas, tracking, station_yz, vk_ref, ac, out):
    """The augmented state z (module docstring) from the measurement; the integrated errors in
    s.e; the logged errors and commands in out."""
    C, z = s.C, s.z
    dcm_body_to_ned(meas.attitude_quat, C)
    phi, theta, psi = euler_from_quat(meas.attitude_quat)
    scale = vk_ref / p.vk_trim_mps
    for i in range(3):
        z[i] = meas.velocity_body[i] - scale * p.v_trim_body[i]
        z[3 + i] = meas.body_rates[i]
    z[6] = _wrap(phi - p.euler_trim[0])
    z[7] = _wrap(theta - p.euler_trim[1])
    z[8] = _wrap(psi - p.euler_trim[2])
    # station keeping begins (the first sample, or tracking stops at a docking capture): latch
    # the arm with it
    if s.started == 0.0 or (s.was_tracking != 0.0 and not tracking):
        for i in range(2):
            s.arm_hold[i] = _arm_yz(C, ac.probe_body_m, i)
    s.was_tracking = 1.0 if tracking else 0.0
    for i in range(2):
        arm = _arm_yz(C, ac.probe_body_m, i)
        cg = meas.position_ned[1 + i]
        if tracking:  # eq 12: command = drogue - arm, drogue = cg + arm + drogue_rel
            cmd = cg + arm + meas.drogue_rel_ned[1 + i] - arm
            e = cg - cmd
        else:
            cmd = station_yz[i]
            e = cg + arm - (station_yz[i] + s.arm_hold[i])
        z[9 + i] = e
        s.e[i] = e
        if i == 0:
            out.cmd_y = cmd
        else:
            out.cmd_z = cmd
    vn = C[0, 0] * meas.velocity_body[0] + C[0, 1] * meas.velocity_body[1] + C[0, 2] * meas.velocity_body[2]
    ve = C[1, 0] * meas.velocity_body[0] + C[1, 1] * meas.velocity_body[1] + C[1, 2] * meas.velocity_body[2]
    vd = C[2, 0] * meas.velocity_body[0] + C[2, 1] * meas.velocity_body[1] + C[2, 2] * meas.velocity_body[2]
    s.e[2] = math.sqrt(vn * vn + ve * ve + vd * vd) - vk_ref
    for i in range(N_I):
        z[N_X + i] = s.xi[i]
    for j in range(p.n_delay):
        for i in range(N_U):
            z[N_X + N_I + N_U * j + i] = s.u_past[j, i]
    out.err_y, out.err_z, out.err_Vk = s.e[0], s.e[1], s.e[2]
    out.d_phi, out.d_theta, out.d_psi = z[6], z[7], z[8]


@kernel
def _feedback(p, s):
    """s.u_raw = u* - K z (unclipped)."""
    nz = p.n_z
    for j in range(N_U):
        acc = p.u_trim[j]
        for i in range(nz):
            acc -= p.K[j, i] * s.z[i]
        s.u_raw[j] = acc


@kernel
def init(p, s, meas, u0, rho, g, ac):
    """Start from the first measurement: past commands at the actuators' start u0; the
    integrators are set at the first step (``_bumpless``), where the station is known."""
    for i in range(N_U):
        s.u0[i] = u0[i]
    for j in range(MAX_DELAY_SAMPLES):
        for i in range(N_U):
            s.u_past[j, i] = u0[i] - p.u_trim[i]
    for i in range(N_I):
        s.xi[i] = 0.0
    for i in range(N_Z_MAX):
        s.z[i] = 0.0
    s.started = 0.0


@kernel
def _bumpless(p, s):
    """Integrators xi minimising |u* - K z(xi) - u0|^2 (least squares over the four inputs:
    K_I xi = u* - K z(0) - u0 through its 3 x 3 normal equations K_I' K_I xi = K_I' r)."""
    for i in range(N_I):
        s.xi[i] = 0.0
        s.z[N_X + i] = 0.0
    _feedback(p, s)  # u_raw = u* - K z with xi = 0
    for a in range(N_I):
        acc = 0.0
        for j in range(N_U):
            acc += p.K[j, N_X + a] * (s.u_raw[j] - s.u0[j])
        s.b3[a] = acc
        for b in range(N_I):
            acc = 0.0
            for j in range(N_U):
                acc += p.K[j, N_X + a] * p.K[j, N_X + b]
            s.M3[a, b] = acc
    solve3(s.M3, s.b3, s.xi)
    for i in range(N_I):
        s.z[N_X + i] = s.xi[i]


@kernel
def step(p, s, meas, u_applied, tracking, station_yz, vk_ref, rho, ac, u_out, out):
    """One LQR sample (module docstring): state, u = clip(u* - K z), conditional integration."""
    _fill_state(p, s, meas, tracking, station_yz, vk_ref, ac, out)
    if s.started == 0.0:
        _bumpless(p, s)
        s.started = 1.0
    _feedback(p, s)
    nsat = 0
    nfrozen = 0
    for j in range(N_U):
        u_out[j] = min(p.u_hi[j], max(p.u_lo[j], s.u_raw[j]))
        if u_out[j] != s.u_raw[j]:
            nsat += 1
    for i in range(N_I):
        inc = p.dt_s * s.e[i]
        freeze = False
        for j in range(N_U):
            du = -p.K[j, N_X + i] * inc
            if (s.u_raw[j] > p.u_hi[j] and du > 0.0) or (s.u_raw[j] < p.u_lo[j] and du < 0.0):
                freeze = True
        if freeze:
            nfrozen += 1
        else:
            s.xi[i] += inc
    for j in range(p.n_delay - 1, 0, -1):
        for i in range(N_U):
            s.u_past[j, i] = s.u_past[j - 1, i]
    if p.n_delay > 0:
        for i in range(N_U):
            s.u_past[0, i] = u_out[i] - p.u_trim[i]
    out.int_y, out.int_z, out.int_Vk = s.xi[0], s.xi[1], s.xi[2]
    out.cmd_aileron, out.cmd_elevator, out.cmd_rudder, out.cmd_throttle = u_out[0], u_out[1], u_out[2], u_out[3]
    out.saturated = nsat
    out.frozen = nfrozen
