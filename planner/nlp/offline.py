"""The NLP design offline: one program over N cycles, worst-case bounds chained."""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from ..certificate import Certificate, certify
from ..policy import PlanningError
from ..problem import as_problem
from ..reference import Reference
from .cache import program
from .diagnose import planning_error
from .ladder import climb
from .options import NlpOptions
from .program import ProgramSolution
from .unpack import phases_to_segments

__all__ = ["OfflinePlan", "plan_offline", "STARTS"]

STARTS = ("initial", "exit")
"""Where an offline plan starts: the scenario's initial errors, or the exit state."""


@dataclass(frozen=True)
class OfflinePlan:
    """An offline NLP plan.

    Attributes
    ----------
    reference : Reference
    solution : ProgramSolution
    certificate : Certificate
    initial_errors : (float, float)
        The bound state the plan starts from.
    hold : float
        Time the reference holds at its start before the state is certainly inside (s).
    attempts : tuple of Attempt
        The ladder's attempts.
    """

    reference: Reference
    solution: ProgramSolution
    certificate: Certificate
    initial_errors: tuple
    hold: float
    attempts: tuple = ()


def plan_offline(problem, *, cycles: int | None = None, options: NlpOptions | None = None,
                 vmax=None, amax=None, start: str = "initial") -> OfflinePlan:
    """One program over ``cycles`` excursions, worst-case bounds chained.

    ``start="initial"`` plans from the scenario's initial errors (a first stable phase, then
    ``cycles`` excursions each followed by a stable phase); ``start="exit"`` plans steady cycles
    from the exit state ``Vbar = V_T`` at :meth:`~planner.problem.Problem.exit_depth`
    (excursions first).

    Raises :class:`~planner.policy.PlanningError` when no certified plan exists.

    Examples
    --------
    >>> off = plan_offline("paper-simulation", cycles=2, vmax=5.5, amax=38.0)
    >>> off.certificate.passed, off.solution.success
    (True, True)
    """
    pb = as_problem(problem)
    if start not in STARTS:
        raise ValueError(f"start = {start!r}: allowed: {', '.join(map(repr, STARTS))}")
    options = options or NlpOptions()
    N = cycles or pb.design.cycles
    cbm = pb.bound_model(options.method)
    vmax = vmax if vmax is not None else pb.limits.speed
    amax = amax if amax is not None else pb.limits.accel
    if start == "exit":
        depth = pb.exit_depth(method=options.method)
        E1, E2 = pb.exit_state()
        hold, e1, e2 = 0.0, E1, E2
        pattern = "XS" * N
    else:
        depth = pb.design.cushion
        E1, E2 = pb.initial_errors(pb.point_at_depth(depth))
        hold = float(cbm.hold_time(E1, E2, depth - 2 * options.margin))
        if not math.isfinite(hold):
            raise PlanningError(f"the initial state cannot be certified inside F: ||e1(0)|| = "
                                f"{E1:.4g}, ||e2(0)|| = {E2:.4g}, cushion depth {depth:g} m")
        e1, e2 = ((float(v) for v in cbm.grow(E1, E2, hold)) if hold > 0 else (E1, E2))
        # free transitions: the first stable phase starts at rest, no brake
        pattern = ("R" if options.transitions == "free" else "S") + "XS" * N
    prog = program(pb, pattern, options)
    res = climb(prog, ["cold", "perturbed", "perturbed"], t0=hold, E1=e1, E2=e2, depth=depth,
                vmax=vmax, amax=amax, rng=np.random.default_rng(0),
                segments_of=lambda sol: phases_to_segments(0.0, depth, sol.phases, hold=hold),
                certify=lambda segs, lim: certify(Reference(pb.geometry, list(segs)), pb, E1, E2,
                                                  limits=lim,
                                                  first_stable_relaxed=start == "initial"))
    if not res.found:
        raise planning_error(pb, cbm, e1, e2, pattern[0].replace("R", "S"), vmax, amax,
                             res.attempts)
    return OfflinePlan(Reference(pb.geometry, list(res.segments)), res.solution,
                       res.certificate, (E1, E2), hold, res.attempts)
