"""The retry ladder, written once: solve, certify, and on failure try the next start point.

Both the online policy and the offline planner climb it. Each rung solves the program from
another start (the last solution with its multipliers, the last solution alone, the paper-like
guess, a perturbed guess) and keeps the first solution that passes the certificate. A solution
that fails the certificate only on the limits, between the program's samples, is solved once
more with the sampled limits shrunk by the excess.
"""

from __future__ import annotations

from dataclasses import dataclass
from enum import Enum

import numpy as np

from ..certificate import Condition

__all__ = ["Attempt", "Outcome", "LadderResult", "best_alternative", "climb", "tightened"]


class Outcome(str, Enum):
    """How one attempt ended."""

    CERTIFIED = "certified"
    NOT_CERTIFIED = "not certified"
    SOLVER_FAILED = "solver failed"


@dataclass(frozen=True)
class Attempt:
    """One rung of the ladder.

    Attributes
    ----------
    name : str
        ``"fast"``, ``"warm"``, ``"last point"``, ``"start"``, ``"cold"``, ``"continuous"``,
        ``"perturbed"``, ``"neighbour"``, ``"tightened"`` or ``"alternative"``
        (:func:`best_alternative`).
    status : str
        IPOPT's return status (``"Active_Set_Newton"``: the fast path).
    outcome : Outcome
    failure : Failure or None
        The certificate's first failure, when not certified.
    solve_ms : float
    infeasible : bool
        IPOPT found the program locally infeasible.
    """

    name: str
    status: str
    outcome: Outcome
    failure: object = None
    solve_ms: float = 0.0
    infeasible: bool = False

    def __str__(self) -> str:
        if self.outcome is Outcome.SOLVER_FAILED:
            if self.name == "fast":
                return "fast: Newton's point not taken"
            return f"{self.name}: IPOPT {self.status}"
        if self.outcome is Outcome.NOT_CERTIFIED:
            return f"{self.name}: certificate: {self.failure}"
        return f"{self.name}: certified"


@dataclass(frozen=True)
class LadderResult:
    """What the ladder found.

    Attributes
    ----------
    solution : ProgramSolution or None
        The certified solution, or ``None``.
    segments : list of Segment
    certificate : Certificate or None
    attempts : tuple of Attempt
    warm_start : WarmStart or None
        The last successful solve's warm start (certified or not), for the next solve.
    """

    solution: object
    segments: list
    certificate: object
    attempts: tuple
    warm_start: object

    @property
    def found(self) -> bool:
        return self.solution is not None


def tightened(cert, vmax, amax):
    """Limits shrunk by the excess the certificate found between the program's samples, or
    ``None`` when the certificate failed for another reason too."""
    if cert.more_failures or any(f.condition != Condition.LIMITS for f in cert.failures):
        return None
    v = vmax if vmax is None or cert.peak_speed <= vmax else vmax * vmax / cert.peak_speed * 0.999
    a = amax if amax is None or cert.peak_accel <= amax else amax * amax / cert.peak_accel * 0.999
    return v, a


def climb(program, rungs, *, t0, E1, E2, depth, radial_speed=0.0, vmax=None, amax=None,
          warm=None, start=None, rng=None, segments_of, certify, rate=None) -> LadderResult:
    """Solve ``program`` from each rung in turn until a solution passes the certificate.

    Parameters
    ----------
    program : ExcursionProgram
    rungs : list of str
        ``"fast"`` (from ``warm`` by the warm fast path alone, no IPOPT: the ``"optimal"``
        family's ``solve(..., fast_only=True)``; its point becomes the next rungs' start only
        where certified, and a ``"warm"`` rung after it is IPOPT's alone), ``"warm"`` (from
        ``warm``, with multipliers), ``"last point"`` (``warm``'s solution alone),
        ``"start"`` (the point ``start``, no multipliers), ``"cold"`` (the paper-like guess),
        ``"continuous"`` (that guess made continuous, the ``"optimal"`` family's
        :meth:`~planner.nlp.plane.PlaneProgram.continuous`), ``"perturbed"`` (that guess times
        uniform factors in ``[0.8, 1.2]`` from ``rng``), ``"neighbour"`` (the ``"optimal"``
        family: from the latest start, ``warm`` or the last solution a rung before it
        found, else the paper-like guess, with condition 6 on the next feature of the
        transition nearest a junction however far, fixed, read off that start moved to
        ``t0``: :meth:`~planner.nlp.plane.PlaneProgram.neighbour_choice`; skipped where no
        transition has one; a ``"tightened"`` retry after it keeps its features).
    t0, E1, E2, depth, radial_speed
        The start of the program: time, bound state, the reference's depth and radial speed.
    vmax, amax : float, optional
        Limits.
    warm : WarmStart, optional
    start : array, optional
        A point of the program to start from (the ``"start"`` rung).
    rng : numpy.random.Generator, optional
        For the perturbed rungs.
    segments_of : callable
        ``segments_of(solution) -> segments`` to certify.
    certify : callable
        ``certify(segments, limits) -> Certificate``.
    rate : float, optional
        The tracked objective's drift rate (:meth:`ExcursionProgram.solve`); the certificate
        does not see it.
    """
    rungs = list(rungs)
    attempts = []
    vm, am, was_tightened = vmax, amax, False
    latest, fixed = warm, None      # fixed: the features of the rung a "tightened" retries
    while rungs:
        name = rungs.pop(0)
        kw = {}
        if name in ("warm", "tightened"):
            kw["warm"] = latest
            if name == "tightened" and fixed is not None:
                kw["features"] = fixed
            if any(a.name == "fast" for a in attempts):
                kw["fast_path"] = False     # it was tried from there and not taken
        elif name == "fast":
            kw.update(warm=latest, fast_only=True)
        elif name == "last point":
            kw["guess"] = np.clip(program.shifted(latest, t0), program.lbw, program.ubw)
        elif name == "start":
            kw["guess"] = np.clip(start, program.lbw, program.ubw)
        elif name == "continuous":
            base = program.initial_guess(t0, E1, E2, depth)
            kw["guess"] = program.continuous(base, program.parameters(t0, E1, E2, depth, vm,
                                                                      am))
        elif name == "perturbed":
            base = program.initial_guess(t0, E1, E2, depth)
            kw["guess"] = np.clip(base * rng.uniform(0.8, 1.2, base.size), program.lbw,
                                  program.ubw)
        elif name == "neighbour":
            x0 = (program.shifted(latest, t0) if latest is not None
                  else program.initial_guess(t0, E1, E2, depth))
            choice = program.neighbour_choice(x0, program.parameters(t0, E1, E2, depth, vm, am))
            if choice is None:
                continue
            kw.update({"features": choice},
                      **({"warm": latest} if latest is not None else {"guess": x0}))
        if rate is not None:
            kw["rate"] = rate
        sol = program.solve(t0, E1, E2, depth, vmax=vm, amax=am, radial_speed=radial_speed,
                            **kw)
        if not sol.success:
            attempts.append(Attempt(name, sol.status, Outcome.SOLVER_FAILED,
                                    solve_ms=sol.solve_ms, infeasible=sol.infeasible))
            continue
        segs = segments_of(sol)
        cert = certify(segs, type(program.problem.limits)(vmax, amax))
        if name != "fast" or cert.passed:   # the fast path's point: only where certified
            latest = sol.warm_start
        if cert.passed:
            attempts.append(Attempt(name, sol.status, Outcome.CERTIFIED, solve_ms=sol.solve_ms))
            return LadderResult(sol, segs, cert, tuple(attempts), latest)
        attempts.append(Attempt(name, sol.status, Outcome.NOT_CERTIFIED, cert.failures[0],
                                sol.solve_ms))
        shrunk = tightened(cert, vm, am)
        if shrunk is not None and not was_tightened:
            # a peak between the samples: shrink the sampled limits by the excess, retry
            vm, am = shrunk
            was_tightened = True
            fixed = kw.get("features")
            rungs.insert(0, "tightened")
    return LadderResult(None, [], None, tuple(attempts), latest)


def best_alternative(program, result: LadderResult, *, t0, E1, E2, depth, vmax=None,
                     amax=None, segments_of, certify, rate=None) -> LadderResult:
    """``result``, or the best certified plan among it and its solution's alternatives.

    A solution of the ``"optimal"`` family whose crossing sits near a junction of two boundary
    features (an edge and a corner arc) names the other choices of condition 6's feature
    (:attr:`~planner.nlp.program.ProgramSolution.alternatives`). Each is solved warm from the
    certified solution with its features fixed and certified; the plan of the largest share
    that passes the certificate is kept (a crossing moved to the neighbour can reach a better
    local optimum, or a poorer one: 0.2899 against 0.4384 on one rounded rectangle in the
    diagnosis, hence the certificate and the comparison). The attempts say what was tried
    (``"alternative"``).
    """
    sol = result.solution
    if sol is None or not getattr(sol, "alternatives", ()):
        return result
    best, attempts = result, list(result.attempts)
    for choice in sol.alternatives:
        kw = {"rate": rate} if rate is not None else {}
        alt = program.solve(t0, E1, E2, depth, vmax=vmax, amax=amax, warm=sol.warm_start,
                            features=choice, **kw)
        if not alt.success:
            attempts.append(Attempt("alternative", alt.status, Outcome.SOLVER_FAILED,
                                    solve_ms=alt.solve_ms))
            continue
        segs = segments_of(alt)
        cert = certify(segs, type(program.problem.limits)(vmax, amax))
        if not cert.passed:
            attempts.append(Attempt("alternative", alt.status, Outcome.NOT_CERTIFIED,
                                    cert.failures[0], alt.solve_ms))
            continue
        attempts.append(Attempt("alternative", alt.status, Outcome.CERTIFIED,
                                solve_ms=alt.solve_ms))
        if alt.share > best.solution.share:
            best = LadderResult(alt, segs, cert, (), alt.warm_start)
    return LadderResult(best.solution, best.segments, best.certificate, tuple(attempts),
                        best.warm_start)
