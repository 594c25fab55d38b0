"""Run results as labelled data: an xarray Dataset (netCDF on disk) and the docking metrics."""

from __future__ import annotations

import json
import math
from pathlib import Path

import numpy as np
import xarray as xr

from . import __version__
from .metrics import docking_metrics
from .sim import LOG, RunResult

_LOOP = ["Vk", "y", "z", "chi", "gamma", "alpha_k", "beta_k", "mu", "p", "q", "r"]
_LOOP_UNITS = ["m/s", "m", "m", "rad", "rad", "rad", "rad", "rad", "rad/s", "rad/s", "rad/s"]
_CMD_UNITS = ["m/s", "m", "m", "rad", "rad", "rad", "rad", "rad", "rad/s", "rad/s", "rad/s"]
_FHAT_UNITS = ["m/s2", "m/s", "m/s", "rad/s", "rad/s", "rad/s", "rad/s", "rad/s", "rad/s2",
               "rad/s2", "rad/s2"]
_CONTROLS = [("aileron", "rad"), ("elevator", "rad"), ("rudder", "rad"), ("throttle", "1")]

COLUMNS: dict[str, list[tuple[str, str, str]]] = {
    "x": [("north", "m", "CG north"), ("east", "m", "CG east"), ("down", "m", "CG down"),
          ("u", "m/s", "body x inertial velocity"), ("v", "m/s", "body y inertial velocity"),
          ("w", "m/s", "body z inertial velocity"), ("q0", "1", "quaternion"),
          ("q1", "1", "quaternion"), ("q2", "1", "quaternion"), ("q3", "1", "quaternion"),
          ("p", "rad/s", "roll rate"), ("q", "rad/s", "pitch rate"), ("r", "rad/s", "yaw rate")],
    "fs": [("Vk", "m/s", "ground speed"), ("gamma", "rad", "flight-path angle"),
           ("chi", "rad", "ground-track angle"), ("alpha_k", "rad", "path angle of attack"),
           ("beta_k", "rad", "path sideslip"), ("mu", "rad", "bank about the velocity"),
           ("airspeed", "m/s", "true airspeed"), ("alpha", "rad", "angle of attack"),
           ("beta", "rad", "sideslip"), ("alpha_w", "rad", "wind part of alpha"),
           ("beta_w", "rad", "wind part of beta"), ("phi", "rad", "roll angle"),
           ("theta", "rad", "pitch angle"), ("psi", "rad", "yaw angle")],
    "u_cmd": [(f"{n}_cmd", u, f"commanded {n}") for n, u in _CONTROLS],
    "u_act": [(n, u, f"applied {n}") for n, u in _CONTROLS],
    "drogue": [(f"drogue_{a}", "m", f"drogue centre {a}") for a in ("north", "east", "down")],
    "probe": [(f"probe_{a}", "m", f"probe tip {a}") for a in ("north", "east", "down")],
    "e_yz": [("e_y", "m", "probe minus drogue, east"), ("e_z", "m", "probe minus drogue, down")],
    "co": [(f"cmd_{n}", u, f"command of loop state {n}") for n, u in zip(_LOOP, _CMD_UNITS, strict=False)]
    + [(f"err_{n}", u, f"loop error of {n}") for n, u in zip(_LOOP, _CMD_UNITS, strict=False)]
    + [("t1", "rad", "virtual input t1"), ("t2", "rad", "virtual input t2"),
       ("t1_cmd", "rad", "commanded t1"), ("t2_cmd", "rad", "commanded t2")]
    + [(f"cmd_rate_{n}", "rad/s", f"commanded rate of {n} used by the attitude loop")
       for n in ("alpha_k", "beta_k", "mu")]
    + [(f"cross_{n}", "rad/s", f"back-stepping cross term c3, {n} row") for n in ("alpha_k", "beta_k", "mu")],
    "fhat": [(f"fhat_{n}", u, f"HOSMO disturbance estimate, loop state {n}")
             for n, u in zip(_LOOP, _FHAT_UNITS, strict=False)],
    "wind": [(f"wind_{a}", "m/s", f"effective wind over the receiver, {a}")
             for a in ("north", "east", "down")],
    "wind_rates": [(f"wind_{a}", "rad/s", f"wind-induced rate {a}") for a in ("p", "q", "r")],
    "gust": [(f"turb_{a}", u, f"turbulence at the receiver, {a}") for a, u in
             (("u", "m/s"), ("v", "m/s"), ("w", "m/s"), ("p", "rad/s"), ("q", "rad/s"),
              ("r", "rad/s"))],
    "wake": [(f"wake_{a}", "m/s", f"tanker wake over the receiver, {a}")
             for a in ("north", "east", "down")],
    "wind_drogue": [(f"wind_drogue_{a}", "m/s", f"total wind at the drogue, {a}")
                    for a in ("north", "east", "down")],
    "tanker_n": [("tanker_north", "m", "tanker CG north")],
}


def metrics_of(res: RunResult, t0: float | None = None, R0: float = 0.3) -> dict:
    """Docking metrics over the tracking window (see :func:`aardock.metrics.docking_metrics`)."""
    scn = res.setup.scenario
    t0 = scn.timing.metrics_start_s if t0 is None else t0
    t = res.column("t")
    out = {"controller": res.controller, "diverged": res.diverged, "reason": res.reason,
           "divergence_time_s": res.divergence_time_s}
    if t.size < 2 or t[-1] < t0 + 2 * scn.timing.dt_s:
        out.update(R_max_m=math.inf, time_outside_R0_s=math.nan, itae_y=math.nan,
                   itae_z=math.nan, itae_vk=math.nan)
        return out
    e = res.column("e_yz")
    evk = res.column("fs")[:, 0] - scn.tanker.speed_mps
    m = docking_metrics(t, e[:, 0], e[:, 1], evk, res.column("u_act"), t0=t0, R0=R0)
    out.update(R_max_m=m["R_max"], time_outside_R0_s=m["time_outside_R0"], itae_y=m["itae_ey"],
               itae_z=m["itae_ez"], itae_vk=m["itae_evk"], max_abs_ey_m=m["max_abs_ey"],
               max_abs_ez_m=m["max_abs_ez"])
    for k, v in m.items():
        if k.startswith(("rms_", "tv_")):
            out[k] = v
    out["saturated_s"] = dict(zip([n for n, _ in _CONTROLS], map(float, res.sat_time), strict=False))
    if res.diverged:
        # a run that stopped early did not dock over the whole window
        out["time_outside_R0_s"] = float(out["time_outside_R0_s"]) + max(
            0.0, scn.timing.duration_s - float(t[-1]))
        out["R_max_m"] = math.inf if not np.isfinite(out["R_max_m"]) else out["R_max_m"]
    return out


def to_dataset(res: RunResult, metrics: dict | None = None) -> xr.Dataset:
    """Every logged signal as a variable with units and a long name; scenario in the attributes."""
    t = res.column("t")
    data_vars = {}
    for group, cols in COLUMNS.items():
        start, n, _, _ = LOG[group]
        assert n == len(cols), group
        block = res.log[: res.rows, start:start + n]
        for j, (name, units, long_name) in enumerate(cols):
            data_vars[name] = ("time", block[:, j].copy(), {"units": units, "long_name": long_name})
    ds = xr.Dataset(data_vars, coords={"time": ("time", t.copy(), {"units": "s"})})
    scn = res.setup.scenario
    ds.attrs.update(
        title=f"aardock docking run: {scn.name}, controller {res.controller}",
        aardock_version=__version__,
        scenario_json=scn.model_dump_json(),
        controller=res.controller,
        diverged=int(res.diverged),
        divergence_reason=res.reason,
        frame="north-east-down, z = -altitude; SI units, radians",
    )
    if metrics is not None:
        ds.attrs["metrics_json"] = json.dumps(metrics, default=float)
    return ds


def write_result(res: RunResult, out_dir: str | Path, metrics: dict | None = None) -> Path:
    """Write the run to ``<out_dir>/<scenario>-<controller>-seed<seed>.nc`` and return the path."""
    out_dir = Path(out_dir)
    out_dir.mkdir(parents=True, exist_ok=True)
    scn = res.setup.scenario
    path = out_dir / f"{scn.name}-{res.controller}-seed{scn.flows.seed}.nc"
    to_dataset(res, metrics).to_netcdf(path, engine="h5netcdf")
    return path
