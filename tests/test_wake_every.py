"""The tanker wake evaluated every N steps (``timing.wake_every_steps``) and extrapolated between.

The wake is a steady field in the tanker's frame; only the points where it is sampled move, by a
few centimetres per step. Between two evaluations the loop extends the line through the last two
(``flows.total.wake_extrapolated``). Checked here: the rule itself (exact for a signal linear in
time), the hose nodes' kernel against ``wake_at`` directly, and a whole run, step by step, against
the receiver's wake recomputed from its logged state: equal in every bit at the evaluations,
equal to the rule between them, and closer to the exact wake than holding the last value.
"""

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

import aardock
from aardock.flows.bow_wave import bow_wave_params, load_bow_wave_spec
from aardock.flows.total import flow_switches, node_winds, receiver_wind, wake_extrapolated
from aardock.flows.wake import load_wake_spec, wake_at, wake_params
from aardock.io.scenario import Timing
from aardock.receiver.frames import dcm_body_to_ned
from aardock.sim import build


@settings(deadline=None)  # the first example compiles the kernel
@given(st.floats(-50, 50), st.floats(-5, 5), st.integers(2, 20), st.data())
def test_extrapolation_continues_a_linear_signal(a, slope, n_every, data):
    phase = data.draw(st.integers(0, n_every - 1))
    before, latest = a, a + slope * n_every  # the signal a + slope k at steps 0 and N
    got = wake_extrapolated(latest, before, phase / n_every)
    assert got == pytest.approx(a + slope * (n_every + phase), rel=1e-12, abs=1e-12)


def test_node_winds_evaluate_the_wake_and_extrapolate_from_the_last_two():
    wake = wake_params(load_wake_spec(), 200.0, 0.59, 9.80665)
    bow = bow_wave_params(load_bow_wave_spec())
    fp = flow_switches(turbulence=False, wake=True, bow_wave=False)
    tanker = np.array([0.0, 0.0, -7000.0])
    rng = np.random.default_rng(3)
    base = np.array([[-20.0, 0.0, -6995.0], [-25.0, 0.5, -6994.0], [-30.0, 1.0, -6993.0]])
    pos = [base + 0.05 * rng.standard_normal(base.shape) for _ in range(3)]
    hist, out = np.zeros((2, 3, 3)), np.zeros((3, 3))
    tmp6, tmp3, table = np.zeros(6), np.zeros(3), np.zeros((2, 6))

    def winds(p, refresh, first, frac):
        node_winds(p, tanker, np.zeros(3), np.eye(3), np.zeros(3), 200.0, fp, 0.0, 1.0, table, wake, bow,
                   tmp6, tmp3, out, hist, refresh, first, frac)
        return out.copy()

    def exact(p):
        return np.array([wake_at(*(p[j] - tanker), wake[0]) for j in range(p.shape[0])])

    w0, w1 = exact(pos[0]), exact(pos[1])
    assert np.array_equal(winds(pos[0], True, True, 0.0), w0)
    assert np.array_equal(hist[1], w0)  # the first evaluation: no slope yet
    assert np.array_equal(winds(pos[1], True, False, 0.0), w1)
    assert np.array_equal(hist[0], w1) and np.array_equal(hist[1], w0)
    # between evaluations the nodes' own positions do not matter: the line through w0, w1
    assert np.array_equal(winds(pos[2], False, False, 0.4), w1 + 0.4 * (w1 - w0))


@pytest.fixture(scope="module")
def run_every_5():
    scn = aardock.load_scenario("case1-light").with_updates(
        timing={"duration_s": 6.0, "track_start_s": 2.0, "metrics_start_s": 2.0, "wake_every_steps": 5})
    return scn, aardock.simulate(scn, controller="bhosm"), build(scn).world


def _exact_receiver_wake(ds, world, k):
    """The wake over the receiver at the logged state of step k, sampled as the loop samples it."""
    x = np.array([float(ds[v][k]) for v in ("north", "east", "down", "q0", "q1", "q2", "q3")])
    C = np.zeros((3, 3))
    dcm_body_to_ned(x[3:7], C)
    tank = world.tanker0_ned.copy()
    tank[0] += world.tanker_speed_mps * float(ds["time"][k])
    out = [np.zeros(3) for _ in range(4)]
    receiver_wind(x[0:3], C, tank, world.flow_params, world.gust_x0, world.gust_dx, world.gust_table,
                  world.wake_params, world.sample_pts, world.sample_wts, world.sample_groups,
                  world.sample_work.copy(), np.zeros((3, 3)), np.zeros(3), np.zeros(6), out[0], out[1],
                  out[2], np.zeros((2, 1, 6)), True, True, 0.0)
    return out[0]


def test_a_run_samples_the_receivers_wake_every_n_steps_and_extrapolates_between(run_every_5):
    scn, ds, world = run_every_5
    assert ds.attrs["status"] == "completed"
    n_every = scn.timing.wake_every_steps
    logged = np.stack([ds[f"wake_{a}"].values for a in ("north", "east", "down")], axis=1)
    err_line, err_hold = [], []
    for k in range(logged.shape[0]):
        exact = _exact_receiver_wake(ds, world, k)
        phase = k % n_every
        if phase == 0:
            assert np.array_equal(logged[k], exact), k
            continue
        latest = logged[k - phase]
        before = logged[k - phase - n_every] if k - phase >= n_every else latest
        assert np.array_equal(logged[k], wake_extrapolated(latest, before, phase / n_every)), k
        err_line.append(np.abs(logged[k] - exact).max())
        err_hold.append(np.abs(latest - exact).max())
    # the line is second-order in the interval for a smooth motion, the hold first-order; the
    # receiver's attitude also moves at a few Hz, for which 0.1 s is not short, so the gain here
    # is some 3.5x (0.49 against 1.75 mm/s median), not the ratio of the orders
    assert np.median(err_line) < 0.5 * np.median(err_hold), (np.median(err_line), np.median(err_hold))
    assert np.median(err_line) < 1e-3  # m/s: against turbulence of order 1 m/s


def test_wake_every_steps_one_is_the_exact_model():
    assert Timing.model_fields["wake_every_steps"].default == 1  # the model's default is exact
    scn = aardock.load_scenario("case1-light").with_updates(
        timing={"duration_s": 2.0, "track_start_s": 1.0, "metrics_start_s": 1.0, "wake_every_steps": 1})
    ds = aardock.simulate(scn, controller="bhosm")
    world = build(scn).world
    for k in (0, 1, 7, 50, 100):
        assert np.array_equal([float(ds[f"wake_{a}"][k]) for a in ("north", "east", "down")],
                              _exact_receiver_wake(ds, world, k)), k


def _short(name, **timing):
    return aardock.load_scenario(name).with_updates(
        timing={"duration_s": 3.0, "track_start_s": 1.0, "metrics_start_s": 1.0, **timing})


def test_with_the_wake_off_the_interval_changes_nothing():
    off = {"flows": {"wake": False}}
    a = aardock.simulate(_short("case1-light", wake_every_steps=1).with_updates(**off), controller="bhosm")
    b = aardock.simulate(_short("case1-light", wake_every_steps=7).with_updates(**off), controller="bhosm")
    for v in a.data_vars:
        assert np.array_equal(a[v].values, b[v].values, equal_nan=True), v


@pytest.mark.parametrize("name", ["case2-moderate-dock", "case1-light-real"])
def test_an_interval_flies_with_docking_and_realism_and_changes_the_run_only_a_little(name):
    # neither world ships an interval (both are unmeasured there): it must still fly, and the
    # drogue it tracks must stay within centimetres of the exact model's over a short run
    runs = [aardock.simulate(_short(name, wake_every_steps=n), controller="lqr") for n in (1, 3)]
    assert [r.attrs["status"] for r in runs] == ["completed", "completed"]
    d = [np.stack([r[f"drogue_{a}"].values for a in ("north", "east", "down")], axis=1) for r in runs]
    assert 0.0 < np.abs(d[1] - d[0]).max() < 0.05
