"""The ``"optimal"`` family's warm fast path: Newton's method on the last solve's active set.

A warm solve of :class:`~planner.nlp.plane.PlaneProgram` starts from the last solution, moved
to the new start (:meth:`~planner.nlp.plane.PlaneProgram.shifted`, made continuous and its
lifted variables repaired), with its multipliers. Before IPOPT runs, :func:`warm_newton`
takes full Newton steps on the KKT conditions of the rows active at the last solution
(:func:`planner.nlp.newton.active_set_newton`, its sparse KKT system
:class:`planner.nlp.newton.SparseKKT` built once per program) with the crossing features IPOPT
would use. Its point is taken only when it is a KKT point of the whole program: the residual
below tolerance, no row left out violated, every active inequality's multiplier of the right
sign, on the same active set (``rounds``), and the crossing features still the nearest ones.
Otherwise (``None``) IPOPT runs as before. Either way the caller certifies the result.
"""

from __future__ import annotations

import time

import numpy as np

from .newton import SparseKKT, active_set_newton
from .program import ProgramSolution, WarmStart

__all__ = ["FAST_FAILED", "FAST_STATUS", "ROUNDS", "PlaneKKT", "warm_newton"]

FAST_STATUS = "Active_Set_Newton"
"""The status of a solution the fast path returned (the blend families' too)."""

FAST_FAILED = "Fast_Path_Not_Taken"
"""The status of a fast-path-only solve (``PlaneProgram.solve(..., fast_only=True)``, the
ladder's ``"fast"`` rung) whose Newton point was not taken: IPOPT did not run."""

ROUNDS = 4
"""Active sets the fast path tries (the last solve's, then up to three changes of it, each
a row that Newton's point violates joining or an active row of the wrong multiplier's sign
leaving). Measured on the closed loop's warm exits (paper-simulation, mocap-rectangle,
carrier): 1 served none of 20 (every exit's active set differs from the last solve's by 3
to 21 rows), 4 served 7, 8 the same 7. More changes are left to IPOPT."""


class PlaneKKT:
    """What :func:`~planner.nlp.newton.active_set_newton` asks of a program, for a
    :class:`~planner.nlp.plane.PlaneProgram`: its bounds, its KKT system (its residual's
    parts and its Hessian apart too: Newton's last iteration asks no Hessian) and constraint
    values (:class:`~planner.nlp.newton.SparseKKT` of its warm solver's functions)."""

    def __init__(self, prog):
        self.lbw, self.ubw, self.lbg, self.ubg = prog.lbw, prog.ubw, prog.lbg, prog.ubg
        self.kkt = SparseKKT(prog._warm_solver)

    def kkt_system(self, x, lam, p, A):
        return self.kkt.system(x, lam, p, A)

    def kkt_residual(self, x, lam, p, A):
        return self.kkt.residual(x, lam, p, A)

    def kkt_hessian(self, x, lam, p):
        return self.kkt.hessian(x, lam, p)

    def constraints(self, x, p) -> np.ndarray:
        return self.kkt.constraints(x, p)

    def newton_parameters(self, p) -> np.ndarray:
        return np.asarray(p, float).ravel()


def warm_newton(prog, x0, warm: WarmStart, p, choice: dict, t0: float, tic: float, *,
                fixed: bool = False, rounds: int = ROUNDS) -> ProgramSolution | None:
    """The warm solve of ``prog`` by Newton's method, or ``None`` (IPOPT's turn).

    Parameters
    ----------
    prog : PlaneProgram
    x0 : array
        The start, as IPOPT's warm solve would take it (shifted, continuous, repaired).
    warm : WarmStart
        The last solution's multipliers and constraint values (``g``: which rows lay on their
        bounds; without them, every row with a multiplier counts as active).
    p : array
        The parameters of this solve, without the crossing features.
    choice : dict
        The crossing feature per transition (tag -> ``F``), read off ``x0``, or given.
    fixed : bool
        ``choice`` was given (the solve's ``features``): it stays, whatever the crossing, and
        no alternative is offered, as in IPOPT's solve.
    t0 : float
        The start time (the warm start's).
    tic : float
        ``time.perf_counter()`` when the solve began (the solution's ``solve_ms``).
    rounds : int
        Active sets tried (:func:`~planner.nlp.newton.active_set_newton`).
    """
    pf = prog.with_features(p, choice)
    if prog.fast is None:       # made on first use, in under a millisecond
        prog.fast = PlaneKKT(prog)
    fast = active_set_newton(prog.fast, x0, warm.lam_x, warm.lam_g, pf, g0=warm.g, rounds=rounds,
                             stall=True)
    if fast is None:
        return None
    xv, lam_x, lam_g, gv = fast
    alts = ()
    if not fixed:
        moved, alts = prog.crossing_choice(xv, pf)
        if not prog._same(moved, choice):
            return None  # the crossing moved to another feature: IPOPT solves it again on it
    ms = (time.perf_counter() - tic) * 1e3
    return ProgramSolution(prog.unpack(xv, pf), prog.share_of(xv), FAST_STATUS, True, 0, ms,
                           WarmStart(xv, lam_x, lam_g, t0, gv), tuple(alts))

