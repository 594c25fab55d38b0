"""Run results as labelled data: an xarray Dataset (netCDF on disk) and the docking metrics."""

from __future__ import annotations

import json
import math
from pathlib import Path

import numpy as np

from .. import __version__
from ..analysis.metrics import docking_metrics
from ..sim import LOG_GROUPS, RunResult
from ..sim.online_metrics import metrics_from_accumulator
from .paths import atomic_write, inside, output_dir, refuse_existing, safe_name

_CONTROLS = [("aileron", "rad"), ("elevator", "rad"), ("rudder", "rad"), ("throttle", "1")]


def metrics_of(res: RunResult, t0: float | None = None, R0: float | None = None) -> dict:
    """Docking metrics over the tracking window (definitions of
    :func:`aardock.analysis.metrics.docking_metrics`).

    With the scenario's window and R0 they come from the loop's own accumulator
    (``sim.online_metrics``), so a metrics-only run (no log) and a full-log run give identical
    numbers; another t0 or R0 recomputes them from the log. A run that diverged did not dock
    over the rest of the window: its ``time_outside_R0_s`` counts that rest as outside (all of
    the window when it diverged before it began), while R_max and the ITAEs cover the samples it
    ran (inf and nan when there were none).
    """
    scn = res.setup.scenario
    world = res.setup.world
    t0 = scn.timing.metrics_start_s if t0 is None else t0
    R0 = world.r0_m if R0 is None else R0
    dt = scn.timing.dt_s
    t_end = res.end_time_s
    out = {"controller": res.controller, "world": world_of(scn), "diverged": res.diverged,
           "reason": res.reason, "divergence_time_s": res.divergence_time_s}
    if res.rows < 2 or t_end < t0 + 2 * dt:
        # no sample in the window: a run that diverged before it was outside R0 over all of it
        out.update(R_max_m=math.inf, time_outside_R0_s=(max(0.0, scn.timing.duration_s - t0) if res.diverged
                                                         else math.nan),
                   itae_y=math.nan, itae_z=math.nan, itae_vk=math.nan)
        return out
    if t0 == world.metrics_start_s and R0 == world.r0_m:
        m = metrics_from_accumulator(res.online_metrics, dt)
    else:
        e = res.column("e_yz")
        evk = res.column("fs")[:, 0] - scn.tanker.speed_mps
        m = docking_metrics(res.column("t"), e[:, 0], e[:, 1], evk, res.column("u_act"), t0=t0, R0=R0)
    out.update(R_max_m=m["R_max"], time_outside_R0_s=m["time_outside_R0"], itae_y=m["itae_ey"],
               itae_z=m["itae_ez"], itae_vk=m["itae_evk"], max_abs_ey_m=m["max_abs_ey"],
               max_abs_ez_m=m["max_abs_ez"])
    for k, v in m.items():
        if k.startswith(("rms_", "tv_", "max_rate_")) and not k.startswith("rms_rate_"):
            out[k] = v
    # control activity over the window, at the edge in degrees (the surfaces' applied positions)
    for name in ("aileron", "elevator", "rudder"):
        out[f"{name}_pp_deg"] = math.degrees(m[f"pp_{name}"])
        out[f"max_{name}_rate_dps"] = math.degrees(m[f"max_rate_{name}"])
        out[f"rms_{name}_rate_dps"] = math.degrees(m[f"rms_rate_{name}"])
    out["saturated_s"] = dict(zip([n for n, _ in _CONTROLS], map(float, res.sat_time), strict=False))
    for name, v in out["saturated_s"].items():
        out[f"{name}_saturated_s"] = v
    if res.diverged:
        # a run that stopped early did not dock over the whole window
        out["time_outside_R0_s"] = float(out["time_outside_R0_s"]) + max(0.0, scn.timing.duration_s - t_end)
        out["R_max_m"] = math.inf if not np.isfinite(out["R_max_m"]) else out["R_max_m"]
    return out


def _contents(res: RunResult, metrics: dict | None = None) -> tuple[np.ndarray, dict, dict]:
    """(time, {name: (values, attributes)}, global attributes) of a run: what to_dataset and
    write_result store, from the one declaration of ``sim.log.LOG_GROUPS`` and the controller's
    OUTPUT fields."""
    t = res.column("t").copy()
    data_vars = {}
    for group in LOG_GROUPS[1:]:
        block = res.column(group.field)
        if block.ndim == 1:
            block = block[:, None]
        for j, (name, units, long_name) in enumerate(group.elements):
            data_vars[name] = (block[:, j].copy(), {"units": units, "long_name": long_name})
    fields = _output_fields(res.controller)
    if res.controller_log.shape[0] > 1:
        for name in res.controller_log.dtype.names:
            units, long_name = fields.get(name, ("", name))
            data_vars[name] = (res.controller_log[name][: res.rows].copy(),
                               {"units": units, "long_name": long_name, "source": "controller"})
    scn = res.setup.scenario
    resolved = scn.with_updates(controller={"kind": res.controller})
    attrs = dict(
        title=f"aardock docking run: {scn.name}, controller {res.controller}",
        aardock_version=__version__,
        scenario_json=resolved.model_dump_json(),
        controller=res.controller,
        world=world_of(scn),
        status="diverged" if res.diverged else "completed",
        diverged=int(res.diverged),
        divergence_reason=res.reason,
        frame="north-east-down, z = -altitude; SI units, radians",
    )
    if metrics is not None:
        attrs["metrics_json"] = json.dumps(metrics, default=float)
    return t, data_vars, attrs


def to_dataset(res: RunResult, metrics: dict | None = None):
    """Every logged signal as a variable with units and a long name (from the one declaration
    of ``sim.log.LOG_GROUPS`` and the controller's OUTPUT fields); the fully resolved scenario,
    the controller used, the world and the outcome in the attributes. An ``xarray.Dataset``."""
    import xarray as xr

    t, data_vars, attrs = _contents(res, metrics)
    ds = xr.Dataset({n: ("time", v, a) for n, (v, a) in data_vars.items()},
                    coords={"time": ("time", t, {"units": "s"})})
    ds.attrs.update(attrs)
    return ds


def _output_fields(controller: str) -> dict:
    """{field: (units, long name)} of a controller's OUTPUT, where it declares them."""
    from ..control.cascade import CASCADE_OUTPUT_FIELDS

    return {f.name: (f.units, f.long_name) for f in CASCADE_OUTPUT_FIELDS}


def world_of(scn) -> str:
    """'paper' when every actuator, sensor and model is the paper's idealised one, else 'realistic'
    (any actuator model but "ideal", any lag or any rate limit, any non-ideal sensor, the full
    aerodynamics, a controller slower than the step or a computation delay counts as realistic)."""
    a = scn.actuators
    lags = (a.surface_tau_s, a.throttle_tau_s, a.throttle_tau_up_s, a.throttle_tau_down_s)
    rates = (a.aileron_rate_dps, a.elevator_rate_dps, a.rudder_rate_dps)
    ideal_act = a.model == "ideal" and all(not v for v in lags) and all(r is None for r in rates)
    ideal = (scn.sensors.ideal and ideal_act and scn.receiver.aerodynamics == "paper"
             and scn.control_every == 1 and scn.command_delay_steps == 0)
    return "paper" if ideal else "realistic"


def result_name(scenario_name: str, controller: str, seed: int) -> str:
    """File name of a run: ``<scenario>-<controller>-seed<seed>.nc``, each part sanitised
    (:func:`aardock.io.paths.safe_name`: no separators, no '..', length capped)."""
    stem = f"{safe_name(scenario_name, 'scenario')}-{safe_name(controller, 'controller')}-seed{safe_name(seed, '0')}"
    return f"{safe_name(stem)}.nc"


def result_path(out_dir: str | Path, scenario_name: str, controller: str, seed: int) -> Path:
    """The resolved path a run would be written to, checked to lie inside out_dir."""
    return inside(out_dir, result_name(scenario_name, controller, seed))


def write_result(res: RunResult, out_dir: str | Path, metrics: dict | None = None, *,
                 overwrite: bool = False) -> Path:
    """Write the run to ``<out_dir>/<scenario>-<controller>-seed<seed>.nc`` and return the path.

    The name is sanitised and the path checked to lie inside out_dir (created if missing, and
    checked writable); an existing file is replaced only with overwrite=True (ValueError naming
    the file otherwise). The file is written under a temporary name and renamed into place. The
    content is that of :func:`to_dataset` (netCDF-4: HDF5 with a ``time`` dimension scale, as
    h5netcdf writes it; ``xarray.open_dataset(path, engine="h5netcdf")`` reads it back to the same
    Dataset), written without building the Dataset, which keeps a command that only writes runs
    off xarray, pandas and dask.
    """
    folder = output_dir(out_dir, "out_dir")
    scn = res.setup.scenario
    path = result_path(folder, scn.name, res.controller, scn.flows.seed)
    refuse_existing([path], overwrite, "overwrite=True")
    t, data_vars, attrs = _contents(res, metrics)

    def write(tmp):
        # netCDF-4 (HDF5 with dimension scales, as h5netcdf writes it), through h5py directly:
        # h5netcdf's bookkeeping costs ~3 ms a variable, a third of a short run's wall time
        import h5py

        with h5py.File(tmp, "w", track_order=True) as f:
            tv = f.create_dataset("time", data=t, fillvalue=np.nan)
            tv.make_scale("time")
            tv.attrs["units"] = "s"
            for name, (values, a) in data_vars.items():
                v = f.create_dataset(name, data=values, fillvalue=np.nan if values.dtype.kind == "f" else None)
                v.dims[0].attach_scale(tv)
                for k, val in a.items():
                    v.attrs[k] = val
            for k, val in attrs.items():
                f.attrs[k] = val

    return atomic_write(path, write)
