"""Atmosphere: ISA (0-20 km) and the paper's exponential density law.

ISA: ISO 2533 / U.S. Standard Atmosphere 1976, troposphere (linear lapse) and the isothermal
lower stratosphere. Exponential law: Su et al. 2018, App. A, rho = rho0 exp(-k |z|).
Constants come from ``data/atmosphere/isa.toml``.
"""

from __future__ import annotations

import math

import numpy as np

from ..compiled import kernel
from ..io.datafiles import read_data

_ISA = read_data("atmosphere", "isa")
T0 = _ISA["sea_level_temperature_k"]
P0 = _ISA["sea_level_pressure_pa"]
RHO0 = _ISA["sea_level_density_kgm3"]
LAPSE = _ISA["lapse_rate_kpm"]
H_TROP = _ISA["tropopause_altitude_m"]
H_TOP = _ISA["stratosphere_top_m"]
R_AIR = _ISA["gas_constant_jpkgk"]
GAMMA_AIR = _ISA["gamma"]
G0 = _ISA["gravity_mps2"]
EXP_RHO0 = _ISA["exp_rho0_kgm3"]
EXP_K = _ISA["exp_k_per_m"]
_EXPO = G0 / (R_AIR * LAPSE)
T_TROP = T0 - LAPSE * H_TROP
P_TROP = P0 * (T_TROP / T0) ** _EXPO


@kernel
def isa(h_m):
    """ISA temperature (K), pressure (Pa), density (kg/m^3), speed of sound (m/s) at altitude h.

    T = T0 - L h, p = p0 (T/T0)^(g/(R L)) below 11 km; T = const, p = p11 exp(-g (h-11000)/(R T))
    above. Valid for 0 <= h <= 20 km (callers validate; values outside are extrapolated).
    """
    if h_m <= H_TROP:
        t = T0 - LAPSE * h_m
        p = P0 * (t / T0) ** _EXPO
    else:
        t = T_TROP
        p = P_TROP * math.exp(-G0 * (h_m - H_TROP) / (R_AIR * t))
    rho = p / (R_AIR * t)
    return t, p, rho, math.sqrt(GAMMA_AIR * R_AIR * t)


@kernel
def rho_exponential(z_m):
    """Paper's density rho = rho0 exp(-k |z|) (Su et al. 2018, App. A), z the NED down coordinate."""
    return EXP_RHO0 * math.exp(-EXP_K * abs(z_m))


@kernel
def density(z_m, model):
    """Density at NED height z: model 0 = ISA, 1 = the paper's exponential law."""
    if model == 1:
        return rho_exponential(z_m)
    return isa(-z_m)[2]


def check_altitude(altitude_m: float, field: str = "altitude_m") -> float:
    """Raise a ValueError naming the field when the altitude is outside the model's range."""
    if not np.isfinite(altitude_m) or not (0.0 <= altitude_m <= H_TOP):
        raise ValueError(f"{field} = {altitude_m!r} is outside the atmosphere model: 0 <= {field} <= {H_TOP:g} m")
    return float(altitude_m)
