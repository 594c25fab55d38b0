"""Receiver bow wave: potential flow about the nose as an axisymmetric Rankine half-body.

A point source of strength Q = pi a^2 U (m^3/s) in the stream U that the receiver sees;
the dividing streamline is a half-body of far-field radius a (the fuselage radius) whose
stagnation point (the nose tip) lies a/2 ahead of the source. Body axes: x forward, y right,
z down; positions relative to the nose tip. Source: standard axisymmetric potential flow
(Stokes stream function of a uniform stream plus a point source, e.g. Batchelor, *An
Introduction to Fluid Dynamics*, 1967); docs/notes/flows-and-hose.md "Bow wave".
"""

from __future__ import annotations

import math

import numpy as np
from pydantic import BaseModel, ConfigDict, Field

from .. import records
from ..compiled import kernel

BOW_WAVE_PARAM_FIELDS = (
    records.Field("radius_m", (), "m", "fuselage (half-body far-field) radius a"),
    records.Field("source_x_m", (), "m", "source on the body x axis from the nose tip (= -a/2)"),
)
BOW_WAVE_PARAMS = records.dtype_of(BOW_WAVE_PARAM_FIELDS)


class BowWaveSpec(BaseModel):
    """Validated bow-wave model: the receiver's equivalent fuselage radius."""

    model_config = ConfigDict(extra="forbid", frozen=True)

    fuselage_radius_m: float = Field(gt=0, lt=10, description="half-body radius a, m")


def load_bow_wave_spec(name: str = "learjet24") -> BowWaveSpec:
    """BowWaveSpec from the aircraft's geometry file (``data/aircraft/<name>-geometry.toml``,
    or ``<path>-geometry.toml`` beside an aircraft given by path)."""
    from ..io.datafiles import geometry_name, read_data

    d = read_data("aircraft", geometry_name(name))
    return BowWaveSpec(fuselage_radius_m=d["fuselage_radius_m"])


def bow_wave_params(spec: BowWaveSpec) -> np.ndarray:
    """The ``BOW_WAVE_PARAMS`` record (length-1 array) for the bow-wave functions."""
    rec = records.new_record(BOW_WAVE_PARAMS)
    rec[0]["radius_m"] = spec.fuselage_radius_m
    rec[0]["source_x_m"] = -0.5 * spec.fuselage_radius_m
    return rec


def half_body_contour(theta, a):
    """Half-body surface R(theta) = a / (2 sin(theta/2)) (m), distance from the source.

    theta is measured from the downstream (aft) axis: theta = pi at the nose (R = a/2),
    R sin(theta) -> a as theta -> 0. From psi = Q/(4 pi) with Q = pi a^2 U.
    """
    return a / (2.0 * np.sin(0.5 * np.asarray(theta)))


def bow_wave_stream_function(x, r, U, params):
    """Stokes stream function psi (m^3/s) of stream + source, in body coordinates.

    psi = U r^2 / 2 - Q/(4 pi) * xi / R, xi = x_source - x (downstream distance from the
    source), r the distance from the body x axis, R = sqrt(xi^2 + r^2), Q = pi a^2 U.
    """
    a = params[0]["radius_m"]
    q = math.pi * a * a * U
    xi = params[0]["source_x_m"] - np.asarray(x)
    R = np.hypot(xi, r)
    return 0.5 * U * np.asarray(r) ** 2 - q / (4.0 * math.pi) * xi / R


@kernel
def bow_wave_velocity(p_rel_nose_body, U, params, out3):
    """Perturbation velocity (m/s, body axes) of the receiver's nose at ``p_rel_nose_body`` (m).

    v = Q/(4 pi) * r / |r|^3, r from the source (a/2 behind the nose tip), Q = pi a^2 U.
    The distance is floored at a/2 (the body surface is never closer to the source), so
    points inside the body stay finite; the freestream (-U, 0, 0) is not included.
    """
    p = params[0]
    a = p.radius_m
    q = math.pi * a * a * U
    out3[0] = 0.0
    out3[1] = 0.0
    out3[2] = 0.0
    if q == 0.0:
        return
    rx = p_rel_nose_body[0] - p.source_x_m
    ry = p_rel_nose_body[1]
    rz = p_rel_nose_body[2]
    d = math.sqrt(rx * rx + ry * ry + rz * rz)
    if d < 0.5 * a:
        d = 0.5 * a
    k = q / (4.0 * math.pi * d * d * d)
    out3[0] = k * rx
    out3[1] = k * ry
    out3[2] = k * rz


@kernel
def bow_wave_drogue_force(p_rel, U, rho, drogue_radius, drogue_cd, params, out3):
    """Change of drogue drag (N, body axes) due to the bow wave at ``p_rel`` from the nose.

    dF = -1/2 rho pi R^2 CD (|vr| vr - |vr0| vr0), vr = vr0 - v_ind, vr0 = (U, 0, 0) the
    drogue's air-relative velocity without the bow wave (docs/notes/flows-and-hose.md drogue drag).
    In a hose model prefer adding v_ind to the drogue's wind; this is the force alone.
    """
    bow_wave_velocity(p_rel, U, params, out3)
    vx = U - out3[0]
    vy = -out3[1]
    vz = -out3[2]
    vm = math.sqrt(vx * vx + vy * vy + vz * vz)
    k = 0.5 * rho * math.pi * drogue_radius * drogue_radius * drogue_cd
    out3[0] = -k * (vm * vx - abs(U) * U)
    out3[1] = -k * vm * vy
    out3[2] = -k * vm * vz
