"""The paper's figure set (Su et al. 2018, Figs 3-10 and 11-18) from runs, as PNG files."""

from __future__ import annotations

from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

COLORS = {"bhosm": "tab:red", "flc": "tab:blue"}


def _window(res):
    t = res.column("t")
    return t, t >= res.setup.scenario.timing.metrics_start_s - 1e-9


def _save(fig, out_dir, name):
    path = Path(out_dir) / f"{name}.png"
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)
    return path


def comparison_figures(runs: dict, out_dir) -> list[Path]:
    """runs: {controller: (RunResult, metrics)} of one scenario. Returns the PNG paths."""
    out_dir = Path(out_dir)
    out_dir.mkdir(parents=True, exist_ok=True)
    first = next(iter(runs.values()))[0]
    scn = first.setup.scenario
    t, w = _window(first)
    paths = []
    # Fig 3/11: flows on the receiver
    fig, ax = plt.subplots(2, 1, figsize=(8, 6), sharex=True)
    g, wind = first.column("gust"), first.column("wind")
    for j, lab in enumerate("uvw"):
        ax[0].plot(t, g[:, j], label=f"turbulence {lab}")
        ax[1].plot(t, wind[:, j], label=f"sum of flows, {'NED'[j]}")
    ax[0].set_ylabel("m/s")
    ax[1].set_ylabel("m/s")
    ax[1].set_xlabel("time (s)")
    for a in ax:
        a.legend(fontsize=8)
        a.grid(alpha=0.3)
    ax[0].set_title(f"{scn.name}: flows at the receiver (paper Figs 3 / 11)")
    paths.append(_save(fig, out_dir, "fig03_flows"))
    # Fig 4/12: drogue
    fig, ax = plt.subplots(1, 3, figsize=(12, 3.6))
    d = first.column("drogue")
    ax[0].plot(t[w], d[w, 1])
    ax[0].set_ylabel("drogue y (m)")
    ax[1].plot(t[w], d[w, 2])
    ax[1].set_ylabel("drogue z (m)")
    ax[2].plot(d[w, 1], d[w, 2], lw=0.8)
    ax[2].set_xlabel("y (m)")
    ax[2].set_ylabel("z (m)")
    ax[2].invert_yaxis()
    for a in ax[:2]:
        a.set_xlabel("time (s)")
    for a in ax:
        a.grid(alpha=0.3)
    fig.suptitle("drogue motion (paper Figs 4 / 12)")
    paths.append(_save(fig, out_dir, "fig04_drogue"))
    # Fig 5/13: probe tracking, errors and ITAE
    fig, ax = plt.subplots(3, 2, figsize=(11, 8), sharex=True)
    ax[0, 0].plot(t[w], d[w, 1], "k", lw=1.2, label="drogue")
    ax[0, 1].plot(t[w], d[w, 2], "k", lw=1.2, label="drogue")
    for k, (res, _) in runs.items():
        tk, wk = _window(res)
        p, e = res.column("probe"), res.column("e_yz")
        ax[0, 0].plot(tk[wk], p[wk, 1], color=COLORS.get(k), lw=0.9, label=k)
        ax[0, 1].plot(tk[wk], p[wk, 2], color=COLORS.get(k), lw=0.9, label=k)
        ax[1, 0].plot(tk[wk], e[wk, 0], color=COLORS.get(k), lw=0.9, label=k)
        ax[1, 1].plot(tk[wk], e[wk, 1], color=COLORS.get(k), lw=0.9, label=k)
        for j in range(2):
            ii = np.cumsum(tk[wk] * np.abs(e[wk, j])) * scn.timing.dt_s
            ax[2, j].plot(tk[wk], ii, color=COLORS.get(k), label=k)
    for j, lab in enumerate("yz"):
        ax[0, j].set_ylabel(f"{lab} (m)")
        ax[1, j].set_ylabel(f"e_{lab} (m)")
        ax[2, j].set_ylabel(f"ITAE {lab}")
        ax[2, j].set_xlabel("time (s)")
    for a in ax.ravel():
        a.grid(alpha=0.3)
        a.legend(fontsize=7)
    fig.suptitle("probe tracking, errors and ITAE (paper Figs 5 / 13)")
    paths.append(_save(fig, out_dir, "fig05_tracking"))
    # Fig 6/14: y-z error scatter
    fig, ax = plt.subplots(figsize=(5.5, 5.5))
    th = np.linspace(0, 2 * np.pi, 200)
    R0 = 0.3
    drogue_R = 0.305
    ax.plot(R0 * np.cos(th), R0 * np.sin(th), "k--", label="R0 = 0.3 m")
    ax.plot(drogue_R * np.cos(th), drogue_R * np.sin(th), "g:", label="drogue rim (0.305 m)")
    for k, (res, m) in runs.items():
        tk, wk = _window(res)
        e = res.column("e_yz")
        ax.plot(e[wk, 0], e[wk, 1], ".", ms=1.5, color=COLORS.get(k), label=k,
                zorder=3 if k == "bhosm" else 2)
        if np.isfinite(m.get("R_max_m", np.inf)):
            rr = m["R_max_m"]
            ax.plot(rr * np.cos(th), rr * np.sin(th), color=COLORS.get(k), lw=0.7,
                    label=f"{k} reached R = {rr:.3f} m")
    ax.set_aspect("equal")
    ax.set_xlabel("e_y (m)")
    ax.set_ylabel("e_z (m)")
    ax.legend(fontsize=7)
    ax.grid(alpha=0.3)
    ax.set_title("probe error, y-z plane (paper Figs 6 / 14)")
    paths.append(_save(fig, out_dir, "fig06_error_scatter"))
    # Figs 7-8 / 15-16: barycentre and ground speed
    fig, ax = plt.subplots(3, 1, figsize=(8, 7), sharex=True)
    for k, (res, _) in runs.items():
        tk, wk = _window(res)
        x, fs = res.column("x"), res.column("fs")
        ax[0].plot(tk[wk], x[wk, 1], color=COLORS.get(k), label=k)
        ax[1].plot(tk[wk], x[wk, 2], color=COLORS.get(k), label=k)
        ax[2].plot(tk[wk], fs[wk, 0] - scn.tanker.speed_mps, color=COLORS.get(k), label=k)
    for a, lab in zip(ax, ["CG y (m)", "CG z (m)", "Vk - Vk* (m/s)"], strict=False):
        a.set_ylabel(lab)
        a.grid(alpha=0.3)
        a.legend(fontsize=7)
    ax[2].set_xlabel("time (s)")
    ax[0].set_title("barycentre and ground speed (paper Figs 7-8 / 15-16)")
    paths.append(_save(fig, out_dir, "fig07_barycentre_speed"))
    # Fig 9/17: angles
    fig, ax = plt.subplots(5, 1, figsize=(8, 10), sharex=True)
    names = [("alpha (deg)", 7), ("beta (deg)", 8), ("mu (deg)", 5), ("chi (deg)", 2),
             ("gamma (deg)", 1)]
    for k, (res, _) in runs.items():
        tk, wk = _window(res)
        fs = res.column("fs")
        for a, (_lab, j) in zip(ax, names, strict=False):
            a.plot(tk[wk], np.degrees(fs[wk, j]), color=COLORS.get(k), lw=0.8, label=k)
    for a, (lab, _) in zip(ax, names, strict=False):
        a.set_ylabel(lab)
        a.grid(alpha=0.3)
        a.legend(fontsize=7)
    ax[-1].set_xlabel("time (s)")
    ax[0].set_title("angles (paper Figs 9 / 17)")
    paths.append(_save(fig, out_dir, "fig09_angles"))
    # Fig 10/18: controls
    fig, ax = plt.subplots(4, 1, figsize=(8, 9), sharex=True)
    labs = ["aileron (deg)", "elevator (deg)", "rudder (deg)", "throttle"]
    for k, (res, _) in runs.items():
        tk, wk = _window(res)
        u = res.column("u_act")
        for j, a in enumerate(ax):
            a.plot(tk[wk], np.degrees(u[wk, j]) if j < 3 else u[wk, j], color=COLORS.get(k),
                   lw=0.7, label=k)
    for a, lab in zip(ax, labs, strict=False):
        a.set_ylabel(lab)
        a.grid(alpha=0.3)
        a.legend(fontsize=7)
    ax[-1].set_xlabel("time (s)")
    ax[0].set_title("controls (paper Figs 10 / 18)")
    paths.append(_save(fig, out_dir, "fig10_controls"))
    return paths
