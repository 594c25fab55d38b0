"""Super-twisting disturbance observer (HOSMO), sig(), and the gain validator."""

import numpy as np
import pytest
from hypothesis import given
from hypothesis import strategies as st

from aardock.control.hosmo import hosmo_step, validate_gains
from aardock.control.smc import sgn, sig

B = 2.0  # input gain of the test loop Xdot = F + B u


def F(t, scale=1.0):
    """Known disturbance, |dF/dt| <= 0.15 scale."""
    return scale * (0.3 * np.sin(0.5 * t) + 0.1)


def F_int(t, scale=1.0):
    """Antiderivative of F, for the exact plant solution."""
    return scale * (-0.6 * np.cos(0.5 * t) + 0.1 * t)


def u(t):
    return np.sin(0.3 * t)


def run_observer(gamma, dt, t_end=60.0, x0=0.5, scale=1.0):
    """Plant solved exactly with u held over each step (zero-order hold); observer at dt."""
    n = int(round(t_end / dt))
    t = np.arange(n + 1) * dt
    x, xhat, fhat = np.array([x0]), np.zeros(1), np.zeros(1)
    g, bu = np.array([gamma]), np.zeros(1)
    f_err, x_err = np.zeros(n + 1), np.zeros(n + 1)
    f_err[0], x_err[0] = -F(0.0, scale), -x0
    for k in range(n):
        uk = u(t[k])
        bu[0] = B * uk
        hosmo_step(xhat, fhat, x, bu, g, dt)
        x[0] += F_int(t[k + 1], scale) - F_int(t[k], scale) + dt * B * uk
        f_err[k + 1], x_err[k + 1] = fhat[0] - F(t[k + 1], scale), xhat[0] - x[0]
    return t, f_err, x_err


def test_hosmo_converges_to_known_disturbance_with_table1_gain():
    """Gamma = 0.2 (Table 1, Gamma4) exceeds |dF/dt| <= 0.15: |Fhat - F| <= 0.02 after 10 s."""
    t, f_err, x_err = run_observer(0.2, 0.02)
    after = t >= 10.0
    assert np.max(np.abs(f_err[after])) <= 0.02  # measured 0.013 (Levant: O(Gamma dt))
    assert np.max(np.abs(x_err[after])) <= 1e-3  # measured 3e-4 (Levant: O(dt^2))
    assert abs(f_err[0]) >= 0.09  # it really started wrong


def test_hosmo_converges_with_small_table1_gain_on_slow_disturbance():
    """Gamma = 0.05 (Table 1, Gamma3 and GammaVk) with |dF/dt| <= 0.03 (F scaled by 0.2)."""
    t, f_err, x_err = run_observer(0.05, 0.02, t_end=80.0, x0=0.1, scale=0.2)
    after = t >= 20.0
    assert np.max(np.abs(f_err[after])) <= 0.005  # measured 0.0028
    assert np.max(np.abs(x_err[after])) <= 2e-4  # measured 5.5e-5


def test_hosmo_error_shrinks_with_step_in_levant_orders():
    """Sampled super-twisting: |Fhat - F| = O(dt), |Xhat - X| = O(dt^2) (Levant 1998)."""
    errs = []
    for dt in (0.02, 0.01, 0.005):
        t, f_err, x_err = run_observer(0.2, dt, t_end=40.0)
        after = t >= 10.0
        errs.append((np.max(np.abs(f_err[after])), np.max(np.abs(x_err[after]))))
    for (f1, x1), (f2, x2) in zip(errs[:-1], errs[1:], strict=True):
        assert f2 <= 0.6 * f1  # first order: ratio 0.5 expected
        assert x2 <= 0.35 * x1  # second order: ratio 0.25 expected


def test_hosmo_zero_gamma_keeps_fhat_constant_and_integrates_model():
    xhat, fhat = np.array([1.0, -2.0]), np.array([0.3, -0.7])
    x, bu, g = np.array([5.0, 5.0]), np.array([0.1, 0.2]), np.zeros(2)
    dt = 0.02
    expected_x = xhat.copy()
    for _ in range(100):
        expected_x += dt * (bu + fhat)
        hosmo_step(xhat, fhat, x, bu, g, dt)
    np.testing.assert_array_equal(fhat, [0.3, -0.7])
    np.testing.assert_allclose(xhat, expected_x, rtol=0, atol=1e-13)


def test_hosmo_step_is_forward_euler_of_super_twisting_law():
    xhat, fhat = np.array([0.0, 1.0, 2.0]), np.array([0.1, 0.0, -0.1])
    x, bu, g, dt = np.array([0.04, 1.0, 1.0]), np.array([1.0, 0.0, 0.5]), np.array(
        [0.2, 0.05, 0.008]
    ), 0.02
    e = x - xhat
    exp_x = xhat + dt * (bu + 1.5 * np.sqrt(g) * np.sqrt(np.abs(e)) * np.sign(e) + fhat)
    exp_f = fhat + dt * 1.1 * g * np.sign(e)
    hosmo_step(xhat, fhat, x, bu, g, dt)
    np.testing.assert_allclose(xhat, exp_x, rtol=1e-15, atol=1e-16)
    np.testing.assert_allclose(fhat, exp_f, rtol=1e-15, atol=1e-16)


@pytest.mark.parametrize("bad", [[-0.1, 0.2], [np.nan], [np.inf, 1.0]])
def test_validate_gains_rejects_negative_or_nonfinite_naming_gain_and_range(bad):
    with pytest.raises(ValueError, match=r"'Gamma3'.*>= 0"):
        validate_gains("Gamma3", bad)


def test_validate_gains_strict_rejects_zero_and_accepts_good_vectors():
    with pytest.raises(ValueError, match=r"'r1'.*> 0"):
        validate_gains("r1", [1.0, 0.0], strictly_positive=True)
    with pytest.raises(ValueError, match="1-D"):
        validate_gains("H1", np.eye(2))
    out = validate_gains("Gamma1", [0.005, 0])
    assert out.dtype == np.float64 and out.flags.c_contiguous and out.shape == (2,)
    assert validate_gains("GammaVk", 0.05).shape == (1,)


@given(
    st.floats(-1e6, 1e6, allow_nan=False),
    st.sampled_from([0.0, 0.5, 1.0, 1.5, 2.0]),
)
def test_sig_equals_signed_power_and_is_odd(x, k):
    expected = np.sign(x) * np.abs(x) ** k if x != 0.0 else 0.0
    assert sig(x, k) == pytest.approx(expected, rel=1e-15, abs=0.0)
    assert sig(-x, k) == -sig(x, k)


def test_sig_and_sgn_are_zero_at_zero():
    assert sig(0.0, 0.5) == 0.0 and sig(0.0, 0.0) == 0.0 and sgn(0.0) == 0.0
    assert sig(-4.0, 0.5) == -2.0 and sgn(-3.0) == -1.0 and sgn(2.0) == 1.0


def test_boundary_layer_observer_equals_plain_one_outside_and_without_layer():
    from aardock.control.hosmo import hosmo_step, hosmo_step_bl

    rng = np.random.default_rng(3)
    for _ in range(50):
        xh, fh = rng.normal(size=3), rng.normal(size=3)
        x, bu, g = rng.normal(size=3), rng.normal(size=3), rng.uniform(0.01, 1.0, 3)
        a1, b1 = xh.copy(), fh.copy()
        a2, b2 = xh.copy(), fh.copy()
        hosmo_step(a1, b1, x, bu, g, 0.02)
        hosmo_step_bl(a2, b2, x, bu, g, np.zeros(3), 0.02)  # phi = 0: the plain observer
        np.testing.assert_array_equal(a1, a2)
        np.testing.assert_array_equal(b1, b2)


def test_boundary_layer_observer_is_linear_with_the_chosen_bandwidth():
    # inside the layer: s^2 + 1.5 sqrt(G/phi) s + 1.1 G/phi, so phi = 1.1 G / w^2 gives
    # natural frequency w; the estimate of a constant F converges without sign chattering
    from aardock.control.hosmo import hosmo_step_bl

    G, w, dt, F = np.array([0.2]), 10.0, 1e-3, 0.3
    phi = 1.1 * G / w**2
    xh, fh = np.zeros(1), np.array([F - 0.5 * 1.1 * G[0] / w])  # start inside the layer
    x = np.zeros(1)
    err = []
    for _ in range(3000):
        hosmo_step_bl(xh, fh, x, np.zeros(1), G, phi, dt)
        x[0] += dt * F  # the true state: dX/dt = F
        err.append(fh[0] - F)
    err = np.array(err)
    assert abs(err[-1]) < 1e-6
    # linear second-order decay at rate zeta*w = 0.72 * 10 /s: after 1 s the error is < 1e-2 of
    # its start (exp(-7.2) ~ 7e-4, with margin for the initial transient)
    assert abs(err[1000]) < 1e-2 * abs(err[0])
    # the damped mode (w_d = 6.9 rad/s) crosses zero every ~0.45 s: a handful of sign changes in
    # 1.5 s, where the plain super-twisting observer's discrete sign flips almost every step
    assert np.count_nonzero(np.diff(np.sign(err[1500:]))) <= 6
    xh, fh, x, plain = np.zeros(1), np.array([F - 0.5 * 1.1 * G[0] / w]), np.zeros(1), []
    for _ in range(3000):
        hosmo_step_bl(xh, fh, x, np.zeros(1), G, np.zeros(1), dt)
        x[0] += dt * F
        plain.append(fh[0] - F)
    assert np.count_nonzero(np.diff(np.sign(plain[1500:]))) > 100
