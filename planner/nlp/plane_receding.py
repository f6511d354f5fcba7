"""The receding-horizon point of a long ``"optimal"`` program: its cycles solved one at a time.

An offline plan of :mod:`planner.nlp.plane_plans` is one program over every cycle. Where its
solve fails (a rounded pentagon's 10-cycle plan under the smootherstep design's limits: the cold
rung hit IPOPT's iteration limit and the restoration failed), the same plan can still be made
the way the online policy makes it: each excursion with the stable phase after it planned by a
short program (``"RXS"``, then ``"SXS"``, as :class:`~planner.nlp.plane_plans.PlanePolicy`
plans at its switches) from where the phases before it end, under the same worst-case bounds.
The first phases of each short solution, laid end to end, are a point of the long program: its
rows hold there as they hold in each short solution (continuity from where the last phase
ends, each phase's own rows on its own samples), so its plan is certified like a solve's.
It is a point, not the long program's optimum: each short solve maximises its own cycles.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from .plane import PlaneStart, program
from .program import ProgramSolution, WarmStart

__all__ = ["RECEDING_STATUS", "RecedingFailed", "RecedingPoint", "chunks", "receding_point",
           "receding_solution"]

RECEDING_STATUS = "Receding_Horizon"
"""The status of a solution laid end to end from short solves (no solve of its own)."""

FEASIBLE = 1e-6
"""Largest row violation of the laid point that counts as a point of the long program (each
short solve meets its rows to IPOPT's tolerance, 1e-8)."""


@dataclass(frozen=True)
class RecedingPoint:
    """The point of a long program laid from short solves.

    Attributes
    ----------
    x : ndarray
        The point.
    warm_start : WarmStart
        The point with the short solves' multipliers, for a warm solve of the long program.
    iterations : int
        IPOPT's iterations over the short solves.
    solve_ms : float
        Their wall time (ms).
    violation : float
        The largest violation of the long program's rows at ``x``.
    parameters : ndarray
        The long program's parameters there, with the crossing features nearest ``x``.
    """

    x: np.ndarray
    warm_start: WarmStart
    iterations: int
    solve_ms: float
    violation: float
    parameters: np.ndarray


def chunks(pattern: str) -> list:
    """The phases of ``pattern`` that each short program plans, by index: everything up to and
    including an excursion, the last chunk with the final stable phase.

    Examples
    --------
    >>> chunks("RXSXS")
    [[0, 1], [2, 3, 4]]
    >>> chunks("XSXS")
    [[0], [1, 2, 3]]
    """
    out, cur = [], []
    for k, kind in enumerate(pattern):
        cur.append(k)
        if kind == "X":
            out.append(cur)
            cur = []
    if not out or not cur:
        raise ValueError(f"pattern = {pattern!r}: must end with a stable phase after an "
                         f"excursion")
    out[-1] += cur
    return out


class RecedingFailed(RuntimeError):
    """No point laid: a short solve failed on every start, or the laid point breaks a row of
    the long program; the message says which."""


def _short_solve(short, t, e1, e2, state, vmax, amax, warm):
    """``(solution, iterations, ms)``: the short program solved warm from ``warm`` (its last
    solution here), else from its paper-like guess; the first that succeeds, else the last
    failure. The guess made continuous is not tried as well: on two-zones' 6-cycle plan the
    chain then failed later (its ``SXS`` from 5.53 s), and the offline plan, which the long
    program's ``"continuous"`` rung certified (before the cold solves' acceptable
    termination), took 95.3 s of CPU instead of 51.4 s."""
    its, ms, sol = 0, 0.0, None
    for start in (["warm"] if warm is not None else []) + ["cold"]:
        kw = {"warm": warm} if start == "warm" else {}
        sol = short.solve(t, e1, e2, state, vmax=vmax, amax=amax, **kw)
        its, ms = its + sol.iterations, ms + sol.solve_ms
        if sol.success:
            break
    return sol, its, ms


def receding_point(long, t0, E1, E2, start: PlaneStart, vmax=None, amax=None):
    """The point of the program ``long`` laid from short solves, one per :func:`chunks` chunk,
    each from where the one before it ends (:func:`_short_solve`'s starts). Raises
    :class:`RecedingFailed` where a short solve fails or the laid point breaks a row of
    ``long`` by more than :data:`FEASIBLE`.

    Examples
    --------
    >>> from planner.nlp import NlpOptions
    >>> from planner.problem import as_problem
    >>> from planner.nlp.plane_plans import rest_start
    >>> pb = as_problem("paper-simulation")
    >>> long = program(pb, "XSXS", NlpOptions(transitions="optimal"))
    >>> first = rest_start(pb.geometry, pb.point_at_depth(pb.exit_depth(), 0.0, 0)[:2], 0.0, 0)
    >>> E1, E2 = pb.exit_state()
    >>> pt = receding_point(long, 0.0, E1, E2, first, vmax=5.54, amax=39.3)
    >>> pt.violation < 1e-6, pt.iterations > 0
    (True, True)
    """
    pb, opt, pat, mem = long.problem, long.options, long.pattern, long.members
    parts = chunks(pat)
    x = long.initial_guess(t0, E1, E2, start, vmax, amax)
    lam_x, lam_g = np.zeros(long.n_var), np.zeros(long.lbg.size)
    g = np.full(long.lbg.size, np.nan)
    t, e1, e2, state, where = t0, E1, E2, start, long.start_member
    last, its, ms = {}, 0, 0.0
    for ci, ch in enumerate(parts):
        tail = ci == len(parts) - 1
        short_pattern = "".join(pat[k] for k in ch) + ("" if tail else "S")
        short_members = tuple(mem[k] for k in ch) + (() if tail else (mem[ch[-1]],))
        short = program(pb, short_pattern, opt, short_members, where)
        key = (short_pattern, short_members, where)
        sol, n, cost = _short_solve(short, t, e1, e2, state, vmax, amax, last.get(key))
        its, ms = its + n, ms + cost
        if not sol.success:
            raise RecedingFailed(f"{sol.status} (the {short_pattern} from t = {t:.4g} s)")
        ws = last[key] = sol.warm_start
        for j, k in enumerate(ch):
            if not long.take_phase(k, short, j, ws, x, lam_x, lam_g, g):
                raise RecedingFailed(f"the {short_pattern}'s phase {j} is not the long "
                                     f"program's phase {k}")
        t, e1, e2, z = short.phase_end(ws.x, len(ch) - 1)
        state = PlaneStart(tuple(map(float, z[0:2])), tuple(map(float, z[2:4])),
                           tuple(map(float, z[4:6])))
        where = mem[ch[-1]]
    p = long.parameters(t0, E1, E2, start, vmax, amax)
    x = long.continuous(x, p)        # the sums of the long program (the rest already holds)
    pf = long.with_features(p, long.crossing_choice(x, p)[0])
    gx = long.constraints(x, pf)
    violation = float(np.max(np.maximum(long.lbg - gx, gx - long.ubg), initial=0.0))
    if not violation <= FEASIBLE:
        raise RecedingFailed(f"the laid point breaks a row of the long program by "
                             f"{violation:.3g} > {FEASIBLE:g}")
    return RecedingPoint(x, WarmStart(x, lam_x, lam_g, t0, g), its, ms, violation, pf)


def receding_solution(long, point: RecedingPoint) -> ProgramSolution:
    """``point`` as a solution of ``long`` (status :data:`RECEDING_STATUS`): its phases,
    share, the short solves' iterations and time, and its warm start."""
    return ProgramSolution(long.unpack(point.x, point.parameters), long.share_of(point.x),
                           RECEDING_STATUS, True, point.iterations, point.solve_ms,
                           point.warm_start)
