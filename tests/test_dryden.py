"""Tests of aardock.flows.dryden against the analytic Dryden spectra of MIL-F-8785C."""

import math

import numpy as np
import pytest
import scipy.integrate
import scipy.linalg
import scipy.signal
from hypothesis import given, settings
from hypothesis import strategies as st
from pydantic import ValidationError

from aardock.flows import dryden as d

V = 200.0  # m/s
H = 7000.0  # m
B_SPAN = 10.0  # m
N = 200_000  # samples per long record


def spec(**kw):
    kw.setdefault("level", "moderate")
    kw.setdefault("wingspan_m", B_SPAN)
    return d.DrydenSpec(**kw)


# ---- analytic spectra (spatial, one-sided in Omega rad/m), MIL-F-8785C Table ------------------
def phi_u(om, s, lu):
    return s**2 * 2 * lu / math.pi / (1 + (lu * om) ** 2)


def phi_vw(om, s, lv):
    return s**2 * lv / math.pi * (1 + 3 * (lv * om) ** 2) / (1 + (lv * om) ** 2) ** 2


def phi_v_hdbk(om, s, lv_h):
    """MIL-HDBK-1797 form, halved Lv: sigma^2 (2Lv/pi)(1 + 12(Lv Om)^2)/(1 + 4(Lv Om)^2)^2."""
    return s**2 * 2 * lv_h / math.pi * (1 + 12 * (lv_h * om) ** 2) / (1 + 4 * (lv_h * om) ** 2) ** 2


def phi_p(om, sw, lw, b):
    return (
        sw**2 / lw * 0.8 * (math.pi * lw / (4 * b)) ** (1 / 3) / (1 + (4 * b * om / math.pi) ** 2)
    )


def phi_q(om, sw, lw, b):
    return om**2 / (1 + (4 * b * om / math.pi) ** 2) * phi_vw(om, sw, lw)


def phi_r(om, sv, lv, b):
    return om**2 / (1 + (3 * b * om / math.pi) ** 2) * phi_vw(om, sv, lv)


def variance(phi, *args):
    """Integral of a one-sided spatial PSD over Omega in [0, inf) (scipy quad)."""
    return scipy.integrate.quad(phi, 0.0, np.inf, args=args, limit=200)[0]


def series(s, Ts, n=N, stream=0):
    return d.dryden_time_series((n - 1) * Ts, Ts, V, H, s, stream=stream)[1]


# ---- intensities ---------------------------------------------------------------------------
@pytest.mark.parametrize("level, sigma", [("light", 0.94), ("moderate", 2.10), ("severe", 6.23)])
def test_poe_table_sigma_at_7000m(level, sigma):
    """MIL-F-8785C Fig. 7 at 7000 m (docs/notes/flows-and-hose.md table), to the 2 decimals given."""
    su, sv, sw, lu, lv, lw = d.dryden_intensity(H, spec(level=level))
    assert su == sv == sw
    assert su == pytest.approx(sigma, abs=0.005)
    assert lu == lv == lw == pytest.approx(1750 * 0.3048)


def test_poe_rows_match_allowed_levels():
    names = [r["name"] for r in d._TABLE["poe"]["row"]]
    assert ("none", *names) == d.LEVELS


def test_low_altitude_formulas_and_continuity():
    """Below 1000 ft: Lw = h, sigma_w = 0.1 W20 (MIL-F-8785C Figs. 10-11); at 1000 ft
    sigma_u = sigma_w and Lu = Lw = 1000 ft; 1000-2000 ft linear; 2000 ft = high-altitude model."""
    s = spec(level="light", w20_mps=10.0)
    h = 300 * 0.3048
    su, _, sw, lu, _, lw = d.dryden_intensity(h, s)
    base = 0.177 + 0.000823 * 300
    assert sw == pytest.approx(1.0) and lw == pytest.approx(h)
    assert su == pytest.approx(1.0 / base**0.4) and lu == pytest.approx(h / base**1.2)
    at1000 = d.dryden_intensity(1000 * 0.3048, s)
    assert at1000 == pytest.approx((1.0, 1.0, 1.0, 304.8, 304.8, 304.8))
    hi = d.dryden_intensity(2000 * 0.3048, s)
    assert hi[3] == pytest.approx(533.4)
    mid = d.dryden_intensity(1500 * 0.3048, s)
    assert mid == pytest.approx(tuple(0.5 * (a + b) for a, b in zip(at1000, hi, strict=True)))


def test_default_w20_is_30_kt_for_moderate():
    su, sv, sw, *_ = d.dryden_intensity(1000 * 0.3048, spec(level="moderate"))
    assert sw == pytest.approx(0.1 * 30 * 1852 / 3600)


def test_hdbk_lengths_are_halved_for_v_and_w():
    a = d.dryden_intensity(H, spec(spec="mil-f-8785c"))
    b = d.dryden_intensity(H, spec(spec="mil-hdbk-1797"))
    assert b[:4] == a[:4] and b[4] == a[4] / 2 and b[5] == a[5] / 2


# ---- exact filters (deterministic) ---------------------------------------------------------
def _freq_response_psd(s, om):
    """One-sided spatial PSD of each output from the continuous (A, B, C): |G(j V Om)|^2 V / pi
    (unit-intensity noise, B carries sqrt(pi))."""
    A, B, C = d._continuous_system(V, d.dryden_intensity(H, s), B_SPAN, s)
    out = []
    for w in om:
        G = C @ np.linalg.solve(1j * V * w * np.eye(8) - A, B)
        out.append(np.sum(np.abs(G) ** 2, axis=1) * V / math.pi)
    return np.array(out)


def test_filter_realisation_matches_analytic_spectra():
    """State-space frequency response equals Phi_u, Phi_v, Phi_w, Phi_p, Phi_q, Phi_r to 1e-10."""
    s = spec()
    su, sv, sw, lu, lv, lw = d.dryden_intensity(H, s)
    om = np.geomspace(1e-5, 10.0, 40)
    got = _freq_response_psd(s, om)
    want = np.array(
        [
            phi_u(om, su, lu),
            phi_vw(om, sv, lv),
            phi_vw(om, sw, lw),
            phi_p(om, sw, lw, B_SPAN),
            phi_q(om, sw, lw, B_SPAN),
            phi_r(om, sv, lv, B_SPAN),
        ]
    ).T
    np.testing.assert_allclose(got, want, rtol=1e-10)


def test_hdbk_and_8785c_v_spectra_are_equal():
    """MIL-HDBK-1797's Hv (2Lv, Lv halved) gives the MIL-F-8785C spectrum: analytic and filters."""
    a, b = spec(spec="mil-f-8785c"), spec(spec="mil-hdbk-1797")
    sv, lv_h = d.dryden_intensity(H, b)[1], d.dryden_intensity(H, b)[4]
    om = np.geomspace(1e-5, 10.0, 40)
    np.testing.assert_allclose(phi_v_hdbk(om, sv, lv_h), phi_vw(om, sv, 2 * lv_h), rtol=1e-12)
    np.testing.assert_allclose(_freq_response_psd(b, om), _freq_response_psd(a, om), rtol=1e-12)
    pa = d.dryden_filters(V, d.dryden_intensity(H, a), B_SPAN, a, 0.01)
    pb = d.dryden_filters(V, d.dryden_intensity(H, b), B_SPAN, b, 0.01)
    for name in d.DRYDEN_PARAMS.names:
        np.testing.assert_allclose(pb[0][name], pa[0][name], rtol=1e-12, atol=1e-15, err_msg=name)
    np.testing.assert_array_equal(series(a, 0.05, 1000), series(b, 0.05, 1000))


def test_discrete_autocovariance_is_exact_for_u_and_w():
    """C Ad^k P_inf C^T equals R_u = s^2 e^(-V t/L) and R_w = s^2 (1 - V t/(2L)) e^(-V t/L),
    and the Van Loan Qd keeps P_inf stationary (Ad P Ad^T + Qd = P), to 1e-9."""
    s, Ts = spec(), 0.05
    su, _, sw, lu, _, lw = d.dryden_intensity(H, s)
    p = d.dryden_filters(V, (su, su, sw, lu, lu, lw), B_SPAN, s, Ts)
    Ad, F, P0, C = (p[0][name] for name in ("Ad", "F", "P0", "C"))
    P = P0 @ P0.T
    np.testing.assert_allclose(Ad @ P @ Ad.T + F @ F.T, P, rtol=1e-9, atol=1e-14)
    x = P.copy()
    for k in range(0, 200):
        tau = k * Ts
        R = C @ x @ C.T
        assert R[0, 0] == pytest.approx(su**2 * math.exp(-V * tau / lu), rel=1e-9)
        e = math.exp(-V * tau / lw)
        assert R[2, 2] == pytest.approx(sw**2 * (1 - V * tau / (2 * lw)) * e, rel=1e-9, abs=1e-12)
        x = Ad @ x


# ---- long records --------------------------------------------------------------------------
def test_sigma_uvw_within_4_percent():
    """2e5 samples at Ts = 0.1 s (7500 Lu/V): estimator std of sigma about 0.7 %, tolerance 4 %."""
    s = spec(seed=11)
    out = series(s, 0.1)
    want = np.array(d.dryden_intensity(H, s)[:3])
    np.testing.assert_allclose(out[:, :3].std(axis=0), want, rtol=0.04)


def test_angular_rate_variance_matches_integrated_psd():
    """Var p, q, r of 2e5 samples (Ts = 0.05 s) vs quad of Phi_p, Phi_q, Phi_r: 3 % on variance
    (estimator std about 0.5 %)."""
    s = spec(seed=5)
    su, sv, sw, lu, lv, lw = d.dryden_intensity(H, s)
    out = series(s, 0.05)
    want = [
        variance(phi_p, sw, lw, B_SPAN),
        variance(phi_q, sw, lw, B_SPAN),
        variance(phi_r, sv, lv, B_SPAN),
    ]
    np.testing.assert_allclose(out[:, 3:].var(axis=0), want, rtol=0.03)


def test_welch_psd_u_w_match_analytic_in_mid_band():
    """Welch (nperseg 1024) of 4e5 samples at Ts = 0.05 s (T = 2e4 s) in 4 log bands over
    0.06-1.2 Hz (aliasing < 1 %): band power within 5/sqrt(T df) (about 4 standard errors,
    14 % to 4.5 %) of the analytic f-PSD 2 pi Phi(2 pi f / V) / V."""
    s = spec(seed=2)
    su, _, sw, lu, _, lw = d.dryden_intensity(H, s)
    Ts, n = 0.05, 400_000
    out = series(s, Ts, n)
    f, P = scipy.signal.welch(out[:, [0, 2]].T, fs=1 / Ts, nperseg=1024)
    om = 2 * math.pi * f / V
    want = 2 * math.pi / V * np.array([phi_u(om, su, lu), phi_vw(om, sw, lw)])
    edges = np.geomspace(0.06, 1.2, 5)
    for lo, hi in zip(edges[:-1], edges[1:], strict=True):
        m = (f >= lo) & (f < hi)
        rtol = 5.0 / math.sqrt(n * Ts * (hi - lo))
        np.testing.assert_allclose(P[:, m].sum(axis=1), want[:, m].sum(axis=1), rtol=rtol)


def test_u_autocorrelation_is_exponential():
    """R_u(tau) of 2e5 samples at Ts = 0.2 s vs sigma^2 exp(-V tau/L) for tau <= 2 L/V:
    absolute error below 0.05 sigma^2 (estimator std about 0.011 sigma^2)."""
    s = spec(seed=7)
    su, lu = d.dryden_intensity(H, s)[0], d.dryden_intensity(H, s)[3]
    Ts = 0.2
    u = series(s, Ts)[:, 0]
    lags = np.arange(int(2 * lu / V / Ts) + 1)
    R = np.array([np.mean(u[: u.size - k] * u[k:]) for k in lags])
    np.testing.assert_allclose(R, su**2 * np.exp(-V * lags * Ts / lu), atol=0.05 * su**2)


# ---- seeds, streams, none ------------------------------------------------------------------
def test_same_seed_identical_different_seed_or_stream_different():
    a = series(spec(seed=1), 0.05, 2000)
    np.testing.assert_array_equal(a, series(spec(seed=1), 0.05, 2000))
    assert not np.allclose(a, series(spec(seed=2), 0.05, 2000))
    assert not np.allclose(a, series(spec(seed=1), 0.05, 2000, stream=1))
    ref = np.random.Generator(np.random.PCG64(1)).standard_normal(8)
    np.testing.assert_array_equal(d.make_rng(1).standard_normal(8), ref)


def test_series_chunks_concatenate():
    """state carries x_n: two chunks of n/2 equal one run of n."""
    s = spec(seed=4)
    p = d.dryden_filters(V, d.dryden_intensity(H, s), B_SPAN, s, 0.05)
    rng = np.random.default_rng(0)
    eta0, normals = rng.standard_normal(8), rng.standard_normal((100, 8))
    x = np.zeros(8)
    d.dryden_init(p, eta0, x)
    whole = np.zeros((100, 6))
    d.dryden_series(100, p, normals, x.copy(), whole)
    parts = np.zeros((100, 6))
    d.dryden_series(50, p, normals[:50], x, parts[:50])
    d.dryden_series(50, p, normals[50:], x, parts[50:])
    np.testing.assert_array_equal(parts, whole)


def test_level_none_gives_zeros():
    s = spec(level="none")
    assert not np.any(series(s, 0.05, 500))
    p = d.dryden_filters(V, d.dryden_intensity(H, s), B_SPAN, s, 0.05)  # compiled path too
    rng = np.random.default_rng(0)
    x, out = np.ones(8), np.ones((500, 6))
    d.dryden_init(p, rng.standard_normal(8), x)
    d.dryden_series(500, p, rng.standard_normal((500, 8)), x, out)
    assert not np.any(out)
    x0, dx, table = d.frozen_gust_field(0.0, 100.0, V, H, spec(level="none"), 1.0)
    assert table.shape == (101, 6) and not np.any(table)


def test_angular_false_gives_zero_rates_same_velocities():
    a = series(spec(seed=3), 0.05, 1000)
    b = series(spec(seed=3, angular=False), 0.05, 1000)
    assert not np.any(b[:, 3:])
    np.testing.assert_array_equal(a[:, :3], b[:, :3])


def test_negative_q_r_sign_flips_q_and_r():
    a = series(spec(seed=3), 0.05, 1000)
    b = series(spec(seed=3, q_r_sign="negative"), 0.05, 1000)
    np.testing.assert_array_equal(b[:, :4], a[:, :4])
    np.testing.assert_allclose(b[:, 4:], -a[:, 4:], rtol=0, atol=0)


# ---- frozen field --------------------------------------------------------------------------
def test_frozen_field_is_the_time_series_at_dx_over_v():
    s = spec(seed=9)
    x0, dx, table = d.frozen_gust_field(-50.0, 950.0, V, H, s, 2.0)
    assert (x0, dx, table.shape) == (-50.0, 2.0, (501, 6))
    np.testing.assert_array_equal(table, series(s, 2.0 / V, 501))


def test_receiver_sees_drogue_gust_delayed_by_dx_over_v():
    """Both fly north at V; the receiver 30 m behind meets the drogue's gust 30/V s later."""
    s = spec(seed=9)
    x0, dx, table = d.frozen_gust_field(0.0, 2000.0, V, H, s, 1.0)
    gd, gr = np.zeros(6), np.zeros(6)
    for t in np.linspace(0.0, 5.0, 23):
        d.gust_at(x0, dx, table, 500.0 + V * t, gd)
        d.gust_at(x0, dx, table, 470.0 + V * (t + 30.0 / V), gr)
        np.testing.assert_allclose(gr, gd, rtol=1e-12, atol=1e-15)


@settings(max_examples=60, deadline=None)
@given(x=st.floats(-20.0, 120.0, allow_nan=False))
def test_gust_at_equals_numpy_interp_clamped(x):
    table = np.random.default_rng(1).standard_normal((51, 6))
    out = np.zeros(6)
    d.gust_at(-5.0, 2.0, table, x, out)
    xs = -5.0 + 2.0 * np.arange(51)
    want = [np.interp(x, xs, table[:, c]) for c in range(6)]
    np.testing.assert_allclose(out, want, rtol=1e-12, atol=1e-12)


# ---- validation ----------------------------------------------------------------------------
def test_unknown_level_lists_allowed():
    with pytest.raises(ValidationError) as e:
        spec(level="extreme")
    msg = str(e.value)
    assert "level" in msg and all(name in msg for name in ("'light'", "'moderate'", "'severe'"))


@pytest.mark.parametrize("seed", [1.0, "1", 1.5])
def test_non_int_seed_rejected(seed):
    with pytest.raises(ValidationError, match="seed"):
        spec(seed=seed)


@pytest.mark.parametrize("field", ["sigma_mps", "w20_mps", "wingspan_m"])
def test_negative_values_rejected_naming_field(field):
    with pytest.raises(ValidationError, match=field):
        spec(**{field: -1.0})


def test_sigma_override_sets_all_three():
    su, sv, sw, *_ = d.dryden_intensity(H, spec(sigma_mps=1.5))
    assert su == sv == sw == 1.5


def test_dryden_params_is_a_record_declared_with_units():
    s = spec()
    p = d.dryden_filters(V, d.dryden_intensity(H, s), B_SPAN, s, 0.05)
    assert p.dtype == d.DRYDEN_PARAMS and p.shape == (1,)
    assert d.DRYDEN_PARAMS.names == tuple(f.name for f in d.DRYDEN_PARAM_FIELDS)
    for f in d.DRYDEN_PARAM_FIELDS:
        assert isinstance(f.units, str) and f.units and f.long_name, f.name
        assert d.DRYDEN_PARAMS[f.name].shape == f.shape, f.name
    assert {f.name: f.units for f in d.DRYDEN_PARAM_FIELDS}["Ts_s"] == "s"
    assert p[0]["Ts_s"] == 0.05 and p[0]["C"].shape == (d.DRYDEN_NOUT, d.DRYDEN_NSTATE)


def test_misspelt_dryden_field_fails_at_build_and_compile_time():
    from numba import njit
    from numba.core.errors import TypingError

    s = spec()
    p = d.dryden_filters(V, d.dryden_intensity(H, s), B_SPAN, s, 0.05)
    with pytest.raises(ValueError):
        p[0]["A_d"] = 0.0

    @njit
    def read(params):
        return params[0].A_d[0, 0]

    with pytest.raises((TypingError, KeyError), match="A_d"):
        read(p)


def test_gust_velocity_at_is_gust_at_s_first_three_columns_bit_for_bit():
    # the hose nodes take the gust velocity alone; it must be the interpolation the receiver gets
    from aardock.flows.dryden import gust_at, gust_velocity_at

    rng = np.random.default_rng(11)
    table = rng.standard_normal((50, 6))
    out6 = np.zeros(6)
    for x in np.concatenate([rng.uniform(-30.0, 530.0, 500), [0.0, 10.0, 490.0, 500.0, 1e9]]):
        gust_at(-5.0, 10.0, table, x, out6)
        assert gust_velocity_at(-5.0, 10.0, table, x) == tuple(out6[:3]), x
