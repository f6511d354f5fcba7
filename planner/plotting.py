"""Figures a reader of the paper expects; used by ``optimize``, ``Plan.plot()`` and the notebooks.

Matplotlib is imported here only. Closed-loop functions take any object with the fields of
``sim.SimLog`` (``t``, ``x``, ``xbar``, ``V``, ``e1``, ``e2``, ``switches``, ``crossings``), so
this module does not import the simulator.
"""

from __future__ import annotations

import numpy as np

__all__ = ["plot_plan", "plot_trajectory", "plot_z", "plot_lyapunov", "plot_errors",
           "plot_timeline", "draw_region"]

COLORS = {"smootherstep": "tab:orange", "nlp": "tab:blue", "nlp-offline": "tab:blue",
          "smootherstep-offline": "tab:orange"}


def _plt():
    import matplotlib

    if matplotlib.get_backend().lower() not in ("agg",) and not _interactive():
        matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    return plt


def _interactive() -> bool:
    try:
        from IPython import get_ipython

        return get_ipython() is not None
    except ImportError:
        return False


def _axes(ax, **kw):
    if ax is not None:
        return ax.figure, ax
    plt = _plt()
    return plt.subplots(**kw)


def draw_region(ax, scenario):
    """Shade ``F`` and draw the desired path ``x_d``."""
    from matplotlib.patches import Circle

    r, p = scenario.region, scenario.path
    ax.add_patch(Circle(r.center, r.radius, color="0.85", zorder=0, label="feedback region F"))
    th = np.linspace(0, 2 * np.pi, 400)
    ax.plot(p.center[0] + p.radius * np.cos(th), p.center[1] + p.radius * np.sin(th), "k--",
            lw=0.8, label="desired path $x_d$")
    ax.set_aspect("equal")
    ax.set_xlabel("x (m)")
    ax.set_ylabel("y (m)")


def plot_plan(plan, ax=None):
    """A plan's reference over ``F`` and the path."""
    fig, ax = _axes(ax, figsize=(5, 5))
    draw_region(ax, plan.scenario)
    t = np.linspace(0.0, plan.duration, 4000)
    pos = plan.trajectory.position(t)
    ax.plot(pos[:, 0], pos[:, 1], color=COLORS.get(plan.design, "C0"), lw=1.2,
            label=rf"reference $\bar x_d$ ({plan.design})")
    ax.set_title(f"{plan.scenario.name}: {plan.design} plan, on path "
                 f"{100 * plan.on_path_share:.0f}%")
    ax.legend(loc="upper right", fontsize=7)
    return ax


def plot_trajectory(log, scenario, ax=None, *, title=None):
    """Planar path: ``F`` shaded, the reference and the true state."""
    fig, ax = _axes(ax, figsize=(5, 5))
    draw_region(ax, scenario)
    i, j = scenario.system.position
    name = getattr(log.policy, "name", "")
    ax.plot(log.xbar[:, i], log.xbar[:, j], color=COLORS.get(name, "C0"), lw=1.0,
            label=r"reference $\bar x_d$")
    ax.plot(log.x[:, i], log.x[:, j], color="k", lw=0.6, alpha=0.8, label="true state $x$")
    ax.set_title(title or f"{scenario.name}: {name}")
    ax.legend(loc="upper right", fontsize=7)
    return ax


def _switch_lines(ax, log):
    for ts, kind in log.switches:
        ax.axvline(ts, color="0.6", lw=0.5, ls="-." if kind == "stable" else ":")


def plot_z(log, scenario, ax=None, *, title=None):
    """``||z(t)||`` with ``sqrt(2 V_M)`` and ``sqrt(2 V_T)`` dashed and the switches marked."""
    fig, ax = _axes(ax, figsize=(7, 3))
    ax.semilogy(log.t, np.maximum(log.z, 1e-8), color="k", lw=0.8, label=r"$\|z(t)\|$")
    ax.axhline(np.sqrt(2 * scenario.bounds.V_M), color="r", ls="--", lw=1,
               label=r"$\sqrt{2V_M}$")
    ax.axhline(np.sqrt(2 * scenario.bounds.V_T), color="g", ls="--", lw=1,
               label=r"$\sqrt{2V_T}$")
    _switch_lines(ax, log)
    ax.set_xlabel("t (s)")
    ax.set_ylabel(r"$\|z\|$ (m)")
    ax.set_title(title or "composite error (dash-dot: stable phase starts, dotted: exits)")
    ax.legend(loc="lower right", fontsize=7)
    return ax


def plot_lyapunov(log, scenario, ax=None, *, title=None):
    """``V(t)`` with ``V_M`` and ``V_T`` dashed, switches and true crossings marked."""
    fig, ax = _axes(ax, figsize=(7, 3))
    ax.semilogy(log.t, np.maximum(log.V, 1e-12), color="k", lw=0.8, label=r"$V_\sigma(t)$")
    ax.axhline(scenario.bounds.V_M, color="r", ls="--", lw=1, label="$V_M$")
    ax.axhline(scenario.bounds.V_T, color="g", ls="--", lw=1, label="$V_T$")
    _switch_lines(ax, log)
    for tc, _ in log.crossings:
        ax.plot([tc], [scenario.bounds.V_M * 2], "|", color="tab:purple", ms=6)
    ax.set_xlabel("t (s)")
    ax.set_ylabel(r"$V$ (m$^2$)")
    ax.set_title(title or "Lyapunov-like function (ticks at top: true crossings)")
    ax.legend(loc="lower right", fontsize=7)
    return ax


def plot_errors(log, scenario, ax=None, *, title=None):
    """``||e1(t)||`` and ``||e2(t)||``, with ``F``'s occupancy shaded."""
    fig, ax = _axes(ax, figsize=(7, 3))
    ax.semilogy(log.t, np.maximum(log.e1, 1e-9), label=r"$\|e_1\|$ (tracking of $\hat x$)")
    ax.semilogy(log.t, np.maximum(log.e2, 1e-9), label=r"$\|e_2\|$ (estimation)")
    ins = np.asarray(log.inside, bool)
    ax.fill_between(log.t, 1e-9, 10, where=ins, color="0.9", step="post", label="x in F")
    ax.set_ylim(1e-6, 2)
    ax.set_xlabel("t (s)")
    ax.set_ylabel("error norm (m)")
    ax.set_title(title or "estimate tracking and estimation errors")
    ax.legend(loc="lower right", fontsize=7)
    return ax


def plot_timeline(references, ax=None, *, t_end=None):
    """Per-design timeline of the reference's phases (one row per design)."""
    from .reference import PHASES

    colors = {"stable": "0.7", "hold": "0.85", "exit": "tab:olive", "path": "tab:green",
              "return": "tab:red"}
    fig, ax = _axes(ax, figsize=(8, 1 + 0.6 * len(references)))
    for row, (name, ref) in enumerate(references.items()):
        for seg in ref.segments:
            if t_end is not None and seg.t0 >= t_end:
                break
            t1 = seg.t1 if t_end is None else min(seg.t1, t_end)
            ax.barh(row, t1 - seg.t0, left=seg.t0, color=colors[seg.phase], edgecolor="none")
    ax.set_yticks(range(len(references)), list(references))
    handles = [ax.bar(0, 0, color=colors[p], label=p) for p in PHASES]
    ax.legend(handles=handles, ncol=5, fontsize=7, loc="upper center",
              bbox_to_anchor=(0.5, -0.35))
    ax.set_xlabel("t (s)")
    ax.set_title("phases of the reference")
    return ax
