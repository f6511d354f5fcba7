"""The figures of docs/DESIGN.md, section 8, from closed-loop runs (logs or online tallies)."""

from __future__ import annotations

import bisect
import math
from dataclasses import dataclass, field, fields

import numpy as np

from planner.kinematics import blend_state, sigma
from planner.problem import as_problem
from planner.records import ItemAccess
from planner.reference import curve_sample, curve_table

__all__ = ["FIGURES", "TIMED", "SOLVE_PERCENTILE", "RunFigures", "Violations", "figures",
           "average", "average_figures", "certified_tracked_time", "solve_times",
           "cycle_crossings", "crossings_per_cycle", "violations", "violations_of",
           "reference_peaks", "Tally", "figures_from_tally"]


@dataclass(frozen=True)
class RunFigures(ItemAccess):
    """The figures of docs/DESIGN.md, section 8, of one closed-loop run (or averaged).

    Attributes
    ----------
    on_path_share : float
        Time the reference is on ``g`` over the mission time.
    tracked_share : float
        Share of the samples with the true position within the tolerance of ``g(t)``
        (``design.tolerance``).
    certified_tracked_share : float
        Share of the mission in which the reference is on ``g`` and the worst-case bound on
        the position error (the tight bounds grown from the errors measured at the excursion's
        start) is within the tolerance: what the plan guarantees of the vehicle.
    out_in_ratio : float
        Average max dwell over average min dwell (scheduled).
    avg_max_dwell_s, avg_min_dwell_s : float
        Scheduled excursion and stable durations completed in the run (s).
    time_out_per_cycle_s, time_in_per_cycle_s : float
        Time of the true state outside and inside ``F`` per cycle (s).
    max_z_norm, max_V : float
        Largest ``||z||`` and ``V`` from the first true exit on.
    crossings_per_cycle : float
        True-state boundary crossings per cycle.
    violations : int
        ``V > V_M`` intervals, early exits and late entries (:class:`Violations`).
    peak_speed, peak_accel : float
        Continuous peaks of the reference's position part.
    solve_ms_median : float
        Median planning time of the run's solves (ms): each switch's solve and its replans
        (``ExcursionRecord.solve_ms`` and ``.replans`` of the schedule); 0 without any.
        Averaged over runs (:func:`average`), the median of all the runs' solves pooled.
    solve_ms_p95 : float
        The same solves' 95th percentile (ms; :data:`SOLVE_PERCENTILE`, ``numpy.percentile``'s
        linear interpolation); 0 without any. Averaged over runs, the pooled solves'
        percentile (:func:`average`).
    fallbacks : int
        Switches at which the NLP found no certified plan and a certified fallback flew
        instead (``len(policy.fallbacks)``: :mod:`planner.nlp.fallback`; summed over runs).
        A safety net, not a result: 0 for a design that plans every switch itself.
    solve_times_ms : tuple of float or None
        The run's solve times themselves (ms, in schedule order), which :func:`average` pools;
        not a figure (not in :data:`FIGURES`, ``as_dict`` or comparisons), ``None`` where they
        were not carried (figures built from a report's numbers).

    Examples
    --------
    >>> from planner import SmootherstepPolicy
    >>> from sim import simulate
    >>> log, = simulate("paper-simulation", SmootherstepPolicy, duration=3.0)
    >>> f = figures(log, "paper-simulation")
    >>> f.violations, 0 < f.on_path_share < 1, f.as_dict()["violations"]
    (0, True, 0)
    """

    on_path_share: float
    tracked_share: float
    certified_tracked_share: float
    out_in_ratio: float
    avg_max_dwell_s: float
    avg_min_dwell_s: float
    time_out_per_cycle_s: float
    time_in_per_cycle_s: float
    max_z_norm: float
    max_V: float
    crossings_per_cycle: float
    violations: int
    peak_speed: float
    peak_accel: float
    solve_ms_median: float
    solve_ms_p95: float
    fallbacks: int = 0
    solve_times_ms: tuple | None = field(default=None, repr=False, compare=False)

    def as_dict(self) -> dict:
        """The figures by name, in report order (JSON-ready; without ``solve_times_ms``)."""
        return {k: getattr(self, k) for k in FIGURES}


FIGURES = tuple(f.name for f in fields(RunFigures) if f.name != "solve_times_ms")
"""Names of the figures, in report order."""

TIMED = ("solve_ms_median", "solve_ms_p95")
"""The wall-clock figures: the only ones that differ between two runs of the same seed."""

SOLVE_PERCENTILE = 95.0
"""The percentile of ``solve_ms_p95``."""

_MAXIMA = ("max_z_norm", "max_V", "peak_speed", "peak_accel")
_SUMS = ("violations", "fallbacks")


@dataclass(frozen=True)
class Violations(ItemAccess):
    """Violations of the guarantees in one run, by kind.

    Attributes
    ----------
    V_M : int
        Intervals after the first exit where ``V > V_M``.
    early_exit : int
        True exits from a stay in ``F`` during which ``V`` never fell to ``V_T``.
    late_entry : int
        True excursions longer than the max dwell of the tight bound from the errors at the
        true exit (the most permissive valid bound).

    Examples
    --------
    >>> from planner import SmootherstepPolicy
    >>> from sim import simulate
    >>> log, = simulate("paper-simulation", SmootherstepPolicy, duration=3.0)
    >>> violations(log, "paper-simulation").total
    0
    """

    V_M: int = 0
    early_exit: int = 0
    late_entry: int = 0

    @property
    def total(self) -> int:
        return self.V_M + self.early_exit + self.late_entry


def _excursions(schedule, T):
    """Scheduled excursions that start within the run: ``(t0, t1)``."""
    return [(r.t0, r.t0 + r.duration) for r in schedule if r.kind == "excursion" and r.t0 < T]


def crossings_per_cycle(schedule, crossing_times, t_end: float) -> list[int]:
    """True-state crossings in each cycle (an excursion and the stable phase that follows),
    from the schedule and the times of the crossings; only cycles completed by ``t_end``."""
    starts = [a for a, _ in _excursions(schedule, t_end)]
    return [sum(1 for tc in crossing_times if a <= tc < b) for a, b in zip(starts, starts[1:])]


def cycle_crossings(log) -> list[int]:
    """True-state crossings in each completed cycle of a logged run."""
    return crossings_per_cycle(log.policy.schedule, [tc for tc, _ in log.crossings],
                               float(log.t[-1]))


def _late_entries(exits, allowed, entries, t_end: float, dt: float) -> int:
    """Excursions of the true state longer than their allowed max dwell (+ 2 steps)."""
    late = 0
    for tc, a in zip(exits, allowed):
        i = bisect.bisect_right(entries, tc)          # the first entry after the exit
        spent = (entries[i] if i < len(entries) else t_end) - tc
        if spent > float(a) + 2 * dt:
            late += 1
    return late


# -- the reference's peaks -----------------------------------------------------------------------
def _segment_table(references, t_end: float):
    """Segments of the references starting by ``t_end``, as arrays (one entry per segment):
    owner, start time, duration, last fraction within ``[0, t_end]``, start anchor (path?,
    depth), end anchor (path?, depth), end slopes, region member."""
    segs, owner = [], []
    for i, ref in enumerate(references):
        kept = [s for s in ref.segments if s.t0 <= t_end]
        segs += kept
        owner += [i] * len(kept)
    if not segs:
        return None
    t0 = np.array([s.t0 for s in segs], float)
    T = np.array([s.t1 for s in segs], float) - t0
    curved, coef = curve_table(segs)
    # PATH (None) becomes nan; a curve's anchors are not used
    start = np.array([np.nan if s.start is None or c else s.start for s, c in zip(segs, curved)],
                     float)
    end = np.array([np.nan if s.end is None or c else s.end for s, c in zip(segs, curved)],
                   float)
    s0 = np.array([getattr(s, "slope0", 0.0) for s in segs], float)
    s1 = np.array([getattr(s, "slope1", 0.0) for s in segs], float)
    member = np.array([getattr(s, "member", 0) for s in segs], int)
    a_path, b_path = np.isnan(start), np.isnan(end)
    return (np.array(owner, int), t0, T, np.minimum(1.0, (t_end - t0) / T),
            a_path, np.where(a_path, 0.0, start), b_path, np.where(b_path, 0.0, end), s0, s1,
            member, curved, coef)


def _speed_accel(geo, seg, r):
    """Speed and acceleration norms of the position part of blends at fractions ``r``."""
    _, t0, T, _, a_path, a_depth, b_path, b_depth, s0, s1, member, curved, coef = seg
    t = t0 + r * T
    g = geo.path_state(t)
    frame = geo.frames(t, member, g).as_tuple()
    c = lambda a: a[:, None]  # noqa: E731
    A = (c(np.where(a_path, 1.0, 0.0)), c(a_depth))
    B = (c(np.where(b_path, 1.0, 0.0)), c(b_depth))
    sig = tuple(c(v) for v in sigma(r, s0, s1))
    _, vel, acc = blend_state(sig, c(T), frame, g, A, B)
    if np.any(curved):          # trajectories in the plane
        k = np.flatnonzero(curved)
        _, vel[k], acc[k] = curve_sample(coef[k], r[k] * T[k], T[k])
    return (np.sqrt(vel[:, 0] * vel[:, 0] + vel[:, 1] * vel[:, 1]),
            np.sqrt(acc[:, 0] * acc[:, 0] + acc[:, 1] * acc[:, 1]))


def _vertex(x0, x1, x2, f0, f1, f2):
    """Abscissa of the parabola's vertex through three points, kept within ``[x0, x2]``."""
    p, q = (x1 - x0) * (f1 - f2), (x1 - x2) * (f1 - f0)
    den = p - q
    num = (x1 - x0) * p - (x1 - x2) * q
    with np.errstate(divide="ignore", invalid="ignore"):
        xv = np.where(den != 0.0, x1 - 0.5 * num / den, x1)
    return np.clip(np.where(np.isfinite(xv), xv, x1), x0, x2)


def reference_peaks(references, t_end: float, *, coarse: int = 11, iterations: int = 3,
                    keep: float = 0.95):
    """Peak speed and acceleration of the position part of references over ``[0, t_end]``.

    Each segment is sampled at ``coarse`` points; on the segments whose coarse peak is within
    ``keep`` of their reference's coarse peak, the best sample and the best one of the other
    half of the segment (a blend's acceleration has two lobes) are refined by ``iterations``
    parabolic steps. The peaks of a blend are smooth, so the result is the continuous peak
    to about ``1e-7`` relative, at a few dozen evaluations per segment.

    Parameters
    ----------
    references : Reference or list of Reference
    t_end : float

    Returns
    -------
    (speed, accel) : floats for one reference, arrays for a list
    """
    one = not isinstance(references, (list, tuple))
    refs = [references] if one else list(references)
    tab = _segment_table(refs, t_end)
    if tab is None:
        return (0.0, 0.0) if one else (np.zeros(len(refs)), np.zeros(len(refs)))
    geo = refs[0].geometry
    owner, r_hi = tab[0], tab[3]
    S, Q = owner.size, coarse
    rr = r_hi[:, None] * np.linspace(0.0, 1.0, Q)[None, :]
    rep = tuple(np.repeat(c, Q, axis=0) for c in tab)
    values = [v.reshape(S, Q) for v in _speed_accel(geo, rep, rr.ravel())]
    result = []
    for which, f in enumerate(values):
        fmax = f.max(axis=1)
        peak_coarse = np.zeros(len(refs))
        np.maximum.at(peak_coarse, owner, fmax)
        sel = np.flatnonzero(fmax >= keep * peak_coarse[owner])
        fs, rs = f[sel], rr[sel]
        first = np.argmax(fs, axis=1)
        other = np.where(np.arange(Q)[None, :] < Q // 2, 1, 0) != (first[:, None] < Q // 2)
        second = np.argmax(np.where(other, fs, -np.inf), axis=1)
        cand = np.concatenate([first, second])
        rows = np.concatenate([np.arange(sel.size), np.arange(sel.size)])
        c = np.clip(cand, 1, Q - 2)
        x0, x1, x2 = (rs[rows, c + d] for d in (-1, 0, 1))
        f0, f1, f2 = (fs[rows, c + d] for d in (-1, 0, 1))
        sub = tuple(np.concatenate([col[sel], col[sel]]) for col in tab)
        best = np.maximum(f1, np.maximum(f0, f2))
        for _ in range(iterations):
            xv = _vertex(x0, x1, x2, f0, f1, f2)
            fv = _speed_accel(geo, sub, xv)[which]
            best = np.maximum(best, fv)
            up, left = fv > f1, xv < x1
            # keep a bracket around the best point: (x0, x1, x2) with x1 the best
            x0, x1, x2, f0, f1, f2 = (
                np.where(up, np.where(left, x0, x1), np.where(left, xv, x0)),
                np.where(up, xv, x1),
                np.where(up, np.where(left, x1, x2), np.where(left, x2, xv)),
                np.where(up, np.where(left, f0, f1), np.where(left, fv, f0)),
                np.where(up, fv, f1),
                np.where(up, np.where(left, f1, f2), np.where(left, f2, fv)))
        peak = peak_coarse.copy()
        np.maximum.at(peak, owner[sel[rows]], best)
        result.append(peak)
    speed, accel = result
    return (float(speed[0]), float(accel[0])) if one else (speed, accel)


# -- per-run tallies ------------------------------------------------------------------------------
@dataclass
class Tally:
    """What the figures need from the states of one run, gathered from a log or online.

    Attributes
    ----------
    steps : int
        Samples of the run (``N``); the mission lasts ``(N - 1) dt``.
    dt : float
    crossings : int
        True-state boundary crossings.
    exits : list of float
        Times of the true exits.
    exit_e1, exit_e2 : list of float
        ``||e1||`` and ``||e2||`` at the step before each exit.
    entries : list of float
        Times of the true entries.
    early_exits : int
        Exits from a stay in ``F`` during which ``V`` never fell to ``V_T`` (the min dwell not
        completed by the true state).
    vm_violations : int
        Intervals after the first exit where ``V > V_M``.
    max_V_after : float
        Largest ``V`` from the first exit on (``nan`` without exit).
    max_V_all : float
        Largest ``V`` of the run (needed only without exit; ``nan`` when accumulated online
        for a run that left ``F``).
    tracked_steps, in_steps, out_steps : int
        Samples within ``tol`` of ``g(t)``; steps (all but the last sample) inside/outside.
    crossing_times : list of float
        Times of all true crossings.
    """

    steps: int
    dt: float
    crossings: int = 0
    exits: list = field(default_factory=list)
    exit_e1: list = field(default_factory=list)
    exit_e2: list = field(default_factory=list)
    entries: list = field(default_factory=list)
    early_exits: int = 0
    vm_violations: int = 0
    max_V_after: float = math.nan
    max_V_all: float = 0.0
    tracked_steps: int = 0
    in_steps: int = 0
    out_steps: int = 0
    crossing_times: list = field(default_factory=list)

    @classmethod
    def from_log(cls, log, problem, *, tol: float | None = None) -> "Tally":
        """The tally of a stored run (tracked within ``tol``, default ``design.tolerance``)."""
        pb = as_problem(problem)
        tol = pb.design.tolerance if tol is None else tol
        t, V = log.t, log.V
        tally = cls(len(t), float(t[1] - t[0]))
        tally.crossings = len(log.crossings)
        dt = tally.dt
        k_of = lambda tc: min(len(t) - 1, int(round(tc / dt)))  # noqa: E731
        k_in = 0                                   # first step of the current stay in F
        for tc, kind in log.crossings:
            if kind == "out":
                k = max(0, k_of(tc) - 1)
                tally.exits.append(tc)
                tally.exit_e1.append(float(log.e1[k]))
                tally.exit_e2.append(float(log.e2[k]))
                if V[k_in:k + 1].min() > pb.V_T:   # V never fell to V_T in F
                    tally.early_exits += 1
            else:
                tally.entries.append(tc)
                k_in = k_of(tc)
        tally.crossing_times = [tc for tc, _ in log.crossings]
        if tally.exits:
            after = t >= tally.exits[0]
            above = after & (V > pb.V_M)
            tally.vm_violations = int(np.sum(above[1:] & ~above[:-1]) + (1 if above[0] else 0))
            tally.max_V_after = float(V[after].max())
        tally.max_V_all = float(V.max())
        P = list(pb.geometry.position)
        g = pb.geometry.path_state(t)[0]
        d = log.x[:, P] - g
        tally.tracked_steps = int(np.sum(np.sqrt(d[:, 0] * d[:, 0] + d[:, 1] * d[:, 1]) <= tol))
        tally.in_steps = int(np.sum(log.inside[:-1]))
        tally.out_steps = int(np.sum(~log.inside[:-1]))
        return tally


def _plan_figures(policy, T: float) -> dict:
    """The figures of the schedule and the reference (not of the states)."""
    sched = policy.schedule
    ex = [r.duration for r in sched if r.kind == "excursion" and r.t0 + r.duration <= T + 1e-9]
    st = [r.duration for r in sched if r.kind == "stable" and r.t0 + r.duration <= T + 1e-9]
    solve = solve_times(policy)
    avg_max = float(np.mean(ex)) if ex else math.nan
    avg_min = float(np.mean(st)) if st else math.nan
    return {"on_path_share": policy.reference.on_path_time(0.0, T) / T,
            "out_in_ratio": avg_max / avg_min if st and ex else math.nan,
            "avg_max_dwell_s": avg_max, "avg_min_dwell_s": avg_min,
            "cycles": max(1, len(_excursions(sched, T))),
            "solve_times_ms": solve, **_solve_stats(solve)}


def solve_times(policy) -> tuple:
    """The planning times of a run's solves (ms): each schedule record's ``solve_ms``, then
    every record's replans, as :class:`RunFigures` counts them."""
    sched = policy.schedule
    return tuple(float(r.solve_ms) for r in sched) + tuple(
        float(ms) for r in sched for ms in r.replans)


def _solve_stats(solve) -> dict:
    """``solve_ms_median`` and ``solve_ms_p95`` of solve times (0 without any)."""
    if not len(solve):
        return {"solve_ms_median": 0.0, "solve_ms_p95": 0.0}
    return {"solve_ms_median": float(np.median(solve)),
            "solve_ms_p95": float(np.percentile(solve, SOLVE_PERCENTILE))}


def certified_tracked_time(policy, problem, t_end: float, tol: float | None = None, *,
                           step: float = 1e-3) -> float:
    """Time within ``[0, t_end]`` that the reference is on ``g`` and the worst-case bound on
    the position error is within ``tol`` (default ``design.tolerance``).

    The bound is the tight reach ``E1 + E2`` grown (outside ``F``) from the errors measured at
    the start of each excursion, evaluated at the midpoints of ``step``-long pieces of the
    excursion's on-path segments.

    Examples
    --------
    >>> from planner import SmootherstepPolicy
    >>> from sim import simulate
    >>> log, = simulate("paper-simulation", SmootherstepPolicy, duration=6.0)
    >>> t = certified_tracked_time(log.policy, "paper-simulation", 6.0)
    >>> 0.0 < t <= log.policy.reference.on_path_time(0.0, 6.0)
    True
    """
    pb = as_problem(problem)
    tol = pb.design.tolerance if tol is None else float(tol)
    bm = pb.tight
    paths = [(s.t0, s.t1) for s in policy.reference.segments if s.phase == "path"]
    total = 0.0
    for r in policy.schedule:
        if r.kind != "excursion" or r.t0 >= t_end:
            continue
        end = min(r.t0 + r.duration, t_end)
        for a, b in paths:
            lo, hi = max(a, r.t0), min(b, end)
            if hi <= lo:
                continue
            n = max(1, int(math.ceil((hi - lo) / step)))
            s = lo + (np.arange(n) + 0.5) * ((hi - lo) / n) - r.t0
            reach = bm.reach(*bm.grow(r.e1, r.e2, s))
            total += (hi - lo) * float(np.mean(reach <= tol))
    return total


def _allowed(pb, tally):
    """Max dwell of the tight bound at each true exit (the most permissive valid bound)."""
    if not tally.exits:
        return np.zeros(0)
    return pb.tight.max_dwell(np.asarray(tally.exit_e1, float), np.asarray(tally.exit_e2, float))


def figures_from_tally(tally: Tally, policy, problem, *, allowed=None,
                       peaks=None, tol: float | None = None) -> RunFigures:
    """The section 8 figures of one run from its tally and its policy.

    Parameters
    ----------
    tally : Tally
    policy : Policy
    problem : Problem
    allowed : sequence of float, optional
        Max dwell at each exit (default: the tight bound's from the exit errors).
    peaks : (float, float), optional
        Peak speed and acceleration of the reference (default: :func:`reference_peaks`).
    tol : float, optional
        The tolerance of the certified tracked share (default ``design.tolerance``; the
        tally's own ``tracked_steps`` were counted at the tolerance it was made with).
    """
    pb = as_problem(problem)
    T = (tally.steps - 1) * tally.dt
    plan = _plan_figures(policy, T)
    allowed = _allowed(pb, tally) if allowed is None else allowed
    late = _late_entries(tally.exits, allowed, tally.entries, T, tally.dt)
    vs, va = peaks if peaks is not None else reference_peaks(policy.reference, T)
    cycles = plan["cycles"]
    maxV = tally.max_V_after if tally.exits else tally.max_V_all
    return RunFigures(
        on_path_share=plan["on_path_share"],
        tracked_share=tally.tracked_steps / tally.steps,
        certified_tracked_share=certified_tracked_time(policy, pb, T, tol) / T,
        out_in_ratio=plan["out_in_ratio"],
        avg_max_dwell_s=plan["avg_max_dwell_s"],
        avg_min_dwell_s=plan["avg_min_dwell_s"],
        time_out_per_cycle_s=float(tally.out_steps * tally.dt / cycles),
        time_in_per_cycle_s=float(tally.in_steps * tally.dt / cycles),
        max_z_norm=float(np.sqrt(2.0 * maxV)),
        max_V=float(maxV),
        crossings_per_cycle=tally.crossings / cycles,
        violations=int(tally.vm_violations + tally.early_exits + late),
        peak_speed=float(vs),
        peak_accel=float(va),
        solve_ms_median=plan["solve_ms_median"],
        solve_ms_p95=plan["solve_ms_p95"],
        fallbacks=len(getattr(policy, "fallbacks", ())),
        solve_times_ms=plan["solve_times_ms"])


# -- the public figures -------------------------------------------------------------------------
def violations_of(tally: Tally, problem) -> Violations:
    """The violations of one run by kind, from its tally (a log's or the Monte Carlo's)."""
    pb = as_problem(problem)
    late = _late_entries(tally.exits, _allowed(pb, tally), tally.entries,
                         (tally.steps - 1) * tally.dt, tally.dt)
    return Violations(tally.vm_violations, tally.early_exits, late)


def violations(log, problem) -> Violations:
    """Count the violations of the guarantees in one run, by kind (:class:`Violations`)."""
    pb = as_problem(problem)
    return violations_of(Tally.from_log(log, pb), pb)


def figures(log, problem, *, tol: float | None = None) -> RunFigures:
    """The section 8 figures of one run.

    Parameters
    ----------
    log : SimLog
    problem : Problem
    tol : float, optional
        Distance to ``g(t)`` that counts as tracking it (m), for the tracked shares; default
        ``design.tolerance``.

    Notes
    -----
    ``max_V`` and ``max_z_norm`` are taken from the first true exit on (over the whole run
    when the state never leaves ``F``). ``peak_speed`` and ``peak_accel`` are the continuous
    peaks of the reference over the mission (:func:`reference_peaks`).
    :func:`sim.montecarlo.montecarlo` gives the same figures without the log.

    Examples
    --------
    >>> from planner import SmootherstepPolicy
    >>> from sim import simulate
    >>> log, = simulate("paper-simulation", SmootherstepPolicy, duration=3.0)
    >>> figures(log, "paper-simulation").crossings_per_cycle >= 0
    True
    """
    pb = as_problem(problem)
    tol = pb.design.tolerance if tol is None else tol
    return figures_from_tally(Tally.from_log(log, pb, tol=tol), log.policy, pb, tol=tol)


def average(per_run) -> RunFigures:
    """Figures averaged over runs (``violations`` and ``fallbacks`` summed, maxima taken as
    maxima, the solve times pooled, the rest averaged over the runs where they are defined).

    ``solve_ms_median`` and ``solve_ms_p95`` are the median and the 95th percentile of every
    run's solves together (``solve_times_ms`` concatenated, carried on). Where some run does
    not carry its times (figures built from a report's numbers), they cannot be pooled:
    ``solve_ms_median`` is then the mean of the runs' medians and ``solve_ms_p95`` the worst
    run's p95 (the largest), and ``solve_times_ms`` is ``None``.

    Examples
    --------
    >>> from planner import SmootherstepPolicy
    >>> from sim import simulate
    >>> logs = simulate("paper-simulation", SmootherstepPolicy, seeds=[0, 1], duration=3.0)
    >>> per = [figures(lg, "paper-simulation") for lg in logs]
    >>> avg = average(per)
    >>> avg.peak_speed == max(f.peak_speed for f in per)
    True
    >>> pooled = per[0].solve_times_ms + per[1].solve_times_ms
    >>> avg.solve_ms_p95 == float(np.percentile(pooled, 95))
    True
    """
    per = list(per_run)
    out = {}
    for key in FIGURES:
        vals = [getattr(p, key) for p in per]
        if key in _SUMS:
            out[key] = int(sum(vals))
        elif key in _MAXIMA or key == "solve_ms_p95":     # the p95 unpooled: the worst run's
            out[key] = float(max(vals))
        else:
            vals = np.asarray(vals, float)
            out[key] = float(np.nanmean(vals)) if np.any(~np.isnan(vals)) else math.nan
    times = [p.solve_times_ms for p in per]
    if all(t is not None for t in times):
        pooled = tuple(ms for t in times for ms in t)
        out.update(_solve_stats(pooled), solve_times_ms=pooled)
    return RunFigures(**out)


def average_figures(logs, problem, **kw) -> RunFigures:
    """Figures of stored runs averaged over runs (see :func:`average`).

    Examples
    --------
    >>> from planner import SmootherstepPolicy
    >>> from sim import simulate
    >>> logs = simulate("paper-simulation", SmootherstepPolicy, seeds=[0, 1], duration=3.0)
    >>> average_figures(logs, "paper-simulation").violations
    0
    """
    pb = as_problem(problem)
    return average(figures(log, pb, **kw) for log in logs)
