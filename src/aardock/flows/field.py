"""Wind over the receiver: effective uniform wind and wind-induced rates (Dogan's approach).

The caller samples the wind (turbulence + wake + ...) at points along the receiver's wing
span, horizontal tail, fuselage and fin (body axes: x forward, y right, z down, origin at
the CG); ``effective_wind`` reduces the samples to a uniform wind and the rates
pw = dWz/dy, qw = -dWz/dx, rw = dWy/dx (Etkin & Reid, Dynamics of Flight: the air's rigid
rotation over the airframe, subtracted from the body rates in aircraft.forces_moments). The
Dryden angular columns (flows/dryden.py) use the same convention, which for q and r is the
negative of the MIL-F-8785C gust rates q_g = dw_g/dx, r_g = -dv_g/dx. Source: Dogan et al.,
J. Aircraft 42(6), 2005 (doi 10.2514/1.7579); docs/notes/flows-and-hose.md "Wind over a
receiver".
"""

from __future__ import annotations

import numpy as np

from aardock.flows.wake import wake_at, wake_velocity_xyz

from ..compiled import kernel

# Rows of the ``groups`` array (start, stop) of the sample points of each line.
GROUP_WING = 0
GROUP_TAIL = 1
GROUP_FUSELAGE = 2
GROUP_FIN = 3
N_GROUPS = 4


def _strips(lo: float, hi: float, n: int) -> tuple[np.ndarray, float]:
    """Midpoints of n equal strips of [lo, hi] and the strip length."""
    edges = np.linspace(lo, hi, n + 1)
    return 0.5 * (edges[:-1] + edges[1:]), abs(hi - lo) / n


def receiver_sample_points(
    span_m: float,
    tail_arm_m: float,
    fin_height_m: float,
    n_wing: int,
    *,
    tail_span_m: float,
    fuselage_length_m: float,
    n_tail: int = 5,
    n_fuselage: int = 7,
    n_fin: int = 4,
    fuselage_nose_x_m: float | None = None,
    chords_m: tuple[float, float, float, float] = (1.0, 1.0, 1.0, 1.0),
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Sample points on the receiver's lines, body axes (m), with weights and groups.

    Wing: y in [-b/2, b/2] at x = 0; tail: y in [-bt/2, bt/2] at x = -tail_arm; fuselage:
    x from the nose (default +L/2) to nose - L on the axis; fin: z in [-h, 0] at x = -tail_arm.
    Points are strip midpoints; weight = strip length x chord (chords_m: wing, tail,
    fuselage, fin), i.e. strip area. Returns points (M, 3), weights (M,), groups (4, 2) int64
    rows GROUP_* = [start, stop) into the point list.
    """
    if n_wing < 2 or n_fuselage < 2 or n_tail < 0 or n_fin < 0:
        raise ValueError("need n_wing >= 2, n_fuselage >= 2, n_tail >= 0, n_fin >= 0")
    for name, val in [("span_m", span_m), ("tail_arm_m", tail_arm_m),
                      ("fin_height_m", fin_height_m), ("tail_span_m", tail_span_m),
                      ("fuselage_length_m", fuselage_length_m)]:
        if not val > 0:
            raise ValueError(f"{name} must be > 0, got {val}")
    x_nose = 0.5 * fuselage_length_m if fuselage_nose_x_m is None else fuselage_nose_x_m
    lines = []
    s, ds = _strips(-0.5 * span_m, 0.5 * span_m, n_wing)
    lines.append((np.column_stack([0 * s, s, 0 * s]), ds * chords_m[0]))
    s, ds = _strips(-0.5 * tail_span_m, 0.5 * tail_span_m, n_tail) if n_tail else (
        np.zeros(0), 0.0)
    lines.append((np.column_stack([0 * s - tail_arm_m, s, 0 * s]), ds * chords_m[1]))
    s, ds = _strips(x_nose, x_nose - fuselage_length_m, n_fuselage)
    lines.append((np.column_stack([s, 0 * s, 0 * s]), ds * chords_m[2]))
    s, ds = _strips(0.0, -fin_height_m, n_fin) if n_fin else (np.zeros(0), 0.0)
    lines.append((np.column_stack([0 * s - tail_arm_m, 0 * s, s]), ds * chords_m[3]))
    points = np.concatenate([p for p, _ in lines]).astype(np.float64)
    weights = np.concatenate([np.full(len(p), w) for p, w in lines]).astype(np.float64)
    groups = np.zeros((N_GROUPS, 2), dtype=np.int64)
    k = 0
    for g, (p, _) in enumerate(lines):
        groups[g] = (k, k + len(p))
        k += len(p)
    return points, weights, groups


@kernel
def _slope(points, weights, samples, start, stop, axis, comp, acc2):
    # accumulate sum w (s - s_bar) W and sum w (s - s_bar)^2 of one line into acc2
    sw = 0.0
    sx = 0.0
    for i in range(start, stop):
        sw += weights[i]
        sx += weights[i] * points[i, axis]
    if sw <= 0.0:
        return
    xbar = sx / sw
    for i in range(start, stop):
        d = points[i, axis] - xbar
        acc2[0] += weights[i] * d * samples[i, comp]
        acc2[1] += weights[i] * d * d


@kernel
def effective_wind(points_body, weights, groups, samples_body, W_out3, rates_out3):
    """Uniform wind W (m/s) and wind rates (pw, qw, rw) (rad/s) from samples at the points.

    W = sum w_i W_i / sum w_i; pw = dWz/dy (wing and tail lines pooled), qw = -dWz/dx,
    rw = dWy/dx (fuselage line): weighted least-squares slopes about each line's centroid,
    dW/ds = sum w (s - s_bar) W / sum w (s - s_bar)^2 (Dogan et al. 2005; Etkin).
    """
    sw = 0.0
    W_out3[0] = 0.0
    W_out3[1] = 0.0
    W_out3[2] = 0.0
    for i in range(points_body.shape[0]):
        sw += weights[i]
        for j in range(3):
            W_out3[j] += weights[i] * samples_body[i, j]
    for j in range(3):
        W_out3[j] /= sw
    # rates_out3 doubles as the accumulator (numerator, denominator) before the final values
    rates_out3[0] = 0.0
    rates_out3[1] = 0.0
    _slope(points_body, weights, samples_body, groups[GROUP_WING, 0], groups[GROUP_WING, 1],
           1, 2, rates_out3)
    _slope(points_body, weights, samples_body, groups[GROUP_TAIL, 0], groups[GROUP_TAIL, 1],
           1, 2, rates_out3)
    pw = rates_out3[0] / rates_out3[1]
    f0, f1 = groups[GROUP_FUSELAGE, 0], groups[GROUP_FUSELAGE, 1]
    rates_out3[0] = 0.0
    rates_out3[1] = 0.0
    _slope(points_body, weights, samples_body, f0, f1, 0, 2, rates_out3)
    dwz_dx = rates_out3[0] / rates_out3[1]
    rates_out3[0] = 0.0
    rates_out3[1] = 0.0
    _slope(points_body, weights, samples_body, f0, f1, 0, 1, rates_out3)
    dwy_dx = rates_out3[0] / rates_out3[1]
    rates_out3[0] = pw
    rates_out3[1] = -dwz_dx
    rates_out3[2] = dwy_dx


@kernel
def wake_wind_ned(p_ned, tanker_pos_ned, params, out3):
    """Tanker-wake wind (m/s, NED) at ``p_ned`` for a tanker at ``tanker_pos_ned`` (m).

    The tanker flies north, level, so its axes are the NED axes: v = wake(p - p_tanker).
    """
    wake_velocity_xyz(p_ned[0] - tanker_pos_ned[0], p_ned[1] - tanker_pos_ned[1],
                      p_ned[2] - tanker_pos_ned[2], params, out3)


@kernel
def wake_samples_body(points_body, pos_ned, dcm_bn, tanker_pos_ned, params, samples_out, tmp3):
    """Wake wind in body axes at each receiver point; writes samples_out (M, 3), m/s.

    p_ned = pos + C_bn^T p_body; W_body = C_bn W_ned, with dcm_bn (3, 3) mapping NED
    vectors to body axes. tmp3 is a (3,) work array.
    """
    wake = params[0]
    for i in range(points_body.shape[0]):
        q0 = pos_ned[0] - tanker_pos_ned[0]
        q1 = pos_ned[1] - tanker_pos_ned[1]
        q2 = pos_ned[2] - tanker_pos_ned[2]
        for k in range(3):
            q0 += dcm_bn[k, 0] * points_body[i, k]
            q1 += dcm_bn[k, 1] * points_body[i, k]
            q2 += dcm_bn[k, 2] * points_body[i, k]
        tmp3[0], tmp3[1], tmp3[2] = wake_at(q0, q1, q2, wake)
        for j in range(3):
            samples_out[i, j] = (dcm_bn[j, 0] * tmp3[0] + dcm_bn[j, 1] * tmp3[1]
                                 + dcm_bn[j, 2] * tmp3[2])
