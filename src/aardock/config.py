"""Scenario files: validated (pydantic) description of one docking run.

A scenario is a TOML file (``data/scenarios/<name>.toml`` or any path). Unknown keys and
out-of-range values are errors naming the key. Degrees appear only here, at the edge.
"""

from __future__ import annotations

import math
from pathlib import Path
from typing import Literal

from pydantic import BaseModel, ConfigDict, Field, StrictInt, ValidationError, model_validator

from .datafiles import data_names, read_data, read_toml

_STRICT = ConfigDict(extra="forbid", frozen=True)
_F = dict(allow_inf_nan=False)


class Timing(BaseModel):
    model_config = _STRICT
    dt_s: float = Field(0.02, gt=0, le=0.1, **_F)
    duration_s: float = Field(100.0, gt=0, le=3600, **_F)
    track_start_s: float = Field(30.0, ge=0, **_F)
    metrics_start_s: float = Field(30.0, ge=0, **_F)
    # 2 RK4 substeps of 10 ms: the hose is stable to ~40 ms at N = 20 and its drogue error vs a
    # 0.25 ms reference is 3.5e-4 m at 10 ms (hose benchmark); the cost is linear in substeps
    hose_substeps: StrictInt = Field(2, ge=1, le=100)

    @model_validator(mode="after")
    def _steps(self):
        n = self.duration_s / self.dt_s
        if abs(n - round(n)) > 1e-9 * max(1.0, n):
            raise ValueError(f"timing.dt_s = {self.dt_s} does not divide timing.duration_s = "
                             f"{self.duration_s}: their ratio must be a whole number of steps")
        if self.metrics_start_s >= self.duration_s:
            raise ValueError("timing.metrics_start_s must be < timing.duration_s")
        return self


class Receiver(BaseModel):
    model_config = _STRICT
    aircraft: str = "learjet24"
    probe_standoff_m: float = Field(2.0, ge=0.5, le=50, **_F)
    density_model: Literal["isa", "exponential"] = "isa"


class Tanker(BaseModel):
    model_config = _STRICT
    name: str = "kc135r"
    altitude_m: float = Field(7010.0, ge=0, le=20000, **_F)
    speed_mps: float = Field(200.0, gt=50, le=400, **_F)
    mass_kg: float | None = Field(None, gt=0, **_F)


class Hose(BaseModel):
    model_config = _STRICT
    name: str = "rflysim-15m"
    n_links: StrictInt = Field(20, ge=2, le=400)
    drogue_y_m: float = Field(-17.8, **_F)
    drogue_below_tanker_m: float = Field(10.4, **_F)
    # ASSUMPTION: the KC-135's wing pods sit about 10 m aft of its CG (35 deg sweep at
    # y = 17.8 m puts the wing's quarter chord roughly 11 m behind the root's)
    pod_x_m: float = Field(-10.0, ge=-60, le=20, **_F)
    settle_s: float = Field(30.0, ge=0, le=600, **_F)


class Flows(BaseModel):
    model_config = _STRICT
    turbulence: Literal["none", "light", "moderate", "severe"] = "light"
    turbulence_spec: Literal["mil-f-8785c", "mil-hdbk-1797"] = "mil-f-8785c"
    turbulence_sigma_mps: float | None = Field(None, ge=0, le=30, **_F)
    frozen: bool = True
    seed: StrictInt = Field(1, ge=0)
    wake: bool = True
    wake_core: Literal["constant", "growing"] = "constant"
    bow_wave: bool = True
    steady_wind_ned_mps: tuple[float, float, float] = (0.0, 0.0, 0.0)


class Gains(BaseModel):
    """Table 1 of the paper (decoded in the reading guide). All >= 0."""

    model_config = _STRICT
    H_vk: float = Field(1.2, ge=0, **_F)
    H1: float = Field(1.0, ge=0, **_F)
    H2: float = Field(2.0, ge=0, **_F)
    H3: float = Field(3.0, ge=0, **_F)
    H4: float = Field(8.0, ge=0, **_F)
    Gamma_vk: float = Field(0.05, ge=0, **_F)
    Gamma1: float = Field(0.005, ge=0, **_F)
    Gamma2: float = Field(0.008, ge=0, **_F)
    Gamma3: float = Field(0.05, ge=0, **_F)
    Gamma4: float = Field(0.2, ge=0, **_F)
    r_vk: float = Field(5.0, gt=0, **_F)
    r1: float = Field(1.0, gt=0, **_F)
    r2: float = Field(4.0, gt=0, **_F)
    r3: float = Field(10.0, gt=0, **_F)
    r4: float = Field(20.0, gt=0, **_F)
    td_h_s: float | None = Field(None, gt=0, **_F)  # default: the controller step
    td_h0_factor: float = Field(3.0, gt=0, **_F)
    st_L: float = Field(1.0, gt=0, **_F)  # a = 1.1 L, b = 1.5 sqrt(L)
    mu_max_deg: float = Field(60.0, gt=0, le=85, **_F)
    alpha_max_deg: float = Field(15.0, gt=0, le=30, **_F)
    cross_terms: bool = True  # BHOSM's back-stepping cross terms (ablation switch)
    coordinated: bool = False  # command zero aerodynamic (not path) sideslip
    filtered_errors: bool = True  # loop errors against the TD-filtered commands
    feedforward: float = Field(1.0, ge=0, le=1, **_F)  # weight of the inner TD derivatives
    derivatives: Literal["td", "model"] = "td"  # inner virtual-command derivatives
    observer_substeps: StrictInt = Field(1, ge=1, le=100)
    probe_arm_tau_s: float = Field(2.0, ge=0, le=100, **_F)  # low-pass of R_IB p_bp in eq 12
    ref_order: StrictInt = Field(0, ge=0, le=2)  # drogue acc (1) and jerk (2) fed forward
    r_acc: float = Field(50.0, gt=0, **_F)  # TD speed factor, acceleration stage [m/s^3]
    r_jerk: float = Field(500.0, gt=0, **_F)  # TD speed factor, jerk stage [m/s^4]
    td_h0_ref_factor: float | None = Field(None, gt=0, **_F)  # drogue TD chain h0/h (None: td_h0_factor)
    # observer linear bandwidth inside a boundary layer (rad/s; 0 = plain super-twisting, the
    # paper): one value for all loops or [Vk, X1, X2, X3, X4]
    observer_bw: float | tuple[float, float, float, float, float] = 0.0
    # floor of t2* = (alpha_k - alpha_0) cos mu (deg; None = no floor, the paper): a minimum
    # normal load factor, keeping mu* = atan(t1*/t2*) away from its singularity
    t2_min_deg: float | None = Field(None, **_F)


class Controller(BaseModel):
    model_config = _STRICT
    kind: Literal["bhosm", "flc"] = "bhosm"
    gains: Gains = Gains()


class Actuators(BaseModel):
    model_config = _STRICT
    elevator_limit_deg: float | None = Field(None, gt=0, le=60, **_F)
    aileron_limit_deg: float | None = Field(None, gt=0, le=60, **_F)
    rudder_limit_deg: float | None = Field(None, gt=0, le=60, **_F)
    surface_tau_s: float = Field(0.0, ge=0, le=2, **_F)
    throttle_tau_s: float = Field(0.0, ge=0, le=10, **_F)


class Sensors(BaseModel):
    model_config = _STRICT
    position_noise_m: float = Field(0.0, ge=0, le=10, **_F)
    rate_noise_radps: float = Field(0.0, ge=0, le=1, **_F)


class Dispersion(BaseModel):
    """Truth-plant deviations from the controller's model (Monte-Carlo draws fill these)."""

    model_config = _STRICT
    mass_scale: float = Field(1.0, gt=0.3, lt=3, **_F)
    inertia_scale: float = Field(1.0, gt=0.3, lt=3, **_F)
    aero_scale: float = Field(1.0, gt=0.3, lt=3, **_F)


class Scenario(BaseModel):
    model_config = _STRICT
    name: str = "custom"
    description: str = ""
    timing: Timing = Timing()
    receiver: Receiver = Receiver()
    tanker: Tanker = Tanker()
    hose: Hose = Hose()
    flows: Flows = Flows()
    controller: Controller = Controller()
    actuators: Actuators = Actuators()
    sensors: Sensors = Sensors()
    dispersion: Dispersion = Dispersion()

    @model_validator(mode="after")
    def _known_names(self):
        from .aircraft import known_aircraft

        if self.receiver.aircraft not in known_aircraft():
            raise ValueError(f"receiver.aircraft = {self.receiver.aircraft!r} is unknown; known: "
                             f"{', '.join(a for a in known_aircraft() if '-' not in a)}")
        if self.hose.name not in data_names("hose"):
            raise ValueError(f"hose.name = {self.hose.name!r} is unknown; known: "
                             f"{', '.join(data_names('hose'))}")
        if self.tanker.name not in data_names("tanker"):
            raise ValueError(f"tanker.name = {self.tanker.name!r} is unknown; known: "
                             f"{', '.join(data_names('tanker'))}")
        if self.timing.track_start_s >= self.timing.duration_s:
            raise ValueError("timing.track_start_s must be < timing.duration_s")
        return self

    @property
    def n_steps(self) -> int:
        return int(round(self.timing.duration_s / self.timing.dt_s))

    def with_updates(self, **sections) -> Scenario:
        """A copy with some sections' fields replaced, re-validated: with_updates(flows={"seed": 3})."""
        data = self.model_dump()
        for sec, values in sections.items():
            if sec not in data:
                raise ValueError(f"unknown scenario section {sec!r}")
            if isinstance(values, dict):
                data[sec] = {**data[sec], **values}
            else:
                data[sec] = values
        return validate_scenario(data)


def scenario_names() -> list[str]:
    return data_names("scenarios")


def validate_scenario(raw: dict, origin: str = "scenario") -> Scenario:
    """Validate a scenario mapping; errors name the offending keys."""
    try:
        return Scenario.model_validate(raw)
    except ValidationError as exc:
        lines = []
        for err in exc.errors():
            loc = ".".join(str(p) for p in err["loc"]) or "(scenario)"
            msg = err["msg"]
            if err["type"] == "extra_forbidden":
                msg = "unknown key"
            lines.append(f"  {loc}: {msg}")
        raise ValueError(f"{origin} is invalid:\n" + "\n".join(lines)) from None


def load_scenario(name_or_path: str) -> Scenario:
    """Load a shipped scenario by name, or a TOML file by path."""
    p = Path(name_or_path)
    if p.suffix == ".toml" and p.is_file():
        return validate_scenario(read_toml(p), str(p))
    if name_or_path not in scenario_names():
        raise ValueError(f"unknown scenario {name_or_path!r}; shipped scenarios: "
                         f"{', '.join(scenario_names())} (or give a path to a .toml file)")
    return validate_scenario(read_data("scenarios", name_or_path), name_or_path)


def deg(x: float) -> float:
    return math.radians(x)
