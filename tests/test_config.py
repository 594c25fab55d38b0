"""Scenario configuration: deep updates, inheritance (base/reset), to_toml round trip, frozen flows,
per-coefficient aerodynamic dispersion."""

import json
from pathlib import Path

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from aardock.io.datafiles import read_data
from aardock.io.scenario import Dispersion, Gains, Scenario, load_scenario, scenario_names, validate_scenario
from aardock.receiver.aircraft import AERO_NAMES, aircraft_params, load_aircraft, truth_aircraft_params

DUMPS = Path(__file__).parent / "data" / "scenario_dumps.json"


# ---- with_updates merges at every depth ------------------------------------------------------

def test_with_updates_keeps_the_other_nested_fields():
    scn = load_scenario("case1-light")
    assert scn.controller.gains.r1 == 20.0  # a tuned gain that is not the default
    new = scn.with_updates(controller={"gains": {"H3": 5}})
    assert new.controller.gains.H3 == 5.0
    old_g, new_g = scn.controller.gains.model_dump(), new.controller.gains.model_dump()
    assert {k: v for k, v in new_g.items() if k != "H3"} == {k: v for k, v in old_g.items() if k != "H3"}
    assert new.controller.kind == scn.controller.kind
    assert scn.controller.gains.H3 == 4.0  # the original is unchanged


def test_with_updates_replaces_lists_and_model_instances_whole():
    scn = load_scenario("case1-light")
    new = scn.with_updates(controller={"gains": {"observer_bw": [1.0, 2.0, 3.0, 4.0, 5.0]}})
    assert new.controller.gains.observer_bw == (1.0, 2.0, 3.0, 4.0, 5.0)
    assert scn.with_updates(controller={"gains": Gains()}).controller.gains == Gains()


def test_with_updates_unknown_section_or_key_is_named():
    scn = load_scenario("case1-light")
    with pytest.raises(ValueError, match="unknown scenario section 'wings'"):
        scn.with_updates(wings={"span": 3})
    with pytest.raises(ValueError, match=r"controller\.gains\.H9: unknown key"):
        scn.with_updates(controller={"gains": {"H9": 1.0}})
    with pytest.raises(ValueError, match=r"flows\.turbulense: unknown key"):
        scn.with_updates(flows={"turbulense": "light"})


# ---- inheritance -----------------------------------------------------------------------------

def _restricted(got, recorded, defaults, where=""):
    """got limited to the keys of recorded; every key recorded lacks (a field added since) must
    hold its default value."""
    if not isinstance(recorded, dict):
        return got
    out = {}
    for k, v in got.items():
        if k in recorded:
            out[k] = _restricted(v, recorded[k], defaults.get(k, {}) if isinstance(defaults, dict) else {},
                                 f"{where}.{k}")
        else:
            assert v == defaults[k], f"new field {where}.{k} = {v!r} is not its default {defaults[k]!r}"
    return out


def test_shipped_scenarios_resolve_to_their_recorded_dumps():
    """The variants were rewritten as base = ... files: not one value may have changed. Fields
    added to the schema since the dumps were recorded must hold their defaults (the paper's
    world) in every recorded scenario; scenarios added since are not in the record."""
    from aardock.io.scenario import Scenario

    expected = json.loads(DUMPS.read_text())
    assert set(expected) <= set(scenario_names())
    defaults = Scenario().model_dump(mode="json")
    for n in expected:
        got = _restricted(load_scenario(n).model_dump(mode="json"), expected[n], defaults, n)
        # the strings tell 1 from 1.0 apart as well
        assert json.dumps(got, sort_keys=True) == json.dumps(expected[n], sort_keys=True), n


@pytest.mark.parametrize("n", ["case1-light-mil", "case1-light-paper-gains", "case2-moderate-mil",
                               "case2-moderate-paper-gains"])
def test_variants_are_short_base_files(n):
    raw = read_data("scenarios", n)
    assert raw["base"] in scenario_names() and "timing" not in raw and "hose" not in raw
    assert "base" not in Scenario.model_fields and "reset" not in Scenario.model_fields


def test_paper_gains_variants_have_the_table_1_gains():
    assert load_scenario("case1-light").controller.gains != Gains()
    assert load_scenario("case1-light-paper-gains").controller.gains == Gains()
    assert load_scenario("case2-moderate-paper-gains").controller.gains == Gains()
    assert load_scenario("case1-light-mil").flows.turbulence_sigma_mps is None


def _w(path: Path, text: str) -> Path:
    path.parent.mkdir(parents=True, exist_ok=True)
    path.write_text(text)
    return path


def test_base_by_name_merges_deep_and_takes_name_and_description_from_the_file(tmp_path):
    p = _w(tmp_path / "a.toml", 'base = "case1-light"\nname = "mine"\n[controller.gains]\nH3 = 5.0\n')
    scn = load_scenario(str(p))
    ref = load_scenario("case1-light")
    assert scn.name == "mine" and scn.description == ""  # not inherited
    assert scn.controller.gains.H3 == 5.0 and scn.controller.gains.r1 == ref.controller.gains.r1
    assert scn.with_updates(name=ref.name, description=ref.description,
                            controller={"gains": {"H3": 4.0}}) == ref


def test_relative_base_path_is_taken_from_the_inheriting_files_folder(tmp_path, monkeypatch):
    _w(tmp_path / "lib" / "root.toml", '[flows]\nseed = 11\nturbulence = "none"\n')
    _w(tmp_path / "lib" / "mid.toml", 'base = "root.toml"\n[flows]\nseed = 12\n')
    leaf = _w(tmp_path / "cases" / "leaf.toml", 'base = "../lib/mid.toml"\nname = "leaf"\n[hose]\nn_links = 10\n')
    monkeypatch.chdir(tmp_path / "cases")  # the working directory plays no part
    scn = load_scenario(str(leaf))
    assert (scn.flows.seed, scn.flows.turbulence, scn.hose.n_links, scn.name) == (12, "none", 10, "leaf")


def test_reset_restores_defaults_and_the_file_can_set_them_again(tmp_path):
    p = _w(tmp_path / "r.toml", 'base = "case1-light"\nreset = ["controller.gains", "flows.turbulence_sigma_mps"]\n'
           '[controller.gains]\nH1 = 2.0\n')
    scn = load_scenario(str(p))
    assert scn.controller.gains == Gains(H1=2.0)
    assert scn.flows.turbulence_sigma_mps is None and scn.flows.seed == 1


@pytest.mark.parametrize("reset, match", [
    ('["flows.turbulense"]', "unknown key 'flows.turbulense'"),
    ('["flows.seed.x"]', "flows.seed is not a table"),
    ('"flows.seed"', "reset must be a list"),
])
def test_bad_reset_entries_are_named(tmp_path, reset, match):
    p = _w(tmp_path / "r.toml", f'base = "case1-light"\nreset = {reset}\n')
    with pytest.raises(ValueError, match=match):
        load_scenario(str(p))


def test_inheritance_cycle_is_a_one_line_error_naming_the_chain(tmp_path):
    a = _w(tmp_path / "a.toml", 'base = "b.toml"\n')
    _w(tmp_path / "b.toml", 'base = "c.toml"\n')
    _w(tmp_path / "c.toml", 'base = "a.toml"\n')
    with pytest.raises(ValueError) as info:
        load_scenario(str(a))
    msg = str(info.value)
    assert "\n" not in msg
    assert "cycle" in msg and "a.toml -> b.toml -> c.toml -> a.toml" in msg
    _w(tmp_path / "self.toml", 'base = "self.toml"\n')
    with pytest.raises(ValueError, match="cycle"):
        load_scenario(str(tmp_path / "self.toml"))


def test_missing_or_invalid_base_is_a_clear_error(tmp_path):
    p = _w(tmp_path / "a.toml", 'base = "nothere.toml"\n')
    with pytest.raises(ValueError, match="nothere.toml.*does not exist"):
        load_scenario(str(p))
    p = _w(tmp_path / "b.toml", 'base = "case7"\n')
    with pytest.raises(ValueError, match="unknown scenario 'case7'"):
        load_scenario(str(p))
    (tmp_path / "dir.toml").mkdir()
    with pytest.raises(ValueError, match="dir.toml is a folder, not a file"):
        load_scenario(str(tmp_path / "dir.toml"))
    _w(tmp_path / "bad.toml", '[flows]\nturbulense = "light"\n')
    p = _w(tmp_path / "c.toml", 'base = "bad.toml"\n')
    with pytest.raises(ValueError, match=r"(?s)base of .*flows\.turbulense: unknown key"):
        load_scenario(str(p))


# ---- to_toml ---------------------------------------------------------------------------------

@pytest.mark.parametrize("n", scenario_names())
def test_to_toml_round_trips_every_shipped_scenario(n, tmp_path):
    scn = load_scenario(n)
    text = scn.to_toml()
    assert "base" not in text.split("\n[", 1)[0]  # self-contained
    p = tmp_path / f"{n}.toml"
    p.write_text(text)
    assert load_scenario(str(p)) == scn


_text = st.text(st.characters(blacklist_categories=("Cs",)), max_size=30)
_name = st.from_regex(r"\A[A-Za-z0-9][A-Za-z0-9._-]{0,40}\Z")  # names become file names


@settings(max_examples=40, deadline=None, suppress_health_check=[HealthCheck.function_scoped_fixture])
@given(name=_name, description=_text, seed=st.integers(0, 2**40),
       sigma=st.none() | st.floats(0, 30), H3=st.floats(0, 100), n_links=st.integers(2, 400),
       bw=st.floats(0, 100) | st.tuples(*[st.floats(0, 100)] * 5),
       mass=st.none() | st.floats(1e4, 4.5e5), coef=st.dictionaries(st.sampled_from(AERO_NAMES),
                                                                  st.floats(0.31, 2.99), max_size=3))
def test_to_toml_round_trips_updated_scenarios(tmp_path, name, description, seed, sigma, H3, n_links, bw,
                                               mass, coef):
    scn = load_scenario("case2-moderate").with_updates(
        name=name, description=description, flows={"seed": seed, "turbulence_sigma_mps": sigma},
        controller={"gains": {"H3": H3, "observer_bw": bw}}, hose={"n_links": n_links},
        tanker={"mass_kg": mass}, dispersion={"aero_coefficient_scale": coef})
    p = tmp_path / "s.toml"
    p.write_text(scn.to_toml(), encoding="utf-8")
    assert load_scenario(str(p)) == scn


# ---- flows.frozen ----------------------------------------------------------------------------

def test_unfrozen_turbulence_is_rejected_with_one_line():
    assert validate_scenario({"flows": {"frozen": True}}).flows.frozen
    with pytest.raises(ValueError) as info:
        validate_scenario({"flows": {"frozen": False}})
    lines = str(info.value).splitlines()
    assert len(lines) == 2  # "scenario is invalid:" + the one line of the key
    assert lines[1].startswith("  flows.frozen: ")
    assert "only frozen-field turbulence (Taylor's hypothesis" in lines[1] and "Value error" not in lines[1]


@pytest.mark.parametrize("raw, line", [
    ({"timing": {"hose_substeps": 0}}, "  timing.hose_substeps: must be >= 1 and <= 100, got 0"),
    ({"timing": {"hose_substeps": 101}}, "  timing.hose_substeps: must be >= 1 and <= 100, got 101"),
    ({"hose": {"n_links": 1}}, "  hose.n_links: must be >= 2 and <= 400, got 1"),
    ({"flows": {"turbulence_sigma_mps": -1.0}}, "  flows.turbulence_sigma_mps: must be >= 0 and <= 30, got -1.0"),
    ({"controller": {"gains": {"H1": -3.0}}}, "  controller.gains.H1: must be >= 0 and <= 100, got -3.0"),
    ({"flows": {"turbulence_sigma_mps": float("nan")}},
     "  flows.turbulence_sigma_mps: Input should be a finite number; allowed >= 0 and <= 30"),
    ({"timing": {"hose_substeps": 1.5}},
     "  timing.hose_substeps: Input should be a valid integer; allowed >= 1 and <= 100"),
    ({"timing": {"wake_every_steps": 0}}, "  timing.wake_every_steps: must be >= 1 and <= 50, got 0"),
    ({"timing": {"wake_every_steps": 51}}, "  timing.wake_every_steps: must be >= 1 and <= 50, got 51"),
    ({"timing": {"wake_every_steps": "3"}},
     "  timing.wake_every_steps: Input should be a valid integer; allowed >= 1 and <= 50"),
])
def test_an_out_of_range_value_is_named_with_its_whole_allowed_range(raw, line):
    """pydantic names only the bound an input crossed; the error gives both, from the field."""
    with pytest.raises(ValueError) as info:
        validate_scenario(raw)
    assert str(info.value).splitlines()[1:] == [line]


# ---- per-coefficient aerodynamic dispersion --------------------------------------------------

@pytest.fixture(scope="module")
def lj():
    return load_aircraft("learjet24")


def _as_sim_build_did(data, d):
    """The truth record exactly as sim.build computed it before truth_aircraft_params."""
    ac_true = aircraft_params(data, scale={"mass": d.mass_scale, "inertia": d.inertia_scale})
    if d.aero_scale != 1.0:
        for name in AERO_NAMES:
            ac_true[name] *= d.aero_scale
    return ac_true


def _values(rec) -> np.ndarray:
    """A record's fields as one flat float vector (field order)."""
    return np.concatenate([np.ravel(rec[n]) for n in rec.dtype.names])


@pytest.mark.parametrize("d", [Dispersion(), Dispersion(mass_scale=1.1, inertia_scale=0.9, aero_scale=1.07),
                               Dispersion(aero_scale=0.95)])
def test_truth_params_without_coefficient_scales_match_the_old_sim_build(lj, d):
    np.testing.assert_array_equal(_values(truth_aircraft_params(lj, d)), _values(_as_sim_build_did(lj, d)))


@pytest.mark.parametrize("aero_scale", [1.0, 1.07])
def test_scaling_the_lift_curve_slope_changes_exactly_that_entry(lj, aero_scale):
    assert "cLa" in AERO_NAMES
    ref = truth_aircraft_params(lj, Dispersion(mass_scale=1.1, aero_scale=aero_scale))
    got = truth_aircraft_params(lj, Dispersion(mass_scale=1.1, aero_scale=aero_scale,
                                               aero_coefficient_scale={"cLa": 0.85}))
    changed = [n for n in ref.dtype.names if np.any(got[n] != ref[n])]
    assert changed == ["cLa"]
    assert got.cLa == ref.cLa * 0.85
    assert got.cLa == pytest.approx(lj.aero.cLa * aero_scale * 0.85, rel=1e-15)


def test_unknown_or_out_of_range_coefficient_scale_is_rejected():
    with pytest.raises(ValueError, match=r"dispersion\.aero_coefficient_scale: unknown aerodynamic "
                                         r"coefficient 'cL_alpha'; allowed: cD0, .*cLa, .*cndr"):
        validate_scenario({"dispersion": {"aero_coefficient_scale": {"cL_alpha": 0.9}}})
    for bad in (0.3, 3.0, 0.1, float("nan")):
        with pytest.raises(ValueError, match="must be finite and in"):
            validate_scenario({"dispersion": {"aero_coefficient_scale": {"cLa": bad}}})
    scn = validate_scenario({"dispersion": {"aero_coefficient_scale": {"cLa": 0.85, "cma": 1.2}}})
    assert scn.dispersion.aero_coefficient_scale == {"cLa": 0.85, "cma": 1.2}


def test_scenarios_stay_hashable_with_coefficient_scales():
    a = validate_scenario({"dispersion": {"aero_coefficient_scale": {"cLa": 0.85, "cma": 1.2}}})
    b = validate_scenario({"dispersion": {"aero_coefficient_scale": {"cma": 1.2, "cLa": 0.85}}})
    assert a == b and hash(a) == hash(b) and len({a, b, Scenario()}) == 2


def test_controller_from_takes_another_scenarios_whole_controller_table(tmp_path):
    tuned = load_scenario("case2-moderate-real-lqr-tuned")
    p = _w(tmp_path / "dock.toml", 'base = "case1-light-dock-real"\n'
           'controller_from = "case2-moderate-real-lqr-tuned"\nname = "dock-lqr"\n')
    scn = load_scenario(str(p))
    assert scn.controller == tuned.controller
    base = load_scenario("case1-light-dock-real")
    assert scn.docking == base.docking and scn.flows == base.flows and scn.name == "dock-lqr"
    assert scn.controller != base.controller  # the base's own (paper-world) gains are gone
    # this file's own [controller] keys merge over the taken table
    q = _w(tmp_path / "dock2.toml", 'base = "case1-light-dock-real"\n'
           'controller_from = "case2-moderate-real-lqr-tuned"\n[controller.lqr]\nposition_m = 0.9\n')
    s2 = load_scenario(str(q))
    assert s2.controller.lqr.position_m == 0.9
    assert s2.controller.lqr.rate_dps == tuned.controller.lqr.rate_dps
    # without a base: the other scenario's controller, defaults elsewhere
    r = _w(tmp_path / "nobase.toml", 'controller_from = "case2-moderate-real-lqr-tuned"\nname = "x"\n'
           '[navigation]\nfilter = "kalman"\n')  # (its drogue rate comes from the filter)
    assert load_scenario(str(r)).controller == tuned.controller


@pytest.mark.parametrize("value, expected", [
    ('"nothere"', "controller_from = 'nothere'"),
    ("3", "controller_from must be a scenario name"),
    ('"loop.toml"', "cycle"),
])
def test_bad_controller_from_is_a_one_line_error_naming_it(tmp_path, value, expected):
    p = _w(tmp_path / "loop.toml", f'base = "case1-light"\ncontroller_from = {value}\n')
    with pytest.raises(ValueError) as info:
        load_scenario(str(p))
    msg = str(info.value)
    assert "\n" not in msg and expected in msg
