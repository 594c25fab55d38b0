"""Bad input never runs, and nothing is written where it should not be.

(a) Fuzzed scenario files: shipped scenarios mutated at random (keys deleted, values of every
type, NaN, inf, 1e300, huge lists, unknown keys, random names and bases) are either refused by
``load_scenario`` (or the trim check every command makes before running) with one line per
field naming it, or they run cleanly. The default test is quick (200 files, a handful run); the
big batch is run by hand::

    AARDOCK_FUZZ_N=2000 python -m pytest tests/test_bad_input.py -k big -s

and prints (and writes to $AARDOCK_FUZZ_REPORT, when set) the counts: refused, accepted,
accepted-and-run, exceptions, non-finite metrics.

(b) A table of bad command lines, each with its message and exit code; the scheduler addresses
that are not Dask schedulers (a silent accepting socket, an HTTP server) fail within seconds.

(c) Path traversal: a scenario whose name tries '../', a scenario file path with '..', an --out
that is a file, a result file that is a symbolic link out of --out, an existing result without
--force.
"""

from __future__ import annotations

import contextlib
import copy
import http.server
import io
import json
import math
import os
import re
import socket
import tempfile
import threading
import time
from collections import Counter
from pathlib import Path

import pytest
import tomli_w
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from aardock.cli import main
from aardock.control.registry import names as registry_names
from aardock.io.datafiles import read_data
from aardock.io.scenario import Scenario, load_scenario, scenario_names
from aardock.preflight import check_flight_condition

SECTIONS = tuple(Scenario.model_fields)


def _drop_none(d):
    if isinstance(d, dict):
        return {k: _drop_none(v) for k, v in d.items() if v is not None}
    if isinstance(d, (list, tuple)):
        return [_drop_none(v) for v in d]
    return d


# the shipped files as written (with base/reset) and two fully resolved ones
BASES = [read_data("scenarios", n) for n in scenario_names()] + [
    _drop_none(load_scenario(n).model_dump(mode="json")) for n in ("case1-light", "case2-moderate")]

SPECIAL = [math.nan, math.inf, -math.inf, 1e300, -1e300, -1, -1.0, 0, 0.0, 5e-324, 1e-300, 2**63, -(2**63),
           10**30, True, False, "", "x", "none", "light", "moderate", "../../etc/passwd", "a/b", "case1-light",
           "\x00\n\t", "é" * 3, [], {}, [0.0, 0.0, 0.0], [math.nan] * 3, [1.0] * 5, [1, "a", True], {"x": 1}]
_HUGE = {"list": lambda: [1.0] * 10_000, "strs": lambda: ["x"] * 5_000, "str": lambda: "a" * 100_000,
         "dict": lambda: {f"k{i}": "v" for i in range(2_000)}}
SCALARS = st.one_of(st.sampled_from(SPECIAL), st.floats(), st.integers(min_value=-2**70, max_value=2**70),
                    st.text(max_size=30), st.booleans())
VALUES = st.one_of(SCALARS, st.lists(SCALARS, max_size=6),
                   st.dictionaries(st.text(max_size=8), SCALARS, max_size=3),
                   st.sampled_from(sorted(_HUGE)).map(lambda k: _HUGE[k]()))
NAMES = st.one_of(st.sampled_from(["../evil", "../../etc/passwd", "a/b", "/abs", "..", ".hidden", "", "x" * 81,
                                   "ok-name", "a\x00b", "-rf", "C:\\x", "case1-light"]),
                  st.text(max_size=90))
FACTORS = [-1.0, 0.0, 1e-6, 0.5, 0.9, 1.1, 2.0, 10.0, 1e6, 1e300]


def _paths(d, prefix=()):
    for k, v in d.items():
        yield (*prefix, k)
        if isinstance(v, dict):
            yield from _paths(v, (*prefix, k))


def _get(d, path):
    for k in path:
        d = d[k]
    return d


def _set(d, path, value):
    _get(d, path[:-1])[path[-1]] = value


@st.composite
def mutated_scenarios(draw):
    """A shipped scenario mapping with one to four random mutations."""
    d = copy.deepcopy(draw(st.sampled_from(BASES)))
    for _ in range(draw(st.integers(1, 4))):
        op = draw(st.sampled_from(["delete", "set", "scale", "scale", "unknown", "name", "section", "base"]))
        paths = list(_paths(d))
        if op == "delete" and paths:
            path = draw(st.sampled_from(paths))
            del _get(d, path[:-1])[path[-1]]
        elif op == "set" and paths:
            _set(d, draw(st.sampled_from(paths)), draw(VALUES))
        elif op == "scale":
            nums = [p for p in paths if isinstance(_get(d, p), (int, float)) and not isinstance(_get(d, p), bool)]
            if nums:
                p = draw(st.sampled_from(nums))
                v = _get(d, p) * draw(st.sampled_from(FACTORS))
                _set(d, p, v if math.isfinite(v) else 1e300)
        elif op == "unknown":
            tables = [()] + [p for p in paths if isinstance(_get(d, p), dict)]
            _set(d, (*draw(st.sampled_from(tables)), draw(st.text(min_size=1, max_size=12))), draw(VALUES))
        elif op == "name":
            d["name"] = draw(NAMES)
        elif op == "section":
            d[draw(st.sampled_from(SECTIONS))] = draw(VALUES)
        elif op == "base":
            d["base"] = draw(st.one_of(st.sampled_from([*scenario_names(), "nope", "../nope.toml", "", "self.toml"]),
                                       VALUES))
            if draw(st.booleans()):
                d["reset"] = draw(st.one_of(st.lists(st.sampled_from(["flows.seed", "controller.gains", "timing",
                                                                      "nope.x", "name", ""]), max_size=3), VALUES))
    return d


_LINE = re.compile(r"^  (?P<loc>\S.*?): (?P<msg>\S.*)$")


def assert_names_a_field(msg: str) -> None:
    """The refusal names what is wrong: a header line, then one line per field ``  a.b.c: why``
    (a model-level line names a dotted field in its text); or one line naming base/reset/empty."""
    lines = msg.splitlines()
    assert lines and all(ln.strip() for ln in lines), msg
    if len(lines) == 1:
        assert re.search(r"\b(base|reset|empty|cycle)\b", lines[0]), msg
        return
    assert lines[0].endswith("is invalid:"), msg
    for ln in lines[1:]:
        if ln.startswith("  ... and "):
            continue
        m = _LINE.match(ln)
        assert m, (ln, msg)
        loc = m["loc"]
        if loc == "(scenario)":
            assert re.search(r"\b(" + "|".join(SECTIONS) + r")\.\w+", m["msg"]), (ln, msg)
        else:
            assert m["msg"] == "unknown key" or loc.split(".")[0] in SECTIONS, (ln, msg)


def _short(scn: Scenario) -> Scenario:
    """The scenario cut to a few seconds (at most 200 steps), tracking from half-way, hose settled
    for at most 2 s: cheap enough to run many."""
    dt = scn.timing.dt_s
    k = max(20, min(200, round(2.0 / dt)))
    dur = k * dt
    return scn.with_updates(timing={"duration_s": dur, "track_start_s": dur / 2, "metrics_start_s": dur / 2},
                            hose={"settle_s": min(scn.hose.settle_s, 2.0)})


def classify(raw: dict, folder: Path, run: bool) -> tuple[str, dict | None]:
    """('refused' | 'refused-preflight' | 'accepted' | 'run-completed' | 'run-diverged', metrics).
    Anything but a ValueError from the checks, or any exception from a run, fails the test; so
    do a refusal that names no field and a completed run with a non-finite metric."""
    path = folder / "fuzz.toml"
    path.write_text(tomli_w.dumps(raw), encoding="utf-8")
    try:
        scn = load_scenario(path)
    except ValueError as exc:
        assert_names_a_field(str(exc))
        return "refused", None
    try:
        check_flight_condition(scn)
    except ValueError as exc:
        msg = str(exc)
        assert ("tanker.altitude_m" in msg or "timing.hose_substeps" in msg) and "\n" not in msg, msg
        return "refused-preflight", None
    if not run:
        return "accepted", None
    from aardock.io.results import metrics_of
    from aardock.sim import simulate

    res = simulate(_short(scn))
    m = metrics_of(res)
    if res.diverged:
        assert res.reason.startswith("diverged at t ="), res.reason
        return "run-diverged", m
    bad = [k for k in ("R_max_m", "time_outside_R0_s", "itae_y", "itae_z", "itae_vk") if not math.isfinite(m[k])]
    assert not bad, (bad, m)
    return "run-completed", m


QUICK = Counter()
RUN_IN_QUICK = 5  # accepted files actually run by the quick test


@settings(max_examples=200, deadline=None, derandomize=True, database=None,
          suppress_health_check=[HealthCheck.too_slow, HealthCheck.data_too_large])
@given(raw=mutated_scenarios())
def test_mutated_scenario_files_are_refused_naming_a_field_or_run_cleanly(raw):
    with tempfile.TemporaryDirectory() as d:
        run = QUICK["run"] < RUN_IN_QUICK
        outcome, _ = classify(raw, Path(d), run=run)
    QUICK[outcome] += 1
    if outcome.startswith("run-"):
        QUICK["run"] += 1


def test_the_quick_fuzz_saw_both_refused_and_accepted_files():
    # runs after the fuzz test (same module, file order): the mutations reach both outcomes
    if not QUICK:
        pytest.skip("the fuzz test did not run in this session")
    print(dict(QUICK))
    assert QUICK["refused"] > 20 and QUICK["run"] >= 1, QUICK


@pytest.mark.skipif(not os.environ.get("AARDOCK_FUZZ_N"), reason="big batch: set AARDOCK_FUZZ_N=2000 to run it")
def test_big_fuzz_batch():
    n = int(os.environ["AARDOCK_FUZZ_N"])
    counts = Counter()
    errors = []

    @settings(max_examples=n, deadline=None, database=None,
              suppress_health_check=list(HealthCheck))
    @given(raw=mutated_scenarios())
    def one(raw):
        counts["files"] += 1
        with tempfile.TemporaryDirectory() as d:
            try:
                outcome, _ = classify(raw, Path(d), run=True)
            except AssertionError as exc:  # a finite-metrics or message check that failed
                counts["non-finite metrics" if "R_max_m" in str(exc) or "itae" in str(exc) else "bad messages"] += 1
                errors.append(repr(exc)[:500])
                return
            except Exception as exc:  # noqa: BLE001 - counted, and the test fails below
                counts["exceptions"] += 1
                errors.append(f"{type(exc).__name__}: {exc}"[:500] + " <- " + json.dumps(raw, default=str)[:1500])
                return
        counts[outcome] += 1

    t0 = time.perf_counter()
    one()
    report = {"files": counts["files"], "refused": counts["refused"] + counts["refused-preflight"],
              "refused_by_validation": counts["refused"], "refused_by_preflight": counts["refused-preflight"],
              "accepted": counts["run-completed"] + counts["run-diverged"] + counts["exceptions"]
              + counts["non-finite metrics"],
              "accepted_and_run": counts["run-completed"] + counts["run-diverged"],
              "run_completed": counts["run-completed"], "run_diverged": counts["run-diverged"],
              "exceptions": counts["exceptions"], "non_finite_metrics": counts["non-finite metrics"],
              "bad_messages": counts["bad messages"], "seconds": round(time.perf_counter() - t0, 1),
              "first_errors": errors[:10]}
    print(json.dumps(report, indent=2))
    if os.environ.get("AARDOCK_FUZZ_REPORT"):
        Path(os.environ["AARDOCK_FUZZ_REPORT"]).write_text(json.dumps(report, indent=2))
    assert counts["exceptions"] == 0 and counts["non-finite metrics"] == 0 and counts["bad messages"] == 0, report


# ---- (b) bad command lines -------------------------------------------------------------------------


@pytest.fixture(scope="module")
def silent_port():
    """A port that accepts connections and never says anything."""
    s = socket.socket()
    s.bind(("127.0.0.1", 0))
    s.listen(8)
    yield s.getsockname()[1]
    s.close()


@pytest.fixture(scope="module")
def http_port():
    """A tiny HTTP server (in a thread): it answers requests, never a Dask handshake."""
    srv = http.server.ThreadingHTTPServer(("127.0.0.1", 0), http.server.SimpleHTTPRequestHandler)
    th = threading.Thread(target=srv.serve_forever, daemon=True)
    th.start()
    yield srv.server_address[1]
    srv.shutdown()
    srv.server_close()


@pytest.fixture(scope="module")
def files(tmp_path_factory):
    d = tmp_path_factory.mktemp("bad")
    (d / "a-file").write_text("not a folder\n")
    (d / "junk.toml").write_bytes(bytes(range(256)) * 4)
    (d / "junk.bin").write_bytes(b"\x89PNG\r\n\x1a\n" + bytes(200))
    (d / "junk.nc").write_bytes(b"\x89HDF\r\n\x1a\n" + bytes(range(256)))
    (d / "evil.toml").write_text('base = "case1-light"\nname = "../evil"\n')
    (d / "rev.toml").write_text("[dispersions]\ntanker_mass_kg = [120000.0, 70000.0]\n")
    (d / "big.toml").write_text("[dispersions]\nturbulence_sigma_mps = [0.5, 300.0]\n")
    (d / "navrate.toml").write_text('base = "case1-light"\n[controller.gains]\ndrogue_rate = "navigation"\n')
    (d / "navacc.toml").write_text('base = "case1-light"\n[controller.gains]\ndrogue_accel = "navigation"\n')
    (d / "navmode.toml").write_text('base = "case1-light-real"\n[navigation]\ndrogue_mode_radps = [0.0, 1.0, 2.0]\n')
    (d / "aided.toml").write_text('base = "case1-light"\n[navigation]\nvelocity_crossover_radps = 1.0\n')
    (d / "posgain.toml").write_text('base = "case1-light-real"\n[navigation]\nposition_crossover_radps = 10.0\n'
                                    '[sensors.ins_position]\nrate_hz = 1.0\n')
    (d / "aidedheld.toml").write_text('base = "case1-light-real"\n[navigation]\nvelocity_crossover_radps = 1.0\n'
                                      '[sensors.imu_accel]\nrate_hz = 25.0\n')
    (d / "aidedgain.toml").write_text('base = "case1-light-real"\n[navigation]\nvelocity_crossover_radps = 10.0\n'
                                      '[sensors.ins_velocity]\nrate_hz = 1.0\n')
    (d / "ffmodel.toml").write_text('base = "case2-moderate"\n[controller.gains]\nfeedforward = 0.5\n')
    (d / "pointing.toml").write_text('base = "case2-moderate-real"\n[controller.gains]\nsideslip_pointing = 2.0\n')
    (d / "accel.toml").write_text('base = "case1-light-real"\n[sensors.imu_accel]\nbias = [0.1, 0.0, 200.0]\n')
    (d / "longstep.toml").write_text('base = "case2-moderate"\n[timing]\ndt_s = 0.1\n')
    (d / "finehose.toml").write_text('base = "case2-moderate"\n[hose]\nn_links = 400\n')
    (d / "slow.toml").write_text('base = "case1-light"\n[tanker]\naltitude_m = 12000\nspeed_mps = 100\n')
    return d


def _run_main(argv):
    out, err = io.StringIO(), io.StringIO()
    with contextlib.redirect_stdout(out), contextlib.redirect_stderr(err):
        try:
            rc = main(argv)
        except SystemExit as exc:  # argparse
            rc = exc.code
    return rc, out.getvalue(), err.getvalue()


BAD_LINES = [
    # (id, argv with {d} the files folder, {silent}/{http} the ports; expected stderr fragments; exit code)
    ("compare-empty-controllers", ["compare", "case1-light", "--controllers", "", "--out", "{d}/o1"],
     ["--controllers", "at least one"], 2),
    ("campaign-comma-controllers", ["campaign", "case1-light", "--runs", "2", "--controllers", ",", "--out", "{d}/o2"],
     ["--controllers", "at least one"], 2),
    ("campaign-unknown-controller", ["campaign", "case1-light", "--runs", "2", "--controllers", "pid",
                                     "--out", "{d}/o2"],
     ["--controllers", "'pid'", "allowed: " + ", ".join(registry_names())], 2),
    ("missing-dispersions", ["campaign", "case1-light", "--runs", "2", "--dispersions", "{d}/none.toml",
                             "--out", "{d}/o3"], ["--dispersions", "none.toml", "does not exist"], 2),
    ("reversed-dispersion-range", ["campaign", "case1-light", "--runs", "2", "--dispersions", "{d}/rev.toml",
                                   "--out", "{d}/o3"], ["tanker_mass_kg", "low <= high"], 2),
    ("dispersion-beyond-scenario-bounds", ["campaign", "case1-light", "--runs", "2", "--dispersions",
                                           "{d}/big.toml", "--out", "{d}/o3"],
     ["turbulence_sigma_mps", "300", "flows.turbulence_sigma_mps"], 2),
    ("campaign-negative-seed", ["campaign", "case1-light", "--runs", "2", "--seed", "-1", "--out", "{d}/o4"],
     ["--seed", ">= 0", "'-1'"], 2),
    ("campaign-fractional-seed", ["campaign", "case1-light", "--runs", "2", "--seed", "1.5", "--out", "{d}/o4"],
     ["--seed", "integer"], 2),
    ("campaign-zero-runs", ["campaign", "case1-light", "--runs", "0", "--out", "{d}/o4"], ["--runs", ">= 1"], 2),
    ("campaign-zero-workers", ["campaign", "case1-light", "--runs", "2", "--workers", "0", "--out", "{d}/o4"],
     ["--workers", ">= 1"], 2),
    ("campaign-bad-batch", ["campaign", "case1-light", "--runs", "2", "--batch", "ten", "--out", "{d}/o4"],
     ["--batch", "integer"], 2),
    ("campaign-controller-from-without-slot", ["campaign", "case1-light-real", "--runs", "2", "--controllers",
     "bhosm,lqr", "--controller-from", "case2-moderate-real-bhosm-tuned", "--out", "{d}/o4"],
     ["--controller-from", "{controller}"], 2),
    ("campaign-controller-from-unknown", ["campaign", "case1-light-real", "--runs", "2", "--controller-from",
     "nothere-{{controller}}", "--out", "{d}/o4"], ["--controller-from", "nothere-bhosm"], 2),
    ("campaign-controller-from-other-controller", ["campaign", "case1-light-real", "--runs", "2", "--controllers",
     "bhosm", "--controller-from", "case2-moderate-real-lqr-tuned", "--out", "{d}/o4"],
     ["--controller-from", "gains for lqr, not bhosm"], 2),
    ("run-huge-duration", ["run", "case1-light", "--duration-s", "1e9", "--out", "{d}/o5"],
     ["--duration-s", "3600"], 2),
    ("run-nan-duration", ["run", "case1-light", "--duration-s", "nan", "--out", "{d}/o5"],
     ["--duration-s", "finite"], 2),
    ("drogue-tiny-duration", ["drogue", "case1-light", "--duration-s", "0.01"], ["--duration-s", "ten steps"], 2),
    ("run-negative-seed", ["run", "case1-light", "--seed", "-3", "--out", "{d}/o5"], ["--seed", ">= 0"], 2),
    ("run-out-is-a-file", ["run", "case1-light", "--out", "{d}/a-file"], ["--out", "a-file", "existing file"], 2),
    ("run-out-through-a-file", ["run", "case1-light", "--out", "{d}/a-file/sub"],
     ["--out", "a-file is an existing file"], 2),
    ("compare-out-is-a-file", ["compare", "case1-light", "--out", "{d}/a-file"], ["--out", "existing file"], 2),
    ("campaign-out-is-a-file", ["campaign", "case1-light", "--runs", "1", "--out", "{d}/a-file"],
     ["--out", "existing file"], 2),
    ("unknown-scenario", ["run", "case9", "--out", "{d}/o6"], ["unknown scenario 'case9'", "case1-light"], 2),
    ("binary-scenario-file", ["run", "{d}/junk.toml", "--out", "{d}/o6"], ["junk.toml", "not valid TOML"], 2),
    ("binary-file-not-toml", ["scenario", "check", "{d}/junk.bin"], ["junk.bin", ".toml"], 2),
    ("tune-negative-validate-runs", ["tune", "case1-light", "--controller", "flc", "--budget", "2",
                                     "--validate-runs", "-1", "--out", "{d}/t.toml"], ["--validate-runs", ">= 0"], 2),
    ("drogue-rate-without-filter", ["run", "{d}/navrate.toml", "--out", "{d}/o6"],
     ["drogue_rate", "navigation.filter = 'kalman'"], 2),
    ("drogue-accel-without-filter", ["run", "{d}/navacc.toml", "--out", "{d}/o6"],
     ["drogue_accel = 'navigation' needs navigation.filter = 'kalman'"], 2),
    ("drogue-mode-not-positive", ["run", "{d}/navmode.toml", "--out", "{d}/o6"],
     ["navmode.toml is invalid", "drogue_mode_radps = [0.0, 1.0, 2.0] must be three values in (0, 20] rad/s"], 2),
    ("aided-velocity-without-filter", ["run", "{d}/aided.toml", "--out", "{d}/o6"],
     ["aided.toml is invalid", "velocity_crossover_radps = 1 needs filter = \"kalman\""], 2),
    ("feedforward-weight-with-model-derivatives", ["run", "{d}/ffmodel.toml", "--out", "{d}/o6"],
     ["ffmodel.toml is invalid", "feedforward = 0.5", "derivatives = 'model'"], 2),
    ("sideslip-pointing-beyond-one", ["run", "{d}/pointing.toml", "--out", "{d}/o6"],
     ["pointing.toml is invalid", "sideslip_pointing"], 2),
    ("aided-velocity-held-accelerometers", ["run", "{d}/aidedheld.toml", "--out", "{d}/o6"],
     ["aidedheld.toml is invalid", "sensors.imu_accel", "at the filter's step", "rate_hz = 25.0"], 2),
    ("aided-velocity-gain-too-high", ["run", "{d}/aidedgain.toml", "--out", "{d}/o6"],
     ["aidedgain.toml is invalid", "velocity_crossover_radps = 10", "correction gain of 10", "must be < 1"], 2),
    ("position-filter-gain-too-high", ["run", "{d}/posgain.toml", "--out", "{d}/o6"],
     ["posgain.toml is invalid", "position_crossover_radps = 10", "correction gain of 10", "must be < 1"], 2),
    ("accelerometer-bias-out-of-range", ["run", "{d}/accel.toml", "--out", "{d}/o6"],
     ["accel.toml is invalid", "imu_accel", "bias must be within +-100"], 2),
    # inside their declared ranges, but the hose's RK4 substep is unstable (it used to blow up in the settling)
    ("hose-step-too-long", ["run", "{d}/longstep.toml", "--out", "{d}/o6"],
     ["longstep.toml is invalid: timing.dt_s = 0.1 s", "timing.hose_substeps = 1", "hose_substeps >= 3"], 2),
    ("hose-links-too-fine", ["run", "{d}/finehose.toml", "--out", "{d}/o6"],
     ["hose.n_links = 400", "hose_substeps >= 12"], 2),
    # trims, but at an angle of attack beyond the cascade's limit: it diverged within seconds
    ("trim-beyond-alpha-limit", ["run", "{d}/slow.toml", "--out", "{d}/o6"],
     ["slow.toml is invalid: tanker.altitude_m = 12000.0 m", "alpha = 15.98 deg",
      "controller.gains.alpha_max_deg = 15"], 2),
    # campaign and tune hand the scenario to the library: the error still names the argument
    ("campaign-trim-beyond-alpha-limit", ["campaign", "{d}/slow.toml", "--runs", "1", "--out", "{d}/o7"],
     ["slow.toml is invalid: tanker.altitude_m = 12000.0 m", "alpha = 15.98 deg"], 2),
    ("tune-trim-beyond-alpha-limit", ["tune", "{d}/slow.toml", "--controller", "flc", "--budget", "2",
                                      "--out", "{d}/t.toml"], ["slow.toml is invalid: tanker.altitude_m"], 2),
    ("tune-also-trim-beyond-alpha-limit", ["tune", "case1-light", "--controller", "flc", "--budget", "2",
                                           "--also-train-on", "{d}/slow.toml", "--out", "{d}/t.toml"],
     ["slow.toml is invalid: tanker.altitude_m"], 2),
    # a name that does not load is the library's to report, under its own option
    ("tune-also-unknown", ["tune", "case1-light", "--controller", "flc", "--budget", "2",
                           "--also-train-on", "nosuch", "--out", "{d}/t.toml"], ["--also-train-on 'nosuch'"], 2),
    ("tune-also-empty-name", ["tune", "case1-light", "--controller", "flc", "--budget", "2",
                              "--also-train-on", "case2-moderate,", "--out", "{d}/t.toml"],
     ["--also-train-on", "empty scenario name"], 2),
    ("tune-calm-with-turbulence", ["tune", "case1-light", "--controller", "flc", "--budget", "2",
                                   "--calm-on", "case1-light-mil", "--out", "{d}/t.toml"],
     ["--calm-on 'case1-light-mil': its flows.turbulence is", 'turbulence = "none"'], 2),
    ("tune-calm-other-world", ["tune", "case1-light", "--controller", "flc", "--budget", "2",
                               "--calm-on", "still-air-real", "--out", "{d}/t.toml"],
     ["--calm-on 'still-air-real': its world is 'realistic'"], 2),
    ("tune-calm-unknown", ["tune", "case1-light", "--controller", "flc", "--budget", "2",
                           "--calm-on", "nosuch", "--out", "{d}/t.toml"], ["--calm-on 'nosuch'"], 2),
    ("tune-calm-trim-beyond-alpha-limit", ["tune", "case1-light", "--controller", "flc", "--budget", "2",
                                           "--calm-on", "{d}/slow.toml", "--out", "{d}/t.toml"],
     ["slow.toml is invalid: tanker.altitude_m"], 2),
    ("tune-calm-runs-without-calm-on", ["tune", "case1-light", "--controller", "flc", "--budget", "2",
                                        "--calm-runs", "3", "--out", "{d}/t.toml"],
     ["--calm-runs 3 needs --calm-on"], 2),
    ("tune-calm-runs-out-of-range", ["tune", "case1-light-real", "--controller", "flc", "--budget", "2",
                                     "--calm-on", "still-air-real", "--calm-runs", "0", "--out", "{d}/t.toml"],
     ["--calm-runs", ">= 1 and <= 200"], 2),
    ("compare-a-docking-scenario", ["compare", "case1-light-dock", "--out", "{d}/o6"],
     ["docking.enabled = true", "aardock dock case1-light-dock"], 2),
    ("missing-scenario-file", ["run", "{d}/missing.toml", "--out", "{d}/o6"], ["missing.toml", "does not exist"], 2),
    ("scenario-name-traversal", ["run", "{d}/evil.toml", "--out", "{d}/o6"], ["evil.toml", "name"], 2),
    ("binary-run-file", ["plot", "{d}/junk.nc"], ["junk.nc", "not a readable netCDF"], 2),
    ("binary-run-file-as-scenario", ["run", "{d}/junk.nc", "--out", "{d}/o6"], ["junk.nc", "netCDF"], 2),
    ("bad-wind", ["trim", "--wind-ned-mps", "1,2"], ["--wind-ned-mps"], 2),
    ("unknown-option", ["run", "case1-light", "--colour", "red"],
     ["aardock run: unrecognized arguments", "--colour", "see aardock run --help"], 2),
    ("tune-validate-top-above-budget", ["tune", "case1-light", "--controller", "flc", "--budget", "2",
                                        "--validate-runs", "2", "--validate-top", "5", "--out", "{d}/t.toml"],
     ["--validate-top 5 must be <= --budget 2"], 2),
    ("trim-speed-out-of-range", ["trim", "--speed-mps", "0"], ["--speed-mps", "(0, 400]"], 2),
    ("malformed-scheduler", ["campaign", "case1-light", "--runs", "1", "--scheduler", "tcp://no port:x",
                             "--out", "{d}/o7"], ["--scheduler", "tcp://HOST:PORT"], 2),
    ("http-url-scheduler", ["campaign", "case1-light", "--runs", "1", "--scheduler", "http://127.0.0.1:8787",
                            "--out", "{d}/o7"], ["--scheduler", "http://", "not supported"], 2),
    ("closed-port-scheduler", ["campaign", "case1-light", "--runs", "1", "--scheduler", "tcp://127.0.0.1:9",
                               "--scheduler-timeout-s", "2", "--out", "{d}/o7"],
     ["--scheduler", "connection refused"], 2),
    ("silent-socket-scheduler", ["campaign", "case1-light", "--runs", "1", "--scheduler", "tcp://127.0.0.1:{silent}",
                                 "--scheduler-timeout-s", "2", "--out", "{d}/o7"],
     ["--scheduler", "no Dask scheduler answered within 2 s", "no Dask handshake"], 2),
    ("http-server-scheduler", ["campaign", "case1-light", "--runs", "1", "--scheduler", "tcp://127.0.0.1:{http}",
                               "--scheduler-timeout-s", "2", "--out", "{d}/o7"],
     ["--scheduler", "no Dask scheduler answered within 2 s"], 2),
]


@pytest.mark.parametrize("argv, fragments, code", [c[1:] for c in BAD_LINES], ids=[c[0] for c in BAD_LINES])
def test_a_bad_command_line_is_one_line_and_exit_2(argv, fragments, code, files, silent_port, http_port):
    argv = [a.format(d=files, silent=silent_port, http=http_port) for a in argv]
    before = sorted(p.name for p in files.iterdir())
    t0 = time.perf_counter()
    rc, out, err = _run_main(argv)
    elapsed = time.perf_counter() - t0
    assert rc == code, (rc, err)
    err = err.strip()
    assert err.startswith("error: ") and "\n" not in err and "Traceback" not in err, err
    for f in fragments:
        assert f in err, (f, err)
    assert elapsed < 10, elapsed  # the scheduler cases too: within the 2 s timeout plus start-up
    assert sorted(p.name for p in files.iterdir()) == before  # nothing written, no --out folder made


def test_drogue_with_a_duration_shorter_than_the_metrics_window_works():
    rc, out, err = _run_main(["drogue", "case1-light", "--duration-s", "20", "--json"])
    assert rc == 0, err
    o = json.loads(out)
    assert o["duration_s"] == pytest.approx(20.0) and o["window_s"][1] == pytest.approx(20.0)
    assert 0 < o["y_range_m"] < 3


def test_debug_shows_the_traceback_and_still_exits_2(files):
    rc, _, err = _run_main(["--debug", "run", str(files / "junk.toml"), "--out", str(files / "o8")])
    assert rc == 2 and "Traceback" in err and err.strip().splitlines()[-1].startswith("error: ")
    rc, _, err = _run_main(["run", str(files / "junk.toml"), "--debug", "--out", str(files / "o8")])
    assert rc == 2 and "Traceback" in err  # accepted after the command as well


def test_an_unexpected_exception_is_one_line_too(monkeypatch, capsys):
    import aardock.cli as cli

    def boom(args):
        raise KeyError("no such thing\nsecond line")

    monkeypatch.setattr(cli, "cmd_trim", boom)
    assert main(["trim"]) == 2
    err = capsys.readouterr().err.strip()
    assert err.startswith("error: KeyError:") and "\n" not in err and "--debug" in err, err


def test_a_multi_field_refusal_is_one_line_naming_each_field(tmp_path, capsys):
    p = tmp_path / "two.toml"
    p.write_text('base = "case1-light"\nname = "two"\n[timing]\ndt_s = "fast"\n[flows]\nseed = -1\n')
    assert main(["scenario", "check", str(p)]) == 2
    err = capsys.readouterr().err.strip()
    assert "\n" not in err and "timing" in err and "flows.seed" in err and "two.toml" in err, err


# ---- (c) path traversal and overwriting ------------------------------------------------------------

SHORT = ('base = "case1-light"\nname = "{name}"\n'
         "[timing]\nduration_s = 3.0\ntrack_start_s = 1.0\nmetrics_start_s = 1.0\n")


def test_a_scenario_name_with_separators_is_refused_naming_the_field(tmp_path):
    for bad in ("../evil", "../../etc/x", "a/b", "..", ".hidden", "x" * 81):
        p = tmp_path / "n.toml"
        p.write_text(SHORT.format(name=bad.replace("\\", "\\\\")))
        with pytest.raises(ValueError, match=r"(?m)^  name: "):
            load_scenario(p)


def test_a_scenario_path_with_dotdot_writes_inside_out_named_after_the_scenario(tmp_path):
    (tmp_path / "sub").mkdir()
    (tmp_path / "scn.toml").write_text(SHORT.format(name="dotdot"))
    out = tmp_path / "deep" / "out"
    rc, o, err = _run_main(["run", str(tmp_path / "sub" / ".." / "scn.toml"), "--out", str(out), "--json"])
    assert rc == 0, err
    result = Path(json.loads(o)["result_file"])
    assert result.parent == out.resolve() and result.name == "dotdot-bhosm-seed1.nc"
    assert sorted(p.name for p in tmp_path.iterdir()) == ["deep", "scn.toml", "sub"]


def test_file_names_are_sanitised_and_kept_inside_the_folder(tmp_path):
    from aardock.io.paths import inside, safe_name
    from aardock.io.results import result_name

    for bad in ("../../evil", "a/b\\c", "..", "/abs/x", "x" * 500, "\x00\n"):
        n = safe_name(bad)
        assert "/" not in n and "\\" not in n and ".." not in n and 0 < len(n) <= 120 and not n.startswith(".")
    assert result_name("../../evil", "my/ctrl", 3) == "_._evil-my_ctrl-seed3.nc"
    with pytest.raises(ValueError, match="outside the output folder"):
        inside(tmp_path, "../x.nc")
    with pytest.raises(ValueError, match="outside the output folder"):
        inside(tmp_path, "/etc/passwd")
    (tmp_path / "link.nc").symlink_to(tmp_path.parent / "elsewhere.nc")
    with pytest.raises(ValueError, match="outside the output folder"):
        inside(tmp_path, "link.nc")


def test_an_existing_result_is_kept_without_force_and_a_link_out_is_never_followed(tmp_path):
    (tmp_path / "scn.toml").write_text(SHORT.format(name="keep"))
    out = tmp_path / "out"
    argv = ["run", str(tmp_path / "scn.toml"), "--out", str(out)]
    assert _run_main(argv)[0] == 0
    target = out / "keep-bhosm-seed1.nc"
    stamp = target.stat().st_mtime_ns
    rc, _, err = _run_main(argv)
    assert rc == 2 and "keep-bhosm-seed1.nc exists" in err and "--force" in err and "\n" not in err.strip()
    assert target.stat().st_mtime_ns == stamp
    assert _run_main([*argv, "--force"])[0] == 0 and target.stat().st_mtime_ns != stamp
    # a result file that is a link out of --out is refused, with --force too; its target is untouched
    victim = tmp_path / "victim.nc"
    victim.write_text("mine\n")
    target.unlink()
    target.symlink_to(victim)
    rc, _, err = _run_main([*argv, "--force"])
    assert rc == 2 and "outside the output folder" in err
    assert victim.read_text() == "mine\n"
    assert not [p for p in out.iterdir() if p.name.endswith(".tmp")]


def test_write_result_refuses_to_overwrite_unless_asked(tmp_path, short_light):
    from aardock.io.results import metrics_of, write_result
    from aardock.sim import simulate

    res = simulate(short_light.with_updates(timing={"duration_s": 3.0, "track_start_s": 1.0,
                                                    "metrics_start_s": 1.0}), "flc")
    p = write_result(res, tmp_path, metrics_of(res))
    with pytest.raises(ValueError, match="exists; pass overwrite=True"):
        write_result(res, tmp_path, metrics_of(res))
    assert write_result(res, tmp_path, metrics_of(res), overwrite=True) == p
    with pytest.raises(ValueError, match="existing file"):
        write_result(res, p, metrics_of(res))  # out_dir is a file


def test_an_unwritable_out_is_refused_before_any_work(tmp_path):
    if os.geteuid() == 0:
        pytest.skip("root writes into read-only folders")
    ro = tmp_path / "ro"
    ro.mkdir()
    ro.chmod(0o500)
    try:
        rc, _, err = _run_main(["run", "case1-light", "--out", str(ro)])
        assert rc == 2 and "--out" in err and "not writable" in err
    finally:
        ro.chmod(0o700)


def test_compare_refuses_to_overwrite_its_files_without_force(tmp_path):
    out = tmp_path / "cmp"
    out.mkdir()
    (out / "summary.md").write_text("# mine\n")
    (tmp_path / "scn.toml").write_text(SHORT.format(name="cmp"))
    rc, _, err = _run_main(["compare", str(tmp_path / "scn.toml"), "--controllers", "flc", "--out", str(out)])
    assert rc == 2 and "summary.md exists" in err and "--force" in err
    assert sorted(p.name for p in out.iterdir()) == ["summary.md"]  # nothing ran, nothing written
