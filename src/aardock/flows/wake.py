"""Tanker wake: modified horseshoe vortex with a Burnham-Hallock core.

Frame: NED axes aligned with the tanker (flying north, level), origin at the tanker CG.
The bound vortex lies along the wing at x = 0 from y = -b'/2 to +b'/2 (circulation vector
+y, i.e. lift up); the trailing legs run from x = 0 to x = -inf at y = +-b'/2, z = 0.
An optional weaker tail horseshoe (assumed span and strength ratios, see kc135r.toml) sits
at x = -tail_arm. Sources: Dogan et al., J. Aircraft 42(6), 2005 (doi 10.2514/1.7579);
Burnham & Hallock core; docs/notes/flows-and-hose.md.
"""

from __future__ import annotations

import math
from typing import Literal

import numpy as np
from pydantic import BaseModel, ConfigDict, Field

from .. import records
from ..compiled import kernel

WAKE_PARAM_FIELDS = (
    records.Field("gamma_m2ps", (), "m2/s", "wing circulation Gamma"),
    records.Field("half_span_m", (), "m", "b'/2, lateral position of the trailing legs"),
    records.Field("core_radius_m", (), "m", "constant core radius rc0 (floor of the growing core)"),
    records.Field("growing_core", (), "1", "1: growing core, 0: constant core"),
    records.Field("grow_coeff", (), "1", "coefficient c in rc = c sqrt(nu tau) (2.24)"),
    records.Field("eddy_viscosity_m2ps", (), "m2/s", "eddy viscosity nu = 0.06 Gamma"),
    records.Field("airspeed_mps", (), "m/s", "tanker airspeed V (vortex age tau = aft distance / V)"),
    records.Field("tail_on", (), "1", "1: tail horseshoe included"),
    records.Field("tail_x_m", (), "m", "x of the tail bound vortex (negative: aft of the CG)"),
    records.Field("tail_z_m", (), "m", "z of the tail horseshoe"),
    records.Field("tail_half_span_m", (), "m", "b_tail'/2"),
    records.Field("tail_gamma_m2ps", (), "m2/s", "tail circulation (signed)"),
)
WAKE_PARAMS = records.dtype_of(WAKE_PARAM_FIELDS)


class WakeSpec(BaseModel):
    """Validated tanker-wake model description (values from data/tanker/*.toml)."""

    model_config = ConfigDict(extra="forbid", frozen=True)

    mass_kg: float = Field(gt=0, description="tanker mass, kg")
    span_m: float = Field(gt=0, description="geometric wing span b, m")
    core: Literal["constant", "growing"] = "constant"
    core_radius_frac_span: float = Field(0.035, gt=0, lt=1, description="rc = frac * b")
    growing_core_coeff: float = Field(2.24, gt=0, description="rc = coeff sqrt(nu tau)")
    eddy_viscosity_frac_gamma: float = Field(0.06, gt=0, description="nu = frac * Gamma")
    tail_enabled: bool = False
    tail_span_ratio: float = Field(0.35, gt=0, le=1, description="b_tail / b (assumed)")
    tail_strength_ratio: float = Field(-0.05, ge=-1, le=1, description="Gamma_t / Gamma")
    tail_arm_m: float = Field(20.0, ge=0, description="tail bound vortex aft of CG, m")
    tail_z_m: float = Field(0.0, description="tail horseshoe z offset (NED), m")


def load_wake_spec(name: str = "kc135r", core: str | None = None) -> WakeSpec:
    """Build a WakeSpec from ``data/tanker/<name>.toml`` (mass: the refuelling-phase value)."""
    from ..io.datafiles import read_data

    d = read_data("tanker", name)
    w, t = d["wake"], d["wake"]["tail"]
    return WakeSpec(
        mass_kg=d["mass"]["refuel_phase_mass_kg"],
        span_m=d["geometry"]["span_m"],
        core=core or w["core"],
        core_radius_frac_span=w["core_radius_frac_span"],
        growing_core_coeff=w["growing_core_coeff"],
        eddy_viscosity_frac_gamma=w["eddy_viscosity_frac_gamma"],
        tail_enabled=t["enabled"],
        tail_span_ratio=t["span_ratio"],
        tail_strength_ratio=t["strength_ratio"],
        tail_arm_m=t["arm_m"],
        tail_z_m=t["z_m"],
    )


def wake_circulation(mass_kg: float, span_m: float, V: float, rho: float, g: float) -> float:
    """Root circulation of an elliptically loaded wing, Gamma = W / (rho V b'), b' = pi b / 4.

    Lift = weight in level flight (Kutta-Joukowski on the vortex span b'); units m^2/s.
    """
    return mass_kg * g / (rho * V * (math.pi * span_m / 4.0))


def wake_params(spec: WakeSpec, V: float, rho: float, g: float) -> np.ndarray:
    """The ``WAKE_PARAMS`` record (length-1 array) for ``wake_velocity`` at airspeed V (m/s), rho, g."""
    if not (V > 0 and rho > 0 and g > 0):
        raise ValueError(f"V, rho, g must be > 0, got V={V}, rho={rho}, g={g}")
    gamma = wake_circulation(spec.mass_kg, spec.span_m, V, rho, g)
    rec = records.new_record(WAKE_PARAMS)
    p = rec[0]
    p["gamma_m2ps"] = gamma
    p["half_span_m"] = 0.5 * math.pi * spec.span_m / 4.0
    p["core_radius_m"] = spec.core_radius_frac_span * spec.span_m
    p["growing_core"] = 1.0 if spec.core == "growing" else 0.0
    p["grow_coeff"] = spec.growing_core_coeff
    p["eddy_viscosity_m2ps"] = spec.eddy_viscosity_frac_gamma * gamma
    p["airspeed_mps"] = V
    p["tail_on"] = 1.0 if spec.tail_enabled else 0.0
    p["tail_x_m"] = -spec.tail_arm_m
    p["tail_z_m"] = spec.tail_z_m
    p["tail_half_span_m"] = p["half_span_m"] * spec.tail_span_ratio
    p["tail_gamma_m2ps"] = gamma * spec.tail_strength_ratio
    return rec


@kernel
def segment_velocity(px, py, pz, ax, ay, az, bx, by, bz, gamma, rc, out3):
    """Add the induced velocity of a straight vortex segment A->B at P to ``out3`` (m/s).

    V = Gamma/(4 pi) * h/(h^2 + rc^2) * (cos thA - cos thB) along dl x r, h the distance of
    P from the line (Biot-Savart with a Burnham-Hallock core; Dogan et al. 2005).
    Written as Gamma/(4 pi) (cos thA - cos thB)/(h^2 + rc^2) * (dl x rA)/|dl|: no 1/h.
    """
    dlx, dly, dlz = bx - ax, by - ay, bz - az
    l = math.sqrt(dlx * dlx + dly * dly + dlz * dlz)
    rax, ray, raz = px - ax, py - ay, pz - az
    rbx, rby, rbz = px - bx, py - by, pz - bz
    ra = math.sqrt(rax * rax + ray * ray + raz * raz)
    rb = math.sqrt(rbx * rbx + rby * rby + rbz * rbz)
    cx = dly * raz - dlz * ray
    cy = dlz * rax - dlx * raz
    cz = dlx * ray - dly * rax
    h2 = (cx * cx + cy * cy + cz * cz) / (l * l)
    cos_a = 0.0 if ra == 0.0 else (dlx * rax + dly * ray + dlz * raz) / (l * ra)
    cos_b = 0.0 if rb == 0.0 else (dlx * rbx + dly * rby + dlz * rbz) / (l * rb)
    k = gamma / (4.0 * math.pi) * (cos_a - cos_b) / ((h2 + rc * rc) * l)
    out3[0] += k * cx
    out3[1] += k * cy
    out3[2] += k * cz


@kernel
def semi_infinite_velocity(px, py, pz, ax, ay, az, ex, ey, ez, gamma, rc, out3):
    """Add the velocity of a semi-infinite vortex from A along unit vector e to ``out3`` (m/s).

    Segment formula with cos thB = -1: V = Gamma/(4 pi) (cos thA + 1)/(h^2 + rc^2) (e x rA).
    """
    rax, ray, raz = px - ax, py - ay, pz - az
    ra = math.sqrt(rax * rax + ray * ray + raz * raz)
    cx = ey * raz - ez * ray
    cy = ez * rax - ex * raz
    cz = ex * ray - ey * rax
    h2 = cx * cx + cy * cy + cz * cz
    cos_a = 0.0 if ra == 0.0 else (ex * rax + ey * ray + ez * raz) / ra
    k = gamma / (4.0 * math.pi) * (cos_a + 1.0) / (h2 + rc * rc)
    out3[0] += k * cx
    out3[1] += k * cy
    out3[2] += k * cz


@kernel
def core_radius(aft_m, params):
    """Core radius (m) at a point ``aft_m`` metres behind a bound vortex (params: WAKE_PARAMS).

    Constant: rc0 = 0.035 b. Growing: rc = max(rc0, 2.24 sqrt(nu tau)), tau = aft/V,
    nu = 0.06 Gamma (docs/notes/flows-and-hose.md); the core of a leg is taken at the point's station.
    """
    return _core_radius(aft_m, params[0])


@kernel
def _core_radius(aft_m, p):
    """``core_radius`` of the record p = params[0]."""
    rc0 = p.core_radius_m
    if p.growing_core == 0.0 or aft_m <= 0.0:
        return rc0
    rc = p.grow_coeff * math.sqrt(p.eddy_viscosity_m2ps * aft_m / p.airspeed_mps)
    return rc if rc > rc0 else rc0


@kernel
def _horseshoe(x, y, z, x0, z0, half, gamma, rc_bound, rc_leg, u, v, w):
    """(u, v, w) plus the velocity of one horseshoe at (x, y, z) (m/s): the bound vortex from
    (x0, -half, z0) to (x0, +half, z0) along +y, the right leg from (x0, +half, z0) to -x inf,
    the left leg from -x inf to (x0, -half, z0) (minus a semi-infinite leg from there along -x).

    ``segment_velocity`` and ``semi_infinite_velocity`` with the axis-aligned directions put
    in: dl = (0, 2 half, 0) and e = (-1, 0, 0) make the cross products dl x rA = 2 half
    (raz, 0, -rax) and e x rA = (0, raz, -ray), and the bound vortex's ends are the legs'
    starts, so the three segments share rax, raz and two distances. Every dropped term is a
    product with an exact zero or one, so the sum equals the three general calls' bit for bit
    (up to the sign of a zero; ``tests/test_wake.py`` checks it) wherever no intermediate
    product overflows and the core radii are > 0, as they are for every validated wake; it
    does a third of their work. Also exact, so also bit for bit: Gamma / 4 pi divided once for
    the three segments, and the bound vortex's length |2 half| for sqrt((2 half)^2).
    """
    k4pi = 4.0 * math.pi
    rax = x - x0
    raz = z - z0
    ray_l = y + half  # from the left end (x0, -half, z0)
    ray_r = y - half  # from the right end (x0, +half, z0)
    rax2 = rax * rax
    ra_l = math.sqrt(rax2 + ray_l * ray_l + raz * raz)
    ra_r = math.sqrt(rax2 + ray_r * ray_r + raz * raz)
    # bound vortex, A = left end, B = right end
    dly = half + half
    l = abs(dly)  # = sqrt(dly * dly) exactly in binary floating point (Boldo, ARITH 2015)
    cx = dly * raz
    cz = -(dly * rax)
    h2 = (cx * cx + cz * cz) / (l * l)
    cos_a = 0.0 if ra_l == 0.0 else (dly * ray_l) / (l * ra_l)
    cos_b = 0.0 if ra_r == 0.0 else (dly * ray_r) / (l * ra_r)
    kg = gamma / k4pi  # the legs' -gamma / 4 pi is -kg exactly (division rounds symmetrically)
    k = kg * (cos_a - cos_b) / ((h2 + rc_bound * rc_bound) * l)
    u += k * cx
    w += k * cz
    # legs along e = (-1, 0, 0): e x rA = (0, raz, -ray), h^2 = raz^2 + ray^2, cos = -rax / ra
    rc2 = rc_leg * rc_leg
    for sgn in range(2):
        if sgn == 0:
            ray, ra, g = ray_r, ra_r, kg
        else:
            ray, ra, g = ray_l, ra_l, -kg
        h2 = raz * raz + ray * ray
        cos_a = 0.0 if ra == 0.0 else -rax / ra
        k = g * (cos_a + 1.0) / (h2 + rc2)
        v += k * raz
        w += k * -ray
    return u, v, w


@kernel
def wake_velocity_xyz(x, y, z, params, out3):
    """Wake-induced velocity (m/s, NED) at (x, y, z) m relative to the tanker CG; writes out3."""
    out3[0], out3[1], out3[2] = wake_at(x, y, z, params[0])


@kernel
def wake_at(x, y, z, p):
    """``wake_velocity_xyz`` of the record p = params[0], returned as (u, v, w) (m/s, NED).

    The form the loop calls at every receiver point and hose node: a record and floats in, a
    tuple out, so no array is passed and no reference count taken per call."""
    rc0 = p.core_radius_m
    u, v, w = _horseshoe(x, y, z, 0.0, 0.0, p.half_span_m, p.gamma_m2ps, rc0, _core_radius(-x, p),
                         0.0, 0.0, 0.0)
    if p.tail_on != 0.0:
        xt = p.tail_x_m
        u, v, w = _horseshoe(x, y, z, xt, p.tail_z_m, p.tail_half_span_m, p.tail_gamma_m2ps, rc0,
                             _core_radius(xt - x, p), u, v, w)
    return u, v, w


@kernel
def wake_velocity(p_rel, params, out3):
    """Wake-induced velocity (m/s, NED) at ``p_rel`` (3,) m relative to the tanker CG.

    Sum of the horseshoe segments (Biot-Savart with a Burnham-Hallock core, Dogan et al.
    2005); downwash (+z) between the legs behind the wing, upwash outboard.
    """
    wake_velocity_xyz(p_rel[0], p_rel[1], p_rel[2], params, out3)
