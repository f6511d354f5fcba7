"""Online planning policies: at each scheduled switch, plan the next phase from measured errors."""

from __future__ import annotations

import math
import time
from dataclasses import dataclass, replace
from enum import Enum

import numpy as np

from .learning import RateEstimator
from .problem import as_problem
from .reference import Reference

__all__ = ["PhaseRecord", "Policy", "PlanningError", "PlanningWarning", "UncertifiedPlanWarning",
           "FailureKind"]


class FailureKind(str, Enum):
    """Why no certified plan came out: none exists, or the solver did not find one."""

    INFEASIBLE = "infeasible"
    SOLVER = "solver"


class PlanningError(RuntimeError):
    """No certified phase exists (``kind = "infeasible"``) or the solver failed (``"solver"``).

    Attributes
    ----------
    kind : FailureKind
    attempts : tuple
        The solver attempts that were made (:class:`planner.nlp.Attempt`), when any.
    proven : bool
        A bound proves that no certified phase exists (not only that the solver found none):
        what is planned from the same bounds fails too, so it is not tried.

    Examples
    --------
    >>> from planner import plan, NlpOptions
    >>> try:
    ...     plan("paper-simulation", "nlp", cycles=1, options=NlpOptions(
    ...         solver_options={"ipopt.max_iter": 1}))
    ... except PlanningError as exc:
    ...     exc.kind.value
    'solver'
    """

    def __init__(self, message: str, kind: FailureKind | str = FailureKind.INFEASIBLE,
                 attempts: tuple = (), proven: bool = False):
        super().__init__(message)
        self.kind = FailureKind(kind)
        self.attempts = tuple(attempts)
        self.proven = bool(proven)


class PlanningWarning(UserWarning):
    """A planner went on after a failure (``on_failure="warn"``).

    Examples
    --------
    >>> issubclass(PlanningWarning, UserWarning)
    True
    """


class UncertifiedPlanWarning(PlanningWarning):
    """:func:`planner.plan` returns a plan that fails its certificate (the paper's design from
    the initial errors, for example); the message names the first failed condition."""


@dataclass(frozen=True)
class PhaseRecord:
    """One planned phase, as the schedule keeps it.

    Attributes
    ----------
    kind : {"stable", "excursion"}
    t0, duration : float
        Scheduled start and duration (s).
    e1, e2 : float
        Measured ``||e1||`` and ``||e2||`` at the switch.
    dwell_bound : float
        The min dwell (stable) or max dwell (excursion) of the design's bound method.
    weights : tuple or None
        Partition weights ``p1, p2, p3`` of an excursion.
    cushion : float or None
        Depth of the excursion's end point (m).
    exit_depth : float or None
        Depth of the stable phase's end point (m).
    solve_ms : float
        Planning time.
    iterations : int
        Solver iterations.
    replans : tuple of float
        Planning times (ms) of the re-plans at checkpoints within the phase (see
        :attr:`Policy.next_kind`).
    checks : tuple of (float, float, float)
        ``(t, ||e1||, ||e2||)`` measured at each checkpoint (``e1``, ``e2`` above are those of
        the phase's first switch).

    Examples
    --------
    >>> from planner import SmootherstepPolicy
    >>> pol = SmootherstepPolicy("paper-simulation")
    >>> pol.begin(0.0, 0.01, 0.01) > 0, pol.schedule[0].kind
    (True, 'stable')
    """

    kind: str
    t0: float
    duration: float
    e1: float
    e2: float
    dwell_bound: float
    weights: tuple | None = None
    cushion: float | None = None
    exit_depth: float | None = None
    solve_ms: float = 0.0
    iterations: int = 0
    replans: tuple = ()
    checks: tuple = ()

    @classmethod
    def flown_excursion(cls, t0, segments, e1, e2, dwell_bound, cushion) -> "PhaseRecord":
        """The record of an excursion flown from given segments (a horizon planned earlier):
        its duration from ``t0`` to the last segment's end, its weights from the time of the
        segments of each phase (``"exit"``, ``"path"``, ``"return"``)."""
        T = segments[-1].t1 - t0
        time_in = {}
        for s in segments:
            time_in[s.phase] = time_in.get(s.phase, 0.0) + s.duration
        return cls("excursion", t0, T, e1, e2, float(dwell_bound),
                   weights=tuple(time_in.get(k, 0.0) / T for k in ("exit", "path", "return")),
                   cushion=cushion)


class Policy:
    """Base of the online designs: keeps the reference and the schedule.

    Subclasses implement :meth:`plan_stable` and :meth:`plan_excursion`, each returning
    segments and a :class:`PhaseRecord`.

    ``next_kind`` is the phase the next scheduled switch starts: ``"stable"``,
    ``"excursion"``, or ``"check"``, a checkpoint within a stable phase, where the errors are
    measured again and the rest of the phase is planned anew (:meth:`plan_stable` asks for
    one by setting ``checkpoint``); the schedule keeps one record per stable phase.

    Parameters
    ----------
    problem : Problem
        The compiled scenario (a Scenario, a built-in name or a TOML path is compiled).

    Examples
    --------
    >>> from planner import SmootherstepPolicy
    >>> pol = SmootherstepPolicy("paper-simulation")
    >>> t = pol.begin(0.0, 0.01, 0.01)
    >>> [r.kind for r in pol.schedule], pol.reference.segments[0].phase
    (['stable'], 'stable')
    """

    name = "policy"

    safety_net = None
    """Where :meth:`plan_stable` or :meth:`plan_excursion` raises a
    :class:`PlanningError`: ``safety_net(policy, kind, t, e1, e2, error)`` returns
    ``(segments, record, next_kind, merge)`` to fly instead, or ``None`` (the error
    propagates). ``None`` here: no safety net (the NLP's policies have
    :func:`planner.nlp.fallback.recover`)."""

    def __init__(self, problem):
        pb = as_problem(problem)
        self.problem = pb
        self.scenario = pb.scenario
        self.geometry = pb.geometry
        self.bounds = pb.bounds
        self.reference = Reference(self.geometry, [])
        self.schedule: list[PhaseRecord] = []
        self.depth = pb.design.cushion  # depth of the reference's current end point
        self.member = pb.start_member   # the region of F that depth refers to
        self.next_kind = "stable"
        self.checkpoint = False
        self.learner = None     # the tracked objective's learned error model, when it plans

    def make_learner(self):
        """The learned error model this policy's design asks for
        (:class:`planner.learning.RateEstimator`: ``design.objective = "tracked"`` with
        ``design.error_model = "learned"``), else ``None``."""
        d = self.problem.design
        if d.objective != "tracked" or d.error_model != "learned":
            return None
        bm = self.problem.tight
        return RateEstimator(bm.dbar, bm.c, math.sqrt(2.0 * self.problem.V_T),
                             margin=d.error_margin, forgetting=d.error_forgetting)

    def observe_crossing(self, t: float, entering: bool, e_pos: float) -> None:
        """A boundary crossing of the true state at ``t`` with the position error
        ``||P e2|| = e_pos`` there (the closed loop calls it): a sample of the learned error
        model, when the policy has one. Nothing that certifies reads it."""
        if self.learner is None:
            return
        if not entering and not self.learner.outside and self.schedule:
            rec = self.schedule[-1]      # the excursion flying: where in its exit blend
            if rec.kind == "excursion" and rec.weights and rec.weights[0] > 0:
                T1 = rec.weights[0] * rec.duration
                if 0.0 <= t - rec.t0 <= T1:
                    self.learner.exit_at((t - rec.t0) / T1)
        self.learner.crossing(t, entering, e_pos)

    def error_rate(self):
        """What the tracked objective plans with: ``(drift rate, exit error, exit fraction)``
        of the learned model, or ``None`` (the worst case: ``dbar`` from the bound state, from
        the excursion's start)."""
        L = self.learner
        return None if L is None else (L.rate, L.exit_error, L.exit_fraction)

    def start_point(self, t0: float) -> np.ndarray:
        """The reference's full state at ``t0``: the cushion point (paper: both start in F)."""
        return self.problem.point_at_depth(self.depth, t0, self.member)

    def begin(self, t0: float, e1: float, e2: float) -> float:
        """Plan the first stable phase; returns the time of the next scheduled switch."""
        return self.switch(t0, e1, e2)

    def switch(self, t: float, e1: float, e2: float) -> float:
        """Plan the next phase from the measured errors; returns its end time."""
        tic = time.perf_counter()
        resumed = self.next_kind == "check"
        kind = "excursion" if self.next_kind == "excursion" else "stable"
        before = dict(vars(self))     # a failed plan leaves the policy as it found it
        self.checkpoint = False
        try:
            if kind == "stable":
                segments, rec = self.plan_stable(t, e1, e2)
                self.next_kind = "check" if self.checkpoint else "excursion"
            else:
                segments, rec = self.plan_excursion(t, e1, e2)
                self.next_kind = "stable"
        except PlanningError as exc:
            vars(self).update(before)
            net = self.safety_net
            flown = None if net is None else net(self, kind, t, e1, e2, exc)
            if flown is None:
                raise
            segments, rec, self.next_kind, merge = flown
            resumed = resumed or merge
        ms = (time.perf_counter() - tic) * 1e3
        rec = replace(rec, solve_ms=rec.solve_ms or ms)
        if resumed:
            # the same stable phase, planned anew from the errors measured at the checkpoint
            old = self.schedule.pop()
            rec = replace(rec, t0=old.t0, duration=segments[-1].t1 - old.t0, e1=old.e1,
                          e2=old.e2, dwell_bound=old.dwell_bound, solve_ms=old.solve_ms,
                          iterations=old.iterations, replans=old.replans + (rec.solve_ms,),
                          checks=old.checks + ((t, e1, e2),))
        self.reference.extend(segments)
        self.schedule.append(rec)
        return segments[-1].t1

    def plan_stable(self, t, e1, e2):  # pragma: no cover - abstract
        raise NotImplementedError

    def plan_excursion(self, t, e1, e2):  # pragma: no cover - abstract
        raise NotImplementedError
