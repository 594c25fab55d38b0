"""Command line: ``aardock trim | drogue | run | compare | campaign | scenario``."""

from __future__ import annotations

import argparse
import json
import math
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
    from .trim import TrimError, trim_level

    wind = tuple(float(v) for v in args.wind_ned_mps.split(","))
    try:
        tr = trim_level(args.aircraft, args.altitude_m, args.speed_mps, wind_ned_mps=wind,
                        density_model=1 if args.density == "exponential" else 0)
    except TrimError as exc:
        _print({"error": str(exc), "residual": exc.residual}, args.json,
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


def _scenario(args):
    from .config import load_scenario

    scn = load_scenario(args.scenario)
    updates = {}
    if getattr(args, "seed", None) is not None:
        updates["flows"] = {"seed": args.seed}
    if getattr(args, "duration_s", None) is not None:
        updates["timing"] = {"duration_s": args.duration_s}
    return scn.with_updates(**updates) if updates else scn


def cmd_drogue(args) -> int:
    from .sim import drogue_statistics, simulate_drogue

    scn = _scenario(args)
    d = simulate_drogue(scn, args.duration_s)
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


def _run_one(scn, kind, out_dir):
    from .results import metrics_of, write_result
    from .sim import simulate

    res = simulate(scn, kind)
    m = metrics_of(res)
    path = write_result(res, out_dir, m) if out_dir else None
    m["result_file"] = str(path) if path else None
    m["scenario"] = scn.name
    m["seed"] = scn.flows.seed
    return res, m


def _human_run(o):
    status = "DIVERGED: " + o["reason"] if o["diverged"] else "completed"
    print(f"{o['scenario']} / {o['controller']} (seed {o['seed']}): {status}")
    print(f"  R_max {o['R_max_m']:.4f} m, time outside R0 {o['time_outside_R0_s']:.2f} s")
    print(f"  ITAE y {o['itae_y']:.2f}, z {o['itae_z']:.2f}, Vk {o['itae_vk']:.3f} (30-100 s)")
    if o.get("result_file"):
        print(f"  result: {o['result_file']}")


def cmd_run(args) -> int:
    scn = _scenario(args)
    _, m = _run_one(scn, args.controller, args.out)
    _print(m, args.json, _human_run)
    return 3 if m["diverged"] else 0


def cmd_compare(args) -> int:
    from .plots import comparison_figures
    from .report import summary_table

    scn = _scenario(args)
    kinds = [k.strip() for k in args.controllers.split(",") if k.strip()]
    for k in kinds:
        if k not in ("bhosm", "flc"):
            raise ValueError(f"--controllers: unknown controller {k!r}; allowed: bhosm, flc")
    runs = {}
    for k in kinds:
        res, m = _run_one(scn, k, args.out)
        runs[k] = (res, m)
    figs = comparison_figures(runs, args.out)
    summary = summary_table(scn, {k: m for k, (_, m) in runs.items()})
    from pathlib import Path

    Path(args.out, "summary.md").write_text(summary)
    out = {"scenario": scn.name, "runs": {k: m for k, (_, m) in runs.items()},
           "figures": [str(f) for f in figs], "summary": str(Path(args.out, "summary.md"))}

    def human(o):
        print(summary)
        print(f"figures: {len(o['figures'])} PNG files in {args.out}")

    _print(out, args.json, human)
    return 3 if any(m["diverged"] for _, m in runs.values()) else 0


def cmd_scenario(args) -> int:
    from .config import load_scenario, scenario_names

    if args.action == "list":
        for n in scenario_names():
            print(f"{n:<28} {load_scenario(n).description}")
        return 0
    if not args.name:
        raise ValueError(f"scenario {args.action} needs a NAME or FILE")
    scn = load_scenario(args.name)
    if args.action == "check":
        print(f"{args.name}: valid ({scn.n_steps} steps of {scn.timing.dt_s} s)")
        return 0
    print(json.dumps(scn.model_dump(), indent=2))
    return 0


def cmd_campaign(args) -> int:
    from .campaign import run_campaign

    kinds = tuple(k.strip() for k in args.controllers.split(",") if k.strip())
    out = run_campaign(args.scenario, args.runs, kinds, args.workers, args.scheduler,
                       args.dispersions, args.out, args.seed, progress=not args.quiet)

    def human(o):
        print(f"campaign {o['scenario']}: {o['runs_per_controller']} runs per controller "
              f"({o['new_runs']} new, {o['elapsed_s']:.1f} s)")
        for k, s in o["controllers"].items():
            lo, hi = s["wilson95"]
            print(f"  {k}: success {s['successes']}/{s['runs']} = {s['success_rate']:.3f} "
                  f"[{lo:.3f}, {hi:.3f}] (Wilson 95 %), R_max median {s['R_max_median_m']:.3f} m, "
                  f"p95 {s['R_max_p95_m']:.3f} m, diverged {s['diverged']}")

    _print(out, args.json, human)
    return 0


def build_parser() -> argparse.ArgumentParser:
    p = argparse.ArgumentParser(prog="aardock", description=__doc__)
    sub = p.add_subparsers(dest="command", required=True)

    t = sub.add_parser("trim", help="straight and level trim",
                       description="Trim straight and level flight. Example: aardock trim "
                       "--aircraft learjet24 --altitude-m 7010 --speed-mps 200 --json")
    t.add_argument("--aircraft", default="learjet24")
    t.add_argument("--altitude-m", type=float, default=7010.0)
    t.add_argument("--speed-mps", type=float, default=200.0, help="ground speed, m/s")
    t.add_argument("--wind-ned-mps", default="0,0,0", help="constant wind north,east,down (m/s)")
    t.add_argument("--density", choices=["isa", "exponential"], default="isa")
    t.add_argument("--json", action="store_true")
    t.set_defaults(func=cmd_trim)

    d = sub.add_parser("drogue", help="the hose-drogue alone in a scenario's flows",
                       description="Example: aardock drogue case2-moderate --duration-s 100 --json")
    d.add_argument("scenario")
    d.add_argument("--duration-s", type=float, default=None)
    d.add_argument("--seed", type=int, default=None)
    d.add_argument("--json", action="store_true")
    d.set_defaults(func=cmd_drogue)

    r = sub.add_parser("run", help="one docking run",
                       description="Example: aardock run case2-moderate --controller bhosm --out runs/ --json")
    r.add_argument("scenario")
    r.add_argument("--controller", default="bhosm", choices=["bhosm", "flc"])
    r.add_argument("--seed", type=int, default=None)
    r.add_argument("--out", default="runs", help="folder for the netCDF result (default: runs/)")
    r.add_argument("--json", action="store_true")
    r.set_defaults(func=cmd_run)

    c = sub.add_parser("compare", help="the paper's comparison: runs, figures, summary.md",
                       description="Example: aardock compare case2-moderate --controllers bhosm,flc --out out/")
    c.add_argument("scenario")
    c.add_argument("--controllers", default="bhosm,flc")
    c.add_argument("--seed", type=int, default=None)
    c.add_argument("--out", default="out")
    c.add_argument("--json", action="store_true")
    c.set_defaults(func=cmd_compare)

    m = sub.add_parser("campaign", help="Monte-Carlo docking campaign on Dask",
                       description="Example: aardock campaign case2-moderate --runs 1000 "
                       "--workers 2 --out camp/ --json")
    m.add_argument("scenario")
    m.add_argument("--runs", type=int, required=True, help="runs per controller")
    m.add_argument("--controllers", default="bhosm,flc")
    m.add_argument("--workers", type=int, default=2)
    m.add_argument("--scheduler", default=None, help="tcp://HOST:PORT of an existing scheduler")
    m.add_argument("--dispersions", default=None, help="TOML file of dispersions")
    m.add_argument("--seed", type=int, default=0, help="campaign seed")
    m.add_argument("--out", required=True)
    m.add_argument("--quiet", action="store_true", help="no progress line")
    m.add_argument("--json", action="store_true")
    m.set_defaults(func=cmd_campaign)

    s = sub.add_parser("scenario", help="list, show or check scenarios",
                       description="Example: aardock scenario show case1-light")
    s.add_argument("action", choices=["list", "show", "check"])
    s.add_argument("name", nargs="?")
    s.set_defaults(func=cmd_scenario)
    return p


def main(argv=None) -> int:
    parser = build_parser()
    args = parser.parse_args(argv)
    try:
        return args.func(args)
    except ValueError as exc:
        print(f"error: {exc}", file=sys.stderr)
        return 2


if __name__ == "__main__":
    sys.exit(main())
