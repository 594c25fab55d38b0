"""Monte-Carlo docking campaigns on Dask: seeds and dispersions, success rates, resumable tables.

Run k of a campaign draws everything random from ``numpy.random.SeedSequence([seed, k])``
alone (turbulence seed, dispersed values), so the table does not depend on the number of
workers or the order of completion. Runs are grouped in batches (``balanced_batches``); each
finished batch is written as one Parquet part under ``<out>/table/``, so an interrupted campaign
restarted with the same command skips the runs already there. Every run is a row with a
``status``: ``completed``, ``diverged`` (the simulation left its envelope: an outcome, a failed
docking) or ``failed`` (an exception in the run or its worker: not an outcome). Failed runs are
reported apart, left out of the success rate, and retried when the same command is run again. The
summary counts exactly the runs asked for (runs 0..N-1 of each controller) and says so when the
table holds more.

Everything is checked before the first run: the counts and the seed, the controllers, the
dispersions file (each range against the scenario's own bounds), the output folder (a writable
folder; one holding another campaign is refused unless ``force``), and an existing scheduler
(``--scheduler``: a plain socket must see a Dask handshake within the timeout before a Client is
made, itself under a hard deadline).

Dispersions file (``--dispersions FILE``): a TOML table ``[dispersions]`` (or the same keys at the
top level), every key optional; an unknown key or coefficient name is an error listing the
allowed ones. Ranges ``[low, high]`` are drawn uniformly; a percentage ``p`` draws a factor
uniformly in ``[1 - p/100, 1 + p/100]`` (0 <= p <= 50). Only the truth plant is dispersed: the
controller keeps its nominal model. ::

    [dispersions]
    turbulence_level = ["light", "moderate"]   # flows.turbulence, one of the list
    # turbulence_sigma_mps = [0.3, 1.2]        # flows.turbulence_sigma_mps (not with 2 levels)
    tanker_mass_kg = [70000.0, 120000.0]       # tanker.mass_kg
    receiver_mass_pct = 10                     # dispersion.mass_scale
    receiver_inertia_pct = 15                  # dispersion.inertia_scale (all four entries)
    aero_pct = 5                               # dispersion.aero_scale (every coefficient)
    sensor_position_noise_m = [0.0, 0.05]      # sensors.position_noise_m
    sensor_rate_noise_radps = [0.0, 0.002]     # sensors.rate_noise_radps

    # single coefficients (names from aircraft.AERO_NAMES), each its own factor in
    # dispersion.aero_coefficient_scale.<name>, on top of aero_pct's common one
    [dispersions.aero_coefficient_pct]
    cLa = 15                                   # lift-curve slope +-15 %
    cma = 20                                   # pitch stiffness +-20 %

A drawn value replaces the scenario's own value of that field (for ``aero_coefficient_pct``,
of that coefficient only: the scenario's factors on other coefficients are kept). Each
drawn value is a column of the table (``mass_scale``, ``aero_scale_cLa``, ...). The values of
run k are drawn in a fixed order (the keys above, coefficients in AERO_NAMES order), so adding
``aero_coefficient_pct`` to a file leaves the other values drawn for each run unchanged.

A level only picks MIL-F-8785C's intensity, which a sigma replaces: two or more levels (other
than "none") with a sigma, the scenario's or a dispersed one, are refused, since every run would
fly the same turbulence whatever level its table row names.
"""

from __future__ import annotations

import json
import logging
import math
import os
import re
import signal
import socket
import struct
import sys
import threading
import time
import uuid
from pathlib import Path

import numpy as np
import pandas as pd
from pydantic import BaseModel, ConfigDict, Field, StrictFloat, StrictStr, ValidationError, field_validator

from .io.paths import check_output_dir, inside, output_dir, safe_name
from .io.paths import write_text as _write_text
from .io.scenario import Scenario, load_scenario
from .io.strict import error_message
from .parallel import one_blas_thread
from .preflight import check_controllers, check_flight_condition
from .receiver.aircraft import AERO_NAMES

R0_DEFAULT = 0.3
_STRICT = ConfigDict(extra="forbid", frozen=True)
# bounds of a campaign's counts (a table of 10 million rows is ~2 GB of Parquet)
MAX_RUNS = 10_000_000
MAX_WORKERS = 512
MAX_BATCH = 100_000
MAX_SEED = 2**63 - 1
STATUSES = ("completed", "diverged", "failed")
_Range = tuple[StrictFloat, StrictFloat]


class Dispersions(BaseModel):
    """What a campaign may disperse (TOML table ``[dispersions]``); each key optional.

    Ranges are uniform [low, high]; percentages are +- uniform around the nominal. Only the
    truth plant is dispersed: the controller keeps its nominal model.
    """

    model_config = _STRICT
    turbulence_level: list[StrictStr] | None = None          # drawn uniformly from the list
    turbulence_sigma_mps: _Range | None = None
    tanker_mass_kg: _Range | None = None
    receiver_mass_pct: StrictFloat | None = Field(None, ge=0, le=50, allow_inf_nan=False)
    receiver_inertia_pct: StrictFloat | None = Field(None, ge=0, le=50, allow_inf_nan=False)
    aero_pct: StrictFloat | None = Field(None, ge=0, le=50, allow_inf_nan=False)
    sensor_position_noise_m: _Range | None = None
    sensor_rate_noise_radps: _Range | None = None
    # per coefficient (aircraft.AERO_NAMES): +- percent on dispersion.aero_coefficient_scale.<name>
    aero_coefficient_pct: dict[str, StrictFloat] | None = None

    @field_validator("turbulence_level")
    @classmethod
    def _levels(cls, v):
        if v is not None and not v:
            raise ValueError("give at least one level, e.g. [\"light\", \"moderate\"] (or leave the key out)")
        return v

    @field_validator("turbulence_sigma_mps", "tanker_mass_kg", "sensor_position_noise_m",
                     "sensor_rate_noise_radps")
    @classmethod
    def _range(cls, v):
        if v is not None and not (math.isfinite(v[0]) and math.isfinite(v[1]) and v[0] <= v[1]):
            raise ValueError(f"a range must be two finite numbers [low, high] with low <= high, got {list(v)}")
        return v

    @field_validator("aero_coefficient_pct")
    @classmethod
    def _coefficients(cls, v):
        for name, pct in (v or {}).items():
            if name not in AERO_NAMES:
                raise ValueError(f"unknown aerodynamic coefficient {name!r}; allowed: {', '.join(AERO_NAMES)}")
            if not (math.isfinite(pct) and 0.0 <= pct <= 50.0):
                raise ValueError(f"{name} = {pct!r}: a percentage must be in [0, 50]")
        return v


def load_dispersions(path: str | Path | None) -> Dispersions:
    """Validated dispersions from a TOML file (unknown keys are errors naming the key; a missing,
    unreadable or non-TOML file is a one-line error naming it)."""
    import tomllib

    if path is None:
        return Dispersions()
    p = Path(path)
    if not p.is_file():
        raise ValueError(f"dispersions file {path} does not exist" if not p.exists() else
                         f"dispersions file {path} is not a file")
    try:
        raw = tomllib.loads(p.read_text(encoding="utf-8"))
    except (tomllib.TOMLDecodeError, UnicodeDecodeError) as exc:
        raise ValueError(f"dispersions file {path} is not valid TOML: {str(exc).splitlines()[0]}") from None
    except OSError as exc:
        raise ValueError(f"dispersions file {path} cannot be read: {exc.strerror or exc}") from None
    raw = raw.get("dispersions", raw)
    if not isinstance(raw, dict):
        raise ValueError(f"dispersions file {path}: [dispersions] must be a table")
    try:
        return Dispersions.model_validate(raw)
    except ValidationError as exc:
        msgs = []
        for e in exc.errors():
            loc = ".".join(map(str, e["loc"]))
            msg = error_message(Dispersions, e)
            msgs.append(f"  {loc}: {'unknown dispersion key' if e['type'] == 'extra_forbidden' else msg}"
                        + (f"; allowed: {', '.join(Dispersions.model_fields)}"
                           if e["type"] == "extra_forbidden" else ""))
        raise ValueError(f"dispersions file {path} is invalid:\n" + "\n".join(msgs)) from None


_RANGE_FIELDS = {
    "turbulence_sigma_mps": ("flows", "turbulence_sigma_mps"),
    "tanker_mass_kg": ("tanker", "mass_kg"),
    "sensor_position_noise_m": ("sensors", "position_noise_m"),
    "sensor_rate_noise_radps": ("sensors", "rate_noise_radps"),
}


def check_dispersions(base: Scenario, disp: Dispersions, label: str = "dispersions") -> None:
    """ValueError (naming the dispersion key) unless every value the dispersions can draw gives a
    valid scenario: both ends of each range, every turbulence level, the extreme factors; and
    unless each dispersion changes the runs (turbulence levels under a fixed sigma do not)."""

    def probe(key, value, **updates):
        try:
            base.with_updates(**updates)
        except ValueError as exc:
            detail = "; ".join(ln.strip() for ln in str(exc).splitlines()[1:]) or str(exc)
            raise ValueError(f"{label}: {key} can draw {value!r}, which the scenario refuses ({detail})") from None

    for key, (section, field) in _RANGE_FIELDS.items():
        r = getattr(disp, key)
        for v in r or ():
            probe(key, v, **{section: {field: v}})
    for lvl in disp.turbulence_level or ():
        probe("turbulence_level", lvl, flows={"turbulence": lvl})
    levels = {lvl for lvl in disp.turbulence_level or () if lvl != "none"}
    fixed = base.flows.turbulence_sigma_mps
    if len(levels) > 1 and (fixed is not None or disp.turbulence_sigma_mps):
        # a level only picks MIL-F-8785C's intensity, which a given sigma replaces (flows.dryden)
        by = (f"the scenario sets flows.turbulence_sigma_mps = {fixed} m/s" if fixed is not None
              else "turbulence_sigma_mps is dispersed too")
        raise ValueError(f"{label}: turbulence_level draws among {', '.join(sorted(levels))}, but {by}, which fixes "
                         "the turbulence's intensity whatever the level: disperse turbulence_sigma_mps alone, or "
                         "fly a scenario without it (reset = [\"flows.turbulence_sigma_mps\"])")
    for key, field in (("receiver_mass_pct", "mass_scale"), ("receiver_inertia_pct", "inertia_scale"),
                       ("aero_pct", "aero_scale")):
        pct = getattr(disp, key)
        for f in ((1 - pct / 100, 1 + pct / 100) if pct else ()):
            probe(key, f"factor {f:g}", dispersion={field: f})
    _check_trim_corners(base, disp, label)


def _check_trim_corners(base: Scenario, disp: Dispersions, label: str) -> None:
    """The receiver must trim (level and at its station) at every corner of the dispersions that
    move the trim: receiver mass, aerodynamics (common and per coefficient, all low or all high)
    and tanker mass (its wake). A run drawn inside them then trims as well, in practice."""
    import itertools

    def ends(pct):
        return (1 - pct / 100, 1 + pct / 100) if pct else (None,)

    coef = disp.aero_coefficient_pct or {}
    corners = itertools.product(ends(disp.receiver_mass_pct), ends(disp.aero_pct),
                                tuple(disp.tanker_mass_kg or (None,)), ((-1, 1) if coef else (0,)))
    for mass, aero, tanker, side in corners:
        if mass is None and aero is None and tanker is None and not side:
            continue
        d, what = {}, []
        if mass is not None:
            d["mass_scale"] = mass
            what.append(f"receiver mass x{mass:g}")
        if aero is not None:
            d["aero_scale"] = aero
            what.append(f"aerodynamics x{aero:g}")
        if side:
            scale = dict(base.dispersion.aero_coefficient_scale)
            for name, pct in coef.items():
                scale[name] = scale.get(name, 1.0) * (1 + side * pct / 100)
            d["aero_coefficient_scale"] = scale
            what.append(f"coefficients all {'high' if side > 0 else 'low'}")
        updates = {"dispersion": d} if d else {}
        if tanker is not None:
            updates["tanker"] = {"mass_kg": tanker}
            what.append(f"tanker mass {tanker:g} kg")
        try:
            check_flight_condition(base.with_updates(**updates))
        except ValueError as exc:
            raise ValueError(f"{label}: at the corner {', '.join(what)} the receiver cannot trim: narrow the "
                             f"dispersions ({str(exc).splitlines()[0]})") from None


def draw_run(base: Scenario, disp: Dispersions, campaign_seed: int, k: int) -> tuple[Scenario, dict]:
    """Scenario of run k and the values drawn for it, from SeedSequence([seed, k]) alone."""
    rng = np.random.default_rng(np.random.SeedSequence([campaign_seed, k]))
    drawn = {"turbulence_seed": int(rng.integers(0, 2**31 - 1))}
    flows = {"seed": drawn["turbulence_seed"]}
    updates: dict = {}
    if disp.turbulence_level:
        lvl = disp.turbulence_level[int(rng.integers(len(disp.turbulence_level)))]
        flows["turbulence"] = drawn["turbulence_level"] = lvl
    if disp.turbulence_sigma_mps:
        flows["turbulence_sigma_mps"] = drawn["turbulence_sigma_mps"] = float(
            rng.uniform(*disp.turbulence_sigma_mps))
    updates["flows"] = flows
    if disp.tanker_mass_kg:
        updates["tanker"] = {"mass_kg": float(rng.uniform(*disp.tanker_mass_kg))}
        drawn["tanker_mass_kg"] = updates["tanker"]["mass_kg"]
    d = {}
    for key, field in (("receiver_mass_pct", "mass_scale"), ("receiver_inertia_pct", "inertia_scale"),
                       ("aero_pct", "aero_scale")):
        pct = getattr(disp, key)
        if pct:
            d[field] = drawn[field] = float(1.0 + rng.uniform(-pct, pct) / 100.0)
    if d:
        updates["dispersion"] = d
    s = {}
    if disp.sensor_position_noise_m:
        s["position_noise_m"] = drawn["position_noise_m"] = float(
            rng.uniform(*disp.sensor_position_noise_m))
    if disp.sensor_rate_noise_radps:
        s["rate_noise_radps"] = drawn["rate_noise_radps"] = float(
            rng.uniform(*disp.sensor_rate_noise_radps))
    if s:
        updates["sensors"] = s
    # drawn last, so that adding coefficients leaves every value above unchanged for run k
    coef = {}
    for name in AERO_NAMES:
        pct = (disp.aero_coefficient_pct or {}).get(name)
        if pct:
            coef[name] = drawn[f"aero_scale_{name}"] = float(1.0 + rng.uniform(-pct, pct) / 100.0)
    if coef:
        updates.setdefault("dispersion", {})["aero_coefficient_scale"] = coef
    return base.with_updates(**updates), drawn


CONTROLLER_SLOT = "{controller}"


def controller_scenarios(base: Scenario, controllers, controller_from: str | Path | None) -> dict[str, Scenario]:
    """The scenario each controller flies: ``base`` itself, or with ``controller_from`` (a scenario
    name or .toml path in which ``{controller}`` stands for the controller's name, e.g.
    ``case2-moderate-real-{controller}-tuned``) base's [controller] table with that scenario's
    (its base chain resolved) merged over it, as docs/REPRODUCTION.md section 9 flies each tuned
    set in every scenario of its world: the named table wins over base's own [controller] keys.
    Each named scenario must name that controller (``controller.kind``, as a tuned file does), and
    all the flown scenarios must be of one world (aardock.io.results.world_of: a realistic
    [controller], its rate or delay, makes a paper-world base realistic). One-line ValueError
    naming --controller-from."""
    from .io.results import world_of

    if controller_from is None:
        return {k: base for k in controllers}
    pattern = str(controller_from) if isinstance(controller_from, Path) else controller_from
    example = f"e.g. case2-moderate-real-{CONTROLLER_SLOT}-tuned"
    if not isinstance(pattern, str) or not pattern.strip():
        raise ValueError(f"--controller-from {pattern!r}: give a scenario name or .toml path, with "
                         f"{CONTROLLER_SLOT} for the controller's name, {example}")
    if CONTROLLER_SLOT not in pattern and len(controllers) > 1:
        stray = " (did you mean {controller}?)" if re.search(r"\{[^}]*\}", pattern) else ""
        raise ValueError(f"--controller-from {pattern!r} has no {CONTROLLER_SLOT}{stray}: with several controllers "
                         f"each needs its own, {example}")
    out = {}
    for kind in controllers:
        ref = pattern.replace(CONTROLLER_SLOT, kind)
        try:
            other = load_scenario(ref)
        except ValueError as exc:
            raise ValueError(f"--controller-from {pattern!r} for {kind}: {exc}") from None
        if other.controller.kind != kind:
            raise ValueError(f"--controller-from {pattern!r}: {ref} holds gains for {other.controller.kind}, "
                             f"not {kind} (its controller.kind)")
        section = other.model_dump(exclude_unset=True).get("controller", {})
        try:
            out[kind] = base.with_updates(controller=section)
        except ValueError as exc:
            why = " ".join(str(exc).split())  # one line
            raise ValueError(f"--controller-from {pattern!r}: the [controller] of {ref} cannot fly in {base.name}: "
                             f"{why}") from None
    worlds = {k: world_of(s) for k, s in out.items()}
    if len(set(worlds.values())) > 1:
        raise ValueError(f"--controller-from {pattern!r}: the controllers would fly in different worlds ("
                         + ", ".join(f"{k}: {w}" for k, w in worlds.items()) + "); one campaign is one world")
    return out


def _row(k, kind, drawn, metrics, status: str | None = None):
    """One table row; status is completed | diverged | failed (failed: an exception, not an outcome)."""
    row = {"run_id": k, "controller": kind, **drawn}
    for key in ("R_max_m", "time_outside_R0_s", "itae_y", "itae_z", "itae_vk", "max_abs_ey_m",
                "max_abs_ez_m", "rms_aileron", "rms_elevator", "rms_rudder", "rms_throttle",
                "tv_aileron", "tv_elevator", "tv_rudder", "tv_throttle", "aileron_pp_deg",
                "elevator_pp_deg", "rudder_pp_deg", "max_aileron_rate_dps", "max_elevator_rate_dps",
                "max_rudder_rate_dps", "rms_aileron_rate_dps", "rms_elevator_rate_dps", "rms_rudder_rate_dps",
                "divergence_time_s"):
        v = metrics.get(key, math.nan)
        row[key] = float(v) if v is not None else math.nan
    row["diverged"] = bool(metrics.get("diverged", False)) and status != "failed"
    row["status"] = status or ("diverged" if row["diverged"] else "completed")
    row["reason"] = str(metrics.get("reason", ""))[:2000]
    return row


def _failed_row(k, kind, drawn, what: str, exc: BaseException):
    text = str(exc).strip().splitlines()
    return _row(k, kind, drawn, {"reason": f"{what} failed: {type(exc).__name__}: {text[0] if text else ''}"},
                status="failed")


def run_batch(base_json: str, disp_json: str, campaign_seed: int, jobs: list[tuple[int, str]],
              hose_state=None, mode: str = "track", by_controller: dict[str, str] | None = None) -> list[dict]:
    """Run a batch of (run_id, controller) jobs in one worker and return their rows; a run that
    raises is a row with status ``failed`` and the exception as its reason. In a dock campaign
    (``mode = "dock"``) each row also holds the run's docking outcome columns
    (:data:`DOCK_MODE_DOC`); a failed run's are empty. by_controller: the scenario (JSON) a
    controller flies instead of the base (``controller_scenarios``)."""
    from .io.results import metrics_of
    from .sim import build, simulate

    base = Scenario.model_validate_json(base_json)
    own = {k: Scenario.model_validate_json(j) for k, j in (by_controller or {}).items()}
    disp = Dispersions.model_validate_json(disp_json)
    dock = mode == "dock"
    if dock:
        from .docking.outcome import docking_outcome
    rows = []
    for k, kind in jobs:
        drawn = {}
        try:
            scn, drawn = draw_run(own.get(kind, base), disp, campaign_seed, k)
            setup = build(scn, hose_state=hose_state)
            res = simulate(scn, kind, setup=setup, log=False)  # metrics accumulated in the loop, no log
            row = _row(k, kind, drawn, metrics_of(res))
            rows.append({**row, **_dock_columns(docking_outcome(res), base)} if dock else row)
        except Exception as exc:  # noqa: BLE001 - a failed run is a row with its reason
            row = _failed_row(k, kind, drawn, "run", exc)
            rows.append({**row, **_dock_columns(None, base)} if dock else row)
    return rows


METRIC_COLUMNS = ("R_max_m", "time_outside_R0_s", "itae_y", "itae_z", "itae_vk")


def rerun_with_logs(out_dir: str | Path, run_ids=None, worst: int | None = 10, controllers=None,
                    force: bool = False) -> list[dict]:
    """Re-run chosen runs of a finished campaign with full logs, into ``<out_dir>/logs/``.

    run_ids: [(controller, run_id), ...]; or the ``worst`` runs of each controller by R_max
    (completed and diverged runs). Each rerun draws the same scenario (campaign seed, run id; in a
    --controller-from campaign the controller's own, from CONTROLLER_FROM) with the same settled
    hose and, as the workers ran it, one BLAS thread, so its metrics must equal the table's
    bitwise; every returned entry says whether they do (``identical``) and where the netCDF file
    is.
    """
    from .io.paths import output_dir

    out_dir = Path(out_dir)
    mpath = out_dir / "campaign.json"
    if not mpath.is_file():
        raise ValueError(f"{out_dir} holds no campaign (no campaign.json)")
    manifest = json.loads(mpath.read_text())
    base = Scenario.model_validate(manifest["scenario"])
    cpath = out_dir / CONTROLLER_FROM
    own = ({k: Scenario.model_validate(s) for k, s in json.loads(cpath.read_text()).items()}
           if manifest.get("controller_from") and cpath.is_file() else {})
    disp = Dispersions.model_validate(manifest["dispersions"])
    seed = int(manifest["seed"])
    df = read_table(out_dir)
    if not len(df):
        raise ValueError(f"{out_dir} holds no finished runs")
    if run_ids is None:
        if worst is None or worst < 1:
            raise ValueError(f"worst = {worst!r} must be an integer >= 1")
        done = df[df["status"] != "failed"]
        ctrl = controllers or sorted(done["controller"].unique())
        run_ids = []
        for k in ctrl:
            sub = done[done["controller"] == k].sort_values(["R_max_m", "run_id"], ascending=[False, True])
            run_ids += [(k, int(r)) for r in sub["run_id"].head(worst)]
    from .io.paths import refuse_existing
    from .io.results import result_path

    logs = output_dir(out_dir / "logs", "logs folder")
    drawn = []
    for kind, k in run_ids:
        if not len(df[(df["controller"] == kind) & (df["run_id"] == k)]):
            raise ValueError(f"run {k} of controller {kind!r} is not in the table of {out_dir}")
        scn, _ = draw_run(own.get(kind, base), disp, seed, k)
        drawn.append((kind, k, scn.with_updates(name=f"{base.name}-run{k}")))
    # every log this call would write, before any rerun (the option the command line knows)
    refuse_existing([result_path(logs, s.name, kind, s.flows.seed) for kind, _, s in drawn], force)
    out = []
    # as the campaign ran them (one BLAS thread): a Riccati solve (LQR) rounds otherwise
    with one_blas_thread():
        hose_state = settled_hose(base)
        for kind, k, scn in drawn:
            out.append(_rerun_one(df, scn, hose_state, logs, kind, k, force))
    return out


def _rerun_one(df, scn, hose_state, logs, kind, k, force) -> dict:
    """One rerun of rerun_with_logs: the run flown again, its log written, its metrics checked."""
    from .io.results import metrics_of, write_result
    from .sim import build, simulate

    row = df[(df["controller"] == kind) & (df["run_id"] == k)]
    res = simulate(scn, kind, setup=build(scn, hose_state=hose_state))
    m = metrics_of(res)
    same = all((float(m[c]) == float(row[c].iloc[0])) or (math.isnan(float(m[c])) and
               math.isnan(float(row[c].iloc[0]))) for c in METRIC_COLUMNS)
    path = write_result(res, logs, m, overwrite=force)
    return {"controller": kind, "run_id": k, "R_max_m": float(m["R_max_m"]), "identical": same,
            "path": str(path)}


def settled_hose(scn: Scenario):
    """The nominal settled hose (relative to the tanker) to share between the runs of a campaign."""
    from .sim import build

    s = build(scn)
    return (s.hose_pos - s.world.tanker0_ned, s.hose_vel.copy(), s.world.pod_offset_ned.copy())


def wilson_interval(successes: int, n: int, z: float = 1.959963984540054) -> tuple[float, float]:
    """Wilson score interval of a binomial proportion (95 % by default)."""
    if n <= 0:
        return (math.nan, math.nan)
    p = successes / n
    den = 1.0 + z * z / n
    centre = (p + z * z / (2 * n)) / den
    half = z * math.sqrt(p * (1 - p) / n + z * z / (4 * n * n)) / den
    # at p = 0 (p = 1) the lower (upper) bound is exactly 0 (1); its round-off (1.7e-18 at
    # 0 of 200) would put a rate of 0 outside the interval that should hold it
    lo = 0.0 if successes == 0 else max(0.0, centre - half)
    hi = 1.0 if successes == n else min(1.0, centre + half)
    return (lo, hi)


def _with_status(df: pd.DataFrame) -> pd.DataFrame:
    """Tables written before the status column: failed runs were rows marked diverged whose
    reason starts with 'run failed:' or 'worker failed:'."""
    if "status" in df.columns:
        return df
    failed = df["reason"].astype(str).str.startswith(("run failed:", "worker failed:"))
    div = df["diverged"].astype(bool) & ~failed
    df = df.assign(diverged=div, status=np.where(failed, "failed", np.where(div, "diverged", "completed")))
    return df


def read_table(out_dir: str | Path) -> pd.DataFrame:
    """All rows written so far, one per (controller, run_id), sorted by (controller, run_id). A run
    that failed and was retried is the retry's row: a row that did not fail wins over a failed
    one (the first written of those), and of failed rows only the latest is kept."""
    folder = Path(out_dir) / "table"
    parts = sorted(folder.glob("part-*.parquet"), key=lambda p: (p.stat().st_mtime_ns, p.name)) \
        if folder.is_dir() else []
    if not parts:
        return pd.DataFrame()
    df = pd.concat([_with_status(pd.read_parquet(p)).assign(_part=i) for i, p in enumerate(parts)],
                   ignore_index=True)
    failed = (df["status"] == "failed").to_numpy()
    df = df.assign(_failed=failed, _rank=np.where(failed, -df["_part"], df["_part"]))
    df = df.sort_values(["_failed", "_rank"], kind="stable")
    df = df.drop_duplicates(subset=["controller", "run_id"], keep="first").drop(columns=["_failed", "_rank", "_part"])
    return df.sort_values(["controller", "run_id"]).reset_index(drop=True)


def _write_part(out_dir: Path, rows: list[dict]) -> None:
    folder = out_dir / "table"
    folder.mkdir(parents=True, exist_ok=True)
    first = rows[0]
    # unique: a retry of failed runs never replaces a part that holds other runs
    name = (f"part-{safe_name(first['controller'], 'controller')}-{first['run_id']:07d}-{len(rows):04d}-"
            f"{uuid.uuid4().hex[:8]}.parquet")
    path = inside(out_dir, Path("table") / name)
    tmp = path.with_name(name + ".tmp")
    pd.DataFrame(rows).to_parquet(tmp, index=False)
    os.replace(tmp, path)


def select_runs(df: pd.DataFrame, runs: int | None, controllers=None) -> tuple[pd.DataFrame, str | None]:
    """(rows of runs 0..runs-1 of the controllers, a note on the other rows of the table or None)."""
    if not len(df):
        return df, None
    keep = np.ones(len(df), dtype=bool)
    if runs is not None:
        keep &= (df["run_id"] < runs).to_numpy()
    if controllers:
        keep &= df["controller"].isin(list(controllers)).to_numpy()
    other = df[~keep]
    if not len(other):
        return df[keep], None
    ctrl = ", ".join(sorted(set(other["controller"])))
    lo, hi = int(other["run_id"].min()), int(other["run_id"].max())
    return df[keep], f"{len(other)} more row(s) (controllers {ctrl}; run ids {lo}-{hi})"


def summarize(df: pd.DataFrame, R0: float = R0_DEFAULT, runs: int | None = None, controllers=None) -> dict:
    """Per controller: runs, success rate (R <= R0 over the whole window, not diverged) over the
    runs that did not fail, with a Wilson 95 % interval; R_max median and 95th percentile;
    divergences, failures (exceptions, not outcomes) and runs not done yet, apart.

    runs, controllers: count exactly runs 0..runs-1 of these controllers (rows beyond are left out;
    :func:`select_runs` says which)."""
    sel, _ = select_runs(df, runs, controllers) if len(df) else (df, None)
    kinds = list(controllers) if controllers else (sorted(set(sel["controller"])) if len(sel) else [])
    out = {}
    for kind in kinds:
        g = sel[sel["controller"] == kind] if len(sel) else sel
        status = g["status"] if len(g) else pd.Series([], dtype=str)
        failed = status == "failed"
        ev = g[~failed.to_numpy()] if len(g) else g
        n = int(len(ev))
        ok = ((ev["status"] == "completed") & (ev["R_max_m"] <= R0)) if n else pd.Series([], dtype=bool)
        s = int(ok.sum())
        lo, hi = wilson_interval(s, n)
        r = ev["R_max_m"].replace([np.inf], np.nan) if n else pd.Series([], dtype=float)
        asked = runs if runs is not None else int(len(g))
        out[kind] = {"runs": asked, "evaluated": n, "successes": s, "success_rate": s / n if n else math.nan,
                     "wilson95": [lo, hi],
                     "R_max_median_m": float(np.nanmedian(r)) if r.notna().any() else math.nan,
                     "R_max_p95_m": float(np.nanpercentile(r, 95)) if r.notna().any() else math.nan,
                     "diverged": int((ev["status"] == "diverged").sum()) if n else 0,
                     "failed": int(failed.sum()), "missing": max(0, asked - int(len(g)))}
    return out


def cdf_figure(df: pd.DataFrame, path: Path, R0: float = R0_DEFAULT) -> Path:
    """The CDF of R_max per controller (failed runs left out; a diverged run without a finite
    R_max drawn at 1e3 m) as a PNG, written under a temporary name and renamed into place."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    from .analysis.plots import COLORS

    fig, ax = plt.subplots(figsize=(6.5, 4.2))
    if len(df):
        df = df[df["status"] != "failed"]
    for kind, g in (df.groupby("controller", sort=True) if len(df) else ()):
        r = np.sort(g["R_max_m"].replace([np.inf], np.nan).fillna(1e3).to_numpy())
        ax.step(r, np.arange(1, r.size + 1) / r.size, where="post", label=f"{kind} (n={r.size})",
                color=COLORS.get(kind))
    ax.axvline(R0, color="k", ls="--", label=f"R0 = {R0} m")
    ax.set_xscale("log")
    ax.set_xlabel("R_max over the tracking window (m)")
    ax.set_ylabel("fraction of runs (1)")
    ax.grid(alpha=0.3)
    ax.legend()
    from .analysis.plots import save_figure

    return save_figure(fig, path)


# ---- an existing scheduler: address, handshake pre-check, hard deadline --------------------------

_ADDR = re.compile(r"(?:\[(?P<v6>[0-9A-Fa-f:.]+)\]|(?P<host>[A-Za-z0-9_][A-Za-z0-9._-]*))(?::(?P<port>\d{1,5}))?")
DEFAULT_SCHEDULER_PORT = 8786


def parse_scheduler_address(address: str) -> tuple[str, str, int]:
    """(scheme, host, port) of ``tcp://HOST:PORT`` (or ``tls://``, or ``HOST:PORT``; the port
    defaults to Dask's 8786); ValueError naming --scheduler when malformed."""
    s = str(address).strip()
    bad = f"--scheduler {address!r} is not a Dask scheduler address: give tcp://HOST:PORT, e.g. tcp://10.0.0.5:8786"
    if not s or any(c.isspace() or not c.isprintable() for c in s):
        raise ValueError(bad)
    m = re.fullmatch(r"(?P<scheme>[A-Za-z][A-Za-z0-9+.-]*)://(?P<rest>.*)", s)
    scheme, rest = (m["scheme"].lower(), m["rest"]) if m else ("tcp", s)
    if scheme not in ("tcp", "tls"):
        raise ValueError(f"--scheduler {address}: protocol {scheme}:// is not supported: give tcp://HOST:PORT "
                         "(or tls://HOST:PORT)")
    a = _ADDR.fullmatch(rest)
    if not a:
        raise ValueError(bad)
    port = int(a["port"]) if a["port"] else DEFAULT_SCHEDULER_PORT
    if not 1 <= port <= 65535:
        raise ValueError(f"--scheduler {address}: port {port} is not in 1..65535")
    return scheme, a["v6"] or a["host"], port


def _recv_exact(sock: socket.socket, n: int, t_end: float) -> bytes | None:
    """n bytes from sock before the monotonic time t_end; None on a timeout or a closed connection."""
    buf = bytearray()
    while len(buf) < n:
        left = t_end - time.monotonic()
        if left <= 0:
            return None
        sock.settimeout(left)
        try:
            chunk = sock.recv(min(n - len(buf), 1 << 16))
        except (TimeoutError, socket.timeout):
            return None
        except OSError:
            return None
        if not chunk:
            return None
        buf += chunk
    return bytes(buf)


def _printable(b: bytes) -> str:
    return repr(b[:16])


def probe_scheduler(address: str, timeout_s: float) -> None:
    """Check within timeout_s, on a plain socket, that a Dask scheduler listens at a tcp://
    address: a scheduler sends its handshake (a length-prefixed msgpack message) as soon as it
    accepts a connection. ValueError (one line, naming --scheduler) for a malformed address, a
    closed port, a port that accepts but stays silent, or one that answers something else (an
    HTTP or SSH server: Dask itself would read their first bytes as a message length of exabytes)."""
    scheme, host, port = parse_scheduler_address(address)
    if scheme != "tcp":
        return  # a TLS handshake comes first; the Client's hard deadline covers it
    t_end = time.monotonic() + timeout_s
    head = f"--scheduler {address}: no Dask scheduler answered"
    try:
        sock = socket.create_connection((host, port), timeout=timeout_s)
    except ConnectionRefusedError:
        raise ValueError(f"{head} (connection refused: nothing listens on {host} port {port})") from None
    except socket.gaierror as exc:
        raise ValueError(f"{head} (host {host!r} not found: {exc.strerror or exc})") from None
    except (TimeoutError, socket.timeout):
        raise ValueError(f"{head} within {timeout_s:g} s (the connection was not accepted)") from None
    except OSError as exc:
        raise ValueError(f"{head} ({exc.strerror or exc})") from None
    with sock:
        header = _recv_exact(sock, 8, t_end)
        if header is None:
            raise ValueError(f"{head} within {timeout_s:g} s: the port accepts connections but sent no Dask "
                             "handshake (another kind of server, e.g. HTTP?)")
        (n,) = struct.unpack("<Q", header)
        if not 16 <= n <= 1 << 20:
            raise ValueError(f"{head}: the server there sent {_printable(header)}, which does not start a Dask "
                             "handshake (another kind of server?)")
        body = _recv_exact(sock, n, t_end)
        msg = None
        if body is not None:
            try:
                from distributed.protocol.core import loads
                from distributed.protocol.utils import unpack_frames

                msg = loads(unpack_frames(body))
            except Exception:  # noqa: BLE001 - anything unreadable is not a handshake
                msg = None
        if not (isinstance(msg, dict) and {"compression", "python"} <= set(msg)):
            raise ValueError(f"{head}: the server there sent a message that is not a Dask handshake")


def connect_scheduler(address: str, timeout_s: float):
    """A ``distributed.Client`` of the scheduler at address, made under a hard deadline: the
    handshake pre-check (:func:`probe_scheduler`), then the Client in a daemon thread given
    timeout_s plus 2 s; ValueError (one line, naming --scheduler) when either fails or overruns."""
    if not (isinstance(timeout_s, (int, float)) and math.isfinite(timeout_s) and 0 < timeout_s <= 600):
        raise ValueError(f"scheduler timeout {timeout_s!r} s must be a number in (0, 600]")
    probe_scheduler(address, timeout_s)
    box: dict = {}

    def connect():
        try:
            from dask.distributed import Client

            client = Client(address, timeout=f"{timeout_s}s")
        except BaseException as exc:  # noqa: BLE001 - reported by the caller
            box["error"] = exc
            return
        if box.get("abandoned"):
            client.close()
        else:
            box["client"] = client

    th = threading.Thread(target=connect, name="aardock-scheduler-connect", daemon=True)
    th.start()
    th.join(timeout_s + 2.0)
    if th.is_alive() or not ("client" in box or "error" in box):
        box["abandoned"] = True
        raise ValueError(f"--scheduler {address}: no Dask scheduler answered within {timeout_s:g} s "
                         "(the connection did not complete)")
    if "error" in box:
        exc = box["error"]
        text = str(exc).strip().splitlines()
        raise ValueError(f"--scheduler {address}: no Dask scheduler answered within {timeout_s:g} s "
                         f"({type(exc).__name__}{': ' + text[0] if text else ''})") from None
    return box["client"]


def _client(workers: int, scheduler: str | None, timeout_s: float):
    if scheduler:
        return connect_scheduler(scheduler, timeout_s), None
    import warnings

    from dask.distributed import Client, LocalCluster

    # The worker processes start with Ctrl-C ignored (an ignored signal stays ignored in a child
    # process, and Python then installs no KeyboardInterrupt handler): a terminal's Ctrl-C reaches
    # the whole process group, and each worker printed its traceback; this process still gets it,
    # stops the campaign, keeps the finished runs and closes the cluster, which ends the workers.
    main = threading.current_thread() is threading.main_thread()
    previous = signal.signal(signal.SIGINT, signal.SIG_IGN) if main else None
    try:
        # no dashboard: a campaign never shows it, and its web server costs start-up time and CPU;
        # the scheduler's own HTTP server warns when another cluster holds its port, and moves.
        # Dask's own log lines below CRITICAL stay silent in the workers too: a failed run is
        # reported in the campaign's table, and on Ctrl-C a worker whose heartbeat finds the
        # scheduler already closed logged an ERROR with its traceback (seen on a loaded machine)
        with warnings.catch_warnings():
            warnings.filterwarnings("ignore", message="Port .* is already in use")
            cluster = LocalCluster(n_workers=workers, threads_per_worker=1, processes=True,
                                   dashboard_address=None, silence_logs=logging.CRITICAL)
    finally:
        if main:
            signal.signal(signal.SIGINT, previous)
    try:
        return Client(cluster), cluster
    except BaseException:
        cluster.close()
        raise


# ---- the campaign ---------------------------------------------------------------------------------


def _check_int(name: str, value, lo: int, hi: int) -> int:
    if isinstance(value, bool) or not isinstance(value, (int, np.integer)) or not lo <= value <= hi:
        raise ValueError(f"{name} = {value!r} must be an integer >= {lo}" + (f" and <= {hi:,}" if hi else ""))
    return int(value)


class _Progress:
    """Runs done / total and the rate on stderr: one updating line on a terminal, otherwise a
    line at most every 10 s and at the end."""

    def __init__(self, total: int, already: int, enabled: bool):
        self.total, self.already, self.enabled = total, already, enabled
        self.tty = enabled and sys.stderr.isatty()
        self.t0 = time.perf_counter()
        self.last = -math.inf

    def update(self, done: int, failed: int) -> None:
        if not self.enabled:
            return
        now = time.perf_counter()
        el = now - self.t0
        rate = done / el if el > 0 else 0.0
        eta = (self.total - done) / rate if rate > 0 else math.inf
        line = (f"campaign: {done}/{self.total} runs done, {rate:.2f} runs/s, ETA "
                f"{eta:.0f} s" if math.isfinite(eta) else f"campaign: {done}/{self.total} runs done")
        if self.already:
            line += f" ({self.already} already in the table)"
        if failed:
            line += f", {failed} failed"
        if self.tty:
            print("\r" + line, end="\n" if done >= self.total else "", file=sys.stderr, flush=True)
        elif done >= self.total or now - self.last >= 10.0:
            print(line, file=sys.stderr, flush=True)
            self.last = now


def _clear_campaign(out_dir: Path) -> None:
    """Remove the files of the campaign held in out_dir (its manifest, table parts, the files
    made from them and the logs of its reruns); nothing else."""
    for name in ("campaign.json", CONTROLLER_FROM, "table.csv", "rmax_cdf.png", "miss_scatter.png", "summary.md"):
        p = out_dir / name
        if p.is_file():
            p.unlink()
    folder = out_dir / "table"
    if folder.is_dir():
        for p in list(folder.glob("part-*.parquet")) + list(folder.glob("part-*.parquet.tmp")):
            p.unlink()
    logs = out_dir / "logs"
    if logs.is_dir():
        for p in logs.glob("*.nc"):
            if p.is_file():
                p.unlink()


def _warm_up(base: Scenario, controllers, own: dict | None = None) -> object:
    """Fly a 2-s run of each controller in this process (so that the numba cache is written, or
    read, once, before any worker compiles) and return the settled hose the runs share (own: the
    scenario a controller flies instead of base; only its [controller] differs, not the hose)."""
    from .sim import simulate

    dt = base.timing.dt_s
    n = max(4, round(2.0 / dt))  # about 2 s, a whole number of steps
    timing = {"duration_s": n * dt, "track_start_s": n * dt / 2, "metrics_start_s": n * dt / 2}
    for kind in controllers:
        simulate((own or {}).get(kind, base).with_updates(timing=timing), kind, log_controller=False)
    return settled_hose(base)


def balanced_batches(jobs: list, batch: int, slots: int) -> list[list]:
    """jobs cut, in order, into tasks of at most ``batch`` jobs, as many tasks as a multiple of
    ``slots`` (the cluster's worker threads) and sizes within one job of each other.

    Cut into equal batches with a short remainder, a campaign ends with one worker flying the
    last batch while the others wait: 500 runs in batches of 20 are 25 tasks, 13 for one of two
    workers and 12 for the other, so the campaign lasts 13 tasks where 12.5 would do. With
    equal-length runs, balanced tasks give every worker the same share. The runs and their rows
    do not depend on the cut. slots < 1 (a scheduler without workers yet) counts as 1.
    """
    n = len(jobs)
    if n == 0:
        return []
    slots = max(1, slots)
    k = -(-n // batch)                       # tasks of at most batch jobs
    k = min(n, -(-k // slots) * slots)       # a multiple of slots, no empty task
    q, r = divmod(n, k)
    out, i = [], 0
    for t in range(k):
        size = q + (1 if t < r else 0)
        out.append(jobs[i:i + size])
        i += size
    return out


class _QuietOnInterrupt:
    """While a campaign flies, Ctrl-C first silences Dask's and Tornado's loggers, then raises
    KeyboardInterrupt (the caller reports it on one line).

    Stopping mid-flight, the scheduler logs the comms it loses as they close (CRITICAL, with
    tracebacks), and distributed's ``sync`` may schedule a cancel callback that fails in the event
    loop's thread (a NameError logged by ``tornado.application``) before an ``except`` clause of
    ours could run: the loggers are silenced in the signal handler, which runs first, in this
    thread. Installed only in the main thread and only over Python's own handler (a process that
    ignores SIGINT, e.g. under nohup, keeps ignoring it). ``restore`` puts both back."""

    LOGGERS = ("distributed", "tornado")

    def __init__(self):
        self._disabled: dict = {}
        self._previous = None
        if (threading.current_thread() is threading.main_thread()
                and signal.getsignal(signal.SIGINT) is signal.default_int_handler):
            self._previous = signal.signal(signal.SIGINT, self._on_sigint)

    def _on_sigint(self, signum, frame):
        self.silence()
        raise KeyboardInterrupt

    def silence(self) -> None:
        """Disable the loggers (again: idempotent); also called when a KeyboardInterrupt arrives
        another way (a host that installed its own SIGINT handler), as late as that allows."""
        # each logger of theirs that has its own level or handlers (tornado.application has
        # both) logs on its own, whatever its parent's level: every one of them is disabled
        for name, log in list(logging.root.manager.loggerDict.items()):
            if isinstance(log, logging.Logger) and name.split(".")[0] in self.LOGGERS:
                self._disabled.setdefault(name, log.disabled)
                log.disabled = True

    def restore(self) -> None:
        if self._previous is not None:
            signal.signal(signal.SIGINT, self._previous)
            self._previous = None
        for name, disabled in self._disabled.items():
            logging.getLogger(name).disabled = disabled
        self._disabled.clear()


def _fly(base, disp, todo, controllers, workers, scheduler, scheduler_timeout_s, seed, batch, mode, out_dir,
         already, progress, own=None) -> None:
    """Fly the runs of todo on the cluster, writing each batch's rows as a table part.

    The warm-up runs in a thread while the cluster starts: starting it is mostly waiting for the
    worker processes to import, so the two overlap (no worker is given a run before both end).
    The thread is a daemon, so an interrupt or a cluster that fails to start is not held up by a
    warm-up still compiling."""
    n_failed = 0
    client = cluster = None
    box: dict = {}

    def warm():
        try:
            box["hose"] = _warm_up(base, controllers, own)
        except BaseException as exc:  # noqa: BLE001 - re-raised in the calling thread below
            box["error"] = exc

    th = threading.Thread(target=warm, name="aardock-warm-up", daemon=True)
    th.start()
    quiet = _QuietOnInterrupt()
    try:
        client, cluster = _client(workers, scheduler, scheduler_timeout_s)
        th.join()
        if "error" in box:
            raise box["error"]
        hose_state = box["hose"]
        batches = balanced_batches(todo, batch, sum(client.nthreads().values()))
        from dask.distributed import as_completed

        bj, dj = base.model_dump_json(), disp.model_dump_json()
        oj = {k: s.model_dump_json() for k, s in own.items()} if own else None
        futs = {client.submit(run_batch, bj, dj, seed, b, hose_state, mode, oj, pure=False): b
                for b in batches}
        bar = _Progress(len(todo), already, progress)
        n_done = 0
        for fut in as_completed(futs):
            jobs = futs[fut]
            try:
                rows = fut.result()
            except Exception as exc:  # noqa: BLE001 - the worker failed: rows with the reason
                rows = [_failed_row(k, kind, {}, "worker", exc) for k, kind in jobs]
                if mode == "dock":
                    rows = [{**r, **_dock_columns(None, base)} for r in rows]
            _write_part(out_dir, rows)
            n_done += len(rows)
            n_failed += sum(r["status"] == "failed" for r in rows)
            bar.update(n_done, n_failed)
    except KeyboardInterrupt:
        quiet.silence()
        raise
    finally:
        try:
            if client is not None:
                client.close()
            if cluster is not None:
                cluster.close()
        finally:
            quiet.restore()


CONTROLLER_FROM = "controller_from.json"  # in a campaign folder: the scenario each controller flies


def _flown_scenarios(out_dir: Path, own: dict, controller_from, force: bool) -> dict:
    """What CONTROLLER_FROM will hold: the scenarios (JSON) the controllers of a --controller-from
    campaign fly, those of earlier calls kept, so that a call with fewer or more controllers
    resumes; a controller whose scenario changed since (another tuned set, however spelled) is
    refused unless ``force``, which replaces the campaign."""
    path = out_dir / CONTROLLER_FROM
    kept = json.loads(path.read_text()) if own and path.is_file() else {}
    new = {k: json.loads(s.model_dump_json()) for k, s in own.items()}
    changed = sorted(k for k in new if k in kept and kept[k] != new[k])
    if changed:
        if not force:
            raise ValueError(f"{out_dir} holds runs of {', '.join(changed)} with other gains than --controller-from "
                             f"{controller_from} gives now: choose another --out, or pass --force to replace them")
        _clear_campaign(out_dir)
        kept = {}
    return {**kept, **new}


def run_campaign(scenario: str | Scenario, runs: int, controllers=("bhosm", "flc"), workers: int = 2,
                 scheduler: str | None = None, dispersions: str | Path | None = None,
                 out_dir: str | Path = "campaign", seed: int = 0, batch: int = 10,
                 progress: bool = True, scheduler_timeout_s: float = 5.0,
                 max_runs_this_call: int | None = None, *, force: bool = False,
                 command: str | None = None, mode: str = "track", controller_from: str | Path | None = None) -> dict:
    """Run (or resume) a campaign; returns the summary. See the module docstring.

    Everything is checked before the first run (ValueError, one line per problem). force: the
    folder holds a different campaign: replace it (its table is deleted) instead of refusing.
    command: the command line, for summary.md. The summary counts runs 0..runs-1 of each
    controller; ``failed`` > 0 means some runs raised and are retried by the same call again.
    mode: "track" (the paper's tracking task, success R <= R0) or "dock" (the docking event,
    :data:`DOCK_MODE_DOC`: success is a capture within the scenario's docking.attempts).
    controller_from: each controller flies the [controller] table of this scenario, ``{controller}``
    replaced by its name (``controller_scenarios``), e.g. every tuned set in one campaign.
    """
    if mode not in MODES:
        raise ValueError(f"--mode {mode!r}: give one of {', '.join(MODES)}")
    runs = _check_int("runs", runs, 1, MAX_RUNS)
    workers = _check_int("workers", workers, 1, MAX_WORKERS)
    batch = _check_int("batch", batch, 1, MAX_BATCH)
    seed = _check_int("seed", seed, 0, MAX_SEED)
    if max_runs_this_call is not None:
        max_runs_this_call = _check_int("max_runs_this_call", max_runs_this_call, 0, MAX_RUNS * 100)
    controllers = check_controllers(controllers)
    check_output_dir(out_dir, "--out")
    if scheduler is not None:
        parse_scheduler_address(scheduler)
        if not (isinstance(scheduler_timeout_s, (int, float)) and math.isfinite(scheduler_timeout_s)
                and 0 < scheduler_timeout_s <= 600):
            raise ValueError(f"scheduler timeout {scheduler_timeout_s!r} s must be a number in (0, 600]")
    base = load_scenario(scenario) if isinstance(scenario, (str, Path)) else scenario
    if not isinstance(base, Scenario):
        raise ValueError(f"scenario must be a name, a .toml path or a Scenario, got {type(scenario).__name__}")
    if mode == "dock":
        from .docking.outcome import docking_scenario

        base, _ = docking_scenario(base)
    check_flight_condition(base)
    own = controller_scenarios(base, controllers, controller_from) if controller_from is not None else {}
    disp = load_dispersions(dispersions)
    check_dispersions(base, disp, f"dispersions file {dispersions}" if dispersions else "dispersions")
    for kind, scn in own.items():
        check_dispersions(scn, disp, f"dispersions file {dispersions} ({kind}'s scenario)" if dispersions
                          else "dispersions")
    if scheduler is not None:
        probe_scheduler(scheduler, scheduler_timeout_s)  # before anything is written
    out_dir = output_dir(out_dir, "--out")
    manifest = {"scenario": json.loads(base.model_dump_json()),
                "dispersions": json.loads(disp.model_dump_json()), "seed": seed}
    if mode != "track":  # a track campaign's manifest is what it always was (old folders resume)
        manifest["mode"] = mode
    if own:  # so is one without --controller-from; what each controller flies is in CONTROLLER_FROM
        manifest["controller_from"] = True
    manifest = json.dumps(manifest, sort_keys=True)
    mpath = inside(out_dir, "campaign.json")
    if mpath.is_file() and mpath.read_text() != manifest:
        if not force:
            raise ValueError(f"{out_dir} holds a different campaign (scenario, dispersions, seed, mode or the use "
                             "of --controller-from differ): resume only with the same command, choose another "
                             "--out, or pass --force to replace it")
        _clear_campaign(out_dir)
    elif not mpath.is_file() and (out_dir / "table").is_dir() and any((out_dir / "table").glob("part-*")):
        if not force:
            raise ValueError(f"{out_dir}/table holds runs but no campaign.json: choose another --out, or pass "
                             "--force to replace them")
        _clear_campaign(out_dir)
    flown = _flown_scenarios(out_dir, own, controller_from, force)
    _write_text(mpath, manifest)
    if own:
        _write_text(inside(out_dir, CONTROLLER_FROM), json.dumps(flown, sort_keys=True))
    done = read_table(out_dir)
    ok_rows = done[done["status"] != "failed"] if len(done) else done
    have = set(zip(ok_rows["controller"], ok_rows["run_id"], strict=False)) if len(ok_rows) else set()
    todo = [(k, kind) for kind in controllers for k in range(runs) if (kind, k) not in have]
    already = runs * len(controllers) - len(todo)
    if max_runs_this_call is not None:
        todo = todo[:max_runs_this_call]
    t_start = time.perf_counter()
    if todo and progress:
        where = f"scheduler {scheduler}" if scheduler else f"{workers} local worker(s)"
        print(f"campaign {base.name}: {len(todo)} run(s) to do" + (f", {already} already in the table" if already
              else "") + f", on {where}", file=sys.stderr, flush=True)
    if todo:
        with one_blas_thread():
            _fly(base, disp, todo, controllers, workers, scheduler, scheduler_timeout_s, seed, batch, mode,
                 out_dir, already, progress, own)
    df = read_table(out_dir)
    sel, note = select_runs(df, runs, controllers)
    sources = {k: str(controller_from).replace(CONTROLLER_SLOT, k) for k in own}
    gains = ("; ".join(f"{k} flies the [controller] table of {ref}" for k, ref in sources.items())
             + " (--controller-from: merged over the scenario's)") if own else None
    # the world the controllers fly (a realistic [controller] makes a paper-world scenario realistic)
    shown = own[controllers[0]] if own else base
    if mode == "dock":
        out = _finish_dock(shown, df, sel, note, out_dir, runs=runs, controllers=controllers, seed=seed,
                           command=command, dispersions=dispersions, new_runs=len(todo),
                           elapsed_s=time.perf_counter() - t_start, gains=gains)
        return {**out, "controller_from": sources} if own else out
    summary = summarize(df, runs=runs, controllers=controllers)
    from .io.paths import atomic_write

    atomic_write(inside(out_dir, "table.csv"), lambda tmp: df.to_csv(tmp, index=False))
    cdf_figure(sel, inside(out_dir, "rmax_cdf.png"))
    from .analysis.report import campaign_summary_md

    md = campaign_summary_md(shown, summary, runs=runs, seed=seed, command=command,
                             dispersions=str(dispersions) if dispersions else None, table_note=note, gains=gains)
    _write_text(inside(out_dir, "summary.md"), md)
    return {"scenario": base.name, **({"controller_from": sources} if own else {}), "runs_per_controller": runs,
            "seed": seed,
            "new_runs": len(todo), "elapsed_s": time.perf_counter() - t_start,
            "controllers": summary, "failed": sum(s["failed"] for s in summary.values()),
            "missing": sum(s["missing"] for s in summary.values()), "table_holds_more": note,
            "table": str(out_dir / "table"), "figure": str(out_dir / "rmax_cdf.png"),
            "summary": str(out_dir / "summary.md")}


# ---- dock mode: the docking event (aardock campaign --mode dock) ----------------------------------

MODES = ("track", "dock")
DOCK_MODE_DOC = """Dock mode: each run flies the scenario's docking event ([docking] enabled; a scenario with it
off is run with it on). Success: the drogue captured within docking.attempts attempts. Per-run
columns (``docking.outcome.outcome_columns``): outcome, captured, attempts_used,
first_attempt_captured, capture_attempt, time_to_capture_s, t_capture_s, peak_hose_tension_N,
max_hose_slack_m and per attempt i its outcome, miss (radial and in-plane y, z), closing speed,
angle and contact time; the tracking metrics of the run (R_max_m, ...) stay in the table."""


def _dock_columns(outcome, base: Scenario) -> dict:
    from .docking.outcome import outcome_columns

    return outcome_columns(outcome, base.docking.attempts)


def _attempt_numbers(df: pd.DataFrame) -> list[int]:
    return sorted(int(m[1]) for c in df.columns if (m := re.fullmatch(r"attempt(\d+)_outcome", str(c))))


def contact_misses(df: pd.DataFrame) -> pd.DataFrame:
    """Every contact (captured, rim or missed attempt) of a dock table: controller, run_id,
    attempt, outcome, miss_m, miss_y_m, miss_z_m (failed runs left out)."""
    rows = []
    if len(df):
        df = df[df["status"] != "failed"]
    for i in _attempt_numbers(df) if len(df) else ():
        o = df[f"attempt{i}_outcome"].astype(str)
        m = o.isin(["captured", "rim", "missed"]).to_numpy()
        if m.any():
            g = df[m]
            rows.append(pd.DataFrame({"controller": g["controller"].to_numpy(), "run_id": g["run_id"].to_numpy(),
                                      "attempt": i, "outcome": o[m].to_numpy(),
                                      "miss_m": g[f"attempt{i}_miss_m"].to_numpy(float),
                                      "miss_y_m": g[f"attempt{i}_miss_y_m"].to_numpy(float),
                                      "miss_z_m": g[f"attempt{i}_miss_z_m"].to_numpy(float)}))
    cols = ["controller", "run_id", "attempt", "outcome", "miss_m", "miss_y_m", "miss_z_m"]
    return pd.concat(rows, ignore_index=True) if rows else pd.DataFrame(columns=cols)


def _stat(x, q: float | None = None) -> float:
    x = np.asarray(x, float)
    x = x[np.isfinite(x)]
    if not x.size:
        return math.nan
    return float(np.median(x)) if q is None else float(np.percentile(x, q))


def summarize_dock(df: pd.DataFrame, runs: int | None = None, controllers=None) -> dict:
    """Per controller of a dock table: capture rate (captured within the attempts) and first-attempt
    capture rate over the runs that did not fail, each with a Wilson 95 % interval; the radial
    miss of every contact and of the first contact (median, p95); attempts used, time to
    capture, peak hose tension and largest hose slack; outcomes; divergences, failures and runs
    not done yet apart."""
    from .docking.outcome import RUN_OUTCOMES

    sel, _ = select_runs(df, runs, controllers) if len(df) else (df, None)
    kinds = list(controllers) if controllers else (sorted(set(sel["controller"])) if len(sel) else [])
    misses = contact_misses(sel)
    out = {}
    for kind in kinds:
        g = sel[sel["controller"] == kind] if len(sel) else sel
        failed = (g["status"] == "failed").to_numpy() if len(g) else np.zeros(0, bool)
        ev = g[~failed] if len(g) else g
        n = int(len(ev))
        cap = ev["captured"].astype(bool).to_numpy() if n else np.zeros(0, bool)
        first = ev["first_attempt_captured"].astype(bool).to_numpy() if n else np.zeros(0, bool)
        s, s1 = int(cap.sum()), int(first.sum())
        mk = misses[misses["controller"] == kind]
        m1 = mk.sort_values(["run_id", "attempt"]).drop_duplicates("run_id") if len(mk) else mk
        asked = runs if runs is not None else int(len(g))
        div = (ev["status"] == "diverged").to_numpy() if n else np.zeros(0, bool)
        out[kind] = {
            "runs": asked, "evaluated": n, "captures": s,
            "capture_rate": s / n if n else math.nan, "capture_rate_wilson95": list(wilson_interval(s, n)),
            "first_attempt_captures": s1, "capture_rate_first_attempt": s1 / n if n else math.nan,
            "capture_rate_first_attempt_wilson95": list(wilson_interval(s1, n)),
            "outcomes": {o: int((ev["outcome"] == o).sum()) if n else 0
                         for o in RUN_OUTCOMES},
            "contacts": int(len(mk)),
            "miss_median_m": _stat(mk["miss_m"]), "miss_p95_m": _stat(mk["miss_m"], 95),
            "first_miss_median_m": _stat(m1["miss_m"]), "first_miss_p95_m": _stat(m1["miss_m"], 95),
            "attempts_used_mean": float(ev["attempts_used"].mean()) if n else math.nan,
            "time_to_capture_median_s": _stat(ev["time_to_capture_s"][cap]) if n else math.nan,
            "time_to_capture_p95_s": _stat(ev["time_to_capture_s"][cap], 95) if n else math.nan,
            "peak_hose_tension_median_N": _stat(ev["peak_hose_tension_N"]) if n else math.nan,
            "peak_hose_tension_max_N": float(np.nanmax(ev["peak_hose_tension_N"])) if n else math.nan,
            "max_hose_slack_median_m": _stat(ev["max_hose_slack_m"]) if n else math.nan,
            "max_hose_slack_max_m": float(np.nanmax(ev["max_hose_slack_m"])) if s else math.nan,
            "diverged": int(div.sum()), "captured_then_diverged": int((div & cap).sum()),
            "failed": int(failed.sum()), "missing": max(0, asked - int(len(g))),
        }
    return out


def miss_figure(sel: pd.DataFrame, path: Path, capture_radius_m: float, canopy_radius_m: float,
                title: str = "") -> Path:
    """The radial miss at the coupling plane of every contact (in-plane components), the capture
    and canopy radii marked, as a PNG (``analysis.plots.fig_miss_scatter``)."""
    from .analysis.plots import fig_miss_scatter, save_figure

    mk = contact_misses(sel)
    data = {k: (g["miss_y_m"].to_numpy(float), g["miss_z_m"].to_numpy(float),
                (g["outcome"] == "captured").to_numpy())
            for k, g in (mk.groupby("controller", sort=True) if len(mk) else ())}
    return save_figure(fig_miss_scatter(data, capture_radius_m, canopy_radius_m, title), path)


def dock_summary_md(scn: Scenario, summary: dict, *, runs: int, seed: int, command: str | None = None,
                    dispersions: str | None = None, table_note: str | None = None,
                    capture_radius_m: float = math.nan, canopy_radius_m: float = math.nan,
                    gains: str | None = None) -> str:
    """Markdown summary (summary.md) of a dock campaign: the mode, version, command, world, seed, and
    per controller the capture rates with their Wilson 95 % intervals and the miss distribution."""
    from .analysis.report import _f, _header

    d = scn.docking
    lines = _header(f"{scn.name}: Monte-Carlo docking campaign, mode dock", scn, command, None,
                    f"campaign seed: {seed} (run k draws from SeedSequence([seed, k]))")
    lines[-1:-1] = [
        "- mode: dock (the docking event: closure, contact at the drogue's coupling plane, capture or breakaway; "
        f"success = captured within {d.attempts} attempt(s))",
        f"- docking: closure {d.closure_mps:g} m/s, pre-contact {d.precontact_m:g} m, abort radius "
        f"{d.abort_radius_m:g} m; capture radius {capture_radius_m:.4g} m, canopy radius {canopy_radius_m:.4g} m",
        f"- runs: 0..{runs - 1} of each controller ({runs} per controller)"
        + (f"; dispersions: {dispersions}" if dispersions else "; no dispersions (seeds only)")]
    if gains:
        lines[-1:-1] = [f"- gains: {gains}"]
    lines += ["| controller | evaluated (1) | captured (1) | capture rate (1) | Wilson 95 % (1) "
              "| first-attempt rate (1) | Wilson 95 % (1) | miss median (m) | miss p95 (m) "
              "| time to capture median (s) | peak tension max (N) "
              "| max slack max (m) | diverged (1) | failed (1) | missing (1) |",
              "|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|"]
    for k, s in summary.items():
        lo, hi = s["capture_rate_wilson95"]
        lo1, hi1 = s["capture_rate_first_attempt_wilson95"]
        lines.append(f"| {k} | {s['evaluated']} | {s['captures']} | {_f(s['capture_rate'])} | [{_f(lo)}, {_f(hi)}] | "
                     f"{_f(s['capture_rate_first_attempt'])} | [{_f(lo1)}, {_f(hi1)}] | {_f(s['miss_median_m'])} | "
                     f"{_f(s['miss_p95_m'])} | {_f(s['time_to_capture_median_s'], '{:.2f}')} | "
                     f"{_f(s['peak_hose_tension_max_N'], '{:.0f}')} | {_f(s['max_hose_slack_max_m'])} | "
                     f"{s['diverged']} | {s['failed']} | {s['missing']} |")
    lines += ["", "Capture: the probe crossed the coupling plane within the capture radius. Miss: the radial "
              "distance from the drogue axis at the crossing, over every contact (captures, rim strikes and "
              "misses). Time to capture: from the start of the first closure. A failed run is a worker "
              "exception, not an outcome: it is left out of the rates and retried when the same command is run "
              "again. Figure: miss_scatter.png (in-plane miss of every contact)."]
    from .analysis.report import campaign_footer

    lines += campaign_footer(summary, table_note)
    return "\n".join(lines) + "\n"


def _finish_dock(base: Scenario, df, sel, note, out_dir: Path, *, runs, controllers, seed, command, dispersions,
                 new_runs, elapsed_s, gains=None) -> dict:
    """table.csv, miss_scatter.png and summary.md of a dock campaign, and its summary."""
    from .hose.lumped import load_hose
    from .io.paths import atomic_write
    from .io.results import world_of

    hose = load_hose(base.hose.name, n_links=base.hose.n_links)
    cap_r, can_r = float(hose.drogue_capture_radius_m), float(hose.drogue_radius_m)
    summary = summarize_dock(df, runs=runs, controllers=controllers)
    atomic_write(inside(out_dir, "table.csv"), lambda tmp: df.to_csv(tmp, index=False))
    fig = miss_figure(sel, inside(out_dir, "miss_scatter.png"), cap_r, can_r,
                      f"{base.name}: radial miss at the coupling plane, every contact")
    md = dock_summary_md(base, summary, runs=runs, seed=seed, command=command,
                         dispersions=str(dispersions) if dispersions else None, table_note=note,
                         capture_radius_m=cap_r, canopy_radius_m=can_r, gains=gains)
    _write_text(inside(out_dir, "summary.md"), md)
    return {"scenario": base.name, "mode": "dock", "world": world_of(base), "runs_per_controller": runs,
            "seed": seed, "attempts": base.docking.attempts, "capture_radius_m": cap_r, "canopy_radius_m": can_r,
            "new_runs": new_runs, "elapsed_s": elapsed_s, "controllers": summary,
            "failed": sum(s["failed"] for s in summary.values()),
            "missing": sum(s["missing"] for s in summary.values()), "table_holds_more": note,
            "table": str(out_dir / "table"), "figure": str(fig), "summary": str(out_dir / "summary.md")}
