"""The implicitly discretised super-twisting law (control.bhosm.implicit_super_twisting), checked
against an independent root solve of its defining equation, against its steady state on
de/dt = -w + d with a constant disturbance (w = d without chattering, error exactly h d, where
forward Euler's control keeps chattering), and wired into BHOSM's rate loop."""

from __future__ import annotations

import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from scipy.optimize import brentq

from aardock.control.bhosm import implicit_super_twisting, super_twisting_terms
from aardock.io.scenario import load_scenario

H = 0.02


@settings(max_examples=300, deadline=None)
@given(e=st.floats(-2.0, 2.0), z=st.floats(-1.0, 1.0), L=st.floats(0.1, 50.0))
def test_the_step_solves_the_implicit_equation(e, z, L):
    """e+ = e - h (b sig(e+)^1/2 zeta + z + h a zeta) with zeta in Sgn(e+): solved here by brentq
    on the scalar function of e+, independently of the closed form."""
    a, b = 1.1 * L, 1.5 * math.sqrt(L)
    w, z_next = implicit_super_twisting(e, z, a, b, H)
    e_next = e - H * w
    x = e - H * z
    if abs(x) <= H * H * a:
        assert abs(e_next) <= 1e-12 * max(1.0, abs(e))
        assert abs(z_next - z) <= H * a * (1 + 1e-12)          # zeta in [-1, 1]
        return

    def residual(y):
        return y - (x - H * b * math.sqrt(abs(y)) * math.copysign(1.0, y) - H * H * a * math.copysign(1.0, y))

    lo, hi = (1e-300, abs(x)) if x > 0 else (-abs(x), -1e-300)
    root = brentq(residual, lo, hi, xtol=1e-15, rtol=1e-14)
    assert e_next == pytest.approx(root, rel=1e-9, abs=1e-14)
    assert z_next == pytest.approx(z + H * a * math.copysign(1.0, x), rel=1e-12, abs=1e-15)


def _loop(implicit, d=0.3, L=1.5, steps=400):
    """de/dt = -w + d, the law applied over each step (exact for a constant w and d)."""
    a, b = 1.1 * L, 1.5 * math.sqrt(L)
    e, z, es, ws = 0.5, 0.0, [], []
    for _ in range(steps):
        if implicit:
            w, z = implicit_super_twisting(e, z, a, b, H)
        else:
            root, sign = super_twisting_terms(e, 0.0)
            w = b * root + z
            z += H * a * sign
        e += H * (d - w)
        es.append(e)
        ws.append(w)
    return np.array(es), np.array(ws)


@pytest.mark.parametrize("d", [0.3, -2.0])
def test_implicit_law_settles_without_chattering_with_an_error_h_d(d):
    e_imp, w_imp = _loop(True, d=d)
    e_exp, w_exp = _loop(False, d=d)
    tail = slice(300, None)
    # the implicit control settles on d exactly and stays there; the error the prediction
    # cannot see is the disturbance's step, h d (after the update e = e+ + h d with e+ = 0)
    assert np.max(np.abs(np.diff(w_imp[tail]))) < 1e-12
    assert np.max(np.abs(w_imp[tail] - d)) < 1e-12
    np.testing.assert_allclose(e_imp[tail], H * d, rtol=1e-9)
    # forward Euler: a discrete sign chattering of order h a in the control, a smaller error
    assert np.max(np.abs(np.diff(w_exp[tail]))) > 1e-2
    assert np.max(np.abs(e_exp[tail])) < abs(H * d)


def test_bhosm_flies_the_implicit_law_when_asked(short_light):
    """The option reaches the compiled rate loop: the same run with the implicit law differs from
    the explicit one and still tracks (paper's world, 6 s)."""
    from aardock.io.results import metrics_of
    from aardock.sim import simulate

    explicit = metrics_of(simulate(short_light, "bhosm", log=False))
    implicit = metrics_of(simulate(short_light.with_updates(
        controller={"gains": {"st_discretization": "implicit"}}), "bhosm", log=False))
    assert not implicit["diverged"] and implicit["R_max_m"] < 0.3
    assert implicit["R_max_m"] != explicit["R_max_m"]


def test_implicit_law_and_a_boundary_layer_are_exclusive():
    with pytest.raises(ValueError, match="st_boundary_radps = 0.1 must be 0 with st_discretization = 'implicit'"):
        load_scenario("case1-light").with_updates(
            controller={"gains": {"st_discretization": "implicit", "st_boundary_radps": 0.1}})
