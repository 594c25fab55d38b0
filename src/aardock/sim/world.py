"""The world bundle: every parameter of the truth (tanker, flows, hose, receiver, actuators)
that the compiled loop needs, as one named tuple of arrays and scalars (built in ``build``).

A named tuple rather than a structured dtype because its members have run-dependent shapes
(hose nodes, gust table, sample points); numba reads its members by name and caches on it.
"""

from __future__ import annotations

from typing import NamedTuple

import numpy as np


class World(NamedTuple):
    """Truth parameters of one run (SI units; arrays as built by ``sim.build``)."""

    dt_s: float               # controller and plant step
    hose_substeps: int        # hose RK4 substeps per step
    track_start_s: float      # start of drogue tracking
    tanker_speed_mps: float   # tanker ground speed (north)
    tanker0_ned: np.ndarray   # (3,) tanker CG at t = 0
    pod_offset_ned: np.ndarray  # (3,) hose pod relative to the tanker CG
    hose_params: np.ndarray   # hose record (``hose.hose_params``)
    hose_work: np.ndarray     # hose scratch
    ac_true: np.ndarray       # truth aircraft parameters
    g_mps2: float             # gravity
    rho_model: int            # 0 ISA, 1 exponential
    flow_params: np.ndarray   # flow switches and steady wind (``flows.total``)
    gust_x0: float            # frozen gust field: start [m]
    gust_dx: float            # frozen gust field: spacing [m]
    gust_table: np.ndarray    # frozen gust field (n, 6)
    wake_params: np.ndarray   # tanker wake record
    bow_params: np.ndarray    # bow-wave record
    sample_pts: np.ndarray    # receiver flow sample points (body)
    sample_wts: np.ndarray
    sample_groups: np.ndarray
    sample_work: np.ndarray
    act_lo: np.ndarray        # (4,) actuator lower limits
    act_hi: np.ndarray        # (4,) actuator upper limits
    act_tau: np.ndarray       # (4,) actuator lags [s] (throttle: spool-up)
    act_tau_down: np.ndarray  # (4,) actuator lags when decreasing [s] (throttle: spool-down)
    act_rate: np.ndarray      # (4,) actuator rate limits [rad/s, 1/s] (inf: none)
    station_yz: np.ndarray    # (2,) pre-contact CG station (y, z)
    vk_ref_mps: float         # ground-speed reference
    metrics_start_s: float    # start of the metrics window
    r0_m: float               # docking radius R0 of the metrics (paper: 0.3 m)
    control_every: int        # steps per controller sample (1: every step)
    command_delay_steps: int  # computation delay: steps from sampling to applying a command
    dock_on: bool             # the docking event runs (scenario [docking] enabled)
    dock_params: np.ndarray   # docking record (``docking.phases.DOCK_PARAMS``)
    reel_params: np.ndarray   # hose reel record (``hose.reel.REEL_PARAMS``)
    nav_params: np.ndarray    # navigation filter record (``sensing.navigation.NAV_PARAMS``)
    wake_every: int           # steps between evaluations of the tanker wake (extrapolated between; 1: every step)
