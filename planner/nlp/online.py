"""The NLP design online: at each scheduled switch, replan from the measured errors."""

from __future__ import annotations

import math
import warnings

import numpy as np

from ..certificate import certify, phase_intervals
from ..policy import FailureKind, PhaseRecord, PlanningError, PlanningWarning, Policy
from ..problem import as_problem
from ..reference import Reference, Segment
from ..scenario import ScenarioError
from .cache import nominal_start, program
from .diagnose import planning_error
from .fallback import recover
from .ladder import climb
from .options import NlpOptions
from .program import ProgramSolution
from .unpack import Piece, PlannedExcursion, PlannedStable, phases_to_segments

__all__ = ["NlpPolicy"]


class NlpPolicy(Policy):
    """The NLP design as an online policy: at each scheduled switch, replan from the measured
    errors over ``design.horizon`` cycles (ending with a stable phase) and apply the first
    phase, which passes the certificate from the measured errors (the rest of the horizon is
    certified when it is flown, see below).

    With ``options.remeasure`` a stable phase that holds the reference at rest is applied only
    up to the next checkpoint, where the rest of it is planned anew (from rest: the ``"R"``
    program). When the retry ladder (:mod:`planner.nlp.ladder`) finds no certified plan,
    ``options.on_failure`` decides: ``"error"`` and ``"warn"`` fly a phase of the paper's
    design with tight dwell times, if it passes the certificate; otherwise ``"error"`` raises
    :class:`~planner.policy.PlanningError`, ``"warn"`` warns and flies the next phase of the
    horizon planned at the previous switch, certified then from the bounds the last
    certificate left at its start (the measured errors lie within them). ``"fallback"``: the
    safety net of :mod:`planner.nlp.fallback` (the rest of the last plan, the paper design's
    phase, a hold), counted in ``fallbacks``.

    Each policy keeps its own warm starts: a run's plans depend only on its own measurements.

    Parameters
    ----------
    problem : Problem
        The compiled scenario (a Scenario is compiled).
    options : NlpOptions, optional
    vmax, amax : float, optional
        Limits (default: the scenario's, else none).

    Examples
    --------
    >>> pol = NlpPolicy("paper-simulation", vmax=5.54, amax=39.3)
    >>> t_exit = pol.begin(0.0, 0.0, 0.01)
    >>> pol.schedule[0].kind, pol.certificates[0].passed
    ('stable', True)
    """

    name = "nlp"
    safety_net = staticmethod(recover)

    def __new__(cls, problem=None, options: NlpOptions | None = None, **kw):
        # the "optimal" family plans trajectories in the plane: its own policy, and the
        # default wherever the blend families do not apply (Problem.default_transitions)
        if cls is NlpPolicy and options is None and problem is not None and \
                as_problem(problem).default_transitions == "optimal":
            options = NlpOptions(transitions="optimal")
        if cls is NlpPolicy and options is not None and options.transitions == "optimal":
            from .plane_plans import PlanePolicy

            pol = PlanePolicy(problem, options, **kw)
            pol.safety_net = recover
            return pol
        return super().__new__(cls)

    def __init__(self, problem, options: NlpOptions | None = None, *, vmax=None, amax=None):
        super().__init__(problem)
        pb = self.problem
        self.options = options or NlpOptions()
        refusal = pb.family_error(self.options.transitions)
        if refusal is not None:
            raise ScenarioError(refusal)
        step = self.options.remeasure
        if step is not None and step < pb.scenario.simulation.dt:
            raise ValueError(f"remeasure = {step:g} s is shorter than the simulation step "
                             f"dt = {pb.scenario.simulation.dt:g} s")
        self.vmax = vmax if vmax is not None else pb.limits.speed
        self.amax = amax if amax is not None else pb.limits.accel
        self.cbm = pb.bound_model(self.options.method)
        H = pb.design.horizon
        self.programs = {"S": program(pb, "S" + "XS" * H, self.options),
                         "X": program(pb, "XS" * H, self.options)}
        if self.options.transitions == "free":
            # a stable phase that starts at rest (at t = 0 and at checkpoints) has no brake
            self.programs["R"] = program(pb, "R" + "XS" * H, self.options)
        # built now, not in a switch: the fast path's KKT systems and the nominal starts
        # (cached with the programs: the next policies of the problem find them)
        for prog in self.programs.values():
            if self.options.fast_path:
                prog.prepare_fast_path()
            for first in (False, True):
                nominal_start(prog, vmax=self.vmax, amax=self.amax, first=first)
        self.warm = {}            # pattern -> the last successful solve's warm start
        self.certificates = []
        self.radial_speed = 0.0   # of the reference at the end of the applied phases
        self.fallbacks = []       # (time, attempts) of the phases planned by the fallback
        self.learner = self.make_learner()
        self.remaining = []           # the rest of the last certified horizon: (kind, segments)

    def _plan(self, start, t, e1, e2):
        """Plan from the measured errors: ``(solution, segments, hold)``."""
        prog = self.programs[start]
        if start == "S" and "R" in self.programs and self.radial_speed == 0.0:
            prog = self.programs["R"]
        hold = 0.0
        E1, E2 = e1, e2
        if start == "S":
            # the reference's distance to the boundary (a depth past the centre: the far side)
            R = self.problem.max_depth
            room = R - abs(R - self.depth)
            hold = float(self.cbm.hold_time(e1, e2, room - self.options.margin))
            if not math.isfinite(hold):
                raise PlanningError(self.problem.uncertifiable(
                    e1, e2, t, f"at depth {self.depth:.3g} m"))
            if hold > 0:
                if abs(self.radial_speed) > 1e-9:
                    raise PlanningError(f"the state is not certainly inside at the end of the "
                                        f"excursion (t = {t:.3f} s) and the reference is moving",
                                        FailureKind.SOLVER)
                E1, E2 = (float(v) for v in self.cbm.grow(e1, e2, hold))
        limits = type(self.problem.limits)(self.vmax, self.amax)
        warm = self.warm.get(prog.pattern)
        if warm is None:        # the run's first solve of it: the program's own nominal optimum
            warm = nominal_start(prog, vmax=self.vmax, amax=self.amax, first=not self.schedule)
        rungs = (["warm", "last point"] if warm is not None else []) + ["cold", "perturbed"]
        relaxed = self._before_first_exit()
        res = climb(prog, rungs, t0=t + hold, E1=E1, E2=E2, depth=self.depth,
                    radial_speed=self.radial_speed, vmax=self.vmax, amax=self.amax, warm=warm,
                    rng=np.random.default_rng(len(self.schedule)),
                    segments_of=lambda sol: phases_to_segments(t, self.depth, sol.phases,
                                                               hold=hold),
                    certify=lambda segs, lim: self._certify_first(segs, e1, e2, lim, relaxed),
                    rate=self.error_rate())
        if res.warm_start is not None and self.schedule:
            # (the mission's first solve starts far from the steady cycles: the next solve
            # of its program starts from the nominal optimum instead)
            self.warm[prog.pattern] = res.warm_start
        if res.found:
            self.certificates.append(res.certificate)
            return res.solution, res.segments, hold
        # on_failure="fallback": the safety net (planner.nlp.fallback) tries the rest of the
        # last plan first, then this phase of the paper's design, then a hold
        fallback = (None if self.options.on_failure == "fallback"
                    else self._fallback(start, t, e1, e2, hold, limits))
        if fallback is not None:
            self.fallbacks.append((t, res.attempts))
            if self.options.on_failure == "warn":
                warnings.warn(f"NLP found no certified plan at t = {t:.3f} s; flying the "
                              f"paper's design ({'; '.join(map(str, res.attempts))})",
                              PlanningWarning, stacklevel=3)
            return fallback
        error = planning_error(self.problem, self.cbm, E1, E2, start, self.vmax, self.amax,
                               res.attempts)
        if self.options.on_failure == "warn" and self.remaining and \
                abs(self.remaining[0][1][0].t0 - t) < 1e-6:
            warnings.warn(f"{error}; flying the rest of the plan certified at the previous "
                          f"switch", PlanningWarning, stacklevel=3)
            return None
        raise error

    def _certify_first(self, segs, e1, e2, limits, relaxed):
        """The certificate of the phase a plan flies first (its hold included), from the
        measured errors: the rest of the horizon is certified when it is flown
        (:meth:`take_remaining`), from the bounds this certificate leaves at its end."""
        ref = Reference(self.geometry, list(segs))
        t1 = phase_intervals(ref)[0][2]
        return certify(ref, self.problem, e1, e2, t1=t1, limits=limits,
                       first_stable_relaxed=relaxed)

    def _fallback(self, start, t, e1, e2, hold, limits):
        """The paper's design with tight dwell times, taken only if it passes the certificate."""
        pb, bm = self.problem, self.cbm
        d = pb.design
        E1, E2 = (float(v) for v in bm.grow(e1, e2, hold)) if hold > 0 else (e1, e2)
        if start == "S":
            eta = max(d.exit_depth, 3 * math.sqrt(2 * pb.V_T) + 2 * self.options.margin)
            for factor in (1.0, 1.5, 2.0, 3.0):
                Ta = max(d.alpha, float(bm.min_dwell(E1, E2))) * factor + 0.05
                s0 = self._slope_from(t + hold, self.depth, eta, Ta)
                ph = PlannedStable(Ta, eta, 0.0, (Piece("stable", self.depth, eta, Ta, s0),))
                segs = phases_to_segments(t, self.depth, [ph], hold=hold)
                cert = certify(Reference(self.geometry, list(segs)), pb, e1, e2, limits=limits,
                               first_stable_relaxed=self._before_first_exit())
                if cert.passed:
                    self.certificates.append(cert)
                    return _fallback_solution(ph), segs, hold
            return None
        Tx = float(bm.max_dwell(E1, E2))
        for factor in (0.9, 0.75, 0.6):
            T = Tx * factor
            T1, T2, T3 = (p * T for p in d.partition)
            s0 = self._slope_from(t, self.depth, None, T1)
            ph = PlannedExcursion(T1, T2, T3, d.cushion, 0.0,
                                  (Piece("exit", self.depth, None, T1, s0),
                                   Piece("path", None, None, T2),
                                   Piece("return", None, d.cushion, T3)))
            segs = phases_to_segments(t, self.depth, [ph])
            e1x, e2x = (float(v) for v in bm.grow(E1, E2, T))
            tail = max(d.alpha, float(bm.min_dwell(e1x, e2x))) + 0.1
            check = segs + [Segment(t + T, t + T + tail, d.cushion, d.cushion, "hold")]
            cert = certify(Reference(self.geometry, check), pb, e1, e2, limits=limits)
            if cert.passed:
                self.certificates.append(cert)
                return _fallback_solution(ph), segs, 0.0
        return None

    def _before_first_exit(self):
        """Still in the first stable phase (its start may exceed V_M)."""
        return not any(r.kind == "excursion" for r in self.schedule)

    def _slope_from(self, t, depth_from, depth_to, T):
        """Start slope that keeps the reference's current radial speed."""
        if self.radial_speed == 0.0:
            return 0.0
        dr = float(self.geometry.radius(np.array([t]), depth_to)[0]
                   - self.geometry.radius(np.array([t]), depth_from)[0])
        return self.radial_speed * T / dr

    def _split(self, t, segs, hold, phases):
        """The segments of the hold and the first planned phase, and the rest of the horizon
        by phase."""
        ends, end = [], t + hold
        for ph in phases:
            end += ph.duration
            ends.append((ph.kind, end))
        first = [s for s in segs if s.t1 <= ends[0][1] + 1e-9]
        rest, a = [], ends[0][1]
        for kind, b in ends[1:]:
            chunk = [s for s in segs if a - 1e-9 <= s.t0 and s.t1 <= b + 1e-9]
            if chunk:
                rest.append((kind, chunk))
            a = b
        return first, rest

    def _cut_at_checkpoint(self, first):
        """The segments up to the next checkpoint, when the phase holds long enough, and the
        segments after it."""
        step = self.options.remeasure
        if step is None:
            return first, []
        for i, seg in enumerate(first):
            if seg.phase == "stable" and seg.start == seg.end and seg.duration > step + 0.02:
                self.checkpoint = True
                self.depth, self.radial_speed = seg.start, 0.0
                cut = seg.t0 + step
                after = [Segment(cut, seg.t1, seg.start, seg.end, "stable")] + first[i + 1:]
                return first[:i] + [Segment(seg.t0, cut, seg.start, seg.end, "stable")], after
        return first, []

    def take_remaining(self, kind):
        """The next phase of the last planned horizon (``on_failure="warn"``), certified from
        the bounds the last certificate left at its start (the measured errors lie within
        them)."""
        k, segs = self.remaining.pop(0)
        if k != kind:
            raise PlanningError(f"the rest of the previous plan starts with a {k} phase, not "
                                f"a {kind} phase", FailureKind.SOLVER)
        last_cert = self.certificates[-1]
        if segs[-1].t1 > last_cert.t[-1] + 1e-9:     # not certified yet (a checkpoint's is)
            if abs(segs[0].t0 - last_cert.t[-1]) > 1e-6:
                raise PlanningError(f"the rest of the previous plan starts at "
                                    f"{segs[0].t0:.3f} s, its bounds end at "
                                    f"{last_cert.t[-1]:.3f} s", FailureKind.SOLVER)
            later = segs + [s for _, chunk in self.remaining for s in chunk]
            cert = certify(Reference(self.geometry, later), self.problem,
                           float(last_cert.E1[-1]), float(last_cert.E2[-1]), t1=segs[-1].t1,
                           limits=type(self.problem.limits)(self.vmax, self.amax),
                           first_stable_relaxed=False)
            if not cert.passed:
                raise PlanningError(f"the rest of the previous plan fails the certificate "
                                    f"from the bounds at {segs[0].t0:.3f} s: "
                                    f"{cert.failures[0]}", FailureKind.SOLVER)
            self.certificates.append(cert)
        last = segs[-1]
        self.depth, self.radial_speed = last.end, 0.0
        if last.slope1 != 0.0:       # it ends moving: the slope times the radial gap
            r = lambda depth: float(self.geometry.radius(np.array([last.t1]), depth)[0])  # noqa
            self.radial_speed = last.slope1 * (r(last.end) - r(last.start)) / last.duration
        return segs

    def paper_phase(self, kind, t, e1, e2):
        """The phase ``kind`` of the paper's design from the measured errors, with tight dwell
        times and the reference's current radial speed kept (:meth:`_fallback`), flown when it
        passes the certificate: ``(segments, record)``, else ``None``. The safety net's second
        rung (:mod:`planner.nlp.fallback`)."""
        hold = 0.0
        if kind == "stable":
            R = self.problem.max_depth
            room = R - abs(R - self.depth)
            hold = float(self.cbm.hold_time(e1, e2, room - self.options.margin))
            if not math.isfinite(hold) or (hold > 0 and abs(self.radial_speed) > 1e-9):
                return None
        limits = type(self.problem.limits)(self.vmax, self.amax)
        planned = self._fallback("S" if kind == "stable" else "X", t, e1, e2, hold, limits)
        if planned is None:
            return None
        return (self._fly_stable if kind == "stable" else self._fly_excursion)(t, e1, e2,
                                                                                planned)

    def plan_stable(self, t, e1, e2):
        planned = self._plan("S", t, e1, e2)
        if planned is None:
            segs = self.take_remaining("stable")
            return segs, PhaseRecord("stable", t, segs[-1].t1 - t, e1, e2,
                                     float(self.cbm.min_dwell(e1, e2)),
                                     exit_depth=self.depth)
        return self._fly_stable(t, e1, e2, planned)

    def _fly_stable(self, t, e1, e2, planned):
        sol, segs, hold = planned
        ph = sol.phases[0]
        first, rest = self._split(t, segs, hold, sol.phases)
        self.depth = ph.exit_depth
        self.radial_speed = ph.exit_speed
        first, after = self._cut_at_checkpoint(first)
        self.remaining = ([("stable", after)] if after else []) + rest
        dur = first[-1].t1 - t
        return first, PhaseRecord("stable", t, dur, e1, e2, float(self.cbm.min_dwell(e1, e2)),
                                  exit_depth=ph.exit_depth, solve_ms=sol.solve_ms,
                                  iterations=sol.iterations)

    def plan_excursion(self, t, e1, e2):
        planned = self._plan("X", t, e1, e2)
        if planned is None:
            segs = self.take_remaining("excursion")
            return segs, PhaseRecord.flown_excursion(t, segs, e1, e2, self.cbm.max_dwell(e1, e2),
                                                     self.depth)
        return self._fly_excursion(t, e1, e2, planned)

    def _fly_excursion(self, t, e1, e2, planned):
        sol, segs, _ = planned
        ph = sol.phases[0]
        first, self.remaining = self._split(t, segs, 0.0, sol.phases)
        Tx = first[-1].t1 - t
        self.depth = ph.cushion
        self.radial_speed = -ph.entry_speed
        return first, PhaseRecord("excursion", t, Tx, e1, e2, float(self.cbm.max_dwell(e1, e2)),
                                  weights=(ph.T1 / Tx, ph.T2 / Tx, ph.T3 / Tx),
                                  cushion=ph.cushion, solve_ms=sol.solve_ms,
                                  iterations=sol.iterations)


def _fallback_solution(phase) -> ProgramSolution:
    """A solution-like record of a phase planned by the fallback design."""
    return ProgramSolution((phase,), math.nan, "fallback", True, 0, 0.0)
