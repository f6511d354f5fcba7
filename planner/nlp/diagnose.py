"""Why no certified plan exists: the binding condition, named with its numbers."""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from ..policy import FailureKind, PlanningError

__all__ = ["Diagnosis", "diagnose", "planning_error", "SPEED_PEAK", "ACCEL_PEAK"]

SPEED_PEAK = 1.875
"""Largest ``S'(r)`` of the smootherstep: a blend's peak speed over its mean."""

ACCEL_PEAK = 10 / math.sqrt(3)
"""Largest ``|S''(r)|`` of the smootherstep."""


@dataclass(frozen=True)
class Diagnosis:
    """One line naming the condition, and whether it proves that no certified plan exists
    (``definite``: a lower bound on the time the transitions need already exceeds what the
    bounds allow)."""

    message: str
    definite: bool


def _fmt(v):
    return "none" if v is None else f"{v:.4g}"


def diagnose(problem, bm, E1: float, E2: float, start: str, vmax=None,
             amax=None, peaks=(SPEED_PEAK, ACCEL_PEAK)) -> Diagnosis:
    """Name the condition that makes the program infeasible, with its numbers.

    ``start`` is the phase the program starts with (``"S"`` or ``"X"``), ``(E1, E2)`` the
    bound state there. ``peaks``: a transition's peak speed and acceleration over those of a
    rest-to-rest move at its mean speed, the lower bounds of its time (the smootherstep's by
    default; ``(1.0, 0.0)``, the speed limit alone, for transitions of any shape and end
    speeds, the ``"optimal"`` family's).

    Examples
    --------
    >>> from planner.problem import as_problem
    >>> pb = as_problem("paper-simulation")
    >>> dg = diagnose(pb, pb.tight, 0.0, 0.01, "X", vmax=1.3, amax=1.0)
    >>> dg.definite, dg.message.split(" (")[0]
    (True, 'the excursion needs 5.48 s to reach the path and return')
    """
    pb = problem
    R = pb.max_depth
    gap = pb.path_clearance
    vmax = vmax or pb.limits.speed
    amax = amax or pb.limits.accel

    def t_min(D):
        out = 0.0
        if vmax:
            out = max(out, peaks[0] * D / vmax)
        if amax:
            out = max(out, math.sqrt(peaks[1] * D / amax))
        return out

    if start == "X" and bm.V(E1, E2) >= pb.V_M:
        return Diagnosis(f"V = {bm.V(E1, E2):.4g} at the exit already exceeds V_M = "
                         f"{pb.V_M:g}", True)
    if start == "S":
        e1, e2 = (float(v) for v in bm.decay(E1, E2, 60.0))
        if bm.V(e1, e2) > pb.V_T:
            return Diagnosis(f"V_T = {pb.V_T:g} is not reachable inside F: the bound settles at "
                             f"{bm.V(e1, e2):.4g} (raise V_T)", True)
        E1, E2 = pb.exit_state()
    Tmax = float(bm.max_dwell(E1, E2))
    reach_end = float(bm.reach(*bm.grow(E1, E2, Tmax)))
    need = t_min(gap) + t_min(gap + reach_end)
    limits = f"(speed limit {_fmt(vmax)} m/s, accel limit {_fmt(amax)} m/s^2)"
    if reach_end > R:
        Tfit = float(bm.fit_time(E1, E2, R))
        if need > Tfit:
            return Diagnosis(f"the excursion needs {need:.3g} s to reach the path and return "
                             f"{limits} but the cushion fits inside F (depth {R:g} m at most) "
                             f"only for {Tfit:.3g} s outside: raise the limits or V_M", True)
    if need > Tmax:
        return Diagnosis(f"the excursion needs {need:.3g} s to reach the path and return "
                         f"{limits} but the max dwell is {Tmax:.3g} s: raise the limits or V_M",
                         True)
    exit_state = np.allclose((E1, E2), pb.exit_state(), rtol=1e-9, atol=1e-12)
    source = (pb.describe_errors(E1, E2, "exit") if exit_state else
              f"the bound state where the excursion starts, ||e1|| = {E1:.4g}, ||e2|| = "
              f"{E2:.4g}")
    return Diagnosis(f"no certified plan found from {source} (max dwell {Tmax:.3g} s, "
                     f"transitions need at least {need:.3g} s)", False)


def planning_error(problem, bm, E1, E2, start, vmax, amax, attempts,
                   peaks=(SPEED_PEAK, ACCEL_PEAK)) -> PlanningError:
    """The error for a ladder that found no certified plan: the diagnosis and the attempts.

    Infeasible when the diagnosis is definite or IPOPT found the program infeasible;
    otherwise a solver failure.
    """
    dg = diagnose(problem, bm, E1, E2, start, vmax, amax, peaks)
    infeasible = dg.definite or any(a.infeasible for a in attempts)
    lines = "; ".join(dict.fromkeys(str(a) for a in attempts))
    return PlanningError(f"{dg.message} [{lines}]",
                         FailureKind.INFEASIBLE if infeasible else FailureKind.SOLVER, attempts)
