"""Scenario section ``[docking]``: the docking event (phases, contact, reel).

Off by default: a scenario without ``[docking] enabled = true`` runs the paper's tracking task
unchanged (the probe held ``receiver.probe_standoff_m`` behind the drogue). With docking on,
the receiver starts at the pre-contact position and the loop's phase machine
(``docking.phases``) flies attempts: pre-contact station keeping, closure, contact at the
drogue's coupling plane (``docking.contact``), captured (push to the refuelling position,
the hose reel taking up slack) or missed / aborted and a breakaway, up to ``attempts`` times.

Procedure figures from NATO ATP-56 (air-to-air refuelling): stabilise 10-15 ft (3.05-4.57 m)
behind the drogue with the probe in line, then close at no more than 5 kt (2.572 m/s).
"""

from __future__ import annotations

from typing import Literal

from pydantic import Field, StrictInt, model_validator

from ..io.strict import StrictModel

_F = dict(allow_inf_nan=False)
MAX_ATTEMPTS = 10
KNOT_MPS = 0.514444
ATP56_MAX_CLOSURE_MPS = 5.0 * KNOT_MPS  # 2.572 m/s


class Docking(StrictModel):
    """The docking event. Distances in m, speeds in m/s (relative to the drogue), times in s.

    ``precontact_m``: pre-contact station, the probe's distance behind the drogue (ATP-56:
    10-15 ft; default 3.8 m = 12.5 ft). Closure starts once the probe has stayed within
    ``precontact_tolerance_m`` of it and within ``arm_radius_m`` of the drogue's y-z for
    ``stabilise_s`` (and tracking has started, ``timing.track_start_s``); it closes at
    ``closure_mps`` (ATP-56: at most 5 kt) and breaks away (``abort_radius_m``) if the y-z
    error grows beyond the abort bound. After a miss or an abort it opens at ``opening_mps``
    back to the pre-contact station. ``breakaway``: what the receiver does laterally while it
    opens: "hold" (default) keeps the y-z it had when the breakaway began (relative to the
    tanker, tracking off, as after a capture) until it is back at the pre-contact distance,
    then tracks the drogue again; "track" keeps following the drogue's y-z, nose alongside a
    drogue that the strike and the bow wave set swinging (measured in docs/ABLATIONS.md).
    Along track the phase machine commands the ground-speed
    reference: V_tanker + clip(along_gain_per_s (d - d_pre), +-along_speed_max_mps) at
    pre-contact. After capture the receiver pushes the drogue ``push_m`` forward (the
    refuelling position). ``reel``: a reel data file (``data/reel``) or "none" (fixed length).
    ``aim_offset_m``: a deliberate (east, down) offset of the receiver's aim point from the
    drogue centre (studies of off-centre contacts); (0, 0) aims at the centre.
    """

    enabled: bool = False
    attempts: StrictInt = Field(3, ge=1, le=MAX_ATTEMPTS)
    closure_mps: float = Field(1.5, gt=0, le=ATP56_MAX_CLOSURE_MPS, **_F)
    opening_mps: float = Field(1.0, gt=0, le=5.0, **_F)
    breakaway: Literal["hold", "track"] = "hold"
    precontact_m: float = Field(3.8, ge=1.0, le=20.0, **_F)
    precontact_tolerance_m: float = Field(0.3, gt=0, le=5.0, **_F)
    stabilise_s: float = Field(3.0, ge=0, le=120.0, **_F)
    arm_radius_m: float = Field(0.2, gt=0, le=5.0, **_F)
    abort_radius_m: float = Field(0.5, gt=0, le=5.0, **_F)
    along_gain_per_s: float = Field(0.5, gt=0, le=5.0, **_F)
    along_speed_max_mps: float = Field(1.0, gt=0, le=5.0, **_F)
    push_m: float = Field(2.0, ge=0, le=4.0, **_F)
    reel: str = "hdu-constant-tension"
    aim_offset_m: tuple[float, float] = (0.0, 0.0)

    @model_validator(mode="after")
    def _consistent(self):
        import math

        from ..io.datafiles import data_names, is_path, known_data

        if self.arm_radius_m > self.abort_radius_m:
            raise ValueError(f"docking.arm_radius_m = {self.arm_radius_m} must be <= docking.abort_radius_m = "
                             f"{self.abort_radius_m} (a closure would start beyond its own abort bound)")
        if self.precontact_tolerance_m >= self.precontact_m:
            raise ValueError(f"docking.precontact_tolerance_m = {self.precontact_tolerance_m} must be < "
                             f"docking.precontact_m = {self.precontact_m}")
        if not all(math.isfinite(c) and abs(c) <= 5.0 for c in self.aim_offset_m):
            raise ValueError(f"docking.aim_offset_m must be two finite numbers within +-5 m, got "
                             f"{list(self.aim_offset_m)}")
        if self.reel != "none" and not known_data("reel", self.reel):
            if is_path(self.reel):
                raise ValueError(f"docking.reel: file {self.reel!r} does not exist")
            raise ValueError(f"docking.reel = {self.reel!r} is unknown; known: none, {', '.join(data_names('reel'))}")
        return self
