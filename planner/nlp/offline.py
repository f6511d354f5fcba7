"""The NLP design offline: one program over N cycles, worst-case bounds chained."""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from ..certificate import Certificate, certify
from ..policy import PlanningError
from ..problem import as_problem
from ..reference import Reference
from .cache import program, short_solution
from .diagnose import planning_error
from .ladder import climb
from .options import NlpOptions
from .program import ProgramSolution
from .unpack import phases_to_segments

__all__ = ["OfflinePlan", "plan_offline", "STARTS", "TILE_CYCLES", "tiled"]

STARTS = ("initial", "exit")
"""Where an offline plan starts: the scenario's initial errors, or the exit state."""

TILE_CYCLES = 2
"""Cycles of the short program whose optimum, repeated, starts a longer one."""


def _phase_blocks(prog):
    """The variables of each phase of a program, in order (each ends at its lifted state)."""
    blocks, a = [], 0
    for _, _, i_e2 in prog.lifted:
        blocks.append(np.arange(a, i_e2 + 1))
        a = i_e2 + 1
    return blocks


def tiled(short, x_short, long, t0: float) -> np.ndarray:
    """A point of the program ``long`` from a point of ``short`` (the same pattern with fewer
    cycles): its first phases and its last cycle as in ``short``, every cycle between them
    as ``short``'s first cycle; the switching times accumulated from ``t0``, the totals
    scaled.

    Examples
    --------
    >>> from planner.problem import as_problem
    >>> pb = as_problem("paper-simulation")
    >>> short, long = program(pb, "XS" * 2, NlpOptions()), program(pb, "XS" * 5, NlpOptions())
    >>> x = tiled(short, short.initial_guess(0.0, 0.0, 0.014, 0.03), long, 0.0)
    >>> x.size == long.n_var
    True
    """
    src_blocks, dst_blocks = _phase_blocks(short), _phase_blocks(long)
    lead = 1 if short.pattern[0] != "X" else 0     # a first stable phase before the cycles
    P, K = len(dst_blocks), len(src_blocks)
    source = [j if j < lead else (K - (P - j) if j >= P - 2 else lead + (j - lead) % 2)
              for j in range(P)]
    times = [t0] + [float(x_short[i]) for i, _, _ in short.lifted]
    x = np.zeros(long.n_var)
    t = t0
    for j, k in enumerate(source):
        x[dst_blocks[j]] = x_short[src_blocks[k]]
        t += times[k + 1] - times[k]
        x[long.lifted[j][0]] = t
    span = times[-1] - t0
    x[-2:] = x_short[-2] * (t - t0) / span, t - t0     # the objective's time, the duration
    return x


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
            raise PlanningError(pb.start_failure(E1, E2, depth))
        e1, e2 = ((float(v) for v in cbm.grow(E1, E2, hold)) if hold > 0 else (E1, E2))
        # free transitions: the first stable phase starts at rest, no brake
        pattern = ("R" if options.transitions == "free" else "S") + "XS" * N
    prog = program(pb, pattern, options)
    start_point = None
    if N > TILE_CYCLES:
        # the long program from the short one's optimum, its cycles repeated: IPOPT then
        # takes about as many iterations for 100 cycles as for 5
        short = program(pb, pattern[:len(pattern) - 2 * (N - TILE_CYCLES)], options)
        sol = short_solution(short, hold, e1, e2, depth, vmax, amax)
        if sol is not None:
            start_point = tiled(short, sol.x, prog, hold)
    rungs = (["start"] if start_point is not None else []) + ["cold", "perturbed", "perturbed"]
    res = climb(prog, rungs, t0=hold, E1=e1, E2=e2, depth=depth, start=start_point,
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
