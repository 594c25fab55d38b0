"""Set-up of a docking run from a scenario (Python, allocates): trim, settled hose, gust field,
sensors; and the runs themselves (``simulate``, ``simulate_drogue``).

Before ``track_start_s`` the receiver holds its pre-contact station: its CG command is the point
that puts the probe on the drogue's *settled* (mean, turbulence-free) y-z position, a standoff
behind it. From then on the command is eq 12 with the measured (moving) drogue (see
``control.cascade.docking_reference``).
"""

from __future__ import annotations

import math
from collections import OrderedDict
from dataclasses import dataclass

import numpy as np

from ..control import registry
from ..docking.phases import DOCK_PARAMS, PH_OFF, PH_PRECONTACT, new_attempts, new_dock_state
from ..flows.bow_wave import bow_wave_params, load_bow_wave_spec
from ..flows.dryden import DrydenSpec, frozen_gust_field
from ..flows.field import receiver_sample_points
from ..flows.total import flow_switches, receiver_wind, without_turbulence
from ..flows.wake import load_wake_spec, wake_params
from ..hose.lumped import hose_params, hose_workspace, load_hose, static_equilibrium
from ..hose.reel import load_reel, reel_params
from ..io.scenario import Scenario
from ..receiver.aircraft import aircraft_params, load_aircraft, scenario_truth_params
from ..receiver.atmosphere import G0, density
from ..receiver.frames import dcm_body_to_ned
from ..receiver.trim import trim_level
from ..sensing.measurement import MEASUREMENT
from ..sensing.navigation import navigation_params
from ..sensing.sensors import N_NOISE_COLUMNS, N_TRUTH, noise_rows, ring_size, sensor_noise, sensor_params
from .divergence import DIVERGENCE_REASONS, DIVERGENCE_STATE
from .log import LOG_GROUPS, new_log
from .loop import init_controller, run_loop
from .online_metrics import new_online_metrics
from .world import World

# the paper's docking radius R0 (Su et al. 2018, Sec. 5: success is R <= R0 over 30-100 s)
R0_M = 0.3


@dataclass(frozen=True)
class Setup:
    """Everything a run needs, built once from a scenario; ``simulate`` never changes it."""

    scenario: Scenario
    n_steps: int
    world: World
    ac_ctrl: np.ndarray        # the controller's copy of the aircraft data
    trim: object
    x0: np.ndarray             # initial plant state
    u0: np.ndarray             # trim controls
    hose_pos: np.ndarray
    hose_vel: np.ndarray
    drogue_settled: np.ndarray
    sensors: np.ndarray        # sensing record
    noise: np.ndarray          # pre-drawn sensor noise


def _first(*values):
    """The first value that is not None."""
    return next(v for v in values if v is not None)


def actuator_arrays(scn: Scenario, data) -> tuple:
    """(lo, hi, tau_up, tau_down, rate) arrays (4,) [aileron, elevator, rudder, throttle] in rad,
    thrust fraction, s and rad/s (or 1/s): each value from the scenario's [actuators] field, else
    its actuator model's file, else the aircraft file's limits / no lag / no rate limit (inf)."""
    from ..control.actuators import load_actuator_data

    a, lim = scn.actuators, data.actuators
    m = load_actuator_data(a.model)
    surf = [m.aileron, m.elevator, m.rudder] if m is not None else [None] * 3
    limit, rate, tau = [], [], []
    for name, s in zip(("aileron", "elevator", "rudder"), surf, strict=True):
        limit.append(np.radians(_first(getattr(a, f"{name}_limit_deg"), s and s.limit_deg,
                                       getattr(lim, f"{name}_limit_deg"))))
        r = _first(getattr(a, f"{name}_rate_dps"), s and s.rate_limit_dps, math.inf)
        rate.append(np.radians(r) if math.isfinite(r) else math.inf)
        tau.append(_first(a.surface_tau_s, s and s.tau_s, 0.0))
    ai, el, ru = limit
    lo = np.array([-ai, -el, -ru, lim.throttle_min])
    hi = np.array([ai, el, ru, lim.throttle_max])
    up = _first(a.throttle_tau_up_s, a.throttle_tau_s, m and m.engine.tau_up_s, 0.0)
    down = _first(a.throttle_tau_down_s, a.throttle_tau_s, m and m.engine.tau_down_s, 0.0)
    return lo, hi, np.array(tau + [up]), np.array(tau + [down]), np.array(rate + [math.inf])


_TRIM_CACHE: OrderedDict = OrderedDict()
TRIM_CACHE_SIZE = 64


def cached_trim(aircraft: str, altitude_m: float, speed_mps: float, wind_ned_mps, rho_model: int, ac, data):
    """``trim_level``, memoised in this process (campaigns trim once per distinct plant and
    flight condition). The key is the aircraft name or path, the altitude, the speed, the exact
    wind vector, the density model and the exact bytes of the truth aircraft record, so a
    dispersion that changes the plant (mass, inertia, any coefficient) never reuses a trim."""
    wind = tuple(float(w) for w in np.asarray(wind_ned_mps).ravel())
    key = (str(aircraft), float(altitude_m), float(speed_mps), wind, int(rho_model), bytes(ac.tobytes()))
    tr = _TRIM_CACHE.get(key)
    if tr is None:
        tr = trim_level(aircraft, altitude_m, speed_mps, wind_ned_mps=np.array(wind), density_model=rho_model,
                        ac=ac, ac_data=data)
        _TRIM_CACHE[key] = tr
        while len(_TRIM_CACHE) > TRIM_CACHE_SIZE:
            _TRIM_CACHE.popitem(last=False)
    else:
        _TRIM_CACHE.move_to_end(key)
    return tr


_STATICS: dict = {}


def _static_equilibrium(hspec, V_t: float, rho: float) -> np.ndarray:
    """``static_equilibrium`` memoised per process: the key is the whole hose spec (a frozen
    model: every field), the airspeed and the density."""
    key = (hspec.model_dump_json(), float(V_t), float(rho))
    if key not in _STATICS:
        if len(_STATICS) > 64:
            _STATICS.clear()
        _STATICS[key] = static_equilibrium(hspec, V_t, rho, G0)
    return _STATICS[key].copy()


def _geometry(aircraft: str) -> dict:
    from ..io.datafiles import geometry_name, read_data

    return read_data("aircraft", geometry_name(aircraft))


def build(scn: Scenario, hose_state=None) -> Setup:
    """Validate and build all parameters and the initial state of a run.

    hose_state: (pos_rel_tanker, vel_rel, pod_off) of a settled hose to reuse (campaigns).
    """
    data = load_aircraft(scn.receiver.aircraft)
    ac_ctrl = aircraft_params(data)
    ac_true = scenario_truth_params(scn, data)
    rho_model = 1 if scn.receiver.density_model == "exponential" else 0
    V_t, h_t = scn.tanker.speed_mps, scn.tanker.altitude_m
    tanker0 = np.array([0.0, 0.0, -h_t])
    rho = float(density(-h_t, rho_model))
    # flows
    fp = flow_switches(scn.flows.turbulence != "none", scn.flows.wake, scn.flows.bow_wave,
                       scn.flows.steady_wind_ned_mps)
    wspec = load_wake_spec(scn.tanker.name, core=scn.flows.wake_core)
    if scn.tanker.mass_kg is not None:
        wspec = wspec.model_copy(update={"mass_kg": scn.tanker.mass_kg})
    wake_p = wake_params(wspec, scn.tanker.speed_mps, rho, G0)
    geom = _geometry(scn.receiver.aircraft)
    bow_p = bow_wave_params(load_bow_wave_spec(scn.receiver.aircraft))
    pts, wts, groups = receiver_sample_points(
        data.geometry.span_m, geom["tail_arm_m"], geom["fin_height_m"], 9,
        tail_span_m=geom["tail_span_m"], fuselage_length_m=geom["fuselage_length_m"],
        fuselage_nose_x_m=data.geometry.nose_body_m[0],
        chords_m=(data.geometry.chord_m, 0.6 * data.geometry.chord_m, 1.0, 1.0))
    # hose, pod placed so the settled drogue sits at the scenario's station
    hspec = load_hose(scn.hose.name, n_links=scn.hose.n_links)
    hp = hose_params(hspec, G0)
    rel = _static_equilibrium(hspec, V_t, rho)  # nodes relative to the pod
    drogue_target = np.array([scn.hose.pod_x_m + rel[-1, 0], scn.hose.drogue_y_m,
                              -h_t + scn.hose.drogue_below_tanker_m])
    dt = scn.timing.dt_s
    n_steps = int(round(scn.timing.duration_s / dt))
    probe_b = np.array(data.geometry.probe_body_m)
    # receiver trim in the steady wind, re-done below in the wind at its station
    tr = cached_trim(scn.receiver.aircraft, h_t, V_t, np.array(scn.flows.steady_wind_ned_mps), rho_model,
                     ac_true, data)
    if hose_state is None:
        pod_off = drogue_target - rel[-1] - tanker0
        hpos = tanker0 + pod_off + rel
        hvel = np.zeros_like(hpos)
        hvel[:, 0] = V_t
    else:
        hrel, hvel_rel, pod_off = hose_state
        hpos, hvel, pod_off = tanker0 + hrel, hvel_rel.copy(), pod_off.copy()
    gust = (0.0, 1.0, np.zeros((2, 6)))
    if scn.flows.turbulence != "none":
        spec = DrydenSpec(level=scn.flows.turbulence, spec=scn.flows.turbulence_spec,
                          sigma_mps=scn.flows.turbulence_sigma_mps,
                          wingspan_m=data.geometry.span_m, seed=scn.flows.seed)
        x_lo = drogue_target[0] - 200.0
        x_hi = drogue_target[0] + V_t * scn.timing.duration_s + 200.0
        dx = scn.flows.gust_spacing_m or V_t * dt
        gust = frozen_gust_field(x_lo, x_hi, V_t, h_t, spec, dx)
    lo, hi, tau, tau_down, rate = actuator_arrays(scn, data)
    dock = scn.docking
    world = World(dt, scn.timing.hose_substeps, scn.timing.track_start_s, V_t, tanker0,
                  np.asarray(pod_off, float), hp, hose_workspace(scn.hose.n_links), ac_true, G0,
                  rho_model, fp, float(gust[0]), float(gust[1]), gust[2], wake_p, bow_p, pts, wts,
                  groups, np.zeros_like(pts), lo, hi, tau, tau_down, rate, np.zeros(2), V_t,
                  scn.timing.metrics_start_s, R0_M, scn.control_every, scn.command_delay_steps,
                  bool(dock.enabled), dock_params(scn, hspec),
                  reel_params(load_reel(dock.reel) if dock.enabled and dock.reel != "none" else None,
                              hspec.length_m),
                  navigation_params(scn, dt, probe_b, G0), scn.timing.wake_every_steps)
    x0 = tr.state()
    C = np.zeros((3, 3))
    dcm_body_to_ned(x0[6:10], C)

    # docking starts at the pre-contact position, tracking at the paper's standoff
    standoff = dock.precontact_m if dock.enabled else scn.receiver.probe_standoff_m

    def place(drogue):
        probe = drogue - np.array([standoff, 0.0, 0.0])
        return probe - C @ probe_b

    x0[0:3] = place(hpos[-1])
    if hose_state is None and scn.hose.settle_s > 0:
        # settle the hose in the steady flows (wake, bow wave; no turbulence) and re-place the pod
        for _ in range(2):
            settled = _settle(world, x0, hpos, hvel, scn.hose.settle_s)
            if not np.isfinite(settled).all():
                t = scn.timing
                raise ValueError(f"the hose's settling diverged with timing.dt_s = {t.dt_s} s, timing.hose_substeps = "
                                 f"{t.hose_substeps} and hose.n_links = {scn.hose.n_links}: use more hose_substeps, "
                                 f"a smaller dt_s or fewer n_links (aardock.preflight.check_hose_step)")
            shift = drogue_target - settled[-1]
            shift[0] = 0.0
            world = world._replace(pod_offset_ned=world.pod_offset_ned + shift)
            hpos = settled + shift
            x0[0:3] = place(hpos[-1])
    drogue_settled = hpos[-1].copy()
    # re-trim in the wind at the station (wake), then place the receiver
    w0 = station_wind(world, x0)
    tr = cached_trim(scn.receiver.aircraft, h_t, V_t, w0, rho_model, ac_true, data)
    x0 = tr.state()
    dcm_body_to_ned(x0[6:10], C)
    x0[0:3] = place(drogue_settled)
    world = world._replace(station_yz=x0[1:3].copy())
    sp = sensor_params(scn, dt, G0, scn.control_every)
    return Setup(scn, n_steps, world, ac_ctrl, tr, x0, tr.controls(), hpos, hvel, drogue_settled,
                 sp, sensor_noise(sp, noise_rows(sp, n_steps), scn.flows.seed))


def dock_params(scn: Scenario, hspec) -> np.ndarray:
    """The ``DOCK_PARAMS`` record of the scenario's [docking] section (canopy and capture radii
    from the hose data)."""
    d = scn.docking
    rec = np.zeros(1, DOCK_PARAMS)
    p = rec[0]
    p["on"] = 1 if d.enabled else 0
    p["attempts_max"] = d.attempts
    p["closure_mps"] = d.closure_mps
    p["opening_mps"] = d.opening_mps
    p["breakaway_hold"] = 1 if d.breakaway == "hold" else 0
    p["precontact_m"] = d.precontact_m
    p["precontact_tol_m"] = d.precontact_tolerance_m
    p["stabilise_s"] = d.stabilise_s
    p["arm_radius_m"] = d.arm_radius_m
    p["abort_radius_m"] = d.abort_radius_m
    p["kp_along"] = d.along_gain_per_s
    p["vmax_along"] = d.along_speed_max_mps
    p["push_m"] = d.push_m
    p["canopy_radius_m"] = hspec.drogue_radius_m
    p["capture_radius_m"] = hspec.drogue_capture_radius_m or 0.0
    p["aim_offset"] = d.aim_offset_m
    return rec


def new_docking(world: World, n_attempts: int):
    """(DOCK_STATE, ATTEMPT records) at the start of a run."""
    rp = world.reel_params[0]
    d = new_dock_state(PH_PRECONTACT if world.dock_on else PH_OFF, float(rp["length_full_m"]),
                       world.station_yz)
    return d, new_attempts(n_attempts)


def station_wind(world: World, x: np.ndarray) -> np.ndarray:
    """Steady effective wind (no turbulence) over the receiver at state x, t = 0."""
    fp = without_turbulence(world.flow_params)
    C = np.zeros((3, 3))
    dcm_body_to_ned(x[6:10], C)
    out = [np.zeros(3) for _ in range(5)]
    receiver_wind(x[0:3], C, world.tanker0_ned, fp, 0.0, 1.0, np.zeros((2, 6)), world.wake_params,
                  world.sample_pts, world.sample_wts, world.sample_groups, world.sample_work.copy(),
                  np.zeros((3, 3)), out[0], np.zeros(6), out[1], out[2], out[3], np.zeros((2, 1, 6)), True, True, 0.0)
    return out[2]


def _settle(world: World, x0: np.ndarray, hpos, hvel, settle_s: float) -> np.ndarray:
    """Hose positions after settle_s of steady flows with the receiver held at x0 (relative)."""
    n = int(round(settle_s / world.dt_s))
    fp = without_turbulence(world.flow_params)
    hpos, hvel = hpos.copy(), hvel.copy()
    run_open(world._replace(flow_params=fp), x0, n, hpos, hvel, log=False)
    # back to the time-0 frame: the tanker has moved V t north
    hpos[:, 0] -= world.tanker_speed_mps * n * world.dt_s
    return hpos


def _idle_controller():
    spec = registry.get("bhosm")
    return (np.zeros(1, spec.params), np.zeros(1, spec.state), np.zeros(1, spec.output))


def _idle_sensing():
    from ..sensing.sensors import SENSOR_PARAMS

    sp = np.zeros(1, SENSOR_PARAMS)
    sp[0]["hold_steps"] = 1
    sp[0]["noise_every"] = 1
    return sp, np.zeros((1, N_TRUTH)), np.zeros((1, N_NOISE_COLUMNS)), np.zeros(1, MEASUREMENT)


def run_open(world: World, x0, n, hpos, hvel, log: bool = True):
    """The hose with the receiver held in formation at x0's attitude (no control): the loop's
    hose-alone mode. hpos, hvel advance in place; returns (log, rows, code). log = False keeps
    no log (the hose settling of ``build``)."""
    log = new_log(n + 1 if log else 1)
    status = np.zeros(2, dtype=np.int64)
    cp, cs, co = _idle_controller()
    sp, ring, noise, meas = _idle_sensing()
    x = x0.copy()
    u = np.zeros(4)
    ds, att = new_docking(world, 1)
    run_loop(world, n, False, world.ac_true, cp, cs, co, sp, ring, noise, meas, x, u, hpos, hvel,
             log, status, np.zeros(4), new_online_metrics(), ds, att)
    return log, int(status[0]), int(status[1])


@dataclass
class RunResult:
    """One run: the truth log, the controller's own log, and how it ended."""

    setup: Setup
    log: np.ndarray            # LOG_ROW rows
    controller_log: np.ndarray  # the controller's OUTPUT rows
    rows: int
    diverged: bool
    reason: str
    divergence_time_s: float | None
    sat_time: np.ndarray
    controller: str
    online_metrics: np.ndarray  # the loop's accumulator (sim.online_metrics.ONLINE_METRICS)
    dock_state: np.ndarray | None = None  # the phase machine's final state (docking.phases.DOCK_STATE)
    attempts: np.ndarray | None = None    # its ATTEMPT records (the first dock_state.attempts_used)

    @property
    def has_log(self) -> bool:
        """False for a metrics-only run (``simulate(..., log=False)``)."""
        return self.log.shape[0] > 1

    @property
    def end_time_s(self) -> float:
        """Time of the last step run."""
        return (self.rows - 1) * self.setup.world.dt_s

    def column(self, name: str) -> np.ndarray:
        """A log field (``sim.log.LOG_GROUPS``) or a controller output field, over the rows run."""
        if not self.has_log:
            raise ValueError("this run kept no log (simulate(..., log=False)); rerun it with log=True")
        if name in self.log.dtype.names:
            return self.log[name][: self.rows]
        if self.controller_log.dtype.names and name in self.controller_log.dtype.names:
            return self.controller_log[name][: self.rows]
        known = [g.field for g in LOG_GROUPS] + list(self.controller_log.dtype.names or ())
        raise KeyError(f"no logged signal {name!r}; known: {', '.join(known)}")


def simulate(scn: Scenario, controller=None, setup: Setup | None = None,
             log_controller: bool = True, log: bool = True) -> RunResult:
    """Run one docking simulation of the scenario.

    controller: a registered name ("bhosm", "flc", ...), a controller module following
    ``control.registry``'s interface, or None for the scenario's ``controller.kind``.
    setup: a prebuilt ``build(scn)`` to reuse (it is not modified). log = False keeps no log
    (and no controller log): the metrics are accumulated in the loop either way, so a
    metrics-only run and a full-log run of the same scenario give identical metrics.
    """
    spec = registry.get(controller or scn.controller.kind)
    setup = setup or build(scn)
    world = setup.world
    n = setup.n_steps
    cp = spec.build_params(scn)
    cs = np.zeros(1, spec.state)
    co = np.zeros(n + 1 if (log and log_controller) else 1, spec.output)
    log = new_log(n + 1 if log else 1)
    om = new_online_metrics()
    status = np.zeros(2, dtype=np.int64)
    x = setup.x0.copy()
    u = setup.u0.copy()
    hpos, hvel = setup.hose_pos.copy(), setup.hose_vel.copy()
    sp = setup.sensors
    ring = np.zeros((ring_size(sp), N_TRUTH))
    meas = np.zeros(1, MEASUREMENT)
    _first_measurement(world, sp, ring, setup.noise, meas, x, hpos)
    rho_m = float(density(meas[0]["position_ned"][2], world.rho_model))
    loop, init = _loop_for(spec)
    marker = _announce_compile(spec)
    init(cp, cs, meas, u, rho_m, world.g_mps2, setup.ac_ctrl)
    sat = np.zeros(4)
    ds, att = new_docking(world, scn.docking.attempts)
    loop(world, n, True, setup.ac_ctrl, cp, cs, co, sp, ring, setup.noise, meas, x, u, hpos, hvel,
         log, status, sat, om, ds, att)
    if marker is not None:
        _mark_compiled(marker)
    rows, code = int(status[0]), int(status[1])
    reason, t_div = "", None
    if code:
        t_div = round((rows - 1) * world.dt_s, 9)  # a whole number of steps, without the product's round-off
        reason = (f"diverged at t = {t_div:.2f} s: {DIVERGENCE_REASONS[code]} "
                  f"(state {DIVERGENCE_STATE[code]})")
    return RunResult(setup, log, co, rows, bool(code), reason, t_div, sat, spec.name, om, ds, att)


def _first_measurement(world, sp, ring, noise, meas, x, hpos):
    """The measurement at t = 0, for the controller's init (same stage as in the loop)."""
    from ..receiver.flightpath import flight_state_from, new_flight_state
    from ..sensing.sensors import sense, store_truth

    C = np.zeros((3, 3))
    dcm_body_to_ned(x[6:10], C)
    w0 = station_wind(world, x)
    fs = new_flight_state()
    flight_state_from(x, w0, C, fs)
    ac = world.ac_true

    probe = x[0:3] + C @ ac.probe_body_m
    store_truth(sp[0], ring, 0, x, fs.airspeed, fs.alpha, fs.beta, hpos[-1] - probe)
    sense(sp[0], ring, 0, 0.0, noise, meas[0])


_UNCACHED: dict = {}
_ANNOUNCED: set = set()


def _announce_compile(spec):
    """Say on stderr, once, that kernels are being compiled (a cold start takes tens of
    seconds). Returns the marker path to touch once compiled, or None when warm."""
    import os
    import sys

    if spec.name in _ANNOUNCED:
        return None
    _ANNOUNCED.add(spec.name)
    if not spec.shipped:
        print(f"compiling the loop for controller {spec.name!r} (once per process)...",
              file=sys.stderr, flush=True)
        return None
    try:
        cache = run_loop._cache
        marker = os.path.join(cache._cache_path, f"aardock-warm-{spec.name}")
        if os.path.exists(cache._cache_file._index_path) and os.path.exists(marker):
            return None
    except (AttributeError, OSError):
        return None
    print(f"compiling kernels for {spec.name} (first run only, about half a minute)...",
          file=sys.stderr, flush=True)
    return marker


def _mark_compiled(marker: str) -> None:
    try:
        with open(marker, "w") as f:
            f.write("numba cache of the docking loop is warm\n")
    except OSError:
        pass


def _loop_for(spec):
    """The compiled loop and init: cached for shipped controllers; for a user's controller,
    compiled once per process (numba's cache would not see a change to the user's source)."""
    if spec.shipped:
        return run_loop, init_controller
    if not _UNCACHED:
        from numba import njit

        from ..compiled import OPTIONS

        _UNCACHED["loop"] = njit(**{**OPTIONS, "cache": False}, nogil=True)(run_loop.py_func)
        _UNCACHED["init"] = njit(**{**OPTIONS, "cache": False})(init_controller.py_func)
    return _UNCACHED["loop"], _UNCACHED["init"]


def simulate_drogue(scn: Scenario, duration_s: float | None = None) -> dict:
    """The hose-drogue alone in the scenario's flows, the receiver held at its pre-contact
    station (for the bow wave). Returns time, drogue positions (NED) and the log."""
    duration_s = scn.timing.duration_s if duration_s is None else float(duration_s)
    if not duration_s > 0:
        raise ValueError(f"--duration-s = {duration_s} must be > 0")
    if duration_s > scn.timing.duration_s:  # the gust field must cover the longer run
        scn = scn.with_updates(timing={"duration_s": duration_s})
    setup = build(scn)
    n = int(round(duration_s / scn.timing.dt_s))
    hpos, hvel = setup.hose_pos.copy(), setup.hose_vel.copy()
    log, rows, code = run_open(setup.world, setup.x0, n, hpos, hvel)
    return {"t": log["t"][:rows], "drogue": log["drogue"][:rows],
            "wind_drogue": log["wind_drogue"][:rows], "setup": setup,
            "diverged": bool(code), "reason": DIVERGENCE_REASONS[code]}


def drogue_statistics(t: np.ndarray, drogue: np.ndarray, t0: float = 30.0) -> dict:
    """Ranges, standard deviations and means of the drogue centre over t >= t0 (NED, m)."""
    m = t >= t0 - 1e-9
    if np.count_nonzero(m) < 2:
        raise ValueError(f"fewer than two samples after t0 = {t0} s")
    y, z = drogue[m, 1], drogue[m, 2]
    return {"y_range_m": float(np.ptp(y)), "z_range_m": float(np.ptp(z)),
            "y_std_m": float(np.std(y)), "z_std_m": float(np.std(z)),
            "mean_y_m": float(np.mean(y)), "mean_z_m": float(np.mean(z)),
            "window_s": [float(t[m][0]), float(t[m][-1])]}

