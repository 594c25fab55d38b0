"""Command line: ``aardock trim | drogue | run | compare | campaign | scenario``."""

from __future__ import annotations

import argparse
import json
import math
import sys


def _print(obj, as_json: bool, human) -> None:
    if as_json:
        print(json.dumps(obj, indent=2, default=float))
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
