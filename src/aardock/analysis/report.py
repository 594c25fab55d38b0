"""Tables that put our numbers beside the paper's (Su et al. 2018, read off Figs 4-18)."""

from __future__ import annotations

import math

# The paper's numbers (docs/notes/paper-guide.md "Results to reproduce").
PAPER = {
    "case1-light": {
        "drogue_y_range_m": 0.4, "drogue_z_range_m": 0.4,
        "bhosm": {"R_max_m": 0.105, "itae_y": 152.1, "itae_z": 157.0, "itae_vk": 2.83},
        "flc": {"R_max_m": 0.13, "itae_y": 180.7, "itae_z": 166.4, "itae_vk": 3.14},
    },
    "case2-moderate": {
        "drogue_y_range_m": 0.7, "drogue_z_range_m": 0.9,
        "bhosm": {"R_max_m": 0.3, "itae_y": 277.8, "itae_z": 380.2, "itae_vk": 12.51},
        "flc": {"R_max_m": math.nan, "itae_y": 340.0, "itae_z": 427.3, "itae_vk": 18.69},
    },
}


def paper_case(name: str) -> dict | None:
    """The paper's numbers for a scenario (variants such as 'case1-light-paper-gains' map to
    their base case)."""
    for key in PAPER:
        if name.startswith(key):
            return PAPER[key]
    return None


def _f(v, fmt="{:.3f}"):
    if v is None or (isinstance(v, float) and not math.isfinite(v)):
        return "-"
    return fmt.format(v)


# units of the columns (ITAE = integral of t |e| dt over the tracking window, absolute time t)
UNITS = {"R_max_m": "m", "time_outside_R0_s": "s", "itae_y": "m·s²", "itae_z": "m·s²", "itae_vk": "m·s"}
R0_M = 0.3


def _header(title: str, scn, command: str | None, world: str | None, seed_line: str) -> list[str]:
    from .. import __version__

    if world is None:
        from ..io.results import world_of

        world = world_of(scn)
    what = ("every actuator, sensor and model is the paper's idealised one" if world == "paper" else
            "actuator lags or sensor errors the paper does not have: its numbers are not directly comparable")
    return [f"# {title}", "",
            f"- aardock {__version__}",
            f"- command: `{command}`" if command else "- command: (not given: written from the Python API)",
            f"- world: {world} ({what})",
            f"- {seed_line}",
            f"- tracking window {scn.timing.metrics_start_s:g}-{scn.timing.duration_s:g} s; "
            f"docking radius R0 = {R0_M:g} m; ITAE = integral of t·|e| dt over the window (absolute time t)",
            ""]


def known_gaps(scn, metrics: dict | None = None) -> list[str]:
    """Short lines on the known gaps between our runs and the paper's (docs/REPRODUCTION.md,
    sections 5 and 6), those that apply to this scenario; metrics ({controller: metrics}), when
    given, put this run's own ratios in."""
    from ..io.scenario import Gains

    paper = paper_case(scn.name)
    if paper is None:
        return [f"- The paper has no numbers for scenario {scn.name}: nothing here is compared with it."]
    metrics = metrics or {}
    lines = []
    ratios = []
    same_window = (scn.timing.metrics_start_s, scn.timing.duration_s) == (30.0, 100.0)
    for k in ("bhosm", "flc") if same_window else ():  # the paper's ITAEs are over 30-100 s
        ours, theirs = (metrics.get(k) or {}).get("itae_vk"), paper.get(k, {}).get("itae_vk")
        if ours is not None and theirs and math.isfinite(ours):
            ratios.append(f"{k.upper()} {ours / theirs:.0f}x")
    here = f" (here: {', '.join(ratios)})" if ratios else ""
    lines.append("- ITAE Vk (m·s) is 11 (case 1) and 12 (case 2) times the paper's for BHOSM" + here +
                 ": the paper's eVk stays within about +-4e-3 and +-0.02 m/s; our receiver's drag reacts more "
                 "to the longitudinal gusts and the Vk observer (Gamma_Vk = 0.05, Table 1) is slow.")
    lines.append("- ITAE y and z ratios BHOSM/FLC are lower than the paper's (a larger BHOSM advantage), mostly "
                 "because our FLC is weaker in z.")
    if scn.name.startswith("case2") and "flc" in metrics:
        lines.append("- The paper gives no FLC R_max in case 2, only that FLC crosses R0 at times.")
    if scn.flows.turbulence_sigma_mps is None:
        lines.append("- MIL-F-8785C intensities (no sigma override): our drogue moves 1.6-2.0 times as far as "
                     "the paper's; the shipped cases set sigma = 0.5 and 1.0 m/s to match its figures.")
    else:
        lines.append(f"- Turbulence sigma = {scn.flows.turbulence_sigma_mps:g} m/s, matched to the paper's "
                     "figures (drogue ranges 0.8-1.0 times the paper's); MIL-F-8785C would be 1.6-2.0 times.")
    if scn.controller.gains == Gains():
        lines.append("- Table 1 gains exactly as printed: both schemes diverge on our receiver (docs/REPRODUCTION.md "
                     "section 3).")
    lines.append("- The receiver is a Learjet 24 (Roskam's Airplane F), not the paper's unpublished one (Kim "
                 "2007); our hose, drogue and tanker wake are our own data (docs/REPRODUCTION.md section 6).")
    return lines


def summary_table(scn, metrics: dict, *, command: str | None = None, world: str | None = None) -> str:
    """Markdown summary (summary.md of ``aardock compare``): version, command line, world, seed,
    each controller's metrics with units beside the paper's, the BHOSM/FLC ratios and the known
    gaps to the paper."""
    paper = paper_case(scn.name) or {}
    window_note = None
    if paper and (scn.timing.metrics_start_s, scn.timing.duration_s) != (30.0, 100.0):
        # the paper's values are over 30-100 s: another window is not comparable with them
        window_note = (f"The metrics window here is {scn.timing.metrics_start_s:g}-{scn.timing.duration_s:g} s, "
                       "not the paper's 30-100 s: the paper columns are left out.")
        paper = {}
    lines = _header(f"{scn.name}: docking summary", scn, command, world,
                    f"seed: {scn.flows.seed} (flows.seed, the turbulence and sensor-noise seed)")
    if window_note:
        lines += [window_note, ""]
    u = UNITS
    lines += [f"| controller | R_max ({u['R_max_m']}) | paper R_max ({u['R_max_m']}) | "
              f"time R > {R0_M:g} m (s) | ITAE y ({u['itae_y']}) | paper ITAE y ({u['itae_y']}) | "
              f"ITAE z ({u['itae_z']}) | paper ITAE z ({u['itae_z']}) | ITAE Vk ({u['itae_vk']}) | "
              f"paper ITAE Vk ({u['itae_vk']}) | diverged (yes/no) |",
              "|---|---|---|---|---|---|---|---|---|---|---|"]
    for k, m in metrics.items():
        p = paper.get(k, {})
        lines.append(
            f"| {k} | {_f(m.get('R_max_m'), '{:.4f}')} | {_f(p.get('R_max_m'), '{:.3f}')} | "
            f"{_f(m.get('time_outside_R0_s'), '{:.2f}')} | {_f(m.get('itae_y'), '{:.1f}')} | "
            f"{_f(p.get('itae_y'), '{:.1f}')} | {_f(m.get('itae_z'), '{:.1f}')} | "
            f"{_f(p.get('itae_z'), '{:.1f}')} | {_f(m.get('itae_vk'), '{:.2f}')} | "
            f"{_f(p.get('itae_vk'), '{:.2f}')} | {'yes' if m.get('diverged') else 'no'} |")
    for k, m in metrics.items():
        if m.get("diverged") and m.get("reason"):
            lines.append(f"\n{k}: {m['reason']}")
    if "bhosm" in metrics and "flc" in metrics:
        b, f = metrics["bhosm"], metrics["flc"]
        rows = []
        for key, lab in (("itae_y", "ITAE y"), ("itae_z", "ITAE z")):
            ours = b.get(key, math.nan) / f.get(key, math.nan) if f.get(key) else math.nan
            pr = (paper.get("bhosm", {}).get(key, math.nan) / paper.get("flc", {}).get(key, math.nan)
                  if paper else math.nan)
            rows.append(f"| {lab} BHOSM/FLC | {_f(ours)} | {_f(pr)} |")
        lines += ["", "| ratio | ours (1) | paper (1) |", "|---|---|---|", *rows]
    if paper.get("bhosm", {}).get("R_max_m") == 0.3:
        lines += ["", "Paper, case 2: BHOSM never leaves R0 = 0.3 m; FLC crosses it at times."]
    lines += ["", "## Known gaps to the paper (docs/REPRODUCTION.md)", "", *known_gaps(scn, metrics)]
    return "\n".join(lines) + "\n"


def campaign_footer(summary: dict, table_note: str | None) -> list[str]:
    """The lines closing a campaign summary: failed runs, runs not done yet, and runs of the
    table this summary leaves out (track and dock campaigns alike)."""
    lines = []
    failed = sum(s["failed"] for s in summary.values())
    missing = sum(s["missing"] for s in summary.values())
    if failed:
        lines.append(f"\n**{failed} run(s) failed**: rerun the same command to retry them.")
    if missing:
        lines.append(f"\n**{missing} run(s) not done yet**: rerun the same command to finish the campaign.")
    if table_note:
        lines.append(f"\nThe table holds more than this command's runs: {table_note}. They are not in this summary.")
    return lines


def campaign_summary_md(scn, summary: dict, *, runs: int, seed: int, command: str | None = None,
                        world: str | None = None, dispersions: str | None = None,
                        table_note: str | None = None, gains: str | None = None) -> str:
    """Markdown summary (summary.md of ``aardock campaign``): version, command line, world, the
    campaign seed, per controller the success rate (R <= R0 over the whole window, not diverged,
    over the runs that did not fail) with its Wilson 95 % interval, R_max median and 95th
    percentile, divergences and failed runs apart, and what the table holds beyond these runs.
    gains: where each controller's gains come from, when not from the scenario (a bullet)."""
    lines = _header(f"{scn.name}: Monte-Carlo docking campaign", scn, command, world,
                    f"campaign seed: {seed} (run k draws from SeedSequence([seed, k]))")
    lines[-1:-1] = [f"- runs: 0..{runs - 1} of each controller ({runs} per controller)"
                    + (f"; dispersions: {dispersions}" if dispersions else "; no dispersions (seeds only)")]
    if gains:
        lines[-1:-1] = [f"- gains: {gains}"]
    lines += ["| controller | runs (1) | evaluated (1) | successes (1) | success rate (1) | Wilson 95 % (1) | "
              "R_max median (m) | R_max p95 (m) | diverged (1) | failed (1) | missing (1) |",
              "|---|---|---|---|---|---|---|---|---|---|---|"]
    for k, s in summary.items():
        lo, hi = s["wilson95"]
        lines.append(f"| {k} | {s['runs']} | {s['evaluated']} | {s['successes']} | {_f(s['success_rate'])} | "
                     f"[{_f(lo)}, {_f(hi)}] | {_f(s['R_max_median_m'])} | {_f(s['R_max_p95_m'])} | "
                     f"{s['diverged']} | {s['failed']} | {s['missing']} |")
    lines += ["", "Success: R <= R0 over the whole tracking window and no divergence. A diverged run is an "
              "outcome (a failed docking); a failed run is a worker exception, not an outcome: it is left out "
              "of the success rate and retried when the same command is run again."]
    lines += campaign_footer(summary, table_note)
    lines += ["", "## Known gaps to the paper (docs/REPRODUCTION.md)", "",
              "- The paper reports single runs: it measures no success rate, so nothing here is compared with it.",
              *known_gaps(scn)]
    return "\n".join(lines) + "\n"
