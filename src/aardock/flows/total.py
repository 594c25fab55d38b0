"""The total flow field of a docking run: steady wind + frozen turbulence + tanker wake + bow wave.

One ``FLOW_SWITCHES`` record ``fp`` (built by ``flow_switches``) switches the components and
holds the steady wind; the gust table, wake and bow-wave records come from their modules. The
hose nodes take the wind at their own positions; the receiver takes the effective uniform wind
and wind rates of Dogan's sampling (``field``) for the wake, plus the turbulence at its CG. The
1-D frozen Dryden field has no span-wise variation, so its angular components (p, q, r gusts)
are added as the receiver's wind rates instead of being sampled (no double counting). Both are
Etkin's wind rates pw = dWz/dy, qw = -dWz/dx, rw = dWy/dx (field.py; the Dryden columns are
converted from the MIL gust rates in dryden.py), the rates aircraft.forces_moments subtracts
from the body rates.
"""

from __future__ import annotations

import numpy as np

from .. import records
from ..compiled import kernel
from .bow_wave import bow_wave_velocity
from .dryden import gust_at, gust_velocity_at
from .field import effective_wind, wake_samples_body
from .wake import wake_at

FLOW_SWITCH_FIELDS = (
    records.Field("turbulence", (), "1", "1: frozen Dryden turbulence on"),
    records.Field("wake", (), "1", "1: tanker wake on"),
    records.Field("bow_wave", (), "1", "1: receiver bow wave on (at the hose nodes)"),
    records.Field("steady_wind_ned_mps", (3,), "m/s", "steady wind, NED"),
)
FLOW_SWITCHES = records.dtype_of(FLOW_SWITCH_FIELDS)


def flow_switches(turbulence: bool, wake: bool, bow_wave: bool, steady_wind_ned_mps=(0.0, 0.0, 0.0)) -> np.ndarray:
    """The ``FLOW_SWITCHES`` record (length-1 array) that ``node_winds`` and ``receiver_wind`` take.

    turbulence, wake, bow_wave: switch each component on (stored as 1.0 / 0.0);
    steady_wind_ned_mps: (3,) steady wind, NED [m/s].
    """
    rec = records.new_record(FLOW_SWITCHES)
    p = rec[0]
    p["turbulence"] = 1.0 if turbulence else 0.0
    p["wake"] = 1.0 if wake else 0.0
    p["bow_wave"] = 1.0 if bow_wave else 0.0
    p["steady_wind_ned_mps"] = np.asarray(steady_wind_ned_mps, dtype=float).reshape(3)
    return rec


def without_turbulence(fp: np.ndarray) -> np.ndarray:
    """A copy of the flow-switch record ``fp`` with the turbulence off (the steady flows)."""
    if not (isinstance(fp, np.ndarray) and fp.dtype == FLOW_SWITCHES and fp.shape == (1,)):
        raise TypeError("fp must be a FLOW_SWITCHES record (length-1 array from flow_switches)")
    out = fp.copy()
    out[0]["turbulence"] = 0.0
    return out


@kernel
def wake_schedule(k, every):
    """(refresh, first, frac) of step k for a wake evaluated every ``every`` steps: evaluate at
    this step, it is the first evaluation (k = 0), and the fraction of the interval since the
    last one (0 at an evaluation): the three last arguments of ``node_winds`` and
    ``receiver_wind``."""
    phase = k % every
    return phase == 0, k == 0, phase / every


@kernel
def wake_extrapolated(latest, before, frac):
    """The wake between its evaluations: the line through the last two, latest + frac (latest -
    before), frac = steps since the latest / steps between evaluations, in [0, 1). Second-order
    accurate in the evaluation interval (a zero-order hold is first-order: held every 5 steps
    it moved the median case2-moderate R_max by 1.3 mm, over the 1 mm the cheaper-step
    criterion allows; benchmarks/sensitivity_step.py)."""
    return latest + frac * (latest - before)


@kernel
def _push(hist, j, i, value, first):
    """A new evaluation into hist[0, j, i], the one it replaces into hist[1, j, i] (both the new
    one on the first evaluation: no slope yet)."""
    hist[1, j, i] = value if first else hist[0, j, i]
    hist[0, j, i] = value


@kernel
def node_winds(pos, tanker_pos, recv_pos, C, nose_body, U, fp, gx0, gdx, gtable, wake_p, bow_p,
               tmp6, tmp3, out, wake_hist, refresh_wake, first_wake, wake_frac):
    """Wind (m/s, NED) at each hose node pos (n, 3) into out (n, 3).

    C: receiver body -> NED; nose_body: nose tip in body axes; U: receiver airspeed for the bow
    wave (the nose's induced velocity is rotated into NED); fp: ``FLOW_SWITCHES`` record.
    The tanker wake at the nodes (``timing.wake_every_steps``): evaluated here when
    refresh_wake, into wake_hist[0] (n, 3), whose values move to wake_hist[1] (the evaluation
    before; on the first_wake, the same values); between evaluations it is extrapolated
    linearly from the last two, wake_frac = steps since the last / steps between them (0 at an
    evaluation, which is then used as is). ``wake_extrapolated`` holds the rule.
    """
    sw = fp[0]
    wake = wake_p[0]
    nx = recv_pos[0] + C[0, 0] * nose_body[0] + C[0, 1] * nose_body[1] + C[0, 2] * nose_body[2]
    ny = recv_pos[1] + C[1, 0] * nose_body[0] + C[1, 1] * nose_body[1] + C[1, 2] * nose_body[2]
    nz = recv_pos[2] + C[2, 0] * nose_body[0] + C[2, 1] * nose_body[1] + C[2, 2] * nose_body[2]
    for j in range(pos.shape[0]):
        out[j, 0] = sw.steady_wind_ned_mps[0]
        out[j, 1] = sw.steady_wind_ned_mps[1]
        out[j, 2] = sw.steady_wind_ned_mps[2]
        if sw.turbulence != 0.0:
            gu, gv, gw = gust_velocity_at(gx0, gdx, gtable, pos[j, 0])
            out[j, 0] += gu
            out[j, 1] += gv
            out[j, 2] += gw
        if sw.wake != 0.0:
            if refresh_wake:
                u, v, w = wake_at(pos[j, 0] - tanker_pos[0], pos[j, 1] - tanker_pos[1],
                                  pos[j, 2] - tanker_pos[2], wake)
                _push(wake_hist, j, 0, u, first_wake)
                _push(wake_hist, j, 1, v, first_wake)
                _push(wake_hist, j, 2, w, first_wake)
                out[j, 0] += u
                out[j, 1] += v
                out[j, 2] += w
            else:
                for i in range(3):
                    out[j, i] += wake_extrapolated(wake_hist[0, j, i], wake_hist[1, j, i], wake_frac)
        if sw.bow_wave != 0.0:
            dx, dy, dz = pos[j, 0] - nx, pos[j, 1] - ny, pos[j, 2] - nz
            # relative position in body axes: C^T d
            tmp6[0] = C[0, 0] * dx + C[1, 0] * dy + C[2, 0] * dz
            tmp6[1] = C[0, 1] * dx + C[1, 1] * dy + C[2, 1] * dz
            tmp6[2] = C[0, 2] * dx + C[1, 2] * dy + C[2, 2] * dz
            bow_wave_velocity(tmp6[0:3], U, bow_p, tmp3)
            for i in range(3):
                out[j, i] += C[i, 0] * tmp3[0] + C[i, 1] * tmp3[1] + C[i, 2] * tmp3[2]


@kernel
def receiver_wind(recv_pos, C, tanker_pos, fp, gx0, gdx, gtable, wake_p, pts, wts, groups,
                  samples, Cbn, tmp3, gust6, wake_ned, wind_ned, wind_rates, wake_hist,
                  refresh_wake, first_wake, wake_frac):
    """Effective wind over the receiver: wind_ned (m/s, NED) and wind_rates (rad/s, body).

    Also returns the turbulence at the CG (gust6: u, v, w, p, q, r) and the wake's uniform part
    (wake_ned) for logging. Cbn: (3, 3) scratch for NED -> body; fp: ``FLOW_SWITCHES`` record.
    The wake is sampled when refresh_wake, its uniform part (NED) and rates (body) kept in row 0
    of wake_hist (2, 1, 6) (row 1: the sampling before); between samplings both are extrapolated
    linearly from the last two (``node_winds``, ``timing.wake_every_steps``).
    """
    sw = fp[0]
    for i in range(3):
        wind_ned[i] = sw.steady_wind_ned_mps[i]
        wind_rates[i] = 0.0
    for i in range(6):
        gust6[i] = 0.0
    if sw.wake != 0.0:
        if refresh_wake:
            for i in range(3):
                for k in range(3):
                    Cbn[i, k] = C[k, i]
            wake_samples_body(pts, recv_pos, Cbn, tanker_pos, wake_p, samples, tmp3)
            effective_wind(pts, wts, groups, samples, tmp3, wind_rates)
            for i in range(3):
                wake_ned[i] = C[i, 0] * tmp3[0] + C[i, 1] * tmp3[1] + C[i, 2] * tmp3[2]
                _push(wake_hist, 0, i, wake_ned[i], first_wake)
                _push(wake_hist, 0, 3 + i, wind_rates[i], first_wake)
        else:
            for i in range(3):
                wake_ned[i] = wake_extrapolated(wake_hist[0, 0, i], wake_hist[1, 0, i], wake_frac)
                wind_rates[i] = wake_extrapolated(wake_hist[0, 0, 3 + i], wake_hist[1, 0, 3 + i], wake_frac)
        for i in range(3):
            wind_ned[i] += wake_ned[i]
    else:
        for i in range(3):
            wake_ned[i] = 0.0
    if sw.turbulence != 0.0:
        gust_at(gx0, gdx, gtable, recv_pos[0], gust6)
        for i in range(3):
            wind_ned[i] += gust6[i]
            wind_rates[i] += gust6[3 + i]
