"""Docking metrics accumulated inside the compiled loop (no log needed).

The same definitions as ``analysis.metrics.docking_metrics`` (Su et al. 2018, Sec. 5), over the
window t >= metrics_start_s - 1e-6 dt: R = |(e_y, e_z)| [m]; R_max; time outside R0 = dt x the
number of samples with R > R0 [s]; ITAE_e = trapezoidal integral of t |e| dt (absolute time)
[m s^2, or m s for e_Vk = Vk - V_tanker]; max |e_y|, |e_z|; per applied control, RMS and total
variation sum |u_(k+1) - u_k| and the largest rate max |u_(k+1) - u_k| / dt (rad/s for
the surfaces, 1/s for the throttle: the rate the actuators actually applied) and the
peak-to-peak excursion max u - min u, and the RMS rate sqrt(mean((u_(k+1) - u_k)^2)) / dt.
A test compares them with the numpy computation on the log.
"""

from __future__ import annotations

import math

import numpy as np

from ..compiled import kernel
from ..records import Field, dtype_of

ONLINE_METRICS = dtype_of((
    Field("n", (), "1", "samples in the window", "i8"),
    Field("R_max_m", (), "m", "largest probe-drogue y-z distance"),
    Field("n_outside", (), "1", "samples with R > R0", "i8"),
    Field("itae_y", (), "m s2", "ITAE of e_y"),
    Field("itae_z", (), "m s2", "ITAE of e_z"),
    Field("itae_vk", (), "m s", "ITAE of Vk - V_tanker"),
    Field("max_abs_ey_m", (), "m", "largest |e_y|"),
    Field("max_abs_ez_m", (), "m", "largest |e_z|"),
    Field("sum_sq_u", (4,), "", "sum of squares of each applied control"),
    Field("tv_u", (4,), "", "total variation of each applied control"),
    Field("max_rate_u", (4,), "1/s", "largest |u_(k+1) - u_k| / dt of each applied control"),
    Field("sum_sq_rate_u", (4,), "1/s2", "sum of squares of each applied control's rate"),
    Field("min_u", (4,), "", "smallest value of each applied control"),
    Field("max_u", (4,), "", "largest value of each applied control"),
    Field("prev_t", (), "s", "previous sample time"),
    Field("prev_fy", (), "m s", "previous t |e_y|"),
    Field("prev_fz", (), "m s", "previous t |e_z|"),
    Field("prev_fvk", (), "m", "previous t |e_Vk|"),
    Field("prev_u", (4,), "", "previous applied controls"),
))


def new_online_metrics() -> np.ndarray:
    """A zeroed accumulator (length-1 record array)."""
    return np.zeros(1, ONLINE_METRICS)


@kernel
def accumulate(m, t, t0, dt, R0, e_y, e_z, e_vk, u):
    """Add one sample to the accumulator m (a record) when t is inside the window."""
    if t < t0 - 1e-6 * dt:
        return
    R = math.sqrt(e_y * e_y + e_z * e_z)
    fy, fz, fvk = t * abs(e_y), t * abs(e_z), t * abs(e_vk)
    if m.n == 0:
        m.R_max_m = R
        m.max_abs_ey_m, m.max_abs_ez_m = abs(e_y), abs(e_z)
        for i in range(4):
            m.min_u[i] = u[i]
            m.max_u[i] = u[i]
    else:
        h = t - m.prev_t
        m.itae_y += 0.5 * (m.prev_fy + fy) * h
        m.itae_z += 0.5 * (m.prev_fz + fz) * h
        m.itae_vk += 0.5 * (m.prev_fvk + fvk) * h
        m.R_max_m = max(m.R_max_m, R)
        m.max_abs_ey_m = max(m.max_abs_ey_m, abs(e_y))
        m.max_abs_ez_m = max(m.max_abs_ez_m, abs(e_z))
        for i in range(4):
            m.tv_u[i] += abs(u[i] - m.prev_u[i])
            m.max_rate_u[i] = max(m.max_rate_u[i], abs(u[i] - m.prev_u[i]) / dt)
            m.sum_sq_rate_u[i] += ((u[i] - m.prev_u[i]) / dt) ** 2
            m.min_u[i] = min(m.min_u[i], u[i])
            m.max_u[i] = max(m.max_u[i], u[i])
    if R > R0:
        m.n_outside += 1
    for i in range(4):
        m.sum_sq_u[i] += u[i] * u[i]
        m.prev_u[i] = u[i]
    m.prev_t, m.prev_fy, m.prev_fz, m.prev_fvk = t, fy, fz, fvk
    m.n += 1


def metrics_from_accumulator(m: np.ndarray, dt: float, names=("aileron", "elevator", "rudder", "throttle")) -> dict:
    """The accumulated metrics as the dict ``analysis.metrics.docking_metrics`` returns."""
    r = m[0]
    n = int(r["n"])
    if n < 2:
        raise ValueError(f"fewer than two samples in the metrics window ({n})")
    out = {"R_max": float(r["R_max_m"]), "time_outside_R0": float(int(r["n_outside"]) * dt),
           "itae_ey": float(r["itae_y"]), "itae_ez": float(r["itae_z"]), "itae_evk": float(r["itae_vk"]),
           "max_abs_ey": float(r["max_abs_ey_m"]), "max_abs_ez": float(r["max_abs_ez_m"])}
    for j, name in enumerate(names):
        out[f"rms_{name}"] = float(math.sqrt(r["sum_sq_u"][j] / n))
        out[f"tv_{name}"] = float(r["tv_u"][j])
        out[f"max_rate_{name}"] = float(r["max_rate_u"][j])
        out[f"pp_{name}"] = float(r["max_u"][j] - r["min_u"][j])
        out[f"rms_rate_{name}"] = float(math.sqrt(r["sum_sq_rate_u"][j] / (n - 1)))
    return out
