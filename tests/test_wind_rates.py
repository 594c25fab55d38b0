"""Sign of the turbulence wind rates over the receiver (flows.dryden -> flows.total -> aircraft).

Convention asserted: Etkin's wind-induced rates (Etkin & Reid, Dynamics of Flight; Dogan et al.
2005), body axes x forward, y right, z down,

    p_w = +dW_z/dy,   q_w = -dW_z/dx,   r_w = +dW_y/dx,

the rates that ``aircraft.forces_moments`` subtracts from the body rates (p - p_w, q - q_w,
r - r_w: the air's rigid rotation over the airframe) and that ``field.effective_wind``
computes from the wind sampled over the airframe. Flying forward at V through a frozen field
(Taylor), the point ahead of the CG is met later, so d/dx = (1/V) d/dt along the path and

    q_w = -(1/V) dw/dt,   r_w = +(1/V) dv/dt,

each low-passed by the Dryden span filter (time constants 4b/(pi V) and 3b/(pi V)). The MIL
gust rates q_g = +dw_g/dx, r_g = -dv_g/dx (MIL-F-8785C upper signs) are the negatives; adding
them as wind rates was the bug (gains -0.95 below).

The signals are taken the way the docking loop takes them: ``frozen_gust_field`` as in
``sim.build`` and ``receiver_wind`` at the receiver CG each step (sim.run_loop), wake off so
that the wind rates are the turbulence's alone.
"""

import math

import numpy as np
import pytest
from numba.core.errors import TypingError

from aardock.flows import dryden as d
from aardock.flows.field import effective_wind, receiver_sample_points
from aardock.flows.total import (
    FLOW_SWITCH_FIELDS,
    FLOW_SWITCHES,
    flow_switches,
    receiver_wind,
    without_turbulence,
)
from aardock.flows.wake import WAKE_PARAMS

V = 200.0  # m/s, tanker and receiver speed of the paper's cases
H = 7010.0  # m
B_SPAN = 10.363  # m, Learjet 24
DT = 0.02  # s, the scenarios' step (gust table spacing V DT = 4 m)
DURATION = 1200.0  # s: 240 km of path, 600 windows of WINDOW
WINDOW = 2.0  # s: 400 m, 30 span-filter lengths 4b/pi
X_START = 37.3  # m, off the table's grid: receiver_wind interpolates as in the loop

# Learjet 24 sample lines (data/aircraft/learjet24*.toml), as sim.build makes them
PTS, WTS, GRP = receiver_sample_points(
    B_SPAN, 6.0, 2.5, 9, tail_span_m=4.5, fuselage_length_m=13.18, fuselage_nose_x_m=6.6,
    chords_m=(2.134, 0.6 * 2.134, 1.0, 1.0),
)


@pytest.fixture(scope="module")
def path():
    """Turbulence along a level northbound path: t, wind (NED) and wind rates from
    receiver_wind, and the rates Dogan's sampling gives from the same field over the airframe."""
    spec = d.DrydenSpec(level="light", sigma_mps=0.5, wingspan_m=B_SPAN, seed=1)
    gx0, gdx, gtable = d.frozen_gust_field(X_START - 200.0, X_START + V * DURATION + 200.0, V,
                                           H, spec, V * DT)
    fp = flow_switches(turbulence=True, wake=False, bow_wave=False)
    C = np.eye(3)  # body = NED: level, heading north
    tanker = np.array([X_START + 40.0, 17.8, -H - 10.4])
    wake_p = np.zeros(1, WAKE_PARAMS)  # unused: wake off
    samples, Cbn, tmp3 = np.zeros_like(PTS), np.zeros((3, 3)), np.zeros(3)
    gust6, wake_ned, wind, rates = np.zeros(6), np.zeros(3), np.zeros(3), np.zeros(3)
    n = int(round(DURATION / DT)) + 1
    out_wind, out_rates, out_grad = np.zeros((n, 3)), np.zeros((n, 3)), np.zeros((n, 3))
    pt_gust, W_eff = np.zeros(6), np.zeros(3)
    for k in range(n):
        pos = np.array([X_START + V * k * DT, -17.8, -H])
        receiver_wind(pos, C, tanker, fp, gx0, gdx, gtable, wake_p, PTS, WTS, GRP, samples, Cbn,
                      tmp3, gust6, wake_ned, wind, rates, np.zeros((2, 1, 6)), True, True, 0.0)
        out_wind[k], out_rates[k] = wind, rates
        # the sampled-gradient path (field.py, used for the wake) on the same gust field
        for i in range(PTS.shape[0]):
            d.gust_at(gx0, gdx, gtable, pos[0] + PTS[i, 0], pt_gust)
            samples[i] = pt_gust[:3]
        effective_wind(PTS, WTS, GRP, samples, W_eff, out_grad[k])
    return np.arange(n) * DT, out_wind, out_rates, out_grad


def _window_means(y, m):
    """Means over consecutive windows of m steps (trapezoid rule; windows share end points)."""
    nb = (y.size - 1) // m
    seg = y[: nb * m + 1]
    return np.array([(0.5 * (seg[j * m] + seg[(j + 1) * m]) + seg[j * m + 1:(j + 1) * m].sum())
                     / m for j in range(nb)])


def _window_mean_derivative(y, m, dt):
    """Exact window mean of dy/dt: (y_end - y_start)/(m dt)."""
    nb = (y.size - 1) // m
    return (y[m: nb * m + 1: m] - y[: nb * m: m]) / (m * dt)


def _gain_corr(y, x):
    c = np.cov(y, x)
    return c[0, 1] / c[1, 1], c[0, 1] / math.sqrt(c[0, 0] * c[1, 1])


def test_turbulence_wind_rates_follow_etkin_sign(path):
    """Window means (400 m) of q_w regressed on those of -(1/V) dw/dt, and of r_w on
    +(1/V) dv/dt: gain in [0.9, 1.1], correlation > 0.9.

    The expected gain is not exactly 1: the Dryden rates are the gradient low-passed over the
    span (lags 4b/pi = 13 m and 3b/pi = 10 m of path), which the window means do not fully
    remove; the analytic value for these windows is about 0.95 (q) and 0.96 (r), measured
    0.96 and 0.95 (seed 1; 0.93-0.98 over seeds 2-9, correlations 0.97). With the MIL gust
    rates added as wind rates (the bug) the gains were -0.96 and -0.95.
    """
    t, wind, rates, _ = path
    m = int(round(WINDOW / DT))
    gq, rq = _gain_corr(_window_means(rates[:, 1], m), -_window_mean_derivative(wind[:, 2], m, DT) / V)
    gr, rr = _gain_corr(_window_means(rates[:, 2], m), _window_mean_derivative(wind[:, 1], m, DT) / V)
    assert 0.9 <= gq <= 1.1 and rq > 0.9, (gq, rq)
    assert 0.9 <= gr <= 1.1 and rr > 0.9, (gr, rr)


def test_dryden_wind_rates_agree_with_sampled_gradient(path):
    """The Dryden q_w, r_w that receiver_wind adds agree with effective_wind's q_w = -dW_z/dx,
    r_w = +dW_y/dx from the same frozen field sampled along the fuselage line (the path the
    wake takes): window-mean gain in [0.9, 1.1] and correlation > 0.9 (measured 0.97 for both;
    -0.97 with the bug)."""
    t, _, rates, grad = path
    m = int(round(WINDOW / DT))
    for c in (1, 2):
        g, r = _gain_corr(_window_means(rates[:, c], m), _window_means(grad[:, c], m))
        assert 0.9 <= g <= 1.1 and r > 0.9, (c, g, r)


def test_flow_switches_is_a_record_declared_with_units():
    fp = flow_switches(True, False, True, (1.0, -2.0, 0.5))
    assert fp.dtype == FLOW_SWITCHES and fp.shape == (1,)
    assert FLOW_SWITCHES.names == tuple(f.name for f in FLOW_SWITCH_FIELDS)
    assert {f.name: f.units for f in FLOW_SWITCH_FIELDS} == {
        "turbulence": "1", "wake": "1", "bow_wave": "1", "steady_wind_ned_mps": "m/s"}
    assert all(f.long_name for f in FLOW_SWITCH_FIELDS)
    r = fp[0]
    assert (r["turbulence"], r["wake"], r["bow_wave"]) == (1.0, 0.0, 1.0)
    np.testing.assert_array_equal(r["steady_wind_ned_mps"], [1.0, -2.0, 0.5])
    steady = without_turbulence(fp)
    assert steady[0]["turbulence"] == 0.0 and fp[0]["turbulence"] == 1.0  # a copy
    assert (steady[0]["wake"], steady[0]["bow_wave"]) == (0.0, 1.0)
    np.testing.assert_array_equal(steady[0]["steady_wind_ned_mps"], [1.0, -2.0, 0.5])
    with pytest.raises(TypeError):
        without_turbulence(np.zeros(6))  # the old flat layout


def test_misspelt_flow_switch_fails_at_build_and_compile_time():
    from numba import njit
    from numba.core.errors import TypingError

    fp = flow_switches(False, True, False)
    with pytest.raises(ValueError):
        fp[0]["gust"] = 1.0

    @njit
    def read(p):
        return p[0].gust

    with pytest.raises((TypingError, KeyError), match="gust"):
        read(fp)


def test_flat_switch_array_is_refused_when_compiling():
    # the pre-record layout (np.zeros(6), fp[0] = turbulence ...) must not run silently
    samples, Cbn, tmp3 = np.zeros_like(PTS), np.zeros((3, 3)), np.zeros(3)
    with pytest.raises(TypingError):
        receiver_wind(np.zeros(3), np.eye(3), np.zeros(3), np.zeros(6), 0.0, 1.0, np.zeros((2, 6)),
                      np.zeros(1, WAKE_PARAMS), PTS, WTS, GRP, samples, Cbn, tmp3, np.zeros(6),
                      np.zeros(3), np.zeros(3), np.zeros(3), np.zeros((2, 1, 6)), True, True, 0.0)
