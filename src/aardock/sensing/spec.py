"""Scenario section ``[sensors]``: each sensor ideal or with noise, bias, latency and rate.

Units per sensor (three channels each): ins_position m (N, E, D); ins_velocity m/s (body
u, v, w); attitude rad (small body-axis rotation x, y, z); imu_rates rad/s (p, q, r);
air_data (airspeed m/s, alpha rad, beta rad); relative_navigation m (drogue minus probe, N, E, D);
imu_accel m/s^2 (specific force, body x, y, z; read only by the accelerometer-aided velocity of
``[navigation] velocity_crossover_radps``).
Every default is the ideal sensor of the paper's world. ``model`` names a sensor data file
(``data/sensors/<name>.toml`` or a .toml path) holding realistic values with their sources; any
field the scenario gives for a sensor overrides the file's value of that field.
"""

from __future__ import annotations

import math
from typing import Literal

from pydantic import Field, field_validator, model_validator

from ..io.strict import StrictModel

_F = dict(allow_inf_nan=False)
_Triple = tuple[float, float, float]


class SensorChannel(StrictModel):
    """One sensor: per channel noise sigma, constant bias, bias random walk [units/sqrt(s)] and
    first-order lag [s]; latency [s], update rate [Hz]; for relative navigation, the extra noise
    sigma per metre of range to the drogue (``noise_per_m``)."""

    noise: _Triple = (0.0, 0.0, 0.0)
    bias: _Triple = (0.0, 0.0, 0.0)
    bias_walk: _Triple = (0.0, 0.0, 0.0)
    lag_s: _Triple = (0.0, 0.0, 0.0)
    delay_s: float = Field(0.0, ge=0, le=1.0, **_F)
    rate_hz: float | None = Field(None, gt=0, le=1000, **_F)  # None: every controller step
    noise_per_m: float = Field(0.0, ge=0, le=0.1, **_F)

    @model_validator(mode="after")
    def _finite(self):
        import math

        for name in ("noise", "bias", "bias_walk", "lag_s"):
            v = getattr(self, name)
            if not all(math.isfinite(c) for c in v):
                raise ValueError(f"{name} must be finite, got {list(v)}")
            if name != "bias" and any(c < 0 for c in v):
                raise ValueError(f"{name} must be >= 0 per channel, got {list(v)}")
            if any(abs(c) > 100 for c in v):
                raise ValueError(f"{name} must be within +-100 (sensor units) per channel, got {list(v)}")
        if any(c > 5.0 for c in self.lag_s):
            raise ValueError(f"lag_s must be within [0, 5] s per channel, got {list(self.lag_s)}")
        return self


class Sensors(StrictModel):
    """The sensing stage of a scenario (see ``sensing.sensors``).

    ``position_noise_m`` and ``rate_noise_radps`` are kept as shorthands: they add white noise
    of that sigma to every channel of ``ins_position`` and ``imu_rates``.
    """

    model: str = "ideal"
    position_noise_m: float = Field(0.0, ge=0, le=10, **_F)
    rate_noise_radps: float = Field(0.0, ge=0, le=1, **_F)
    ins_position: SensorChannel = SensorChannel()
    ins_velocity: SensorChannel = SensorChannel()
    attitude: SensorChannel = SensorChannel()
    imu_rates: SensorChannel = SensorChannel()
    air_data: SensorChannel = SensorChannel()
    relative_navigation: SensorChannel = SensorChannel()
    imu_accel: SensorChannel = SensorChannel()

    @model_validator(mode="after")
    def _shorthands(self):
        if self.model != "ideal":
            base = load_sensor_data(self.model)
            for name in SENSOR_FIELDS:
                given = getattr(self, name)
                merged = base[name].model_copy(update={k: getattr(given, k) for k in given.model_fields_set})
                object.__setattr__(self, name, merged)
        if self.attitude.lag_s != (0.0, 0.0, 0.0):
            raise ValueError("sensors.attitude.lag_s must be [0, 0, 0]: the attitude has no lag model")
        for name in SENSOR_FIELDS:
            if name != "relative_navigation" and getattr(self, name).noise_per_m != 0.0:
                raise ValueError(f"sensors.{name}.noise_per_m must be 0: only relative_navigation "
                                 "has a range-dependent noise")
        if self.position_noise_m > 0:
            object.__setattr__(self, "ins_position", self.ins_position.model_copy(
                update={"noise": (self.position_noise_m,) * 3}))
        if self.rate_noise_radps > 0:
            object.__setattr__(self, "imu_rates", self.imu_rates.model_copy(
                update={"noise": (self.rate_noise_radps,) * 3}))
        return self

    @property
    def ideal(self) -> bool:
        """True when every sensor is ideal (no noise, bias, delay, or slower rate)."""
        return all(getattr(self, n) == SensorChannel() for n in SENSOR_FIELDS)


SENSOR_FIELDS = ("ins_position", "ins_velocity", "attitude", "imu_rates", "air_data",
                 "relative_navigation", "imu_accel")


def load_sensor_data(name: str) -> dict[str, SensorChannel]:
    """The sensor data file ``name`` (``data/sensors/<name>.toml`` or a .toml path), validated:
    {sensor name: SensorChannel}; a sensor the file leaves out is ideal. An unknown name lists
    the known ones; a bad value names its sensor and field."""
    from pydantic import ValidationError

    from ..io.datafiles import data_names, is_path, known_data, read_data

    if not known_data("sensors", name):
        if is_path(name):
            raise ValueError(f"sensor file {name!r} does not exist")
        raise ValueError(f"unknown sensor model {name!r}; known: ideal, {', '.join(data_names('sensors'))}")
    raw = read_data("sensors", name)
    extra = set(raw) - set(SENSOR_FIELDS) - {"name", "description", "sources", "assumptions"}
    if extra:
        raise ValueError(f"sensor data {name!r}: unknown section(s) {', '.join(sorted(extra))}; "
                         f"allowed: {', '.join(SENSOR_FIELDS)}")
    out = {}
    for field in SENSOR_FIELDS:
        try:
            out[field] = SensorChannel.model_validate(raw.get(field, {}))
        except ValidationError as exc:
            err = exc.errors()[0]
            loc = ".".join(str(p) for p in err["loc"])
            raise ValueError(f"sensor data {name!r}: {field}.{loc}: {err['msg']}") from None
    return out


class Navigation(StrictModel):
    """Scenario section ``[navigation]``: the navigation filter between the sensors and every
    controller (``sensing.navigation``). "none" passes the measurement unchanged (the paper's
    world); "kalman" fuses INS velocity and position (complementary filter, crossover
    ``position_crossover_radps``) and tracks the drogue with a constant-velocity Kalman filter
    (white-acceleration density ``drogue_accel_psd``) that compensates the relative-navigation
    latency. ``min_rel_sigma_m`` floors the measurement noise the filter assumes.

    ASSUMPTION (defaults, not tuned): crossover 0.5 rad/s (the INS velocity is trusted above
    about 0.1 Hz, the GPS position below); q = 1 m^2/s^3 (a drogue acceleration of about 1 m/s^2
    correlated over about 1 s); sigma floor 1 cm.

    The drogue acceleration estimate (``sensing.navigation``; fed forward only by a cascade
    controller with ``drogue_accel = "navigation"``): ``drogue_accel_model`` "pendulum" (the
    default) or "constant-acceleration" (white jerk of density ``drogue_jerk_psd`` q_j, m^2/s^5;
    ASSUMPTION: 1, a drogue acceleration that changes by about 1 m/s^2 in a second;
    docs/DROGUE-ACCELERATION.md measures 0.1-100). The pendulum's mode ``drogue_mode_radps``
    [N, E, D] is identified from our hose-drogue model, for its hose and flight condition only: a
    least-squares fit of a = c0 + c1 p + c2 v to the true drogue motion of case2-moderate-real
    runs (the shipped BHOSM set, turbulence seeds 6000-6002) gave w = sqrt(-c1) = 1.75-1.93
    rad/s sideways and 1.92-2.01 rad/s vertically, with no damping to speak of
    (``tests/test_navigation.py`` refits it on other seeds); the along-track value repeats the
    sideways one (ASSUMPTION: not identified; no controller reads the along-track
    acceleration). A receiver that knows its tanker's hose-drogue, as its designers would from
    flight test, knows the mode. ASSUMPTION, design values: damping 0.05 (a margin over the
    fitted ~0); forcing density ``drogue_forcing_psd`` 0.1 m^2/s^3, the best of 0.1, 0.3 and 1
    in a replay of the true drogue motion of seeds 6000-6003 with the cited relative-navigation
    noise, delay and rate (with w 1.6-2.2 rad/s); the centre's acceleration density
    ``drogue_centre_psd`` 1e-4 m^2/s^3 (a centre that follows the formation's slow drift, not
    the swing; not swept). The upper bounds of these fields are sanity limits, not physics.

    ``station_align_tau_s``: where the receiver holds its pre-contact station before tracking.
    0 (the paper): at the fixed NED point of the settled drogue, flown on the receiver's own
    position estimate, so every error of that estimate (INS/GPS bias and its drift) moves the
    true station by as much and is still there, as a probe-drogue offset, when tracking starts.
    > 0: aligned with the drogue as the receiver sees it (``navigation.align_station``): the
    station is the low-passed, time constant station_align_tau_s, CG command that puts the probe
    on the drogue's estimated y-z (position estimate + relative navigation), so the position
    estimate's error cancels as it does in tracking. The pre-contact position is defined by the
    drogue, astern of it and aligned with it (NATO ATP-56, the procedure the docking phases cite),
    not by a point in space.

    ``velocity_crossover_radps`` > 0: the CG velocity the controllers receive is aided by the
    IMU's accelerometers (``[sensors] imu_accel``), a complementary filter with that crossover
    between the integrated specific force (smooth, current) and the INS velocity (noisy, late,
    held), as the position is filtered against the velocity (``sensing.navigation``). 0 (the
    default): the INS velocity as measured."""

    filter: Literal["none", "kalman"] = "none"
    position_crossover_radps: float = Field(0.5, gt=0, le=10, **_F)
    drogue_accel_psd: float = Field(1.0, gt=0, le=1000, **_F)
    drogue_accel_model: Literal["pendulum", "constant-acceleration"] = "pendulum"
    drogue_jerk_psd: float = Field(1.0, gt=0, le=1e5, **_F)
    drogue_mode_radps: tuple[float, float, float] = (1.85, 1.85, 2.0)
    drogue_mode_damping: float = Field(0.05, ge=0, le=2, **_F)
    drogue_forcing_psd: float = Field(0.1, gt=0, le=1e3, **_F)
    drogue_centre_psd: float = Field(1e-4, gt=0, le=10, **_F)

    @field_validator("drogue_mode_radps")
    @classmethod
    def _mode_bounded(cls, v):
        if not all(0.0 < x <= 20.0 and math.isfinite(x) for x in v):
            raise ValueError(f"drogue_mode_radps = {list(v)} must be three values in (0, 20] rad/s (N, E, D)")
        return v
    min_rel_sigma_m: float = Field(0.01, gt=0, le=1, **_F)
    station_align_tau_s: float = Field(0.0, ge=0, le=100, **_F)
    velocity_crossover_radps: float = Field(0.0, ge=0, le=10, **_F)

    @model_validator(mode="after")
    def _aiding_needs_the_filter(self):
        if self.velocity_crossover_radps > 0.0 and self.filter != "kalman":
            raise ValueError(f"velocity_crossover_radps = {self.velocity_crossover_radps:g} needs "
                             "filter = \"kalman\" (the accelerometer-aided velocity is the filter's)")
        return self
