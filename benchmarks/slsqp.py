"""Baseline: the NLP's excursion program (pattern ``XS``) in numpy, solved by SciPy's SLSQP.

Written as a user without CasADi would: the decision variables of the design (excursion
partitions ``T1, T2, T3``, cushion depth ``delta``, stable duration ``Ta`` and its end depth
``eta``), numpy objective and constraints built from the reference's kinematics
(:func:`planner.kinematics.blend_state`), the problem's geometry and bounds, gradients by finite
differences. The constraints are those of :class:`planner.nlp.ExcursionProgram`
with its default options (paper-blends transitions, no crossing-speed condition), at the same
sample fractions, but for the single-crossing condition (the certificate's condition 6), which
does not bind at the benchmark's exit states (the optima agree: ``tests/test_benchmarks.py``):

1. ``Vbar <= V_M`` at the end of the excursion;
2. the stable phase certainly inside at its samples, ending with ``Vbar <= V_T``;
3. the excursion ends certainly inside (the cushion constraint);
4. speed and acceleration limits at the samples of every blend, backed off.

The program's auxiliary variables (phase-boundary states, sums) are representation, not
decisions: they are eliminated here, so the two optima compare phase by phase.
"""

from __future__ import annotations

import math
import time

import numpy as np

from planner.kinematics import blend_state, sigma
from planner.nlp import NlpOptions, limit_samples
from planner.problem import as_problem

__all__ = ["SlsqpExcursion", "VARIABLES"]

VARIABLES = ("T1", "T2", "T3", "delta", "Ta", "eta")
"""Decision variables, in order."""


def _samples(M: int):
    """Blend fractions of the limits and of the inside condition, as the NLP samples them."""
    return np.asarray(limit_samples(M), float), np.linspace(0.0, 1.0, 2 * M + 1)[1:]


class SlsqpExcursion:
    """One excursion and the stable phase after it, as a SciPy SLSQP problem.

    Parameters
    ----------
    problem : Problem
    options : NlpOptions, optional
        The NLP's options (bound method, samples, back-off, margins).
    """

    def __init__(self, problem, options: NlpOptions | None = None):
        self.problem = as_problem(problem)
        self.scenario = self.problem.scenario
        self.options = options or NlpOptions()
        self.geo = self.problem.geometry
        self.bm = self.problem.bound_model(self.options.method)
        self.rs, self.rs_inside = _samples(self.options.samples)
        d, opt = self.scenario.design, self.options
        R = self.problem.max_depth
        self.bounds = [(opt.min_partition, 60.0), (0.0, 60.0), (opt.min_partition, 60.0),
                       (0.0, R), (d.alpha, 60.0), (0.0, 0.98 * R)]
        self._last = None

    # -- the program in numpy ----------------------------------------------------------------
    def _kinematics(self, t_start, T, a, b, r):
        """Position, squared speed and squared acceleration of a blend at fractions ``r``."""
        tt = t_start + r * T
        g = self.geo.path_state(tt)
        frame = self.geo.frame(tt, g).as_tuple()
        anchor = lambda d: (1.0, 0.0) if d is None else (0.0, d)  # noqa: E731
        sig = tuple(v[:, None] for v in sigma(r))
        pos, v, acc = blend_state(sig, T, frame, g, anchor(a), anchor(b))
        return pos, np.sum(v * v, axis=1), np.sum(acc * acc, axis=1)

    def share(self, z) -> float:
        """On-path share of the horizon."""
        T1, T2, T3, _, Ta, _ = z
        return T2 / (T1 + T2 + T3 + Ta)

    def constraints(self, z, p) -> np.ndarray:
        """All inequality constraints as ``c(z) >= 0``."""
        t0, E1, E2, depth, vmax, amax = p
        T1, T2, T3, delta, Ta, eta = z
        bm, sc, opt, geo = self.bm, self.scenario, self.options, self.geo
        back2 = (1.0 - opt.backoff) ** 2
        out = []

        def limits(t_start, T, a, b):
            _, v2, a2 = self._kinematics(t_start, T, a, b, self.rs)
            out.append(back2 - v2 / vmax ** 2)
            out.append(back2 - a2 / amax ** 2)

        # the excursion: exit blend, path, return blend into the cushion point
        limits(t0, T1, depth, None)
        limits(t0 + T1 + T2, T3, None, delta)
        Tx = T1 + T2 + T3
        e1, e2 = bm.grow(E1, E2, Tx)
        out.append([1.0 - opt.v_margin - bm.V(e1, e2) / sc.bounds.V_M])
        tend = t0 + Tx
        sd_end = geo.region.signed_distance(geo.anchor(np.array([tend]), delta)[0])
        out.append([-opt.margin - (float(sd_end[0]) + bm.reach(e1, e2))])
        # the stable phase: certainly inside at its samples, then V_T
        r = self.rs_inside
        pos, _, _ = self._kinematics(tend, Ta, delta, eta, r)
        E1s, E2s = bm.decay(e1, e2, r * Ta)
        sd = geo.region.signed_distance(pos)
        out.append(-opt.margin - (sd + bm.reach(E1s, E2s)))
        limits(tend, Ta, delta, eta)
        e1, e2 = bm.decay(e1, e2, Ta)
        out.append([1.0 - opt.v_margin - bm.V(e1, e2) / sc.bounds.V_T])
        return np.concatenate([np.ravel(np.asarray(c, float)) for c in out])

    # -- solving -----------------------------------------------------------------------------
    def solve(self, t0: float, E1: float, E2: float, depth: float, *, vmax: float,
              amax: float, guess=None, warm: bool = True, ftol: float = 1e-10) -> dict:
        """Solve with SLSQP from ``guess`` (or the last solution, shifted, when ``warm``).

        Returns
        -------
        dict
            ``z`` (the variables), ``share``, ``success``, ``message``, ``iterations``,
            ``evaluations``, ``solve_ms``, ``max_violation``.
        """
        from scipy.optimize import minimize

        p = (t0, E1, E2, depth, vmax, amax)
        if guess is None:
            guess = self._last if (warm and self._last is not None) else self.guess(E1, E2)
        z0 = np.clip(np.asarray(guess, float), [b[0] for b in self.bounds],
                     [b[1] for b in self.bounds])
        tic = time.perf_counter()
        res = minimize(lambda z: -self.share(z), z0, method="SLSQP", bounds=self.bounds,
                       constraints=[{"type": "ineq", "fun": self.constraints, "args": (p,)}],
                       options={"ftol": ftol, "maxiter": 500})
        ms = (time.perf_counter() - tic) * 1e3
        viol = float(max(0.0, -np.min(self.constraints(res.x, p))))
        ok = bool(res.success) and viol < 1e-6
        if ok:
            self._last = res.x.copy()
        return {"z": res.x, "share": self.share(res.x), "success": ok, "message": res.message,
                "iterations": int(res.nit), "evaluations": int(res.nfev), "solve_ms": ms,
                "max_violation": viol}

    def guess(self, E1: float, E2: float) -> np.ndarray:
        """The paper-like guess of the NLP (its dwell times, weights and depths)."""
        sc, bm, d = self.scenario, self.bm, self.scenario.design
        Tx = 0.8 * float(bm.max_dwell(E1, E2))
        e1, e2 = (float(v) for v in bm.grow(E1, E2, Tx))
        Ta = max(d.alpha, float(bm.min_dwell(e1, e2))) * 1.5 + 0.2
        R = self.problem.max_depth
        eta = min(0.05 + 3 * math.sqrt(2 * sc.bounds.V_T), 0.5 * R)
        return np.array([0.35 * Tx, 0.3 * Tx, 0.35 * Tx, min(0.95 * R, 0.95 * d.cushion + 0.05),
                         Ta, eta])


def phases_vector(phases) -> np.ndarray:
    """``(T1, T2, T3, delta, Ta, eta)`` of an NLP solution's first two phases (``XS``)."""
    x, s = phases[0], phases[1]
    return np.array([x.T1, x.T2, x.T3, x.cushion, s.duration, s.exit_depth], float)
