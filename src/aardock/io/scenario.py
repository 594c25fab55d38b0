"""Scenario files: validated (pydantic) description of one docking run.

A scenario is a TOML file (``data/scenarios/<name>.toml`` or any path). Unknown keys and
out-of-range values are errors naming the key. Degrees appear only here, at the edge.

Inheritance: a scenario file may start from another one and hold only what differs::

    base = "case1-light"            # a shipped scenario name, or a path to a .toml file
                                    # (a relative path is taken from this file's folder)
    reset = ["flows.turbulence_sigma_mps", "controller.gains"]   # optional, see below
    name = "case1-light-mil"
    description = "..."

    [flows]
    seed = 7                        # deep-merged over the base: every other key is kept

A file may also take its whole ``[controller]`` table from another scenario, for example a
tuned gain set flown in another case::

    base = "case1-light-dock-real"
    controller_from = "case2-moderate-real-bhosm-tuned"   # that scenario's [controller], whole
    name = "case1-light-dock-real-bhosm"                  # (the base's is dropped); this file's
                                                          # own [controller] keys merge over it

The base is resolved first (it may itself have a base; a cycle is an error naming the chain),
then each dotted path in ``reset`` is removed from it, so that those fields (or whole tables)
go back to their defaults (TOML has no null, so this is how a file says "no override"), and
finally this file's own keys are merged over it at every depth (tables merge, any other value,
arrays included, replaces). ``name`` and ``description`` are never inherited. The resolved
:class:`Scenario` has no ``base`` or ``reset`` field; :meth:`Scenario.to_toml` writes it out as
one self-contained file.
"""

from __future__ import annotations

import copy
import math
import re
import typing
from pathlib import Path
from typing import Literal

from pydantic import BaseModel, ConfigDict, Field, StrictInt, ValidationError, field_validator, model_validator

from ..control.adrc_gains import AdrcGains
from ..control.lqr_gains import LqrGains
from ..docking.spec import Docking
from ..sensing.spec import Navigation, Sensors
from .datafiles import data_names, data_path, is_file, read_toml
from .strict import StrictModel, _shown, error_message

_STRICT = ConfigDict(extra="forbid", frozen=True)
_F = dict(allow_inf_nan=False)
# the step-count cap: 1,000,000 steps (e.g. 3600 s at 3.6 ms) keeps a full log under ~1.1 GB
MAX_STEPS = 1_000_000
# an observer's boundary-layer bandwidth: above it, the layer is thinner than the discrete sign's chatter
OBSERVER_BW_MAX_RADPS = 1000.0


class Timing(StrictModel):
    # [1e-4, 0.1] s: below, a run is millions of steps; above, the 2.45 Hz roll modes and the
    # hose substeps (stable to ~40 ms) are not resolved
    dt_s: float = Field(0.02, ge=1e-4, le=0.1, **_F)
    duration_s: float = Field(100.0, gt=0, le=3600, **_F)
    track_start_s: float = Field(30.0, ge=0, **_F)
    metrics_start_s: float = Field(30.0, ge=0, **_F)
    # 2 RK4 substeps of 10 ms: the hose is stable to ~40 ms at N = 20 and its drogue error vs a
    # 0.25 ms reference is 3.5e-4 m at 10 ms (hose benchmark); the cost is linear in substeps
    hose_substeps: StrictInt = Field(2, ge=1, le=100)
    # the tanker wake (a steady field in the tanker's frame) is evaluated at the receiver's
    # sample points and the hose nodes every this many steps and extrapolated linearly from the
    # last two evaluations between; 1: every step (the exact model). Measured (docs/PERFORMANCE.md,
    # benchmarks/sensitivity_step.py) at 3 (passes in the paper world's tracking scenarios) and 5
    # (fails with one hose substep, and in the realistic world); other values are not measured
    wake_every_steps: StrictInt = Field(1, ge=1, le=50)

    @model_validator(mode="after")
    def _steps(self):
        n = self.duration_s / self.dt_s
        if abs(n - round(n)) > 1e-9 * max(1.0, n):
            raise ValueError(f"timing.dt_s = {self.dt_s} does not divide timing.duration_s = "
                             f"{self.duration_s}: their ratio must be a whole number of steps")
        if n > MAX_STEPS:
            raise ValueError(f"timing.duration_s / timing.dt_s = {n:.0f} steps exceeds the cap of "
                             f"{MAX_STEPS:,} steps: use a larger dt_s or a shorter duration_s")
        if self.metrics_start_s >= self.duration_s:
            raise ValueError(f"timing.metrics_start_s = {self.metrics_start_s} must be < timing.duration_s = "
                             f"{self.duration_s} (the metrics window starts before the run ends)")
        return self


class Receiver(StrictModel):
    """The receiver. ``aerodynamics``: "paper" is the App. A model of the paper; "full" adds the
    data file's alpha-dot and speed derivatives to the truth plant (the realistic world; the
    controller's own model stays App. A)."""

    aircraft: str = "learjet24"
    probe_standoff_m: float = Field(2.0, ge=0.5, le=50, **_F)
    density_model: Literal["isa", "exponential"] = "isa"
    aerodynamics: Literal["paper", "full"] = "paper"


class Tanker(StrictModel):
    name: str = "kc135r"
    altitude_m: float = Field(7010.0, ge=0, le=20000, **_F)
    speed_mps: float = Field(200.0, gt=50, le=400, **_F)
    # KC-135R: 146,000 kg maximum; the bound admits any tanker up to a C-5's 418,000 kg
    mass_kg: float | None = Field(None, ge=10_000, le=450_000, **_F)


class Hose(StrictModel):
    name: str = "rflysim-15m"
    n_links: StrictInt = Field(20, ge=2, le=400)
    # the drogue trails behind a wing pod: within the KC-135's semi-span (19.8 m) plus margin
    drogue_y_m: float = Field(-17.8, ge=-40, le=40, **_F)
    # below the tanker (> 0) and within the hose's reach (checked against its length below)
    drogue_below_tanker_m: float = Field(10.4, gt=0, le=50, **_F)
    # ASSUMPTION: the KC-135's wing pods sit about 10 m aft of its CG (35 deg sweep at
    # y = 17.8 m puts the wing's quarter chord roughly 11 m behind the root's)
    pod_x_m: float = Field(-10.0, ge=-60, le=20, **_F)
    settle_s: float = Field(30.0, ge=0, le=600, **_F)


class Flows(StrictModel):
    turbulence: Literal["none", "light", "moderate", "severe"] = "light"
    turbulence_spec: Literal["mil-f-8785c", "mil-hdbk-1797"] = "mil-f-8785c"
    turbulence_sigma_mps: float | None = Field(None, ge=0, le=30, **_F)
    frozen: bool = True  # only True is implemented (see _only_frozen)
    seed: StrictInt = Field(1, ge=0)
    wake: bool = True
    wake_core: Literal["constant", "growing"] = "constant"
    bow_wave: bool = True
    steady_wind_ned_mps: tuple[float, float, float] = (0.0, 0.0, 0.0)
    # spacing of the frozen gust table (m); None: the distance flown in one step (V dt). Give
    # it to fly the same gust field at another timing.dt_s (the table is interpolated)
    gust_spacing_m: float | None = Field(None, ge=0.05, le=50, **_F)

    @field_validator("steady_wind_ned_mps")
    @classmethod
    def _wind_bounded(cls, v):
        # |component| <= 50 m/s: a quarter of the tanker's speed; trims fail well before that
        if not all(math.isfinite(c) and abs(c) <= 50.0 for c in v):
            raise ValueError(f"each component must be finite and within +-50 m/s, got {list(v)}")
        return v

    @field_validator("frozen")
    @classmethod
    def _only_frozen(cls, v: bool) -> bool:
        if not v:
            raise ValueError("false is not supported: only frozen-field turbulence (Taylor's hypothesis, "
                             "a gust field fixed in the air mass and flown through) is implemented")
        return v


class Gains(StrictModel):
    """Table 1 of the paper (decoded in the reading guide). All >= 0.

    Upper bounds: loop gains H <= 100 1/s (the 50 Hz controller's Nyquist rate is 157 rad/s; a
    faster loop is not a sampled-data design); HOSMO bounds Gamma <= 1e3 (loop units/s^2), TD
    speed factors r <= 1e4, st_L <= 1e3, r_acc <= 1e5, r_jerk <= 1e6: two to three orders of
    magnitude above every tuned value, where the discrete laws are pure chattering.
    """

    H_vk: float = Field(1.2, ge=0, le=100, **_F)
    H1: float = Field(1.0, ge=0, le=100, **_F)
    H2: float = Field(2.0, ge=0, le=100, **_F)
    H3: float = Field(3.0, ge=0, le=100, **_F)
    H4: float = Field(8.0, ge=0, le=100, **_F)
    Gamma_vk: float = Field(0.05, ge=0, le=1000, **_F)
    Gamma1: float = Field(0.005, ge=0, le=1000, **_F)
    Gamma2: float = Field(0.008, ge=0, le=1000, **_F)
    Gamma3: float = Field(0.05, ge=0, le=1000, **_F)
    Gamma4: float = Field(0.2, ge=0, le=1000, **_F)
    r_vk: float = Field(5.0, gt=0, le=10000, **_F)
    r1: float = Field(1.0, gt=0, le=10000, **_F)
    r2: float = Field(4.0, gt=0, le=10000, **_F)
    r3: float = Field(10.0, gt=0, le=10000, **_F)
    r4: float = Field(20.0, gt=0, le=10000, **_F)
    td_h_s: float | None = Field(None, gt=0, le=1, **_F)  # default: the controller step
    td_h0_factor: float = Field(3.0, gt=0, le=100, **_F)
    st_L: float = Field(1.0, gt=0, le=1000, **_F)  # a = 1.1 L, b = 1.5 sqrt(L)
    # boundary layer of BHOSM's super-twisting rate law (rad/s; 0 = the paper's exact law)
    st_boundary_radps: float = Field(0.0, ge=0, le=10, **_F)
    # discretisation of that law: "explicit" (forward Euler, the sign at step k) or "implicit"
    # (Brogliato, Polyakov & Efimov, IEEE TAC 2020: the sign of the predicted next error,
    # set-valued at zero; no discretisation chattering, no boundary layer to tune). Measured
    # in the paper's world (scripts/limit_cycle_tradeoff.py -> docs/LIMIT-CYCLE.md): it
    # does not remove BHOSM's calm-air oscillation (aileron 6.09 -> 6.46 deg peak to peak over
    # 60-100 s, its spectral line 2.5 -> 2.6 Hz): that is the law's limit cycle with the loop's
    # lag, not discretisation chattering; and case-2 success falls 69 -> 61 of 100 seeds (8 lost,
    # none gained, McNemar p 0.008). So "explicit" stays
    st_discretization: Literal["explicit", "implicit"] = "explicit"
    # command-filtered back-stepping (Farrell et al. 2009) at the surfaces: the rate loop's
    # command is magnitude- and rate-limited to the servo data and the unachieved part feeds
    # the compensating signals of the rate and attitude loops (cf_gain_radps, 1/s: the decay of
    # the rate loop's signal in BHOSM, whose rate law has no linear gain; FLC uses its H4)
    command_filter: bool = False
    cf_gain_radps: float = Field(10.0, gt=0, le=100, **_F)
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
    # where the drogue command's position and velocity come from: "td" (the paper: Han's TD on
    # the eq-12 command) or "navigation" (the navigation filter's drogue position and velocity
    # through eq 12, no TD lag on top of the filter's, and filtered_errors does not apply to the
    # position error; needs [navigation] filter = "kalman")
    drogue_rate: Literal["td", "navigation"] = "td"
    # weight of that rate fed forward in eq 14, nu1 = B1^-1 (-F1^ + w dX1*/dt - H1 e1) (1: the
    # paper; 0: the position loop closes on the drogue through its error alone)
    drogue_rate_weight: float = Field(1.0, ge=0, le=1, **_F)
    # sideslip pointing (a departure from the paper, whose beta_k* is 0): beta_k* +=
    # sat(k e_py / l, max), e_py the probe's lateral error, l the probe's arm ahead of the CG
    # (control.cascade.sideslip_pointing). Why: the lateral CG motion comes only through bank,
    # behind the roll loop; yawing the nose moves the probe sideways at once. 0: the paper.
    # The limit is a design value (ASSUMPTION: a few degrees of sideslip near the drogue).
    # Measured in docs/LATERAL-TRACKING.md (realistic world): BHOSM tuned with it docks more in
    # every case and moves its calm-air aileron more; the tuning objective ranks it worse, so no
    # shipped set flies it.
    sideslip_pointing: float = Field(0.0, ge=0, le=1, **_F)
    sideslip_pointing_max_deg: float = Field(3.0, gt=0, le=10, **_F)
    r_acc: float = Field(50.0, gt=0, le=100000, **_F)  # TD speed factor, acceleration stage [m/s^3]
    # where the drogue acceleration fed forward (ref_order >= 1) comes from: "td" (a TD on the
    # drogue command's rate, as r_acc says; the paper) or "navigation" (the navigation filter's
    # drogue acceleration estimate, [navigation] drogue_accel_model, sensing.navigation; needs
    # [navigation] filter = "kalman"); like r_acc, unused at ref_order = 0. Measured in
    # docs/DROGUE-ACCELERATION.md (realistic world, case 2, 200 held-out runs): BHOSM tuned with
    # either filter estimate as its source docks no more than the realistic retune without it
    # (2 and 10 against 7), so no shipped set flies it.
    drogue_accel: Literal["td", "navigation"] = "td"
    r_jerk: float = Field(500.0, gt=0, le=1e+06, **_F)  # TD speed factor, jerk stage [m/s^4]
    td_h0_ref_factor: float | None = Field(None, gt=0, le=100, **_F)  # drogue TD chain h0/h (None: td_h0_factor)
    # observer linear bandwidth inside a boundary layer (rad/s; 0 = plain super-twisting, the
    # paper): one value for all loops or [Vk, X1, X2, X3, X4]
    observer_bw: float | tuple[float, float, float, float, float] = 0.0
    # floor of t2* = (alpha_k - alpha_0) cos mu (deg; None = no floor, the paper): a minimum
    # normal load factor, keeping mu* = atan(t1*/t2*) away from its singularity
    t2_min_deg: float | None = Field(None, ge=-30, le=30, **_F)

    @model_validator(mode="after")
    def _implicit_has_no_boundary_layer(self):
        if self.st_discretization == "implicit" and self.st_boundary_radps > 0.0:
            raise ValueError(f"st_boundary_radps = {self.st_boundary_radps} must be 0 with "
                             "st_discretization = 'implicit' (the implicit law needs no boundary layer)")
        return self

    @model_validator(mode="after")
    def _feedforward_weighs_td_derivatives(self):
        # the weight is read only where the TDs give the inner derivatives (control.cascade);
        # with the model's derivatives a weight other than 1 would be ignored without a word
        if self.derivatives == "model" and self.feedforward != 1.0:
            raise ValueError(f"feedforward = {self.feedforward} weighs the TD derivatives of the inner commands: "
                             "it must be 1 with derivatives = 'model' (set derivatives = 'td' to weigh them)")
        return self

    @property
    def observer_bandwidths(self) -> tuple[float, float, float, float, float]:
        """``observer_bw`` per loop, [Vk, X1, X2, X3, X4] (a single value repeated)."""
        bw = self.observer_bw
        return bw if isinstance(bw, tuple) else (bw,) * 5

    @field_validator("observer_bw")
    @classmethod
    def _bw_bounded(cls, v):
        vals = v if isinstance(v, tuple) else (v,)
        if not all(math.isfinite(w) and 0.0 <= w <= OBSERVER_BW_MAX_RADPS for w in vals):
            raise ValueError(f"each bandwidth must be finite and within [0, {OBSERVER_BW_MAX_RADPS:g}] rad/s, "
                             f"got {list(vals)}")
        return v


class Controller(StrictModel):
    """Which registered controller runs (``control.registry``) and the cascade gains.

    ``rate_hz``: the controller's own sample rate (None: every step, the paper's world); it
    must give a whole number of steps of timing.dt_s, and the command is held in between.
    ``computation_delay_s``: the time from sampling the measurement to applying its command
    (a whole number of steps; 0: applied in the step it was computed)."""

    kind: str = "bhosm"
    gains: Gains = Gains()
    lqr: LqrGains = LqrGains()
    adrc: AdrcGains = AdrcGains()
    rate_hz: float | None = Field(None, gt=0, le=1000, **_F)
    computation_delay_s: float = Field(0.0, ge=0, le=0.5, **_F)

    @model_validator(mode="after")
    def _registered(self):
        from ..control.registry import names

        if self.kind not in names():
            raise ValueError(f"controller.kind = {self.kind!r} is unknown; allowed: {', '.join(names())}")
        return self


class Actuators(StrictModel):
    """Actuator model and overrides. ``model`` names a data file of ``data/actuators`` (or a .toml
    path) with servo lags, rate limits and engine spool lags; "ideal" (the paper's world) has no
    lag and no rate limit. Every field given here overrides the model's value (None: the model's,
    else the aircraft file's limits, no lag, no rate limit). ``throttle_tau_s`` sets spool-up and
    spool-down alike; ``throttle_tau_up_s`` / ``throttle_tau_down_s`` override it per direction."""

    model: str = "ideal"
    elevator_limit_deg: float | None = Field(None, gt=0, le=60, **_F)
    aileron_limit_deg: float | None = Field(None, gt=0, le=60, **_F)
    rudder_limit_deg: float | None = Field(None, gt=0, le=60, **_F)
    elevator_rate_dps: float | None = Field(None, gt=0, le=2000, **_F)
    aileron_rate_dps: float | None = Field(None, gt=0, le=2000, **_F)
    rudder_rate_dps: float | None = Field(None, gt=0, le=2000, **_F)
    surface_tau_s: float | None = Field(None, ge=0, le=2, **_F)
    throttle_tau_s: float | None = Field(None, ge=0, le=10, **_F)
    throttle_tau_up_s: float | None = Field(None, ge=0, le=10, **_F)
    throttle_tau_down_s: float | None = Field(None, ge=0, le=10, **_F)

    @field_validator("model")
    @classmethod
    def _known_model(cls, v: str) -> str:
        from .datafiles import is_path, known_data

        if v != "ideal" and not known_data("actuators", v):
            if is_path(v):
                raise ValueError(f"actuator file {v!r} does not exist")
            raise ValueError(f"unknown actuator model {v!r}; known: ideal, {', '.join(data_names('actuators'))}")
        return v




class Dispersion(StrictModel):
    """Truth-plant deviations from the controller's model (Monte-Carlo draws fill these)."""

    mass_scale: float = Field(1.0, gt=0.3, lt=3, **_F)
    inertia_scale: float = Field(1.0, gt=0.3, lt=3, **_F)
    aero_scale: float = Field(1.0, gt=0.3, lt=3, **_F)
    # per-coefficient factors on top of aero_scale, e.g. {cLa = 0.85}; names from
    # aircraft.AERO_NAMES (aircraft.truth_aircraft_params applies them)
    aero_coefficient_scale: dict[str, float] = Field(default_factory=dict)

    @field_validator("aero_coefficient_scale")
    @classmethod
    def _coefficient_names(cls, v: dict[str, float]) -> dict[str, float]:
        from ..receiver.aircraft import AERO_NAMES

        for name, f in v.items():
            if name not in AERO_NAMES:
                raise ValueError(f"unknown aerodynamic coefficient {name!r}; allowed: {', '.join(AERO_NAMES)}")
            if not (math.isfinite(f) and 0.3 < f < 3.0):
                raise ValueError(f"scale of {name} = {f!r} must be finite and in (0.3, 3)")
        return v

    def __hash__(self) -> int:  # a frozen model stays hashable with its dict field
        return hash((self.mass_scale, self.inertia_scale, self.aero_scale,
                     tuple(sorted(self.aero_coefficient_scale.items()))))


_NAME_RE = r"^[A-Za-z0-9][A-Za-z0-9._-]{0,79}$"


class Scenario(StrictModel):
    # output files are named after it: letters, digits, '.', '_', '-', at most 80, no separators
    name: str = Field("custom", pattern=_NAME_RE)
    description: str = ""
    timing: Timing = Timing()
    receiver: Receiver = Receiver()
    tanker: Tanker = Tanker()
    hose: Hose = Hose()
    flows: Flows = Flows()
    controller: Controller = Controller()
    actuators: Actuators = Actuators()
    sensors: Sensors = Sensors()
    navigation: Navigation = Navigation()
    dispersion: Dispersion = Dispersion()
    docking: Docking = Docking()

    @model_validator(mode="after")
    def _known_names(self):
        from ..receiver.aircraft import known_aircraft
        from .datafiles import is_path, known_data

        if is_path(self.receiver.aircraft):
            from .datafiles import geometry_name

            for f in (self.receiver.aircraft, geometry_name(self.receiver.aircraft)):
                if not known_data("aircraft", f):
                    raise ValueError(f"receiver.aircraft: file {f!r} does not exist (an aircraft given by "
                                     "path needs its <name>-geometry.toml beside it)")
        elif self.receiver.aircraft not in known_aircraft():
            raise ValueError(f"receiver.aircraft = {self.receiver.aircraft!r} is unknown; known: "
                             f"{', '.join(a for a in known_aircraft() if '-' not in a)}")
        if not known_data("hose", self.hose.name):
            raise ValueError(f"hose.name = {self.hose.name!r} is unknown; known: "
                             f"{', '.join(data_names('hose'))}")
        if not known_data("tanker", self.tanker.name):
            raise ValueError(f"tanker.name = {self.tanker.name!r} is unknown; known: "
                             f"{', '.join(data_names('tanker'))}")
        dt = self.timing.dt_s
        if self.controller.rate_hz is not None:
            n = 1.0 / (self.controller.rate_hz * dt)
            if abs(n - round(n)) > 1e-6 or round(n) < 1:
                raise ValueError(f"controller.rate_hz = {self.controller.rate_hz} must give a whole number "
                                 f"of timing.dt_s = {dt} s steps per sample (allowed: {1 / dt:g} Hz divided "
                                 "by 1, 2, 3, ...)")
        if self.navigation.filter != "none" and self.controller.rate_hz is not None:
            # the filter steps with the controller's sample (sensing.navigation): the samples it
            # detects must arrive on its steps
            sample = 1.0 / self.controller.rate_hz
            why = (f"(controller.rate_hz = {self.controller.rate_hz:g}; navigation.filter = "
                   f"{self.navigation.filter!r} steps with the controller)")
            for name in ("ins_position", "ins_velocity", "relative_navigation"):
                ch = getattr(self.sensors, name)
                n = ch.delay_s / sample
                if abs(n - round(n)) > 1e-6:
                    raise ValueError(f"sensors.{name}.delay_s = {ch.delay_s:g} must be a multiple of the controller's "
                                     f"sample, {sample:g} s (0, {sample:g}, {2 * sample:g}, ...) {why}")
                if ch.rate_hz is not None:
                    n = 1.0 / (ch.rate_hz * sample)
                    if abs(n - round(n)) > 1e-6 or round(n) < 1:
                        raise ValueError(f"sensors.{name}.rate_hz = {ch.rate_hz:g} must be "
                                         f"{self.controller.rate_hz:g} Hz divided by 1, 2, 3, ... {why}")
        if self.controller.gains.drogue_rate == "navigation" and self.navigation.filter != "kalman":
            raise ValueError("controller.gains.drogue_rate = 'navigation' needs navigation.filter = 'kalman' "
                             f"(no sensor measures the drogue's velocity), got {self.navigation.filter!r}")
        if self.controller.gains.drogue_accel == "navigation" and self.navigation.filter != "kalman":
            raise ValueError("controller.gains.drogue_accel = 'navigation' needs navigation.filter = 'kalman' "
                             f"(no sensor measures the drogue's acceleration), got {self.navigation.filter!r}")
        n = self.controller.computation_delay_s / dt
        if abs(n - round(n)) > 1e-6:
            raise ValueError(f"controller.computation_delay_s = {self.controller.computation_delay_s} must be "
                             f"a whole number of timing.dt_s = {dt} s steps")
        if self.timing.track_start_s >= self.timing.duration_s:
            raise ValueError(f"timing.track_start_s = {self.timing.track_start_s} must be < timing.duration_s "
                             f"= {self.timing.duration_s}")
        from ..hose.lumped import load_hose

        reach = load_hose(self.hose.name).length_m
        if self.docking.enabled and load_hose(self.hose.name).drogue_capture_radius_m is None:
            raise ValueError(f"docking.enabled: hose {self.hose.name!r} has no drogue_capture_radius_m (the "
                             "coupling's capture radius), which docking needs: add it to the hose file")
        if self.hose.drogue_below_tanker_m >= reach:
            raise ValueError(f"hose.drogue_below_tanker_m = {self.hose.drogue_below_tanker_m} m must be less "
                             f"than the hose's length ({reach} m, hose {self.hose.name!r})")
        return self

    @property
    def n_steps(self) -> int:
        return int(round(self.timing.duration_s / self.timing.dt_s))

    @property
    def control_every(self) -> int:
        """Steps of timing.dt_s per controller sample (1: every step)."""
        r = self.controller.rate_hz
        return 1 if r is None else int(round(1.0 / (r * self.timing.dt_s)))

    @property
    def control_dt_s(self) -> float:
        """The controller's sample period [s]: its observers and integrators step by this."""
        return self.control_every * self.timing.dt_s

    @property
    def command_delay_steps(self) -> int:
        """controller.computation_delay_s in steps of timing.dt_s."""
        return int(round(self.controller.computation_delay_s / self.timing.dt_s))

    def with_updates(self, **sections) -> Scenario:
        """A copy with some fields replaced, re-validated: with_updates(flows={"seed": 3}).

        Mappings merge at every depth: ``with_updates(controller={"gains": {"H3": 5}})`` keeps
        every other gain. Any other value (a number, a list, a model instance) replaces. An
        unknown section or key is an error naming it.
        """
        # only what was given (a file, its bases, earlier updates): defaults and values a
        # data file fills in (sensors.model) are filled in again, so an update never freezes them
        data = self.model_dump(exclude_unset=True)
        for sec in sections:
            if sec not in type(self).model_fields:
                raise ValueError(f"unknown scenario section {sec!r}; sections: {', '.join(type(self).model_fields)}")
        return validate_scenario(deep_merge(data, sections))

    def to_toml(self) -> str:
        """This scenario as one self-contained TOML file (no ``base``) that load_scenario reads
        back to an equal Scenario. Fields that are None (TOML has no null) are left out: every
        such field defaults to None."""
        import tomli_w

        text = tomli_w.dumps(_drop_none(self.model_dump(mode="json")))
        return f"# scenario {self.name!r}, resolved (written by Scenario.to_toml)\n" + text


def scenario_names() -> list[str]:
    return data_names("scenarios")


def deep_merge(base: dict, over: dict) -> dict:
    """``base`` with ``over`` merged in at every depth (a new dict; neither input is changed).

    Where both hold a mapping the two merge; anything else in ``over`` replaces.
    """
    out = copy.deepcopy(base)
    for key, value in over.items():
        if isinstance(value, dict) and isinstance(out.get(key), dict):
            out[key] = deep_merge(out[key], value)
        else:
            out[key] = copy.deepcopy(value)
    return out


def _drop_none(d: dict) -> dict:
    return {k: _drop_none(v) if isinstance(v, dict) else v for k, v in d.items() if v is not None}


MAX_ERROR_LINES = 20  # a file with thousands of bad entries is named by its first few


def _loc_part(part: object) -> str:
    """A part of an error location: plain keys as they are, anything else (spaces, dots,
    other characters) quoted, so that the dotted path stays readable on one line."""
    s = str(part)
    return s if re.fullmatch(r"[A-Za-z0-9_-]+", s) else _shown(repr(s))


def validate_scenario(raw: dict, origin: str = "scenario") -> Scenario:
    """Validate a scenario mapping; errors name the offending keys, one line per field (at most
    MAX_ERROR_LINES, then a count of the others)."""
    if not isinstance(raw, dict):
        raise ValueError(f"{origin} is invalid:\n  (scenario): a scenario is a table of sections, got "
                         f"{type(raw).__name__}")
    try:
        return Scenario.model_validate(raw)
    except ValidationError as exc:
        lines = []
        errors = exc.errors()
        for err in errors:
            loc = ".".join(_loc_part(p) for p in err["loc"]) or "(scenario)"
            msg = "unknown key" if err["type"] == "extra_forbidden" else error_message(Scenario, err)
            lines.append(f"  {loc}: {' '.join(_shown(msg, 600).split())}")
        if len(lines) > MAX_ERROR_LINES:
            lines = lines[:MAX_ERROR_LINES] + [f"  ... and {len(lines) - MAX_ERROR_LINES} more error(s)"]
        raise ValueError(f"{origin} is invalid:\n" + "\n".join(lines)) from None


_OWN_KEYS = ("name", "description")  # never inherited


def _locate(name_or_path: str | Path, relative_to: Path | None = None) -> tuple[Path, str]:
    """(file, label) of a scenario given by shipped name or by path (.toml)."""
    s = str(name_or_path)
    if s.endswith(".toml"):
        p = Path(s).expanduser()
        if not p.is_absolute() and relative_to is not None:
            p = relative_to / p
        if not is_file(p):
            where = f" (relative to {relative_to})" if relative_to is not None and not Path(s).is_absolute() else ""
            what = "is a folder, not a file" if p.is_dir() else "does not exist"
            raise ValueError(f"scenario file {s}{where} {what}")
        return p.resolve(), str(name_or_path)
    if s not in scenario_names():
        if s.endswith(".nc"):
            raise ValueError(f"scenario {s}: a run file is not a scenario here; rerun it with `aardock run {s}`, "
                             f"or write its scenario out with `aardock scenario export {s} FILE.toml`")
        if is_file(Path(s).expanduser()) or "/" in s or "\\" in s:
            raise ValueError(f"scenario {s}: a scenario file's name must end in .toml; "
                             f"shipped scenarios: {', '.join(scenario_names())}")
        raise ValueError(f"unknown scenario {_shown(repr(s))}; shipped scenarios: "
                         f"{', '.join(scenario_names())} (or give a path to a .toml file)")
    return Path(str(data_path("scenarios", s))).resolve(), s


def _check_reset_path(dotted: object, origin: str) -> list[str]:
    if not isinstance(dotted, str) or not dotted:
        raise ValueError(f"{origin}: reset entries must be dotted key names, got {_shown(repr(dotted))}")
    parts = dotted.split(".")
    shown = _shown(repr(dotted))
    model: type[BaseModel] | None = Scenario
    free = False  # inside a dict-valued field (any key)
    for i, part in enumerate(parts):
        if free:
            if i < len(parts) - 1:
                raise ValueError(f"{origin}: reset entry {shown}: {'.'.join(parts[:i + 1])} is not a table")
            break
        fields = model.model_fields
        if part not in fields or (i == 0 and part in _OWN_KEYS):
            raise ValueError(f"{origin}: reset entry {shown}: unknown key {'.'.join(parts[:i + 1])!r}")
        ann = fields[part].annotation
        if isinstance(ann, type) and issubclass(ann, BaseModel):
            model = ann
        elif typing.get_origin(ann) is dict:
            free = True
        elif i < len(parts) - 1:
            raise ValueError(f"{origin}: reset entry {shown}: {'.'.join(parts[:i + 1])} is not a table")
    return parts


def _resolve(path: Path, label: str, chain: tuple[tuple[Path, str], ...]) -> dict:
    """The raw mapping of one scenario file with its base chain merged in (not validated)."""
    if any(p == path for p, _ in chain):
        names = [lbl for _, lbl in chain] + [label]
        raise ValueError("scenario inheritance cycle: " + " -> ".join(names))
    try:
        raw = read_toml(path)
    except (ValueError, UnicodeDecodeError) as exc:  # tomllib.TOMLDecodeError, binary junk
        raise ValueError(f"scenario {label} is not valid TOML: {exc}") from None
    except OSError as exc:
        raise ValueError(f"scenario {label} cannot be read: {exc.strerror}") from None
    if not raw:
        raise ValueError(f"scenario {label} is empty: give at least a name, or base = \"case1-light\" "
                         "to start from a shipped scenario")
    base_ref = raw.pop("base", None)
    reset = raw.pop("reset", None)
    ctrl_ref = raw.pop("controller_from", None)
    if ctrl_ref is not None:
        raw = _with_controller_of(ctrl_ref, raw, path, label, chain)
    if base_ref is None:
        if reset is not None:
            raise ValueError(f"scenario {label}: 'reset' needs a 'base' to reset keys of")
        return raw
    if not isinstance(base_ref, str) or not base_ref:
        raise ValueError(f"scenario {label}: base must be a scenario name or a path to a .toml file, "
                         f"got {_shown(repr(base_ref))}")
    if reset is not None and not isinstance(reset, list):
        raise ValueError(f"scenario {label}: reset must be a list of dotted key names, got {_shown(repr(reset))}")
    try:
        bpath, blabel = _locate(base_ref, relative_to=path.parent)
    except ValueError as exc:
        raise ValueError(f"scenario {label}: base = {_shown(repr(base_ref))}: {exc}") from None
    merged = _resolve(bpath, blabel, chain + ((path, label),))
    validate_scenario(merged, f"{blabel} (base of {label})")  # a base must be a valid scenario
    for k in _OWN_KEYS:
        merged.pop(k, None)
    if ctrl_ref is not None:  # the other scenario's [controller] replaces the base's whole
        merged.pop("controller", None)
    for dotted in reset or []:
        *head, last = _check_reset_path(dotted, f"scenario {label}")
        d = merged
        for part in head:
            d = d.get(part)
            if not isinstance(d, dict):
                break
        else:
            d.pop(last, None)
    return deep_merge(merged, raw)


def _with_controller_of(ref, raw: dict, path: Path, label: str, chain) -> dict:
    """``raw`` with the [controller] table of the scenario ``ref`` (``controller_from``, its
    base chain resolved) under this file's own [controller] keys, which merge over it."""
    if not isinstance(ref, str) or not ref:
        raise ValueError(f"scenario {label}: controller_from must be a scenario name or a path to a .toml "
                         f"file, got {_shown(repr(ref))}")
    try:
        cpath, clabel = _locate(ref, relative_to=path.parent)
    except ValueError as exc:
        raise ValueError(f"scenario {label}: controller_from = {_shown(repr(ref))}: {exc}") from None
    other = _resolve(cpath, clabel, chain + ((path, label),))
    validate_scenario(other, f"{clabel} (controller_from of {label})")
    out = dict(raw)
    out["controller"] = deep_merge(other.get("controller", {}), raw.get("controller", {}))
    return out


def resolve_scenario_mapping(name_or_path: str | Path) -> dict:
    """The raw mapping of a scenario (name or .toml path) with its ``base`` chain resolved."""
    path, label = _locate(name_or_path)
    return _resolve(path, label, ())


def load_scenario(name_or_path: str | Path) -> Scenario:
    """Load a shipped scenario by name, or a TOML file by path (``base`` chains resolved)."""
    path, label = _locate(name_or_path)
    return validate_scenario(_resolve(path, label, ()), label)


def check_flight_condition(scn: Scenario, station: bool = True) -> None:
    """See :func:`aardock.preflight.check_flight_condition` (kept here for existing callers; the
    check needs the physics and the set-up, which this configuration layer does not import)."""
    from ..preflight import check_flight_condition as check

    check(scn, station)


def deg(x: float) -> float:
    return math.radians(x)
