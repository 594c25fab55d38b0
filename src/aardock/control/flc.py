"""FLC: the feedback-linearisation comparison of Su et al. 2018 (eq 48).

The same cascade, observers and TDs as BHOSM (``control.cascade``), without the back-stepping
cross terms, and a linear rate loop: Uact = B4^-1 (-F4^ + dnu3/dt - H4 e4).
"""

from __future__ import annotations

import numpy as np

from ..compiled import kernel
from ..records import Field, dtype_of
from . import cascade
from .cascade import CASCADE_OUTPUT, CASCADE_PARAM_FIELDS, CASCADE_STATE
from .linalg3 import solve3

NAME = "flc"
PARAMS = dtype_of(CASCADE_PARAM_FIELDS + (
    Field("flc_marker", (), "1", "unused; distinguishes the FLC record from other cascades"),
))
STATE = CASCADE_STATE
OUTPUT = CASCADE_OUTPUT


def build_params(scn) -> np.ndarray:
    """FLC parameter record from the scenario's gains (H4 is the rate-loop gain)."""
    rec = np.zeros(1, PARAMS)
    cascade.cascade_params(rec[0], scn, scn.control_dt_s)
    rec[0]["cf_gain"] = scn.controller.gains.H4  # Farrell: xi4 decays at the rate loop's own gain
    return rec


@kernel
def rate_law(p, s, u_out):
    """Eq 48: the linear rate loop (after ``cascade.outer_loops``)."""
    X, B4, v3, v3b = s.X, s.B4, s.v3, s.v3b
    ref = s.td1 if p.filtered_errors != 0.0 else s.cmd
    for i in range(3):
        v3b[i] = -s.fh[8 + i] + s.nu3_rate[i] - p.H[8 + i] * (X[8 + i] - ref[8 + i])
    solve3(B4, v3b, v3)
    u_out[0], u_out[1], u_out[2] = v3[0], v3[1], v3[2]
    if p.cf_on != 0.0:
        cascade.command_filter(p, s, u_out)


@kernel
def init(p, s, meas, u0, rho, g, ac):
    """Start the controller from the first measurement (see ``cascade.cascade_init``)."""
    cascade.cascade_init(p, s, meas, u0, rho, g, ac)


@kernel
def step(p, s, meas, u_applied, tracking, station_yz, vk_ref, rho, ac, u_out, out):
    """One FLC sample: observers, eq-12 command, outer loops (no cross terms), eq 48."""
    cascade.read_measurement(meas, s)
    cascade.observer_update(p, s, u_applied, rho, ac)
    cascade.docking_reference(p, s, meas, ac, tracking, station_yz)
    cascade.outer_loops(p, s, tracking, vk_ref, rho, ac, False, u_out, out)
    rate_law(p, s, u_out)
    cascade.log_estimates(s, out)
