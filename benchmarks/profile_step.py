"""Where a docking step's time goes: each part of the loop timed alone, in compiled code, on the
case2-moderate set-up (20-link hose, BHOSM), next to the whole loop with and without its log.

    PYTHONPATH=src python benchmarks/profile_step.py [--write]     # --write: its section of docs/PERFORMANCE.md

Each part runs N times in its own compiled loop on the state of a real set-up (the receiver at
its station, the settled hose); the figure is the best of 5 repetitions, in microseconds per
controller step (dt = 0.02 s). The parts do not add up exactly to the loop: the loop also
builds the flight state, the tanker and pod positions, and checks divergence.
"""

from __future__ import annotations

import argparse
import platform
import time
from pathlib import Path

import numpy as np

from aardock.compiled import kernel
from aardock.control.actuators import servo_step
from aardock.control.registry import controller_init, controller_step
from aardock.flows.total import node_winds, receiver_wind, wake_schedule
from aardock.hose.lumped import hose_step
from aardock.receiver.atmosphere import density
from aardock.receiver.frames import dcm_body_to_ned
from aardock.receiver.plant import plant_rk4_step
from aardock.sensing.sensors import N_TRUTH, ring_size, sense, store_truth

N = 5000


@kernel
def _plant(n, x0, u, wind, wr, rho, g, ac, dt):
    x = x0.copy()
    work = np.zeros(89)
    for _ in range(n):
        plant_rk4_step(x, u, wind, wr, rho, g, ac, dt, work)
        x[:] = x0  # stay at the operating point
    return x[0]


@kernel
def _receiver_flows(n, w, x):
    C, Cbn = np.zeros((3, 3)), np.zeros((3, 3))
    tmp3, gust6, wake, wind, wr = np.zeros(3), np.zeros(6), np.zeros(3), np.zeros(3), np.zeros(3)
    hist = np.zeros((2, 1, 6))
    tank = w.tanker0_ned.copy()
    dcm_body_to_ned(x[6:10], C)
    s = 0.0
    for k in range(n):
        tank[0] = w.tanker0_ned[0] + w.tanker_speed_mps * k * w.dt_s
        refresh, first, frac = wake_schedule(k, w.wake_every)
        receiver_wind(x[0:3], C, tank, w.flow_params, w.gust_x0, w.gust_dx, w.gust_table, w.wake_params,
                      w.sample_pts, w.sample_wts, w.sample_groups, w.sample_work, Cbn, tmp3, gust6, wake,
                      wind, wr, hist, refresh, first, frac)
        s += wind[0]
    return s


@kernel
def _node_flows(n, w, x, hpos):
    C = np.zeros((3, 3))
    dcm_body_to_ned(x[6:10], C)
    tmp6, tmp3 = np.zeros(6), np.zeros(3)
    out = np.zeros((hpos.shape[0], 3))
    tank = w.tanker0_ned.copy()
    s = 0.0
    hist = np.zeros((2, hpos.shape[0], 3))
    for k in range(n):
        refresh, first, frac = wake_schedule(k, w.wake_every)
        node_winds(hpos, tank, x[0:3], C, w.ac_true.nose_body_m, 200.0, w.flow_params, w.gust_x0, w.gust_dx,
                   w.gust_table, w.wake_params, w.bow_params, tmp6, tmp3, out, hist, refresh,
                   first, frac)
        s += out[-1, 0]
    return s


@kernel
def _hose(n, w, hpos0, hvel0, wnodes):
    hpos, hvel = hpos0.copy(), hvel0.copy()
    pod = w.tanker0_ned + w.pod_offset_ned
    pod_v, pod_a, ext = np.zeros(3), np.zeros(3), np.zeros(3)
    pod_v[0] = w.tanker_speed_mps
    for _ in range(n):
        hose_step(hpos, hvel, pod, pod_v, pod_a, wnodes, density(pod[2], w.rho_model), ext, w.hose_params,
                  w.hose_work, w.dt_s, w.hose_substeps)
        hpos[:] = hpos0
        hvel[:] = hvel0
    return hpos[-1, 0]


@kernel
def _sensing_actuators(n, w, sp, ring, noise, meas, x):
    rel = np.zeros(3)
    u_cmd, u_act, sat = np.zeros(4), np.zeros(4), np.zeros(4)
    for k in range(n):
        store_truth(sp[0], ring, k, x, 200.0, 0.02, 0.0, rel)
        sense(sp[0], ring, k, k * w.dt_s, noise, meas[0])
        servo_step(u_cmd, u_act, w.act_lo, w.act_hi, w.act_tau, w.act_tau_down, w.act_rate, w.dt_s, sat)
    return meas[0].position_ned[0]


def _best(f, *args, reps=5):
    f(10, *args)  # compile / load
    best = np.inf
    for _ in range(reps):
        t0 = time.perf_counter()
        f(N, *args)
        best = min(best, time.perf_counter() - t0)
    return best / N * 1e6


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--write", action="store_true", help="write docs/PERFORMANCE.md")
    a = ap.parse_args()
    import aardock
    from aardock.control import registry
    from aardock.io.scenario import load_scenario
    from aardock.sensing.measurement import MEASUREMENT
    from aardock.sim import build, simulate
    from aardock.sim.build import _first_measurement

    scn = load_scenario("case2-moderate")
    setup = build(scn)
    w, x0 = setup.world, setup.x0
    rho = float(density(x0[2], w.rho_model))
    # the whole loop, with and without its log
    simulate(scn, "bhosm", setup=setup)
    simulate(scn, "bhosm", setup=setup, log=False)
    loop = {"full log": np.inf, "metrics only": np.inf}
    for _ in range(9):  # interleaved, so that both modes see the same machine
        for mode, kw in (("full log", {}), ("metrics only", {"log": False})):
            t0 = time.perf_counter()
            simulate(scn, "bhosm", setup=setup, **kw)
            loop[mode] = min(loop[mode], (time.perf_counter() - t0) / setup.n_steps * 1e6)
    wind = np.zeros(3)
    plural = "s" if w.hose_substeps > 1 else ""
    parts = {
        "plant (RK4, 4 force evaluations)": _best(_plant, x0, setup.u0, wind, np.zeros(3), rho, w.g_mps2,
                                                  w.ac_true, w.dt_s),
        "flows at the receiver (gusts, wake sampled on the airframe)": _best(_receiver_flows, w, x0),
        "flows at the hose nodes (21 nodes)": _best(_node_flows, w, x0, setup.hose_pos),
        f"hose ({w.hose_substeps} RK4 substep{plural}, 20 links)": _best(_hose, w, setup.hose_pos, setup.hose_vel,
                                                                 np.zeros_like(setup.hose_pos)),
    }
    sp = setup.sensors
    ring = np.zeros((ring_size(sp), N_TRUTH))
    meas = np.zeros(1, MEASUREMENT)
    parts["sensing and actuators"] = _best(_sensing_actuators, w, sp, ring, setup.noise, meas, x0)
    # the controller alone (observers + laws), timed through the registry's compiled dispatch
    spec = registry.get("bhosm")
    cp, cs = spec.build_params(scn), np.zeros(1, spec.state)
    out = np.zeros(1, spec.output)
    _first_measurement(w, sp, ring, setup.noise, meas, x0.copy(), setup.hose_pos)
    parts["controller: observers, TDs, BHOSM laws"] = _best(_bhosm_steps, cp, cs, meas, setup.u0, rho,
                                                             w.g_mps2, setup.ac_ctrl, out, w.station_yz)
    parts["logging (full log minus metrics-only loop)"] = loop["full log"] - loop["metrics only"]
    rows = [(k, v) for k, v in parts.items()]
    lines = ["| part of one step | us per step | share of the metrics-only loop |", "|---|---|---|"]
    for k, v in rows:
        lines.append(f"| {k} | {v:.2f} | {100 * v / loop['metrics only']:.0f} % |")
    lines.append(f"| **whole loop, metrics only** | **{loop['metrics only']:.2f}** | 100 % |")
    lines.append(f"| whole loop, full log | {loop['full log']:.2f} | |")
    table = "\n".join(lines)
    print(table)
    if a.write:
        import numba
        from _doc_section import write_section

        doc = ["## Where a docking step's time goes (`benchmarks/profile_step.py`)", "",
               f"Machine: {_cpu_name()}, {_cores()} cores, {platform.system()} {platform.machine()}; Python "
               f"{platform.python_version()}, numba {numba.__version__}, aardock {aardock.__version__}.", "",
               f"Scenario case2-moderate (paper's world), BHOSM, dt = 0.02 s, 20-link hose, "
               f"{w.hose_substeps} hose substep{plural} per step; best of 5 "
               "repetitions of 5,000 calls of each part in its own compiled loop; the whole loop best of 9, "
               "as `simulate` runs it (with its set-up of the run's arrays).", "", table]
        print("wrote", write_section("profile_step", "\n".join(doc)))


@kernel
def _bhosm_steps(n, cp, cs, meas, u0, rho, g, ac, out, station_yz):
    u_cmd = np.zeros(4)
    controller_init(cp[0], cs[0], meas[0], u0, rho, g, ac)
    for _ in range(n):
        controller_step(cp[0], cs[0], meas[0], u0, True, station_yz, 200.0, rho, ac, u_cmd, out[0])
    return u_cmd[0]


def _cpu_name() -> str:
    try:
        for line in Path("/proc/cpuinfo").read_text().splitlines():
            if line.startswith("model name"):
                return line.split(":", 1)[1].strip()
    except OSError:
        pass
    return platform.processor() or "unknown CPU"


def _cores() -> int:
    import os

    return os.cpu_count() or 1


if __name__ == "__main__":
    main()
