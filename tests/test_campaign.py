"""Campaigns: worker-count independence, resume, divergence rows, Wilson interval, bad input."""

import math
import os

import pandas as pd
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from aardock.campaign import balanced_batches, load_dispersions, read_table, run_campaign, wilson_interval
from aardock.io.scenario import load_scenario


@pytest.fixture(scope="module")
def short():
    return load_scenario("case1-light").with_updates(
        timing={"duration_s": 6.0, "track_start_s": 3.0, "metrics_start_s": 3.0})


def _table(out):
    df = read_table(out)
    return df.drop(columns=[]).reset_index(drop=True)


def test_one_and_two_workers_give_identical_tables(short, tmp_path):
    a = run_campaign(short, 3, ("bhosm", "flc"), workers=1, out_dir=tmp_path / "a", seed=5,
                     batch=2, progress=False)
    b = run_campaign(short, 3, ("bhosm", "flc"), workers=2, out_dir=tmp_path / "b", seed=5,
                     batch=1, progress=False)
    ta, tb = _table(tmp_path / "a"), _table(tmp_path / "b")
    assert len(ta) == 6
    pd.testing.assert_frame_equal(ta, tb)
    assert a["controllers"] == b["controllers"]
    assert ta["turbulence_seed"].nunique() == 3  # run k draws its own stream


def test_a_row_carries_each_surfaces_activity_as_the_run_metrics_have_it(short, tmp_path):
    """The table's rudder columns (peak to peak, rms and largest rate) are the single run's
    metrics (io.results.metrics_of), as the aileron's and the elevator's are."""
    from aardock.campaign import Dispersions, draw_run
    from aardock.io.results import metrics_of
    from aardock.sim import simulate

    run_campaign(short, 1, ("flc",), workers=1, out_dir=tmp_path, seed=5, progress=False)
    row = read_table(tmp_path).iloc[0]
    scn, _ = draw_run(short, Dispersions(), 5, 0)
    m = metrics_of(simulate(scn, "flc", log=False))
    for s in ("aileron", "elevator", "rudder"):
        for key in (f"{s}_pp_deg", f"max_{s}_rate_dps", f"rms_{s}_rate_dps"):
            assert row[key] == pytest.approx(m[key], rel=1e-12), key
    assert row["rudder_pp_deg"] > 0.0


def test_interrupted_campaign_resumes_to_the_same_table(short, tmp_path):
    straight = tmp_path / "straight"
    run_campaign(short, 4, ("flc",), workers=1, out_dir=straight, seed=9, batch=1,
                 progress=False)
    resumed = tmp_path / "resumed"
    first = run_campaign(short, 4, ("flc",), workers=1, out_dir=resumed, seed=9, batch=1,
                         progress=False, max_runs_this_call=2)
    assert first["new_runs"] == 2 and len(read_table(resumed)) == 2
    second = run_campaign(short, 4, ("flc",), workers=1, out_dir=resumed, seed=9, batch=1,
                          progress=False)
    assert second["new_runs"] == 2  # no run done twice
    pd.testing.assert_frame_equal(_table(straight), _table(resumed))


def test_a_diverging_run_is_a_row_with_its_reason(short, tmp_path):
    g = short.controller.gains.model_dump()
    g["H1"], g["H2"] = 50.0, 50.0  # outer loops far beyond the inner ones: diverges
    bad = short.with_updates(controller={"gains": g},
                             timing={"duration_s": 10.0, "track_start_s": 5.0,
                                     "metrics_start_s": 5.0})
    out = run_campaign(bad, 1, ("flc",), workers=1, out_dir=tmp_path, seed=1, progress=False)
    df = read_table(tmp_path)
    assert bool(df.loc[0, "diverged"]) and "diverged at t =" in df.loc[0, "reason"]
    assert out["controllers"]["flc"]["successes"] == 0


def test_wilson_interval_against_hand_computation():
    # 8 successes of 10, z = 1.96: centre (0.8 + 1.9208/10) / 1.38416, half-width below
    z = 1.959963984540054
    p, n = 0.8, 10
    centre = (p + z * z / (2 * n)) / (1 + z * z / n)
    half = z * math.sqrt(p * (1 - p) / n + z * z / (4 * n * n)) / (1 + z * z / n)
    lo, hi = wilson_interval(8, 10)
    assert lo == pytest.approx(centre - half, abs=1e-12)
    assert hi == pytest.approx(centre + half, abs=1e-12)
    assert (round(lo, 4), round(hi, 4)) == (0.4902, 0.9433)  # published value for 8/10
    assert wilson_interval(0, 10)[0] == 0.0
    assert wilson_interval(10, 10)[1] == pytest.approx(1.0, abs=1e-12)


@pytest.mark.parametrize("n", [10, 200, 500, 1000])
def test_wilson_bounds_at_none_and_all_are_exact(n):
    # closed form at p = 0: [0, z^2 / (n + z^2)]; at p = 1 its mirror. The bound that is 0 (1)
    # must be exactly that, or an observed rate of 0 (1) falls outside its own interval
    z = 1.959963984540054
    lo, hi = wilson_interval(0, n)
    assert lo == 0.0 and lo <= 0 / n <= hi
    assert hi == pytest.approx(z * z / (n + z * z), rel=1e-12)
    lo, hi = wilson_interval(n, n)
    assert hi == 1.0 and lo <= n / n <= hi
    assert lo == pytest.approx(n / (n + z * z), rel=1e-12)


@pytest.mark.parametrize("runs", [0, -3])
def test_fewer_than_one_run_is_rejected(short, tmp_path, runs):
    with pytest.raises(ValueError, match="runs"):
        run_campaign(short, runs, out_dir=tmp_path, progress=False)


def test_unknown_dispersion_key_is_rejected(tmp_path):
    p = tmp_path / "d.toml"
    p.write_text("[dispersions]\nwingspan_pct = 5\n")
    with pytest.raises(ValueError, match="wingspan_pct.*unknown dispersion key"):
        load_dispersions(p)


def test_scheduler_that_does_not_answer_is_a_clear_error_not_a_hang(short, tmp_path):
    import time

    t0 = time.perf_counter()
    with pytest.raises(ValueError, match="no Dask scheduler answered"):
        run_campaign(short, 1, ("flc",), scheduler="tcp://127.0.0.1:9", out_dir=tmp_path,
                     progress=False, scheduler_timeout_s=2.0)
    assert time.perf_counter() - t0 < 60


def test_resuming_into_a_different_campaign_is_refused(short, tmp_path):
    run_campaign(short, 1, ("flc",), workers=1, out_dir=tmp_path, seed=1, progress=False)
    with pytest.raises(ValueError, match="different campaign"):
        run_campaign(short, 1, ("flc",), workers=1, out_dir=tmp_path, seed=2, progress=False)


# ---- dispersions file: single aerodynamic coefficients -----------------------------------------

def test_module_docstring_example_is_a_valid_dispersions_file(tmp_path):
    import textwrap

    import aardock.campaign as campaign

    example = campaign.__doc__.split("::\n", 1)[1].split("\nA drawn value", 1)[0]
    p = tmp_path / "d.toml"
    p.write_text(textwrap.dedent(example))
    d = load_dispersions(p)
    assert d.aero_coefficient_pct == {"cLa": 15, "cma": 20} and d.aero_pct == 5
    assert d.turbulence_level == ["light", "moderate"]


def test_a_single_coefficient_is_dispersed_and_the_other_draws_do_not_move(tmp_path):
    from aardock.campaign import draw_run

    base = load_scenario("case1-light").with_updates(dispersion={"aero_coefficient_scale": {"cnb": 1.2}})
    plain = tmp_path / "plain.toml"
    plain.write_text("[dispersions]\nreceiver_mass_pct = 10\naero_pct = 5\n")
    coef = tmp_path / "coef.toml"
    coef.write_text("[dispersions]\nreceiver_mass_pct = 10\naero_pct = 5\n"
                    "[dispersions.aero_coefficient_pct]\ncma = 20\ncLa = 15\n")
    dp, dc = load_dispersions(plain), load_dispersions(coef)
    seen = set()
    for k in range(20):
        sp, drawn_p = draw_run(base, dp, 3, k)
        sc, drawn_c = draw_run(base, dc, 3, k)
        f = sc.dispersion.aero_coefficient_scale
        assert set(f) == {"cLa", "cma", "cnb"} and f["cnb"] == 1.2  # the scenario's own factor kept
        assert 0.85 <= f["cLa"] <= 1.15 and 0.8 <= f["cma"] <= 1.2
        assert drawn_c["aero_scale_cLa"] == f["cLa"] and drawn_c["aero_scale_cma"] == f["cma"]
        # the values drawn before the coefficients are those of the file without them
        assert {k2: v for k2, v in drawn_c.items() if not k2.startswith("aero_scale_")} == drawn_p
        assert sc.with_updates(dispersion={"aero_coefficient_scale": {"cLa": 1.0, "cma": 1.0}}) \
            .dispersion.mass_scale == sp.dispersion.mass_scale
        seen.add(f["cLa"])
    assert len(seen) == 20


@pytest.mark.parametrize("text, match", [
    ("[dispersions.aero_coefficient_pct]\ncL_alpha = 10\n",
     r"aero_coefficient_pct: unknown aerodynamic coefficient 'cL_alpha'; allowed: cD0, .*cLa"),
    ("[dispersions.aero_coefficient_pct]\ncLa = 60\n", r"cLa = 60.*\[0, 50\]"),
])
def test_bad_coefficient_dispersion_is_rejected(tmp_path, text, match):
    p = tmp_path / "d.toml"
    p.write_text(text)
    with pytest.raises(ValueError, match=match):
        load_dispersions(p)


# ---- integrity: arguments, failures apart from divergences, exactly the runs asked ----------------

@pytest.mark.parametrize("kwargs, match", [
    ({"seed": -1}, "seed = -1 must be an integer >= 0"),
    ({"seed": 1.5}, "seed = 1.5 must be an integer"),
    ({"seed": True}, "seed = True"),
    ({"batch": 0}, "batch = 0"),
    ({"workers": 0}, "workers = 0"),
    ({"runs": True}, "runs = True"),
    ({"runs": 10**9}, "runs = 1000000000"),
    ({"controllers": ","}, "at least one controller"),
    ({"controllers": ()}, "at least one controller"),
    ({"controllers": ("bhosm", "pid")}, "unknown controller 'pid'"),
    ({"scheduler": "tcp://host:99999"}, "--scheduler.*port 99999"),
    ({"scheduler": "ws://host:1"}, "--scheduler.*ws:// is not supported"),
    ({"scheduler_timeout_s": math.inf, "scheduler": "tcp://127.0.0.1:9"}, "timeout"),
])
def test_bad_campaign_arguments_are_refused_before_anything_is_written(short, tmp_path, kwargs, match):
    args = {"runs": 2, "out_dir": tmp_path / "camp", "progress": False, **kwargs}
    runs = args.pop("runs")
    with pytest.raises(ValueError, match=match):
        run_campaign(short, runs, **args)
    assert not (tmp_path / "camp").exists()


@pytest.mark.parametrize("text, match", [
    ("[dispersions]\ntanker_mass_kg = [120000.0, 70000.0]\n", r"tanker_mass_kg.*low <= high"),
    ("[dispersions]\nturbulence_sigma_mps = [0.5, nan]\n", r"turbulence_sigma_mps.*finite"),
    ("[dispersions]\nturbulence_level = []\n", r"turbulence_level.*at least one"),
    ("[dispersions]\naero_pct = \"5\"\n", r"aero_pct"),
    ("[dispersions]\naero_pct = true\n", r"aero_pct"),
    ("[dispersions\n", r"not valid TOML"),
])
def test_a_bad_dispersions_file_is_refused_naming_the_key(tmp_path, text, match):
    p = tmp_path / "d.toml"
    p.write_text(text)
    with pytest.raises(ValueError, match=match):
        load_dispersions(p)


def test_dispersions_are_checked_against_the_scenario_and_a_missing_file_named(short, tmp_path):
    from aardock.campaign import check_dispersions

    with pytest.raises(ValueError, match=r"dispersions file .*none.toml does not exist"):
        load_dispersions(tmp_path / "none.toml")
    p = tmp_path / "d.toml"
    p.write_text('[dispersions]\ntanker_mass_kg = [5000.0, 9000.0]\nturbulence_level = ["light", "hurricane"]\n')
    with pytest.raises(ValueError, match=r"tanker_mass_kg can draw 5000.0, which the scenario refuses .*tanker.mass"):
        check_dispersions(short, load_dispersions(p))
    p.write_text('[dispersions]\nturbulence_level = ["light", "hurricane"]\n')
    with pytest.raises(ValueError, match=r"turbulence_level can draw 'hurricane'"):
        run_campaign(short, 1, ("flc",), out_dir=tmp_path / "c", dispersions=p, progress=False)
    assert not (tmp_path / "c").exists()


def test_turbulence_levels_under_a_fixed_sigma_are_refused(short, tmp_path):
    # case1-light sets flows.turbulence_sigma_mps: its level changes nothing but the table's column
    from aardock.campaign import check_dispersions

    p = tmp_path / "d.toml"
    p.write_text('[dispersions]\nturbulence_level = ["light", "severe"]\n')
    with pytest.raises(ValueError, match=r"turbulence_level .* flows.turbulence_sigma_mps = 0.5 m/s, which fixes"):
        check_dispersions(short, load_dispersions(p))
    unset = short.with_updates(flows={"turbulence_sigma_mps": None})
    p.write_text('[dispersions]\nturbulence_level = ["light", "severe"]\nturbulence_sigma_mps = [0.3, 1.0]\n')
    with pytest.raises(ValueError, match=r"turbulence_sigma_mps is dispersed too"):
        check_dispersions(unset, load_dispersions(p))
    p.write_text('[dispersions]\nturbulence_level = ["none", "light"]\n')  # on and off: a real dispersion
    check_dispersions(short, load_dispersions(p))
    p.write_text('[dispersions]\nturbulence_level = ["light", "severe"]\n')
    check_dispersions(unset, load_dispersions(p))
    from aardock.campaign import draw_run
    sig = [draw_run(unset, load_dispersions(p), 7, k)[0] for k in range(12)]
    assert {s.flows.turbulence for s in sig} == {"light", "severe"}


@pytest.mark.parametrize("addr, ok", [
    ("tcp://10.0.0.5:8786", ("tcp", "10.0.0.5", 8786)), ("10.0.0.5:8786", ("tcp", "10.0.0.5", 8786)),
    ("tcp://[::1]:8786", ("tcp", "::1", 8786)), ("tls://sched.example:9000", ("tls", "sched.example", 9000)),
    ("tcp://host", ("tcp", "host", 8786)), ("", None), ("tcp://", None), ("tcp://a b:1", None),
    ("tcp://host:0", None), ("tcp://host:port", None), ("http://host:80", None), ("tcp://h:1/path", None),
])
def test_scheduler_addresses_are_parsed_or_refused_naming_the_option(addr, ok):
    from aardock.campaign import parse_scheduler_address

    if ok:
        assert parse_scheduler_address(addr) == ok
    else:
        with pytest.raises(ValueError, match="--scheduler"):
            parse_scheduler_address(addr)


def test_a_server_that_speaks_first_but_not_dask_is_refused_at_once(tmp_path):
    import socket
    import threading
    import time

    from aardock.campaign import probe_scheduler

    srv = socket.socket()
    srv.bind(("127.0.0.1", 0))
    srv.listen(4)

    def greet():
        conn, _ = srv.accept()
        conn.sendall(b"SSH-2.0-OpenSSH_9.6\r\n")
        time.sleep(3)
        conn.close()

    threading.Thread(target=greet, daemon=True).start()
    t0 = time.perf_counter()
    with pytest.raises(ValueError, match=r"--scheduler .*SSH-2.0.*does not start a Dask handshake"):
        probe_scheduler(f"tcp://127.0.0.1:{srv.getsockname()[1]}", 5.0)
    assert time.perf_counter() - t0 < 2.0
    srv.close()


@pytest.fixture(scope="module")
def scheduler():
    """A real Dask scheduler with one in-process worker (threads: a monkeypatch reaches it)."""
    from dask.distributed import LocalCluster

    cluster = LocalCluster(n_workers=1, threads_per_worker=1, processes=False, dashboard_address=":0",
                           host="127.0.0.1", protocol="tcp", silence_logs=40)
    yield cluster.scheduler_address
    cluster.close()


def test_worker_failures_are_rows_apart_from_divergences_and_retried_on_resume(short, tmp_path, scheduler,
                                                                               monkeypatch):
    import aardock.sim
    from aardock.campaign import Dispersions, draw_run

    assert scheduler.startswith("tcp://")
    failing_seed = draw_run(short, Dispersions(), 4, 1)[1]["turbulence_seed"]
    real = aardock.sim.simulate

    def flaky(scn, *a, **k):
        if scn.flows.seed == failing_seed:
            raise RuntimeError("worker ran out of luck\nsecond line")
        return real(scn, *a, **k)

    monkeypatch.setattr(aardock.sim, "simulate", flaky)
    out = tmp_path / "camp"
    first = run_campaign(short, 3, ("flc",), scheduler=scheduler, out_dir=out, seed=4, batch=1, progress=False,
                         command="aardock campaign short --runs 3")
    df = read_table(out)
    row = df.set_index("run_id").loc[1]
    assert row["status"] == "failed" and not bool(row["diverged"])
    assert row["reason"] == "run failed: RuntimeError: worker ran out of luck"
    s = first["controllers"]["flc"]
    assert (s["runs"], s["evaluated"], s["failed"], s["diverged"]) == (3, 2, 1, 0)
    assert first["failed"] == 1
    md = (out / "summary.md").read_text()
    assert "1 run(s) failed" in md and "| flc | 3 | 2 |" in md and "aardock campaign short --runs 3" in md
    # the whole worker failing: every row of the batch is a failed row
    import aardock.campaign as campaign

    def broken(*a, **k):
        raise MemoryError("worker killed")

    monkeypatch.setattr(campaign, "run_batch", broken)
    again = run_campaign(short, 3, ("flc",), scheduler=scheduler, out_dir=out, seed=4, batch=1, progress=False)
    assert again["new_runs"] == 1 and again["failed"] == 1
    assert read_table(out).set_index("run_id").loc[1, "reason"].startswith("worker failed: MemoryError")
    # resumed without the fault: only the failed run runs again, and it is now an outcome
    monkeypatch.undo()
    resumed = run_campaign(short, 3, ("flc",), scheduler=scheduler, out_dir=out, seed=4, batch=1, progress=False)
    assert resumed["new_runs"] == 1 and resumed["failed"] == 0
    df = read_table(out)
    assert list(df["status"]) == ["completed"] * 3 and len(df) == 3
    assert "run(s) failed" not in (out / "summary.md").read_text()


def test_the_summary_counts_exactly_the_runs_asked_for(short, tmp_path):
    out = tmp_path / "camp"
    run_campaign(short, 3, ("flc",), workers=1, out_dir=out, seed=2, progress=False)
    fewer = run_campaign(short, 2, ("flc",), workers=1, out_dir=out, seed=2, progress=False)
    assert fewer["new_runs"] == 0
    s = fewer["controllers"]["flc"]
    assert (s["runs"], s["evaluated"], s["missing"]) == (2, 2, 0)
    assert fewer["table_holds_more"] == "1 more row(s) (controllers flc; run ids 2-2)"
    assert "The table holds more than this command's runs: 1 more row(s)" in (out / "summary.md").read_text()
    assert len(pd.read_csv(out / "table.csv")) == 3  # the table itself keeps every row
    partial = run_campaign(short, 5, ("flc",), workers=1, out_dir=out, seed=2, progress=False,
                           max_runs_this_call=0)
    assert partial["controllers"]["flc"]["missing"] == 2 and partial["missing"] == 2


def test_a_different_campaign_is_replaced_only_with_force(short, tmp_path):
    run_campaign(short, 1, ("flc",), workers=1, out_dir=tmp_path, seed=1, progress=False)
    with pytest.raises(ValueError, match="different campaign.*--force"):
        run_campaign(short, 1, ("flc",), workers=1, out_dir=tmp_path, seed=2, progress=False)
    out = run_campaign(short, 1, ("flc",), workers=1, out_dir=tmp_path, seed=2, progress=False, force=True)
    assert out["new_runs"] == 1 and len(read_table(tmp_path)) == 1


def test_campaign_summary_md_has_units_seed_version_command_and_world(short, tmp_path):
    from aardock import __version__

    run_campaign(short, 2, ("flc",), workers=1, out_dir=tmp_path, seed=11, progress=False,
                 command="aardock campaign case1-light --runs 2 --seed 11")
    md = (tmp_path / "summary.md").read_text()
    for s in (f"aardock {__version__}", "`aardock campaign case1-light --runs 2 --seed 11`", "world: paper",
              "campaign seed: 11", "runs: 0..1 of each controller", "R_max median (m)", "failed (1)",
              "Wilson 95 %", "measures no success rate"):
        assert s in md, s


@settings(max_examples=200, deadline=None)
@given(n=st.integers(0, 400), batch=st.integers(1, 60), slots=st.integers(1, 9))
def test_balanced_batches_keep_every_run_once_in_order_and_share_them_evenly(n, batch, slots):
    jobs = list(range(n))
    tasks = balanced_batches(jobs, batch, slots)
    assert [j for t in tasks for j in t] == jobs
    if n == 0:
        assert tasks == []
        return
    sizes = [len(t) for t in tasks]
    assert max(sizes) <= batch and min(sizes) >= 1 and max(sizes) - min(sizes) <= 1
    # as many tasks as a multiple of the slots, unless there are fewer runs than that
    assert len(tasks) % slots == 0 or len(tasks) == n
    assert len(tasks) >= -(-n // batch)


def test_balanced_batches_split_500_runs_of_20_evenly_over_two_workers():
    tasks = balanced_batches(list(range(500)), 20, 2)
    assert len(tasks) == 26 and {len(t) for t in tasks} == {19, 20}


def test_a_dispersion_out_of_range_is_named_with_its_whole_allowed_range(tmp_path):
    f = tmp_path / "d.toml"
    f.write_text("[dispersions]\nreceiver_mass_pct = 60.0\n")
    with pytest.raises(ValueError) as info:
        load_dispersions(f)
    assert str(info.value).splitlines()[1:] == ["  receiver_mass_pct: must be >= 0 and <= 50, got 60.0"]


@pytest.mark.skipif(os.name != "posix", reason="process groups and SIGINT are POSIX")
def test_ctrl_c_on_a_local_campaign_prints_one_line_and_keeps_the_finished_runs(tmp_path):
    # a terminal's Ctrl-C reaches the whole process group: the workers as well as the command
    import signal
    import subprocess
    import sys

    scn = tmp_path / "short.toml"
    scn.write_text('base = "case1-light"\n[timing]\nduration_s = 6.0\ntrack_start_s = 3.0\nmetrics_start_s = 3.0\n')
    cmd = [sys.executable, "-m", "aardock.cli", "campaign", str(scn), "--runs", "2000", "--batch", "2",
           "--workers", "2", "--out", str(tmp_path / "c")]
    # a command started in the background by a non-interactive shell (as a CI runner may start
    # pytest) inherits SIGINT ignored; a terminal's command has the default, so the child gets it
    p = subprocess.Popen(cmd, stderr=subprocess.PIPE, stdout=subprocess.DEVNULL, text=True, start_new_session=True,
                         preexec_fn=lambda: signal.signal(signal.SIGINT, signal.SIG_DFL))
    lines = []
    for line in p.stderr:  # the first progress line: the workers are running
        lines.append(line)
        if "runs done" in line:
            break
    assert p.poll() is None, "".join(lines)  # still running when interrupted (it flies 2000 runs)
    os.killpg(p.pid, signal.SIGINT)
    lines += p.stderr.readlines()
    assert p.wait(timeout=120) == 130
    err = "".join(lines)
    assert "Traceback" not in err and "KeyboardInterrupt" not in err, err
    assert err.strip().splitlines()[-1].startswith("error: interrupted: the finished runs are kept")


# ---- --controller-from: each controller its own tuned set -------------------------------------

@pytest.fixture(scope="module")
def short_real():
    return load_scenario("case1-light-real").with_updates(
        timing={"duration_s": 6.0, "track_start_s": 3.0, "metrics_start_s": 3.0})


def test_controller_from_flies_each_controllers_tuned_set_as_the_reproduction_does(short_real, tmp_path):
    """Each row equals the run built independently, as docs/REPRODUCTION.md section 9 builds it
    (the tuned file's [controller] merged over the scenario's, with one BLAS thread as the
    campaign's workers run), and differs from the run with the scenario's own gains: the campaign
    does fly the tuned sets. Its reruns with logs give the table's metrics bitwise, LQR's too."""
    from aardock.campaign import draw_run, load_dispersions, rerun_with_logs, settled_hose
    from aardock.io.results import metrics_of
    from aardock.parallel import one_blas_thread
    from aardock.sim import build, simulate

    pattern = "case2-moderate-real-{controller}-tuned"
    out = run_campaign(short_real, 1, ("bhosm", "lqr"), workers=1, out_dir=tmp_path / "c", seed=3,
                       progress=False, controller_from=pattern)
    df = read_table(tmp_path / "c")
    with one_blas_thread():
        hose = settled_hose(short_real)
        for kind in ("bhosm", "lqr"):
            tuned = load_scenario(pattern.format(controller=kind)).model_dump(exclude_unset=True)["controller"]
            for gains, same in ((tuned, True), ({}, False)):
                scn, _ = draw_run(short_real.with_updates(controller=gains), load_dispersions(None), 3, 0)
                m = metrics_of(simulate(scn, kind, setup=build(scn, hose_state=hose), log=False))
                got = float(df[df["controller"] == kind]["R_max_m"].iloc[0])
                assert (got == float(m["R_max_m"])) is same, (kind, gains == {}, got, m["R_max_m"])
    reruns = rerun_with_logs(tmp_path / "c", worst=1)
    assert {r["controller"] for r in reruns} == {"bhosm", "lqr"} and all(r["identical"] for r in reruns), reruns
    md = (tmp_path / "c" / "summary.md").read_text()
    assert ("bhosm flies the [controller] table of case2-moderate-real-bhosm-tuned; lqr flies the [controller] "
            "table of case2-moderate-real-lqr-tuned") in md
    assert out["controllers"]["bhosm"]["runs"] == 1
    # the campaign without it is another campaign: resuming into the folder is refused
    with pytest.raises(ValueError, match="--controller-from differ"):
        run_campaign(short_real, 1, ("bhosm", "lqr"), workers=1, out_dir=tmp_path / "c", seed=3, progress=False)


def test_controller_from_resumes_with_fewer_controllers_and_refuses_changed_gains(short_real, tmp_path):
    out = tmp_path / "c"
    alt = tmp_path / "alt-bhosm.toml"
    alt.write_text('base = "case2-moderate-real-bhosm-tuned"\nname = "alt"\n[controller.gains]\nH1 = 0.9\n')
    kw = dict(workers=1, out_dir=out, seed=3, progress=False)
    run_campaign(short_real, 1, ("bhosm", "lqr"), controller_from="case2-moderate-real-{controller}-tuned", **kw)
    # one controller fewer resumes
    again = run_campaign(short_real, 1, ("lqr",), controller_from="case2-moderate-real-{controller}-tuned", **kw)
    assert again["new_runs"] == 0
    with pytest.raises(ValueError, match="holds runs of bhosm with other gains"):
        run_campaign(short_real, 1, ("bhosm",), controller_from=str(tmp_path / "alt-{controller}.toml"), **kw)
    replaced = run_campaign(short_real, 1, ("bhosm",), controller_from=str(tmp_path / "alt-{controller}.toml"),
                            force=True, **kw)
    assert replaced["new_runs"] == 1 and len(read_table(out)) == 1


def test_controller_from_says_the_world_flown_and_refuses_mixed_worlds(short, tmp_path):
    (tmp_path / "lqr.toml").write_text('base = "case2-moderate-real-lqr-tuned"\nname = "l"\n')
    (tmp_path / "flc.toml").write_text('base = "case2-moderate-flc-tuned"\nname = "f"\n')
    with pytest.raises(ValueError, match=r"different worlds \(lqr: realistic, flc: paper\)"):
        run_campaign(short, 1, ("lqr", "flc"), workers=1, out_dir=tmp_path / "mixed", seed=1, progress=False,
                     controller_from=str(tmp_path / "{controller}.toml"))
    # a set that cannot fly there (the realistic BHOSM set takes the drogue's rate from the navigation
    # filter, which the paper's world does not run): one line naming the file
    with pytest.raises(ValueError, match="case2-moderate-real-bhosm-tuned cannot fly in case1-light") as err:
        run_campaign(short, 1, ("bhosm",), workers=1, out_dir=tmp_path / "mixed", seed=1, progress=False,
                     controller_from="case2-moderate-real-{controller}-tuned")
    assert "\n" not in str(err.value)
    assert not (tmp_path / "mixed").exists()
    # a paper-world scenario flown with a realistic tuned set (its 50 Hz rate and delay) is realistic
    out = run_campaign(short, 1, ("lqr",), workers=1, out_dir=tmp_path / "c", seed=1, progress=False,
                       controller_from="case2-moderate-real-{controller}-tuned")
    assert out["controller_from"] == {"lqr": "case2-moderate-real-lqr-tuned"}
    assert "- world: realistic" in (tmp_path / "c" / "summary.md").read_text()
