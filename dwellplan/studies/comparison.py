"""The NLP against the paper's design: the speed sweep with its upper bound, the Monte Carlo runs
and their switch margins."""

from __future__ import annotations

import math
import time
from dataclasses import dataclass, field

import numpy as np

from planner.certificate import Cause, certify
from planner.plan import DESIGNS, online_policy, plan
from planner.policy import PlanningError
from planner.problem import as_problem
from sim.metrics import (crossings_per_cycle, violations_of)
from sim.montecarlo import montecarlo

from ..report import like_for_like_limits


__all__ = [
    "transition_gap", "share_upper_bound", "Sweep", "speed_sweep", "PhaseMargins",
    "switch_margins", "RunRecord", "MonteCarlo", "monte_carlo",
]


def transition_gap(problem) -> float:
    """Distance from ``F`` to the path (m): the least distance of each transition.

    Examples
    --------
    >>> transition_gap("paper-simulation")
    1.0
    """
    return as_problem(problem).path_clearance


def share_upper_bound(problem, vmax, *, decay: bool = True):
    """Upper bound on the on-path share of any certified plan under a speed limit.

    Per cycle (an excursion and the stable phase after it), let ``U`` be the time the state
    is not certainly inside ``F``. The tight bound on ``||e2||`` grows over ``U`` at least as
    from zero error, to ``E(U)``; ``Vbar <= V_M`` gives ``U <= T0``, the tight max dwell from
    zero error. Within ``U`` the reference goes from ``F`` to the path and back to a depth of
    at least ``E(U)`` (the cushion condition), so its transitions cover at least
    ``2 gap + E(U)`` (:func:`transition_gap`) and take at least that over ``vmax``. After ``U``,
    the bound must fall to ``sqrt(2 V_T)`` while certainly inside, and a stable phase lasts at
    least ``alpha``: ``T_in(U)``. The share is at most
    ``max_U (U - (2 gap + E(U))/vmax) / (U + T_in(U))``.

    With ``decay=False``, the transit-only bound ``(T0 - 2 gap/vmax) / (T0 + alpha)``: no
    transition is faster than its distance over ``vmax``, nothing else.

    Parameters
    ----------
    problem : Problem
    vmax : float or array
        Speed limit(s) (m/s).
    decay : bool

    Returns
    -------
    float or array

    Examples
    --------
    >>> b = share_upper_bound("paper-simulation", [2.0, 5.5, 1e6])
    >>> bool(b[0] < b[1] < b[2] < 1.0)
    True
    >>> bool(share_upper_bound("paper-simulation", 5.5, decay=False)
    ...      > share_upper_bound("paper-simulation", 5.5))
    True
    """
    pb = as_problem(problem)
    bm = pb.tight
    T0 = float(bm.max_dwell(0.0, 0.0))
    alpha = pb.design.alpha
    gap = pb.path_clearance
    v = np.atleast_1d(np.asarray(vmax, float))[:, None]
    if decay:
        U = np.linspace(T0 * 1e-3, T0, 2000)
        E = np.asarray(bm.grow(0.0, 0.0, U)[1], float)
        T_in = np.maximum(alpha, bm.min_dwell(np.zeros_like(E), E))
        share = (U - (2.0 * gap + E) / v) / (U + T_in)
    else:
        share = (T0 - 2.0 * gap / v) / (T0 + alpha)
    share = np.clip(np.max(share, axis=1), 0.0, 1.0)
    return float(share[0]) if np.ndim(vmax) == 0 else share


@dataclass
class Sweep:
    """Offline plans of the designs over speed limits.

    Attributes
    ----------
    vmax : array
        Speed limits (m/s).
    amax : float
        The acceleration limit of every plan (m/s^2).
    cycles : int
    start : str
        Where the plans start (``"exit"``: steady cycles from ``Vbar = V_T``).
    share : dict
        Design -> on-path share of its plan at each limit (NaN: no certified plan).
    plans : dict
        Design -> list of :class:`~planner.plan.Plan` or ``None``.
    wall_s : dict
        Design -> planning time at each limit (s).
    bound, transit_bound : array
        :func:`share_upper_bound` with and without the decay and cushion terms.
    """

    vmax: np.ndarray
    amax: float
    cycles: int
    start: str = "exit"
    share: dict = field(default_factory=dict)
    plans: dict = field(default_factory=dict)
    wall_s: dict = field(default_factory=dict)
    bound: np.ndarray = None
    transit_bound: np.ndarray = None

    def rows(self) -> list[dict]:
        """One row per speed limit: the shares of the designs and the bounds."""
        out = []
        for k, v in enumerate(self.vmax):
            row = {"vmax (m/s)": float(v)}
            for d in self.share:
                row[f"{d} share"] = float(self.share[d][k])
            row["upper bound"] = float(self.bound[k])
            row["transit-only bound"] = float(self.transit_bound[k])
            out.append(row)
        return out


def speed_sweep(problem, vmaxs, *, amax: float, cycles: int = 3,
                designs=DESIGNS, start: str = "exit", grid: dict | None = None,
                nlp_options: dict | None = None) -> Sweep:
    """Plan each design offline at each speed limit (same acceleration limit).

    The NLP re-solves one cached program (the limits are its parameters) with
    ``planner.plan(..., start=start)``; the smootherstep design is the best certified plan of
    :func:`planner.grid.best_smootherstep` under the limits, which starts from the exit state
    (``start="exit"`` puts the NLP on the same ground). A limit where a design finds no
    certified plan gives a NaN share.

    Parameters
    ----------
    problem : Problem
    vmaxs : sequence of float
    amax : float
    cycles : int
        Excursions per plan, both designs.
    designs : sequence of {"nlp", "smootherstep"}
    start : {"exit", "initial"}
        Start of the NLP's plans.
    grid : dict, optional
        ``p1``, ``p3``, ``cushions`` of :func:`planner.grid.best_smootherstep` (its default
        grid otherwise).
    nlp_options : dict, optional
        Further NLP curves: label -> :class:`~planner.nlp.NlpOptions` (for example
        ``{"nlp free": NlpOptions(transitions="free")}``).

    Examples
    --------
    >>> sw = speed_sweep("paper-simulation", [5.5], amax=40.0, cycles=1, designs=("nlp",))
    >>> bool(0 < sw.share["nlp"][0] < sw.bound[0] < sw.transit_bound[0])
    True
    """
    scenario = as_problem(problem)
    v = np.asarray(list(vmaxs), float)
    sw = Sweep(v, float(amax), int(cycles), start)
    extra = dict(nlp_options or {})
    for d in list(designs) + list(extra):
        shares, plans, wall = [], [], []
        for vk in v:
            tic = time.perf_counter()
            try:
                if d == "nlp" or d in extra:
                    p = plan(scenario, "nlp", cycles=cycles, vmax=float(vk), amax=float(amax),
                             start=start, options=extra.get(d))
                else:
                    from planner.grid import best_smootherstep

                    p = best_smootherstep(scenario, cycles=cycles, vmax=float(vk),
                                          amax=float(amax), **(grid or {}))
            except PlanningError:
                p = None
            wall.append(time.perf_counter() - tic)
            ok = p is not None and p.certificate.passed
            plans.append(p if ok else None)
            shares.append(p.on_path_share if ok else math.nan)
        sw.share[d], sw.plans[d], sw.wall_s[d] = np.array(shares), plans, np.array(wall)
    sw.bound = np.atleast_1d(share_upper_bound(scenario, v))
    sw.transit_bound = np.atleast_1d(share_upper_bound(scenario, v, decay=False))
    return sw


@dataclass(frozen=True)
class PhaseMargins:
    """Certificate margins of one phase a run followed, from the errors measured at its start
    (:func:`switch_margins`).

    Attributes
    ----------
    kind : {"excursion", "stable"}
    t0 : float
    passed : bool
    V_M, cushion : float
        Of an excursion: ``V_M - max Vbar``; the depth of the state's reach at its end (m).
        ``nan`` for a stable phase.
    inside : float
        Of a stable phase: the smallest depth of the reach while it must stay inside (m);
        ``nan`` for an excursion.
    reaches_V_T : bool or None
        Of a stable phase: ``Vbar`` falls to ``V_T`` within it while certainly inside.
    """

    kind: str
    t0: float
    passed: bool
    V_M: float = math.nan
    cushion: float = math.nan
    inside: float = math.nan
    reaches_V_T: bool | None = None


def switch_margins(policy, problem, t_end: float, *, dt: float = 2e-3,
                   first: bool = False) -> list[PhaseMargins]:
    """Certificate margins of each phase a run followed, from the errors measured at its switch.

    Each completed phase of the policy's schedule (up to ``t_end``) is checked with
    :func:`planner.certificate.certify` on the reference the run followed, from the
    ``||e1||, ||e2||`` measured when it started (:class:`PhaseMargins`). Negative margins: the
    worst case that ``dbar`` allows breaks the guarantee.

    The first stable phase starts from the scenario's initial errors, where ``V`` may exceed
    ``V_M``; it is left out unless ``first=True``. A stable phase cut by checkpoints
    (``NlpOptions.remeasure``) is checked piece by piece, each from the errors measured at its
    start (``PhaseRecord.checks``); ``reaches_V_T`` is that of its last piece.

    Examples
    --------
    >>> import planner
    >>> from planner import SmootherstepPolicy
    >>> from sim import simulate
    >>> sc = planner.as_problem("paper-simulation")
    >>> log, = simulate(sc, SmootherstepPolicy, duration=8.0)
    >>> [(m.kind, m.passed) for m in switch_margins(log.policy, sc, log.t[-1])][:2]
    [('excursion', True), ('stable', False)]
    """
    pb = as_problem(problem)
    ref = policy.reference
    T = float(t_end)
    out = []
    for r in policy.schedule:
        t1 = r.t0 + r.duration
        if t1 > T or t1 >= ref.t_end or (r.t0 == 0.0 and not first):
            continue
        if r.kind == "excursion":
            # one grid step into the next stable phase, so that the cushion is checked
            c = certify(ref, pb, r.e1, r.e2, t0=r.t0, t1=min(t1 + dt, ref.t_end), dt=dt,
                        first_stable_relaxed=False)
            vm, cushion = float(c.margins.V_M), float(c.margins.cushion)
            out.append(PhaseMargins("excursion", r.t0, vm >= 0 and cushion >= 0, V_M=vm,
                                    cushion=cushion))
        else:
            # a phase cut by checkpoints: each piece from the errors measured at its start
            starts = [(r.t0, r.e1, r.e2)] + [tuple(c) for c in r.checks]
            ends = [c[0] for c in starts[1:]] + [t1]
            pieces = [_stable_margin(ref, pb, a, b, e1, e2, dt, a == 0.0)
                      for (a, e1, e2), b in zip(starts, ends)]
            inside = min(p[0] for p in pieces)
            reaches, ok = pieces[-1][1], pieces[-1][2] and inside >= 0
            out.append(PhaseMargins("stable", r.t0, bool(ok), inside=float(inside),
                                    reaches_V_T=reaches))
    return out


def _stable_margin(ref, pb, t0, t1, e1, e2, dt, relaxed):
    """``(inside, reaches_V_T, passed)`` of a stable phase (or a piece of one) from the errors
    measured at ``t0``."""
    c = certify(ref, pb, e1, e2, t0=t0, t1=t1, dt=dt, first_stable_relaxed=relaxed)
    reaches = not (c.failed(cause=Cause.V_T_NOT_REACHED) or c.failed(cause=Cause.NEVER_INSIDE))
    inside = c.margins.inside
    if not reaches or not math.isfinite(inside):
        # the whole phase must stay inside: smallest depth of the reach from the first
        # certain instant (or the start) to the end of the phase
        geo = ref.geometry
        x = ref.sample(c.t)[0][:, list(geo.position)]
        depth = -(geo.signed_distance(x, c.t) + c.E1 + c.E2)
        k0 = int(np.argmax(c.certain)) if np.any(c.certain) else 0
        inside = float(depth[k0:].min())
    return float(inside), reaches, c.passed


@dataclass(frozen=True)
class RunRecord:
    """One closed-loop run of :func:`monte_carlo`.

    Attributes
    ----------
    design, disturbance : str
    seed : int
    max_V_over_VM : float
        After the first exit.
    on_path_share : float
    crossings : list of int
        True crossings per completed cycle.
    violations : Violations
    margins : list of PhaseMargins
        Of each phase the run followed (:func:`switch_margins`).
    planner_margins : list of Margins
        The NLP's own certificates of each planned horizon (empty for smootherstep).
    """

    design: str
    disturbance: str
    seed: int
    max_V_over_VM: float
    on_path_share: float
    crossings: list
    violations: object
    margins: list
    planner_margins: list


@dataclass
class MonteCarlo:
    """Closed-loop runs of the designs over seeds and disturbance kinds.

    Attributes
    ----------
    problem : Problem
    limits : Limits
        Speed and acceleration limits given to the NLP.
    designs, disturbances : tuple of str
    runs : list of RunRecord
    """

    problem: object
    limits: object
    designs: tuple
    disturbances: tuple
    runs: list = field(default_factory=list)

    def values(self, key: str, design: str, disturbance: str) -> np.ndarray:
        """Pooled samples of one quantity for a design and a disturbance.

        ``key``: ``max_V_over_VM``, ``on_path_share``, ``crossings``, ``violations`` (total
        per run), a margin name (``V_M``, ``cushion``, ``inside``: one sample per phase) or
        ``planner_`` + a margin name (the NLP's own certificates).
        """
        out = []
        for r in self.runs:
            if r.design != design or r.disturbance != disturbance:
                continue
            if key == "crossings":
                out += r.crossings
            elif key == "violations":
                out.append(r.violations.total)
            elif key in ("max_V_over_VM", "on_path_share"):
                out.append(getattr(r, key))
            else:
                src, name = ((r.planner_margins, key[8:]) if key.startswith("planner_")
                             else (r.margins, key))
                vals = [float(getattr(m, name)) for m in src]
                out += [v for v in vals if math.isfinite(v)]
        return np.array(out, float)

    def rows(self) -> list[dict]:
        """Summary per design and disturbance: shares, ``V / V_M``, crossings, violations by
        kind, the smallest margins and the phases failing the certificate."""
        return [self._row(d, k) for d in self.designs for k in self.disturbances]

    def _row(self, design: str, disturbance: str) -> dict:
        runs = [r for r in self.runs if r.design == design and r.disturbance == disturbance]
        cr = self.values("crossings", design, disturbance)
        peak = self.values("max_V_over_VM", design, disturbance)
        row = {"design": design, "disturbance": disturbance, "runs": len(runs),
               "on-path share": float(np.mean(self.values("on_path_share", design,
                                                          disturbance))),
               "max V/V_M (worst run)": float(np.max(peak)),
               "cycles": int(cr.size),
               "crossings/cycle": float(np.mean(cr)) if cr.size else math.nan}
        for label, kind in (("V > V_M", "V_M"), ("early exits", "early_exit"),
                            ("late entries", "late_entry")):
            row[label] = int(sum(getattr(r.violations, kind) for r in runs))
        for label, name in (("min V_M margin", "V_M"), ("min cushion margin (m)", "cushion"),
                            ("min inside margin (m)", "inside")):
            v = self.values(name, design, disturbance)
            row[label] = float(np.min(v)) if v.size else None
        for label, kind in (("excursions failing", "excursion"),
                            ("stable phases failing", "stable")):
            row[label] = int(sum(not m.passed for r in runs for m in r.margins if m.kind == kind))
        return row


def monte_carlo(problem, designs=DESIGNS, *, seeds=range(6),
                disturbances=("uniform", "adversarial"), duration: float = 15.0,
                dt: float | None = None, limits=None) -> MonteCarlo:
    """Run the online designs in closed loop for every seed and disturbance kind.

    The runs go through :func:`sim.montecarlo.montecarlo` (the one Monte Carlo); the margins
    of each phase come from the policies it keeps.

    Parameters
    ----------
    problem : Problem
    designs : sequence of {"smootherstep", "nlp"}
    seeds : sequence of int
    disturbances : sequence of str
        Disturbance kinds of :class:`sim.Disturbance` (``"uniform"``: the scenario's random
        drift; ``"adversarial"``: ``dbar`` along ``e2``, the worst case of the bounds).
    duration, dt : float, optional
    limits : Limits, optional
        Speed and acceleration limits for the NLP; default
        :func:`dwellplan.report.like_for_like_limits` under the first disturbance (the
        smootherstep design's peaks on the fixed seeds 0 to 19).

    Examples
    --------
    >>> mc = monte_carlo("paper-simulation", ["smootherstep"], seeds=[0],
    ...                  disturbances=["uniform"], duration=3.0)
    >>> mc.rows()[0]["early exits"], mc.rows()[0]["runs"]
    (0, 1)
    """
    pb = as_problem(problem)
    designs, disturbances, seeds = tuple(designs), tuple(disturbances), list(seeds)
    mc = MonteCarlo(pb, limits, designs, disturbances)
    order = [d for d in ("smootherstep", "nlp") if d in designs]
    for name in order:
        for kind in disturbances:
            if name == "nlp":
                if mc.limits is None:
                    mc.limits = like_for_like_limits(pb, disturbances[0], duration)
                factory = online_policy("nlp", vmax=mc.limits.speed, amax=mc.limits.accel)
            else:
                factory = online_policy(name)
            res = montecarlo(pb, factory, seeds, kind, duration=duration, dt=dt,
                             progress=False, keep_policies=True)
            T = (res.steps - 1) * res.dt
            for seed, f, pol, ta in zip(res.seeds, res.figures, res.policies, res.tallies):
                mc.runs.append(RunRecord(
                    name, kind, seed, f.max_V / pb.V_M, f.on_path_share,
                    crossings_per_cycle(pol.schedule, ta.crossing_times, T),
                    violations_of(ta, pb),
                    switch_margins(pol, pb, T),
                    [c.margins for c in getattr(pol, "certificates", [])]))
    return mc
