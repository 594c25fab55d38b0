"""Hose-drogue: N point masses on massless inextensible links, tanker pod to drogue.

Model (docs/notes/flows-and-hose.md, "Hose-drogue"; Wang et al. 2014 lineage): node 0 is the pod
(prescribed motion), nodes 1..N carry the hose mass (mu l each; the drogue node N carries
m_drogue + mu l / 2). Link j joins nodes j-1 and j; its tension T_j follows from the second
derivative of |x_j - x_{j-1}|^2 = l^2, a symmetric positive definite tridiagonal system solved
by a Thomas sweep (O(N)). Constraint drift: after every substep positions and velocities are
projected back onto the constraints (no Baumgarte term), so links keep length l to round-off.

Arrays: pos, vel (N+1, 3) inertial NED [m, m/s], row 0 = pod; wind_nodes (N+1, 3) wind at
each node [m/s NED]; tensions (N,) [N], entry j-1 for link j; params: the ``HOSE_PARAMS``
record from ``hose_params`` (a length-1 structured array; the compiled code reads
``params[0].link_length_m`` etc.); work: the scratch from ``hose_workspace`` (``HOSE_WORK_BLOCKS``).
"""

from __future__ import annotations

import math
from typing import NamedTuple

import numpy as np
from pydantic import BaseModel, ConfigDict, Field, model_validator

from .. import records
from ..compiled import kernel
from ..io.datafiles import read_data
from ..receiver.atmosphere import G0

# ---- parameter record ------------------------------------------------------------------------
HOSE_PARAM_FIELDS = (
    records.Field("n_links", (), "1", "number of links N", "i8"),
    records.Field("link_length_m", (), "m", "link length l = L / N"),
    records.Field("node_mass_kg", (), "kg", "interior node mass mu l"),
    records.Field("drogue_node_mass_kg", (), "kg", "drogue node mass m_drogue + mu l / 2"),
    records.Field("outer_radius_m", (), "m", "hose outer radius r"),
    records.Field("cd_normal", (), "1", "normal (cross-flow) drag coefficient Cd on 2 r l"),
    records.Field("cf_tangential", (), "1", "tangential skin-friction coefficient Cf on 2 pi r l"),
    records.Field("drogue_area_m2", (), "m2", "drogue reference area pi R^2"),
    records.Field("drogue_cd", (), "1", "drogue drag coefficient on pi R^2"),
    records.Field("g_mps2", (), "m/s2", "gravity, along +z (NED down)"),
    records.Field("coupling_stiffness_Npm", (), "N/m", "probe-drogue coupling stiffness k_c (docking)"),
    records.Field("coupling_damping_Nspm", (), "N s/m", "probe-drogue coupling damping c_c (docking)"),
)
HOSE_PARAMS = records.dtype_of(HOSE_PARAM_FIELDS)


class WorkBlock(NamedTuple):
    """One (N+1, 3) block of the hose scratch: name, units, what it holds."""

    name: str
    units: str
    long_name: str


# ---- scratch blocks of work (len(HOSE_WORK_BLOCKS), N+1, 3); hose_workspace says why not a record
HOSE_WORK_BLOCKS = (
    WorkBlock("force", "N", "external (non-tension) force on each node"),
    WorkBlock("tri_a", "mixed", "columns: sub | diag | sup of the tension system, row k = link k + 1"),
    WorkBlock("tri_b", "mixed", "columns: rhs | Thomas c' | tensions [N], row k = link k + 1"),
    WorkBlock("xs", "m", "RK4 stage positions"),
    WorkBlock("vs", "m/s", "RK4 stage velocities"),
    WorkBlock("sx", "m/s", "RK4 weighted sum of position slopes"),
    WorkBlock("sv", "m/s2", "RK4 weighted sum of velocity slopes"),
    WorkBlock("acc", "m/s2", "RK4 stage accelerations"),
    WorkBlock("reel", "N s2/m", "column 0: tensions per unit link acceleration S, row k = link k + 1"),
    WorkBlock("link", "m", "link vectors d_j = x_j - x_{j-1} (row j; row 0 unused)"),
)
_WORK_INDEX = {b.name: i for i, b in enumerate(HOSE_WORK_BLOCKS)}
W_FORCE = _WORK_INDEX["force"]
W_TRI_A = _WORK_INDEX["tri_a"]
W_TRI_B = _WORK_INDEX["tri_b"]
W_XS = _WORK_INDEX["xs"]
W_VS = _WORK_INDEX["vs"]
W_SX = _WORK_INDEX["sx"]
W_SV = _WORK_INDEX["sv"]
W_ACC = _WORK_INDEX["acc"]
W_REEL = _WORK_INDEX["reel"]
W_LINK = _WORK_INDEX["link"]
HOSE_N_WORK_BLOCKS = len(HOSE_WORK_BLOCKS)


class HoseSpec(BaseModel):
    """Validated hose-drogue data (SI units); see data/hose/*.toml for values and sources."""

    model_config = ConfigDict(extra="forbid", frozen=True)

    name: str
    source: str
    length_m: float = Field(gt=0, description="trailed hose length L")
    mass_per_length_kgpm: float = Field(gt=0, description="hose linear density mu (wet)")
    outer_radius_m: float = Field(gt=0, description="hose outer radius r")
    n_links: int = Field(default=20, ge=2, description="number of lumped links N")
    drogue_mass_kg: float = Field(gt=0)
    drogue_radius_m: float = Field(gt=0, description="drogue canopy radius")
    # the coupling's capture radius (docking): None in a hose file without one
    drogue_capture_radius_m: float | None = Field(None, gt=0, description="drogue throat capture radius")
    # the latched coupling's compliance (docking): None in a hose file without one
    coupling_stiffness_Npm: float | None = Field(None, gt=0, le=1e7, description="coupling stiffness k_c")
    coupling_damping_Nspm: float | None = Field(None, ge=0, le=1e6, description="coupling damping c_c")
    drogue_cd: float = Field(gt=0, description="drogue drag coefficient on pi R^2")
    cd_normal: float = Field(ge=0, description="hose cross-flow drag coefficient on 2 r l")
    cf_tangential: float = Field(ge=0, description="hose skin friction on wetted area 2 pi r l")


    @model_validator(mode="after")
    def _throat_inside_canopy(self):
        if self.drogue_capture_radius_m is not None and self.drogue_capture_radius_m >= self.drogue_radius_m:
            raise ValueError(f"drogue_capture_radius_m = {self.drogue_capture_radius_m} m must be less than "
                             f"drogue_radius_m = {self.drogue_radius_m} m (the throat lies inside the canopy)")
        return self


def load_hose(name: str, **overrides) -> HoseSpec:
    """Read ``data/hose/<name>.toml`` into a validated HoseSpec (overrides re-validated)."""
    data = read_data("hose", name)
    data.update(overrides)
    return HoseSpec(**data)


def hose_params(spec: HoseSpec, g_mps2: float = G0) -> np.ndarray:
    """The ``HOSE_PARAMS`` record (length-1 structured array) for the compiled functions."""
    rec = records.new_record(HOSE_PARAMS)
    p = rec[0]
    n = spec.n_links
    link = spec.length_m / n
    p["n_links"] = n
    p["link_length_m"] = link
    p["node_mass_kg"] = spec.mass_per_length_kgpm * link
    p["drogue_node_mass_kg"] = spec.drogue_mass_kg + 0.5 * spec.mass_per_length_kgpm * link
    p["outer_radius_m"] = spec.outer_radius_m
    p["cd_normal"] = spec.cd_normal
    p["cf_tangential"] = spec.cf_tangential
    p["drogue_area_m2"] = math.pi * spec.drogue_radius_m**2
    p["drogue_cd"] = spec.drogue_cd
    p["g_mps2"] = g_mps2
    p["coupling_stiffness_Npm"] = spec.coupling_stiffness_Npm or 0.0
    p["coupling_damping_Nspm"] = spec.coupling_damping_Nspm or 0.0
    return rec


def hose_workspace(n_links: int) -> np.ndarray:
    """Preallocated scratch for hose_accel / hose_step, shape (len(HOSE_WORK_BLOCKS), N+1, 3).

    Block b = work[W_*] is the (N+1, 3) array named by HOSE_WORK_BLOCKS[b]; the W_* indices are
    derived from that one declaration, and a misspelt W_ name is an untyped-global error when
    numba compiles. The scratch is deliberately a plain float array, not a record: a record
    dtype with (N+1, 3) fields is a different numba type for every N, so hose_step, and the
    whole docking loop that carries the scratch in its World, would be compiled and cached once
    per number of links (N = 4, 10, 20, 40, 80 in benchmarks/bench_hose.py, any N >= 2 in a
    scenario), where the float array compiles once for all N.
    """
    return np.zeros((HOSE_N_WORK_BLOCKS, n_links + 1, 3))


# ---- compiled kernels ----------------------------------------------------------------------
@kernel
def thomas_solve(sub, diag, sup, rhs, cwork, x_out):
    """Solve the tridiagonal system sub[i] x[i-1] + diag[i] x[i] + sup[i] x[i+1] = rhs[i].

    Thomas algorithm (forward elimination, back substitution), no pivoting: stable for
    diagonally dominant or symmetric positive definite matrices. sub[0], sup[n-1] unused.
    Length n = len(x_out); cwork (>= n) is scratch. O(n), allocation-free.
    """
    n = x_out.shape[0]
    cwork[0] = sup[0] / diag[0]
    x_out[0] = rhs[0] / diag[0]
    for i in range(1, n):
        m = diag[i] - sub[i] * cwork[i - 1]
        cwork[i] = sup[i] / m
        x_out[i] = (rhs[i] - sub[i] * x_out[i - 1]) / m
    for i in range(n - 2, -1, -1):
        x_out[i] -= cwork[i] * x_out[i + 1]


@kernel
def link_air_force(tx, ty, tz, vx, vy, vz, rho, radius, link, cd, cf):
    """Air force on one link of unit tangent t and air-relative velocity v [N].

    Normal drag Dn = -rho r l Cd |vn| vn (vn = v - (v.t) t), tangential friction
    Dt = -rho pi r l Cf |v.t| (v.t) t: both oppose the link's motion through the air
    (docs/notes/flows-and-hose.md, "Hose-drogue"). Returns (fx, fy, fz).
    """
    vt = vx * tx + vy * ty + vz * tz
    nx = vx - vt * tx
    ny = vy - vt * ty
    nz = vz - vt * tz
    kn = -rho * radius * link * cd * math.sqrt(nx * nx + ny * ny + nz * nz)
    kt = -rho * math.pi * radius * link * cf * abs(vt) * vt
    return kn * nx + kt * tx, kn * ny + kt * ty, kn * nz + kt * tz


@kernel
def hose_accel(pos, vel, pod_pos, pod_vel, pod_acc, wind_nodes, rho, ext_force, params, work,
               acc_out, tension_out):
    """Node accelerations (N+1, 3) [m/s^2] and link tensions (N,) [N] of the lumped hose.

    m_j a_j = F_j - T_j u_j + T_{j+1} u_{j+1}, u_j = (x_j - x_{j-1}) / l; tensions from
    d_j.(a_j - a_{j-1}) = -|v_j - v_{j-1}|^2 (second derivative of |d_j|^2 = l^2), a
    tridiagonal system. F: weight m g e_z, link air forces (half to each end node), drogue
    drag -1/2 rho pi R^2 CD |vr| vr and ext_force on node N. Rows 0 of pos/vel are replaced
    by the pod state (pod_pos, pod_vel); acc_out[0] = pod_acc. rho [kg/m^3]. The fixed-length,
    free-drogue case of ``hose_accel_ext``.
    """
    hose_accel_ext(pos, vel, pod_pos, pod_vel, pod_acc, wind_nodes, rho, ext_force, params, work,
                   acc_out, tension_out, params[0].link_length_m, 0.0, False, 0.0, 0.0, 0.0, 0.0, 0.0,
                   0.0, 0.0, False, pod_pos, pod_vel)


@kernel
def hose_accel_ext(pos, vel, pod_pos, pod_vel, pod_acc, wind_nodes, rho, ext_force, params, work,
                   acc_out, tension_out, link, ldot, reel_on, length, speed, tension_set, damping,
                   drum_mass, length_full, length_min, coupled, tip_pos, tip_vel):
    """``hose_accel`` with a reel and a coupled drogue (docking); returns lddot [m/s^2].

    Reel: every link has the length l = L/N of the trailed length L (the reel at the pod
    takes hose in or pays it out; ``hose.reel``), l changing at ldot and lddot. The constraint
    |d_j|^2 = l^2 differentiated twice gives d_j.(a_j - a_{j-1}) = ldot^2 + l lddot - |w_j|^2
    (w_j = v_j - v_{j-1}), so each row's right-hand side loses ldot^2 + l lddot. Node masses
    are mu l (the drogue node m_drogue + mu l / 2): the hose reeled in leaves the trailed mass.
    The tensions are linear in lddot, T = T0 + lddot S (T0: lddot = 0; S: the solve with
    right-hand side -l in every row), and the drum (reel_on; ``hose.reel``: m_d dv/dt =
    T_set - T_1 - c v, v = -N ldot the take-up speed, dv/dt = -N lddot) closes them:
    lddot = (T_set - T0_1 - c v) / (S_1 - m_d N), solved with the hose, so the drum and the
    hose's axial inertia are one implicit system. At full trail (L >= L_full, v <= 0) the
    drum's brake holds a pay-out (lddot > 0 -> 0), at the shortest length a take-up.
    Without the reel (reel_on False, ldot = 0) and with l the record's link length this is
    ``hose_accel`` exactly.

    coupled: the drogue is latched on the receiver's probe tip (tip_pos, tip_vel (3,), NED) by
    the coupling's compliance, a spring-damper on the drogue node,
    F_c = k_c (x_tip - x_N) + c_c (v_tip - v_N) (``HOSE_PARAMS`` coupling_stiffness_Npm,
    coupling_damping_Nspm), so the node stays free and the tension system keeps its form (a
    kinematic constraint at both ends makes a nearly straight inextensible chain singular).
    The probe then carries the drogue's drag; its reaction on the receiver is not modelled.
    """
    n = pos.shape[0] - 1
    for k in range(3):
        pos[0, k] = pod_pos[k]
        vel[0, k] = pod_vel[k]
    lddot = _hose_accel_core(pos, vel, pod_acc, wind_nodes, rho, ext_force, params, work, acc_out,
                             link, ldot, reel_on, length, speed, tension_set, damping, drum_mass,
                             length_full, length_min, coupled, tip_pos, tip_vel)
    for k in range(n):
        tension_out[k] = work[W_TRI_B, k, 2]
    return lddot


@kernel
def _thomas_in_work(work, n, out_block):
    """``thomas_solve`` of the tension system held in the hose scratch (``HOSE_WORK_BLOCKS``:
    sub, diag, sup in the columns of block tri_a, the right-hand side and c' in columns 0 and 1
    of tri_b), into column 0 of block out_block (2: the tensions, column 2 of tri_b, instead).
    The same operations in the same order as ``thomas_solve``, so the same bits."""
    col = 2 if out_block == W_TRI_B else 0
    a = work[W_TRI_A]
    b = work[W_TRI_B]
    x = work[out_block]
    # the recurrences carry c'_(i-1) and x_(i-1) in locals: the same values, without a store and
    # reload through the scratch (views of one array, which the compiler must assume overlap)
    c_prev = a[0, 2] / a[0, 1]
    x_prev = b[0, 0] / a[0, 1]
    b[0, 1] = c_prev
    x[0, col] = x_prev
    for i in range(1, n):
        s = a[i, 0]
        m = a[i, 1] - s * c_prev
        c_prev = a[i, 2] / m
        x_prev = (b[i, 0] - s * x_prev) / m
        b[i, 1] = c_prev
        x[i, col] = x_prev
    for i in range(n - 2, -1, -1):
        x_prev = x[i, col] - b[i, 1] * x_prev
        x[i, col] = x_prev


@kernel
def _hose_accel_core(pos, vel, pod_acc, wind_nodes, rho, ext_force, params, work, acc_out, link,
                     ldot, reel_on, length, speed, tension_set, damping, drum_mass, length_full,
                     length_min, coupled, tip_pos, tip_vel):
    """``hose_accel_ext`` with the pod's rows 0 of pos, vel already set, its tensions left in
    the scratch (column 2 of block tri_b, ``hose_tensions``).

    Every scratch array is a block of work indexed in place, not a view: a compiled function
    takes a reference on each array it is passed, and a view is one more array, so the ten
    views and arguments that this had at each of the four RK4 stages cost more than their
    arithmetic (``docs/ARCHITECTURE.md``, views taken once).
    """
    n = pos.shape[0] - 1
    p = params[0]
    g = p.g_mps2
    radius = p.outer_radius_m
    cd = p.cd_normal
    cf = p.cf_tangential
    scale = link / p.link_length_m  # exactly 1.0 at the record's link length
    inv_m = 1.0 / (p.node_mass_kg * scale)
    inv_md = 1.0 / (p.drogue_node_mass_kg + 0.5 * p.node_mass_kg * (scale - 1.0))
    force = work[W_FORCE]
    dvec = work[W_LINK]
    tri = work[W_TRI_A]
    sys_b = work[W_TRI_B]
    lrate = ldot * ldot
    w_node = g / inv_m

    # weight, then per-link air forces split half to each end node; node j-1's sum so far (its
    # weight plus half of link j-1's force) is carried in locals, and written once complete
    ax, ay, az = 0.0, 0.0, w_node  # node 0
    w_drogue = g / inv_md
    for j in range(1, n + 1):
        dx = pos[j, 0] - pos[j - 1, 0]
        dy = pos[j, 1] - pos[j - 1, 1]
        dz = pos[j, 2] - pos[j - 1, 2]
        dvec[j, 0] = dx
        dvec[j, 1] = dy
        dvec[j, 2] = dz
        dl = math.sqrt(dx * dx + dy * dy + dz * dz)
        vx = 0.5 * (vel[j, 0] + vel[j - 1, 0] - wind_nodes[j, 0] - wind_nodes[j - 1, 0])
        vy = 0.5 * (vel[j, 1] + vel[j - 1, 1] - wind_nodes[j, 1] - wind_nodes[j - 1, 1])
        vz = 0.5 * (vel[j, 2] + vel[j - 1, 2] - wind_nodes[j, 2] - wind_nodes[j - 1, 2])
        fx, fy, fz = link_air_force(dx / dl, dy / dl, dz / dl, vx, vy, vz, rho, radius, link,
                                    cd, cf)
        hx, hy, hz = 0.5 * fx, 0.5 * fy, 0.5 * fz
        force[j - 1, 0] = ax + hx
        force[j - 1, 1] = ay + hy
        force[j - 1, 2] = az + hz
        ax, ay, az = 0.0 + hx, 0.0 + hy, (w_node if j < n else w_drogue) + hz
    force[n, 0] = ax
    force[n, 1] = ay
    force[n, 2] = az
    vx = vel[n, 0] - wind_nodes[n, 0]
    vy = vel[n, 1] - wind_nodes[n, 1]
    vz = vel[n, 2] - wind_nodes[n, 2]
    kd = -0.5 * rho * p.drogue_area_m2 * p.drogue_cd * math.sqrt(
        vx * vx + vy * vy + vz * vz)
    force[n, 0] += kd * vx + ext_force[0]
    force[n, 1] += kd * vy + ext_force[1]
    force[n, 2] += kd * vz + ext_force[2]

    if coupled:
        for k in range(3):
            force[n, k] += (p.coupling_stiffness_Npm * (tip_pos[k] - pos[n, k])
                            + p.coupling_damping_Nspm * (tip_vel[k] - vel[n, k]))

    # tension system, row k = link j = k + 1 (symmetric: G M^-1 G^T); the coupling of links
    # j and j+1 is one dot product, d_j.d_{j+1} / l, entering sup[k] and sub[k+1]
    inv_link = 1.0 / link
    couple = 0.0
    for k in range(n):
        j = k + 1
        im_j = inv_md if j == n else inv_m
        im_p = inv_m if j > 1 else 0.0  # the pod's motion is prescribed
        dx = dvec[j, 0]
        dy = dvec[j, 1]
        dz = dvec[j, 2]
        wx = vel[j, 0] - vel[j - 1, 0]
        wy = vel[j, 1] - vel[j - 1, 1]
        wz = vel[j, 2] - vel[j - 1, 2]
        tri[k, 1] = (dx * dx + dy * dy + dz * dz) * inv_link * (im_j + im_p)
        r = wx * wx + wy * wy + wz * wz
        r -= lrate
        r += im_j * (dx * force[j, 0] + dy * force[j, 1] + dz * force[j, 2])
        if j == 1:
            r -= dx * pod_acc[0] + dy * pod_acc[1] + dz * pod_acc[2]
        else:
            r -= im_p * (dx * force[j - 1, 0] + dy * force[j - 1, 1] + dz * force[j - 1, 2])
            tri[k, 0] = -im_p * couple
        if j < n:
            couple = (dx * dvec[j + 1, 0] + dy * dvec[j + 1, 1] + dz * dvec[j + 1, 2]) * inv_link
            tri[k, 2] = -im_j * couple
        sys_b[k, 0] = r
    _thomas_in_work(work, n, W_TRI_B)
    lddot = 0.0
    if reel_on:
        sens = work[W_REEL]
        for k in range(n):
            sys_b[k, 0] = -link
        _thomas_in_work(work, n, W_REEL)
        lddot = (tension_set - sys_b[0, 2] - damping * speed) / (sens[0, 0] - drum_mass * n)
        if (length >= length_full and speed <= 0.0 and lddot > 0.0) or (
                length <= length_min and speed >= 0.0 and lddot < 0.0):
            lddot = 0.0
        for k in range(n):
            sys_b[k, 2] += lddot * sens[k, 0]

    for k in range(3):
        acc_out[0, k] = pod_acc[k]
    t_in = sys_b[0, 2] * inv_link  # T_j / l, carried from row to row
    for j in range(1, n):
        t_out = sys_b[j, 2] * inv_link
        for k in range(3):
            acc_out[j, k] = inv_m * (force[j, k] - t_in * dvec[j, k] + t_out * dvec[j + 1, k])
        t_in = t_out
    for k in range(3):
        acc_out[n, k] = inv_md * (force[n, k] - t_in * dvec[n, k])
    return lddot


@kernel
def hose_project(pos, vel, link):
    """Project positions and velocities onto the link constraints, marching from the pod.

    x_j <- x_{j-1} + l d_j/|d_j|; v_j <- v_j - ((v_j - v_{j-1}).u_j) u_j, u_j the unit link.
    Row 0 (pod) is left as is. Units m, m/s.
    """
    hose_project_ext(pos, vel, link, 0.0)


@kernel
def hose_project_ext(pos, vel, link, ldot):
    """``hose_project`` for links of length l changing at ldot [m/s] (reel): the relative
    velocity along each link is set to ldot, v_j <- v_j - ((v_j - v_{j-1}).u_j - ldot) u_j."""
    n = pos.shape[0] - 1
    # node j-1's projected position and velocity are carried in locals to node j
    px, py, pz = pos[0, 0], pos[0, 1], pos[0, 2]
    qx, qy, qz = vel[0, 0], vel[0, 1], vel[0, 2]
    for j in range(1, n + 1):
        dx = pos[j, 0] - px
        dy = pos[j, 1] - py
        dz = pos[j, 2] - pz
        s = link / math.sqrt(dx * dx + dy * dy + dz * dz)
        px = px + s * dx
        py = py + s * dy
        pz = pz + s * dz
        pos[j, 0] = px
        pos[j, 1] = py
        pos[j, 2] = pz
        ux = s * dx / link
        uy = s * dy / link
        uz = s * dz / link
        vx, vy, vz = vel[j, 0], vel[j, 1], vel[j, 2]
        w = ((vx - qx) * ux + (vy - qy) * uy + (vz - qz) * uz) - ldot
        qx = vx - w * ux
        qy = vy - w * uy
        qz = vz - w * uz
        vel[j, 0] = qx
        vel[j, 1] = qy
        vel[j, 2] = qz


@kernel
def _pod_at(pod_pos, pod_vel, pod_acc, t, pos, vel):
    """Pod state at time t into a step: x = x0 + v t + a t^2 / 2, v = v0 + a t (rows 0)."""
    for k in range(3):
        pos[0, k] = pod_pos[k] + t * (pod_vel[k] + 0.5 * t * pod_acc[k])
        vel[0, k] = pod_vel[k] + t * pod_acc[k]


@kernel
def _tip_at(p0, v0, p1, v1, dt, tau, tip):
    """The probe tip at time tau into a step of dt, into tip[0] (position) and tip[1]
    (velocity): the cubic Hermite curve through its states (p0, v0) at the start and (p1, v1)
    at the end of the step, x = h00 p0 + h10 dt v0 + h01 p1 + h11 dt v1 (s = tau/dt;
    h00 = 2s^3 - 3s^2 + 1, h10 = s^3 - 2s^2 + s, h01 = -2s^3 + 3s^2, h11 = s^3 - s^2) and its
    derivative. It meets the tip's states at both ends of the step exactly."""
    s = tau / dt
    s2 = s * s
    s3 = s2 * s
    h00, h10, h01, h11 = 2 * s3 - 3 * s2 + 1.0, s3 - 2 * s2 + s, -2 * s3 + 3 * s2, s3 - s2
    d00, d10, d01, d11 = 6 * s2 - 6 * s, 3 * s2 - 4 * s + 1.0, -6 * s2 + 6 * s, 3 * s2 - 2 * s
    for k in range(3):
        tip[0, k] = h00 * p0[k] + h10 * dt * v0[k] + h01 * p1[k] + h11 * dt * v1[k]
        tip[1, k] = (d00 * p0[k] + d01 * p1[k]) / dt + d10 * v0[k] + d11 * v1[k]


@kernel
def hose_tensions(work, n):
    """The link tensions (N,) [N] of the last stage of ``hose_step`` (a view of the scratch)."""
    return work[W_TRI_B, 0:n, 2]


@kernel
def hose_step(pos, vel, pod_pos, pod_vel, pod_acc, wind_nodes, rho, ext_force, params, work,
              dt, n_sub):
    """Advance the hose in place by dt [s] with n_sub classical RK4 substeps + projection.

    The pod follows x0 + v t + a t^2/2 from pod_pos at the start of the step (constant
    velocity when pod_acc = 0); wind_nodes, rho and ext_force are held over the step.
    After each substep: ``hose_project``. Tensions of the last stage: ``hose_tensions``.
    """
    hose_step_ext(pos, vel, pod_pos, pod_vel, pod_acc, wind_nodes, rho, ext_force, params, work,
                  dt, n_sub, False, ext_force, 0.0, 0.0, 0.0, 0.0, 0.0, False, pod_pos, pod_vel,
                  pod_pos, pod_vel, work[W_REEL])


@kernel
def hose_step_ext(pos, vel, pod_pos, pod_vel, pod_acc, wind_nodes, rho, ext_force, params, work,
                  dt, n_sub, reel_on, reel_state, tension_set, damping, drum_mass, length_full,
                  length_min, coupled, tip_p0, tip_v0, tip_p1, tip_v1, tip):
    """``hose_step`` with a reel and a coupled drogue (``hose_accel_ext``).

    reel_on: reel_state = [L, v] (trailed length [m], take-up speed [m/s]) joins the RK4 state,
    dL/dt = -v, dv/dt = -N lddot (the drum closing each stage's tension solve); the links have
    l = L / N. Without the reel the links keep the record's length. coupled: the drogue is
    latched on the probe tip, which moves from (tip_p0, tip_v0) at the start to (tip_p1,
    tip_v1) at the end of the step on a cubic Hermite curve (``_tip_at``; tip (>= 2, 3) is
    scratch), evaluated at each RK4 stage. Projection after each substep: ``hose_project_ext``
    (a stop reached within a substep is clamped there, the speed toward it zeroed). With
    reel_on and coupled False this is ``hose_step`` exactly.
    """
    n = pos.shape[0] - 1
    h = dt / n_sub
    xs = work[W_XS]
    vs = work[W_VS]
    sx = work[W_SX]
    sv = work[W_SV]
    acc = work[W_ACC]
    tip_pos = tip[0]
    tip_vel = tip[1]
    l_rec = params[0].link_length_m
    L0 = 0.0
    v0 = 0.0
    for i in range(n_sub):
        t0 = i * h
        if reel_on:
            L0, v0 = reel_state[0], reel_state[1]
        _pod_at(pod_pos, pod_vel, pod_acc, t0, pos, vel)
        if coupled:
            _tip_at(tip_p0, tip_v0, tip_p1, tip_v1, dt, t0, tip)
        lk = L0 / n if reel_on else l_rec
        a = _hose_accel_core(pos, vel, pod_acc, wind_nodes, rho, ext_force, params, work, acc, lk,
                             -v0 / n, reel_on, L0, v0, tension_set, damping, drum_mass, length_full,
                             length_min, coupled, tip_pos, tip_vel)
        sL = -v0  # RK4 slope sums of the reel state
        sV = -n * a
        Ls = L0 + 0.5 * h * sL
        Vs = v0 + 0.5 * h * sV
        for j in range(n + 1):
            for k in range(3):
                sx[j, k] = vel[j, k]
                sv[j, k] = acc[j, k]
                xs[j, k] = pos[j, k] + 0.5 * h * vel[j, k]
                vs[j, k] = vel[j, k] + 0.5 * h * acc[j, k]
        for stage in range(1, 4):
            c = 0.5 * h if stage < 3 else h
            tc = t0 + c
            _pod_at(pod_pos, pod_vel, pod_acc, tc, xs, vs)
            if coupled:
                _tip_at(tip_p0, tip_v0, tip_p1, tip_v1, dt, tc, tip)
            lk = Ls / n if reel_on else l_rec
            a = _hose_accel_core(xs, vs, pod_acc, wind_nodes, rho, ext_force, params, work, acc,
                                 lk, -Vs / n, reel_on, Ls, Vs, tension_set, damping, drum_mass,
                                 length_full, length_min, coupled, tip_pos, tip_vel)
            wgt = 2.0 if stage < 3 else 1.0
            cn = 0.5 * h if stage == 1 else h
            sL += wgt * (-Vs)
            sV += wgt * (-n * a)
            if stage < 3:
                Ls = L0 + cn * (-Vs)
                Vs = v0 + cn * (-n * a)
            for j in range(n + 1):
                for k in range(3):
                    sx[j, k] += wgt * vs[j, k]
                    sv[j, k] += wgt * acc[j, k]
                    if stage < 3:
                        xs[j, k] = pos[j, k] + cn * vs[j, k]
                        vs[j, k] = vel[j, k] + cn * acc[j, k]
        for j in range(1, n + 1):
            for k in range(3):
                pos[j, k] += h / 6.0 * sx[j, k]
                vel[j, k] += h / 6.0 * sv[j, k]
        _pod_at(pod_pos, pod_vel, pod_acc, t0 + h, pos, vel)
        if reel_on:
            L1 = L0 + h / 6.0 * sL
            V1 = v0 + h / 6.0 * sV
            if L1 >= length_full:
                L1 = length_full
                V1 = max(V1, 0.0)
            elif L1 <= length_min:
                L1 = length_min
                V1 = min(V1, 0.0)
            reel_state[0], reel_state[1] = L1, V1
            hose_project_ext(pos, vel, L1 / n, -V1 / n)
        else:
            hose_project_ext(pos, vel, l_rec, 0.0)


# ---- statics (Python; may allocate) --------------------------------------------------------
RK4_IMAGINARY_LIMIT = 2.0 * math.sqrt(2.0)  # classical RK4 is stable on the imaginary axis to |omega h| = 2 sqrt 2


def fastest_wave_rad_s(spec: HoseSpec, tension_N: float, link_m: float | None = None) -> float:
    """Angular frequency [rad/s] of the hose's fastest transverse mode at tension tension_N [N].

    Each interior node (mass m = mu l) is pulled back toward the line of its neighbours by the
    links' tension: m x_j'' = (T / l) (x_(j+1) - 2 x_j + x_(j-1)) for small transverse x, whose
    modes are omega_k = 2 sqrt(T / (m l)) sin(k pi / (2 N)) (the discrete string; e.g. Meirovitch,
    Fundamentals of Vibrations, the beaded string), so the fastest one is
    omega_max ~ 2 sqrt(T / (mu l^2)) = (2 / l) sqrt(T / mu): twice the wave speed sqrt(T / mu)
    over the link length. With the largest tension along the hose it bounds the fastest mode
    of the whole, drag-loaded hose (``tests/test_hose.py`` checks it against the eigenvalues of
    the linearised ``hose_accel``). An explicit RK4 substep h is stable only while
    omega_max h <= ``RK4_IMAGINARY_LIMIT``; link_m: the link length (default L / N; shorter
    while a reel has taken hose in).
    """
    link = spec.length_m / spec.n_links if link_m is None else link_m
    return 2.0 / link * math.sqrt(tension_N / spec.mass_per_length_kgpm)


def static_equilibrium(spec: HoseSpec, V_air: float, rho: float, g: float = G0,
                       wind=(0.0, 0.0, 0.0), return_tension: bool = False):
    """Steady shape of the hose behind a pod flying north at V_air [m/s] through still air.

    Marches from the free drogue end to the pod: link j's tension vector T_j u_j balances the
    loads outboard of it, T_j u_j = T_{j+1} u_{j+1} + F_j(u_j), with F_j = m_j g e_z + half the
    air force of links j and j+1 (+ drogue drag at node N); the implicit dependence on u_j is
    solved by fixed-point iteration. Returns node positions (N+1, 3) relative to the pod [m]
    (and link tensions (N,) [N] if return_tension).
    """
    n = spec.n_links
    p = hose_params(spec, g)[0]
    link = p["link_length_m"]
    vr = np.array([V_air, 0.0, 0.0]) - np.asarray(wind, dtype=float)
    args = (vr[0], vr[1], vr[2], rho, p["outer_radius_m"], link, p["cd_normal"], p["cf_tangential"])

    def air(u):
        return 0.5 * np.array(link_air_force(u[0], u[1], u[2], *args))

    drogue = -0.5 * rho * p["drogue_area_m2"] * p["drogue_cd"] * np.linalg.norm(vr) * vr
    carried = drogue + np.array([0.0, 0.0, p["drogue_node_mass_kg"] * g])  # T_{j+1} u_{j+1}+..
    units = np.zeros((n, 3))
    tensions = np.zeros(n)
    for j in range(n, 0, -1):
        u = carried / np.linalg.norm(carried)
        for _ in range(200):
            tvec = carried + air(u)
            u_new = tvec / np.linalg.norm(tvec)
            if np.max(np.abs(u_new - u)) < 1e-15:
                u = u_new
                break
            u = u_new
        else:
            raise RuntimeError(f"static_equilibrium: link {j} did not converge")
        tvec = carried + air(u)
        units[j - 1] = u
        tensions[j - 1] = np.linalg.norm(tvec)
        # load carried by link j-1: this link's tension, node j-1's weight, the other half of
        # link j's air force (link j-1's half is added by the iteration)
        carried = tvec + air(u) + np.array([0.0, 0.0, p["node_mass_kg"] * g])
    pos = np.zeros((n + 1, 3))
    pos[1:] = np.cumsum(link * units, axis=0)
    return (pos, tensions) if return_tension else pos


def pod_offset_for_drogue(spec: HoseSpec, V_air: float, rho: float, g: float,
                          drogue_rel_tanker) -> np.ndarray:
    """Pod position relative to the tanker [m] that puts the static drogue at drogue_rel_tanker.

    pod = drogue_wanted - (x_N - x_0)_static.
    """
    return np.asarray(drogue_rel_tanker, dtype=float) - static_equilibrium(spec, V_air, rho,
                                                                           g)[-1]
