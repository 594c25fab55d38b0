"""Actuator limits and first-order lags for [aileron, elevator, rudder, throttle].

The paper (Su et al. 2018) gives no actuator data; the limits and lags are scenario data
(a TOML file with sources), validated here and packed into arrays for compiled code.
"""

import math

import numpy as np
from pydantic import BaseModel, ConfigDict, Field, model_validator

from ..compiled import kernel

AILERON = 0
ELEVATOR = 1
RUDDER = 2
THROTTLE = 3
N_ACTUATORS = 4
ACTUATOR_NAMES = ("aileron", "elevator", "rudder", "throttle")


class SurfaceSpec(BaseModel):
    """One control surface: deflection limits [rad] and first-order lag time constant [s]."""

    model_config = ConfigDict(extra="forbid", frozen=True)

    lower_rad: float = Field(ge=-math.pi / 2, le=math.pi / 2)
    upper_rad: float = Field(ge=-math.pi / 2, le=math.pi / 2)
    tau_s: float = Field(ge=0.0, description="lag time constant; 0 = no lag")

    @model_validator(mode="after")
    def _lower_not_above_upper(self):
        if self.lower_rad > self.upper_rad:
            raise ValueError(
                f"lower_rad ({self.lower_rad}) must be <= upper_rad ({self.upper_rad})"
            )
        return self


class ThrottleSpec(BaseModel):
    """Throttle: limits as a fraction of maximum thrust (0..1) and lag time constant [s]."""

    model_config = ConfigDict(extra="forbid", frozen=True)

    lower: float = Field(ge=0.0, le=1.0)
    upper: float = Field(ge=0.0, le=1.0)
    tau_s: float = Field(ge=0.0, description="lag time constant; 0 = no lag")

    @model_validator(mode="after")
    def _lower_not_above_upper(self):
        if self.lower > self.upper:
            raise ValueError(f"lower ({self.lower}) must be <= upper ({self.upper})")
        return self


class ActuatorSpec(BaseModel):
    """Limits and lags of all four actuators (surfaces in rad, throttle as a fraction)."""

    model_config = ConfigDict(extra="forbid", frozen=True)

    aileron: SurfaceSpec
    elevator: SurfaceSpec
    rudder: SurfaceSpec
    throttle: ThrottleSpec


class ServoSurfaceData(BaseModel):
    """One surface servo of an actuator data file: lag [s], rate limit [deg/s], optional stops [deg]."""

    model_config = ConfigDict(extra="forbid", frozen=True)

    tau_s: float = Field(ge=0.0, le=2.0, allow_inf_nan=False)
    rate_limit_dps: float = Field(gt=0.0, le=2000.0, allow_inf_nan=False)
    limit_deg: float | None = Field(None, gt=0.0, le=60.0, allow_inf_nan=False)


class EngineData(BaseModel):
    """Throttle-to-thrust first-order lag of an actuator data file: spool-up and spool-down [s]."""

    model_config = ConfigDict(extra="forbid", frozen=True)

    tau_up_s: float = Field(ge=0.0, le=10.0, allow_inf_nan=False)
    tau_down_s: float = Field(ge=0.0, le=10.0, allow_inf_nan=False)


class ActuatorData(BaseModel):
    """An actuator data file (``data/actuators/<name>.toml``): servo and engine dynamics with sources."""

    model_config = ConfigDict(extra="forbid", frozen=True)

    name: str
    description: str = ""
    sources: list[str] = Field(min_length=1)
    assumptions: list[str] = []
    aileron: ServoSurfaceData
    elevator: ServoSurfaceData
    rudder: ServoSurfaceData
    engine: EngineData


def load_actuator_data(name: str) -> ActuatorData | None:
    """The actuator data file ``name`` (shipped name or .toml path), validated; None for "ideal"."""
    if name == "ideal":
        return None
    from pydantic import ValidationError

    from ..io.datafiles import read_data

    try:
        return ActuatorData.model_validate(read_data("actuators", name))
    except ValidationError as exc:
        err = exc.errors()[0]
        loc = ".".join(str(p) for p in err["loc"])
        raise ValueError(f"actuator data {name!r}: {loc}: {err['msg']}") from None


def actuator_arrays(spec):
    """Pack an ActuatorSpec into (lo, hi, tau) float64 arrays of shape (4,).

    Order [aileron, elevator, rudder, throttle] (indices AILERON..THROTTLE).
    """
    surf = (spec.aileron, spec.elevator, spec.rudder)
    lo = np.array([s.lower_rad for s in surf] + [spec.throttle.lower])
    hi = np.array([s.upper_rad for s in surf] + [spec.throttle.upper])
    tau = np.array([s.tau_s for s in surf] + [spec.throttle.tau_s])
    return lo, hi, tau


@kernel
def servo_step(cmd, state, lo, hi, tau_up, tau_down, rate, dt, sat_time):
    """Advance rate-limited first-order servos one step of ``dt`` seconds, in place (exact).

    Per actuator i: u = clip(cmd, lo, hi) (sat_time[i] += dt when cmd is outside [lo, hi]) and
    dx/dt = clip((u - x)/tau, -rate, rate), tau = tau_up when u > x else tau_down. The solution
    over the step is piecewise analytic, not substepped: x moves monotonically toward u, so the
    direction (hence tau) is fixed within the step; while |u - x| > rate tau it ramps at exactly
    ``rate``, reaching |u - x| = rate tau after t1 = (|u - x| - rate tau)/rate, and from there it
    is the exact exponential u + (x - u) exp(-(dt - t1)/tau). tau = 0 is a pure rate limiter
    (x = u once the ramp arrives); rate = inf is the plain lag, the exact zero-order-hold
    step u + (x - u) exp(-dt/tau) (x = u when tau = 0). The position stays within [lo, hi]
    once it is there (it never overshoots u). The output is sampled at the step's end and held
    over the next plant step (as before).
    Arrays (4,): rad or thrust fraction, tau [s], rate [unit/s] (inf = none).
    """
    for i in range(state.shape[0]):
        c = cmd[i]
        u = c
        if c < lo[i]:
            u = lo[i]
            sat_time[i] += dt
        elif c > hi[i]:
            u = hi[i]
            sat_time[i] += dt
        x = state[i]
        tau = tau_up[i] if u > x else tau_down[i]
        r = rate[i]
        if r == math.inf:
            if tau > 0.0:
                state[i] = u + (x - u) * math.exp(-dt / tau)
            else:
                state[i] = u
            continue
        e = u - x
        s = 1.0 if e >= 0.0 else -1.0
        ae = abs(e)
        ramp_to = r * tau  # |u - x| below which the lag is slower than the rate limit
        if ae <= ramp_to or ae == 0.0:
            state[i] = u + (x - u) * math.exp(-dt / tau) if tau > 0.0 else u
            continue
        t1 = (ae - ramp_to) / r
        if t1 >= dt:
            state[i] = x + s * r * dt
        elif tau > 0.0:
            state[i] = u - s * ramp_to * math.exp(-(dt - t1) / tau)
        else:
            state[i] = u
