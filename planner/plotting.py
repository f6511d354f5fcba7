"""Figures a reader of the paper expects; used by ``optimize``, ``Plan.plot()`` and the notebooks.

Matplotlib is imported here only, and the backend is never changed: with ``ax=None`` a figure
comes from ``matplotlib.pyplot`` (the user's backend); :func:`new_figure` and
:func:`figure_png` make and render figures without pyplot (the command's files). Closed-loop
functions take any object with the fields of ``sim.SimLog`` (``t``, ``x``, ``xbar``, ``V``,
``e1``, ``e2``, ``switches``, ``crossings``), so this module does not import the simulator.
"""

from __future__ import annotations

import io

import numpy as np

from .problem import as_problem

__all__ = ["plot_plan", "plot_trajectory", "plot_z", "plot_lyapunov", "plot_errors",
           "plot_timeline", "draw_region", "region_times", "time_colors", "plot_moving_region",
           "region_boundaries", "path_trace", "plot_share_sweep", "plot_tracking_front",
           "plot_learning", "plot_samples", "plot_monte_carlo", "plot_dwell_times",
           "plot_drift_field", "plot_growth_laws", "new_figure", "figure_png", "outside_legend"]

COLORS = {"smootherstep": "tab:orange", "nlp": "tab:blue", "nlp-offline": "tab:blue",
          "smootherstep-offline": "tab:orange"}


def new_figure(rows: int = 1, cols: int = 1, *, figsize=(6, 4)):
    """A figure and its axes (an array ``rows x cols``) made without pyplot: rendering it
    (:func:`figure_png`) touches no backend and no global state. Its layout is constrained,
    so that a legend outside one axes (:func:`outside_legend`) pushes its neighbour aside
    instead of lying under it (``fig.tight_layout()`` would undo that)."""
    from matplotlib.figure import Figure

    fig = Figure(figsize=figsize, layout="constrained")   # room for the outside legends
    return fig, fig.subplots(rows, cols, squeeze=False)


def figure_png(fig, dpi: int = 120) -> bytes:
    """A figure rendered to PNG bytes with the Agg canvas (no backend switch)."""
    from matplotlib.backends.backend_agg import FigureCanvasAgg

    FigureCanvasAgg(fig)
    buf = io.BytesIO()
    fig.savefig(buf, format="png", dpi=dpi, bbox_inches="tight")
    return buf.getvalue()


def _axes(ax, **kw):
    if ax is not None:
        return ax.figure, ax
    import matplotlib.pyplot as plt

    return plt.subplots(**kw)


def outside_legend(ax, fontsize: int = 7):
    """The axes' legend outside the data, to the right of the axes; the figure's saved box
    grows to hold it (:func:`figure_png`)."""
    return ax.legend(loc="upper left", bbox_to_anchor=(1.02, 1.0), fontsize=fontsize,
                     borderaxespad=0.0)


REGION_TIMES = 5
"""How many times a figure draws a moving ``F`` at (:func:`region_times`)."""


def region_times(problem, t_end: float | None = None, n: int = REGION_TIMES) -> np.ndarray:
    """``n`` times at which to draw ``F``: through one lap of a moving region's motion when
    the lap ends by ``t_end`` (the lap's end left out: ``F`` is there as at 0), else evenly
    over ``[0, t_end]`` (``t_end`` defaults to the scenario's mission time).

    Examples
    --------
    >>> region_times("carrier").round(2).tolist()      # its disk orbits in 31.4 s > 30 s
    [0.0, 7.5, 15.0, 22.5, 30.0]
    >>> region_times("carrier", 60.0, n=4).round(2).tolist()
    [0.0, 7.85, 15.71, 23.56]
    """
    pb = as_problem(problem)
    t_end = float(pb.scenario.simulation.duration if t_end is None else t_end)
    laps = [m.motion.period for m in pb.geometry.members if hasattr(m, "motion")]
    lap = min(laps, default=np.inf)
    if lap <= t_end:
        return np.linspace(0.0, lap, n + 1)[:-1]
    return np.linspace(0.0, t_end, n)


def time_colors(times, cmap: str = "viridis") -> list:
    """One colour per time, early to late along ``cmap`` (the figures' key to the times)."""
    from matplotlib import colormaps

    times = np.asarray(times, float)
    span = float(np.ptp(times)) if times.size > 1 else 1.0
    frac = (times - times.min()) / span if span > 0 else np.zeros_like(times)
    return [colormaps[cmap](0.1 + 0.75 * f) for f in frac]


def region_boundaries(geo, t=None) -> list:
    """One closed ``(n, 2)`` polyline per member of ``F`` (at time ``t`` if it moves)."""
    if geo.moving:
        return [m.boundary_points(t, 400) for m in geo.members]
    return [m.boundary_points(400) for m in geo.members]


def path_trace(geo, t_end: float) -> np.ndarray:
    """The desired path's trace: one lap of a closed world path, else ``[0, t_end]``."""
    if getattr(geo.path, "closed", False):
        return geo.path.sample(2000)
    return geo.path.position(np.linspace(0.0, t_end, 2000))


def draw_region(ax, problem, times=None, *, t_end: float | None = None):
    """Shade ``F`` (every region of it) and draw the desired path ``x_d``.

    A moving ``F`` is drawn at each of ``times`` (default :func:`region_times` over
    ``[0, t_end]``): faded, its edge in the time's colour (:func:`time_colors`) and labelled
    with the time. A static ``F`` ignores ``times``. Returns the times drawn (``None`` for a
    static ``F``).
    """
    from matplotlib.patches import Polygon as Patch

    pb = as_problem(problem)
    geo = pb.geometry
    t_end = float(pb.scenario.simulation.duration if t_end is None else t_end)
    if not geo.moving:
        for k, pts in enumerate(region_boundaries(geo)):
            ax.add_patch(Patch(pts, closed=True, color="0.85", zorder=0,
                               label="feedback region F" if k == 0 else None))
        times = None
    else:
        times = region_times(pb, t_end) if times is None else np.asarray(times, float)
        for n, (tk, col) in enumerate(zip(times, time_colors(times))):
            for k, pts in enumerate(region_boundaries(geo, tk)):
                ax.add_patch(Patch(pts, closed=True, facecolor=(*col[:3], 0.10),
                                   edgecolor=col, lw=1.0, zorder=0,
                                   label="feedback region F(t)" if n == k == 0 else None))
                top = pts[np.argmax(pts[:, 1])]
                ax.annotate(f"t = {tk:.3g} s", top, xytext=(0, 2), textcoords="offset points",
                            ha="center", va="bottom", fontsize=6, color=col)
    pts = path_trace(geo, t_end)
    ax.plot(pts[:, 0], pts[:, 1], "k--", lw=0.8, label="desired path $x_d$")
    ax.set_aspect("equal")
    ax.set_xlabel("x (m)")
    ax.set_ylabel("y (m)")
    return times


MOVING_FRAMES = ("world", "region")
"""The frames :func:`plot_moving_region` draws in."""


def _run_series(run, problem):
    """``(problem, t, reference positions, vehicle positions or None, design name)`` of a
    closed-loop log or a plan, on the run's own time grid."""
    if hasattr(run, "xbar"):                       # a SimLog
        pb = as_problem(problem if problem is not None else run.policy.problem)
        i, j = pb.geometry.position
        return (pb, np.asarray(run.t, float), run.xbar[:, [i, j]], run.x[:, [i, j]],
                getattr(run.policy, "name", ""))
    pb = as_problem(problem if problem is not None else run.problem)   # a Plan
    i, j = pb.geometry.position
    t = np.linspace(0.0, run.duration, 4000)
    return pb, t, run.reference(t)[0][:, [i, j]], None, run.design


def plot_moving_region(run, problem=None, times=None, ax=None, *, frame: str = "world",
                       title=None):
    """``F`` at several times with the reference and the vehicle at those same times.

    ``run`` is a closed-loop run (the fields of ``sim.SimLog``: the reference ``xbar`` and the
    true state ``x``) or a :class:`planner.Plan` (its reference only). ``F`` is drawn at
    each of ``times`` (default :func:`region_times` over the run), faded and labelled; the
    reference's and the vehicle's trajectories are drawn whole, and their positions at those
    times marked in the time's colour (circle: the reference; triangle: the vehicle).
    ``frame="region"`` draws the same in the frame of a single moving region, where ``F``
    stands still (``F0``) and a world path moves. A static ``F`` is drawn as by
    :func:`draw_region`, with the times marked. Returns the axes.

    Examples
    --------
    >>> import warnings
    >>> from planner import plan
    >>> with warnings.catch_warnings():    # the paper's plan is not certified on carrier
    ...     warnings.simplefilter("ignore")
    ...     p = plan("carrier", design="smootherstep", cycles=1)
    >>> ax = plot_moving_region(p, ax=new_figure()[1][0, 0])
    >>> [t.get_text() for t in ax.texts][:2], len(ax.texts)
    (['t = 0 s', 't = 1.32 s'], 5)
    """
    if frame not in MOVING_FRAMES:
        raise ValueError(f"frame = {frame!r}: allowed: "
                         + ", ".join(map(repr, MOVING_FRAMES)))
    pb, t, ref, veh, name = _run_series(run, problem)
    geo = pb.geometry
    times = region_times(pb, float(t[-1])) if times is None else np.asarray(times, float)
    fig, ax = _axes(ax, figsize=(5.5, 5.5))
    if frame == "region":
        from matplotlib.patches import Polygon as Patch

        if not geo.moving or len(geo.members) != 1:
            raise ValueError("frame = 'region' needs a single moving region: this scenario's "
                             f"F is {'static' if not geo.moving else 'a moving union'}")
        F = geo.region
        to_body = lambda p, tt: F.to_body(p, tt)  # noqa: E731
        ax.add_patch(Patch(F.region.boundary_points(400), closed=True, color="0.85", zorder=0,
                           label="feedback region F (its own frame)"))
        g = to_body(geo.path.position(t), t)
        ax.plot(g[:, 0], g[:, 1], "k--", lw=0.6, alpha=0.6, label="desired path $x_d$")
        ref = to_body(ref, t)
        veh = None if veh is None else to_body(veh, t)
        ax.set_aspect("equal")
        ax.set_xlabel("x in F's frame (m)")
        ax.set_ylabel("y in F's frame (m)")
    else:
        draw_region(ax, pb, times, t_end=float(t[-1]))
    ax.plot(ref[:, 0], ref[:, 1], color=COLORS.get(name, "C0"), lw=1.0,
            label=rf"reference $\bar x_d$ ({name})" if name else r"reference $\bar x_d$")
    if veh is not None:
        ax.plot(veh[:, 0], veh[:, 1], color="k", lw=0.6, alpha=0.7, label="vehicle $x$")
    k = np.clip(np.searchsorted(t, times), 0, t.size - 1)
    for n, col in zip(k, time_colors(times)):
        ax.plot(*ref[n], "o", ms=6, mfc=col, mec="k", mew=0.6, zorder=5)
        if veh is not None:
            ax.plot(*veh[n], "^", ms=6, mfc=col, mec="k", mew=0.6, zorder=5)
    ax.plot([], [], "o", mfc="w", mec="k", label="reference at the times of F")
    if veh is not None:
        ax.plot([], [], "^", mfc="w", mec="k", label="vehicle at the times of F")
    ax.set_title(title or f"{pb.name}: {name}" + (" in F's frame" if frame == "region" else ""))
    outside_legend(ax, fontsize=6)
    return ax


def plot_plan(plan, ax=None):
    """A plan's reference over ``F`` and the path."""
    title = (f"{plan.scenario.name}: {plan.design} plan, on path "
             f"{100 * plan.on_path_share:.0f}%")
    if plan.problem.geometry.moving:
        return plot_moving_region(plan, ax=ax, title=title)
    fig, ax = _axes(ax, figsize=(5, 5))
    draw_region(ax, plan.problem)
    t = np.linspace(0.0, plan.duration, 4000)
    pos = plan.trajectory.position(t)
    ax.plot(pos[:, 0], pos[:, 1], color=COLORS.get(plan.design, "C0"), lw=1.2,
            label=rf"reference $\bar x_d$ ({plan.design})")
    ax.set_title(title)
    outside_legend(ax)
    return ax


PLAN_KINDS = ("plan", "V", "z", "errors")
"""What :meth:`planner.Plan.plot` draws: the plan view, or the certificate's worst-case bounds
over time (``Vbar``, ``sqrt(2 Vbar)``, ``E1`` and ``E2``)."""


def plot_plan_bounds(plan, kind: str = "V", ax=None, *, title=None):
    """A plan's certified worst-case bounds against time: ``Vbar(t)`` with ``V_M`` and
    ``V_T`` (``kind="V"``), ``sqrt(2 Vbar)`` (``"z"``), or ``E1(t)`` and ``E2(t)``
    (``"errors"``); the switches dotted."""
    from .certificate import phase_intervals

    if kind not in PLAN_KINDS[1:]:
        raise ValueError(f"kind = {kind!r}: allowed: " + ", ".join(map(repr, PLAN_KINDS)))
    pb, cert = plan.problem, plan.certificate
    fig, ax = _axes(ax, figsize=(7, 3))
    if kind == "errors":
        ax.semilogy(cert.t, np.maximum(cert.E1, 1e-9), label=r"$E_1 \geq \|e_1\|$")
        ax.semilogy(cert.t, np.maximum(cert.E2, 1e-9), label=r"$E_2 \geq \|e_2\|$")
        ax.set_ylabel("error bound (m)")
    else:
        scale = (lambda v: np.sqrt(2 * v)) if kind == "z" else (lambda v: v)
        name = r"\sqrt{2\bar V}" if kind == "z" else r"\bar V"
        ax.semilogy(cert.t, np.maximum(scale(cert.Vbar), 1e-12), color="k", lw=0.8,
                    label=rf"${name}(t)$")
        ax.axhline(scale(pb.V_M), color="r", ls="--", lw=1, label="$V_M$" if kind == "V"
                   else r"$\sqrt{2V_M}$")
        ax.axhline(scale(pb.V_T), color="g", ls="--", lw=1, label="$V_T$" if kind == "V"
                   else r"$\sqrt{2V_T}$")
        ax.set_ylabel(r"$\bar V$ (m$^2$)" if kind == "V" else r"$\sqrt{2\bar V}$ (m)")
    for k, (_, a, _b) in enumerate(phase_intervals(plan.trajectory)[1:]):
        ax.axvline(a, color="0.6", lw=0.5, ls=":", label="phase switch" if k == 0 else None)
    ax.set_xlabel("t (s)")
    verdict = "certified" if cert.passed else "NOT certified"
    ax.set_title(title or f"{plan.scenario.name}: {plan.design} plan's worst-case bounds "
                          f"({verdict})")
    outside_legend(ax)
    return ax


LOG_KINDS = ("trajectory", "V", "z", "errors")
"""What :meth:`sim.SimLog.plot` draws: the planar trajectory over ``F``, ``V(t)``, ``||z(t)||``
or ``||e1(t)||`` and ``||e2(t)||``."""


def plot_log(log, kind: str = "trajectory", ax=None, *, title=None):
    """One closed-loop run (:class:`sim.SimLog`) by ``kind`` (:data:`LOG_KINDS`)."""
    draw = {"trajectory": plot_trajectory, "V": plot_lyapunov, "z": plot_z,
            "errors": plot_errors}
    if kind not in draw:
        raise ValueError(f"kind = {kind!r}: allowed: " + ", ".join(map(repr, LOG_KINDS)))
    return draw[kind](log, log.policy.problem, ax, title=title)


def plot_trajectory(log, problem, ax=None, *, title=None):
    """Planar path: ``F`` shaded, the reference and the true state (a moving ``F``:
    :func:`plot_moving_region`)."""
    pb = as_problem(problem)
    if pb.geometry.moving:
        return plot_moving_region(log, pb, ax=ax,
                                  title=title or f"{pb.name}: {getattr(log.policy, 'name', '')}")
    fig, ax = _axes(ax, figsize=(5, 5))
    draw_region(ax, pb)
    i, j = pb.geometry.position
    name = getattr(log.policy, "name", "")
    ax.plot(log.xbar[:, i], log.xbar[:, j], color=COLORS.get(name, "C0"), lw=1.0,
            label=r"reference $\bar x_d$")
    ax.plot(log.x[:, i], log.x[:, j], color="k", lw=0.6, alpha=0.8, label="true state $x$")
    ax.set_title(title or f"{pb.name}: {name}")
    outside_legend(ax)
    return ax


SWITCH_LABELS = {"stable": "stable phase starts", "excursion": "excursion starts"}
"""The legend's words for the switch lines of the time plots (dash-dot, dotted)."""


def _switch_lines(ax, log):
    seen = set()
    for ts, kind in log.switches:
        if kind != "check":     # checkpoints within a stable phase are not phase switches
            ax.axvline(ts, color="0.6", lw=0.5, ls="-." if kind == "stable" else ":",
                       label=None if kind in seen else SWITCH_LABELS.get(kind, kind))
            seen.add(kind)


def plot_z(log, problem, ax=None, *, title=None):
    """``||z(t)||`` with ``sqrt(2 V_M)`` and ``sqrt(2 V_T)`` dashed and the switches marked."""
    pb = as_problem(problem)
    fig, ax = _axes(ax, figsize=(7, 3))
    ax.semilogy(log.t, np.maximum(log.z, 1e-8), color="k", lw=0.8, label=r"$\|z(t)\|$")
    ax.axhline(np.sqrt(2 * pb.V_M), color="r", ls="--", lw=1,
               label=r"$\sqrt{2V_M}$")
    ax.axhline(np.sqrt(2 * pb.V_T), color="g", ls="--", lw=1,
               label=r"$\sqrt{2V_T}$")
    _switch_lines(ax, log)
    ax.set_xlabel("t (s)")
    ax.set_ylabel(r"$\|z\|$ (m)")
    ax.set_title(title or "composite error")
    outside_legend(ax)
    return ax


def plot_lyapunov(log, problem, ax=None, *, title=None):
    """``V(t)`` with ``V_M`` and ``V_T`` dashed, switches and true crossings marked."""
    pb = as_problem(problem)
    fig, ax = _axes(ax, figsize=(7, 3))
    ax.semilogy(log.t, np.maximum(log.V, 1e-12), color="k", lw=0.8, label=r"$V_\sigma(t)$")
    ax.axhline(pb.V_M, color="r", ls="--", lw=1, label="$V_M$")
    ax.axhline(pb.V_T, color="g", ls="--", lw=1, label="$V_T$")
    _switch_lines(ax, log)
    if log.crossings:
        tc = [t for t, _ in log.crossings]
        ax.plot(tc, np.full(len(tc), pb.V_M * 2), "|", color="tab:purple", ms=6, ls="none",
                label=r"$x$ crosses $\partial F$")
    ax.set_xlabel("t (s)")
    ax.set_ylabel(r"$V$ (m$^2$)")
    ax.set_title(title or "Lyapunov-like function")
    outside_legend(ax)
    return ax


def plot_errors(log, problem=None, ax=None, *, title=None):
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
    outside_legend(ax)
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


def plot_share_sweep(sweep, ax=None, *, title=None):
    """On-path share of each design's offline plan against the speed limit, with upper bounds.

    ``sweep`` has the fields of ``dwellplan.studies.Sweep``: ``vmax``, ``share`` (design ->
    shares, NaN where no certified plan), ``bound`` and optionally ``transit_bound``.
    """
    _, ax = _axes(ax, figsize=(6, 4))
    v = np.asarray(sweep.vmax, float)
    for name, share in sweep.share.items():
        ax.plot(v, share, "o-", color=COLORS.get(name, None), label=f"{name} (certified plan)")
    ax.plot(v, sweep.bound, "k--", lw=1, label="upper bound, any certified plan")
    transit = getattr(sweep, "transit_bound", None)
    if transit is not None:
        ax.plot(v, transit, "k:", lw=1, label="transit-only bound (distance / $v_{max}$)")
    ax.set_xlabel(r"speed limit $v_{max}$ (m/s)")
    ax.set_ylabel("on-path share")
    ax.set_ylim(0, 1)
    ax.set_title(title or f"on-path share against the speed limit "
                          f"($a_{{max}}$ = {sweep.amax:.3g} m/s$^2$)")
    ax.legend(loc="upper left", fontsize=7)
    return ax


def plot_tracking_front(front, disturbance, ax=None, *, title=None):
    """Closed-loop (solid) and certified (dashed) tracked share against the tolerance, for each
    design and objective of a front under one disturbance.

    ``front`` has the fields of ``dwellplan.studies.TrackingFront``: ``points`` (each with
    ``design``, ``objective``, ``disturbance``) and ``curve(design, objective, disturbance,
    figure)``.
    """
    _, ax = _axes(ax, figsize=(6, 4))
    keys = dict.fromkeys((p.design, p.objective, getattr(p, "error_model", None))
                         for p in front.points if p.disturbance == disturbance)
    styles = ("o", "s", "^", "v", "D")
    for (design, objective, model), marker in zip(keys, styles):
        label = design if design == "smootherstep" else f"{design}, {objective} objective"
        if model:
            label += f" ({model})"
        color = (COLORS.get(design) if objective == "on-path"
                 else "tab:red" if model == "learned" else "tab:green")
        kw = {"error_model": model} if model else {}
        tol, closed = front.curve(design, objective, disturbance, "tracked_share", **kw)
        _, cert = front.curve(design, objective, disturbance, "certified_tracked_share", **kw)
        line, = ax.plot(tol, closed, marker + "-", color=color, label=f"{label}: closed loop")
        ax.plot(tol, cert, marker + "--", color=line.get_color(), mfc="none",
                label=f"{label}: certified")
    ax.set_xlabel("tolerance (m)")
    ax.set_ylabel("tracked share")
    ax.set_ylim(0, 1)
    ax.set_title(title or f"tracked share against the tolerance ({disturbance} disturbance)")
    ax.legend(loc="upper left", fontsize=7)
    return ax


def plot_learning(samples, dbar, ax=None, *, met=None, title=None):
    """The learned error model over a run: the rate fitted at each re-entry (dots), its
    forgetting-weighted estimate and the rate planned with after it (steps), the worst case
    ``dbar`` and, if given, the rate the run met (``met``: a number, or ``(t, rate)`` arrays).

    ``samples``: :class:`planner.learning.RateSample` records (``policy.learner.samples``).
    """
    _, ax = _axes(ax, figsize=(6, 3.5))
    t = np.array([s.t_entry for s in samples], float)
    if len(t):
        ax.plot(t, [s.rate for s in samples], "o", color="tab:gray", ms=4,
                label="fitted at a re-entry")
        ax.step(np.r_[0.0, t], np.r_[dbar, [s.estimate for s in samples]], where="post",
                color="tab:blue", label="estimate")
        ax.step(np.r_[0.0, t], np.r_[dbar, [s.planned for s in samples]], where="post",
                color="tab:red", label="planned (estimate + margin)")
    ax.axhline(dbar, color="k", ls="--", lw=1, label="worst case dbar")
    if met is not None:
        if np.ndim(met) == 0:
            ax.axhline(float(met), color="tab:green", ls=":", label="met")
        else:
            ax.plot(*met, ":", color="tab:green", label="met")
    ax.set_xlabel("t (s)")
    ax.set_ylabel("drift rate (m/s)")
    ax.set_ylim(bottom=0)
    ax.set_title(title or "the learned drift rate of the position error")
    ax.legend(loc="upper right", fontsize=7)
    return ax


def _edges(groups, ref, bins, discrete):
    pooled = np.concatenate([np.asarray(s, float) for s in groups if len(s)] or [np.zeros(1)])
    if ref is not None:
        pooled = np.append(pooled, ref)
    if discrete:
        lo, hi = int(np.floor(pooled.min())), int(np.ceil(pooled.max()))
        return np.arange(lo - 0.5, hi + 1.5)
    lo, hi = float(pooled.min()), float(pooled.max())
    pad = 0.05 * (hi - lo) if hi > lo else 0.5 * max(abs(lo), 1e-3)
    return np.linspace(lo - pad, hi + pad, bins + 1)


def plot_samples(samples, ax=None, *, xlabel, ref=None, ref_label=None, bins=15,
                 discrete=False, edges=None, title=None):
    """Overlaid step histograms of labelled samples (label -> values), sharing their bins.

    A label that names a design takes its colour. ``ref`` draws a dashed vertical line (a
    limit); ``discrete`` centres the bins on integers.
    """
    _, ax = _axes(ax, figsize=(5, 3.2))
    if edges is None:
        edges = _edges(list(samples.values()), ref, bins, discrete)
    for n, (label, s) in enumerate(samples.items()):
        s = np.asarray(s, float)
        if s.size:
            ax.hist(s, bins=edges, histtype="step", lw=1.5, color=COLORS.get(label, f"C{n}"),
                    label=f"{label} ({s.size})")
    if ref is not None:
        ax.axvline(ref, color="r", ls="--", lw=1, label=ref_label)
    ax.set_xlabel(xlabel)
    ax.set_ylabel("count")
    if title:
        ax.set_title(title)
    ax.legend(loc="best", fontsize=7)
    return ax


def plot_monte_carlo(mc, key, *, xlabel, ref=None, ref_label=None, axes=None, bins=15,
                     discrete=False, title=None):
    """Histograms of one Monte Carlo quantity, one panel per disturbance, designs overlaid.

    ``mc`` has the interface of ``dwellplan.studies.MonteCarlo``: ``designs``,
    ``disturbances`` and ``values(key, design, disturbance)``. ``ref`` draws a dashed
    vertical line (a limit: 1 for ``V / V_M``, 0 for a margin). All panels share their bins.
    Returns the axes.
    """
    kinds = list(mc.disturbances)
    if axes is None:
        import matplotlib.pyplot as plt

        _, axes = plt.subplots(1, len(kinds), figsize=(5 * len(kinds), 3.2), squeeze=False)
        axes = axes.ravel()
    samples = {k: {d: mc.values(key, d, k) for d in mc.designs} for k in kinds}
    edges = _edges([s for g in samples.values() for s in g.values()], ref, bins, discrete)
    for ax, k in zip(axes, kinds):
        plot_samples(samples[k], ax, xlabel=xlabel, ref=ref, ref_label=ref_label, edges=edges,
                     title=title.format(disturbance=k) if title else f"{k} disturbance")
    return axes


def plot_dwell_times(series, ax=None, *, cap=None, cap_label=None, title=None):
    """Max and min dwell time of each cycle for several sources (designs, the paper's table).

    ``series``: label -> an object with ``max`` and ``min`` lists of dwell times (s), such as
    ``dwellplan.studies.DwellTimes``. Max dwells are filled markers, min dwells open ones;
    ``cap`` draws a dashed line (a bound on the max dwell).
    """
    _, ax = _axes(ax, figsize=(7, 3.5))
    for n, (label, dw) in enumerate(series.items()):
        color = "k" if label == "paper" else COLORS.get(label, f"C{n}")
        mx, mn = np.asarray(dw.max, float), np.asarray(dw.min, float)
        ax.plot(np.arange(1, mx.size + 1), mx, "o-", color=color, ms=5,
                label=f"{label}: max dwell (mean {np.mean(mx):.3g} s)" if mx.size else None)
        ax.plot(np.arange(1, mn.size + 1), mn, "s--", color=color, ms=5, mfc="none",
                label=f"{label}: min dwell (mean {np.mean(mn):.3g} s)" if mn.size else None)
    if cap is not None:
        ax.axhline(cap, color="r", ls="--", lw=1, label=cap_label)
    ax.set_xlabel("cycle")
    ax.set_ylabel("dwell time (s)")
    ax.set_ylim(bottom=0)
    ax.set_title(title or "dwell times per cycle")
    ax.legend(loc="center right", fontsize=7)
    return ax


def plot_drift_field(problem, ax=None, *, t: float = 0.0, n: int = 17, margin: float = 0.5):
    """The drift's position components as arrows on a grid over ``F`` and the path, at time
    ``t`` (the other state components at the start's values); draw it first, under a
    trajectory."""
    pb = as_problem(problem)
    _, ax = _axes(ax, figsize=(5, 5))
    sy = pb.scenario.system
    i, j = pb.geometry.position
    pts = pb.scenario.shapes.samples[1]
    if pb.geometry.moving:     # the box of F at the times a figure draws it, and the path's
        edge = np.vstack([b for tk in region_times(pb) for b in region_boundaries(pb.geometry, tk)]
                         + [path_trace(pb.geometry, pb.scenario.simulation.duration)])
        boxes = [np.r_[edge.min(0), edge.max(0)]]
    else:
        boxes = [m.bounding_box() for m in pb.geometry.members]
    lo = np.minimum(pts.min(0), np.min([b[:2] for b in boxes], 0)) - margin
    hi = np.maximum(pts.max(0), np.max([b[2:] for b in boxes], 0)) + margin
    X, Y = np.meshgrid(np.linspace(lo[0], hi[0], n), np.linspace(lo[1], hi[1], n))
    states = np.tile(np.asarray(sy.x0, float), (X.size, 1))
    states[:, i], states[:, j] = X.ravel(), Y.ravel()
    f = sy.f_values(states, t)
    ax.quiver(X, Y, f[:, i].reshape(X.shape), f[:, j].reshape(X.shape), color="tab:green",
              alpha=0.45, zorder=0, label=f"drift f(x, t = {t:g} s)")
    return ax


def plot_growth_laws(problem, ax=None, *, horizon: float | None = None):
    """``Vbar`` outside ``F`` from the exit state under the tight method's two growth laws and
    the paper's bound, with ``V_M`` and each law's max dwell."""
    pb = as_problem(problem)
    _, ax = _axes(ax, figsize=(6, 3.5))
    E = pb.exit_state()
    laws = [("tight, one-sided (mu)", pb.tight.with_growth("one-sided")),
            ("tight, Lipschitz (c)", pb.tight.with_growth("lipschitz")),
            ("paper (Theorem 1)", pb.bound_model("paper"))]
    dwells = [float(bm.max_dwell(*E)) for _, bm in laws]
    s = np.linspace(0.0, horizon or 1.15 * max(dwells), 400)
    for n, ((label, bm), dw) in enumerate(zip(laws, dwells)):
        ax.plot(s, bm.V(*bm.grow(E[0], E[1], s)), color=f"C{n}",
                label=f"{label}: max dwell {dw:.3g} s")
        ax.axvline(dw, color=f"C{n}", ls=":", lw=1)
    ax.axhline(pb.V_M, color="r", ls="--", lw=1, label="$V_M$")
    ax.set_ylim(0, 1.3 * pb.V_M)
    ax.set_xlabel("time outside F (s)")
    ax.set_ylabel(r"$\bar V$")
    ax.set_title(f"{pb.name}: c = {pb.scenario.lipschitz:.3g}, mu = {pb.scenario.one_sided:.3g}")
    ax.legend(fontsize=7, loc="lower right")
    return ax
