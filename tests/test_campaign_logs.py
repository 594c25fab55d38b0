"""Campaigns run metrics-only; chosen runs are re-run afterwards with full logs and give bitwise
the metrics in the table."""

from __future__ import annotations

import xarray as xr

from aardock.campaign import read_table, rerun_with_logs, run_campaign


def test_worst_runs_rerun_with_logs_reproduce_the_table_exactly(tmp_path, short_light):
    out = tmp_path / "camp"
    run_campaign(short_light, 4, ("bhosm", "flc"), workers=1, out_dir=out, seed=5, batch=4, progress=False)
    df = read_table(out)
    got = rerun_with_logs(out, worst=2)
    assert len(got) == 4 and all(r["identical"] for r in got)
    for r in got:
        worst = df[df["controller"] == r["controller"]]["R_max_m"].nlargest(2).tolist()
        assert r["R_max_m"] in worst
        ds = xr.open_dataset(r["path"], engine="h5netcdf")
        assert ds.attrs["controller"] == r["controller"] and ds.sizes["time"] > 100
        ds.close()


def test_campaign_cli_writes_logs_of_the_worst_runs(tmp_path, short_light, capsys):
    from aardock.cli import main

    f = tmp_path / "short.toml"
    f.write_text(short_light.to_toml())
    rc = main(["campaign", str(f), "--runs", "3", "--workers", "1", "--controllers", "bhosm", "--out",
               str(tmp_path / "c"), "--quiet", "--logs-of-worst", "1"])
    assert rc == 0
    text = capsys.readouterr().out
    assert "full log of bhosm run" in text and "identical to the table" in text
    assert len(list((tmp_path / "c" / "logs").glob("*.nc"))) == 1


def test_the_same_command_with_logs_again_asks_for_force_before_any_rerun(tmp_path, short_light, capsys):
    """The logs exist after the first call: the second says so in one line naming --force, before
    it flies a rerun (the campaign itself resumes: no new runs); with --force it writes them again."""
    from aardock.cli import main

    f = tmp_path / "short.toml"
    f.write_text(short_light.to_toml())
    argv = ["campaign", str(f), "--runs", "2", "--workers", "1", "--controllers", "bhosm", "--out",
            str(tmp_path / "c"), "--quiet", "--logs-of-worst", "1"]
    assert main(argv) == 0
    log = next((tmp_path / "c" / "logs").glob("*.nc"))
    before = log.stat().st_mtime_ns
    capsys.readouterr()
    assert main(argv) == 2
    err = capsys.readouterr().err.strip()
    assert err.startswith("error: ") and "\n" not in err and "exists" in err and "--force" in err, err
    assert log.stat().st_mtime_ns == before
    assert main([*argv, "--force"]) == 0


def test_a_campaign_replaced_with_force_takes_its_logs_with_it(tmp_path, short_light):
    out = tmp_path / "camp"
    run_campaign(short_light, 1, ("flc",), workers=1, out_dir=out, seed=5, progress=False)
    assert len(rerun_with_logs(out, worst=1)) == 1 and list((out / "logs").glob("*.nc"))
    run_campaign(short_light, 1, ("flc",), workers=1, out_dir=out, seed=6, progress=False, force=True)
    assert not list((out / "logs").glob("*.nc"))  # the other campaign's logs do not stay beside this one
