"""The command line through ``aardock.cli.main``: run (scenario or run file, --duration-s), plot,
scenario show/export/check, help texts; and the figure functions on labelled data."""

from __future__ import annotations

import argparse
import contextlib
import io
import json
import tomllib

import numpy as np
import pytest
import xarray as xr

from aardock.cli import build_parser, main
from aardock.io.scenario import load_scenario

SHORT = """\
base = "case1-light"
name = "short"

[timing]
duration_s = 6.0
track_start_s = 1.0
metrics_start_s = 1.0
"""
PNG = b"\x89PNG\r\n\x1a\n"
FIGURES = ("fig03_flows", "fig04_drogue", "fig05_tracking", "fig06_error_scatter", "fig07_barycentre_speed",
           "fig09_angles", "fig10_controls")


def _main_json(argv):
    """(exit code, parsed JSON stdout) of main(argv + ['--json'])."""
    buf = io.StringIO()
    with contextlib.redirect_stdout(buf):
        rc = main([*argv, "--json"])
    return rc, json.loads(buf.getvalue())


@pytest.fixture(scope="module")
def short_toml(tmp_path_factory):
    path = tmp_path_factory.mktemp("scn") / "short.toml"
    path.write_text(SHORT)
    return path


@pytest.fixture(scope="module")
def run_file(short_toml, tmp_path_factory):
    """A 4 s FLC run (not the scenario's bhosm: the rerun must take the stored controller)."""
    out = tmp_path_factory.mktemp("runs")
    rc, m = _main_json(["run", str(short_toml), "--duration-s", "4", "--controller", "flc", "--out", str(out)])
    assert rc == 0 and not m["diverged"]
    return m


def _one_line_error(capsys, *words):
    err = capsys.readouterr().err.strip()
    assert err.startswith("error: ") and "\n" not in err, err
    for w in words:
        assert w in err, err
    return err


# ---- run ----------------------------------------------------------------------------------------


def test_duration_override_is_applied_and_stored(run_file):
    assert run_file["metrics_window_s"] == [1.0, 4.0]
    with xr.open_dataset(run_file["result_file"]) as ds:
        assert float(ds["time"][-1]) == pytest.approx(4.0)
        assert ds.attrs["controller"] == "flc"
        scn = json.loads(ds.attrs["scenario_json"])
        assert scn["timing"]["duration_s"] == 4.0 and scn["controller"]["kind"] == "flc"


def test_rerun_of_a_run_file_reproduces_its_metrics_exactly(run_file, tmp_path):
    rc, m = _main_json(["run", run_file["result_file"], "--out", str(tmp_path)])
    assert rc == 0
    assert m["controller"] == "flc" and m["rerun_of"] == run_file["result_file"]
    assert m["same_metrics_as_stored"] is True
    with xr.open_dataset(run_file["result_file"]) as a, xr.open_dataset(m["result_file"]) as b:
        assert b.attrs["controller"] == a.attrs["controller"] == "flc"
        assert b.attrs["scenario_json"] == a.attrs["scenario_json"]
        assert json.loads(b.attrs["metrics_json"]) == json.loads(a.attrs["metrics_json"])
        assert a.attrs["metrics_json"] == b.attrs["metrics_json"]  # to the last digit
        np.testing.assert_array_equal(a["e_y"].values, b["e_y"].values)
        np.testing.assert_array_equal(a["e_z"].values, b["e_z"].values)


def test_rerun_with_an_override_does_not_claim_equality(run_file, tmp_path):
    rc, m = _main_json(["run", run_file["result_file"], "--duration-s", "3", "--out", str(tmp_path)])
    assert rc == 0 and m["same_metrics_as_stored"] is None and m["metrics_window_s"] == [1.0, 3.0]


@pytest.mark.parametrize("value, word", [("0.5", "metrics_start_s"), ("1", "track_start_s"),
                                          ("4.01", "whole number"), ("-2", "> 0"), ("5000", "3600")])
def test_bad_duration_is_a_one_line_error_naming_the_option(short_toml, value, word, capsys):
    assert main(["run", str(short_toml), "--duration-s", value]) == 2
    _one_line_error(capsys, "--duration-s", word)


def test_shipped_scenario_rejects_a_duration_inside_its_tracking_start(capsys):
    assert main(["run", "case1-light", "--duration-s", "4"]) == 2
    _one_line_error(capsys, "--duration-s", "30")


def test_run_of_a_missing_run_file_is_a_one_line_error(tmp_path, capsys):
    assert main(["run", str(tmp_path / "none.nc"), "--out", str(tmp_path)]) == 2
    _one_line_error(capsys, "does not exist")


# ---- plot ---------------------------------------------------------------------------------------


def test_plot_writes_the_figure_set_next_to_the_run_file(run_file, tmp_path, capsys):
    src = tmp_path / "copy.nc"
    src.write_bytes(open(run_file["result_file"], "rb").read())
    assert main(["plot", str(src)]) == 0
    printed = capsys.readouterr().out.split()
    assert printed == [str(tmp_path / f"copy_{f}.png") for f in FIGURES]
    for p in printed:
        assert open(p, "rb").read(8) == PNG


def test_plot_into_a_folder(run_file, tmp_path):
    rc, out = _main_json(["plot", run_file["result_file"], "--out", str(tmp_path / "figs")])
    assert rc == 0 and len(out["figures"]) == len(FIGURES)
    for p in out["figures"]:
        assert p.startswith(str(tmp_path / "figs")) and open(p, "rb").read(8) == PNG


def test_plot_of_a_missing_or_foreign_file_is_a_one_line_error(tmp_path, capsys):
    assert main(["plot", str(tmp_path / "none.nc")]) == 2
    _one_line_error(capsys, "does not exist")
    text = tmp_path / "text.nc"
    text.write_text("not netCDF\n")
    assert main(["plot", str(text)]) == 2
    _one_line_error(capsys, "text.nc", "netCDF")
    foreign = tmp_path / "foreign.nc"
    xr.Dataset({"a": ("x", [1.0, 2.0])}).to_netcdf(foreign, engine="h5netcdf")
    assert main(["plot", str(foreign)]) == 2
    _one_line_error(capsys, "foreign.nc", "not an aardock run")
    assert not list(tmp_path.glob("*.png"))


# ---- the figure functions on labelled data --------------------------------------------------------


@pytest.fixture(scope="module")
def dataset(run_file):
    with xr.open_dataset(run_file["result_file"]) as ds:
        yield ds.load()


def test_z_axes_are_not_drawn_as_an_offset(dataset):
    import matplotlib.pyplot as plt

    from aardock.analysis import plots

    for make in (plots.fig_drogue, plots.fig_tracking, plots.fig_barycentre_speed):
        fig = make(dataset)
        fig.canvas.draw()
        for ax in fig.axes:
            for axis in (ax.xaxis, ax.yaxis):
                assert axis.get_major_formatter().get_offset() == "", (make.__name__, ax.get_ylabel())
        plt.close(fig)
    fig = plots.fig_drogue(dataset)
    fig.canvas.draw()
    ticks = [float(t.get_text().replace("\u2212", "-")) for t in fig.axes[1].get_yticklabels() if t.get_text()]
    assert all(-7100 < v < -6900 for v in ticks)  # z in full, about -7000 m
    plt.close(fig)


def test_error_scatter_legend_is_outside_the_data_and_inside_the_figure(dataset):
    import matplotlib.pyplot as plt

    from aardock.analysis import plots

    fig = plots.fig_error_scatter({"flc": dataset, "bhosm": dataset})
    fig.tight_layout()
    fig.canvas.draw()
    ax = fig.axes[0]
    leg = ax.get_legend().get_window_extent()
    box = ax.get_window_extent()
    assert not leg.overlaps(box)
    assert fig.bbox.contains(leg.x0, leg.y0) and fig.bbox.contains(leg.x1, leg.y1)
    plt.close(fig)


def test_figures_from_a_run_result_and_from_its_dataset(short_toml, tmp_path):
    from aardock.analysis.plots import comparison_figures
    from aardock.io.results import metrics_of, to_dataset
    from aardock.sim import simulate

    scn = load_scenario(short_toml).with_updates(timing={"duration_s": 2.0})
    res = simulate(scn, "bhosm")
    m = metrics_of(res)
    old = comparison_figures({"bhosm": (res, m)}, tmp_path / "old")
    new = comparison_figures(to_dataset(res, m), tmp_path / "new")
    assert [p.name for p in old] == [p.name for p in new] == [f"{f}.png" for f in FIGURES]
    for p in old + new:
        assert p.read_bytes()[:8] == PNG


def test_itae_curve_ends_at_the_stored_metric(dataset):
    from aardock.analysis.plots import _window, itae_curve

    t, w = _window(dataset)
    m = json.loads(dataset.attrs["metrics_json"])
    assert itae_curve(t[w], dataset["e_y"].values[w])[-1] == pytest.approx(m["itae_y"], rel=1e-12)
    assert itae_curve(t[w], dataset["e_z"].values[w])[-1] == pytest.approx(m["itae_z"], rel=1e-12)


def test_a_dataset_without_the_plotted_variables_is_refused(dataset):
    from aardock.analysis.plots import comparison_figures

    with pytest.raises(ValueError, match="e_y"):
        comparison_figures(dataset.drop_vars("e_y"), "unused")


# ---- scenario show / export / check -------------------------------------------------------------


def test_scenario_show_toml_reads_back_to_the_same_scenario(tmp_path, capsys):
    assert main(["scenario", "show", "case1-light", "--toml"]) == 0
    text = capsys.readouterr().out
    raw = tomllib.loads(text)
    assert "base" not in raw and raw["flows"]["turbulence_sigma_mps"] == 0.5
    p = tmp_path / "shown.toml"
    p.write_text(text)
    assert load_scenario(p) == load_scenario("case1-light")


def test_scenario_export_edit_and_check(short_toml, tmp_path, capsys):
    out = tmp_path / "exported.toml"
    assert main(["scenario", "export", str(short_toml), str(out)]) == 0
    assert capsys.readouterr().out.strip() == str(out)
    text = out.read_text()
    assert "base" not in tomllib.loads(text)
    assert "duration_s = 6.0" in text
    out.write_text(text.replace("duration_s = 6.0", "duration_s = 8.0"))
    assert main(["scenario", "check", str(out)]) == 0
    assert "valid (400 steps of 0.02 s;" in capsys.readouterr().out
    assert load_scenario(out).timing.duration_s == 8.0
    # an invalid edit is caught, naming the key
    out.write_text(text.replace("duration_s = 6.0", "duration_s = 0.5"))
    assert main(["scenario", "check", str(out)]) == 2
    assert "timing" in capsys.readouterr().err


def test_scenario_check_names_the_file_for_a_flight_condition_outside_the_envelope(tmp_path, capsys):
    """A file every field of which is in range but whose flight condition the receiver cannot
    trim is refused by the flight-condition check, in the same form as a field error."""
    slow = tmp_path / "slow.toml"
    slow.write_text('base = "case1-light"\n[tanker]\nspeed_mps = 60.0\n')
    assert main(["scenario", "check", str(slow)]) == 2
    _one_line_error(capsys, f"{slow} is invalid: tanker.altitude_m")


def test_scenario_list_aligns_every_description(capsys):
    assert main(["scenario", "list"]) == 0
    lines = capsys.readouterr().out.splitlines()
    starts = {len(line) - len(line.split("  ", 1)[1].lstrip()) for line in lines}
    assert len(lines) > 20 and len(starts) == 1


def test_scenario_export_refuses_to_overwrite_or_a_non_toml_name(short_toml, tmp_path, capsys):
    out = tmp_path / "x.toml"
    out.write_text("# mine\n")
    assert main(["scenario", "export", str(short_toml), str(out)]) == 2
    _one_line_error(capsys, "--force")
    assert out.read_text() == "# mine\n"
    assert main(["scenario", "export", str(short_toml), str(out), "--force"]) == 0
    assert load_scenario(out).name == "short"
    assert main(["scenario", "export", str(short_toml), str(tmp_path / "x.txt")]) == 2
    _one_line_error(capsys, ".toml")


def test_scenario_show_of_a_run_file_gives_its_stored_scenario(run_file, capsys):
    assert main(["scenario", "show", run_file["result_file"], "--toml"]) == 0
    raw = tomllib.loads(capsys.readouterr().out)
    assert raw["timing"]["duration_s"] == 4.0 and raw["controller"]["kind"] == "flc"


# ---- help ---------------------------------------------------------------------------------------


def _subparsers(parser, prefix="aardock"):
    for action in parser._actions:
        if isinstance(action, argparse._SubParsersAction):
            for name, sub in action.choices.items():
                yield f"{prefix} {name}", sub
                yield from _subparsers(sub, f"{prefix} {name}")


def test_every_command_and_option_has_help_with_an_example():
    parser = build_parser()
    seen = []
    for cmd, sub in _subparsers(parser):
        seen.append(cmd)
        assert sub.description, cmd
        assert sub.epilog and "examples:" in sub.epilog and cmd in sub.epilog, cmd
        for action in sub._actions:
            if isinstance(action, (argparse._HelpAction, argparse._SubParsersAction)):
                continue
            assert action.help and "e.g." in action.help, (cmd, action.dest)
    for cmd in ("trim", "drogue", "run", "compare", "plot", "campaign", "scenario", "scenario show",
                "scenario export", "scenario check", "scenario list"):
        assert f"aardock {cmd}" in seen


@pytest.mark.parametrize("argv", [["plot", "--help"], ["run", "--help"], ["scenario", "export", "--help"]])
def test_help_prints_examples(argv, capsys):
    with pytest.raises(SystemExit) as exc:
        main(argv)
    assert exc.value.code == 0
    out = capsys.readouterr().out
    assert "examples:" in out and f"aardock {argv[0]}" in out


# ---- the first hour: light commands stay light, compare reports progress and a full summary ----------

HEAVY = ("dask", "distributed", "pandas", "matplotlib", "xarray")


@pytest.mark.parametrize("argv", [["--help"], ["scenario", "list"], ["scenario", "check", "case1-light"],
                                  ["scenario", "show", "case1-light", "--toml"], ["trim"]])
def test_light_commands_import_no_dask_pandas_matplotlib_or_xarray(argv):
    import subprocess
    import sys

    code = ("import sys, contextlib, io\n"
            "from aardock.cli import main\n"
            "with contextlib.redirect_stdout(io.StringIO()):\n"
            "    try:\n"
            f"        rc = main({argv!r})\n"
            "    except SystemExit as e:\n"
            "        rc = e.code\n"
            f"print(rc, [m for m in {HEAVY!r} if m in sys.modules])\n")
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=120)
    assert out.returncode == 0, out.stderr
    assert out.stdout.split("\n")[-2] == "0 []", (argv, out.stdout, out.stderr)


def test_run_imports_no_dask_pandas_or_matplotlib(short_toml, tmp_path):
    import subprocess
    import sys

    code = ("import sys, contextlib, io\n"
            "from aardock.cli import main\n"
            "with contextlib.redirect_stdout(io.StringIO()):\n"
            f"    rc = main(['run', {str(short_toml)!r}, '--duration-s', '3', '--out', {str(tmp_path)!r}])\n"
            f"print(rc, [m for m in {HEAVY!r} if m in sys.modules])\n")
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=300)
    assert out.stdout.strip().split("\n")[-1] == "0 []", (out.stdout, out.stderr)


PAPER_SHORT = SHORT.replace('name = "short"', 'name = "case1-light-short"')


def test_compare_reports_progress_and_writes_a_summary_with_units_and_provenance(tmp_path, capsys):
    from aardock import __version__

    scn = tmp_path / "c1.toml"
    scn.write_text(PAPER_SHORT)
    out = tmp_path / "cmp"
    assert main(["compare", str(scn), "--out", str(out), "--duration-s", "4"]) == 0
    err = capsys.readouterr().err.strip().splitlines()
    progress = [ln for ln in err if ln.startswith("compare case1-light-short:")]
    assert len(progress) == 2 and "bhosm (1/2) completed" in progress[0] and "flc (2/2)" in progress[1], err
    md = (out / "summary.md").read_text()
    for s in (f"aardock {__version__}", f"command: `aardock compare {scn} --out {out} --duration-s 4`",
              "world: paper", "seed: 1 (flows.seed", "tracking window 1-4 s",
              "R_max (m)", "ITAE y (m·s²)", "ITAE z (m·s²)", "ITAE Vk (m·s)", "paper ITAE Vk (m·s)",
              "time R > 0.3 m (s)", "| ratio | ours (1) | paper (1) |",
              "## Known gaps to the paper", "ITAE Vk (m·s) is 11 (case 1) and 12 (case 2) times the paper's",
              "our FLC is weaker in z", "Learjet 24"):
        assert s in md, s
    # the same command again refuses to overwrite; --force replaces, --quiet silences the progress
    assert main(["compare", str(scn), "--out", str(out), "--duration-s", "4"]) == 2
    assert "--force" in capsys.readouterr().err
    assert main(["compare", str(scn), "--out", str(out), "--duration-s", "4", "--force", "--quiet"]) == 0
    assert "compare case1-light-short:" not in capsys.readouterr().err


def test_python_dash_m_aardock_is_the_same_command_line():
    import os
    import subprocess
    import sys

    env = dict(os.environ, PYTHONPATH=os.pathsep.join(p for p in sys.path if p))
    out = subprocess.run([sys.executable, "-m", "aardock", "run", "no-such-scenario"], capture_output=True,
                         text=True, timeout=120, env=env)
    assert out.returncode == 2 and "unknown scenario 'no-such-scenario'" in out.stderr
    assert "Traceback" not in out.stderr and len(out.stderr.strip().splitlines()) == 1


def test_a_campaign_summary_without_any_r_max_says_why():
    from aardock.cli import _rmax_text

    assert _rmax_text({"R_max_median_m": 0.25, "R_max_p95_m": 0.4}) == "R_max median 0.250 m, p95 0.400 m"
    assert "no run reached the metrics window" in _rmax_text({"R_max_median_m": float("nan"),
                                                              "R_max_p95_m": float("nan")})


def test_a_realistic_base_scenario_says_its_gains_are_not_tuned_there(tmp_path, capsys):
    from aardock.cli import _untuned_note

    _untuned_note("case1-light-real", ["bhosm", "lqr"])
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and "case2-moderate-real-bhosm-tuned, case2-moderate-real-lqr-tuned" in err
    _untuned_note("case2-moderate-real-lqr-tuned", ["lqr"])
    _untuned_note("case1-light", ["bhosm"])
    assert capsys.readouterr().err == ""
