"""Is a cheaper step accurate enough? Docking metrics of a cheaper setting against the reference
setting over many turbulence seeds, paired seed by seed, each controller flying its own tuned set.

    PYTHONPATH=src python benchmarks/sensitivity_step.py [--seeds 200] [--setting hose_substeps=1]
        [--scenario case2-moderate] [--controllers bhosm,flc,lqr,adrc] [--workers 2] [--write]

The reference is each field's default in the scenario model (``timing.hose_substeps``: 2,
``timing.wake_every_steps``: 1), flown against the cheap setting whatever the scenario file itself
sets. ``--setting`` takes one or more comma-separated timing fields (``hose_substeps=1,
wake_every_steps=5``): the cheap run sets them all, the reference none, so their errors are judged
together.

Each controller flies the controller section of its tuned file for the scenario's world
(`case2-moderate-<controller>-tuned` in the paper's world, `case2-moderate-real-<controller>-tuned`
in the realistic one, a scenario whose name ends in "-real"), so that a controller is not judged
with another's gains. A cheaper choice is kept only if (a) each controller's success rate (R <= R0
over the window, no divergence) with it lies inside the Wilson 95 % interval of the reference's,
and (b) the median over seeds of |R_max(cheap) - R_max(reference)| is below 1 mm (issue criteria).
"""

from __future__ import annotations

import argparse
import time

import numpy as np

R0 = 0.3
SEED0 = 1000


def _world(scenario: str) -> str:
    return "realistic" if scenario.endswith("-real") else "paper"


def _tuned(scenario: str, kind: str) -> str:
    return f"case2-moderate{'-real' if _world(scenario) == 'realistic' else ''}-{kind}-tuned"


def _job(args):
    """R_max [m] (inf when diverged) of each seed, reference and cheap setting, one controller."""
    scenario, kind, ref, cheap, seeds = args
    from aardock.io.results import metrics_of
    from aardock.io.scenario import load_scenario
    from aardock.sim import simulate

    ctrl = load_scenario(_tuned(scenario, kind)).model_dump(exclude_unset=True)["controller"]
    base = load_scenario(scenario).with_updates(controller=ctrl)
    out = []
    for s in seeds:
        scn = base.with_updates(flows={"seed": s})
        pair = []
        for cfg in (scn.with_updates(timing=ref), scn.with_updates(timing=cheap)):
            m = metrics_of(simulate(cfg, kind, log=False))
            pair.append(np.inf if m["diverged"] else float(m["R_max_m"]))
        out.append(pair)
    return kind, seeds, out


def _parse_setting(text: str, base, timing_model) -> tuple[dict, dict]:
    """The cheap and the reference timing of ``--setting name=value[,name=value...]``; exits with
    one line naming the problem (not a timing field, no value, a repeated field, a value of the
    wrong kind or out of the field's range) before any run."""
    import sys

    cheap, ref = {}, {}
    fields = sorted(timing_model.model_fields)
    for item in text.split(","):
        name, eq, value = (part.strip() for part in item.partition("="))
        if not eq or not name or not value:
            sys.exit(f"--setting: {item!r} is not name=value (timing fields: {', '.join(fields)})")
        if name not in timing_model.model_fields:
            sys.exit(f"--setting: {name!r} is not a timing field (one of: {', '.join(fields)})")
        if name in cheap:
            sys.exit(f"--setting: {name} is given twice")
        kind = type(getattr(base.timing, name))
        try:
            cheap[name] = kind(value)
        except ValueError:
            sys.exit(f"--setting: {name} = {value!r} is not a{'n integer' if kind is int else ' number'}")
        ref[name] = timing_model.model_fields[name].default
    try:
        base.with_updates(timing=cheap)
    except ValueError as exc:
        sys.exit(f"--setting: {str(exc).strip().splitlines()[-1].strip()}")
    return cheap, ref


def main():
    from aardock.campaign import wilson_interval
    from aardock.io.scenario import Timing, load_scenario
    from aardock.parallel import process_pool

    ap = argparse.ArgumentParser()
    ap.add_argument("--seeds", type=int, default=200)
    ap.add_argument("--scenario", default="case2-moderate")
    ap.add_argument("--controllers", default="bhosm,flc,lqr,adrc")
    ap.add_argument("--setting", default="hose_substeps=1", help="timing field=value of the cheap setting")
    ap.add_argument("--workers", type=int, default=2)
    ap.add_argument("--write", action="store_true", help="write the result into docs/PERFORMANCE.md")
    a = ap.parse_args()
    base = load_scenario(a.scenario)
    cheap, ref = _parse_setting(a.setting, base, Timing)
    field = ",".join(cheap)
    ref_value = ",".join(str(v) for v in ref.values())
    cheap_value = ",".join(str(v) for v in cheap.values())
    kinds = [k.strip() for k in a.controllers.split(",") if k.strip()]
    seeds = list(range(SEED0, SEED0 + a.seeds))
    chunks = [seeds[i::4] for i in range(4)]
    t0 = time.perf_counter()
    pairs = {k: {} for k in kinds}
    with process_pool(a.workers) as ex:
        for kind, ss, out in ex.map(_job, [(a.scenario, k, ref, cheap, c)
                                         for k in kinds for c in chunks]):
            pairs[kind].update(zip(ss, out, strict=True))
    lines = []
    for k in kinds:
        ref_R = np.array([pairs[k][s][0] for s in seeds])
        ch_R = np.array([pairs[k][s][1] for s in seeds])
        ref_ok, ch_ok = int(np.sum(ref_R <= R0)), int(np.sum(ch_R <= R0))
        finite = np.isfinite(ref_R) & np.isfinite(ch_R)
        dR = np.abs(ch_R[finite] - ref_R[finite])
        n = a.seeds
        lo, hi = wilson_interval(ref_ok, n)
        med = float(np.median(dR)) if dR.size else np.inf
        keep = lo <= ch_ok / n <= hi and med < 1e-3
        spread = (f"p95 {1e3 * np.percentile(dR, 95):.3f} mm, max {1e3 * dR.max():.3f} mm"
                  if dR.size else "no finite pair")
        lines.append(f"{k}: success reference ({field} = {ref_value}) {ref_ok}/{n} (Wilson 95 % [{lo:.3f}, {hi:.3f}]), "
                     f"{field} = {cheap_value}: {ch_ok}/{n}; diverged {int(np.sum(~np.isfinite(ref_R)))} -> "
                     f"{int(np.sum(~np.isfinite(ch_R)))}; |dR_max| median {1e3 * med:.3f} mm, {spread} "
                     f"({finite.sum()} finite pairs) -> {'within' if keep else 'OUTSIDE'} the criteria")
    lines.append(f"{2 * len(kinds) * a.seeds} runs in {time.perf_counter() - t0:.0f} s on {a.workers} processes")
    print("\n".join(lines))
    if a.write:
        from _doc_section import write_section

        where = "the paper's" if _world(a.scenario) == "paper" else "the realistic"
        text = [f"## Cheaper step? `timing.{field}` {ref_value} -> {cheap_value}, {a.scenario} "
                f"(`benchmarks/sensitivity_step.py`)", "",
                f"{a.scenario} ({where} world), each controller "
                f"with its own tuned set (`{_tuned(a.scenario, '<controller>')}`), turbulence seeds "
                f"{SEED0}..{SEED0 + a.seeds - 1}, each run twice (reference and cheap setting), metrics-only loop. "
                "Kept only if every controller's success rate stays inside the reference's Wilson 95 % interval "
                "and the median |dR_max| < 1 mm.", "",
                "```", *lines, "```"]
        print("wrote", write_section(f"sensitivity:{field}={cheap_value}:{a.scenario}", "\n".join(text)))


if __name__ == "__main__":
    main()
