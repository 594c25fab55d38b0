"""The hose-step check (``preflight.check_hose_step``): its fastest-mode estimate against the
eigenvalues of the linearised hose, and its limit against where the hose's settling blows up."""

from __future__ import annotations

import numpy as np
import pytest

from aardock.hose.lumped import (
    RK4_IMAGINARY_LIMIT,
    fastest_wave_rad_s,
    hose_accel,
    hose_params,
    hose_workspace,
    load_hose,
    static_equilibrium,
)
from aardock.io.scenario import load_scenario
from aardock.preflight import HOSE_STEP_MARGIN, check_hose_step
from aardock.receiver.atmosphere import G0, isa
from aardock.sim import build

V_TANKER = 200.0
RHO_7010 = isa(7010.0)[2]


def _linearised_fastest(n_links: int) -> tuple[float, float]:
    """(largest |eigenvalue| [rad/s] of the hose linearised about its static shape, largest
    static tension [N]): central differences of ``hose_accel`` in the state (x_1..N, v_1..N)."""
    spec = load_hose("rflysim-15m", n_links=n_links)
    rel, tension = static_equilibrium(spec, V_TANKER, RHO_7010, G0, return_tension=True)
    params, work = hose_params(spec, G0), hose_workspace(n_links)
    pod, pod_v, z3 = np.zeros(3), np.array([V_TANKER, 0.0, 0.0]), np.zeros(3)
    wind = np.zeros((n_links + 1, 3))
    m = 3 * n_links

    def rate(state):
        pos = np.vstack([pod, state[:m].reshape(n_links, 3)])
        vel = np.vstack([pod_v, state[m:].reshape(n_links, 3)])
        acc, ten = np.zeros((n_links + 1, 3)), np.zeros(n_links)
        hose_accel(pos, vel, pod, pod_v, z3, wind, RHO_7010, z3, params, work, acc, ten)
        return np.concatenate([vel[1:].ravel(), acc[1:].ravel()])

    x0 = np.concatenate([rel[1:].ravel(), np.tile(pod_v, n_links)])
    assert np.abs(rate(x0)[m:]).max() < 1e-8  # the static shape is an equilibrium of the dynamics
    jac = np.empty((2 * m, 2 * m))
    eps = 1e-6
    for i in range(2 * m):
        e = np.zeros(2 * m)
        e[i] = eps
        jac[:, i] = (rate(x0 + e) - rate(x0 - e)) / (2 * eps)
    return float(np.abs(np.linalg.eigvals(jac)).max()), float(tension.max())


@pytest.mark.parametrize("n_links", [10, 20, 40])
def test_the_fastest_wave_estimate_bounds_the_linearised_hose_within_five_percent(n_links):
    fastest, t_max = _linearised_fastest(n_links)
    estimate = fastest_wave_rad_s(load_hose("rflysim-15m", n_links=n_links), t_max)
    assert fastest <= estimate <= 1.05 * fastest, (fastest, estimate)


def _short(scn, **timing):
    return scn.with_updates(timing={"duration_s": 2.0, "track_start_s": 1.0, "metrics_start_s": 1.0, **timing},
                            hose={"settle_s": 2.0, "n_links": scn.hose.n_links}, flows={"turbulence": "none"})


def test_the_check_allows_what_settles_and_refuses_what_blows_up():
    base = load_scenario("case2-moderate").with_updates(timing={"hose_substeps": 1})
    spec = load_hose(base.hose.name, n_links=20)
    omega_20 = fastest_wave_rad_s(spec, float(static_equilibrium(spec, V_TANKER, RHO_7010, G0,
                                                                 return_tension=True)[1].max()))
    # omega grows with the number of links (shorter links); at dt = 0.02 s, one substep:
    stable = int(20 * 0.85 * HOSE_STEP_MARGIN * RK4_IMAGINARY_LIMIT / (omega_20 * 0.02))
    unstable = int(np.ceil(20 * 1.1 * RK4_IMAGINARY_LIMIT / (omega_20 * 0.02)))
    ok = _short(base).with_updates(hose={"n_links": stable})
    check_hose_step(ok)
    assert np.isfinite(build(ok).hose_pos).all()
    bad = _short(base).with_updates(hose={"n_links": unstable})
    with pytest.raises(ValueError, match=r"hose\.n_links = %d: .* hose_substeps >= 2" % unstable):
        check_hose_step(bad)
    with pytest.raises(ValueError, match=r"settling diverged .*timing\.hose_substeps = 1 and hose\.n_links"):
        build(bad)  # what the check prevents: without it the settling blows up
    check_hose_step(bad.with_updates(timing={"hose_substeps": 2}))  # the remedy it names is enough


def test_every_shipped_scenario_passes_the_hose_step_check():
    from aardock.io.scenario import scenario_names

    for name in scenario_names():
        check_hose_step(load_scenario(name))


def test_the_advice_names_what_sets_the_limit_and_stays_inside_the_substep_cap():
    dock = load_scenario("case1-light-dock").with_updates(hose={"n_links": 35}, timing={"hose_substeps": 1})
    with pytest.raises(ValueError, match=r"hose reeled in by docking.reel .* hose_substeps >= 2"):
        check_hose_step(dock)
    fine = load_scenario("case1-light").with_updates(hose={"n_links": 400}, timing={"dt_s": 0.1, "duration_s": 100.0},
                                                     tanker={"speed_mps": 400.0, "altitude_m": 0.0})
    with pytest.raises(ValueError, match=r"trailed hose's fastest wave .* cannot go above 100: use dt_s <= "):
        check_hose_step(fine)
