"""The fair tuning protocol (aardock.tuning): the same free-gain ranges, optimiser, budget and
objective for every controller; reproducible; tuned gains written as an inheriting scenario."""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
import pytest

from aardock.io.scenario import load_scenario
from aardock.sim import simulate
from aardock.tuning import _bounds, _is_int, disjoint_seeds, free_gains, objective_value, tune


def _short():
    return load_scenario("case1-light").with_updates(
        name="tune-short", timing={"duration_s": 24.0, "metrics_start_s": 16.0, "track_start_s": 16.0})


def test_every_shipped_controller_declares_its_free_gains():
    scn = load_scenario("case1-light")
    assert ("gains", "st_L") in free_gains(scn, "bhosm")
    assert ("gains", "st_L") not in free_gains(scn, "flc")
    # the flight-path and attitude observers have boundary layers in case1-light: their Gamma
    # stays fixed (a budget choice, measured: aardock.tuning's docstring)
    observers = {"Gamma_vk", "Gamma1", "Gamma4"}
    assert {f for _, f in free_gains(scn, "flc")} == (
        {"H1", "H2", "H3", "H4", "H_vk", "ref_order", "drogue_rate_weight", "probe_arm_tau_s"} | observers)
    # BHOSM's rate law is super-twisting, with no linear gain: H4 is not one of its gains
    assert {f for _, f in free_gains(scn, "bhosm")} == (
        {"H1", "H2", "H3", "H_vk", "ref_order", "st_L", "st_boundary_radps", "drogue_rate_weight",
         "probe_arm_tau_s"} | observers)
    assert ("gains", "st_boundary_radps") in free_gains(scn, "bhosm")
    # an integer (structural) field is searched over its whole validated range, and so is a
    # weight bounded to [0, 1]
    assert _bounds(scn, "gains", "ref_order")[1:] == (0.0, 2.0)
    assert _bounds(scn, "gains", "drogue_rate_weight")[1:] == (0.0, 1.0)
    # ADRC flies the same eq-14 feedforward; LQR has none
    assert ("gains", "drogue_rate_weight") in free_gains(scn, "adrc")
    # ADRC flies the cascade's drogue feedforward as well, so its order is one of its gains
    assert ("gains", "ref_order") in free_gains(scn, "adrc")
    assert not any(f == "drogue_rate_weight" for _, f in free_gains(scn, "lqr"))
    # eq 12's probe-arm low-pass is each cascade controller's to choose, on a log range around 2 s
    assert ("gains", "probe_arm_tau_s") in free_gains(scn, "adrc")
    assert not any(f == "probe_arm_tau_s" for _, f in free_gains(scn, "lqr"))
    assert _bounds(scn, "gains", "probe_arm_tau_s") == (2.0, 0.5, 8.0)


def _moved_runs_change(scn, controller, section, field, values, base):
    """For each value: does the run with that one gain changed differ from ``base`` by more than
    1e-9 in some applied input (surfaces and throttle), or stop at another time (diverge)?"""
    out = []
    for value in values:
        u = simulate(scn.with_updates(controller={section: {field: value}}), controller).column("u_act")
        out.append(u.shape != base.shape or float(np.max(np.abs(u - base))) > 1e-9)
    return out


@pytest.mark.parametrize("controller", ["bhosm", "flc", "lqr", "adrc"])
def test_every_free_gain_changes_the_run(controller):
    """A free gain the controller never reads is a dead dimension: it changes nothing and only
    thins the optimiser's budget. Each one, moved alone to either end of its search range (an
    integer to each other value of its range), must change the applied inputs of a short run
    with turbulence and tracking at one end at least (a gain whose effect saturates at one end,
    such as an observer's Gamma that widens its own boundary layer, is still alive)."""
    scn = _short().with_updates(controller={"kind": controller})
    base = simulate(scn, controller).column("u_act")
    dead = []
    for section, field in free_gains(scn, controller):
        g0, lo, hi = _bounds(scn, section, field)
        assert lo < hi, f"{section}.{field}: an empty search range [{lo}, {hi}]"
        if _is_int(scn, f"{section}.{field}"):
            values = [v for v in range(int(lo), int(hi) + 1) if v != int(g0)]
        else:
            values = [lo, hi]
        if not any(_moved_runs_change(scn, controller, section, field, values, base)):
            dead.append(f"{section}.{field}")
    assert not dead, f"{controller}: free gains that change nothing: {dead}"


def test_bhosm_with_the_command_filter_tunes_its_compensating_decay():
    scn = _short().with_updates(controller={"gains": {"command_filter": True}})
    assert ("gains", "cf_gain_radps") in free_gains(scn, "bhosm")
    assert ("gains", "cf_gain_radps") not in free_gains(_short(), "bhosm")
    assert ("gains", "cf_gain_radps") not in free_gains(scn, "flc")  # FLC's decay is its H4


@pytest.mark.parametrize("controller", ["bhosm", "flc", "adrc"])
def test_sideslip_pointing_switched_on_tunes_its_weight_and_the_weight_changes_the_run(controller):
    """The paper's beta_k* is 0 (weight 0, not tuned); switched on, its weight is one more free
    gain of each controller that flies the cascade's attitude commands, and a live one."""
    assert ("gains", "sideslip_pointing") not in free_gains(_short(), controller)
    scn = _short().with_updates(controller={"kind": controller, "gains": {"sideslip_pointing": 0.3}})
    assert ("gains", "sideslip_pointing") in free_gains(scn, controller)
    assert _bounds(scn, "gains", "sideslip_pointing")[1:] == (0.0, 1.0)
    base = simulate(scn, controller).column("u_act")
    assert any(_moved_runs_change(scn, controller, "gains", "sideslip_pointing", [0.0, 1.0], base))


def test_bhosm_does_not_read_h4():
    """The converse: H4 is FLC's linear rate-loop gain; BHOSM's super-twisting rate law has
    none, so H4 is not among its free gains, and moving it leaves a BHOSM run bitwise alone."""
    scn = _short()
    assert ("gains", "H4") not in free_gains(scn, "bhosm")
    base = simulate(scn, "bhosm").column("u_act")
    assert not any(_moved_runs_change(scn, "bhosm", "gains", "H4", [1.0, 60.0], base))


def test_search_range_is_a_factor_four_each_way_within_the_field_bounds():
    scn = load_scenario("case1-light")
    g0, lo, hi = _bounds(scn, "gains", "H4")
    assert (lo, hi) == (pytest.approx(g0 / 4), pytest.approx(g0 * 4))
    # H <= 100 1/s is the field's bound: a start of 60 clips the top of the range there
    g0, lo, hi = _bounds(scn.with_updates(controller={"gains": {"H4": 60.0}}), "gains", "H4")
    assert lo == pytest.approx(15.0) and hi == 100.0


def test_objective_matches_its_definition():
    rows = [dict(diverged=False, status="completed", time_outside_R0_s=0.0, R_max_m=0.1,
                 tv_aileron=7.0, tv_elevator=0.0),
            dict(diverged=False, status="completed", time_outside_R0_s=2.0, R_max_m=0.5,
                 tv_aileron=0.0, tv_elevator=14.0),
            dict(diverged=True, status="diverged", time_outside_R0_s=40.0, R_max_m=math.inf,
                 tv_aileron=70.0, tv_elevator=0.0, divergence_time_s=60.0)]
    v = objective_value(rows, window_s=70.0, duration_s=100.0)
    S = 1 / 3
    median_rmax = 0.5  # 0.1, 0.5 and the diverged run's cap of 3 m
    rate = (7 / 70 + 14 / 70 + 70 / 70) / 3
    lost = (0 + 0 + 0.4) / 3  # the third run lost its last 40 of 100 s
    diverged = 1 / 3
    assert v["J"] == pytest.approx((1 - S) + 0.1 * median_rmax / 0.3 + 0.1 * rate + diverged + lost)
    assert v["success_rate"] == pytest.approx(S)


def test_the_activity_term_counts_the_surfaces_it_is_given():
    """The protocol's activity term is the aileron, the elevator and the rudder; a study that
    leaves the rudder out (the earlier objective) drops 0.1 of its mean total variation per
    second, and nothing else moves."""
    rows = [dict(diverged=False, status="completed", time_outside_R0_s=0.0, R_max_m=0.1,
                 tv_aileron=7.0, tv_elevator=7.0, tv_rudder=35.0),
            dict(diverged=False, status="completed", time_outside_R0_s=0.0, R_max_m=0.2,
                 tv_aileron=0.0, tv_elevator=0.0, tv_rudder=105.0)]
    all3 = objective_value(rows, window_s=70.0, duration_s=100.0)
    assert all3 == objective_value(rows, window_s=70.0, duration_s=100.0, activity=("aileron", "elevator", "rudder"))
    two = objective_value(rows, window_s=70.0, duration_s=100.0, activity=("aileron", "elevator"))
    rudder_rate = (35 / 70 + 105 / 70) / 2
    assert all3["J"] - two["J"] == pytest.approx(0.1 * rudder_rate)
    assert all3["mean_surface_rate_radps"] - two["mean_surface_rate_radps"] == pytest.approx(rudder_rate)
    assert all3["success_rate"] == two["success_rate"] == 1.0


@pytest.mark.parametrize("activity", [(), ("aileron", "flap"), ("rudder", "rudder"), "rudder"])
def test_the_activity_surfaces_are_checked_before_any_run(activity):
    with pytest.raises(ValueError, match=r"activity = .* must name distinct surfaces among aileron, elevator, "
                       "rudder"):
        tune(load_scenario("case1-light-real"), "flc", budget=1, progress=False, activity=activity)


@pytest.mark.parametrize("activity", [None, ("aileron", "elevator")])
def test_a_tunings_header_names_the_surfaces_it_counted(tmp_path, activity):
    kw = {} if activity is None else {"activity": activity}
    a = tune(_short(), "flc", budget=2, train_runs=1, workers=1, progress=False, out=tmp_path / "a.toml", **kw)
    names = activity or ("aileron", "elevator", "rudder")
    assert f"mean surface rate (rad/s; {' + '.join(names)})" in (tmp_path / "a.toml").read_text()
    assert a["activity"] == list(names)


def test_tuning_is_reproducible_and_writes_an_inheriting_scenario(tmp_path):
    scn = _short()
    a = tune(scn, "flc", budget=3, train_runs=2, workers=1, progress=False, out=tmp_path / "a.toml")
    b = tune(scn, "flc", budget=3, train_runs=2, workers=1, progress=False)
    assert a["trials"] == b["trials"] and a["params"] == b["params"]
    # the starting gains are the first trial, so the result is never worse than the start
    assert a["trials"][0] == a["start"]["J"] and a["objective"]["J"] <= a["start"]["J"]
    text = (tmp_path / "a.toml").read_text()
    assert 'base = "tune-short"' in text and "Budget 3 trials" in text
    # the judging command names the controller: a campaign's default pair would fly these gains in both
    assert "aardock campaign <this file> --controllers flc --seed N, N other than 1000" in text
    for key, v in a["params"].items():
        assert f"{key.split('.')[1]} = " in text
        assert v > 0


def _short_real():
    return load_scenario("case1-light-real").with_updates(
        name="tune-short-real", timing={"duration_s": 24.0, "metrics_start_s": 16.0, "track_start_s": 16.0})


def test_the_drogue_rate_source_is_a_choice_only_where_a_filter_estimates_the_drogue():
    """drogue_rate (the TD, the paper, or the navigation filter's drogue state) is free for the
    three controllers that fly eq 12 and eq 14, in the realistic world only (the paper's world
    has no navigation filter, and the option needs one); it is searched as its option's index."""
    real, paper = _short_real(), _short()
    for c in ("bhosm", "flc", "adrc"):
        assert ("gains", "drogue_rate") in free_gains(real, c)
        assert ("gains", "drogue_rate") not in free_gains(paper, c)
    assert ("gains", "drogue_rate") not in free_gains(real, "lqr")
    assert real.controller.gains.drogue_rate == "td"  # the paper's, as the starting value
    assert _bounds(real, "gains", "drogue_rate") == (0.0, 0.0, 1.0)
    nav = real.with_updates(controller={"gains": {"drogue_rate": "navigation"}})
    assert _bounds(nav, "gains", "drogue_rate") == (1.0, 0.0, 1.0)


def test_the_first_trial_is_the_start_whatever_option_it_has(monkeypatch):
    """Trial 0 flies the starting scenario exactly: a choice whose option has index 0 is enqueued
    as well (as a gain at 0 is not: a term switched off)."""
    import aardock.tuning as tuning

    seen = []
    monkeypatch.setattr(tuning, "_trial_value", lambda pool, base, c, params, *a: seen.append(params) or
                        {"J": 1.0, "success_rate": 0.0, "R_max_median_m": 1.0})
    td = _short_real()
    assert td.controller.gains.drogue_rate == "td"  # the option of index 0
    tune(td, "flc", budget=1, train_runs=1, workers=1, progress=False)
    start = {k: tuning._start_value(td, *k.split(".")) for k in seen[0]}
    assert seen[0]["gains.drogue_rate"] == "td" and seen[0] == start


def test_the_choices_are_the_fields_own_options():
    from typing import get_args

    from aardock.io.scenario import Gains
    from aardock.tuning import _CHOICES

    assert _CHOICES[("gains", "drogue_rate")] == get_args(Gains.model_fields["drogue_rate"].annotation)


@pytest.mark.parametrize("controller", ["bhosm", "flc", "adrc"])
def test_the_drogue_rate_source_changes_the_run(controller):
    # tracking from 2 s: the realistic base gains (the paper's) lose FLC within 9 s
    scn = _short_real().with_updates(controller={"kind": controller},
                                     timing={"duration_s": 6.0, "metrics_start_s": 2.0, "track_start_s": 2.0})
    base = simulate(scn, controller).column("u_act")
    assert _moved_runs_change(scn, controller, "gains", "drogue_rate", ["navigation"], base) == [True]


def test_a_tuned_choice_is_written_as_its_option(tmp_path):
    nav = _short_real().with_updates(controller={"gains": {"drogue_rate": "navigation"}})
    r = tune(nav, "flc", budget=3, train_runs=1, workers=1, progress=False, out=tmp_path / "c.toml")
    assert r["trial_params"][0]["gains.drogue_rate"] == "navigation"  # the start, as given (index 1)
    # both options are proposed (sampler seed 0), each as the option itself
    assert {p["gains.drogue_rate"] for p in r["trial_params"]} == {"td", "navigation"}
    import tomllib

    written = tomllib.loads((tmp_path / "c.toml").read_text())["controller"]
    assert written["gains"]["drogue_rate"] == r["params"]["gains.drogue_rate"]
    scn = nav.with_updates(controller=written)  # and it loads as a scenario's gains
    assert scn.controller.gains.drogue_rate == r["params"]["gains.drogue_rate"]


def test_held_out_campaign_seeds_are_disjoint_from_training():
    assert disjoint_seeds(1000, 200, 2026, 500)


@pytest.mark.parametrize("kw, msg", [
    (dict(budget=0), "budget = 0 must be an integer"),
    (dict(budget=2, train_runs=0), "train_runs = 0"),
    (dict(budget=2, out="x.txt"), "must name a .toml scenario file"),
    (dict(budget=2, validate_runs=-1), "validate_runs = -1"),
    (dict(budget=2, validate_runs=2, validate_top=0), "validate_top = 0"),
    (dict(budget=3, validate_runs=2, validate_top=10), "validate_top = 10 must be <= budget = 3"),
])
def test_bad_tuning_input_is_one_line(kw, msg):
    with pytest.raises(ValueError, match=msg):
        tune(_short(), "flc", progress=False, **kw)


@pytest.mark.skipif(not Path("/proc/self").is_dir(), reason="needs Linux's /proc (a folder no file can be made in)")
def test_an_unwritable_out_folder_is_refused_before_any_run():
    with pytest.raises(ValueError, match="cannot write into folder '/proc'"):
        tune(_short(), "flc", budget=2, train_runs=1, workers=1, progress=False, out="/proc/aardock-x.toml")


def test_the_out_files_folder_is_made_as_run_makes_its_out(tmp_path):
    out = tmp_path / "new" / "deeper" / "t.toml"
    tune(_short(), "flc", budget=1, train_runs=1, workers=1, progress=False, out=out)
    assert out.is_file()


def test_unknown_controller_is_named():
    with pytest.raises(ValueError, match="unknown controller 'nope'"):
        tune(_short(), "nope", budget=2, progress=False)


def test_also_train_on_pools_the_runs_of_both_scenarios(tmp_path):
    """Each trial's J over (A + B) equals objective_value of both scenarios flown with that
    trial's gains (trial 1: gains CMA-ES proposed, not the scenarios' own), computed here with the
    campaign's batch runner on scenarios built by hand."""
    from aardock.campaign import Dispersions, run_batch, settled_hose
    from aardock.tuning import _updates

    a, b = _short(), _short().with_updates(name="tune-short-calm", flows={"turbulence": "none"})
    r = tune(a, "flc", budget=2, train_runs=2, workers=1, progress=False, also_train_on=[b],
             out=tmp_path / "t.toml")
    window = a.timing.duration_s - a.timing.metrics_start_s
    for trial in (0, 1):
        rows = []
        for scn in (a, b):
            scn = scn.with_updates(controller={"kind": "flc", **_updates(r["trial_params"][trial])})
            rows += run_batch(scn.model_dump_json(), Dispersions().model_dump_json(), 1000,
                              [(0, "flc"), (1, "flc")], settled_hose(scn))
        J = objective_value(rows, window, duration_s=a.timing.duration_s)["J"]
        assert r["trials"][trial] == pytest.approx(J, rel=1e-12), trial
    assert r["trial_params"][1] != r["trial_params"][0]
    assert "flown in tune-short and in tune-short-calm" in (tmp_path / "t.toml").read_text()


@pytest.mark.parametrize("also, msg", [
    (["case1-light-real"], "--also-train-on 'case1-light-real': its world is 'realistic'"),
    (["nosuch"], "--also-train-on 'nosuch': unknown scenario 'nosuch'"),
    (["case1-light-mil", " "], "--also-train-on: an empty scenario name"),
    (["case1-light"], "--also-train-on 'case1-light': named twice or the tuned scenario itself"),
])
def test_also_train_on_is_checked_before_any_run(also, msg):
    with pytest.raises(ValueError, match=msg.replace("(", r"\(")):
        tune(load_scenario("case1-light"), "flc", budget=1, progress=False, also_train_on=also)


def test_also_train_on_must_share_the_timing():
    with pytest.raises(ValueError, match="--also-train-on 'tune-short': its timing differs"):
        tune(load_scenario("case1-light"), "flc", budget=1, progress=False, also_train_on=_short())


def test_the_calm_term_adds_the_calm_runs_peak_to_peak_of_each_surface():
    """J with calm-air runs is J without them plus 0.025 per 0.5 deg of their mean peak to peak,
    summed over the counted surfaces; a calm run that diverged, failed or has no finite figure
    counts each surface's whole travel."""
    row = dict(diverged=False, status="completed", time_outside_R0_s=0.0, R_max_m=0.1, tv_aileron=0.0,
               tv_elevator=0.0, tv_rudder=0.0)
    plain = objective_value([row], window_s=70.0, duration_s=100.0)
    calm = [dict(diverged=False, status="completed", aileron_pp_deg=2.0, elevator_pp_deg=0.5, rudder_pp_deg=6.0),
            dict(diverged=True, status="diverged", aileron_pp_deg=1.0, elevator_pp_deg=1.0, rudder_pp_deg=1.0),
            dict(diverged=False, status="failed", aileron_pp_deg=math.nan, elevator_pp_deg=math.nan,
                 rudder_pp_deg=math.nan),
            dict(diverged=False, status="completed", aileron_pp_deg=math.inf, elevator_pp_deg=0.5,
                 rudder_pp_deg=6.0)]
    travel = {"aileron": math.radians(40.0), "elevator": math.radians(50.0), "rudder": math.radians(60.0)}
    v = objective_value([row], window_s=70.0, duration_s=100.0, calm_rows=calm, travel_rad=travel)
    each = {"aileron": (2.0 + 40.0 + 40.0 + 40.0) / 4, "elevator": (0.5 + 50.0 + 50.0 + 0.5) / 4,
            "rudder": (6.0 + 60.0 + 60.0 + 6.0) / 4}
    for name, pp in each.items():
        assert v[f"calm_{name}_pp_rad"] == pytest.approx(math.radians(pp)), name
    total = math.radians(sum(each.values()))
    assert v["calm_pp_rad"] == pytest.approx(total)
    assert v["J"] - plain["J"] == pytest.approx(0.025 * total / math.radians(0.5))
    assert "calm_pp_rad" not in plain
    one = objective_value([row], window_s=70.0, duration_s=100.0, calm_rows=calm[:1], travel_rad=travel)
    assert one["J"] - plain["J"] == pytest.approx(0.025 * 17.0)  # 8.5 deg = 17 targets of 0.5 deg
    ail = objective_value([row], window_s=70.0, duration_s=100.0, calm_rows=calm[:1], travel_rad=travel,
                          activity=("aileron",))
    assert ail["J"] - objective_value([row], window_s=70.0, duration_s=100.0, activity=("aileron",))["J"] == \
        pytest.approx(0.025 * 4.0)  # the aileron alone: 2 deg = four targets
    assert "calm_rudder_pp_rad" not in ail
    heavy = objective_value([row], window_s=70.0, duration_s=100.0, calm_rows=calm[:1], travel_rad=travel,
                            calm_weight=1.0)  # a study's weight (scripts/calm_tradeoff.py)
    assert heavy["J"] - plain["J"] == pytest.approx(1.0 * 17.0)
    with pytest.raises(ValueError, match="no calm-air runs"):
        objective_value([row], window_s=70.0, calm_rows=[])
    with pytest.raises(ValueError, match=r"need each counted surface's travel \(travel_rad: aileron, elevator, "
                       r"rudder\)"):
        objective_value([row], window_s=70.0, calm_rows=calm)


def test_tuning_with_a_calm_scenario_flies_its_runs_in_every_trial(tmp_path):
    """Each trial's J is that of its training runs plus the calm term of the calm scenario's runs
    0..calm_runs-1 flown with the trial's gains, recomputed here with the campaign's batch runner;
    the file's header states the term."""
    from aardock.campaign import Dispersions, run_batch, settled_hose
    from aardock.tuning import _updates, surface_travel_rad

    # the realistic world: its sensor noise differs from run to run and seed to seed, so a wrong
    # run index or seed of the calm runs changes J
    a = _short_real()
    calm = a.with_updates(name="tune-short-calm", flows={"turbulence": "none"})
    r = tune(a, "flc", budget=2, train_runs=1, workers=1, progress=False, calm_on=calm, calm_runs=2,
             validate_runs=1, validate_top=2, out=tmp_path / "t.toml")
    window = a.timing.duration_s - a.timing.metrics_start_s
    d = Dispersions().model_dump_json()

    def value(trial, seed):
        g = {"kind": "flc", **_updates(r["trial_params"][trial])}
        sa, sc = a.with_updates(controller=g), calm.with_updates(controller=g)
        rows = run_batch(sa.model_dump_json(), d, seed, [(0, "flc")], settled_hose(sa))
        calm_rows = run_batch(sc.model_dump_json(), d, seed, [(0, "flc"), (1, "flc")], settled_hose(sc))
        assert calm_rows[0]["aileron_pp_deg"] != calm_rows[1]["aileron_pp_deg"]
        return objective_value(rows, window, duration_s=a.timing.duration_s, calm_rows=calm_rows,
                               travel_rad=surface_travel_rad(calm))

    for trial in (0, 1):
        v = value(trial, 1000)
        assert r["trials"][trial] == pytest.approx(v["J"], rel=1e-12), trial
        assert v["calm_aileron_pp_rad"] > 0.0 and v["calm_rudder_pp_rad"] > 0.0
    # the validation runs fly the calm runs of the validation seed too
    for c in r["validation"]["candidates"]:
        assert c["validation_J"] == pytest.approx(value(c["trial"], 1001)["J"], rel=1e-12)
    assert r["calm_on"] == "tune-short-calm" and r["calm_runs"] == 2
    text = (tmp_path / "t.toml").read_text()
    assert ("+ 0.025 mean calm-air peak to peak (summed over those surfaces) / 0.5 deg (runs 0..1 in "
            "tune-short-calm") in text
    assert "calm p-p aileron" in text and " + rudder " in text
    assert surface_travel_rad(load_scenario("still-air-real"))["aileron"] == pytest.approx(math.radians(43.0))


@pytest.mark.parametrize("calm, runs, msg", [
    ("case1-light-real", 1, "--calm-on 'case1-light-real': its flows.turbulence is 'light'"),
    ("still-air-real", 1, "--calm-on 'still-air-real': its world is 'realistic'"),
    ("nosuch", 1, "--calm-on 'nosuch': unknown scenario 'nosuch'"),
    (" ", 1, "--calm-on: an empty scenario name"),
    ("still-air-real", 0, r"calm_runs = 0 must be an integer in \[1, 200\]"),
    (None, 3, "calm_runs = 3 needs a calm-air scenario"),
])
def test_the_calm_scenario_is_checked_before_any_run(calm, runs, msg):
    with pytest.raises(ValueError, match=msg):
        tune(load_scenario("case1-light"), "flc", budget=1, progress=False, calm_on=calm, calm_runs=runs)


@pytest.mark.parametrize("weight, calm, msg", [
    (0.0, "still-air-real", r"calm_weight = 0.0 must be a number in \(0, 100\]"),
    (True, "still-air-real", r"calm_weight = True must be a number"),
    (101.0, "still-air-real", r"calm_weight = 101.0 must be a number"),
    (1.0, None, "calm_weight = 1.0 needs a calm-air scenario"),
])
def test_the_calm_weight_is_checked_before_any_run(weight, calm, msg):
    with pytest.raises(ValueError, match=msg):
        tune(load_scenario("case1-light-real"), "flc", budget=1, progress=False, calm_on=calm, calm_weight=weight)


def test_a_training_scenario_that_flies_the_tuned_one_again_is_refused():
    """With the tuned scenario's controller section, a tuned file of the same scenario flies its
    very runs (only the name differs): counted twice, so refused before any run."""
    with pytest.raises(ValueError, match="--also-train-on 'case2-moderate-real-lqr-tuned': with the tuned "
                                         "scenario's controller section it flies exactly the tuned scenario"):
        tune(load_scenario("case2-moderate-real"), "flc", budget=1, progress=False,
             also_train_on=["case2-moderate-real-lqr-tuned"])
    a = _short()
    with pytest.raises(ValueError, match="--also-train-on 'b2': .* flies exactly the tuned scenario or another"):
        tune(a, "flc", budget=1, progress=False,
             also_train_on=[a.with_updates(name="b1", flows={"seed": 5}), a.with_updates(name="b2", flows={"seed": 5})])


@pytest.mark.parametrize("section, updates", [
    ("navigation", {"navigation": {"filter": "none", "velocity_crossover_radps": 0.0}}),
    ("sensors", {"sensors": {"model": "ideal"}}),
    ("actuators", {"actuators": {"model": "ideal"}}),
])
def test_a_calm_scenario_must_fly_the_tuned_scenarios_sensors_servos_and_filter(section, updates):
    """A trial's drogue_rate = "navigation" needs the tuned scenario's filter (it failed mid-tuning
    before this check), and the calm figure means the tuned world's sensors and servos."""
    calm = load_scenario("still-air-real").with_updates(name="c", **updates)
    with pytest.raises(ValueError, match=f"--calm-on 'c': its {section} differs from that of the tuned scenario"):
        tune(load_scenario("case2-moderate-real"), "flc", budget=1, progress=False, calm_on=calm)


def test_training_and_calm_scenarios_fly_the_tuned_scenarios_controller_section():
    """An --also-train-on or --calm-on scenario with other gains flies the tuned scenario's
    controller section (the gains written out are the gains that flew): trial 0's J is the same
    as with scenarios that carry the tuned scenario's section themselves."""
    from aardock.tuning import check_calm_scenario

    a = _short()
    other = {"gains": {"H1": 0.5, "observer_bw": 7.0}}
    b = a.with_updates(name="b", flows={"seed": 5}, controller=other)
    calm = a.with_updates(name="c", flows={"turbulence": "none"}, controller=other)
    assert check_calm_scenario(a, calm, 1).controller == a.controller
    r1 = tune(a, "flc", budget=1, train_runs=1, workers=1, progress=False, also_train_on=[b], calm_on=calm)
    b0, calm0 = b.with_updates(controller=a.controller), calm.with_updates(controller=a.controller)
    assert b0.controller == a.controller != b.controller
    r0 = tune(a, "flc", budget=1, train_runs=1, workers=1, progress=False, also_train_on=[b0], calm_on=calm0)
    assert r1["trials"] == r0["trials"]


def test_an_implicit_bhosm_has_no_boundary_layer_to_tune():
    scn = load_scenario("case1-light").with_updates(controller={"gains": {"st_discretization": "implicit"}})
    assert ("gains", "st_boundary_radps") not in free_gains(scn, "bhosm")
    assert ("gains", "st_L") in free_gains(scn, "bhosm")


def test_a_failed_run_is_charged_as_a_divergence_of_the_whole_run():
    ok = dict(diverged=False, status="completed", time_outside_R0_s=0.0, R_max_m=0.1, tv_aileron=0.0,
              tv_elevator=0.0)
    failed = dict(diverged=False, status="failed", time_outside_R0_s=math.nan, R_max_m=math.nan,
                  tv_aileron=math.nan, tv_elevator=math.nan)
    v = objective_value([ok, failed], window_s=70.0, duration_s=100.0)
    assert v["diverged_fraction"] == 0.5 and v["lost_fraction"] == 0.5
    assert v["J"] == pytest.approx(0.5 + 0.1 * (0.1 + 3.0) / 2 / 0.3 + 0.5 + 0.5)


def test_adrc_tunes_its_loop_bandwidths_not_only_the_observer_ratio():
    """ADRC's w_c fields default to None (each loop's H gain): its free gains are the five w_c,
    started from those H gains, and wo_ratio; a w_c a scenario sets starts from its own value."""
    scn = load_scenario("case1-light")
    g = scn.controller.gains
    keys = free_gains(scn, "adrc")
    assert [f for _, f in keys] == ["wc_vk", "wc1", "wc2", "wc3", "wc4", "wo_ratio", "ref_order",
                                       "drogue_rate_weight", "probe_arm_tau_s"]
    assert _bounds(scn, "adrc", "wc4")[0] == g.H4 and _bounds(scn, "adrc", "wc_vk")[0] == g.H_vk
    assert _bounds(scn.with_updates(controller={"adrc": {"wc2": 3.0}}), "adrc", "wc2")[0] == 3.0


def test_a_combination_the_section_rejects_is_pruned_unflown_and_never_best(monkeypatch):
    """wc4 = 100 rad/s with wo_ratio 16 puts ADRC's rate-loop observer at 1600 rad/s, beyond its
    300 rad/s bound although each gain is within its range: ``_rejected`` names the bound, and
    in a study such a trial is pruned without a run and never becomes the best."""
    import optuna

    import aardock.tuning as tuning

    base = _short()
    why = tuning._rejected(base, "adrc", {"adrc.wc4": 100.0, "adrc.wo_ratio": 16.0})
    assert why is not None and "observer bound" in why
    assert tuning._rejected(base, "adrc", {"adrc.wc4": 8.0, "adrc.wo_ratio": 4.0}) is None
    # a study where the sampler proposes the rejected combination: one pruned trial, not flown
    flown = []
    real = tuning._evaluate
    monkeypatch.setattr(tuning, "_evaluate", lambda *a: flown.append(a[3]) or real(*a))
    fixed = {"adrc.wc4": 100.0, "adrc.wo_ratio": 16.0}

    class Proposer(optuna.samplers.RandomSampler):  # proposes the rejected combination at trial 1
        def sample_independent(self, study, trial, name, dist):
            if trial.number == 1 and name in fixed:
                return fixed[name]
            return super().sample_independent(study, trial, name, dist)

    monkeypatch.setattr(optuna.samplers, "CmaEsSampler", lambda **kw: Proposer(seed=0))
    r = tune(base, "adrc", budget=2, train_runs=1, workers=1, progress=False)
    assert r["trials"][1] == math.inf and r["trial_params"][1]["adrc.wc4"] == 100.0
    assert len(flown) == 1 and flown[0]["adrc.wc4"] != 100.0  # only the start was flown
    assert math.isfinite(r["objective"]["J"])


def test_the_shipped_trial_is_chosen_on_validation_runs_among_the_best_training_trials():
    """Step 5 of the protocol on a known table: the candidates are the `top` flown trials with
    the lowest training J (a pruned trial never is one), the shipped one has the lowest
    validation J, a tie goes to the lower training J."""
    from aardock.tuning import choose_on_validation

    parts = {0: {"J": 1.0}, 1: {"J": 0.5}, 2: {"J": math.inf, "rejected": "x"}, 3: {"J": 0.6}, 4: {"J": 0.7},
             5: {"J": 0.55}}
    params = {n: {"gains.H1": float(n)} for n in parts}
    val = {0: 0.1, 1: 0.9, 3: 0.4, 4: 0.3, 5: 0.4}
    flown = []

    def value_of(p):
        n = int(p["gains.H1"])
        flown.append(n)
        return {"J": val[n], "success_rate": 0.0}

    chosen, cands = choose_on_validation(parts, params, 3, value_of)
    assert flown == [1, 5, 3]          # the three best on training, best first; 2 was pruned
    assert chosen == 5                 # 0.4 ties with trial 3; trial 5 has the lower training J
    assert [c["validation_J"] for c in cands] == [0.9, 0.4, 0.4]
    chosen, _ = choose_on_validation(parts, params, 4, value_of)
    assert chosen == 4                 # with four candidates trial 4's validation J 0.3 wins
    chosen, _ = choose_on_validation(parts, params, 10, value_of)
    assert chosen == 0                 # every flown trial a candidate: the start's 0.1 wins
    with pytest.raises(ValueError, match="no trial was flown"):
        choose_on_validation({0: {"J": math.inf}}, {0: {}}, 3, value_of)


def test_tuning_with_validation_ships_the_chosen_trial_and_says_so(tmp_path, monkeypatch):
    """End to end, with the validation J made to disagree with the training J (validation J =
    minus training J): the shipped gains, objective and file are the validation choice, which is
    not the best training trial."""
    from aardock import tuning

    real = tuning._trial_value
    seeds = []

    def disagreeing(pool, base, controller, params, training, seed, runs, workers, calm=None,
                    activity=tuning.ACTIVITY):
        seeds.append((seed, runs))
        v = real(pool, base, controller, params, training, seed if seed == 1000 else 1000, runs, workers, calm,
                 activity)
        return v if seed == 1000 else dict(v, J=-v["J"])

    monkeypatch.setattr(tuning, "_trial_value", disagreeing)
    scn = _short()
    r = tune(scn, "flc", budget=4, train_runs=2, workers=1, progress=False, validate_runs=2, validate_top=3,
             out=tmp_path / "v.toml")
    v = r["validation"]
    assert v["seed"] == 1001 and v["runs"] == 2 and len(v["candidates"]) == 3
    assert seeds.count((1001, 2)) == 3 and seeds.count((1000, 2)) == 4
    train_best = min(range(len(r["trials"])), key=lambda n: (r["trials"][n], n))
    worst_cand = max(v["candidates"], key=lambda c: c["train_J"])
    assert v["chosen"] == worst_cand["trial"] != train_best
    assert r["params"] == r["trial_params"][v["chosen"]]
    assert r["objective"]["J"] == r["trials"][v["chosen"]] == worst_cand["train_J"]
    text = (tmp_path / "v.toml").read_text()
    for key, val in r["params"].items():
        if isinstance(val, float):
            assert f"{key.split('.')[1]} = {float(f'{val:.6g}')}" in text
    assert "Chosen among the 3 best trials by J on validation runs 0..1 of campaign seed 1001" in text
    # validation seeds are disjoint from the training and the held-out (2026) seeds
    assert disjoint_seeds(1001, 200, 2026, 500) and disjoint_seeds(1000, 200, 1001, 200)



def test_a_tuning_key_names_the_free_gains():
    """A kept tuning (scripts/tune_all.py, scripts/limits_retuned.py) is reused only while its key
    is the same: the package version, the scenarios as dumped and the free gains, so a change of
    the free gains of the same scenario tunes again."""
    from aardock import __version__
    from aardock.tuning import tuning_key

    real = _short_real()
    key = tuning_key([real, "case1-light-real"], "bhosm")
    assert key["version"] == __version__
    assert key["scenarios"] == [real.model_dump_json(), load_scenario("case1-light-real").model_dump_json()]
    assert key["free_gains"] == [f"{a}.{b}" for a, b in free_gains(real, "bhosm")]
    # the command filter adds a free gain (its compensating decay) and so changes the key
    cf = real.with_updates(controller={"gains": {"command_filter": True}})
    assert "gains.cf_gain_radps" in tuning_key([cf], "bhosm")["free_gains"]
    assert tuning_key([real], "flc") != tuning_key([real], "bhosm")
