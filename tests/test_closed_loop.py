"""Closed-loop docking: still air, crosswind, turbulence, determinism, divergence handling."""

import json
import math

import numpy as np
import pytest

from aardock.cli import main
from aardock.control.registry import names as registry_names
from aardock.io.results import metrics_of
from aardock.io.scenario import load_scenario
from aardock.sim import simulate

CALM = {"turbulence": "none", "wake": False, "bow_wave": False}


def _calm(kind, wind=(0.0, 0.0, 0.0), duration=40.0):
    base = load_scenario("case1-light")
    return base.with_updates(
        flows={**CALM, "steady_wind_ned_mps": list(wind)},
        timing={"duration_s": duration, "track_start_s": 10.0, "metrics_start_s": 10.0},
        controller={"kind": kind, "gains": base.controller.gains.model_dump()},
    )


@pytest.mark.parametrize("kind", ["bhosm", "flc"])
@pytest.mark.parametrize("wind", [(0.0, 0.0, 0.0), (0.0, 5.0, 0.0)], ids=["still", "crosswind"])
def test_probe_reaches_a_fixed_drogue_within_1_cm_and_holds(kind, wind):
    scn = _calm(kind, wind)
    res = simulate(scn, kind)
    assert not res.diverged, res.reason
    t, e = res.column("t"), res.column("e_yz")
    hold = t >= 30.0  # the last 10 s
    R = np.hypot(e[hold, 0], e[hold, 1])
    assert R.max() < 0.01, R.max()


def test_crosswind_is_removed_by_the_observers_not_ignored():
    # without the observers (all Gamma = 0) the same crosswind leaves a visible offset
    scn = _calm("flc", (0.0, 5.0, 0.0))
    g = scn.controller.gains.model_dump()
    g.update(Gamma_vk=0.0, Gamma1=0.0, Gamma2=0.0, Gamma3=0.0, Gamma4=0.0)
    off = simulate(scn.with_updates(controller={"gains": g}), "flc")
    e = off.column("e_yz")
    assert np.hypot(e[-1, 0], e[-1, 1]) > 0.05


@pytest.fixture(scope="module")
def short_moderate():
    scn = load_scenario("case2-moderate").with_updates(
        timing={"duration_s": 50.0, "track_start_s": 20.0, "metrics_start_s": 20.0})
    return scn


def test_shortened_moderate_case_bhosm_stays_inside_R0(short_moderate):
    res = simulate(short_moderate, "bhosm")
    m = metrics_of(res)
    assert not res.diverged, res.reason
    assert m["R_max_m"] <= 0.3, m["R_max_m"]


def test_same_seed_gives_identical_results(short_moderate):
    a = simulate(short_moderate, "bhosm")
    b = simulate(short_moderate, "bhosm")
    np.testing.assert_array_equal(a.log[: a.rows], b.log[: b.rows])
    c = simulate(short_moderate.with_updates(flows={"seed": short_moderate.flows.seed + 1}),
                 "bhosm")
    assert not np.array_equal(a.column("e_yz"), c.column("e_yz"))


def _unstable():
    # a position loop 50 times faster than the paper's, far beyond the inner loops' bandwidth
    base = load_scenario("case1-light")
    g = base.controller.gains.model_dump()
    g.update(H1=50.0)
    return base.with_updates(flows=CALM, timing={"duration_s": 40.0, "track_start_s": 10.0,
                                                 "metrics_start_s": 10.0},
                             controller={"kind": "flc", "gains": g})


def test_divergence_is_caught_with_time_state_and_reason():
    res = simulate(_unstable(), "flc")
    assert res.diverged
    assert "diverged at t =" in res.reason and "state" in res.reason
    assert res.rows > 1 and res.rows < 2001
    t = res.column("t")
    assert t[-1] == pytest.approx(res.divergence_time_s)
    assert np.all(np.isfinite(res.column("x")[:-1]))  # what it computed so far is kept


def test_a_run_diverged_before_the_window_was_outside_r0_over_all_of_it():
    late = _unstable().with_updates(timing={"metrics_start_s": 39.0})
    res = simulate(late, "flc")
    assert res.diverged and res.divergence_time_s < 39.0
    m = metrics_of(res)
    assert m["R_max_m"] == math.inf and m["time_outside_R0_s"] == pytest.approx(1.0)
    assert m["divergence_time_s"] == round(m["divergence_time_s"], 9)


def test_cli_exits_nonzero_on_divergence_and_writes_the_partial_result(tmp_path, capsys):
    path = tmp_path / "unstable.toml"
    import tomli_w

    path.write_bytes(tomli_w.dumps(_unstable().model_dump(exclude_none=True)).encode())
    rc = main(["run", str(path), "--controller", "flc", "--out", str(tmp_path), "--json"])
    out = json.loads(capsys.readouterr().out)
    assert rc != 0
    assert out["diverged"] is True and out["reason"]
    import xarray as xr

    ds = xr.open_dataset(out["result_file"])
    assert ds.attrs["diverged"] == 1 and ds.sizes["time"] > 1
    ds.close()


@pytest.mark.parametrize("argv, match", [
    (["run", "case1-light", "--controller", "pid"], "invalid choice"),
])
def test_unknown_controller_is_rejected(argv, match, capsys):
    with pytest.raises(SystemExit):
        main(argv)
    assert match in capsys.readouterr().err


def test_unknown_controller_in_python_api_is_a_clear_error():
    with pytest.raises(ValueError, match="allowed: " + ", ".join(registry_names())):
        simulate(load_scenario("case1-light"), "pid")


def test_negative_gain_is_rejected_before_any_work():
    base = load_scenario("case1-light")
    g = base.controller.gains.model_dump()
    g["H2"] = -1.0
    with pytest.raises(ValueError, match="controller.gains.H2"):
        base.with_updates(controller={"gains": g})


def test_dt_that_does_not_divide_the_duration_is_rejected():
    with pytest.raises(ValueError, match="does not divide"):
        load_scenario("case1-light").with_updates(timing={"dt_s": 0.03})


def test_unknown_scenario_key_is_rejected(tmp_path):
    from aardock.io.scenario import load_scenario as ls

    p = tmp_path / "bad.toml"
    p.write_text('name = "x"\n[flows]\nturbulense = "light"\n')
    with pytest.raises(ValueError, match="flows.turbulense: unknown key"):
        ls(str(p))


def test_metrics_of_a_finished_run_are_finite():
    scn = _calm("bhosm")
    m = metrics_of(simulate(scn, "bhosm"))
    for k in ("R_max_m", "itae_y", "itae_z", "itae_vk"):
        assert math.isfinite(m[k])
