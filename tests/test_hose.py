"""Tests for aardock.hose: statics against the continuous hose ODE, constraint keeping,
energy conservation, convergence in N, the Thomas solve and input validation."""

import numpy as np
import pytest
from numba import njit
from numba.core.errors import TypingError
from numba.core.runtime import _nrt_python, rtsys
from pydantic import ValidationError
from scipy.integrate import solve_ivp
from scipy.linalg import solve_banded

from aardock.hose.lumped import (
    HOSE_N_WORK_BLOCKS,
    HOSE_PARAM_FIELDS,
    HOSE_PARAMS,
    HOSE_WORK_BLOCKS,
    W_ACC,
    W_FORCE,
    W_LINK,
    W_REEL,
    W_SV,
    W_SX,
    W_TRI_A,
    W_TRI_B,
    W_VS,
    W_XS,
    _thomas_in_work,
    hose_accel,
    hose_params,
    hose_project,
    hose_step,
    hose_workspace,
    load_hose,
    pod_offset_for_drogue,
    static_equilibrium,
    thomas_solve,
)

G = 9.80665
RHO_7010 = 0.5895  # ISA density at 7010 m [kg/m^3]
V = 200.0
Z3 = np.zeros(3)


def continuous_hose(spec, v_air, rho, g=G):
    """Independent static solve of the continuous hose: d(T t)/ds = -f(t), s from the pod.

    f = mu g e_z - rho r Cd |vn| vn - rho pi r Cf |vt| vt t (loads per metre), T t = drogue
    load at s = L, dx/ds = t. Integrated from the drogue to the pod with DOP853.
    Returns (drogue position relative to the pod, dense solution over s).
    """
    mu, r = spec.mass_per_length_kgpm, spec.outer_radius_m
    vr = np.array([v_air, 0.0, 0.0])

    def rhs(_s, y):
        t = y[:3] / np.linalg.norm(y[:3])
        vt = vr @ t
        vn = vr - vt * t
        load = (np.array([0.0, 0.0, mu * g]) - rho * r * spec.cd_normal * np.linalg.norm(vn) * vn
                - rho * np.pi * r * spec.cf_tangential * abs(vt) * vt * t)
        return np.concatenate([-load, t])

    area = np.pi * spec.drogue_radius_m**2
    drogue = np.array([0.0, 0.0, spec.drogue_mass_kg * g]) - 0.5 * rho * area * spec.drogue_cd \
        * v_air * vr
    sol = solve_ivp(rhs, (spec.length_m, 0.0), np.concatenate([drogue, np.zeros(3)]),
                    method="DOP853", rtol=1e-12, atol=1e-10, dense_output=True)
    assert sol.success
    return -sol.y[3:, -1], sol


def at_rest_in_tow(spec, rel):
    """Static state as inertial arrays: pod at the origin, every node moving north at V."""
    n = spec.n_links
    vel = np.zeros((n + 1, 3))
    vel[:, 0] = V
    return rel.copy(), vel


def test_static_shape_matches_continuous_hose_ode():
    # Tolerance: drogue position within 1 mm of the continuous solution at N = 20, and the
    # error falls ~4x from N = 20 to N = 40 (second-order discretisation, measured 3.9-4.1).
    spec = load_hose("rflysim-15m")
    exact, sol = continuous_hose(spec, V, RHO_7010)
    errs = []
    for n in (20, 40):
        rel = static_equilibrium(load_hose("rflysim-15m", n_links=n), V, RHO_7010)
        errs.append(np.linalg.norm(rel[-1] - exact))
    assert errs[0] < 1e-3
    assert 3.5 < errs[0] / errs[1] < 4.5
    # link tensions against the continuous tension at the link midpoints (rel 1e-4)
    rel, tens = static_equilibrium(spec, V, RHO_7010, return_tension=True)
    s_mid = (np.arange(spec.n_links) + 0.5) * spec.length_m / spec.n_links
    t_cont = np.linalg.norm(sol.sol(s_mid)[:3], axis=0)
    np.testing.assert_allclose(tens, t_cont, rtol=1e-4)
    # every node lies on the continuous curve to 1 mm (node j at s = j l)
    x_cont = sol.sol(np.arange(spec.n_links + 1) * spec.length_m / spec.n_links)[3:].T
    x_cont = x_cont - x_cont[0]
    assert np.abs(rel - x_cont).max() < 1e-3


def test_hose_accel_vanishes_at_static_equilibrium():
    # Tolerance: |a| < 1e-9 g everywhere; tensions equal the static march to 1e-9 relative.
    spec = load_hose("rflysim-75ft")
    rel, tens = static_equilibrium(spec, V, RHO_7010, return_tension=True)
    pos, vel = at_rest_in_tow(spec, rel)
    n = spec.n_links
    acc, t_out = np.zeros((n + 1, 3)), np.zeros(n)
    hose_accel(pos, vel, pos[0].copy(), vel[0].copy(), Z3, np.zeros((n + 1, 3)), RHO_7010, Z3,
               hose_params(spec), hose_workspace(n), acc, t_out)
    assert np.abs(acc).max() < 1e-9 * G
    np.testing.assert_allclose(t_out, tens, rtol=1e-9)


def test_static_equilibrium_with_headwind_equals_faster_flight():
    # Only the air-relative velocity matters: 10 m/s headwind (wind towards -x, the tanker
    # flies +x) at 190 m/s equals 200 m/s in still air, to round-off.
    spec = load_hose("rflysim-15m")
    a = static_equilibrium(spec, 190.0, RHO_7010, wind=(-10.0, 0.0, 0.0))
    b = static_equilibrium(spec, 200.0, RHO_7010)
    np.testing.assert_allclose(a, b, atol=1e-12)


def test_tangential_friction_pulls_the_hose_aft():
    # Friction opposes the hose's motion through the air: with the tanker flying +x it adds
    # to the pod tension. Independent bound: the change equals the integrated axial friction
    # rho pi r Cf (V cos phi)^2 over the hose, between its straight-line extremes.
    base = load_hose("rflysim-15m")
    no_cf = load_hose("rflysim-15m", cf_tangential=0.0)
    t1 = static_equilibrium(base, V, RHO_7010, return_tension=True)[1][0]
    t0 = static_equilibrium(no_cf, V, RHO_7010, return_tension=True)[1][0]
    full = RHO_7010 * np.pi * base.outer_radius_m * base.cf_tangential * V**2 * base.length_m
    assert 0.9 * full < t1 - t0 < 1.05 * full


def perturbed_tow(n, dt, t_end):
    """Tow at V, rho(7010 m) from the static state with a lateral/vertical velocity kick."""
    spec = load_hose("rflysim-15m", n_links=n)
    p = hose_params(spec)
    rel = static_equilibrium(spec, V, RHO_7010)
    pos, vel = at_rest_in_tow(spec, rel)
    j = np.arange(1, n + 1)
    vel[1:, 1] += 0.5 * np.sin(np.pi * j / n)
    vel[1:, 2] += 0.3
    hose_project(pos, vel, p[0]["link_length_m"])
    work, wind, pod_v = hose_workspace(n), np.zeros((n + 1, 3)), np.array([V, 0.0, 0.0])
    worst = 0.0
    link = p[0]["link_length_m"]
    for _ in range(int(round(t_end / dt))):
        hose_step(pos, vel, pos[0].copy(), pod_v, Z3, wind, RHO_7010, Z3, p, work, dt, 1)
        lengths = np.linalg.norm(np.diff(pos, axis=0), axis=1)
        worst = max(worst, np.abs(lengths / link - 1.0).max())
    return pos - pos[0], rel, worst


def test_link_lengths_hold_over_100_s_and_hose_returns_to_static_shape():
    # Tolerances: every link within 1e-9 relative of l at every step (projection after each
    # substep); after 100 s the perturbation has died out: nodes within 1 cm of the static shape.
    rel_now, rel_static, worst = perturbed_tow(20, 0.005, 100.0)
    assert worst < 1e-9
    assert np.abs(rel_now - rel_static).max() < 1e-2


def test_energy_is_conserved_without_air():
    # No drag (Cd = Cf = drogue CD = 0), pod fixed, gravity: kinetic + potential energy is
    # constant. Released 1 rad from vertical with a lateral swing, 20 s at dt = 2 ms:
    # |E - E0| < 1e-6 |E0| (measured 3e-8).
    spec = load_hose("rflysim-15m")
    p = hose_params(spec)
    for name in ("cd_normal", "cf_tangential", "drogue_cd"):
        p[0][name] = 0.0
    n, link = spec.n_links, p[0]["link_length_m"]
    mass = np.full(n + 1, p[0]["node_mass_kg"])
    mass[0], mass[-1] = 0.0, p[0]["drogue_node_mass_kg"]
    j = np.arange(n + 1)
    pos = np.zeros((n + 1, 3))
    pos[:, 0], pos[:, 2] = -j * link * np.sin(1.0), j * link * np.cos(1.0)
    vel = np.zeros((n + 1, 3))
    vel[:, 1] = 2.0 * np.sin(np.pi * j / n)
    hose_project(pos, vel, link)

    def energy():
        return 0.5 * np.sum(mass * np.sum(vel**2, axis=1)) - p[0]["g_mps2"] * mass @ pos[:, 2]

    e0, worst = energy(), 0.0
    work, wind = hose_workspace(n), np.zeros((n + 1, 3))
    for _ in range(1000):
        hose_step(pos, vel, Z3, Z3, Z3, wind, 0.0, Z3, p, work, 0.02, 10)
        worst = max(worst, abs(energy() - e0))
    assert worst < 1e-6 * abs(e0)


def test_drogue_steady_position_converges_in_n():
    # Tolerance: drogue moves < 2 cm between N = 20 and N = 40 (measured ~0.1 mm).
    a = static_equilibrium(load_hose("rflysim-75ft", n_links=20), V, RHO_7010)[-1]
    b = static_equilibrium(load_hose("rflysim-75ft", n_links=40), V, RHO_7010)[-1]
    assert np.linalg.norm(a - b) < 0.02


def test_pod_offset_puts_static_drogue_where_wanted():
    spec = load_hose("rflysim-15m")
    wanted = np.array([-30.0, -5.0, 8.0])
    pod = pod_offset_for_drogue(spec, V, RHO_7010, G, wanted)
    rel = static_equilibrium(spec, V, RHO_7010, G)
    np.testing.assert_allclose(pod + rel[-1], wanted, atol=1e-12)


@pytest.mark.parametrize("seed", [0, 1, 2])
def test_thomas_matches_dense_and_banded_solvers(seed):
    # Random strictly diagonally dominant tridiagonal system; agreement to 1e-12 relative.
    rng = np.random.default_rng(seed)
    n = 37
    sub, sup = rng.uniform(-1, 1, n), rng.uniform(-1, 1, n)
    sub[0] = sup[-1] = 0.0
    diag = np.abs(sub) + np.abs(sup) + rng.uniform(0.1, 2.0, n)
    diag *= rng.choice([-1.0, 1.0], n)
    rhs = rng.normal(size=n)
    x, cwork = np.zeros(n), np.zeros(n)
    thomas_solve(sub, diag, sup, rhs, cwork, x)
    dense = np.diag(diag) + np.diag(sub[1:], -1) + np.diag(sup[:-1], 1)
    np.testing.assert_allclose(x, np.linalg.solve(dense, rhs), rtol=1e-12, atol=1e-14)
    banded = np.vstack([np.r_[0.0, sup[:-1]], diag, np.r_[sub[1:], 0.0]])
    np.testing.assert_allclose(x, solve_banded((1, 1), banded, rhs), rtol=1e-12, atol=1e-14)


@pytest.mark.parametrize("seed", [0, 1, 2])
@pytest.mark.parametrize("out_block", [W_TRI_B, W_REEL])
def test_the_solve_in_the_scratch_gives_thomas_solves_bits(seed, out_block):
    # the tension solve the RK4 stages use reads the system from the scratch's columns
    rng = np.random.default_rng(seed)
    n = 20
    sub, sup = rng.uniform(-1, 1, n), rng.uniform(-1, 1, n)
    sub[0] = sup[-1] = 0.0
    diag = np.abs(sub) + np.abs(sup) + rng.uniform(0.1, 2.0, n)
    rhs = rng.normal(size=n)
    x, cwork = np.zeros(n), np.zeros(n)
    thomas_solve(sub, diag, sup, rhs, cwork, x)
    work = hose_workspace(n)
    work[W_TRI_A, :n, 0], work[W_TRI_A, :n, 1], work[W_TRI_A, :n, 2] = sub, diag, sup
    work[W_TRI_B, :n, 0] = rhs
    _thomas_in_work(work, n, out_block)
    assert np.array_equal(work[out_block, :n, 2 if out_block == W_TRI_B else 0], x)


def test_drogue_node_carries_drogue_plus_half_link():
    spec = load_hose("rflysim-15m")
    p = hose_params(spec)
    link = spec.length_m / spec.n_links
    assert p[0]["node_mass_kg"] == pytest.approx(4.1 * link)
    assert p[0]["drogue_node_mass_kg"] == pytest.approx(29.5 + 0.5 * 4.1 * link)


@pytest.mark.parametrize(
    ("field", "value"),
    [("length_m", 0.0), ("length_m", -1.0), ("mass_per_length_kgpm", 0.0), ("n_links", 1),
     ("drogue_mass_kg", -2.0), ("cd_normal", -0.1)],
)
def test_bad_input_names_the_field(field, value):
    with pytest.raises(ValidationError, match=field):
        load_hose("rflysim-15m", **{field: value})


def test_unknown_field_is_rejected():
    with pytest.raises(ValidationError, match="hose_colour"):
        load_hose("rflysim-15m", hose_colour="grey")


def test_hose_params_is_a_record_declared_with_units():
    spec = load_hose("rflysim-15m")
    p = hose_params(spec, 9.8)
    assert p.dtype == HOSE_PARAMS and p.shape == (1,)
    assert HOSE_PARAMS.names == tuple(f.name for f in HOSE_PARAM_FIELDS)
    for f in HOSE_PARAM_FIELDS:
        assert isinstance(f.units, str) and f.units, f.name
        assert isinstance(f.long_name, str) and f.long_name, f.name
    units = {f.name: f.units for f in HOSE_PARAM_FIELDS}
    assert (units["link_length_m"], units["drogue_area_m2"], units["g_mps2"]) == ("m", "m2", "m/s2")
    assert p[0]["n_links"] == spec.n_links and p[0]["g_mps2"] == 9.8
    assert p[0]["link_length_m"] == spec.length_m / spec.n_links
    assert p[0]["drogue_area_m2"] == pytest.approx(np.pi * spec.drogue_radius_m**2)


def test_misspelt_hose_field_fails_at_build_and_compile_time():
    p = hose_params(load_hose("rflysim-15m"))
    with pytest.raises(ValueError):
        p[0]["link_len"] = 1.0
    with pytest.raises(ValueError):
        p[0]["link_len"]

    @njit
    def read(params):
        return params[0].link_len

    with pytest.raises((TypingError, KeyError), match="link_len"):  # typing, before any run
        read(p)


def test_work_blocks_are_named_once():
    names = [b.name for b in HOSE_WORK_BLOCKS]
    assert len(set(names)) == len(names) == HOSE_N_WORK_BLOCKS
    assert [W_FORCE, W_TRI_A, W_TRI_B, W_XS, W_VS, W_SX, W_SV, W_ACC, W_LINK] == [
        names.index(n) for n in ("force", "tri_a", "tri_b", "xs", "vs", "sx", "sv", "acc", "link")]
    assert all(b.units and b.long_name for b in HOSE_WORK_BLOCKS)
    assert hose_workspace(7).shape == (HOSE_N_WORK_BLOCKS, 8, 3)



@njit
def _tow_steps(k, pos, vel, pod_pos, pod_v, zero3, wind, params, work, acc, tens):
    for _ in range(k):
        hose_step(pos, vel, pod_pos, pod_v, zero3, wind, RHO_7010, zero3, params, work, 0.01, 2)
        for c in range(3):
            pod_pos[c] += 0.01 * pod_v[c]
        hose_accel(pos, vel, pod_pos, pod_v, zero3, wind, RHO_7010, zero3, params, work, acc,
                   tens)


def test_step_and_accel_are_allocation_free():
    # NRT allocation counters: 1 and 50 compiled steps allocate the same (only the boxing of
    # the array arguments at the call), so a step allocates nothing.
    spec = load_hose("rflysim-15m")
    n = spec.n_links
    pos, vel = at_rest_in_tow(spec, static_equilibrium(spec, V, RHO_7010))
    args = (pos, vel, np.zeros(3), np.array([V, 0.0, 0.0]), np.zeros(3), np.zeros((n + 1, 3)),
            hose_params(spec), hose_workspace(n), np.zeros((n + 1, 3)), np.zeros(n))
    _nrt_python.memsys_enable_stats()
    try:
        _tow_steps(1, *args)  # compile
        counts = []
        for k in (1, 50):
            before = rtsys.get_allocation_stats()
            _tow_steps(k, *args)
            counts.append(rtsys.get_allocation_stats().alloc - before.alloc)
    finally:
        _nrt_python.memsys_disable_stats()
    assert counts[0] == counts[1]
    assert np.isfinite(pos).all()
