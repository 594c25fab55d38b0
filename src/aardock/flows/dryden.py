"""Dryden atmospheric turbulence (MIL-F-8785C / MIL-HDBK-1797), exactly discretised.

Outputs are columns ``[u, v, w, p, q, r]`` (m/s, rad/s) in body-like axes of an aircraft
flying north straight and level: u along the flight path (north), v to the right (east),
w down, which is NED for the tanker and receiver of aardock.

Sign of the angular columns. MIL-F-8785C (Sec. 3.7.2) and MIL-HDBK-1797 define the gust
rates p_g = dw_g/dy, q_g = dw_g/dx, r_g = -dv_g/dx, with Hq = +-(s/V)/(1 + 4b s/(pi V)) Hw and
Hr = -+(s/V)/(1 + 3b s/(pi V)) Hv; flying forward at V through a frozen field, d/dx = (1/V) d/dt,
so the upper signs realise those definitions. aardock's wind rates follow Etkin (Etkin & Reid,
Dynamics of Flight; flows/field.py): p_w = dW_z/dy, q_w = -dW_z/dx, r_w = +dW_y/dx, the rigid
rotation of the air over the airframe, which aircraft.forces_moments subtracts from the body
rates (p - p_w, q - q_w, r - r_w). The p, q, r columns are these wind rates: p_w = p_g,
q_w = -q_g, r_w = -r_g (WIND_RATE_SIGN). With the upper signs q = -(1/V) dw/dt and
r = +(1/V) dv/dt, each through its span filter: the sign of the rates field.effective_wind
takes from winds sampled over the airframe, so flows/total.py adds both without conversion.

Each shaping filter is a linear system ``x' = A x + B eta`` driven by unit-intensity white
noise (two-sided PSD 1); B carries a factor sqrt(pi) relative to the specification's
transfer functions, which assume noise of PSD pi, so that the output's one-sided temporal
PSD over omega in [0, inf) is |H_spec(j omega)|^2 = Phi(Omega)/V. It is sampled exactly:
``x[k+1] = Ad x[k] + F eta[k]`` with ``Ad = expm(A Ts)`` and ``F F^T = Qd`` (Van Loan).

State layout (8 states, one standard normal per state and step):
``[u | v1, v2, v_lag | w1, w2, w_lag | p]``; ``*_lag`` is v (w) low-passed with the r (q)
filter's time constant, so that (v - v_lag)/(V tau) is (s/V)/(1 + tau s) applied to v (w):
r_g (q_g) is -+ (+-) that, and the output r_w (q_w) its negative.
"""

from __future__ import annotations

import math
import tomllib
from importlib import resources
from typing import Literal

import numpy as np
import scipy.linalg
from pydantic import BaseModel, ConfigDict, Field, StrictInt

from .. import records
from ..compiled import kernel

FT = 0.3048  # m per ft (exact)
KT = 1852.0 / 3600.0  # m/s per knot (exact)

LEVELS = ("none", "poe_2e-1", "poe_1e-1", "light", "moderate", "poe_1e-4", "severe", "poe_1e-6")
Level = Literal[
    "none", "poe_2e-1", "poe_1e-1", "light", "moderate", "poe_1e-4", "severe", "poe_1e-6"
]

# ---- compiled-parameter record ---------------------------------------------------------------
DRYDEN_NSTATE = 8
DRYDEN_NOUT = 6
DRYDEN_PARAM_FIELDS = (
    records.Field("Ad", (DRYDEN_NSTATE, DRYDEN_NSTATE), "state/state", "transition expm(A Ts), block-diagonal"),
    records.Field("F", (DRYDEN_NSTATE, DRYDEN_NSTATE), "state", "noise factor F F^T = Qd, block lower-triangular"),
    records.Field("P0", (DRYDEN_NSTATE, DRYDEN_NSTATE), "state", "stationary-covariance factor P0 P0^T = P_inf"),
    records.Field("C", (DRYDEN_NOUT, DRYDEN_NSTATE), "out/state", "output matrix, rows [u, v, w, p, q, r]"),
    records.Field("Ts_s", (), "s", "sample time"),
)
DRYDEN_PARAMS = records.dtype_of(DRYDEN_PARAM_FIELDS)

# diagonal blocks of A (start, size): u, v/r, w/q, p
_BLOCKS = ((0, 1), (1, 3), (4, 3), (7, 1))

# output columns
GUST_U, GUST_V, GUST_W, GUST_P, GUST_Q, GUST_R = range(6)

# Etkin wind rate = WIND_RATE_SIGN x MIL gust rate, for q and r (q_w = -q_g, r_w = -r_g;
# p_w = p_g): see the module docstring.
WIND_RATE_SIGN = -1.0


def _load_table() -> dict:
    path = resources.files("aardock").joinpath("data", "turbulence", "mil-f-8785c.toml")
    text = path.read_text(encoding="utf-8")
    return tomllib.loads(text)


_TABLE = _load_table()


class DrydenSpec(BaseModel):
    """Turbulence settings as in MATLAB's Dryden block (spec, POE level, W20, wingspan, seed).

    level: POE row of MIL-F-8785C Fig. 7 (light 1e-2, moderate 1e-3, severe 1e-5; "none" = off).
    sigma_mps overrides sigma_u = sigma_v = sigma_w at every altitude (scale lengths unchanged).
    w20_mps: wind at 20 ft for h < 2000 ft; None takes 15/30/45 kt for light/moderate/severe.
    q_r_sign: sign variant of the specification's q_g, r_g transfer functions: "positive" =
    +q_g, -r_g (upper signs of MIL-F-8785C, q_g = dw_g/dx, r_g = -dv_g/dx), "negative" = the
    lower signs. The generator outputs the wind rates q_w = -q_g, r_w = -r_g (module
    docstring), so "positive" gives Etkin's q_w = -dW_z/dx, r_w = dW_y/dx for an aircraft
    flying forward through the field; "negative" reverses both.
    """

    model_config = ConfigDict(extra="forbid", frozen=True)

    level: Level = "light"
    spec: Literal["mil-f-8785c", "mil-hdbk-1797"] = "mil-f-8785c"
    sigma_mps: float | None = Field(default=None, ge=0.0)
    w20_mps: float | None = Field(default=None, ge=0.0)
    wingspan_m: float = Field(gt=0.0)
    seed: StrictInt = Field(default=0, ge=0)
    angular: bool = True
    q_r_sign: Literal["positive", "negative"] = "positive"


def make_rng(seed: int, stream: int = 0) -> np.random.Generator:
    """Generator for a seed and stream: PCG64(seed), jumped ``stream`` times (2^127 draws each).

    Stream 0 is ``Generator(PCG64(seed))``; other streams are independent of it.
    """
    bitgen = np.random.PCG64(seed)
    if stream:
        bitgen = bitgen.jumped(stream)
    return np.random.Generator(bitgen)


def _poe_sigma_mps(level: str, h_ft: float) -> float:
    """sigma (m/s) of a POE row of MIL-F-8785C Fig. 7, linear in altitude, clamped at the ends."""
    poe = _TABLE["poe"]
    row = next(r for r in poe["row"] if r["name"] == level)
    return float(np.interp(h_ft, poe["altitude_ft"], row["sigma_ftps"])) * FT


def _w20_mps(spec: DrydenSpec) -> float:
    if spec.w20_mps is not None:
        return spec.w20_mps
    defaults = _TABLE["w20_default_kt"]
    if spec.level not in defaults:
        raise ValueError(f"level {spec.level!r} has no default W20: set w20_mps (below 2000 ft)")
    return defaults[spec.level] * KT


def _low_altitude(h_ft: float, w20_mps: float) -> tuple[float, float, float, float]:
    """MIL-F-8785C low-altitude model (Figs. 10-11), h in ft; returns sigma_u, sigma_w (m/s),
    L_u, L_w (m): Lw = h, Lu = h/(a + b h)^1.2, sigma_w = 0.1 W20, sigma_u = sigma_w/(a + b h)^0.4.
    """
    lo = _TABLE["low_altitude"]
    h = max(h_ft, lo["altitude_min_ft"])
    base = lo["a"] + lo["b_per_ft"] * h
    sig_w = lo["sigma_w_per_w20"] * w20_mps
    sig_u = sig_w / base ** lo["sigma_exponent"]
    return sig_u, sig_w, h / base ** lo["length_exponent"] * FT, h * FT


def dryden_intensity(altitude_m: float, spec: DrydenSpec) -> tuple[float, ...]:
    """Intensities and scale lengths (sigma_u, sigma_v, sigma_w, L_u, L_v, L_w) in m/s and m.

    MIL-F-8785C Sec. 3.7: low-altitude formulas below 1000 ft, POE table (Fig. 7) with
    L = 1750 ft above 2000 ft, linear interpolation of sigma and L between the values at 1000
    and 2000 ft (as MATLAB's block). MIL-HDBK-1797 lengths are returned as L_v = L_u/2, L_w/2.
    """
    if spec.level == "none":
        return 0.0, 0.0, 0.0, *_lengths_high(spec)
    h_ft = altitude_m / FT
    lo_max = _TABLE["low_altitude"]["altitude_max_ft"]
    hi_min = _TABLE["high_altitude"]["altitude_min_ft"]
    l_hi = _TABLE["high_altitude"]["scale_length_ft"] * FT
    if h_ft >= hi_min:
        s = _poe_sigma_mps(spec.level, h_ft)
        su = sw = s
        lu = lw = l_hi
    else:
        w20 = _w20_mps(spec)
        su, sw, lu, lw = _low_altitude(min(h_ft, lo_max), w20)
        if h_ft > lo_max:
            f = (h_ft - lo_max) / (hi_min - lo_max)
            s_hi = _poe_sigma_mps(spec.level, hi_min)
            su, sw = su + f * (s_hi - su), sw + f * (s_hi - sw)
            lu, lw = lu + f * (l_hi - lu), lw + f * (l_hi - lw)
    if spec.sigma_mps is not None:
        su = sw = spec.sigma_mps
    lv = lu
    if spec.spec == "mil-hdbk-1797":
        lv, lw = lu / 2.0, lw / 2.0
    return su, su, sw, lu, lv, lw


def _lengths_high(spec: DrydenSpec) -> tuple[float, float, float]:
    l_hi = _TABLE["high_altitude"]["scale_length_ft"] * FT
    half = 0.5 if spec.spec == "mil-hdbk-1797" else 1.0
    return l_hi, l_hi * half, l_hi * half


def _continuous_system(V, intensities, wingspan_m, spec):
    """A (8x8), B (8x4), C (6x8) of the shaping filters for unit-intensity white noise.

    Hu = su sqrt(2Lu/(pi V))/(1 + T s), Hv = sv sqrt(Lv/(pi V))(1 + sqrt3 T s)/(1 + T s)^2, T = L/V,
    Hp = sw sqrt(0.8/V)(pi/(4b))^(1/6)/(Lw^(1/3)(1 + 4b s/(pi V))),
    Hq = +-(s/V)/(1 + 4b s/(pi V)) Hw, Hr = -+(s/V)/(1 + 3b s/(pi V)) Hv, each times sqrt(pi)
    (MIL-F-8785C Sec. 3.7.2 and Table; MIL-HDBK-1797 lengths converted to its convention).
    The rows of C for q and r output the wind rates q_w = -q_g, r_w = -r_g (module docstring).
    """
    su, sv, sw, lu, lv, lw = intensities
    if spec.spec == "mil-hdbk-1797":  # Hv with 2Lv and Lv halved: same filter with 2Lv
        lv, lw = 2.0 * lv, 2.0 * lw
    b = wingspan_m
    sq_pi = math.sqrt(math.pi)
    A = np.zeros((8, 8))
    B = np.zeros((8, 4))
    C = np.zeros((6, 8))
    # u: first order
    tu = lu / V
    A[0, 0] = -1.0 / tu
    B[0, 0] = sq_pi * su * math.sqrt(2.0 * lu / (math.pi * V)) / tu
    C[GUST_U, 0] = 1.0
    sign_q = 1.0 if spec.q_r_sign == "positive" else -1.0  # upper or lower MIL signs
    ang = 1.0 if spec.angular else 0.0
    # v with r (s0 = 1), w with q (s0 = 4): controllable canonical form plus a lag state;
    # sgn = WIND_RATE_SIGN x the MIL sign: the outputs are the wind rates -q_g, -r_g
    for s0, sig, length, tau, col, col_rate, sgn, noise in (
        (1, sv, lv, 3.0 * b / (math.pi * V), GUST_V, GUST_R, WIND_RATE_SIGN * -sign_q, 1),
        (4, sw, lw, 4.0 * b / (math.pi * V), GUST_W, GUST_Q, WIND_RATE_SIGN * sign_q, 2),
    ):
        t = length / V
        k = sig * math.sqrt(length / (math.pi * V)) / t**2
        A[s0, s0 + 1] = 1.0
        A[s0 + 1, s0] = -1.0 / t**2
        A[s0 + 1, s0 + 1] = -2.0 / t
        B[s0 + 1, noise] = sq_pi
        c = np.array([k, k * math.sqrt(3.0) * t])
        C[col, s0 : s0 + 2] = c
        A[s0 + 2, s0 : s0 + 2] = c / tau
        A[s0 + 2, s0 + 2] = -1.0 / tau
        C[col_rate, s0 : s0 + 2] = ang * sgn * c / (V * tau)
        C[col_rate, s0 + 2] = -ang * sgn / (V * tau)
    # p: first order, own noise
    tp = 4.0 * b / (math.pi * V)
    kp = sw * math.sqrt(0.8 / V) * (math.pi / (4.0 * b)) ** (1.0 / 6.0) / lw ** (1.0 / 3.0)
    A[7, 7] = -1.0 / tp
    B[7, 3] = ang * sq_pi * kp / tp
    C[GUST_P, 7] = 1.0
    return A, B, C


def _sqrt_factor(M: np.ndarray) -> np.ndarray:
    """Lower-triangular L with L L^T = M (Cholesky); eigen-factor if M is only semi-definite."""
    M = 0.5 * (M + M.T)
    out = np.zeros_like(M)
    for s, m in _BLOCKS:  # block-diagonal: factor each block alone
        blk = M[s : s + m, s : s + m]
        if not np.any(blk):
            continue
        try:
            out[s : s + m, s : s + m] = np.linalg.cholesky(blk)
        except np.linalg.LinAlgError:
            lam, U = np.linalg.eigh(blk)
            G = U * np.sqrt(np.clip(lam, 0.0, None))
            r = np.linalg.qr(G.T, mode="r")  # G G^T = R^T R: lower-triangular R^T
            out[s : s + m, s : s + m] = r.T
    return out


def dryden_filters(V, intensities, wingspan_m, spec: DrydenSpec, Ts) -> np.ndarray:
    """Exact ZOH discretisation of the Dryden filters: the ``DRYDEN_PARAMS`` record (length-1 array).

    Ad = expm(A Ts); Qd = int_0^Ts e^{A t} B B^T e^{A^T t} dt by Van Loan (1978):
    expm([[-A, B B^T], [0, A^T]] Ts) = [[., G], [0, Ad^T]], Qd = Ad G. P_inf solves
    A P + P A^T + B B^T = 0. V airspeed (m/s), Ts (s), intensities as dryden_intensity.
    """
    if not (V > 0.0 and Ts > 0.0):
        raise ValueError(f"V and Ts must be > 0, got V={V}, Ts={Ts}")
    A, B, C = _continuous_system(V, intensities, wingspan_m, spec)
    n = A.shape[0]
    Qc = B @ B.T
    M = np.zeros((2 * n, 2 * n))
    M[:n, :n] = -A
    M[:n, n:] = Qc
    M[n:, n:] = A.T
    E = scipy.linalg.expm(M * Ts)
    Ad = E[n:, n:].T
    Qd = Ad @ E[:n, n:]
    P_inf = scipy.linalg.solve_continuous_lyapunov(A, -Qc)
    rec = records.new_record(DRYDEN_PARAMS)
    p = rec[0]
    p["Ad"] = Ad
    p["F"] = _sqrt_factor(Qd)
    p["P0"] = _sqrt_factor(P_inf)
    p["C"] = C
    p["Ts_s"] = Ts
    return rec


@kernel
def dryden_init(params, eta, state):
    """Stationary initial state x0 = P0 eta, P0 P0^T = P_inf (eta: 8 standard normals)."""
    P0 = params[0].P0
    for i in range(DRYDEN_NSTATE):
        acc = 0.0
        for j in range(DRYDEN_NSTATE):
            acc += P0[i, j] * eta[j]
        state[i] = acc


@kernel
def dryden_advance(params, eta, state):
    """One exact step x <- Ad x + F eta in place (Ad, F block-diagonal; eta: 8 normals)."""
    Ad = params[0].Ad
    F = params[0].F
    for blk in range(4):
        s = 0 if blk == 0 else (1 if blk == 1 else (4 if blk == 2 else 7))
        m = 3 if (blk == 1 or blk == 2) else 1
        x0 = state[s]
        x1 = state[s + 1] if m == 3 else 0.0
        x2 = state[s + 2] if m == 3 else 0.0
        for i in range(m):
            row = s + i
            acc = Ad[row, s] * x0
            if m == 3:
                acc += Ad[row, s + 1] * x1 + Ad[row, s + 2] * x2
            for j in range(m):
                acc += F[row, s + j] * eta[s + j]
            state[row] = acc


@kernel
def dryden_output(params, state, out6):
    """Gust outputs [u, v, w, p, q, r] = C x (m/s, rad/s)."""
    C = params[0].C
    for i in range(DRYDEN_NOUT):
        acc = 0.0
        for j in range(DRYDEN_NSTATE):
            acc += C[i, j] * state[j]
        out6[i] = acc


@kernel
def dryden_series(n, params, normals, state, out):
    """Fill out[k] = C x_k for k < n, x_{k+1} = Ad x_k + F normals[k] (normals (n, 8)).

    state holds x_0 on entry (e.g. from dryden_init) and x_n on return, so chunks concatenate.
    """
    for k in range(n):
        dryden_output(params, state, out[k])
        dryden_advance(params, normals[k], state)


def _series(n, Ts, V, altitude_m, spec, stream):
    out = np.zeros((n, DRYDEN_NOUT))
    if spec.level == "none":
        return out
    params = dryden_filters(V, dryden_intensity(altitude_m, spec), spec.wingspan_m, spec, Ts)
    rng = make_rng(spec.seed, stream)
    state = np.zeros(DRYDEN_NSTATE)
    dryden_init(params, rng.standard_normal(DRYDEN_NSTATE), state)
    dryden_series(n, params, rng.standard_normal((n, DRYDEN_NSTATE)), state, out)
    return out


def dryden_time_series(duration_s, Ts, V, altitude_m, spec: DrydenSpec, stream: int = 0):
    """Turbulence seen at airspeed V (m/s): t (n,) s and out (n, 6) [u, v, w, p, q, r].

    n = floor(duration_s/Ts) + 1; random draws: make_rng(spec.seed, stream), first 8 normals
    for the stationary initial state, then an (n, 8) block. Distinct streams are independent.
    """
    n = int(math.floor(duration_s / Ts + 1e-9)) + 1
    return np.arange(n) * Ts, _series(n, Ts, V, altitude_m, spec, stream)


def frozen_gust_field(x_start_m, x_end_m, V, altitude_m, spec: DrydenSpec, dx_m, stream=0):
    """Frozen (Taylor) gust field along inertial x: (x0, dx, table (n, 6)).

    table[k] is the gust at x0 + k dx, generated as the series an aircraft flying north at V
    sees with Ts = dx/V; points at different x meet the same gust delayed by their dx/V.
    """
    n = int(math.ceil((x_end_m - x_start_m) / dx_m - 1e-9)) + 1
    return float(x_start_m), float(dx_m), _series(n, dx_m / V, V, altitude_m, spec, stream)


@kernel
def gust_at(x0, dx, table, x, out6):
    """Linear interpolation of a frozen gust table at x (m), clamped to its ends."""
    i, j, f = _gust_index(x0, dx, table.shape[0], x)
    for c in range(DRYDEN_NOUT):
        out6[c] = (1.0 - f) * table[i, c] + f * table[j, c]


@kernel
def gust_velocity_at(x0, dx, table, x):
    """The gust velocity (u, v, w) (m/s) of ``gust_at`` alone (the hose nodes take no rates):
    the same interpolation of the table's first three columns, so the same bits."""
    i, j, f = _gust_index(x0, dx, table.shape[0], x)
    return ((1.0 - f) * table[i, 0] + f * table[j, 0], (1.0 - f) * table[i, 1] + f * table[j, 1],
            (1.0 - f) * table[i, 2] + f * table[j, 2])


@kernel
def _gust_index(x0, dx, n, x):
    """Rows i, j = i + 1 and weight f of x (m) in a table of n rows from x0 by dx, clamped."""
    s = (x - x0) / dx
    if s <= 0.0:
        i, f = 0, 0.0
    elif s >= n - 1:
        i, f = n - 1, 0.0
    else:
        i = int(math.floor(s))
        f = s - i
    j = i + 1 if i + 1 < n else i
    return i, j, f
