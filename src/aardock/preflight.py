"""What every command checks before it runs, beyond a scenario's own validation: the
controllers named, the hose's step (stable for the hose's fastest mode), and the flight
condition (the receiver must trim, level and at its pre-contact station). An edge module: it
uses the physics and the set-up (``sim.build``)."""

from __future__ import annotations

import math

from .io.scenario import Scenario, Timing


def check_controllers(controllers, option: str = "controllers") -> tuple[str, ...]:
    """The registered controller names of controllers (a comma-separated string or a sequence;
    empty entries and duplicates dropped, order kept); ValueError naming option when none is
    left or one is unknown."""
    from .control.registry import names

    allowed = ", ".join(names())
    if isinstance(controllers, str):
        controllers = controllers.split(",")
    items = []
    for c in controllers or ():
        if not isinstance(c, str):
            raise ValueError(f"{option}: controller names are text, got {c!r}; allowed: {allowed}")
        if c.strip():
            items.append(c.strip())
    if not items:
        raise ValueError(f"{option}: give at least one controller, e.g. bhosm,flc; allowed: {allowed}")
    for k in items:
        if k not in names():
            raise ValueError(f"{option}: unknown controller {k!r}; allowed: {allowed}")
    return tuple(dict.fromkeys(items))


# ASSUMPTION (margin): the check allows 90 % of RK4's stability limit, for the tension's rise over
# its static value in turbulence; the static hose of the shipped scenarios stays finite to
# about 0.9 of the limit and blows up above it (tests/test_preflight.py).
HOSE_STEP_MARGIN = 0.9


def check_hose_step(scn: Scenario) -> None:
    """Raise ValueError (one line) naming timing.dt_s, timing.hose_substeps and hose.n_links
    when the hose's explicit RK4 substep h = dt_s / hose_substeps is unstable for the hose's
    fastest mode, before any work starts (otherwise the settling blows up and the run stops
    with no setting named).

    The fastest mode: the transverse wave of ``hose.lumped.fastest_wave_rad_s`` at the largest
    link tension of the hose's static shape at the tanker's speed and density in the steady
    wind; with docking and a reel also at the reel's largest tension (T_set + c v_max) and its
    shortest links ((L - take-up) / N), and the latched coupling's spring-damper on the drogue
    node, |lambda| = w (zeta + sqrt(zeta^2 - 1)) (zeta >= 1) or w, w = sqrt(k_c / m_N); the
    message names which of them sets the limit. Allowed:
    |lambda| h <= ``HOSE_STEP_MARGIN`` x 2 sqrt 2 (classical RK4 on the imaginary axis)."""
    from .hose.lumped import RK4_IMAGINARY_LIMIT, fastest_wave_rad_s, hose_params, load_hose, static_equilibrium
    from .hose.reel import load_reel
    from .receiver.atmosphere import G0, density

    spec = load_hose(scn.hose.name, n_links=scn.hose.n_links)
    rho = float(density(-scn.tanker.altitude_m, 1 if scn.receiver.density_model == "exponential" else 0))
    _, tension = static_equilibrium(spec, scn.tanker.speed_mps, rho, G0, wind=scn.flows.steady_wind_ned_mps,
                                    return_tension=True)
    fastest = fastest_wave_rad_s(spec, float(tension.max()))
    why = "the trailed hose's fastest wave"
    dock = scn.docking
    if dock.enabled:
        if dock.reel != "none":
            # hose taken in: shorter links, at the reel's tension (T_set + c v_max at the most)
            reel = load_reel(dock.reel)
            short = (spec.length_m - reel.take_up_max_m) / spec.n_links
            reeled = fastest_wave_rad_s(spec, reel.tension_band()[1], short)
            if reeled > fastest:
                fastest, why = reeled, f"the wave of the hose reeled in by docking.reel {dock.reel!r}"
        p = hose_params(spec, G0)[0]
        k, c, m = p["coupling_stiffness_Npm"], p["coupling_damping_Nspm"], p["drogue_node_mass_kg"]
        if k > 0.0:
            w = math.sqrt(k / m)
            zeta = c / (2.0 * math.sqrt(k * m))
            coupled = w * (zeta + math.sqrt(zeta * zeta - 1.0)) if zeta >= 1.0 else w
            if coupled > fastest:
                fastest, why = coupled, "the latched coupling's spring-damper (docking)"
    t = scn.timing
    h_max = HOSE_STEP_MARGIN * RK4_IMAGINARY_LIMIT / fastest
    if t.dt_s / t.hose_substeps > h_max:
        need = math.ceil(t.dt_s / h_max - 1e-9)
        cap = Timing.model_fields["hose_substeps"].metadata
        most = next((m.le for m in cap if getattr(m, "le", None) is not None), need)
        if need <= most:
            fix = f"use hose_substeps >= {need}, a smaller dt_s or fewer n_links"
        else:
            fix = (f"hose_substeps cannot go above {most}: use dt_s <= {most * h_max:.4g} s with hose_substeps = "
                   f"{most}, or fewer n_links")
        raise ValueError(
            f"timing.dt_s = {t.dt_s} s over timing.hose_substeps = {t.hose_substeps} is too long a hose step for "
            f"hose.n_links = {spec.n_links}: {why} ({fastest:.0f} rad/s) needs dt_s / hose_substeps <= "
            f"{h_max:.4g} s to stay stable; {fix}")


def check_flight_condition(scn: Scenario, station: bool = True) -> None:
    """Raise ValueError (one line) naming tanker.altitude_m and tanker.speed_mps when the receiver
    cannot trim there: level flight in the steady wind, with the truth plant (``dispersion``)
    as a run trims it, at an angle of attack within controller.gains.alpha_max_deg; with
    station, also in the wind at its pre-contact station (the tanker's wake, whose strength
    grows with tanker.mass_kg and falls with speed and density), by the set-up a run makes,
    without the hose settling (a few tens of ms). First the hose step (``check_hose_step``).
    Used by ``scenario check`` and by every command before it runs."""
    from .receiver.aircraft import load_aircraft, scenario_truth_params
    from .receiver.trim import TrimError, trim_level

    check_hose_step(scn)

    where = (f"tanker.altitude_m = {scn.tanker.altitude_m} m and tanker.speed_mps = {scn.tanker.speed_mps} m/s")
    data = load_aircraft(scn.receiver.aircraft)
    try:
        trim = trim_level(scn.receiver.aircraft, scn.tanker.altitude_m, scn.tanker.speed_mps,
                          wind_ned_mps=scn.flows.steady_wind_ned_mps,
                          density_model=1 if scn.receiver.density_model == "exponential" else 0,
                          ac=scenario_truth_params(scn, data), ac_data=data)
    except TrimError as exc:
        raise ValueError(f"{where} are outside the receiver's envelope: no level trim exists there "
                         f"({str(exc).splitlines()[0]})") from None
    alpha_max = scn.controller.gains.alpha_max_deg
    if math.degrees(trim.alpha_rad) > alpha_max:
        # the cascade clamps its angle-of-attack command there: it cannot hold level flight
        raise ValueError(f"{where} are outside the receiver's envelope: it trims at alpha = "
                         f"{math.degrees(trim.alpha_rad):.2f} deg there, above controller.gains.alpha_max_deg = "
                         f"{alpha_max:g} deg (the angle-of-attack limit); fly faster or lower")
    if not station:
        return
    from .sim import build

    dt = scn.timing.dt_s
    light = scn.with_updates(hose={"settle_s": 0.0}, flows={"turbulence": "none"},
                             timing={"duration_s": 10 * dt, "track_start_s": 5 * dt, "metrics_start_s": 5 * dt})
    try:
        build(light)
    except TrimError as exc:
        mass = f", tanker.mass_kg = {scn.tanker.mass_kg} kg" if scn.tanker.mass_kg is not None else ""
        raise ValueError(f"{where}{mass}: the receiver cannot trim in the wind at its pre-contact station (the "
                         f"tanker's wake and flows.steady_wind_ned_mps) ({str(exc).splitlines()[0]})") from None
