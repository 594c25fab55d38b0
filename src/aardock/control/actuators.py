"""Actuator limits and first-order lags for [aileron, elevator, rudder, throttle].

The paper (Su et al. 2018) gives no actuator data; the limits and lags are scenario data
(a TOML file with sources), validated here and packed into arrays for compiled code.
"""

import math

import numpy as np
from numba import njit
from pydantic import BaseModel, ConfigDict, Field, model_validator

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


def actuator_arrays(spec):
    """Pack an ActuatorSpec into (lo, hi, tau) float64 arrays of shape (4,).

    Order [aileron, elevator, rudder, throttle] (indices AILERON..THROTTLE).
    """
    surf = (spec.aileron, spec.elevator, spec.rudder)
    lo = np.array([s.lower_rad for s in surf] + [spec.throttle.lower])
    hi = np.array([s.upper_rad for s in surf] + [spec.throttle.upper])
    tau = np.array([s.tau_s for s in surf] + [spec.throttle.tau_s])
    return lo, hi, tau


@njit(cache=True)
def actuator_step(cmd, state, lo, hi, tau, dt, sat_time):
    """Advance the actuators one step of ``dt`` seconds, in place, per actuator i.

    u = clip(cmd, lo, hi); state <- u + (state - u) exp(-dt/tau), the exact zero-order-hold
    discretisation of tau dstate/dt = u - state (state = u when tau = 0);
    sat_time[i] += dt when cmd is outside [lo, hi]. Arrays (4,): rad or thrust fraction, tau [s].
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
        if tau[i] > 0.0:
            state[i] = u + (state[i] - u) * math.exp(-dt / tau[i])
        else:
            state[i] = u
