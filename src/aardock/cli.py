"""Command line: ``aardock trim | drogue | run | dock | compare | plot | campaign | tune | scenario``.

Heavy modules (the simulation, xarray, matplotlib, dask, pandas) are imported inside the
commands: ``aardock --help``, ``scenario list/show/check`` and ``trim`` import none of xarray,
pandas, matplotlib or dask.

Every mistake (a bad argument, a bad scenario, an unusable --out, a file that would be
overwritten without --force, any exception) ends as one line ``error: ...`` on stderr and exit
code 2; ``--debug`` (anywhere on the line) adds the traceback. Everything a command can check is
checked before any simulation: the scenario, the options, the output folder (a writable folder)
and the files it would write (an existing one is replaced only with --force).
"""

from __future__ import annotations

import argparse
import json
import math
import shlex
import sys


def _finite(obj):
    """JSON-safe copy: non-finite floats become null (strict JSON has no NaN or Infinity)."""
    if isinstance(obj, dict):
        return {k: _finite(v) for k, v in obj.items()}
    if isinstance(obj, (list, tuple)):
        return [_finite(v) for v in obj]
    if isinstance(obj, float) and not math.isfinite(obj):
        return None
    return obj


def _print(obj, as_json: bool, human) -> None:
    if as_json:
        print(json.dumps(_finite(obj), indent=2, default=float))
    else:
        human(obj)


def cmd_trim(args) -> int:
    from .receiver.trim import TrimError, trim_level

    wind = _wind(args.wind_ned_mps)
    try:
        tr = trim_level(args.aircraft, args.altitude_m, args.speed_mps, wind_ned_mps=wind,
                        density_model=1 if args.density == "exponential" else 0)
    except TrimError as exc:
        where = f"--altitude-m {args.altitude_m:g} and --speed-mps {args.speed_mps:g}: "
        _print({"error": where + str(exc), "residual": exc.residual}, args.json,
               lambda o: print(f"error: {o['error']}", file=sys.stderr))
        return 2
    rep = tr.as_report()
    rep["aircraft"] = args.aircraft

    def human(o):
        print(f"Trim of {o['aircraft']} at {o['altitude_m']:.0f} m, {o['speed_mps']:.1f} m/s ground speed")
        for k in ("alpha", "beta", "theta", "psi", "elevator", "aileron", "rudder"):
            print(f"  {k:<9} {o[k + '_deg']:9.4f} deg")
        print(f"  throttle  {o['throttle']:9.4f}  (fraction of Tmax)")
        print(f"  residual  {o['residual']:9.2e}")

    _print(rep, args.json, human)
    return 0


def _wind(text: str) -> tuple[float, float, float]:
    try:
        wind = tuple(float(v) for v in str(text).split(","))
    except ValueError:
        wind = ()
    if len(wind) != 3 or not all(math.isfinite(v) and abs(v) <= 50.0 for v in wind):
        raise ValueError(f"--wind-ned-mps {text!r}: give three finite numbers north,east,down in m/s, each "
                         "within +-50, e.g. --wind-ned-mps 0,5,0")
    return wind


def _first_line(exc: BaseException) -> str:
    text = str(exc).strip()
    return text.splitlines()[0] if text else type(exc).__name__


def _is_run_file(name) -> bool:
    return str(name).endswith(".nc")


def _open_run(path):
    """The Dataset of a run file, loaded into memory and closed; ValueError (one line) when the file
    is missing, not netCDF, or not written by aardock (``results.write_result``)."""
    from pathlib import Path

    import xarray as xr

    p = Path(path)
    if not p.is_file():
        raise ValueError(f"run file {path} does not exist")
    import warnings

    try:
        with warnings.catch_warnings():  # a foreign file's reader warnings: the one-line error says it all
            warnings.simplefilter("ignore")
            with xr.open_dataset(p, engine="h5netcdf") as ds:
                ds = ds.load()
    except Exception as exc:  # any reader failure: not a netCDF file we can read
        raise ValueError(f"{path} is not a readable netCDF run file ({_first_line(exc)})") from None
    missing = [a for a in ("scenario_json", "controller") if a not in ds.attrs]
    if missing:
        raise ValueError(f"{path} is not an aardock run file (no {' or '.join(missing)} attribute)")
    return ds


def _stored_scenario(ds, path):
    """The fully resolved scenario stored in a run file (errors name its fields, on one line)."""
    import json

    from .io.scenario import validate_scenario

    try:
        raw = json.loads(ds.attrs["scenario_json"])
    except (TypeError, ValueError) as exc:
        raise ValueError(f"{path}: its stored scenario is not JSON ({_first_line(exc)})") from None
    try:
        return validate_scenario(raw, "its stored scenario")
    except ValueError as exc:
        lines = [line.strip() for line in str(exc).splitlines()]
        raise ValueError(f"{path}: {lines[0]} {'; '.join(lines[1:])}".rstrip()) from None


def _load_any(name):
    """(Scenario, run Dataset or None) of a shipped name, a .toml path or a run file (.nc)."""
    if _is_run_file(name):
        ds = _open_run(name)
        return _stored_scenario(ds, name), ds
    from .io.scenario import load_scenario

    return load_scenario(name), None


def _with_duration(scn, duration_s: float):
    """scn with timing.duration_s replaced; one-line errors naming --duration-s."""
    t = scn.timing
    d = float(duration_s)
    if not (math.isfinite(d) and d > 0):
        raise ValueError(f"--duration-s {duration_s} must be a finite number > 0")
    if d <= t.metrics_start_s or d <= t.track_start_s:
        raise ValueError(f"--duration-s {d:g} must be > timing.metrics_start_s ({t.metrics_start_s:g} s) and "
                         f"timing.track_start_s ({t.track_start_s:g} s) of scenario {scn.name}")
    n = d / t.dt_s
    if abs(n - round(n)) > 1e-9 * max(1.0, n):
        raise ValueError(f"--duration-s {d:g} is not a whole number of steps of timing.dt_s = {t.dt_s:g} s")
    try:
        return scn.with_updates(timing={"duration_s": d})
    except ValueError as exc:
        detail = " ".join(line.strip() for line in str(exc).splitlines()[1:]) or _first_line(exc)
        raise ValueError(f"--duration-s {d:g}: {detail}") from None


def _scenario(args, duration: bool = True):
    """The scenario of args.scenario (name, .toml or run file) with --seed and, if duration,
    --duration-s applied; returns (Scenario, run Dataset or None)."""
    scn, ds = _load_any(args.scenario)
    if getattr(args, "seed", None) is not None:
        scn = scn.with_updates(flows={"seed": args.seed})
    if duration and getattr(args, "duration_s", None) is not None:
        scn = _with_duration(scn, args.duration_s)
    return scn, ds


def _drogue_duration(scn, duration_s) -> float:
    """The drogue run's duration: the scenario's, or --duration-s checked (finite, at least ten
    steps, at most 3600 s, and valid as the scenario's duration when longer than it)."""
    if duration_s is None:
        return scn.timing.duration_s
    d = float(duration_s)
    dt = scn.timing.dt_s
    if not (math.isfinite(d) and 10 * dt <= d <= 3600.0):
        raise ValueError(f"--duration-s {duration_s:g} must be a finite number of seconds in [{10 * dt:g}, 3600] "
                         f"(at least ten steps of timing.dt_s = {dt:g} s)")
    if d > scn.timing.duration_s:  # the gust field is made for the longer run
        try:
            scn.with_updates(timing={"duration_s": d})
        except ValueError as exc:
            detail = " ".join(line.strip() for line in str(exc).splitlines()[1:]) or _first_line(exc)
            raise ValueError(f"--duration-s {d:g}: {detail}") from None
    return d


def cmd_drogue(args) -> int:
    from .sim import drogue_statistics, simulate_drogue

    # the drogue-alone run takes its own duration (shorter than the metrics window is allowed)
    scn, _ = _scenario(args, duration=False)
    duration = _drogue_duration(scn, args.duration_s)
    d = simulate_drogue(scn, duration)
    t_end = float(d["t"][-1])
    t0 = scn.timing.metrics_start_s if t_end > scn.timing.metrics_start_s + 10 else 0.3 * t_end
    out = {"scenario": scn.name, "duration_s": float(d["t"][-1]), "diverged": d["diverged"],
           **drogue_statistics(d["t"], d["drogue"], t0)}
    out["settled_drogue_m"] = [float(v) for v in d["setup"].drogue_settled]

    def human(o):
        print(f"Drogue alone in {o['scenario']} ({o['window_s'][0]:.0f}-{o['window_s'][1]:.0f} s):")
        print(f"  y range {o['y_range_m']:.3f} m, z range {o['z_range_m']:.3f} m")
        print(f"  y std {o['y_std_m']:.3f} m, z std {o['z_std_m']:.3f} m")
        print(f"  mean (y, z) = ({o['mean_y_m']:.3f}, {o['mean_z_m']:.3f}) m")

    _print(out, args.json, human)
    return 1 if d["diverged"] else 0


def _run_one(scn, kind, out_dir, force: bool = False):
    from .io.results import metrics_of, write_result
    from .sim import simulate

    res = simulate(scn, kind)
    m = metrics_of(res)
    path = write_result(res, out_dir, m, overwrite=force) if out_dir else None
    m["result_file"] = str(path) if path else None
    m["scenario"] = scn.name
    m["seed"] = scn.flows.seed
    m["metrics_window_s"] = [scn.timing.metrics_start_s, scn.timing.duration_s]
    return res, m


def _same_metrics(stored: dict, new: dict) -> bool:
    """Exact equality of the metrics as written to a run file (JSON; NaN equals NaN)."""
    a = json.dumps(stored, sort_keys=True, default=float)
    b = json.dumps({k: v for k, v in new.items() if k not in _ADDED}, sort_keys=True, default=float)
    return a == b


_ADDED = ("result_file", "scenario", "seed", "metrics_window_s", "rerun_of", "same_metrics_as_stored")


def _human_run(o):
    status = "DIVERGED: " + o["reason"] if o["diverged"] else "completed"
    print(f"{o['scenario']} / {o['controller']} (seed {o['seed']}): {status}")
    print(f"  R_max {o['R_max_m']:.4f} m, time outside R0 {o['time_outside_R0_s']:.2f} s")
    lo, hi = o["metrics_window_s"]
    print(f"  ITAE y {o['itae_y']:.2f} m s^2, z {o['itae_z']:.2f} m s^2, Vk {o['itae_vk']:.3f} m s ({lo:g}-{hi:g} s)")
    if o.get("rerun_of"):
        same = o.get("same_metrics_as_stored")
        note = "" if same is None else (", metrics identical to the stored ones" if same
                                        else ", metrics DIFFER from the stored ones")
        print(f"  rerun of {o['rerun_of']}{note}")
    if o.get("result_file"):
        print(f"  result: {o['result_file']}")


def _check_out(out) -> None:
    """Before any other work: --out must be a folder this process can write into, or one it can
    create (nothing is created yet)."""
    from .io.paths import check_output_dir

    check_output_dir(out, "--out")


def _check_flight(scn, label=None) -> None:
    """The receiver's trim check (preflight.check_flight_condition); a scenario that fails it is
    named by label (the SCENARIO argument), as a field error names it."""
    from .preflight import check_flight_condition

    try:
        check_flight_condition(scn)
    except ValueError as exc:
        if label is None:
            raise
        raise ValueError(f"{label} is invalid: {exc}") from None


def _check_flight_of(names) -> None:
    """_check_flight for each named scenario (a name or a .toml) of a command that hands the
    names to the library (campaign, tune), so that the error names the argument there too. A
    name that does not load as a scenario is left to the library, which reports it under its
    own option (``--also-train-on 'x': ...``, a run file given where a scenario is wanted)."""
    from .io.scenario import load_scenario

    for name in (n.strip() for n in names):
        try:
            scn = load_scenario(name)
        except Exception:  # the library raises the same error, worded for its option
            continue
        _check_flight(scn, name)


def _prepare_out(out, scn=None, label=None):
    """The checked output folder (created, writable), after the receiver's trim check: every
    check that needs no simulation is done before the folder is made. A scenario that fails the
    check is named by label (the SCENARIO argument), as a field error names it."""
    from .io.paths import output_dir

    if scn is not None:
        _check_flight(scn, label)
    return output_dir(out, "--out")


# the realistic world's shipped base scenarios: their own gains are the paper world's, untuned there
_REALISTIC_BASES = ("case1-light-real", "case2-moderate-real", "case1-light-mil-real", "case2-moderate-mil-real",
                    "still-air-real")


def _untuned_note(scenario, kinds, stream=None, campaign: bool = False) -> None:
    """On stderr (or ``stream``), once the input has been checked: a shipped realistic base
    scenario flies its own gains, which were not tuned for that world (each controller's tuned set
    is case2-moderate-real-<controller>-tuned)."""
    if str(scenario) in _REALISTIC_BASES:
        names = ", ".join(f"case2-moderate-real-{k}-tuned" for k in kinds)
        how = ("--controller-from 'case2-moderate-real-{controller}-tuned' flies each controller with its own"
               if campaign
               else "fly one in another scenario with controller_from, see README")
        print(f"note: {scenario} flies the scenario's own gains, not tuned for the realistic world; the tuned "
              f"sets are {names} ({how})", file=stream or sys.stderr)


def cmd_run(args) -> int:
    _check_out(args.out)
    scn, ds = _scenario(args)
    if args.controller is not None:
        kind = args.controller
    elif ds is not None:
        kind = ds.attrs["controller"]  # the controller the stored run used
    else:
        kind = scn.controller.kind
    from .io.paths import refuse_existing
    from .io.results import result_path

    out = _prepare_out(args.out, scn, args.scenario)
    refuse_existing([result_path(out, scn.name, kind, scn.flows.seed)], args.force)
    _untuned_note(args.scenario, [kind])
    _, m = _run_one(scn, kind, out, args.force)
    if ds is not None:
        m["rerun_of"] = str(args.scenario)
        unchanged = args.seed is None and args.duration_s is None and kind == ds.attrs["controller"]
        stored = ds.attrs.get("metrics_json")
        m["same_metrics_as_stored"] = _same_metrics(json.loads(stored), m) if unchanged and stored else None
    _print(m, args.json, _human_run)
    return 3 if m["diverged"] else 0


def cmd_compare(args) -> int:
    import time

    from .preflight import check_controllers

    _check_out(args.out)
    scn, _ = _scenario(args)
    if scn.docking.enabled:
        raise ValueError(f"compare: {scn.name} has docking.enabled = true, but compare flies the paper's tracking "
                         f"comparison: fly the docking event with aardock dock {args.scenario} --controller NAME, "
                         f"or a campaign with --controllers")
    kinds = check_controllers(args.controllers, "--controllers")
    from .analysis.plots import comparison_figures, figure_names
    from .analysis.report import summary_table
    from .io.paths import inside, refuse_existing, write_text
    from .io.results import result_path

    out_dir = _prepare_out(args.out, scn, args.scenario)
    summary_path = inside(out_dir, "summary.md")
    refuse_existing([result_path(out_dir, scn.name, k, scn.flows.seed) for k in kinds]
                    + [inside(out_dir, f"{n}.png") for n in figure_names()] + [summary_path], args.force)
    runs = {}
    for i, k in enumerate(kinds, 1):
        t0 = time.perf_counter()
        res, m = _run_one(scn, k, out_dir, args.force)
        runs[k] = (res, m)
        if not args.quiet:
            status = f"DIVERGED ({m['reason']})" if m["diverged"] else "completed"
            print(f"compare {scn.name}: {k} ({i}/{len(kinds)}) {status} in {time.perf_counter() - t0:.1f} s, "
                  f"R_max {m['R_max_m']:.4f} m", file=sys.stderr, flush=True)
    figs = comparison_figures(runs, out_dir)
    summary = summary_table(scn, {k: m for k, (_, m) in runs.items()}, command=args.command_line)
    write_text(summary_path, summary)
    out = {"scenario": scn.name, "runs": {k: m for k, (_, m) in runs.items()},
           "figures": [str(f) for f in figs], "summary": str(summary_path)}

    def human(o):
        print(summary)
        print(f"figures: {len(o['figures'])} PNG files in {out_dir}")

    _print(out, args.json, human)
    return 3 if any(m["diverged"] for _, m in runs.values()) else 0


def cmd_plot(args) -> int:
    from pathlib import Path

    if args.out is not None:
        _check_out(args.out)
    ds = _open_run(args.run)
    from .analysis.plots import check_run_dataset, comparison_figures

    check_run_dataset(ds, str(args.run))
    from .analysis.plots import figure_names
    from .io.paths import inside, output_dir, refuse_existing

    src = Path(args.run)
    out_dir = output_dir(args.out if args.out else src.parent, "--out")
    prefix = f"{src.stem}_"
    refuse_existing([inside(out_dir, f"{n}.png") for n in figure_names(prefix)], args.force)
    paths = comparison_figures(ds, out_dir, prefix=prefix)
    out = {"run": str(src), "figures": [str(p) for p in paths]}
    _print(out, args.json, lambda o: print("\n".join(o["figures"])))
    return 0


def cmd_scenario(args) -> int:
    from pathlib import Path

    from .io.scenario import load_scenario, scenario_names

    if args.action == "list":
        names = scenario_names()
        width = max(len(n) for n in names)
        for n in names:
            print(f"{n:<{width}}  {load_scenario(n).description}")
        return 0
    scn, _ = _load_any(args.name)
    if args.action == "check":
        _check_flight(scn, args.name)
        print(f"{args.name}: valid ({scn.n_steps} steps of {scn.timing.dt_s} s; the receiver trims at "
              f"{scn.tanker.altitude_m:.0f} m, {scn.tanker.speed_mps:.0f} m/s)")
        return 0
    if args.action == "export":
        path = Path(args.file)
        if path.suffix != ".toml":
            raise ValueError(f"scenario export: FILE {args.file} must end in .toml (only such paths are read "
                             "as scenario files)")
        if path.exists() and not args.force:
            raise ValueError(f"scenario export: {args.file} exists; pass --force to overwrite it")
        if path.is_dir():
            raise ValueError(f"scenario export: {args.file} is a folder")
        try:
            path.parent.mkdir(parents=True, exist_ok=True)
        except OSError as exc:
            raise ValueError(f"scenario export: cannot create the folder of {args.file} "
                             f"({exc.strerror or exc})") from None
        from .io.paths import write_text

        write_text(path, scn.to_toml())
        print(path)
        return 0
    if args.toml:
        sys.stdout.write(scn.to_toml())
    else:
        print(json.dumps(scn.model_dump(), indent=2))
    return 0


def cmd_dock(args) -> int:
    from .docking.outcome import docking_scenario
    from .preflight import check_controllers

    _check_out(args.out)
    kinds = check_controllers(args.controller, "--controller")
    if len(kinds) != 1:
        raise ValueError(f"--controller {args.controller}: give one controller, e.g. --controller bhosm")
    kind = kinds[0]
    scn, _ = _scenario(args)
    scn, enabled_by = docking_scenario(scn, args.attempts, args.closure_mps)
    from .analysis.plots import dock_figure_names
    from .io.paths import inside, refuse_existing
    from .io.results import metrics_of, result_path, write_result

    out_dir = _prepare_out(args.out, scn, args.scenario)
    path = result_path(out_dir, scn.name, kind, scn.flows.seed)
    prefix = f"{path.stem}_"
    pngs = [inside(out_dir, f"{n}.png") for n in dock_figure_names(prefix)]
    refuse_existing([path, *pngs], args.force)
    from .analysis.plots import dock_figures
    from .docking.outcome import docking_outcome, store_outcome
    from .io.results import to_dataset
    from .sim import simulate

    res = simulate(scn, kind)
    m = metrics_of(res)
    o = docking_outcome(res)
    write_result(res, out_dir, m, overwrite=args.force)
    store_outcome(path, o)
    ds = to_dataset(res, m)
    ds.attrs["docking_json"] = json.dumps(_finite(o))
    figs = dock_figures(ds, out_dir, prefix=prefix)
    o = {**o, "docking_enabled": enabled_by, "result_file": str(path), "figures": [str(f) for f in figs]}

    def human(o):
        status = "DIVERGED: " + o["reason"] if o["diverged"] else "completed"
        print(f"{o['scenario']} / {o['controller']} (seed {o['seed']}, {o['world']} world): {o['outcome']} "
              f"after {o['attempts_used']} of {o['attempts_max']} attempt(s); run {status}")
        for a in o["attempts"]:
            if a["miss_m"] is not None:
                print(f"  attempt {a['attempt']}: {a['outcome']} at {a['t_contact_s']:.2f} s, miss {a['miss_m']:.3f} m "
                      f"(y {a['miss_y_m']:+.3f}, z {a['miss_z_m']:+.3f}), closing {a['closure_mps']:.2f} m/s, "
                      f"angle {a['angle_deg']:.2f} deg")
            else:
                tc = a["t_contact_s"]
                print(f"  attempt {a['attempt']}: {a['outcome']}" + (f" at {tc:.2f} s" if tc is not None else ""))
        if o["captured"]:
            print(f"  captured at {o['t_capture_s']:.2f} s, {o['time_to_capture_s']:.2f} s after the first closure "
                  f"began; max hose slack {o['max_hose_slack_m']:.3f} m")
        print(f"  peak hose tension {o['peak_hose_tension_N']:.0f} N; docking enabled {o['docking_enabled']}")
        print(f"  result: {o['result_file']}; figures: {len(o['figures'])} PNG files in {out_dir}")

    _print(o, args.json, human)
    return 3 if res.diverged else 0


def cmd_tune(args) -> int:
    from .tuning import tune

    if args.validate_runs > 0 and args.validate_top > args.budget:
        raise ValueError(f"--validate-top {args.validate_top} must be <= --budget {args.budget}: it is the number "
                         "of best training trials flown again on the validation runs")
    also = args.also_train_on.split(",") if args.also_train_on is not None else ()
    if args.calm_runs is not None and args.calm_on is None:
        raise ValueError(f"--calm-runs {args.calm_runs} needs --calm-on, the calm-air scenario they fly "
                         "(e.g. --calm-on still-air-real)")
    _check_flight_of([args.scenario, *also, *([args.calm_on] if args.calm_on is not None else [])])
    out = tune(args.scenario, args.controller, args.budget, train_runs=args.train_seeds,
               train_seed=args.train_seed, workers=args.workers, sampler_seed=args.sampler_seed,
               out=args.out, progress=not args.quiet, command=args.command_line,
               also_train_on=also,
               validate_runs=args.validate_runs, validate_top=args.validate_top,
               calm_on=args.calm_on, calm_runs=args.calm_runs if args.calm_runs is not None else 1,
               **({"activity": tuple(args.activity.split(","))} if args.activity is not None else {}))

    def human(o):
        b, s0 = o["objective"], o["start"]
        print(f"tuned {o['controller']} for {o['scenario']} in {o['elapsed_s']:.0f} s ({o['budget']} trials): "
              f"J {s0['J']:.4f} -> {b['J']:.4f}, training success {s0['success_rate']:.3f} -> "
              f"{b['success_rate']:.3f}"
              + (f", calm-air p-p over {' + '.join(o['activity'])} {math.degrees(s0['calm_pp_rad']):.2f} -> "
                 f"{math.degrees(b['calm_pp_rad']):.2f} deg" if o.get("calm_on") else "")
              + f"; wrote {o['out']}")
        for k, v in o["params"].items():
            print(f"  controller.{k} = {json.dumps(v)}" if isinstance(v, str) else f"  controller.{k} = {v:.6g}")

    _print(out, args.json, human)
    return 0


def cmd_campaign(args) -> int:
    from pathlib import Path

    _check_out(args.out)
    if args.dispersions is not None and not Path(args.dispersions).is_file():
        what = "is not a file" if Path(args.dispersions).exists() else "does not exist"
        raise ValueError(f"--dispersions {args.dispersions}: the file {what}")
    from .campaign import parse_scheduler_address, run_campaign
    from .preflight import check_controllers

    kinds = check_controllers(args.controllers, "--controllers")
    if args.scheduler is not None:
        parse_scheduler_address(args.scheduler)
    if args.mode == "dock" and args.logs_of_worst:
        raise ValueError("--logs-of-worst ranks runs by R_max (--mode track); with --mode dock rerun a run with "
                         "aardock dock instead")
    _check_flight_of([args.scenario])
    out = run_campaign(args.scenario, args.runs, kinds, args.workers, args.scheduler,
                       args.dispersions, args.out, args.seed, batch=args.batch, progress=not args.quiet,
                       scheduler_timeout_s=args.scheduler_timeout_s, force=args.force,
                       command=args.command_line, mode=args.mode, controller_from=args.controller_from)
    if args.mode == "dock":
        return _campaign_dock_done(out, args)

    def human(o):
        print(f"campaign {o['scenario']}: runs 0..{o['runs_per_controller'] - 1} of each controller "
              f"({o['new_runs']} new, {o['elapsed_s']:.1f} s); summary: {o['summary']}")
        for k, s in o["controllers"].items():
            lo, hi = s["wilson95"]
            print(f"  {k}: success {s['successes']}/{s['evaluated']} = {s['success_rate']:.3f} "
                  f"[{lo:.3f}, {hi:.3f}] (Wilson 95 %), " + _rmax_text(s) + f", diverged {s['diverged']}, "
                  f"failed {s['failed']}"
                  + (f", not done {s['missing']}" if s["missing"] else ""))
        for r in o.get("logs", []):
            print(f"  full log of {r['controller']} run {r['run_id']} (R_max {r['R_max_m']:.3f} m, metrics "
                  f"identical to the table): {r['path']}")
        if o["table_holds_more"]:
            print(f"  the table holds more than these runs: {o['table_holds_more']} (not in this summary)")
        for k, ref in o.get("controller_from", {}).items():
            print(f"  {k}'s gains: the [controller] table of {ref}")
        if args.controller_from is None:
            _untuned_note(args.scenario, list(o["controllers"]), sys.stdout, campaign=True)

    if args.logs_of_worst:
        from .campaign import rerun_with_logs

        out["logs"] = rerun_with_logs(args.out, worst=args.logs_of_worst, controllers=list(kinds), force=args.force)
        bad = [r for r in out["logs"] if not r["identical"]]
        if bad:
            raise RuntimeError(f"reruns with logs did not reproduce the table's metrics: {bad}")
    return _campaign_exit(out, args, human)


def _campaign_exit(out, args, human) -> int:
    """Print a campaign's summary (JSON or human) and its exit code: 1 if some runs failed."""
    _print(out, args.json, human)
    if out["failed"]:
        print(f"error: {out['failed']} run(s) failed (exceptions, not divergences; see the reason column of "
              f"{out['table']}): run the same command again to retry them", file=sys.stderr)
        return 1
    return 0


def _campaign_dock_done(out, args) -> int:
    def human(o):
        print(f"dock campaign {o['scenario']} ({o['world']} world, up to {o['attempts']} attempt(s)): runs "
              f"0..{o['runs_per_controller'] - 1} of each controller ({o['new_runs']} new, {o['elapsed_s']:.1f} s); "
              f"summary: {o['summary']}")
        for k, s in o["controllers"].items():
            lo, hi = s["capture_rate_wilson95"]
            lo1, hi1 = s["capture_rate_first_attempt_wilson95"]
            print(f"  {k}: captured {s['captures']}/{s['evaluated']} = {s['capture_rate']:.3f} [{lo:.3f}, {hi:.3f}], "
                  f"first attempt {s['first_attempt_captures']}/{s['evaluated']} = "
                  f"{s['capture_rate_first_attempt']:.3f} [{lo1:.3f}, {hi1:.3f}] (Wilson 95 %), miss median "
                  f"{s['miss_median_m']:.3f} m, p95 {s['miss_p95_m']:.3f} m, diverged {s['diverged']}, failed "
                  f"{s['failed']}" + (f", not done {s['missing']}" if s["missing"] else ""))
        if o["table_holds_more"]:
            print(f"  the table holds more than these runs: {o['table_holds_more']} (not in this summary)")
        if args.controller_from is None:
            _untuned_note(args.scenario, list(o["controllers"]), sys.stdout, campaign=True)

    return _campaign_exit(out, args, human)


class _Formatter(argparse.HelpFormatter):
    """Wraps each line of a description or epilog on its own; indented lines (the examples) are kept."""

    def _fill_text(self, text, width, indent):
        import textwrap

        return "\n".join(line if line.startswith("  ") else
                         textwrap.fill(line, width, initial_indent=indent, subsequent_indent=indent)
                         for line in text.splitlines())


class _Parser(argparse.ArgumentParser):
    """An argument error is one line on stderr (``error: aardock run: ...``) and exit code 2."""

    def error(self, message):
        print(f"error: {self.prog}: {message} (see {self.prog} --help)", file=sys.stderr)
        sys.exit(2)


def _int_type(lo: int, hi: int | None = None):
    """An argparse type: an integer in [lo, hi], with a message that gives the bounds."""

    def parse(text):
        try:
            v = int(str(text).strip())
        except ValueError:
            v = None
        if v is None or v < lo or (hi is not None and v > hi):
            bound = f">= {lo}" + (f" and <= {hi:,}" if hi is not None and hi < 2**62 else "")
            raise argparse.ArgumentTypeError(f"must be an integer {bound}, got {text!r}")
        return v

    parse.__name__ = "integer"
    return parse


def _float_type(lo: float, hi: float, lo_open: bool = True):
    def parse(text):
        try:
            v = float(text)
        except ValueError:
            v = math.nan
        if not (math.isfinite(v) and (v > lo if lo_open else v >= lo) and v <= hi):
            raise argparse.ArgumentTypeError(f"must be a finite number in {'(' if lo_open else '['}{lo:g}, {hi:g}], "
                                             f"got {text!r}")
        return v

    parse.__name__ = "number"
    return parse


def _duration(text):
    """--duration-s: a number (its range is checked against the scenario, naming --duration-s)."""
    try:
        return float(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"must be a number of seconds, got {text!r}") from None


_duration.__name__ = "number"
MAX_DOCK_ATTEMPTS = 10  # docking.spec.MAX_ATTEMPTS (kept here: the parser imports no physics)
ATP56_CLOSURE_MPS = 5.0 * 0.514444  # docking.spec.ATP56_MAX_CLOSURE_MPS: NATO ATP-56, at most 5 kt


def _closure(text):
    """--closure-mps: a closing speed in (0, 5 kt]."""
    try:
        v = float(text)
    except ValueError:
        v = math.nan
    if not (math.isfinite(v) and 0.0 < v <= ATP56_CLOSURE_MPS):
        raise argparse.ArgumentTypeError(f"must be a closing speed in (0, {ATP56_CLOSURE_MPS:.3f}] m/s (NATO ATP-56: "
                                         f"at most 5 kt), got {text!r}")
    return v


_closure.__name__ = "speed"

_SEED = _int_type(0, 2**63 - 1)


def _controller_names() -> list[str]:
    from .control.registry import names

    return names()


def _sub(sub, name, help, description, examples):
    return sub.add_parser(name, help=help, description=description, formatter_class=_Formatter,
                          epilog="examples:\n" + "\n".join(f"  {e}" for e in examples))


_SCENARIO_ARG = ("scenario: a shipped name (aardock scenario list), a .toml file, or a run file (.nc) "
                 "whose stored scenario is used")


def build_parser() -> argparse.ArgumentParser:
    p = _Parser(
        prog="aardock", formatter_class=_Formatter,
        description="Probe-and-drogue aerial-refuelling docking simulator. Scenarios are shipped names "
        "(aardock scenario list) or TOML files; runs are written as netCDF (.nc) files.",
        epilog="examples:\n"
        "  aardock scenario list\n"
        "  aardock run case1-light --controller bhosm --out runs/\n"
        "  aardock plot runs/case1-light-bhosm-seed1.nc --out figs/\n"
        "  aardock run runs/case1-light-bhosm-seed1.nc --out rerun/\n"
        "  aardock COMMAND --help        (each command's options and examples)\n"
        "Errors are one line on stderr (exit code 2); --debug anywhere on the line adds the traceback.")
    p.add_argument("--debug", action="store_true", help="show the traceback of an error (accepted anywhere on "
                   "the line), e.g. aardock --debug run my.toml")
    sub = p.add_subparsers(dest="command", required=True, metavar="COMMAND")

    t = _sub(sub, "trim", "straight and level trim",
             "Trim straight and level flight of an aircraft at an altitude and ground speed.",
             ["aardock trim --aircraft learjet24 --altitude-m 7010 --speed-mps 200 --json",
              "aardock trim --wind-ned-mps 0,5,0 --density exponential"])
    t.add_argument("--aircraft", default="learjet24", help="aircraft data name (default: learjet24), e.g. "
                   "--aircraft learjet24")
    t.add_argument("--altitude-m", type=_float_type(0.0, 20000.0, lo_open=False), default=7010.0,
                   help="altitude in m, 0 to 20000 (default: 7010), e.g. --altitude-m 5000")
    t.add_argument("--speed-mps", type=_float_type(0.0, 400.0), default=200.0,
                   help="ground speed in m/s, above 0 and up to 400 (default: 200), e.g. --speed-mps 180")
    t.add_argument("--wind-ned-mps", default="0,0,0", help="constant wind north,east,down in m/s "
                   "(default: 0,0,0), e.g. --wind-ned-mps 0,5,0")
    t.add_argument("--density", choices=["isa", "exponential"], default="isa",
                   help="density model (default: isa), e.g. --density exponential")
    t.add_argument("--json", action="store_true", help="print JSON instead of text, e.g. --json")
    t.set_defaults(func=cmd_trim)

    d = _sub(sub, "drogue", "the hose-drogue alone in a scenario's flows",
             "The hose and drogue alone in a scenario's flows, the receiver held at its pre-contact "
             "station: drogue ranges, standard deviations and means.",
             ["aardock drogue case2-moderate --duration-s 100 --json",
              "aardock drogue case1-light --seed 7"])
    d.add_argument("scenario", help=_SCENARIO_ARG + ", e.g. case1-light")
    d.add_argument("--duration-s", type=_duration, default=None,
                   help="seconds to simulate, at least ten steps and at most 3600 (default: the scenario's "
                   "timing.duration_s), e.g. --duration-s 60")
    d.add_argument("--seed", type=_SEED, default=None, help="turbulence seed, an integer >= 0 (default: the "
                   "scenario's flows.seed), e.g. --seed 7")
    d.add_argument("--json", action="store_true", help="print JSON instead of text, e.g. --json")
    d.set_defaults(func=cmd_drogue)

    r = _sub(sub, "run", "one docking run (or the rerun of a stored one)",
             "One docking run, written to --out as <scenario>-<controller>-seed<seed>.nc. Given a run file "
             "(.nc), reruns the fully resolved scenario stored in it with the controller stored in it: "
             "without --seed, --duration-s or --controller the metrics equal the stored ones exactly.\n"
             "Exit code 3 when the run diverged, 2 on a bad argument; an existing result file is "
             "replaced only with --force.",
             ["aardock run case2-moderate --controller bhosm --out runs/ --json",
              "aardock run my-scenario.toml --duration-s 40 --seed 3",
              "aardock run runs/case2-moderate-bhosm-seed1.nc --out rerun/"])
    r.add_argument("scenario", help=_SCENARIO_ARG + ", e.g. case1-light or runs/case1-light-bhosm-seed1.nc")
    r.add_argument("--controller", default=None, choices=_controller_names(),
                   help="controller (default: the one stored in a run file, else the scenario's "
                   "controller.kind), e.g. --controller flc")
    r.add_argument("--seed", type=_SEED, default=None, help="turbulence seed, an integer >= 0 (default: the "
                   "scenario's flows.seed), e.g. --seed 7")
    r.add_argument("--duration-s", type=_duration, default=None,
                   help="override timing.duration_s; must be > timing.metrics_start_s and timing.track_start_s "
                   "and a whole number of steps, e.g. --duration-s 60")
    r.add_argument("--out", default="runs", help="folder for the netCDF result (default: runs/), e.g. --out results/")
    r.add_argument("--force", action="store_true", help="overwrite the result file if it exists, e.g. --force")
    r.add_argument("--json", action="store_true", help="print the metrics as JSON, e.g. --json")
    r.set_defaults(func=cmd_run)

    c = _sub(sub, "compare", "the paper's comparison: runs, figures, summary.md",
             "Run several controllers on one scenario; write their results, the figure set (PNG) and "
             "summary.md into --out (existing files are replaced only with --force). One progress line "
             "per controller run on stderr. Exit code 3 when a run diverged, 2 on a bad argument.",
             ["aardock compare case2-moderate --controllers bhosm,flc --out out/",
              "aardock compare case1-light --seed 3 --out out-seed3/ --json"])
    c.add_argument("scenario", help=_SCENARIO_ARG + ", e.g. case2-moderate")
    c.add_argument("--controllers", default="bhosm,flc", help="comma-separated controllers (default: bhosm,flc), "
                   "e.g. --controllers flc")
    c.add_argument("--seed", type=_SEED, default=None, help="turbulence seed, an integer >= 0 (default: the "
                   "scenario's flows.seed), e.g. --seed 7")
    c.add_argument("--duration-s", type=_duration, default=None,
                   help="override timing.duration_s (as for aardock run), e.g. --duration-s 60")
    c.add_argument("--out", default="out", help="output folder (default: out/), e.g. --out compare/")
    c.add_argument("--force", action="store_true", help="overwrite result files, figures and summary.md that "
                   "exist, e.g. --force")
    c.add_argument("--quiet", action="store_true", help="no progress lines on stderr, e.g. --quiet")
    c.add_argument("--json", action="store_true", help="print JSON instead of the summary table, e.g. --json")
    c.set_defaults(func=cmd_compare)

    pl = _sub(sub, "plot", "the figure set of a run file",
              "Open a run file (.nc, written by aardock run or compare) and write its figure set as PNG "
              "files named <run file stem>_<figure>.png, printing their paths. Exit code 2 when the file "
              "is missing or not an aardock run file.",
              ["aardock plot runs/case1-light-bhosm-seed1.nc",
               "aardock plot runs/case1-light-bhosm-seed1.nc --out figs/"])
    pl.add_argument("run", help="run file (.nc), e.g. runs/case1-light-bhosm-seed1.nc")
    pl.add_argument("--out", default=None, help="folder for the PNG files (default: the run file's folder), "
                    "e.g. --out figs/")
    pl.add_argument("--force", action="store_true", help="overwrite PNG files that exist, e.g. --force")
    pl.add_argument("--json", action="store_true", help="print the paths as JSON, e.g. --json")
    pl.set_defaults(func=cmd_plot)

    dk = _sub(sub, "dock", "one run of the docking event: closure, contact, capture or breakaway",
              "One run of the docking event (scenario section [docking]): pre-contact, closure, contact at "
              "the drogue's coupling plane, capture or a miss and a breakaway, up to --attempts times. A "
              "scenario whose [docking] is off is run with it on (its other [docking] values kept; the output "
              "says so). Writes the run file <scenario>-<controller>-seed<seed>.nc (its docking outcome in the "
              "attribute docking_json) and the docking figures (<run file stem>_dock_*.png) into --out; prints "
              "the outcome (captured | missed | aborted | diverged), each attempt, the time to capture, the "
              "peak hose tension and the largest hose slack.\n"
              "Exit code 3 when the run diverged, 2 on a bad argument; existing files are replaced only with "
              "--force.",
              ["aardock dock case1-light-dock --controller bhosm --out dock/ --json",
               "aardock dock case2-moderate-dock --controller flc --attempts 5 --closure-mps 1.0 --seed 3 --out d/"])
    dk.add_argument("scenario", help=_SCENARIO_ARG + ", e.g. case1-light-dock")
    dk.add_argument("--controller", required=True, help="controller, a registered name, e.g. --controller bhosm")
    dk.add_argument("--attempts", type=_int_type(1, MAX_DOCK_ATTEMPTS), default=None,
                    help=f"attempts K, 1 to {MAX_DOCK_ATTEMPTS} (default: the scenario's docking.attempts), "
                    "e.g. --attempts 3")
    dk.add_argument("--closure-mps", type=_closure, default=None,
                    help=f"closing speed in m/s, in (0, {ATP56_CLOSURE_MPS:.3f}] (ATP-56: at most 5 kt; default: "
                    "the scenario's docking.closure_mps), e.g. --closure-mps 1.5")
    dk.add_argument("--seed", type=_SEED, default=None, help="turbulence seed, an integer >= 0 (default: the "
                    "scenario's flows.seed), e.g. --seed 7")
    dk.add_argument("--duration-s", type=_duration, default=None,
                    help="override timing.duration_s (as for aardock run), e.g. --duration-s 60")
    dk.add_argument("--out", required=True, help="folder for the run file and the figures, e.g. --out dock/")
    dk.add_argument("--force", action="store_true", help="overwrite the run file and figures if they exist, "
                    "e.g. --force")
    dk.add_argument("--json", action="store_true", help="print the outcome as JSON, e.g. --json")
    dk.set_defaults(func=cmd_dock)

    m = _sub(sub, "campaign", "Monte-Carlo docking campaign on Dask",
             "Monte-Carlo docking campaign: many runs per controller with dispersed turbulence seeds "
             "(and optional dispersions), on a local Dask cluster or an existing scheduler. Resumable: the "
             "same command continues where it stopped and retries failed runs. Writes table/ (Parquet), "
             "table.csv, rmax_cdf.png and summary.md into --out; progress (runs done / total, rate) on "
             "stderr.\n"
             "Exit code 1 when some runs failed (exceptions, not divergences: rerun to retry them), 2 on a "
             "bad argument.",
             ["aardock campaign case2-moderate --runs 1000 --workers 2 --out camp/ --json",
              "aardock campaign case1-light --runs 50 --controllers bhosm --out camp1/ --quiet",
              "aardock campaign case1-light-real --runs 100 --controllers bhosm,flc,lqr,adrc "
              "--controller-from 'case2-moderate-real-{controller}-tuned' --seed 7 --out camp-tuned/"])
    m.add_argument("scenario", help="scenario: a shipped name or a .toml file, e.g. case2-moderate")
    m.add_argument("--runs", type=_int_type(1, 10_000_000), required=True,
                   help="runs per controller, 1 to 10,000,000, e.g. --runs 200")
    m.add_argument("--controllers", default="bhosm,flc", help="comma-separated controllers (default: bhosm,flc), "
                   "e.g. --controllers bhosm")
    m.add_argument("--workers", type=_int_type(1, 512), default=2,
                   help="local Dask workers, 1 to 512 (default: 2), e.g. --workers 8")
    m.add_argument("--batch", type=_int_type(1, 100_000), default=10,
                   help="at most this many runs per Dask task and table part, the tasks balanced over the "
                   "workers (default: 10), e.g. --batch 20")
    m.add_argument("--scheduler", default=None, help="address of an existing Dask scheduler, tcp://HOST:PORT "
                   "(instead of a local cluster), e.g. --scheduler tcp://10.0.0.5:8786")
    m.add_argument("--scheduler-timeout-s", type=_float_type(0.0, 600.0), default=5.0,
                   help="seconds the scheduler has to answer with a Dask handshake (default: 5), "
                   "e.g. --scheduler-timeout-s 20")
    m.add_argument("--dispersions", default=None, help="TOML file of dispersions, e.g. --dispersions disp.toml")
    m.add_argument("--seed", type=_SEED, default=0, help="campaign seed, an integer >= 0 (default: 0), "
                   "e.g. --seed 2026")
    m.add_argument("--out", required=True, help="campaign folder (results are resumed from it), e.g. --out camp/")
    m.add_argument("--force", action="store_true", help="the folder holds a different campaign: replace it "
                   "(its table is deleted), e.g. --force")
    m.add_argument("--quiet", action="store_true", help="no progress line, e.g. --quiet")
    m.add_argument("--logs-of-worst", type=_int_type(0, 1000), default=0,
                   help="afterwards, re-run the N worst runs of each controller (by R_max) with full logs into "
                        "OUT/logs/ (their metrics must equal the table's), e.g. --logs-of-worst 10")
    m.add_argument("--controller-from", default=None, metavar="PATTERN",
                   help="give each controller its own gains: the [controller] table of the scenario PATTERN names "
                   "(a shipped name or a .toml path, {controller} replaced by the controller's name), merged over "
                   "the campaign scenario's, whose own [controller] keys it overrides, as docs/REPRODUCTION.md "
                   "flies the tuned sets; each named scenario must have that controller as its controller.kind. "
                   "A later call may add or drop controllers; one whose gains changed is refused without --force, "
                   "e.g. --controller-from 'case2-moderate-real-{controller}-tuned'")
    m.add_argument("--mode", choices=["track", "dock"], default="track",
                   help="track: the paper's tracking task, success R <= R0 (default); dock: the docking event "
                   "(enabled if the scenario has it off), success = captured within docking.attempts, capture "
                   "rates, the miss at the coupling plane and miss_scatter.png, e.g. --mode dock")
    m.add_argument("--json", action="store_true", help="print the summary as JSON, e.g. --json")
    m.set_defaults(func=cmd_campaign)

    tu = _sub(sub, "tune", "tune a controller's free gains by the fair protocol",
              "Tune one controller's free gains by the project's fair protocol (aardock.tuning): the same "
              "free-gain ranges (x1/4 to x4 of the scenario's values, log scale; an integer, a weight in "
              "[0, 1] or a choice such as drogue_rate over its whole range), the same optimiser "
              "(Optuna CMA-ES, seeded), the same budget and objective (failure rate + 0.1 median R_max/R0 + "
              "0.1 mean surface rate + fraction of runs diverged + mean fraction of the run lost, and with "
              "--calm-on 0.025 x the calm-air peak to peak summed over the --activity surfaces / 0.5 deg; "
              "the activity term and that sum count aileron, elevator and rudder unless --activity says "
              "otherwise) on training "
              "runs of a campaign seed; writes a scenario file that "
              "inherits SCENARIO with the tuned gains (run it with aardock run FILE). Judge it with a "
              "campaign of another --seed that names the controller (aardock campaign FILE --controllers "
              "NAME --seed N): another controller would fly these gains.",
              ["aardock tune case1-light-real --controller lqr --budget 60 --train-seeds 20 --out lqr.toml",
               "aardock tune case1-light --controller bhosm --budget 10 --train-seeds 8 --train-seed 7 "
               "--out b.toml --json"])
    tu.add_argument("scenario", help="scenario: a shipped name or a .toml file, e.g. case1-light-real")
    tu.add_argument("--controller", required=True, help="controller to tune, e.g. --controller lqr")
    tu.add_argument("--budget", type=_int_type(1, 5000), required=True,
                    help="optimiser trials, 1 to 5000, the same for every controller compared, e.g. --budget 60")
    tu.add_argument("--train-seeds", type=_int_type(1, 2000), default=20,
                    help="training runs per trial (runs 0..N-1 of the training campaign seed; default: 20), "
                    "e.g. --train-seeds 20")
    tu.add_argument("--also-train-on", default=None,
                    help="further scenarios of the same world flown with the same training runs and SCENARIO's "
                    "controller section, pooled into one objective (comma-separated), e.g. --also-train-on "
                    "case1-light-real")
    tu.add_argument("--calm-on", default=None,
                    help="a scenario of the same world without turbulence whose runs, flown with SCENARIO's "
                    "controller section, add the calm-air term (0.025 x mean peak to peak, summed over the "
                    "--activity surfaces, / 0.5 deg) to the objective, e.g. --calm-on still-air-real")
    tu.add_argument("--activity", default=None,
                    help="the surfaces the activity and calm-air terms count, comma-separated among aileron, "
                    "elevator, rudder (default: all three, the protocol's), e.g. --activity aileron,elevator")
    tu.add_argument("--calm-runs", type=_int_type(1, 200), default=None,
                    help="calm-air runs per trial with --calm-on (runs 0..N-1 of the training seed; default: 1), "
                    "e.g. --calm-runs 1")
    tu.add_argument("--validate-runs", type=_int_type(0, 2000), default=0,
                    help="validation runs (runs 0..N-1 of campaign seed train seed + 1, in every training "
                    "scenario) on which the shipped trial is chosen among the --validate-top best; 0 (default): "
                    "the best training trial, e.g. --validate-runs 40")
    tu.add_argument("--validate-top", type=_int_type(1, 50), default=5,
                    help="trials with the lowest training J flown on the validation runs (default: 5), "
                    "e.g. --validate-top 5")
    tu.add_argument("--train-seed", type=_int_type(0, 2**31 - 2), default=1000,
                    help="campaign seed of the training runs (default: 1000; validation runs use it + 1; judge on "
                    "another than both), e.g. --train-seed 7")
    tu.add_argument("--workers", type=_int_type(1, 64), default=2, help="worker processes (default: 2), "
                    "e.g. --workers 4")
    tu.add_argument("--sampler-seed", type=_int_type(0, 2**31 - 1), default=0,
                    help="seed of the optimiser (default: 0), e.g. --sampler-seed 1")
    tu.add_argument("--out", required=True, help="the tuned scenario file to write (.toml, must not exist), "
                    "e.g. --out lqr.toml")
    tu.add_argument("--quiet", action="store_true", help="no progress lines, e.g. --quiet")
    tu.add_argument("--json", action="store_true", help="print the result as JSON, e.g. --json")
    tu.set_defaults(func=cmd_tune)

    s = _sub(sub, "scenario", "list, show, check or export scenarios",
             "List the shipped scenarios, show one resolved (JSON or editable TOML), check a file, or "
             "export a scenario as a self-contained TOML file to edit. NAME is a shipped name, a .toml "
             "file or a run file (.nc, its stored scenario).",
             ["aardock scenario list",
              "aardock scenario show case1-light --toml",
              "aardock scenario export case1-light my.toml",
              "aardock scenario check my.toml"])
    ss = s.add_subparsers(dest="action", required=True, metavar="ACTION")
    sl = _sub(ss, "list", "the shipped scenarios and their descriptions",
              "List the shipped scenarios with their descriptions.", ["aardock scenario list"])
    sl.set_defaults(func=cmd_scenario)
    sh = _sub(ss, "show", "print a scenario, fully resolved",
              "Print a scenario with its base chain resolved: JSON, or with --toml a self-contained TOML "
              "file that aardock reads back (scenario check, run).",
              ["aardock scenario show case2-moderate",
               "aardock scenario show case1-light --toml > my.toml",
               "aardock scenario show runs/case1-light-bhosm-seed1.nc --toml"])
    sh.add_argument("name", metavar="NAME", help="shipped name, .toml file or run file, e.g. case1-light")
    sh.add_argument("--toml", action="store_true", help="print editable TOML instead of JSON, e.g. --toml")
    sh.set_defaults(func=cmd_scenario)
    sc = _sub(ss, "check", "validate a scenario",
              "Validate a scenario (its base chain resolved); errors name the offending keys. Exit code 2 "
              "when invalid.",
              ["aardock scenario check my.toml", "aardock scenario check case1-light"])
    sc.add_argument("name", metavar="NAME", help="shipped name, .toml file or run file, e.g. my.toml")
    sc.set_defaults(func=cmd_scenario)
    se = _sub(ss, "export", "write a scenario as an editable TOML file",
              "Write a scenario, fully resolved, as one self-contained TOML file (no base) to edit and "
              "run.",
              ["aardock scenario export case1-light my.toml",
               "aardock scenario export runs/case1-light-bhosm-seed1.nc stored.toml --force"])
    se.add_argument("name", metavar="NAME", help="shipped name, .toml file or run file, e.g. case1-light")
    se.add_argument("file", metavar="FILE", help="the .toml file to write, e.g. my.toml")
    se.add_argument("--force", action="store_true", help="overwrite FILE if it exists, e.g. --force")
    se.set_defaults(func=cmd_scenario)
    return p


def error_line(exc: BaseException) -> str:
    """One line for an error: our ValueErrors (a header and, for a scenario, one line per field)
    joined with '; '; any other exception as ``Type: first line``."""
    try:
        from pydantic import ValidationError
    except ImportError:  # pragma: no cover - pydantic is a dependency
        ValidationError = ()  # noqa: N806
    if ValidationError and isinstance(exc, ValidationError):
        parts = [f"{'.'.join(map(str, e['loc'])) or '(value)'}: {e['msg']}" for e in exc.errors()[:10]]
        text = f"{exc.title} is invalid: " + "; ".join(parts)
    elif isinstance(exc, ValueError):
        lines = [ln.strip() for ln in str(exc).splitlines() if ln.strip()]
        if not lines:
            text = type(exc).__name__
        elif len(lines) == 1:
            text = lines[0]
        else:
            head = lines[0] if lines[0].endswith(":") else lines[0] + ":"
            text = f"{head} {'; '.join(lines[1:])}"
    else:
        text = f"{type(exc).__name__}: {_first_line(exc)}" if str(exc).strip() else type(exc).__name__
    text = "".join(c if c.isprintable() else " " for c in text)
    return text if len(text) <= 2000 else text[:1997] + "..."


def _command_parser(parser: argparse.ArgumentParser, args) -> argparse.ArgumentParser:
    """The innermost (sub)command parser that args were parsed by (aardock scenario check)."""
    found = parser
    for dest in ("command", "action"):
        subs = [a for a in found._actions if isinstance(a, argparse._SubParsersAction)]
        name = getattr(args, dest, None)
        if not subs or name not in subs[0].choices:
            break
        found = subs[0].choices[name]
    return found


def _rmax_text(s: dict) -> str:
    """A campaign summary's R_max median and p95, or why there is none (every run that was
    evaluated diverged before it had an R_max over the metrics window)."""
    if not math.isfinite(s["R_max_median_m"]):
        return "R_max none (no run reached the metrics window before it diverged)"
    return f"R_max median {s['R_max_median_m']:.3f} m, p95 {s['R_max_p95_m']:.3f} m"


def main(argv=None) -> int:
    argv = list(sys.argv[1:] if argv is None else argv)
    cut = argv.index("--") if "--" in argv else len(argv)
    debug = "--debug" in argv[:cut]
    argv = [a for i, a in enumerate(argv) if not (i < cut and a == "--debug")]
    parser = build_parser()
    args, extra = parser.parse_known_args(argv)
    if extra:  # named by the command's own parser (aardock run), not the top-level one
        _command_parser(parser, args).error(f"unrecognized arguments: {' '.join(extra)}")
    args.command_line = shlex.join(["aardock", *argv])
    try:
        return args.func(args)
    except KeyboardInterrupt:
        hint = (": the finished runs are kept; run the same command again to resume"
                if getattr(args, "func", None) is cmd_campaign else "")
        print(f"error: interrupted{hint}", file=sys.stderr)
        return 130
    except BrokenPipeError:  # stdout closed early (aardock scenario list | head)
        import os

        try:
            os.dup2(os.open(os.devnull, os.O_WRONLY), sys.stdout.fileno())
        except OSError:
            pass
        return 1
    except Exception as exc:  # noqa: BLE001 - every error is one line; --debug shows the traceback
        if debug:
            import traceback

            traceback.print_exc()
        hint = "" if debug or isinstance(exc, ValueError) else " (aardock --debug ... shows the traceback)"
        print(f"error: {error_line(exc)}{hint}", file=sys.stderr)
        return 2


if __name__ == "__main__":
    sys.exit(main())
