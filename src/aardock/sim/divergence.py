"""Why a run stopped early: the outcome codes of the compiled loop and their checks."""

from __future__ import annotations

import math

from ..compiled import kernel

DIVERGENCE_REASONS = {
    0: "",
    1: "non-finite plant state",
    2: "angle of attack beyond +-0.6 rad (outside the aerodynamic model)",
    3: "bank angle beyond +-80 deg",
    4: "ground speed outside 0.5..1.5 of the tanker's",
    5: "non-finite hose state",
    6: "probe more than 30 m from the drogue in the y-z plane",
    7: "non-finite controller command",
    8: "hose tension beyond 40 kN (the hose and its coupling overloaded)",
}
DIVERGENCE_STATE = {1: "x", 2: "alpha", 3: "phi", 4: "Vk", 5: "hose", 6: "R", 7: "u_cmd", 8: "hose tension"}
# ASSUMPTION: 40 kN, about 13 times the 3 kN free-trail tension of the shipped hose; beyond it the
# lumped hose (inextensible links) is no longer a model of a real hose, which would part or
# whose coupling would release (no source for the breakaway load of this hose-drogue unit)
HOSE_TENSION_LIMIT_N = 40e3


@kernel
def divergence_code(x, fs, hose_pos, e_y, e_z, V_t, u_cmd):
    """0 while the run is inside the model's validity, else the code of the first violation."""
    for i in range(x.shape[0]):
        if not math.isfinite(x[i]):
            return 1
    if abs(fs.alpha) > 0.6:
        return 2
    if abs(fs.phi) > math.radians(80.0):
        return 3
    if fs.Vk < 0.5 * V_t or fs.Vk > 1.5 * V_t:
        return 4
    n = hose_pos.shape[0] - 1
    for i in range(3):
        if not math.isfinite(hose_pos[n, i]):
            return 5
    if e_y * e_y + e_z * e_z > 900.0:
        return 6
    for i in range(u_cmd.shape[0]):
        if not math.isfinite(u_cmd[i]):
            return 7
    return 0
