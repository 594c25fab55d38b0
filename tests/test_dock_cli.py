"""``aardock dock``, the docking outcome and ``aardock campaign --mode dock``.

Short still-air runs: tracking from 1 s, so the first closure starts at 4 s (stabilise 3 s) and
a centred approach reaches the coupling plane at about 7.6 s.
"""

from __future__ import annotations

import json
import math

import numpy as np
import pytest
import xarray as xr

from aardock.campaign import read_table, run_campaign, wilson_interval
from aardock.cli import ATP56_CLOSURE_MPS, MAX_DOCK_ATTEMPTS, main
from aardock.docking.outcome import RUN_OUTCOMES
from aardock.docking.spec import ATP56_MAX_CLOSURE_MPS, MAX_ATTEMPTS

SHORT = """base = "case1-light"
name = "{name}"
[timing]
duration_s = {duration}
track_start_s = 1.0
metrics_start_s = 1.0
[flows]
turbulence = "none"
"""
PNG = b"\x89PNG\r\n\x1a\n"


def _toml(folder, name, duration=14.0, docking=""):
    p = folder / f"{name}.toml"
    p.write_text(SHORT.format(name=name, duration=duration) + docking)
    return p


def _rc(argv) -> int:
    """main's exit code; an argument error exits through SystemExit (code 2)."""
    try:
        return main(argv)
    except SystemExit as exc:
        return int(exc.code)


def _dock(capsys, argv):
    rc = main(["dock", *argv, "--json"])
    cap = capsys.readouterr()
    return rc, (json.loads(cap.out) if rc in (0, 3) else None), cap.err


def _check_consistent(o):
    """The invariants every outcome keeps."""
    assert o["outcome"] in RUN_OUTCOMES
    att = o["attempts"]
    assert len(att) == o["attempts_used"] <= o["attempts_max"]
    assert (o["outcome"] == "captured") == any(a["outcome"] == "captured" for a in att) == o["captured"]
    for i, a in enumerate(att, 1):
        assert a["attempt"] == i
        assert {"outcome", "miss_m", "closure_mps", "t_contact_s", "angle_deg", "miss_y_m", "miss_z_m"} <= set(a)
        if a["outcome"] in ("captured", "rim", "missed"):
            # the radial vector is interpolated over the step: in the plane to about 1e-9 m
            assert math.hypot(a["miss_y_m"], a["miss_z_m"]) == pytest.approx(a["miss_m"], abs=1e-6)
            assert a["t_contact_s"] > a["t_start_s"]
            assert (a["miss_m"] <= o["capture_radius_m"]) == (a["outcome"] == "captured")
    if o["captured"]:
        first = next(a for a in att if a["outcome"] == "captured")
        assert o["capture_attempt"] == first["attempt"]
        assert o["t_capture_s"] == pytest.approx(first["t_contact_s"])
        assert o["time_to_capture_s"] == pytest.approx(o["t_capture_s"] - att[0]["t_start_s"])
        assert o["max_hose_slack_m"] is not None
    else:
        assert o["time_to_capture_s"] is None and o["max_hose_slack_m"] is None
    assert o["first_attempt_captured"] == (bool(att) and att[0]["outcome"] == "captured")


def test_dock_json_has_every_field_with_consistent_values(tmp_path, capsys):
    scn = _toml(tmp_path, "short-dock", docking="[docking]\nenabled = true\n")
    out = tmp_path / "out"
    rc, o, _ = _dock(capsys, [str(scn), "--controller", "bhosm", "--out", str(out)])
    assert rc == 0
    for key in ("outcome", "attempts", "time_to_capture_s", "peak_hose_tension_N", "max_hose_slack_m", "world",
                "scenario", "seed", "controller", "result_file", "figures", "docking_enabled"):
        assert key in o
    assert (o["scenario"], o["seed"], o["controller"], o["world"]) == ("short-dock", 1, "bhosm", "paper")
    assert o["docking_enabled"] == "by the scenario"
    _check_consistent(o)
    # a centred approach in still air: captured at the first attempt, at the commanded closing speed
    assert o["outcome"] == "captured" and o["attempts_used"] == 1
    a = o["attempts"][0]
    assert a["miss_m"] < 0.05 and 1.0 < a["closure_mps"] < 1.8 and 0 <= a["angle_deg"] < 10
    assert 2.0 < o["time_to_capture_s"] < 5.0  # 3.8 m at 1.5 m/s, the speed loop settling
    # the run file: the outcome in its attributes, and the peak tension and slack are its logged ones
    path = out / "short-dock-bhosm-seed1.nc"
    assert o["result_file"] == str(path)
    with xr.open_dataset(path, engine="h5netcdf") as ds:
        stored = json.loads(ds.attrs["docking_json"])
        tmax = float(ds["hose_tension_max"].max())
        slack = float(ds["hose_slack"].max())
        assert json.loads(ds.attrs["scenario_json"])["docking"]["enabled"] is True
        assert ds.attrs["world"] == o["world"]
        # the hose's shape is logged: its last node is the drogue, its first the pod (fixed to
        # the tanker), and after capture the nodes lie between them along the trail
        for a in ("north", "east", "down"):
            np.testing.assert_array_equal(ds[f"hose_node_5_{a}"].values, ds[f"drogue_{a}"].values)
        pod_x = ds["hose_node_0_north"].values - ds["tanker_north"].values
        assert np.ptp(pod_x) < 1e-6
        x = np.stack([ds[f"hose_node_{j}_north"].values for j in range(6)])
        assert np.all(np.diff(x, axis=0) < 0)  # pod ahead of every node, drogue last
    assert stored == {k: v for k, v in o.items() if k not in ("docking_enabled", "result_file", "figures")}
    assert o["peak_hose_tension_N"] == tmax > 1000.0
    assert o["max_hose_slack_m"] == pytest.approx(max(0.0, slack), abs=1e-12)
    # the figures: PNG files inside --out
    assert len(o["figures"]) == 3
    for f in o["figures"]:
        p = out.joinpath(f.rsplit("/", 1)[-1])
        assert str(p) == f and p.read_bytes()[:8] == PNG
    # again without --force: refused, one line, nothing rewritten
    before = path.stat().st_mtime_ns
    assert main(["dock", str(scn), "--controller", "bhosm", "--out", str(out)]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and "--force" in err
    assert path.stat().st_mtime_ns == before


def test_overrides_are_applied_and_a_scenario_with_docking_off_is_enabled(tmp_path, capsys):
    scn = _toml(tmp_path, "short-track")  # no [docking]: off
    rc, o, _ = _dock(capsys, [str(scn), "--controller", "flc", "--attempts", "2", "--closure-mps", "1.0",
                              "--seed", "4", "--out", str(tmp_path / "o")])
    assert rc == 0
    _check_consistent(o)
    assert "aardock dock" in o["docking_enabled"]
    assert (o["attempts_max"], o["closure_command_mps"], o["seed"], o["controller"]) == (2, 1.0, 4, "flc")
    assert o["result_file"].endswith("short-track-flc-seed4.nc")
    with xr.open_dataset(o["result_file"], engine="h5netcdf") as ds:
        d = json.loads(ds.attrs["scenario_json"])["docking"]
    assert (d["enabled"], d["attempts"], d["closure_mps"]) == (True, 2, 1.0)
    contact = [a for a in o["attempts"] if a["closure_mps"] is not None]
    assert contact and 0.7 < contact[0]["closure_mps"] < 1.2  # the slower closure was flown


def test_an_offset_approach_is_a_miss(tmp_path, capsys):
    # aim 0.45 m east of the drogue centre (beyond the canopy), arm and abort bounds widened;
    # tracking from 10 s (the receiver settled at pre-contact), one attempt
    scn = _toml(tmp_path, "short-offset", duration=20.0,
                docking="[docking]\nenabled = true\nattempts = 1\naim_offset_m = [0.45, 0.0]\n"
                        "arm_radius_m = 1.0\nabort_radius_m = 1.5\n")
    scn.write_text(scn.read_text().replace("track_start_s = 1.0", "track_start_s = 10.0"))
    rc, o, _ = _dock(capsys, [str(scn), "--controller", "bhosm", "--out", str(tmp_path / "o")])
    assert rc == 0
    _check_consistent(o)
    assert o["outcome"] == "missed" and o["attempts_used"] == 1 and o["contacts"] == 1
    a = o["attempts"][0]
    assert a["outcome"] == "missed" and a["miss_m"] > o["canopy_radius_m"]
    assert a["miss_m"] == pytest.approx(0.45, abs=0.05) and a["miss_y_m"] > 0.4  # east, as aimed
    assert o["time_to_capture_s"] is None and o["capture_attempt"] is None and o["max_hose_slack_m"] is None
    assert len(o["figures"]) == 3


def test_a_run_that_ends_before_its_attempt_is_done_is_unfinished_not_aborted(tmp_path, capsys):
    rc, o, _ = _dock(capsys, ["case1-light-dock", "--controller", "bhosm", "--duration-s", "34",
                              "--out", str(tmp_path / "o")])
    assert rc == 0
    assert o["outcome"] == "unfinished" and o["aborts"] == 0 and o["contacts"] == 0
    assert [a["outcome"] for a in o["attempts"]] == ["unfinished"]


@pytest.mark.parametrize("argv, words", [
    (["--attempts", "0"], ["--attempts", "1", "10"]),
    (["--attempts", "11"], ["--attempts", "10"]),
    (["--closure-mps", "5"], ["--closure-mps", "2.572", "5 kt"]),
    (["--closure-mps", "0"], ["--closure-mps", "2.572"]),
    (["--closure-mps", "nan"], ["--closure-mps"]),
    (["--controller", "nosuch"], ["--controller", "nosuch", "bhosm"]),
    (["--controller", "bhosm,flc"], ["--controller", "one controller"]),
    (["--duration-s", "0.5"], ["--duration-s"]),
])
def test_bad_options_are_one_line_errors_before_any_work(tmp_path, capsys, argv, words):
    out = tmp_path / "never"
    base = ["dock", "case1-light-dock", "--out", str(out)]
    if "--controller" not in argv:
        base += ["--controller", "bhosm"]
    assert _rc(base + argv) == 2
    err = capsys.readouterr().err
    assert err.startswith("error: ") and err.count("\n") == 1 and "Traceback" not in err
    for w in words:
        assert w in err
    assert not out.exists()  # nothing was written


def test_the_parser_bounds_are_the_scenario_sections():
    assert MAX_DOCK_ATTEMPTS == MAX_ATTEMPTS
    assert ATP56_CLOSURE_MPS == ATP56_MAX_CLOSURE_MPS


@pytest.fixture(scope="module")
def dock_campaign(tmp_path_factory):
    folder = tmp_path_factory.mktemp("camp")
    scn = folder / "short-moderate-dock.toml"
    # moderate turbulence and one attempt: some runs are captured, some not
    scn.write_text('base = "case2-moderate-dock"\nname = "short-moderate-dock"\n[timing]\nduration_s = 14.0\n'
                   'track_start_s = 1.0\nmetrics_start_s = 1.0\n[docking]\nattempts = 2\n')
    out = folder / "c"
    summary = run_campaign(str(scn), 6, ("bhosm", "flc"), workers=1, out_dir=out, seed=3, batch=3,
                           progress=False, mode="dock")
    return summary, out, scn


def test_dock_campaign_rates_are_the_fractions_of_its_own_table(dock_campaign):
    summary, out, _ = dock_campaign
    df = read_table(out)
    assert len(df) == 12 and (df["status"] != "failed").all()
    assert summary["mode"] == "dock" and summary["world"] == "paper"
    for k, s in summary["controllers"].items():
        g = df[df["controller"] == k]
        n, cap, first = len(g), int(g["captured"].sum()), int(g["first_attempt_captured"].sum())
        assert s["evaluated"] == n == 6
        assert s["capture_rate"] == cap / n and s["captures"] == cap
        assert s["capture_rate_first_attempt"] == first / n
        assert s["capture_rate_wilson95"] == list(wilson_interval(cap, n))
        assert s["capture_rate_first_attempt_wilson95"] == list(wilson_interval(first, n))
        lo, hi = s["capture_rate_wilson95"]
        assert lo <= s["capture_rate"] <= hi
        # per-run columns agree with each other
        assert ((g["captured"]) == (g["outcome"] == "captured")).all()
        assert ((g["capture_attempt"] > 0) == g["captured"]).all()
        assert (g["first_attempt_captured"] == (g["attempt1_outcome"] == "captured")).all()
        assert (g["attempts_used"] <= 2).all()
        assert ((g["attempt2_outcome"] != "") <= (g["attempts_used"] == 2)).all()
        # the miss distribution of every contact, from the attempt columns
        miss = np.concatenate([g.loc[g[f"attempt{i}_outcome"].isin(["captured", "rim", "missed"]),
                                     f"attempt{i}_miss_m"].to_numpy() for i in (1, 2)])
        assert s["contacts"] == miss.size
        if miss.size:
            assert s["miss_median_m"] == pytest.approx(np.median(miss))
            assert s["miss_p95_m"] == pytest.approx(np.percentile(miss, 95))


def test_dock_campaign_writes_its_summary_figure_and_a_manifest_of_its_mode(dock_campaign, tmp_path):
    summary, out, scn = dock_campaign
    md = (out / "summary.md").read_text()
    assert "mode: dock" in md and "capture rate" in md and "world: paper" in md
    assert (out / "miss_scatter.png").read_bytes()[:8] == PNG
    assert summary["figure"] == str(out / "miss_scatter.png")
    assert json.loads((out / "campaign.json").read_text())["mode"] == "dock"
    # the same scenario in track mode is another campaign: refused in this folder
    with pytest.raises(ValueError, match="different campaign"):
        run_campaign(str(scn), 6, ("bhosm", "flc"), workers=1, out_dir=out, seed=3, progress=False)


def test_track_campaign_manifest_has_no_mode_key(short_light, tmp_path):
    # the track mode's manifest is what it always was: folders of earlier campaigns resume
    run_campaign(short_light, 1, ("flc",), workers=1, out_dir=tmp_path, seed=0, progress=False)
    assert "mode" not in json.loads((tmp_path / "campaign.json").read_text())
    assert not (tmp_path / "miss_scatter.png").exists() and (tmp_path / "rmax_cdf.png").exists()


def test_campaign_cli_dock_mode_prints_capture_rates(dock_campaign, capsys):
    _, out, scn = dock_campaign
    rc = main(["campaign", str(scn), "--mode", "dock", "--runs", "6", "--controllers", "bhosm,flc",
               "--workers", "1", "--batch", "3", "--seed", "3", "--out", str(out), "--quiet", "--json"])
    assert rc == 0
    o = json.loads(capsys.readouterr().out)
    assert o["new_runs"] == 0 and o["mode"] == "dock"  # resumed: nothing to do
    assert set(o["controllers"]["flc"]) >= {"capture_rate", "capture_rate_wilson95", "capture_rate_first_attempt",
                                            "capture_rate_first_attempt_wilson95", "miss_median_m", "miss_p95_m"}


def test_campaign_dock_mode_refuses_logs_of_worst(capsys, tmp_path):
    assert main(["campaign", "case1-light-dock", "--mode", "dock", "--runs", "2", "--logs-of-worst", "1",
                 "--out", str(tmp_path / "c")]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and "--logs-of-worst" in err and "--mode dock" in err
    assert not (tmp_path / "c").exists()
