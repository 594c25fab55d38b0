"""Tests of the effective wind over the receiver (aardock.flows.field)."""

import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from hypothesis.extra.numpy import arrays

from aardock.flows.field import (
    GROUP_FIN,
    GROUP_FUSELAGE,
    GROUP_TAIL,
    GROUP_WING,
    effective_wind,
    receiver_sample_points,
    wake_samples_body,
    wake_wind_ned,
)
from aardock.flows.wake import load_wake_spec, wake_params, wake_velocity

# Learjet-24-like geometry for the tests only (span 10.363 m from docs/notes/receiver-data.md; the other
# lengths are round illustrative numbers, not data).
PTS, WTS, GRP = receiver_sample_points(
    10.363, 6.0, 2.5, 9, tail_span_m=4.5, fuselage_length_m=13.0, n_tail=5, n_fuselage=7,
    n_fin=4, chords_m=(2.1, 1.2, 1.5, 1.4),
)


def _reduce(samples):
    W, rates = np.zeros(3), np.zeros(3)
    effective_wind(PTS, WTS, GRP, samples, W, rates)
    return W, rates


def test_sample_lines_lie_where_stated_and_weights_are_strip_areas():
    wing = PTS[GRP[GROUP_WING, 0]:GRP[GROUP_WING, 1]]
    assert len(wing) == 9 and np.allclose(wing[:, [0, 2]], 0.0)
    assert wing[:, 1].sum() == pytest.approx(0.0, abs=1e-12)
    assert WTS[GRP[GROUP_WING, 0]:GRP[GROUP_WING, 1]].sum() == pytest.approx(10.363 * 2.1)
    tail = PTS[GRP[GROUP_TAIL, 0]:GRP[GROUP_TAIL, 1]]
    assert np.allclose(tail[:, 0], -6.0) and np.ptp(tail[:, 1]) == pytest.approx(4.5 * 4 / 5)
    fus = PTS[GRP[GROUP_FUSELAGE, 0]:GRP[GROUP_FUSELAGE, 1]]
    assert np.allclose(fus[:, 1:], 0.0) and fus[:, 0].max() < 6.5 and fus[:, 0].min() > -6.5
    fin = PTS[GRP[GROUP_FIN, 0]:GRP[GROUP_FIN, 1]]
    assert np.allclose(fin[:, 0], -6.0) and np.all((fin[:, 2] < 0) & (fin[:, 2] > -2.5))
    assert GRP[GROUP_FIN, 1] == len(PTS) == len(WTS)


def test_bad_geometry_is_rejected_naming_the_argument():
    with pytest.raises(ValueError, match="tail_arm_m"):
        receiver_sample_points(10.0, -1.0, 2.0, 5, tail_span_m=4.0, fuselage_length_m=12.0)


@settings(max_examples=30, deadline=None)
@given(W0=arrays(np.float64, 3, elements=st.floats(-30, 30)))
def test_uniform_field_gives_back_its_value_and_zero_rates(W0):
    W, rates = _reduce(np.tile(W0, (len(PTS), 1)))
    np.testing.assert_allclose(W, W0, rtol=1e-12, atol=1e-12)
    np.testing.assert_allclose(rates, 0.0, atol=1e-12)


@settings(max_examples=50, deadline=None)
@given(W0=arrays(np.float64, 3, elements=st.floats(-30, 30)),
       G=arrays(np.float64, (3, 3), elements=st.floats(-2.0, 2.0)))
def test_linear_field_gives_exact_gradients_and_etkin_rates(W0, G):
    # W(p) = W0 + G p: mean = W0 + G p_bar (weighted centroid); pw = G_zy, qw = -G_zx,
    # rw = G_yx exactly (least squares on straight lines). Tolerance 1e-10 absolute.
    samples = W0 + PTS @ G.T
    W, rates = _reduce(samples)
    p_bar = np.average(PTS, axis=0, weights=WTS)
    np.testing.assert_allclose(W, W0 + G @ p_bar, atol=1e-10)
    np.testing.assert_allclose(rates, [G[2, 1], -G[2, 0], G[1, 0]], atol=1e-10)


def test_wake_wind_ned_is_the_wake_relative_to_the_tanker():
    params = wake_params(load_wake_spec(), 200.0, 0.589, 9.80665)
    tanker = np.array([1234.0, -50.0, -7010.0])
    rel = np.array([-22.0, -17.8, 10.4])
    a, b = np.zeros(3), np.zeros(3)
    wake_wind_ned(tanker + rel, tanker, params, a)
    wake_velocity(rel, params, b)
    np.testing.assert_allclose(a, b, rtol=1e-12)  # only rounding of (p + t) - t differs


def test_wake_samples_body_rotate_points_and_winds_with_the_attitude():
    # Receiver yawed 90 deg right (x_body = east): C_bn rows are the body axes in NED.
    params = wake_params(load_wake_spec(), 200.0, 0.589, 9.80665)
    psi = math.pi / 2
    dcm_bn = np.array([[math.cos(psi), math.sin(psi), 0.0],
                       [-math.sin(psi), math.cos(psi), 0.0], [0.0, 0.0, 1.0]])
    tanker = np.zeros(3)
    pos = np.array([-25.0, -15.0, 8.0])
    out, tmp = np.zeros((len(PTS), 3)), np.zeros(3)
    wake_samples_body(PTS, pos, dcm_bn, tanker, params, out, tmp)
    for i in (0, len(PTS) - 1):
        w_ned = np.zeros(3)
        wake_velocity(pos + dcm_bn.T @ PTS[i], params, w_ned)
        np.testing.assert_allclose(out[i], dcm_bn @ w_ned, rtol=1e-12, atol=1e-12)
