"""The outcome of a docking run: one summary shared by ``aardock dock``, the Python API and
dock campaigns (``aardock campaign --mode dock``).

Outcome of the run (``docking_outcome(res)["outcome"]``)::

    captured   some attempt went through the coupling plane within the capture radius
    diverged   no capture, and the simulation left its envelope
    missed     no capture, at least one contact (a rim strike or a miss beyond the canopy)
    aborted    no contact at all, and an attempt broke away before the plane (the y-z error
               grew beyond docking.abort_radius_m)
    unfinished no contact and no breakaway: the run ended before an attempt started or while
               one was closing (a run too short for the procedure)

``outcome == "captured"`` exactly when some attempt's outcome is ``captured``; a run that
diverges after its capture is ``captured`` with ``diverged`` true. Each attempt's outcome is
one of captured, rim, missed (the plane crossed outside the canopy), aborted, unfinished
(the run ended during the closure). Times in s from the start of the run; distances in m; the
relative angle between the probe's axis and the drogue's forward axis at contact in degrees
(an edge value: inside, radians). Values that do not exist (no capture, no contact) are None.
"""

from __future__ import annotations

import json
import math

from .contact import OUT_ABORTED, OUT_CAPTURED, OUT_MISSED, OUT_RIM, OUTCOME_NAMES
from .spec import ATP56_MAX_CLOSURE_MPS, MAX_ATTEMPTS

RUN_OUTCOMES = ("captured", "missed", "aborted", "unfinished", "diverged")
ATTEMPT_KEYS = ("attempt", "outcome", "t_start_s", "t_contact_s", "miss_m", "miss_y_m", "miss_z_m",
                "closure_mps", "angle_deg", "yz_error_m")
_CONTACT = (OUT_CAPTURED, OUT_RIM, OUT_MISSED)


def _num(v) -> float | None:
    """A finite float, or None."""
    v = float(v)
    return v if math.isfinite(v) else None


def docking_scenario(scn, attempts: int | None = None, closure_mps: float | None = None,
                     option_attempts: str = "--attempts", option_closure: str = "--closure-mps"):
    """(scenario with the docking event on, how it came to be on).

    A scenario whose ``[docking]`` is off gets ``docking.enabled = true`` with the section's
    other values (its defaults unless the scenario sets them); attempts and closure_mps
    override ``docking.attempts`` and ``docking.closure_mps``. ValueError (one line, naming the
    option and the allowed range) for a value outside the section's bounds."""
    if attempts is not None and (isinstance(attempts, bool) or not isinstance(attempts, int)
                                 or not 1 <= attempts <= MAX_ATTEMPTS):
        raise ValueError(f"{option_attempts} {attempts!r}: give an integer number of attempts in 1..{MAX_ATTEMPTS}")
    if closure_mps is not None and not (isinstance(closure_mps, (int, float)) and math.isfinite(closure_mps)
                                        and 0.0 < closure_mps <= ATP56_MAX_CLOSURE_MPS):
        raise ValueError(f"{option_closure} {closure_mps!r}: give a closing speed in (0, {ATP56_MAX_CLOSURE_MPS:.3f}] "
                         "m/s (NATO ATP-56: at most 5 kt)")
    how = "by the scenario" if scn.docking.enabled else "by aardock dock (the scenario's [docking] is off)"
    upd = {"enabled": True}
    if attempts is not None:
        upd["attempts"] = int(attempts)
    if closure_mps is not None:
        upd["closure_mps"] = float(closure_mps)
    return scn.with_updates(docking=upd), how


def attempt_records(res) -> list[dict]:
    """The attempts a run started, in order, as plain records (module docstring)."""
    if res.dock_state is None or res.attempts is None:
        return []
    n = int(res.dock_state[0]["attempts_used"])
    out = []
    for i, a in enumerate(res.attempts[:n], 1):
        code = int(a["outcome"])
        contact = code in _CONTACT
        angle = _num(a["angle_rad"]) if contact else None
        out.append({"attempt": i, "outcome": OUTCOME_NAMES.get(code, "none"),
                    "t_start_s": _num(a["t_start"]), "t_contact_s": _num(a["t_contact"]),
                    "miss_m": _num(a["miss_m"]) if contact else None,
                    "miss_y_m": _num(a["miss_y_m"]) if contact else None,
                    "miss_z_m": _num(a["miss_z_m"]) if contact else None,
                    "closure_mps": _num(a["closure_mps"]) if contact else None,
                    "angle_deg": math.degrees(angle) if angle is not None else None,
                    "yz_error_m": _num(a["yz_error_m"])})
    return out


def docking_outcome(res) -> dict:
    """The docking summary of a run (a ``sim.RunResult`` of a scenario with ``[docking]`` on):
    outcome, the per-attempt records, time to capture, peak hose tension, largest hose slack
    after capture, the world, scenario, controller and seed (module docstring). Works on
    metrics-only runs (no log) as well: everything comes from the phase machine's state."""
    from ..io.results import world_of

    scn = res.setup.scenario
    if not scn.docking.enabled or res.dock_state is None:
        raise ValueError(f"scenario {scn.name}: the docking event is off ([docking] enabled = false): the run has "
                         "no docking outcome")
    d = res.dock_state[0]
    dp = res.setup.world.dock_params[0]
    att = attempt_records(res)
    codes = [int(a["outcome"]) for a in res.attempts[: len(att)]]
    first_capture = next((a["attempt"] for a in att if a["outcome"] == "captured"), None)
    if first_capture is not None:
        outcome = "captured"
    elif res.diverged:
        outcome = "diverged"
    elif any(c in (OUT_RIM, OUT_MISSED) for c in codes):
        outcome = "missed"
    elif any(c == OUT_ABORTED for c in codes):
        outcome = "aborted"
    else:
        outcome = "unfinished"
    captured = first_capture is not None
    t_cap = _num(d["t_capture"]) if captured else None
    t0 = att[0]["t_start_s"] if att else None
    misses = [a["miss_m"] for a in att if a["miss_m"] is not None]
    return {
        "scenario": scn.name, "controller": res.controller, "seed": int(scn.flows.seed), "world": world_of(scn),
        "outcome": outcome, "captured": captured,
        "attempts_used": len(att), "attempts_max": int(scn.docking.attempts),
        "capture_attempt": first_capture, "first_attempt_captured": first_capture == 1,
        "contacts": sum(c in _CONTACT for c in codes), "aborts": sum(c == OUT_ABORTED for c in codes),
        "attempts": att,
        "t_capture_s": t_cap,
        "time_to_capture_s": (t_cap - t0) if (t_cap is not None and t0 is not None) else None,
        "first_miss_m": misses[0] if misses else None,
        "peak_hose_tension_N": float(d["peak_tension_N"]),
        "max_hose_slack_m": float(d["max_slack_m"]) if captured else None,
        "max_hose_whip_m": float(d["max_whip_m"]) if captured else None,
        "closure_command_mps": float(scn.docking.closure_mps),
        "capture_radius_m": float(dp["capture_radius_m"]), "canopy_radius_m": float(dp["canopy_radius_m"]),
        "diverged": bool(res.diverged), "reason": res.reason,
        "end_time_s": float(res.end_time_s),
        # the hose pod relative to the tanker (NED) [m]: the hose figure's chord starts there
        "pod_offset_m": [float(v) for v in res.setup.world.pod_offset_ned],
    }


def outcome_json(outcome: dict) -> str:
    """Strict JSON of an outcome (None stays null; no NaN tokens)."""
    return json.dumps(outcome, allow_nan=False, default=float)


def store_outcome(path, outcome: dict) -> None:
    """Add the outcome to a written run file as its ``docking_json`` attribute."""
    import h5py

    with h5py.File(path, "r+") as f:
        f.attrs["docking_json"] = outcome_json(outcome)


def outcome_of_dataset(ds) -> dict:
    """The docking outcome stored in a run's Dataset (attribute ``docking_json``, written by
    ``aardock dock``)."""
    text = ds.attrs.get("docking_json")
    if not text:
        raise ValueError("this run holds no docking outcome (attribute docking_json; written by aardock dock)")
    return json.loads(text)


# ---- campaign rows ------------------------------------------------------------------------------


def outcome_columns(outcome: dict | None, attempts_max: int) -> dict:
    """The dock campaign's per-run columns of an outcome (None: a failed run, every value
    missing): captured, outcome, attempts used, first-attempt capture, capture attempt, time to
    capture, peak tension, max slack, and per attempt i = 1..attempts_max its outcome, radial
    miss and in-plane miss components, closing speed, angle and contact time."""
    o = outcome or {}

    def f(v):
        return float(v) if v is not None else math.nan

    row = {"outcome": o.get("outcome", ""), "captured": bool(o.get("captured", False)),
           "attempts_used": int(o.get("attempts_used", 0)),
           "first_attempt_captured": bool(o.get("first_attempt_captured", False)),
           "capture_attempt": int(o.get("capture_attempt") or 0),
           "time_to_capture_s": f(o.get("time_to_capture_s")), "t_capture_s": f(o.get("t_capture_s")),
           "peak_hose_tension_N": f(o.get("peak_hose_tension_N")),
           "max_hose_slack_m": f(o.get("max_hose_slack_m"))}
    att = o.get("attempts", [])
    for i in range(1, attempts_max + 1):
        a = att[i - 1] if i <= len(att) else {}
        row[f"attempt{i}_outcome"] = a.get("outcome", "")
        for key in ("miss_m", "miss_y_m", "miss_z_m", "closure_mps", "angle_deg", "t_contact_s"):
            row[f"attempt{i}_{key}"] = f(a.get(key))
    return row
