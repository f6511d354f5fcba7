"""The best smootherstep design under given limits, by a grid over weights and cushion depth."""

from __future__ import annotations

import itertools
import time

import numpy as np

from .plan import GridChoice, Plan
from .problem import as_problem
from .records import SolverStats, cycles_of
from .scenario import Limits
from .smootherstep import steady_cycles

__all__ = ["best_smootherstep"]


def best_smootherstep(problem, *, cycles: int = 2, vmax: float | None = None,
                      amax: float | None = None, method: str = "tight", p1=None, p3=None,
                      cushions=None) -> Plan | None:
    """The best certified smootherstep design under the limits, over a grid of ``p`` and depth.

    Runs start from the exit state (:meth:`planner.problem.Problem.exit_state`), like
    ``planner.plan(..., start="exit")``, so both designs are compared on the same steady
    cycles. Returns ``None`` when no grid point passes the certificate.

    Examples
    --------
    >>> best = best_smootherstep("paper-simulation", cycles=1, vmax=6.0, amax=40.0, p1=[0.3],
    ...                          p3=[0.3], cushions=[0.9])
    >>> best is not None and best.certificate.passed, best.grid.cushion
    (True, 0.9)
    """
    pb = as_problem(problem)
    R = pb.max_depth
    p1 = p1 if p1 is not None else np.arange(0.1, 0.51, 0.1)
    p3 = p3 if p3 is not None else np.arange(0.1, 0.51, 0.1)
    cushions = cushions if cushions is not None else np.linspace(0.4 * R, R, 5)
    limits = Limits(vmax if vmax is not None else pb.limits.speed,
                    amax if amax is not None else pb.limits.accel)
    best, best_share = None, -1.0
    tic = time.perf_counter()
    for a, c, depth in itertools.product(p1, p3, cushions):
        if a + c > 1.0 + 1e-12 or depth > R:
            continue
        part = (float(a), float(max(0.0, 1.0 - a - c)), float(c))
        out = steady_cycles(pb, part, float(depth), cycles=cycles, method=method, limits=limits)
        if out is None:
            continue
        ref, cert = out
        share = ref.on_path_time() / ref.t_end
        if share > best_share:
            best_share = share
            best = (ref, cert, GridChoice(part, float(depth)))
    if best is None:
        return None
    ref, cert, choice = best
    stats = SolverStats("grid", True, 0, (time.perf_counter() - tic) * 1e3)
    return Plan(pb, "smootherstep", method, ref, cycles_of(ref), cert, stats, pb.exit_state(),
                choice)
