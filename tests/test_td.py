"""Han's tracking differentiator: fhan against a second formulation, step and sine tracking."""

import numpy as np
import pytest

from aardock.control.td import fhan, td_step

H = 0.02  # paper step [s]
H0 = 3 * H  # paper filter factor [s]


def fhan_han2009_vectorised(x1, x2, r, h):
    """Han (2009) sign-combination form of fhan, with d = r h^2 (position scale), numpy."""
    d = r * h * h
    a0 = h * x2
    y = x1 + a0
    a1 = np.sqrt(d * (d + 8.0 * np.abs(y)))
    a2 = a0 + np.sign(y) * (a1 - d) / 2.0
    sy = (np.sign(y + d) - np.sign(y - d)) / 2.0
    a = (a0 + y - a2) * sy + a2
    sa = (np.sign(a + d) - np.sign(a - d)) / 2.0
    return -r * (a / d - np.sign(a)) * sa - r * np.sign(a)


def test_fhan_matches_han2009_sign_combination_form_at_random_inputs():
    rng = np.random.default_rng(1)
    n = 20000
    # scales chosen so that both the linear and the bang-bang zones are visited
    x1 = rng.normal(0, 1, n) * 10.0 ** rng.uniform(-4, 1, n)
    x2 = rng.normal(0, 1, n) * 10.0 ** rng.uniform(-3, 1, n)
    r = 10.0 ** rng.uniform(-1, 1.5, n)
    h0 = rng.uniform(0.005, 0.1, n)
    ours = np.array([fhan(a, b, c, d) for a, b, c, d in zip(x1, x2, r, h0, strict=True)])
    ref = fhan_han2009_vectorised(x1, x2, r, h0)
    linear = np.abs(ours) < r * (1 - 1e-9)
    assert 0.05 < linear.mean() < 0.95  # both zones exercised
    np.testing.assert_allclose(ours, ref, rtol=1e-9, atol=1e-12 * r.max())
    assert np.all(np.abs(ours) <= r * (1 + 1e-12))  # acceleration bound |fhan| <= r


def _run_td(v_of_t, r, t_end):
    n = int(round(t_end / H))
    t = np.arange(n + 1) * H
    x1, x2 = np.zeros(1), np.zeros(1)
    v, rr = np.zeros(1), np.array([float(r)])
    X1, X2 = np.zeros(n + 1), np.zeros(n + 1)
    for k in range(n):
        v[0] = v_of_t(t[k])
        td_step(x1, x2, v, rr, H, H0)
        X1[k + 1], X2[k + 1] = x1[0], x2[0]
    return t, X1, X2


@pytest.mark.parametrize("r", [1.0, 4.0, 5.0, 10.0, 20.0])
@pytest.mark.parametrize("step", [1.0, -2.0, 5.0])
def test_td_step_response_has_no_overshoot_and_near_minimum_time(r, step):
    """Rest-to-rest minimum time with |acc| <= r is sqrt(4|s|/r), peak speed sqrt(|s| r)."""
    t, x1, x2 = _run_td(lambda _t: step, r, 10.0)
    assert np.all(np.diff(x1) * np.sign(step) >= 0.0)  # monotone: no overshoot
    assert np.max(np.abs(x1)) <= abs(step) * (1 + 1e-12)
    assert np.max(np.abs(x2)) <= np.sqrt(abs(step) * r)  # bang-bang peak speed bound
    t_min = np.sqrt(4 * abs(step) / r)
    t_reach = t[np.argmax(np.abs(x1 - step) <= 1e-3 * abs(step))]  # within 0.1 %
    assert t_reach >= np.sqrt(4 * 0.999 * abs(step) / r) - H  # cannot beat the optimum
    assert t_reach <= t_min + 5 * H0  # slower only by the linear end zone (width ~ h0)
    assert abs(x1[-1] - step) <= 1e-12 * abs(step)


@pytest.mark.parametrize("r, amp, omega", [(1.0, 0.2, 0.5), (10.0, 0.1, 1.0)])
def test_td_tracks_sine_and_derivative_within_delay_bound(r, amp, omega):
    """Near the command the TD is the critically damped 1/(h0 s + 1)^2 (delay 2 h0) plus
    the step delay; with amp*omega^2 << r we bound both errors by a delay of 2 h0 + 2 h."""
    assert amp * omega**2 < 0.1 * r
    t, x1, x2 = _run_td(lambda s: amp * np.sin(omega * s), r, 40.0)
    after = t >= 5.0
    delay = 2 * H0 + 2 * H
    pos_err = np.max(np.abs(x1[after] - amp * np.sin(omega * t[after])))
    vel_err = np.max(np.abs(x2[after] - amp * omega * np.cos(omega * t[after])))
    assert pos_err <= amp * omega * delay  # 0.016 for both cases
    assert vel_err <= amp * omega**2 * delay  # 0.008 (r = 1), 0.016 (r = 10)


def test_td_step_updates_components_independently():
    x1 = np.array([0.0, 1.0, -3.0])
    x2 = np.array([0.5, 0.0, 2.0])
    v = np.array([1.0, 1.0, 0.0])
    r = np.array([1.0, 4.0, 20.0])
    exp1 = x1 + H * x2
    exp2 = x2 + H * np.array([fhan(x1[i] - v[i], x2[i], r[i], H0) for i in range(3)])
    td_step(x1, x2, v, r, H, H0)
    np.testing.assert_array_equal(x1, exp1)
    np.testing.assert_array_equal(x2, exp2)
