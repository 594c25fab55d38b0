"""Tests of the tanker horseshoe-vortex wake (aardock.flows.wake)."""

import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from scipy.integrate import quad

from aardock.flows.wake import (
    WAKE_PARAM_FIELDS,
    WAKE_PARAMS,
    WakeSpec,
    load_wake_spec,
    segment_velocity,
    semi_infinite_velocity,
    wake_circulation,
    wake_params,
    wake_velocity,
)

V, RHO, G = 200.0, 0.589, 9.80665  # paper's flight condition (7010 m, ISA density)


def _params(core="constant", tail=False):
    spec = load_wake_spec(core=core)
    if tail:
        spec = spec.model_copy(update={"tail_enabled": True})
    return wake_params(spec, V, RHO, G)


def _vel(p, params):
    out = np.zeros(3)
    wake_velocity(np.asarray(p, dtype=float), params, out)
    return out


def _bh_2d(gamma, r, rc):
    """Burnham-Hallock tangential speed of an infinite line vortex, m/s."""
    return gamma * r / (2.0 * math.pi * (r * r + rc * rc))


def test_circulation_matches_receiver_data_table():
    # docs/notes/receiver-data.md: 213, 319, 388 m^2/s for 80, 120, 146 t at 200 m/s, rho 0.589 (3 s.f.)
    for m, ref in [(80e3, 213.0), (120e3, 319.0), (146e3, 388.0)]:
        assert wake_circulation(m, 39.88, V, RHO, G) == pytest.approx(ref, abs=1.0)


def test_bad_spec_is_a_validation_error_naming_the_field():
    with pytest.raises(ValueError, match="mass_kg"):
        WakeSpec(mass_kg=-1.0, span_m=39.88)


@pytest.mark.parametrize("core", ["constant", "growing"])
def test_far_aft_tends_to_two_burnham_hallock_line_vortices(core):
    # 3 km aft the legs are nearly infinite 2-D vortices. Error estimate: each leg's missing
    # half-angle term is relatively r^2/(4 x^2) < 1e-4; the bound vortex adds at most
    # Gamma b'/(4 pi x^2) = 7e-5 m/s. Tolerances: rtol 2e-4 plus atol 1.5 x that bound.
    p = _params(core)
    gam, half, x = p[0]["gamma_m2ps"], p[0]["half_span_m"], -3000.0
    rc = p[0]["core_radius_m"]
    if core == "growing":
        rc = max(rc, 2.24 * math.sqrt(p[0]["eddy_viscosity_m2ps"] * (-x) / V))
    for y, z in [(-17.8, 10.4), (0.0, 3.0), (30.0, -8.0), (-15.0, 0.5)]:
        ref = np.zeros(3)
        # right leg (+half, vortex along -x) and left leg (-half, along +x); (e x r) direction
        for yl, sgn in [(half, -1.0), (-half, 1.0)]:
            dy, dz = y - yl, z
            r = math.hypot(dy, dz)
            vt = _bh_2d(gam, r, rc)
            # e = (sgn,0,0): e x (0,dy,dz) = (0, -sgn dz, sgn dy)
            ref[1] += vt * (-sgn * dz) / r
            ref[2] += vt * (sgn * dy) / r
        got = _vel((x, y, z), p)
        atol = 1.5 * gam * 2 * half / (4 * math.pi * x * x)
        np.testing.assert_allclose(got[1:], ref[1:], rtol=2e-4, atol=atol)
        assert abs(got[0]) < 1e-3


def test_signs_downwash_inboard_upwash_outboard():
    p = _params()
    assert _vel((-50.0, 0.0, 0.0), p)[2] > 0.0           # between the legs: down (+z)
    assert _vel((-50.0, 25.0, 0.0), p)[2] < 0.0          # outboard right: up
    assert _vel((-50.0, -25.0, 0.0), p)[2] < 0.0         # outboard left: up
    assert _vel((-22.0, -17.8, 0.0), p)[2] < 0.0         # just outboard of left leg: up


def test_drogue_station_sees_outward_wind_of_a_few_m_per_s():
    # docs/notes/receiver-data.md: drogue at y ~ -17.8 m, ~10.4 m below; measured here 20-25 m aft.
    for core in ["constant", "growing"]:
        p = _params(core)
        for x in (-20.0, -22.5, -25.0):
            v = _vel((x, -17.8, 10.4), p)
            print(f"{core:8s} x={x:6.1f}: u,v,w = {v.round(3)} |V| = {np.linalg.norm(v):.2f} m/s")
            assert -5.0 < v[1] < -2.0                     # outward (west), a few m/s
            assert 2.0 < np.linalg.norm(v) < 5.0


@settings(max_examples=40, deadline=None)
@given(
    x=st.floats(-200.0, 50.0), y=st.floats(0.0, 60.0), z=st.floats(-30.0, 30.0),
    core=st.sampled_from(["constant", "growing"]), tail=st.booleans(),
)
def test_v_antisymmetric_u_w_symmetric_in_y(x, y, z, core, tail):
    p = _params(core, tail)
    a, b = _vel((x, y, z), p), _vel((x, -y, z), p)
    np.testing.assert_allclose([b[0], -b[1], b[2]], a, rtol=1e-10, atol=1e-12)


def test_finite_and_continuous_on_and_near_the_vortex_axis():
    p = _params()
    half, gam, rc = p[0]["half_span_m"], p[0]["gamma_m2ps"], p[0]["core_radius_m"]
    bound = 3.0 * gam / (4.0 * math.pi * rc)  # each segment: <= Gamma/(4 pi) * 2 * 1/(2 rc)
    on_axis = [(-30.0, half, 0.0), (0.0, 3.0, 0.0), (0.0, half, 0.0), (0.0, -half, 0.0),
               (5.0, half, 0.0), (0.0, 40.0, 0.0)]
    for q in on_axis:
        v = _vel(q, p)
        assert np.all(np.isfinite(v))
        assert np.linalg.norm(v) < 2.0 * bound
        for eps in (1e-3, 1e-6):  # continuity: O(eps) change next to the axis
            d = _vel((q[0], q[1] + eps, q[2] + eps), p) - v
            assert np.linalg.norm(d) < 10.0 * gam / (rc * rc) * eps


def _bs_quad(P, A, B, gamma, infinite=False):
    """Biot-Savart integral Gamma/(4 pi) int dl x r / |r|^3 by scipy quad, per component."""
    A, P = np.asarray(A, float), np.asarray(P, float)
    if infinite:
        e, upper = np.asarray(B, float), np.inf
    else:
        L = np.linalg.norm(np.asarray(B) - A)
        e, upper = (np.asarray(B) - A) / L, L

    def integrand(s, i):
        r = P - (A + s * e)
        return np.cross(e, r)[i] / np.linalg.norm(r) ** 3

    return np.array([
        gamma / (4 * math.pi) * quad(integrand, 0.0, upper, args=(i,), epsabs=1e-13,
                                     epsrel=1e-11, limit=200)[0]
        for i in range(3)
    ])


def _h(P, A, e):
    r = np.asarray(P) - np.asarray(A)
    return np.linalg.norm(np.cross(e, r))


coord = st.floats(-10.0, 10.0)


@settings(max_examples=40, deadline=None)
@given(P=st.tuples(coord, coord, coord), A=st.tuples(coord, coord, coord),
       B=st.tuples(coord, coord, coord), rc=st.floats(0.0, 2.0), gamma=st.floats(-400, 400))
def test_segment_formula_matches_quadrature_of_biot_savart(P, A, B, rc, gamma):
    A, B, P = map(np.asarray, (A, B, P))
    L = np.linalg.norm(B - A)
    if L < 0.5:
        return
    e = (B - A) / L
    h = _h(P, A, e)
    if h < 0.05 * L:  # keep the quadrature well conditioned
        return
    ref = _bs_quad(P, A, B, gamma) * h * h / (h * h + rc * rc)  # BH core factor
    got = np.zeros(3)
    segment_velocity(*P, *A, *B, gamma, rc, got)
    np.testing.assert_allclose(got, ref, rtol=1e-8, atol=1e-10 * abs(gamma) + 1e-14)


@settings(max_examples=30, deadline=None)
@given(P=st.tuples(coord, coord, coord), A=st.tuples(coord, coord, coord),
       E=st.tuples(coord, coord, coord), rc=st.floats(0.0, 2.0))
def test_semi_infinite_leg_matches_quadrature_of_biot_savart(P, A, E, rc):
    A, P, E = map(np.asarray, (A, P, E))
    if np.linalg.norm(E) < 0.5:
        return
    e = E / np.linalg.norm(E)
    h = _h(P, A, e)
    if h < 0.2:
        return
    gamma = 250.0
    ref = _bs_quad(P, A, e, gamma, infinite=True) * h * h / (h * h + rc * rc)
    got = np.zeros(3)
    semi_infinite_velocity(*P, *A, *e, gamma, rc, got)
    np.testing.assert_allclose(got, ref, rtol=1e-7, atol=1e-9)


@settings(max_examples=200, deadline=None)
@given(P=st.tuples(coord, coord, coord), x0=coord, z0=coord, half=st.floats(0.1, 20.0),
       gamma=st.floats(-400, 400), rc_bound=st.floats(0.01, 2.0), rc_leg=st.floats(0.01, 2.0))
def test_horseshoe_equals_its_three_general_segments_bit_for_bit(P, x0, z0, half, gamma,
                                                                 rc_bound, rc_leg):
    from aardock.flows.wake import _horseshoe

    ref = np.zeros(3)
    segment_velocity(*P, x0, -half, z0, x0, half, z0, gamma, rc_bound, ref)
    semi_infinite_velocity(*P, x0, half, z0, -1.0, 0.0, 0.0, gamma, rc_leg, ref)
    semi_infinite_velocity(*P, x0, -half, z0, -1.0, 0.0, 0.0, -gamma, rc_leg, ref)
    got = np.array(_horseshoe(*P, x0, z0, half, gamma, rc_bound, rc_leg, 0.0, 0.0, 0.0))
    assert np.array_equal(got, ref)  # bit for bit (array_equal takes -0.0 == 0.0)


def test_growing_core_is_floored_at_the_constant_core_and_grows_as_sqrt_age():
    from aardock.flows.wake import core_radius

    p = _params("growing")
    rc0, nu = p[0]["core_radius_m"], p[0]["eddy_viscosity_m2ps"]
    assert core_radius(-5.0, p) == rc0 and core_radius(0.0, p) == rc0
    aft_floor = (rc0 / 2.24) ** 2 * V / nu  # age at which 2.24 sqrt(nu tau) = rc0
    assert core_radius(0.5 * aft_floor, p) == rc0
    for aft in (2.0 * aft_floor, 100.0, 1000.0):
        assert core_radius(aft, p) == pytest.approx(2.24 * math.sqrt(nu * aft / V), rel=1e-14)
    assert core_radius(100.0, _params("constant")) == rc0


def test_wake_params_is_a_record_declared_with_units():
    spec = load_wake_spec(core="growing").model_copy(update={"tail_enabled": True})
    p = wake_params(spec, V, RHO, G)
    assert p.dtype == WAKE_PARAMS and p.shape == (1,)
    assert WAKE_PARAMS.names == tuple(f.name for f in WAKE_PARAM_FIELDS)
    for f in WAKE_PARAM_FIELDS:
        assert isinstance(f.units, str) and f.units and f.long_name, f.name
    units = {f.name: f.units for f in WAKE_PARAM_FIELDS}
    assert (units["gamma_m2ps"], units["half_span_m"], units["airspeed_mps"]) == ("m2/s", "m", "m/s")
    r = p[0]
    assert r["gamma_m2ps"] == wake_circulation(spec.mass_kg, spec.span_m, V, RHO, G)
    assert r["half_span_m"] == pytest.approx(math.pi * spec.span_m / 8.0, rel=1e-15)
    assert (r["growing_core"], r["tail_on"], r["airspeed_mps"]) == (1.0, 1.0, V)
    assert r["tail_x_m"] == -spec.tail_arm_m
    assert r["tail_gamma_m2ps"] == r["gamma_m2ps"] * spec.tail_strength_ratio


def test_misspelt_wake_field_fails_at_build_and_compile_time():
    from numba import njit
    from numba.core.errors import TypingError

    p = _params()
    with pytest.raises(ValueError):
        p[0]["gamma"] = 1.0

    @njit
    def read(params):
        return params[0].gamma

    with pytest.raises((TypingError, KeyError), match="gamma"):
        read(p)
