"""The paper's design (eq. 25-26): smootherstep blends, fixed weights, dwell times from bounds."""

from __future__ import annotations

import math

import numpy as np

from .certificate import certify
from .policy import PhaseRecord, PlanningError, Policy
from .problem import as_problem
from .reference import PATH, Reference, Segment

__all__ = ["SmootherstepPolicy", "excursion_segments", "worst_case_plan", "steady_cycles",
           "held_cycles"]


def excursion_segments(t: float, durations, exit_depth: float, cushion: float,
                       slopes=(0.0, 0.0, 0.0, 0.0), members=(0, 0)):
    """The excursion's segments: exit point -> ``g``, on ``g``, ``g`` -> cushion point.

    ``slopes`` are the end slopes of the exit and return blends (zero: the paper's);
    ``members`` the regions of ``F`` it leaves and returns to.

    Examples
    --------
    >>> [s.phase for s in excursion_segments(0.0, (0.3, 0.4, 0.3), 0.0, 0.9)]
    ['exit', 'path', 'return']
    """
    T1, T2, T3 = durations
    out, back = members
    segs = [Segment(t, t + T1, exit_depth, PATH, "exit", slopes[0], slopes[1], out)]
    if T2 > 0:
        segs.append(Segment(t + T1, t + T1 + T2, PATH, PATH, "path", member=back))
    segs.append(Segment(t + T1 + T2, t + T1 + T2 + T3, PATH, cushion, "return", slopes[2],
                        slopes[3], back))
    return segs


class SmootherstepPolicy(Policy):
    """The paper's switching trajectory as an online policy (its Section VII simulation).

    At the end of each excursion the min dwell is computed from the measured ``V`` (eq. 21,
    at least ``alpha``); at the end of each stable phase the max dwell (eq. 22, or the
    Appendix's or the tight bound, as the scenario says) and split by ``p1, p2, p3``. With
    several regions, an excursion leaves the region the reference is in and returns to the one
    nearest to ``g`` at its scheduled end.

    Examples
    --------
    >>> pol = SmootherstepPolicy("paper-simulation")
    >>> round(pol.begin(0.0, 0.0, 2e-4 ** 0.5), 3)  # V(0) = V_T: only alpha
    0.1
    >>> round(pol.switch(0.1, 0.0, 2e-4 ** 0.5) - 0.1, 3)  # the max dwell of eq. (22)
    2.147
    """

    name = "smootherstep"

    def plan_stable(self, t, e1, e2):
        d = self.problem.design
        bound = float(self.bounds.min_dwell(e1, e2))
        if not math.isfinite(bound):
            raise PlanningError(f"min dwell: V = {0.5 * (e1 * e1 + e2 * e2):.4g} never falls to "
                                f"V_T = {self.problem.V_T:g}")
        dt_a = max(d.alpha, bound)
        seg = Segment(t, t + dt_a, self.depth, d.exit_depth, "stable", member=self.member)
        self.depth = d.exit_depth
        return [seg], PhaseRecord("stable", t, dt_a, e1, e2, bound, exit_depth=d.exit_depth)

    def plan_excursion(self, t, e1, e2):
        d = self.problem.design
        dt_u = float(self.bounds.max_dwell(e1, e2))
        if not dt_u > 1e-6:
            raise PlanningError(f"max dwell: V = {0.5 * (e1 * e1 + e2 * e2):.4g} at the exit "
                                f"leaves no time outside (V_M = {self.problem.V_M:g})")
        durations = tuple(p * dt_u for p in d.partition)
        back = int(self.geometry.nearest(t + dt_u))
        segs = excursion_segments(t, durations, self.depth, d.cushion,
                                  members=(self.member, back))
        self.depth, self.member = d.cushion, back
        return segs, PhaseRecord("excursion", t, dt_u, e1, e2, dt_u, weights=d.partition,
                                 cushion=d.cushion)


def worst_case_plan(problem, cycles: int) -> tuple[Reference, tuple]:
    """The paper's design from the initial errors, the measured errors at each switch replaced
    by their worst-case bounds, chained over ``cycles`` excursions.

    Returns the reference and the initial errors ``(||e1(0)||, ||e2(0)||)``.
    """
    pb = as_problem(problem)
    pol = SmootherstepPolicy(pb)
    E = pb.initial_errors(pol.start_point(0.0))
    bm = pol.bounds
    e1, e2 = E
    t = pol.begin(0.0, e1, e2)
    e1, e2 = (float(v) for v in bm.decay(e1, e2, t))
    for _ in range(cycles):
        t_next = pol.switch(t, e1, e2)
        e1, e2 = (float(v) for v in bm.grow(e1, e2, t_next - t))
        t, t_next = t_next, pol.switch(t_next, e1, e2)
        e1, e2 = (float(v) for v in bm.decay(e1, e2, t_next - t))
        t = t_next
    return pol.reference, E


def steady_cycles(problem, partition, cushion: float, *, cycles: int = 2,
                  method: str = "tight", stable_factors=(1.0, 1.25, 1.5, 2.0, 3.0),
                  limits=None, margin: float = 2e-3, exit_depth: float | None = None):
    """A certified steady run of the paper's design from the exit state, or ``None``.

    Each excursion leaves from ``exit_depth`` (default :meth:`Problem.exit_depth`) and lasts
    the max dwell of ``method`` from the bound state, shortened so that the reach at its end
    fits the cushion (less ``margin``); each stable phase lasts the min dwell times the
    smallest factor of ``stable_factors`` that passes the certificate.

    Returns ``(reference, certificate)`` or ``None``.
    """
    pb = as_problem(problem)
    bm = pb.bound_model(method)
    exit_depth = pb.exit_depth() if exit_depth is None else exit_depth
    for factor in stable_factors:
        e1, e2 = pb.exit_state()
        segs, t, ok = [], 0.0, True
        member = int(pb.geometry.nearest(0.0))
        for _ in range(cycles):
            T = min(float(bm.max_dwell(e1, e2)), float(bm.fit_time(e1, e2, cushion - margin)))
            if T <= 0.05:
                ok = False
                break
            back = int(pb.geometry.nearest(t + T))
            segs += excursion_segments(t, tuple(p * T for p in partition), exit_depth, cushion,
                                       members=(member, back))
            member = back
            e1, e2 = (float(v) for v in bm.grow(e1, e2, T))
            t += T
            Ta = max(pb.design.alpha, float(bm.min_dwell(e1, e2))) * factor
            if not math.isfinite(Ta):
                ok = False
                break
            segs.append(Segment(t, t + Ta, cushion, exit_depth, "stable", member=member))
            e1, e2 = (float(v) for v in bm.decay(e1, e2, Ta))
            t += Ta
        if not ok:
            return None
        ref = Reference(pb.geometry, segs)
        cert = certify(ref, pb, *pb.exit_state(), limits=limits, first_stable_relaxed=False)
        if cert.passed:
            return ref, cert
    return None


def held_cycles(problem, cycles: int, *, method: str = "tight", limits=None,
                margin: float = 2e-3, stable_factors=(1.0, 1.25, 1.5, 2.0, 3.0),
                excursion_factors=(1.0, 0.9, 0.75)):
    """The paper's design from the initial errors with the NLP's start, or ``None``: the
    reference holds at the cushion point until the state is certainly inside (the bound's
    ``hold_time``), then ``cycles`` of the paper's phases with tight dwell times, chained on
    the worst-case bounds: each stable phase the min dwell (at least ``alpha``) times a factor
    of ``stable_factors``, each excursion the max dwell, shortened so that the reach at its end
    fits the cushion (less ``margin``), times a factor of ``excursion_factors``; the first pair
    of factors whose plan passes the certificate.

    The hold is computed for the start point's own depth (on a polygon the anchor at
    ``cushion`` may lie shallower); ``None`` where the state cannot be certified inside there.

    The NLP's safety net offline (:func:`planner.plan` with ``on_failure="fallback"``): where the
    paper's own plan from the initial errors leaves the first stable phase never certainly
    inside. The excursions leave from the depth ``max(exit_depth, 3 sqrt(2 V_T) + 2 margin)``,
    where a state within the reach at ``V_T`` is inside (condition 6 at the exit's start), as
    the NLP's online fallback does.

    Returns ``(reference, certificate, initial_errors)`` or ``None``.

    Examples
    --------
    >>> ref, cert, E = held_cycles("paper-simulation", 2)
    >>> cert.passed, ref.segments[0].start == ref.segments[0].end == 0.9
    (True, True)
    """
    pb = as_problem(problem)
    bm = pb.bound_model(method)
    d = pb.design
    member = pb.start_member
    # the exit from a depth where a state within the reach at V_T is inside (condition 6 at
    # the exit's start; the NLP's online fallback takes the same)
    eta = max(d.exit_depth, 3 * math.sqrt(2 * pb.V_T) + 2 * margin)
    start = pb.point_at_depth(d.cushion, 0.0, member)
    E0 = pb.initial_errors(start)
    # the start point's own depth (on a polygon the anchor may lie shallower than asked)
    pos = list(pb.geometry.position)
    real = -float(pb.geometry.signed_distance(start[pos][None], np.array([0.0]),
                                              member=member)[0])
    hold = float(bm.hold_time(*E0, min(real, d.cushion) - 2 * margin))
    if not math.isfinite(hold):
        return None
    for fs in stable_factors:
        for fx in excursion_factors:
            e1, e2 = (float(v) for v in bm.grow(*E0, hold)) if hold > 0 else E0
            segs = ([Segment(0.0, hold, d.cushion, d.cushion, "stable", member=member)]
                    if hold > 0 else [])
            t, depth, ok = hold, d.cushion, True
            for k in range(cycles + 1):
                Ta = max(d.alpha, float(bm.min_dwell(e1, e2))) * fs
                if not math.isfinite(Ta):
                    ok = False
                    break
                end = eta if k < cycles else depth
                segs.append(Segment(t, t + Ta, depth, end, "stable", member=member))
                e1, e2 = (float(v) for v in bm.decay(e1, e2, Ta))
                t += Ta
                if k == cycles:
                    break
                T = fx * min(float(bm.max_dwell(e1, e2)),
                             float(bm.fit_time(e1, e2, d.cushion - margin)))
                if not T > 0.05:
                    ok = False
                    break
                back = int(pb.geometry.nearest(t + T))
                segs += excursion_segments(t, tuple(p * T for p in d.partition), eta,
                                           d.cushion, members=(member, back))
                member, depth = back, d.cushion
                e1, e2 = (float(v) for v in bm.grow(e1, e2, T))
                t += T
            if not ok:
                continue
            ref = Reference(pb.geometry, segs)
            cert = certify(ref, pb, *E0, limits=limits, first_stable_relaxed=True)
            if cert.passed:
                return ref, cert, E0
    return None
