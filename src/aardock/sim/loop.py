"""The compiled docking loop.

One controller step (dt) advances, in this order: the tanker (straight and level, north), the
flow field over the receiver and at the hose nodes (the tanker wake evaluated every
``w.wake_every`` steps and extrapolated linearly between, ``flows.total``; 1: every step), the
sensing stage (truth -> measurement) and the navigation filter shared by every controller (on,
it steps with the controller's sample and its output is held in between; off, it copies the
measurement every step), the controller (measurement and its own aircraft model only; every ``control_every`` steps, its
command held in between and applied ``command_delay_steps`` later), the actuators, the receiver
plant (RK4, truth) and the hose (``hose_substeps`` RK4 substeps). Every truth signal goes into
one preallocated log row (``sim.log.LOG_ROW``) and the controller's own signals into its
OUTPUT record. A run that leaves the model's validity stops with the step and the reason
(``sim.divergence``) and keeps the rows up to that step.

Docking (``w.dock_on``, scenario ``[docking]``): after the sensing stage the phase machine
(``docking.phases.phase_step``) sets the controller's ground-speed reference and, once the
drogue is captured, its y-z station (tracking off); contact is the truth crossing of the
coupling plane (``docking.contact``). While captured the drogue is latched on the probe tip
(the coupling's spring-damper, ``hose.lumped.hose_accel_ext``, with the tip moving over each
hose step from its state before to its state after the plant step) and the reel
(``hose.reel``) sets the trailed length. With docking off none of this runs and
the loop is the paper's tracking loop, unchanged.
"""

from __future__ import annotations

import numpy as np
from numba import njit

from ..compiled import OPTIONS, kernel
from ..control.actuators import servo_step
from ..control.registry import controller_init, controller_step
from ..docking.contact import coupling_geometry, hose_shape, probe_velocity
from ..docking.phases import PH_BREAKAWAY, phase_step
from ..flows.total import node_winds, receiver_wind, wake_schedule
from ..hose.lumped import hose_step, hose_step_ext, hose_tensions
from ..receiver.atmosphere import density
from ..receiver.flightpath import FLIGHT_STATE, flight_state_from, flight_state_vector
from ..receiver.frames import dcm_body_to_ned
from ..receiver.plant import plant_rk4_step
from ..sensing.measurement import MEASUREMENT
from ..sensing.navigation import NAV_STATE, align_station, navigate
from ..sensing.sensors import sense, store_truth
from .divergence import HOSE_TENSION_LIMIT_N, divergence_code
from .log import HOSE_SHAPE_NODES
from .online_metrics import accumulate


@kernel
def init_controller(cp, cs, meas, u0, rho, g, ac_model):
    """Start the controller (records as length-1 arrays) from the first measurement."""
    controller_init(cp[0], cs[0], meas[0], u0, rho, g, ac_model)


@njit(nogil=True, **OPTIONS)  # a multi-threaded Dask worker runs its runs at once
def run_loop(w, n_steps, control_on, ac_model, cp, cstate, cout, sp, ring, noise, meas, x, u_act,
             hpos, hvel, log, status, sat_time, om, dstate, attempts):
    """Advance the docking system n_steps steps of w.dt_s, logging n_steps + 1 rows.

    w: World; ac_model: the controller's copy of the aircraft data; cp, cstate: the
    controller's parameter and state records (length-1 arrays);
    cout: its OUTPUT log (n_steps + 1 rows, or 1 row when not logged); sp, ring, noise, meas:
    the sensing stage; x (13,), u_act (4,), hpos, hvel (nodes, 3): truth state, updated in
    place. control_on = False holds the receiver in formation (it moves north at the tanker's
    speed at its initial attitude; the hose-alone runs). status[0] <- rows written,
    status[1] <- divergence code (0 = none). log: n_steps + 1 rows, or 1 row for a run without
    a log (campaigns); om: the on-the-fly metrics accumulator (``sim.online_metrics``), always fed.
    dstate: the docking phase machine's state (``docking.phases.DOCK_STATE``, length 1) and
    attempts its ATTEMPT records, both updated in place (ignored with docking off).
    """
    nn = hpos.shape[0]
    dt = w.dt_s
    V_t = w.tanker_speed_mps
    ac = w.ac_true
    C = np.zeros((3, 3))
    Cbn = np.zeros((3, 3))
    # the flight state lives in an array that stays referenced through the loop: a record taken
    # from a temporary array (np.zeros(1, dtype)[0]) does not keep it alive in numba, whose
    # memory is then freed and reused under the record (numba/numba issues 8051, 9698); writing
    # the flight state there every step corrupted the heap now and then
    fs_rec = np.zeros(1, FLIGHT_STATE)
    tmp3 = np.zeros(3)
    tmp6 = np.zeros(6)
    gust6 = np.zeros(6)
    wake_ned = np.zeros(3)
    wind = np.zeros(3)
    wrates = np.zeros(3)
    wnodes = np.zeros((nn, 3))
    # the wake at the nodes and over the receiver at its last two evaluations (every w.wake_every
    # steps), extrapolated between them
    wake_nodes = np.zeros((2, nn, 3))
    wake_recv = np.zeros((2, 1, 6))
    tank = np.zeros(3)
    pod = np.zeros(3)
    pod_v = np.zeros(3)
    pod_a = np.zeros(3)
    ext = np.zeros(3)
    u_cmd = np.zeros(4)
    nav = np.zeros(1, NAV_STATE)        # the navigation filter of this run
    meas_c = np.zeros(1, MEASUREMENT)   # what the controller receives (filtered measurement)
    u_ctrl = np.zeros(4)
    # computation delay: the commands of the last d + 1 steps, row k mod (d + 1) holds step k's;
    # before the first command the actuators hold their initial (trim) position
    n_cmd = w.command_delay_steps + 1
    cmd_ring = np.zeros((n_cmd, 4))
    for j in range(n_cmd):
        for i in range(4):
            cmd_ring[j, i] = u_act[i]
    rel = np.zeros(3)
    pwork = np.zeros(89)
    probe = np.zeros(3)
    rel_aim = np.zeros(3)
    C1 = np.zeros((3, 3))
    probe1 = np.zeros(3)
    tip_v1 = np.zeros(3)
    tip_now = np.zeros((2, 3))
    reel_x = np.zeros(2)
    station = np.zeros(2)
    station[0], station[1] = w.station_yz[0], w.station_yz[1]
    vk_ref = w.vk_ref_mps
    dock_on = control_on and w.dock_on
    dp = w.dock_params[0]
    rp = w.reel_params[0]
    d = dstate[0]
    tension = hose_tensions(w.hose_work, nn - 1)
    n_links = nn - 1
    pod_v[0] = V_t
    status[1] = 0
    log_ctrl = cout.shape[0] > 1
    log_all = log.shape[0] > 1
    # the log's columns, each viewed once: a field taken from the row record at every step
    # would make (and release, with its reference count) a new array view per field per step
    lg_t, lg_x, lg_fs, lg_u_cmd, lg_u_act = log.t, log.x, log.fs, log.u_cmd, log.u_act
    lg_drogue, lg_probe, lg_wind, lg_wind_rates = log.drogue, log.probe, log.wind, log.wind_rates
    lg_wake, lg_wind_drogue, lg_wind_estimate = log.wake, log.wind_drogue, log.wind_estimate
    lg_e_yz, lg_gust, lg_tanker_n, lg_hose_nodes = log.e_yz, log.gust, log.tanker_n, log.hose_nodes
    lg_coupling, lg_drogue_axis, lg_vk_ref = log.coupling, log.drogue_axis, log.vk_ref
    lg_hose, lg_dock_phase = log.hose, log.dock_phase
    # every array the steps read, taken once: a slice, a row or a member of the World taken
    # inside the loop is a new array view, with a reference count taken and dropped, each step
    x_pos, x_quat = x[0:3], x[6:10]
    drogue_node, pre_drogue_node = hpos[nn - 1], hpos[nn - 2]
    probe_body, nose_body = ac.probe_body_m, ac.nose_body_m
    flow_params, gust_table, wake_params, bow_params = w.flow_params, w.gust_table, w.wake_params, w.bow_params
    sample_pts, sample_wts, sample_groups, sample_work = w.sample_pts, w.sample_wts, w.sample_groups, w.sample_work
    act_lo, act_hi, act_tau, act_tau_down, act_rate = w.act_lo, w.act_hi, w.act_tau, w.act_tau_down, w.act_rate
    hose_params, hose_work, nav_params = w.hose_params, w.hose_work, w.nav_params
    tanker0_ned, pod_offset_ned = w.tanker0_ned, w.pod_offset_ned
    # the density at the pod: the tanker flies level, so it is computed again only when the
    # pod's height changes (an ISA density is a power)
    z_pod, rho_pod = np.nan, 0.0
    for k in range(n_steps + 1):
        fs = fs_rec[0]
        t = k * dt
        tank[0], tank[1], tank[2] = tanker0_ned[0] + V_t * t, tanker0_ned[1], tanker0_ned[2]
        for i in range(3):
            pod[i] = tank[i] + pod_offset_ned[i]
        dcm_body_to_ned(x_quat, C)
        for i in range(3):
            probe[i] = (x[i] + C[i, 0] * probe_body[0] + C[i, 1] * probe_body[1]
                        + C[i, 2] * probe_body[2])
        if dock_on:
            probe_velocity(x, C, probe_body, d.tip_vel)
        refresh_wake, first_wake, wake_frac = wake_schedule(k, w.wake_every)
        receiver_wind(x_pos, C, tank, flow_params, w.gust_x0, w.gust_dx, gust_table,
                      wake_params, sample_pts, sample_wts, sample_groups, sample_work,
                      Cbn, tmp3, gust6, wake_ned, wind, wrates, wake_recv, refresh_wake, first_wake,
                      wake_frac)
        flight_state_from(x, wind, C, fs)
        node_winds(hpos, tank, x_pos, C, nose_body, fs.airspeed, flow_params, w.gust_x0,
                   w.gust_dx, gust_table, wake_params, bow_params, tmp6, tmp3, wnodes,
                   wake_nodes, refresh_wake, first_wake, wake_frac)
        for i in range(3):
            rel[i] = hpos[nn - 1, i] - probe[i]
        e_y = -rel[1]
        e_z = -rel[2]
        s_cp = coupling_geometry(probe, drogue_node, pre_drogue_node, d.axis, d.radial)
        ci = k if log_ctrl else 0
        if control_on:
            # sensing stage: truth -> measurement; the controller sees nothing else
            if dock_on:  # the relative navigation sees the aim point
                rel_aim[0] = rel[0]
                rel_aim[1] = rel[1] + dp.aim_offset[0]
                rel_aim[2] = rel[2] + dp.aim_offset[1]
                store_truth(sp[0], ring, k, x, fs.airspeed, fs.alpha, fs.beta, rel_aim)
            else:
                store_truth(sp[0], ring, k, x, fs.airspeed, fs.alpha, fs.beta, rel)
            sense(sp[0], ring, k, t, noise, meas[0])
            # the navigation filter shared by every controller (a copy when off), at its own
            # step (the controller's sample; held in between)
            nav_step = k % nav_params[0].every_steps == 0
            if nav_step:
                navigate(nav_params[0], nav[0], meas[0], meas_c[0])
            rho_m = density(meas_c[0].position_ned[2], w.rho_model)
            tracking = t >= w.track_start_s - 1e-9
            if not tracking and nav_step:  # (after a capture tracking is switched off below, not here)
                align_station(nav_params[0], nav[0], meas_c[0], station)
            if dock_on:
                d.s = s_cp
                mr = meas_c[0].drogue_rel_ned
                was = d.captured
                was_phase = d.phase
                vk_ref = phase_step(dp, d, attempts, t, dt, tracking, mr[0],
                                    np.sqrt(mr[1] * mr[1] + mr[2] * mr[2]), C, probe[0] - tank[0], V_t)
                captured_now = d.captured == 1 and was == 0
                opening = dp.breakaway_hold == 1 and d.phase == PH_BREAKAWAY
                if captured_now or (opening and was_phase != PH_BREAKAWAY):
                    # capture, or the start of a breakaway: hold the y-z of this moment
                    d.station[0] = meas_c[0].position_ned[1]
                    d.station[1] = meas_c[0].position_ned[2]
                    station[0], station[1] = d.station[0], d.station[1]
                if captured_now:
                    d.slack_ref_m, d.deflection_ref_m = hose_shape(hpos, d.reel_length_m)
                if d.captured == 1 or opening:
                    tracking = False
            if k % w.control_every == 0:
                controller_step(cp[0], cstate[0], meas_c[0], u_act, tracking, station,
                                vk_ref, rho_m, ac_model, u_ctrl, cout[ci])
            elif log_ctrl:
                cout[ci] = cout[ci - 1]
            row_c = cmd_ring[k % n_cmd]
            for i in range(4):
                row_c[i] = u_ctrl[i]
            row_c = cmd_ring[(k + 1) % n_cmd]  # written at step k - d
            for i in range(4):
                u_cmd[i] = row_c[i]
            servo_step(u_cmd, u_act, act_lo, act_hi, act_tau, act_tau_down, act_rate, dt, sat_time)
        accumulate(om[0], t, w.metrics_start_s, dt, w.r0_m, e_y, e_z, fs.Vk - V_t, u_act)
        if log_all:
            lg_t[k] = t
            for i in range(13):
                lg_x[k, i] = x[i]
            flight_state_vector(fs, lg_fs[k])
            for i in range(4):
                lg_u_cmd[k, i] = u_cmd[i]
                lg_u_act[k, i] = u_act[i]
            for i in range(3):
                lg_drogue[k, i] = hpos[nn - 1, i]
                lg_probe[k, i] = probe[i]
                lg_wind[k, i] = wind[i]
                lg_wind_rates[k, i] = wrates[i]
                lg_wake[k, i] = wake_ned[i]
                lg_wind_drogue[k, i] = wnodes[nn - 1, i]
                lg_wind_estimate[k, i] = meas_c[0].wind_estimate_ned[i]
            lg_e_yz[k, 0], lg_e_yz[k, 1] = e_y, e_z
            for i in range(6):
                lg_gust[k, i] = gust6[i]
            lg_tanker_n[k] = tank[0]
            for j in range(HOSE_SHAPE_NODES):  # the hose's shape, nodes evenly spaced pod -> drogue
                node = (j * (nn - 1)) // (HOSE_SHAPE_NODES - 1)
                for i in range(3):
                    lg_hose_nodes[k, 3 * j + i] = hpos[node, i]
            lg_coupling[k, 0] = s_cp
            lg_coupling[k, 1] = np.sqrt(d.radial[0] ** 2 + d.radial[1] ** 2 + d.radial[2] ** 2)
            for i in range(3):
                lg_drogue_axis[k, i] = d.axis[i]
            lg_vk_ref[k] = vk_ref
            lg_hose[k, 0] = tension[0] if k > 0 else 0.0  # no hose step yet at k = 0
            if dock_on:
                lg_dock_phase[k] = d.phase
                lg_hose[k, 1] = d.max_link_tension_N
                lg_hose[k, 2] = d.reel_length_m
                lg_hose[k, 3] = d.reel_speed_mps
                lg_hose[k, 4] = d.slack_m
                lg_hose[k, 5] = d.deflection_m
            else:
                lg_hose[k, 2] = n_links * hose_params[0].link_length_m
        status[0] = k + 1
        code = divergence_code(x, fs, hpos, e_y, e_z, V_t, u_cmd)
        if code != 0:
            status[1] = code
            return
        if k == n_steps:
            break
        # advance the truth
        if control_on:
            rho_t = density(x[2], w.rho_model)
            plant_rk4_step(x, u_act, wind, wrates, rho_t, w.g_mps2, ac, dt, pwork)
        else:
            x[0] += V_t * dt
        if pod[2] != z_pod:
            z_pod, rho_pod = pod[2], density(pod[2], w.rho_model)
        if not dock_on:
            hose_step(hpos, hvel, pod, pod_v, pod_a, wnodes, rho_pod, ext,
                      hose_params, hose_work, dt, w.hose_substeps)
            continue
        # docking: the reel sets the trailed length, a captured drogue is latched on the probe
        # tip (which moves from its state now to its state after the plant step just taken)
        coupled = d.captured == 1
        if coupled:
            dcm_body_to_ned(x_quat, C1)
            for i in range(3):
                probe1[i] = (x[i] + C1[i, 0] * probe_body[0] + C1[i, 1] * probe_body[1]
                             + C1[i, 2] * probe_body[2])
            probe_velocity(x, C1, probe_body, tip_v1)
        reel_x[0], reel_x[1] = d.reel_length_m, d.reel_speed_mps
        hose_step_ext(hpos, hvel, pod, pod_v, pod_a, wnodes, rho_pod, ext,
                      hose_params, hose_work, dt, w.hose_substeps, rp.on == 1, reel_x,
                      rp.tension_set_N, rp.damping_Nspm, rp.drum_mass_kg, rp.length_full_m,
                      rp.length_min_m, coupled, probe, d.tip_vel, probe1, tip_v1, tip_now)
        d.reel_length_m, d.reel_speed_mps = reel_x[0], reel_x[1]
        d.pod_tension_N = tension[0]
        tmax = tension[0]
        for j in range(1, n_links):
            tmax = max(tmax, tension[j])
        d.max_link_tension_N = tmax
        d.peak_tension_N = max(d.peak_tension_N, tmax)
        if not tmax <= HOSE_TENSION_LIMIT_N:  # overloaded (or non-finite): stop before it blows up
            status[1] = 8
            return
        if coupled:
            sl, defl = hose_shape(hpos, d.reel_length_m)
            d.slack_m = sl - d.slack_ref_m
            d.deflection_m = defl
            d.max_slack_m = max(d.max_slack_m, d.slack_m)
            d.max_whip_m = max(d.max_whip_m, defl - d.deflection_ref_m)
