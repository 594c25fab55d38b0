"""Aircraft data (validated) and the aerodynamic and propulsive model of Su et al. 2018, App. A.

Coefficients, stability-axis style, as in App. A plus the static-stability term cm_alpha:

    cL = cL0 + cLa a + cLa2 a^2 + cLq q' c/(2V) + cLde de          L = Q S cL
    cD = cD0 + cDa a + cDa2 a^2                                    D = Q S cD
    cC = cC0 + cCb b + cCp p' b/(2V) + cCr r' b/(2V) + cCda da + cCdr dr
    cl = cl0 + clb b + clp p' b/(2V) + clr r' b/(2V) + clda da + cldr dr      l = Q S b cl
    cm = cm0 + cma a + cmq q' c/(2V) + cmde de                                m = Q S c cm
    cn = cn0 + cnb b + cnp p' b/(2V) + cnr r' b/(2V) + cnda da + cndr dr      n = Q S b cn

with a, b, V the air-relative angle of attack, sideslip and airspeed and p' = p - pw etc. the body
rates relative to the wind-induced rates (Etkin, Dynamics of Atmospheric Flight, sec. 7.8).
Thrust T = Tmax dT along the body x axis tilted up by sigma; Tmax = T_SL (rho/rho_SL)^n.

Full aerodynamics (the realistic world; App. A leaves these out, Roskam's data give them):

    cL += cLad a' c/(2V) + cLu u',   cD += cDu u',   cm += cmad a' c/(2V) + cmu u'

with a' = d(alpha)/dt and u' = (V - V_ref)/V_ref, Roskam's (Airplane Flight Dynamics, Part I,
sec. 3.2 and 4.2) alpha-dot and speed derivatives, applied as local slopes about the reference
airspeed V_ref of the flight condition. The speed terms live in ``aero_coefficients``; the
alpha-dot terms depend on the state derivative and are solved in the plant
(``receiver.plant.alpha_dot_terms``). In the paper's world the record carries zeros for all five,
which leaves every App. A result bit for bit unchanged.
"""

from __future__ import annotations

import math
from pathlib import Path
from typing import TYPE_CHECKING

import numpy as np
from pydantic import BaseModel, ConfigDict, Field, ValidationError

from ..compiled import kernel
from ..io.datafiles import data_names, is_path, read_data
from ..records import Field as RecordField
from ..records import dtype_of
from .atmosphere import RHO0

if TYPE_CHECKING:
    from ..io.scenario import Dispersion

_STRICT = ConfigDict(extra="forbid", frozen=True)
Finite = dict(allow_inf_nan=False)


class MassData(BaseModel):
    model_config = _STRICT
    mass_kg: float = Field(gt=0, **Finite)
    ix_kgm2: float = Field(gt=0, **Finite)
    iy_kgm2: float = Field(gt=0, **Finite)
    iz_kgm2: float = Field(gt=0, **Finite)
    ixz_kgm2: float = Field(**Finite)


class GeometryData(BaseModel):
    model_config = _STRICT
    wing_area_m2: float = Field(gt=0, **Finite)
    span_m: float = Field(gt=0, **Finite)
    chord_m: float = Field(gt=0, **Finite)
    probe_body_m: tuple[float, float, float]
    nose_body_m: tuple[float, float, float]


AERO_NAMES = (
    "cD0 cDa cDa2 cL0 cLa cLa2 cLq cLde cm0 cma cmq cmde cC0 cCb cCp cCr cCda cCdr "
    "cl0 clb clp clr clda cldr cn0 cnb cnp cnr cnda cndr"
).split()


# Roskam's alpha-dot and speed derivatives: absent from App. A, used by the full aerodynamics of
# the realistic world only (optional in a data file; 0 when absent).
FULL_AERO_NAMES = ["cLad", "cmad", "cLu", "cDu", "cmu"]


class AeroData(BaseModel):
    model_config = _STRICT
    cLad: float = Field(0.0, **Finite)
    cmad: float = Field(0.0, **Finite)
    cLu: float = Field(0.0, **Finite)
    cDu: float = Field(0.0, **Finite)
    cmu: float = Field(0.0, **Finite)
    cD0: float = Field(ge=0, **Finite)
    cDa: float = Field(**Finite)
    cDa2: float = Field(ge=0, **Finite)
    cL0: float = Field(**Finite)
    cLa: float = Field(gt=0, **Finite)
    cLa2: float = Field(**Finite)
    cLq: float = Field(**Finite)
    cLde: float = Field(**Finite)
    cm0: float = Field(**Finite)
    cma: float = Field(**Finite)
    cmq: float = Field(**Finite)
    cmde: float = Field(**Finite)
    cC0: float = Field(**Finite)
    cCb: float = Field(**Finite)
    cCp: float = Field(**Finite)
    cCr: float = Field(**Finite)
    cCda: float = Field(**Finite)
    cCdr: float = Field(**Finite)
    cl0: float = Field(**Finite)
    clb: float = Field(**Finite)
    clp: float = Field(**Finite)
    clr: float = Field(**Finite)
    clda: float = Field(**Finite)
    cldr: float = Field(**Finite)
    cn0: float = Field(**Finite)
    cnb: float = Field(**Finite)
    cnp: float = Field(**Finite)
    cnr: float = Field(**Finite)
    cnda: float = Field(**Finite)
    cndr: float = Field(**Finite)


class PropulsionData(BaseModel):
    model_config = _STRICT
    thrust_sl_n: float = Field(gt=0, **Finite)
    lapse_exponent: float = Field(ge=0, le=2, **Finite)
    sigma_deg: float = Field(ge=-20, le=20, **Finite)


class ActuatorLimits(BaseModel):
    model_config = _STRICT
    elevator_limit_deg: float = Field(gt=0, le=60, **Finite)
    aileron_limit_deg: float = Field(gt=0, le=60, **Finite)
    rudder_limit_deg: float = Field(gt=0, le=60, **Finite)
    throttle_min: float = Field(ge=0, le=1, **Finite)
    throttle_max: float = Field(gt=0, le=1, **Finite)


class AircraftData(BaseModel):
    """One aircraft data file, validated (a missing or non-physical field is an error naming it)."""

    model_config = _STRICT
    name: str
    description: str = ""
    mass: MassData
    geometry: GeometryData
    aero: AeroData
    propulsion: PropulsionData
    actuators: ActuatorLimits


def known_aircraft() -> list[str]:
    """Names of the aircraft data files shipped with the package."""
    return data_names("aircraft")


def load_aircraft(name: str) -> AircraftData:
    """Load and validate ``data/aircraft/<name>.toml``; unknown names list the known ones."""
    known = [n for n in known_aircraft() if not n.endswith("-geometry")]
    if name not in known and not (is_path(name) and Path(name).is_file()):
        raise ValueError(f"unknown aircraft {name!r}; known aircraft: {', '.join(known)}")
    raw = read_data("aircraft", name)
    try:
        return AircraftData.model_validate(raw)
    except ValidationError as exc:
        raise ValueError(f"aircraft data file {name!r} is invalid:\n{exc}") from None


# ---- parameter record for compiled code ------------------------------------------------------
def _aero_units(name: str) -> str:
    """Units of an App. A coefficient: per rad for angles and surfaces, per rad^2 for alpha^2,
    dimensionless for constants and the derivatives by non-dimensional rates (p b / 2V ...)."""
    if name.endswith(("da", "de", "dr")):
        return "1/rad"
    if name.endswith("0") or name[-1] in "pqru" or name.endswith("ad"):
        return "1"
    if name.endswith("2"):
        return "1/rad2"
    return "1/rad"


AIRCRAFT_FIELDS = (
    RecordField("mass_kg", (), "kg", "mass"),
    RecordField("ix_kgm2", (), "kg m2", "roll moment of inertia"),
    RecordField("iy_kgm2", (), "kg m2", "pitch moment of inertia"),
    RecordField("iz_kgm2", (), "kg m2", "yaw moment of inertia"),
    RecordField("ixz_kgm2", (), "kg m2", "product of inertia"),
    RecordField("wing_area_m2", (), "m2", "reference wing area S"),
    RecordField("span_m", (), "m", "wing span b"),
    RecordField("chord_m", (), "m", "mean aerodynamic chord c"),
    RecordField("thrust_sl_n", (), "N", "maximum thrust at sea level"),
    RecordField("lapse_exponent", (), "1", "thrust density-lapse exponent n"),
    RecordField("sigma_rad", (), "rad", "thrust inclination to the body x axis"),
    RecordField("cos_sigma", (), "1", "cos(sigma_rad), set with it by aircraft_params (once, not per call)"),
    RecordField("sin_sigma", (), "1", "sin(sigma_rad), set with it by aircraft_params"),
    RecordField("probe_body_m", (3,), "m", "probe tip in body axes"),
    RecordField("nose_body_m", (3,), "m", "nose tip in body axes"),
) + tuple(RecordField(n, (), _aero_units(n), f"aerodynamic coefficient {n} (App. A)") for n in AERO_NAMES) + tuple(
    RecordField(n, (), "1", f"aerodynamic derivative {n} (full aerodynamics; 0 in the paper's world)")
    for n in FULL_AERO_NAMES) + (
    RecordField("v_ref_mps", (), "m/s", "reference airspeed of the speed derivatives (0: none)"),)
AIRCRAFT = dtype_of(AIRCRAFT_FIELDS)


def aircraft_params(data: AircraftData, scale: dict[str, float] | None = None,
                    v_ref_mps: float | None = None) -> np.record:
    """Pack an aircraft into its named record for compiled code (SI, rad): an ``np.record`` that
    compiled code and Python both read by field name (``ac.mass_kg``, ``ac.cLa``).

    ``scale`` multiplies named entries (mass, inertia, aero coefficient names) for dispersions.
    ``v_ref_mps`` switches the full aerodynamics on (``FULL_AERO_NAMES``, about that reference
    airspeed); None (the default, the paper's App. A model) leaves those derivatives at zero.
    """
    p = np.zeros(1, AIRCRAFT).view(np.recarray)[0]
    m, g = data.mass, data.geometry
    p.mass_kg, p.ix_kgm2, p.iy_kgm2, p.iz_kgm2, p.ixz_kgm2 = (
        m.mass_kg, m.ix_kgm2, m.iy_kgm2, m.iz_kgm2, m.ixz_kgm2)
    p.wing_area_m2, p.span_m, p.chord_m = g.wing_area_m2, g.span_m, g.chord_m
    p.thrust_sl_n = data.propulsion.thrust_sl_n
    p.lapse_exponent = data.propulsion.lapse_exponent
    p.sigma_rad = math.radians(data.propulsion.sigma_deg)
    # the libm the compiled code calls, so the same bits as math.cos / math.sin there
    p.cos_sigma, p.sin_sigma = math.cos(p.sigma_rad), math.sin(p.sigma_rad)
    p.probe_body_m[:] = g.probe_body_m
    p.nose_body_m[:] = g.nose_body_m
    for name in AERO_NAMES:
        p[name] = getattr(data.aero, name)
    if v_ref_mps is not None:
        if not (math.isfinite(v_ref_mps) and v_ref_mps > 0):
            raise ValueError(f"v_ref_mps must be a positive airspeed, got {v_ref_mps}")
        for name in FULL_AERO_NAMES:
            p[name] = getattr(data.aero, name)
        p.v_ref_mps = v_ref_mps
    if scale:
        fields = {"mass": ["mass_kg"], "inertia": ["ix_kgm2", "iy_kgm2", "iz_kgm2", "ixz_kgm2"]}
        fields.update({n: [n] for n in AERO_NAMES})
        for key, factor in scale.items():
            if key not in fields:
                raise ValueError(f"unknown aircraft scale key {key!r}; allowed: {', '.join(fields)}")
            for f in fields[key]:
                p[f] *= factor
    return p


def truth_aircraft_params(data: AircraftData, dispersion: Dispersion,
                          v_ref_mps: float | None = None) -> np.record:
    """The truth plant's parameter record: ``aircraft_params`` with a scenario's dispersion.

    Mass and inertia (all four entries) scaled by ``mass_scale`` and ``inertia_scale``, every
    aerodynamic coefficient by ``aero_scale``, then each coefficient named in
    ``aero_coefficient_scale`` by its own factor (on top of ``aero_scale``). ``v_ref_mps`` turns
    the full aerodynamics on (see ``aircraft_params``). The controller keeps the nominal
    ``aircraft_params(data)`` (App. A only).
    """
    d = dispersion
    p = aircraft_params(data, scale={"mass": d.mass_scale, "inertia": d.inertia_scale}, v_ref_mps=v_ref_mps)
    if d.aero_scale != 1.0:
        for name in AERO_NAMES + FULL_AERO_NAMES:
            p[name] *= d.aero_scale
    for name, factor in d.aero_coefficient_scale.items():
        if name not in AERO_NAMES:
            raise ValueError(f"unknown aerodynamic coefficient {name!r}; allowed: {', '.join(AERO_NAMES)}")
        p[name] *= factor
    return p


def scenario_truth_params(scn, data: AircraftData) -> np.record:
    """The truth record of a scenario: its dispersion, and the full aerodynamics when
    ``receiver.aerodynamics = "full"``, about the airspeed of the flight condition (the tanker's
    speed north relative to the steady wind)."""
    v_ref = None
    if scn.receiver.aerodynamics == "full":
        w = scn.flows.steady_wind_ned_mps
        v_ref = math.sqrt((scn.tanker.speed_mps - w[0]) ** 2 + w[1] ** 2 + w[2] ** 2)
    return truth_aircraft_params(data, scn.dispersion, v_ref_mps=v_ref)


@kernel
def max_thrust(rho, ac):
    """Tmax = T_SL (rho/rho_SL)^n (assumed density lapse, see the data file), N."""
    return ac.thrust_sl_n * (rho / RHO0) ** ac.lapse_exponent


@kernel
def aero_coefficients(alpha, beta, V, pr, qr, rr, da, de, dr, ac):
    """App. A coefficients (cL, cD, cC, cl, cm, cn) at air data (rad, m/s) and relative rates."""
    Vs = max(V, 1e-3)
    ph = pr * ac.span_m / (2.0 * Vs)
    qh = qr * ac.chord_m / (2.0 * Vs)
    rh = rr * ac.span_m / (2.0 * Vs)
    cL = ac.cL0 + ac.cLa * alpha + ac.cLa2 * alpha * alpha + ac.cLq * qh + ac.cLde * de
    cD = ac.cD0 + ac.cDa * alpha + ac.cDa2 * alpha * alpha
    cC = ac.cC0 + ac.cCb * beta + ac.cCp * ph + ac.cCr * rh + ac.cCda * da + ac.cCdr * dr
    cl = ac.cl0 + ac.clb * beta + ac.clp * ph + ac.clr * rh + ac.clda * da + ac.cldr * dr
    cm = ac.cm0 + ac.cma * alpha + ac.cmq * qh + ac.cmde * de
    if ac.v_ref_mps > 0.0:
        # full aerodynamics: speed derivatives per unit u' = (V - V_ref) / V_ref (Roskam)
        uh = (V - ac.v_ref_mps) / ac.v_ref_mps
        cL += ac.cLu * uh
        cD += ac.cDu * uh
        cm += ac.cmu * uh
    cn = ac.cn0 + ac.cnb * beta + ac.cnp * ph + ac.cnr * rh + ac.cnda * da + ac.cndr * dr
    return cL, cD, cC, cl, cm, cn


@kernel
def wind_to_body(alpha, beta, xw, yw, zw):
    """Rotate a wind-axis vector into body axes: v_b = C_wb^T v_w (Stevens & Lewis eq 2.3-2)."""
    ca, sa, cb, sb = math.cos(alpha), math.sin(alpha), math.cos(beta), math.sin(beta)
    return (ca * cb * xw - ca * sb * yw - sa * zw, sb * xw + cb * yw,
            sa * cb * xw - sa * sb * yw + ca * zw)


@kernel
def air_data(ua, va, wa):
    """Airspeed V, angle of attack alpha = atan2(w, u), sideslip beta = asin(v/V) from body air velocity."""
    V = math.sqrt(ua * ua + va * va + wa * wa)
    alpha = math.atan2(wa, ua)
    beta = math.asin(va / V) if V > 1e-9 else 0.0
    return V, alpha, beta


@kernel
def forces_moments(ua, va, wa, p, q, r, pw, qw, rw, u, rho, ac):
    """Body-axis aerodynamic + thrust force (Fx, Fy, Fz) (N) and moment (l, m, n) (N m).

    Inputs: body air velocity, body rates and wind-induced rates; u = [da, de, dr, dT] (rad,
    rad, rad, fraction of Tmax). Lift, drag and side force act in wind axes as [-D, C, -L];
    moments [Q S b cl, Q S c cm, Q S b cn] in body axes (App. A).
    """
    return forces_moments_at(ua, va, wa, p, q, r, pw, qw, rw, u, rho, max_thrust(rho, ac), ac)


@kernel
def forces_moments_at(ua, va, wa, p, q, r, pw, qw, rw, u, rho, t_max, ac):
    """``forces_moments`` with the maximum thrust t_max = ``max_thrust(rho, ac)`` (N) given:
    an integrator whose stages share rho computes it (a power) once per step."""
    V, alpha, beta = air_data(ua, va, wa)
    cL, cD, cC, cl, cm, cn = aero_coefficients(alpha, beta, V, p - pw, q - qw, r - rw, u[0], u[1],
                                               u[2], ac)
    qs = 0.5 * rho * V * V * ac.wing_area_m2
    fx, fy, fz = wind_to_body(alpha, beta, -qs * cD, qs * cC, -qs * cL)
    T = t_max * u[3]
    fx += T * ac.cos_sigma
    fz -= T * ac.sin_sigma
    return fx, fy, fz, qs * ac.span_m * cl, qs * ac.chord_m * cm, qs * ac.span_m * cn
