"""The paper's design (eq. 25-26): smootherstep blends, fixed weights, online dwell times."""

from __future__ import annotations

import math

from .policy import PhaseRecord, PlanningError, Policy
from .reference import PATH, Segment

__all__ = ["SmootherstepPolicy", "excursion_segments"]


def excursion_segments(t: float, durations, exit_depth: float, cushion: float,
                       slopes=(0.0, 0.0, 0.0, 0.0)):
    """The excursion's segments: exit point -> ``g``, on ``g``, ``g`` -> cushion point.

    ``slopes`` are the end slopes of the exit and return blends (zero: the paper's).

    Examples
    --------
    >>> [s.phase for s in excursion_segments(0.0, (0.3, 0.4, 0.3), 0.0, 0.9)]
    ['exit', 'path', 'return']
    """
    T1, T2, T3 = durations
    segs = [Segment(t, t + T1, exit_depth, PATH, "exit", slopes[0], slopes[1])]
    if T2 > 0:
        segs.append(Segment(t + T1, t + T1 + T2, PATH, PATH, "path"))
    segs.append(Segment(t + T1 + T2, t + T1 + T2 + T3, PATH, cushion, "return", slopes[2],
                        slopes[3]))
    return segs


class SmootherstepPolicy(Policy):
    """The paper's switching trajectory as an online policy (its Section VII simulation).

    At the end of each excursion the min dwell is computed from the measured ``V`` (eq. 21,
    at least ``alpha``); at the end of each stable phase the max dwell (eq. 22, or the
    Appendix's or the tight bound, as the scenario says) and split by ``p1, p2, p3``.

    Examples
    --------
    >>> from planner.scenario import BUILTIN_SCENARIOS
    >>> pol = SmootherstepPolicy(BUILTIN_SCENARIOS["paper-simulation"]())
    >>> round(pol.begin(0.0, 0.0, 2e-4 ** 0.5), 3)  # V(0) = V_T: only alpha
    0.1
    >>> round(pol.switch(0.1, 0.0, 2e-4 ** 0.5) - 0.1, 3)  # the max dwell of eq. (22)
    2.147
    """

    name = "smootherstep"

    def plan_stable(self, t, e1, e2):
        d = self.scenario.design
        bound = float(self.bounds.min_dwell(e1, e2))
        if not math.isfinite(bound):
            raise PlanningError(f"min dwell: V = {0.5 * (e1 * e1 + e2 * e2):.4g} never falls to "
                                f"V_T = {self.scenario.bounds.V_T:g}")
        dt_a = max(d.alpha, bound)
        seg = Segment(t, t + dt_a, self.depth, d.exit_depth, "stable")
        self.depth = d.exit_depth
        return [seg], PhaseRecord("stable", t, dt_a, e1, e2, bound, exit_depth=d.exit_depth)

    def plan_excursion(self, t, e1, e2):
        d = self.scenario.design
        dt_u = float(self.bounds.max_dwell(e1, e2))
        if not dt_u > 1e-6:
            raise PlanningError(f"max dwell: V = {0.5 * (e1 * e1 + e2 * e2):.4g} at the exit "
                                f"leaves no time outside (V_M = {self.scenario.bounds.V_M:g})")
        durations = tuple(p * dt_u for p in d.partition)
        segs = excursion_segments(t, durations, self.depth, d.cushion)
        self.depth = d.cushion
        return segs, PhaseRecord("excursion", t, dt_u, e1, e2, dt_u, weights=d.partition,
                                 cushion=d.cushion)
