"""The one-call planner API: ``plan(scenario, design)`` returns a certified :class:`Plan`."""

from __future__ import annotations

import math
import time
import tomllib
import warnings
from dataclasses import asdict, dataclass, field, replace

import numpy as np

from .certificate import Certificate, certify, phase_intervals
from .nlp import NlpOptions, NlpPolicy, plan_offline
from .nlp.options import ON_FAILURE
from .nlp.plane_plans import end_state, rest_segments
from .policy import PhaseRecord, PlanningError, PlanningWarning, Policy, UncertifiedPlanWarning
from .problem import Problem, as_problem
from .records import SolverStats, cycles_of
from .reference import Reference, Segment
from .routes import warn_route
from .scenario import Limits, Scenario, scenario_to_toml
from .smootherstep import SmootherstepPolicy, held_cycles, steady_cycles, worst_case_plan

__all__ = ["Plan", "plan", "DESIGNS", "GridChoice", "PlaybackPolicy", "online_policy"]

DESIGNS = ("nlp", "smootherstep")
"""Design names, in the order the comparison reports them."""


@dataclass(frozen=True)
class GridChoice:
    """The grid point a best smootherstep design took (:func:`planner.grid.best_smootherstep`)."""

    partition: tuple
    cushion: float


@dataclass(frozen=True, repr=False)
class Plan:
    """A planned switching trajectory over several cycles, with its certificate.

    Attributes
    ----------
    problem : Problem
    design : {"nlp", "smootherstep"}
    method : str
        Bound method that planned it.
    trajectory : Reference
        The reference's segments; :meth:`reference` evaluates it.
    cycles : list of Cycle
        Per cycle: the stable phase and the excursion, with switching times, durations,
        partition weights and cushion depth (:mod:`planner.records`). A plan of ``N``
        excursions has ``N + 1`` records: the last holds the final stable phase (the one
        that follows the last excursion, so that it ends certainly inside) and its
        ``excursion`` is ``None``.
    certificate : Certificate
        docs/DESIGN.md, section 4, from the initial errors, tight bounds.
    solver : SolverStats
    initial_errors : tuple of float
        ``(||e1(0)||, ||e2(0)||)``.
    grid : GridChoice or None
        The grid point, for a best smootherstep design.
    replaces : str or None
        Set on the paper design's plan returned in place of an NLP plan that failed
        (``on_failure="fallback"`` or ``"warn"``): the NLP's error. ``design`` then reads
        ``"smootherstep"`` and ``certificate`` is this plan's own.

    Examples
    --------
    >>> p = plan("paper-simulation", design="nlp", cycles=2, vmax=5.5, amax=38.0)
    >>> p.certificate.passed, round(p.on_path_share, 2), p.cycles[1].excursion.weights[1] > 0.5
    (True, 0.33, True)
    """

    problem: Problem = field(repr=False)
    design: str
    method: str
    trajectory: Reference = field(repr=False)
    cycles: list = field(repr=False)
    certificate: Certificate = field(repr=False)
    solver: SolverStats
    initial_errors: tuple
    grid: GridChoice | None = None
    replaces: str | None = None

    def __repr__(self) -> str:
        cert = self.certificate
        verdict = ("certified" if cert.passed
                   else f"NOT certified: "
                        f"{cert.failures[0].message if cert.failures else 'failed'}")
        return (f"Plan({self.scenario.name!r}, design={self.design!r}, "
                f"excursions={self.excursions}, duration={self.duration:.4g} s, "
                f"on_path_share={self.on_path_share:.4f}, {verdict})")

    @property
    def scenario(self) -> Scenario:
        """The scenario it plans for."""
        return self.problem.scenario

    @property
    def excursions(self) -> int:
        """Number of excursions (``len(cycles) - 1``: the last record is the final stable
        phase)."""
        return sum(1 for c in self.cycles if c.excursion is not None)

    @property
    def duration(self) -> float:
        """End time of the plan (s)."""
        return self.trajectory.t_end

    @property
    def on_path_share(self) -> float:
        """Time on the path over the plan's duration."""
        return self.trajectory.on_path_time() / self.duration

    def certified_tracked_share(self, tol: float | None = None) -> float:
        """Share of the plan's duration in which the reference is on the path and the
        certificate's worst-case position error ``E1 + E2`` is within ``tol`` (default
        ``design.tolerance``), over the certificate's grid.

        Examples
        --------
        >>> p = plan("paper-simulation", design="nlp", cycles=2, vmax=5.5, amax=38.0)
        >>> 0 < p.certified_tracked_share(0.1) < p.certified_tracked_share(0.5) <= p.on_path_share
        True
        """
        from .reference import PHASES

        tol = self.problem.design.tolerance if tol is None else float(tol)
        cert = self.certificate
        on = self.trajectory.sample(cert.t)[3] == PHASES.index("path")
        good = on & (cert.E1 + cert.E2 <= tol)
        dt = np.diff(cert.t)
        return float(np.sum(dt * good[:-1]) / (cert.t[-1] - cert.t[0]))

    def reference(self, t):
        """Full-state reference at ``t``: ``(x, xdot, xddot, phase_index)``.

        Examples
        --------
        >>> p = plan("paper-simulation", design="smootherstep", cycles=1)
        >>> x, xd, _, _ = p.reference([0.0])
        >>> x.shape
        (1, 3)
        """
        return self.trajectory.sample(t)

    def to_dict(self) -> dict:
        """JSON-ready content of ``plan-<design>.json`` (schema ``dwellplan.plan/1``)."""
        out = {
            "schema": "dwellplan.plan/1",
            "scenario": tomllib.loads(scenario_to_toml(self.scenario)),
            "design": self.design,
            "bound_method": self.method,
            "drift_constants": {**self.scenario.constants.as_dict(),
                                "growth": self.scenario.bounds.growth},
            "duration_s": self.duration,
            "on_path_share": self.on_path_share,
            "certified_tracked_share": self.certified_tracked_share(),
            "initial_errors": {"e1": self.initial_errors[0], "e2": self.initial_errors[1]},
            "cycles": [asdict(c) for c in self.cycles],
            "certificate": self.certificate.summary(),
            "solver": asdict(self.solver),
        }
        if self.grid is not None:
            out["grid"] = asdict(self.grid)
        if self.replaces is not None:
            out["replaces_nlp"] = {"reason": self.replaces,
                                   "certified": self.certificate.passed}
        return out

    def plot(self, kind: str = "plan", ax=None):
        """Draw the plan; returns the axes.

        ``kind``: ``"plan"``, the plan view (``F`` shaded, the path, the reference);
        ``"V"``, the certificate's worst-case ``Vbar(t)`` with ``V_M`` and ``V_T``; ``"z"``,
        ``sqrt(2 Vbar(t))``; ``"errors"``, the bounds ``E1(t)``, ``E2(t)``. A closed-loop run
        draws itself too (:meth:`sim.SimLog.plot`).

        Examples
        --------
        >>> import matplotlib
        >>> matplotlib.use("Agg")
        >>> p = plan("paper-simulation", design="nlp", cycles=2, vmax=5.5, amax=38.0)
        >>> [p.plot(k).get_xlabel() for k in ("plan", "V", "errors")]
        ['x (m)', 't (s)', 't (s)']
        """
        from .plotting import plot_plan, plot_plan_bounds

        if kind == "plan":
            return plot_plan(self, ax=ax)
        return plot_plan_bounds(self, kind, ax=ax)


def _limits(pb: Problem, vmax, amax) -> Limits:
    return Limits(vmax if vmax is not None else pb.limits.speed,
                  amax if amax is not None else pb.limits.accel)


def plan(scenario, design: str = "nlp", *, cycles: int | None = None,
         options: NlpOptions | None = None, vmax: float | None = None,
         amax: float | None = None, on_failure: str | None = None,
         start: str = "initial") -> Plan:
    """Plan ``cycles`` excursions from the scenario's initial errors and certify the plan.

    Parameters
    ----------
    scenario : Problem, Scenario or str
        A compiled problem, a scenario, a built-in name or a TOML path.
    design : {"nlp", "smootherstep"}
    cycles : int, optional
        Number of excursions (default ``scenario.design.cycles``); the plan ends with the
        stable phase after the last one, so ``Plan.cycles`` has ``cycles + 1`` records.
    options : NlpOptions, optional
        Bound method, sampling, family and solver options of the NLP. Default: the
        geometry's family (:attr:`~planner.problem.Problem.default_transitions`: the
        ``"paper-blends"`` on a disk and a circle, else ``"optimal"``), the other fields at
        their defaults.
    vmax, amax : float, optional
        Speed and acceleration limits (default: the scenario's).
    on_failure : {"error", "warn", "fallback"}, optional
        ``"error"`` raises :class:`PlanningError` when the NLP finds no certified plan;
        ``"warn"`` warns and returns the smootherstep plan instead, when that one passes the
        certificate (else it raises too). ``"fallback"`` returns the smootherstep plan of
        the first start that passes the certificate (``start``; from the initial errors,
        then the paper's phases after a hold with tight dwell times,
        :func:`planner.smootherstep.held_cycles`; then the exit state), its
        ``replaces`` the NLP's error, with a :class:`PlanningWarning` naming both; where
        neither design certifies it raises, with both designs' numbers. Default:
        ``options.on_failure``.
    start : {"initial", "exit"}
        Plan from the scenario's initial errors, or steady cycles from the exit state
        (``Vbar = V_T`` at the exit depth), the fair ground for comparing designs.

    Examples
    --------
    >>> p = plan("paper-simulation", design="nlp", cycles=2, vmax=5.5, amax=38.0)
    >>> p.certificate.passed, p.solver.success, p.excursions, len(p.cycles)
    (True, True, 2, 3)

    A plan that fails its certificate comes with an :class:`UncertifiedPlanWarning`, and its
    repr says so:

    >>> import warnings
    >>> with warnings.catch_warnings(record=True) as caught:
    ...     warnings.simplefilter("always")
    ...     q = plan("paper-simulation", design="smootherstep", cycles=1)
    >>> caught[0].category.__name__, "NOT certified: condition 2" in repr(q)
    ('UncertifiedPlanWarning', True)
    """
    pb = as_problem(scenario)
    if design not in DESIGNS:
        raise ValueError(f"design = {design!r}: allowed: {', '.join(DESIGNS)}")
    if options is None:        # the geometry's family: optimal off the disk and circle
        options = NlpOptions(transitions=pb.default_transitions)
    on_failure = options.on_failure if on_failure is None else on_failure
    if on_failure not in ON_FAILURE:
        raise ValueError(f"on_failure = {on_failure!r}: allowed: "
                         + ", ".join(map(repr, ON_FAILURE)))
    N = cycles or pb.design.cycles
    method = pb.scenario.bounds.method
    warn_route(pb)
    if design == "smootherstep":
        lim = _limits(pb, vmax, amax)
        tic = time.perf_counter()
        if start == "exit":
            out = steady_cycles(pb, pb.design.partition, pb.design.cushion, cycles=N,
                                method=method, limits=lim, stable_factors=(1.0,))
            if out is None:
                raise PlanningError("the smootherstep design fails the certificate from the "
                                    "exit state with these limits")
            ref, cert = out
            E = pb.exit_state()
        else:
            ref, E = worst_case_plan(pb, N)
            cert = certify(ref, pb, *E, limits=lim)
        stats = SolverStats("closed form", True, 0, (time.perf_counter() - tic) * 1e3)
        return _warned(Plan(pb, design, method, ref, cycles_of(ref), cert, stats, E))
    try:
        off = plan_offline(pb, cycles=N, options=options, vmax=vmax, amax=amax, start=start)
    except PlanningError as exc:
        if on_failure == "error":
            raise
        if on_failure == "fallback":
            return _paper_instead(pb, exc, N, vmax, amax, start)
        with warnings.catch_warnings():   # taken only when certified, else an error below
            warnings.simplefilter("ignore", UncertifiedPlanWarning)
            fallback = plan(pb, "smootherstep", cycles=N, vmax=vmax, amax=amax, start=start)
        if not fallback.certificate.passed:
            raise PlanningError(f"{exc}; the smootherstep fallback fails the certificate too: "
                                f"{fallback.certificate.failures[0]}", exc.kind) from None
        warnings.warn(f"NLP failed ({exc}); returning the smootherstep plan", PlanningWarning,
                      stacklevel=2)
        return fallback
    sol = off.solution
    stats = SolverStats(sol.status, sol.success, sol.iterations, sol.solve_ms,
                        tuple(str(a) for a in off.attempts))
    return _warned(Plan(pb, design, options.method, off.reference, cycles_of(off.reference),
                        off.certificate, stats, off.initial_errors))


def _paper_instead(pb, exc: PlanningError, N, vmax, amax, start) -> Plan:
    """The paper design's plan in place of the NLP's that failed with ``exc``: from ``start``,
    else (from the initial errors) after a hold with tight dwell times, the first that passes
    the certificate; where none does, a :class:`PlanningError` with both designs' numbers.
    Never a plan certified from another start than the one asked: a plan from the exit state
    flown from the initial errors is not certified (on two-zones it broke ``V_M`` 5 times in
    the adversarial playback)."""
    reason = " ".join(str(exc).split())
    tried = []
    wheres = (start, "held") if start == "initial" else (start,)
    for where in wheres:
        if where == "held":
            tic = time.perf_counter()
            held = held_cycles(pb, N, limits=_limits(pb, vmax, amax))   # tight dwell times
            if held is None:
                tried.append(f"from the {_START_WORDS[where]}: no factors of its dwell times "
                             f"pass the certificate")
                continue
            ref, cert, E = held
            stats = SolverStats("closed form", True, 0, (time.perf_counter() - tic) * 1e3)
            p = Plan(pb, "smootherstep", "tight", ref, cycles_of(ref), cert, stats, E)
        else:
            try:
                with warnings.catch_warnings():    # taken only when certified
                    warnings.simplefilter("ignore", UncertifiedPlanWarning)
                    p = plan(pb, "smootherstep", cycles=N, vmax=vmax, amax=amax, start=where)
            except PlanningError as err:
                tried.append(f"from the {_START_WORDS[where]}: {err}")
                continue
        if p.certificate.passed:
            m = p.certificate.margins
            warnings.warn(f"the NLP found no certified plan ({reason}); returning the paper "
                          f"design's plan from the {_START_WORDS[where]} in its place, "
                          f"certified (margins: V_M {m.V_M:.3g}, inside {m.inside:.3g} m, "
                          f"cushion {m.cushion:.3g} m)", PlanningWarning, stacklevel=3)
            return replace(p, replaces=reason)
        tried.append(f"from the {_START_WORDS[where]}: {p.certificate.failures[0]}")
    raise PlanningError(f"neither design certifies a plan: the NLP: {reason}; the paper "
                        f"design: {'; '.join(tried)}", exc.kind, exc.attempts) from None


_START_WORDS = {"initial": "initial errors", "exit": "exit state",
                "held": "initial errors after a hold, tight dwell times"}


def _warned(p: Plan) -> Plan:
    """The plan, with an :class:`UncertifiedPlanWarning` when it fails its certificate."""
    cert = p.certificate
    if not cert.passed:
        first = cert.failures[0] if cert.failures else "failed"
        warnings.warn(f"the {p.design} plan of {p.scenario.name!r} is not certified: {first}",
                      UncertifiedPlanWarning, stacklevel=3)
    return p


AFTER_END = 1.0
"""Seconds of each hold a :class:`PlaybackPolicy` hands over once its plan is over."""


def playback_duration(fixed: Plan, dt: float) -> float:
    """The closed loop's duration that plays ``fixed`` back to its end and not past it: the
    last sample ``k dt`` at or before the plan's end (the simulator samples ``0, dt, ...,
    round(duration / dt) dt``).

    Examples
    --------
    >>> class P: duration = 43.6467
    >>> playback_duration(P, 1e-3)
    43.646
    """
    return round(math.floor(fixed.duration / dt + 1e-9) * dt, 12)


class PlaybackPolicy(Policy):
    """Follows a fixed plan: each scheduled switch hands over the plan's next phase."""

    def __init__(self, problem, fixed: Plan):
        super().__init__(problem)
        self.fixed = fixed
        self.name = fixed.design + "-offline"
        self.depth = fixed.trajectory.segments[0].start
        self.member = fixed.trajectory.segments[0].member
        self._phases = phase_intervals(fixed.trajectory)
        self._k = 0

    def _next(self, kind, t, e1, e2):
        if self._k >= len(self._phases):
            # the plan is over: hold where it ended, for a second at a time
            return self._after_end(t), PhaseRecord("stable", t, AFTER_END, e1, e2, math.nan)
        k_kind, a, b = self._phases[self._k]
        self._k += 1
        segs = [s for s in self.fixed.trajectory.segments if a - 1e-12 <= s.t0 < b - 1e-12]
        return segs, PhaseRecord(k_kind, a, b - a, e1, e2, math.nan)

    def _after_end(self, t) -> list:
        """The reference after the plan's last phase: at rest where the plan left it, over
        ``[t, t + AFTER_END]``. A curve plan's last point is its curve's end (in a moving
        region at rest in its frame); a blend plan's the depth its last blend ended at (the
        anchor the blend itself reached). The certificate says nothing about this time."""
        last = self.fixed.trajectory.segments[-1]
        if last.is_curve:
            return rest_segments(self.problem.geometry, t, t + AFTER_END, end_state(last).p,
                                 last.member, last.end)
        return [Segment(t, t + AFTER_END, last.end, last.end, "hold", member=last.member)]

    def plan_stable(self, t, e1, e2):
        return self._next("stable", t, e1, e2)

    def plan_excursion(self, t, e1, e2):
        return self._next("excursion", t, e1, e2)


def online_policy(design: str, **kw):
    """A factory ``problem -> Policy`` for the simulator, by design name; the NLP's keywords
    go to :class:`~planner.nlp.NlpPolicy`, and without ``options`` it plans with the
    geometry's family (:attr:`~planner.problem.Problem.default_transitions`).

    Examples
    --------
    >>> online_policy("nlp", vmax=5.5, amax=38.0)("paper-simulation").name
    'nlp'
    """
    if design == "smootherstep":
        return SmootherstepPolicy
    if design == "nlp":
        if kw.get("options") is not None:
            return lambda pb: NlpPolicy(pb, **kw)
        rest = {k: v for k, v in kw.items() if k != "options"}
        # no options: the geometry's family (Problem.default_transitions)
        return lambda pb: NlpPolicy(pb, NlpOptions(
            transitions=as_problem(pb).default_transitions), **rest)
    raise ValueError(f"design = {design!r}: allowed: {', '.join(DESIGNS)}")
