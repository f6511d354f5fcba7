"""A peer of the ``"optimal"`` family in rockit (``rockit-meco``): one excursion written as a
multi-stage optimal control problem, the CasADi toolkit a user of this field would otherwise
pick. Benchmark-only: :mod:`planner` never imports it.

The program is :class:`planner.nlp.plane.PlaneProgram` over the pattern ``"X"`` on
``paper-simulation`` (a disk and a circle about its centre), written again in rockit's OCP
interface:

- two stages, the exit and the return, each the reference's position, velocity and
  acceleration (states) driven by a constant jerk per interval (control), rockit's
  ``MultipleShooting(N=8, M=1, intg="rk")`` (RK4 is exact for this chain of integrators), their
  durations free (``FreeTime``); the time on the path is the gap between the two stages
  (the return's start time is free, at least the exit's end);
- the exit starts at the given state and ends on the path (its position, velocity and
  acceleration at ``t0 + T1``); the return starts on the path at ``t0 + T1 + T2``;
- the limits: speed at the interval edges and at the quarters of every interval,
  acceleration at the interval edges (the state's own knots excluded where they are fixed),
  with the same back-off;
- condition 6 (the boundary crossed once, the bound model's growth) at the edges and mid-points
  of every interval, with the same model of the boundary normals within the
  reach (a disk's: the normal turned by at most ``asin(min(1, reach kappa))``) and the same
  gate beyond the band;
- condition 5 (on the path the reach stays off ``F``) at the two ends of the on-path time
  (exact for a circle about the disk's centre, as in ours), conditions 1 and 3 at the end;
- the objective: ``-T2 / (T1 + T2 + T3)`` and the same ``1e-10`` weight on the integrated
  squared jerk.

The points inside an interval are written as expressions of the interval's start state and
jerk (exact: the jerk is constant), on rockit's control grid. rockit's own ``refine=`` sampling
did not give the same constraints: with it, an early version of this peer found an optimum
9e-5 better than ours that broke our sampled speed constraint (``|v|^2 / vmax^2`` by 0.013).

What differs, and why:

- the variables: rockit's multiple shooting has the states at every interval edge (the fixed
  start and the path's state at the exit's end are constrained, not substituted), the jerk
  per interval as a control, the stages' start and end times; ours has the knots' states only
  where free, the accelerations scaled by 10 and the jerk as the change of the acceleration
  over a piece, and the lifted end time and bound state. The same trajectories and the same
  feasible set, another parametrisation (another conditioning): the optima agree to the
  solvers' tolerance;
- the bound model, the path and the disk's signed distance are the same CasADi expressions
  (:mod:`planner.bounds`, :class:`planner.paths.CirclePath`); the disk's smoothed distance
  ``sqrt(|p - c|^2 + 1e-4) - r`` and the normal-speed model are written again here;
- the start: rockit's solve takes the same initial guess as ours (the paper-like quintics, set
  with ``set_initial``) in one IPOPT run; ours solves cold in two (first without the crossing
  condition, then all of it from there). Warm, rockit starts from its last solution (primal
  only: rockit's interface sets no multipliers) with a small initial barrier parameter
  (:data:`MU_INIT`, cold too), ours from its last solution and multipliers with IPOPT's
  warm-start options and an adaptive barrier;
- both move a warm start to the new start time by the circle's symmetry (ours:
  :meth:`~planner.nlp.plane.PlaneProgram.shifted`; here the rotation about the centre);
- rockit's time is its whole ``Ocp.solve`` (setting parameters and guesses, IPOPT, reading
  the solution); ours the solver calls. rockit's ``Ocp.to_function`` would cut the overhead
  around IPOPT, not IPOPT's iterations;
- the general geometry (a rounded polygon's smooth inside condition, a B-spline path table,
  several regions to return to) is not written here: this peer is ``paper-simulation`` only.
"""

from __future__ import annotations

import math
import time

import casadi as ca
import numpy as np

from planner import as_problem
from planner.nlp import NlpOptions
from planner.nlp.plane import PIECES

__all__ = ["RockitExcursion", "our_objective", "SMOOTH", "GATE", "MU_INIT"]

SMOOTH = 1e-2
"""The disk's distance from its centre is ``sqrt(|p - c|^2 + SMOOTH^2)`` (m), as in ours."""

GATE = 40.0
"""Relief of the crossing condition per metre beyond the band (m/s/m), as in ours."""

MU_INIT = 1e-4
"""IPOPT's initial barrier parameter in rockit's solves. rockit's interface warm-starts the
primal variables only; from IPOPT's default ``0.1`` a warm start is pushed far from the last
solution (hundreds of iterations, some solves to the iteration limit on this program). From
the paper-like guess the small value converges too, in fewer iterations."""

_JERK_WEIGHT = 1e-10
_ACCEL_SCALE = 10.0


class RockitExcursion:
    """One excursion of the ``"optimal"`` family as a rockit multi-stage OCP.

    Parameters
    ----------
    problem : Problem or str
        A disk region and a circular path (``paper-simulation``).
    options : NlpOptions, optional
        The margins and back-off (default: the optimal family's).
    pieces : int
        Intervals per transition (ours: :data:`planner.nlp.plane.PIECES`, 8).
    solver_options : dict, optional
        Over the defaults: ours (a monotone barrier, ``tol = 1e-8``), ``expand`` (rockit's
        expressions as CasADi SX, as ours are built) and :data:`MU_INIT`.
    """

    def __init__(self, problem="paper-simulation", options: NlpOptions | None = None,
                 pieces: int = PIECES["exit"], solver_options: dict | None = None):
        import rockit

        pb = self.problem = as_problem(problem)
        opt = self.options = options or NlpOptions(transitions="optimal")
        geo = pb.geometry
        if len(geo.members) != 1 or type(geo.path).__name__ != "CirclePath" \
                or not hasattr(geo.members[0], "radius"):
            raise ValueError("the rockit peer is written for a disk and a circular path")
        self.N = pieces
        bm = self.bm = pb.bound_model(opt.method)
        disk = geo.members[0]
        C, R, kappa = ca.DM(list(disk.center)), float(disk.radius), float(disk.curvature_bound)
        ocp = self.ocp = rockit.Ocp()
        self.t0, self.E1, self.E2 = ocp.parameter(), ocp.parameter(), ocp.parameter()
        self.z0, self.vmax, self.amax = ocp.parameter(6), ocp.parameter(), ocp.parameter()
        t0, E1, E2, vmax, amax = self.t0, self.E1, self.E2, self.vmax, self.amax
        back2 = (1.0 - opt.backoff) ** 2

        def sd(p):
            return ca.sqrt(ca.sumsqr(p - C) + SMOOTH ** 2) - R

        def normal_speeds(p, v, reach):
            n = (p - C) / ca.sqrt(ca.sumsqr(p - C) + SMOOTH ** 2)
            n = n / ca.sqrt(ca.sumsqr(n) + 1e-12)
            vn = ca.dot(n, v)
            vt = ca.sqrt(ca.fmax(ca.sumsqr(v) - vn * vn, 0.0) + 1e-4)
            s_a = ca.fmin(1.0, reach * kappa)
            c_a = ca.sqrt(ca.fmax(1.0 - s_a * s_a, 0.0) + 1e-12)
            spread = ca.sqrt(vn * vn + 1e-4) * (1.0 - c_a) + vt * s_a
            return vn * c_a - spread, vn * c_a + spread

        if bm.observer == "high-gain":
            k2, sign = bm.k2 + bm.dbar ** 2 / bm.eps, 0.0
        else:
            k2, sign = bm.k2, math.sqrt(2.0)
        kE1 = k2 - bm.k1 if k2 >= bm.k1 else bm.k1 + k2

        def crossing(p, v, s, outward):
            relu = lambda x: 0.5 * (x + ca.sqrt(x * x + 1e-6))  # noqa: E731
            E1s, E2s = bm.grow(E1, E2, s)
            reach = bm.reach(E1s, E2s)
            d = sd(p)
            lo, hi = normal_speeds(p, v, reach)
            if outward:
                rate = lo - bm.c * E2s - bm.k1 * E1s - bm.dbar
            else:
                rate = -(hi + bm.c * E2s + k2 * d + kE1 * E1s + bm.dbar * (1.0 + sign))
            gap = (d * d - reach * reach) / (2.0 * reach + 1e-9)
            return rate + GATE * relu(gap)

        def path(t):
            return ca.vertcat(*geo.path.state(t))

        def stage(t0_init, T_init, t0_free):
            st = ocp.stage(t0=rockit.FreeTime(t0_init) if t0_free else 0.0,
                           T=rockit.FreeTime(T_init))
            p, v, a, j = st.state(2), st.state(2), st.state(2), st.control(2)
            st.set_der(p, v)
            st.set_der(v, a)
            st.set_der(a, j)
            st.method(rockit.MultipleShooting(N=pieces, M=1, intg="rk"))
            st.subject_to(st.T >= opt.min_partition)
            st.subject_to(st.T <= 60.0)
            return st, p, v, a, j

        def within(st, p, v, a, j, f):
            """Position, velocity and time at the fraction ``f`` of each interval (exact:
            a constant jerk)."""
            tau = f * st.T / pieces
            return (p + v * tau + a * tau ** 2 / 2 + j * tau ** 3 / 6,
                    v + a * tau + j * tau ** 2 / 2, st.t + tau)

        def transition(st, p, v, a, j, outward, end_fixed):
            # speed at the knots and at the quarters of every interval, acceleration at the
            # knots (the start's, and a fixed end's, excluded)
            st.subject_to(ca.sumsqr(v) / vmax ** 2 <= back2, grid="control",
                          include_first=False, include_last=not end_fixed)
            st.subject_to(ca.sumsqr(a) / amax ** 2 <= back2, grid="control",
                          include_first=False, include_last=not end_fixed)
            for f in (0.25, 0.5, 0.75):
                st.subject_to(ca.sumsqr(within(st, p, v, a, j, f)[1]) / vmax ** 2 <= back2,
                              grid="control", include_last=False)
            # condition 6 at the knots and the mid-points
            st.subject_to(crossing(p, v, st.t, outward) - 0.02 >= 0,
                          grid="control")
            pm, vm, tm = within(st, p, v, a, j, 0.5)
            st.subject_to(crossing(pm, vm, tm, outward) - 0.02 >= 0,
                          grid="control", include_last=False)

        # the exit: from the start state to the path; stage time = time since t0
        s1, p1, v1, a1, j1 = stage(0.0, 0.4, False)
        s1.subject_to(s1.at_t0(ca.vertcat(p1, v1, a1)) == self.z0)
        s1.subject_to(s1.at_tf(ca.vertcat(p1, v1, a1)) == path(t0 + s1.tf))
        transition(s1, p1, v1, a1, j1, True, True)
        # the return: from the path at t0 + T1 + T2, free end
        s3, p3, v3, a3, j3 = stage(2.3, 0.4, True)
        ocp.subject_to(s3.t0 >= s1.tf)
        ocp.subject_to(s3.t0 - s1.tf <= 60.0)
        s3.subject_to(s3.at_t0(ca.vertcat(p3, v3, a3)) == path(t0 + s3.t0))
        transition(s3, p3, v3, a3, j3, False, False)
        self.T1, self.T2, self.T3 = s1.T, s3.t0 - s1.tf, s3.T
        Tx = s3.tf
        # condition 5 on the path (its two ends: exact for a circle about the centre)
        for s in (s1.tf, s3.t0):
            e1p, e2p = bm.grow(E1, E2, s)
            ocp.subject_to(disk.signed_distance(path(t0 + s)[:2]) - bm.reach(e1p, e2p)
                           >= opt.margin)
        # conditions 1 and 3 at the end
        e1n, e2n = bm.grow(E1, E2, Tx)
        ocp.subject_to(bm.V(e1n, e2n) / pb.V_M <= 1.0 - opt.v_margin)
        ocp.subject_to(sd(s3.at_tf(p3)) + bm.reach(e1n, e2n) + opt.margin <= 0.0)
        self.share = self.T2 / Tx
        ocp.add_objective(-self.share + _JERK_WEIGHT * (s1.integral(ca.sumsqr(j1), grid="control")
                                                        + s3.integral(ca.sumsqr(j3),
                                                                      grid="control")))
        ocp.solver("ipopt", {"ipopt.print_level": 0, "print_time": False, "ipopt.sb": "yes",
                             "ipopt.tol": 1e-8, "ipopt.max_iter": 1000,
                             "ipopt.mu_strategy": "monotone", "expand": True,
                             "ipopt.mu_init": MU_INIT,
                             **(solver_options or {})})
        self.stages = ((s1, (p1, v1, a1), j1), (s3, (p3, v3, a3), j3))
        self._last, self._last_t0 = None, 0.0

    # -- starts --------------------------------------------------------------------------------
    def guess_from(self, prog, x) -> dict:
        """The initial guess of rockit's variables from a point ``x`` of our program ``prog``
        (:class:`planner.nlp.plane.PlaneProgram` over ``"X"``): the same trajectories, in
        rockit's variables (the knots' states and the durations)."""
        names = prog.names
        idx = lambda name: [i for i, n in enumerate(names) if n == name]  # noqa: E731
        T1, T2, T3 = (float(x[idx(n)[0]]) for n in ("T X0 exit", "T2 X0", "T X0 return"))
        return {"T": (T1, T2, T3), "exit": x[idx("knot X0 exit")].reshape(-1, 6),
                "return": x[idx("knot X0 return")].reshape(-1, 6)}

    def _set_guess(self, guess, t0, start):
        s1, s3 = self.stages[0][0], self.stages[1][0]
        T1, T2, T3 = guess["T"]
        g = self.problem.geometry.path

        def path6(t):
            return np.concatenate([np.ravel(v) for v in g.state(np.array([t]))])

        # ours holds the free knots' accelerations in units of _ACCEL_SCALE
        ex, ret = (np.array(guess[k], float) for k in ("exit", "return"))
        ex[:, 4:] *= _ACCEL_SCALE
        ret[:, 4:] *= _ACCEL_SCALE
        Ze = np.vstack([start, ex, path6(t0 + T1)])
        Zr = np.vstack([path6(t0 + T1 + T2), ret])
        for (st, (p, v, a), j), Z, T in zip(self.stages, (Ze, Zr), (T1, T3)):
            st.set_initial(p, Z[:, 0:2].T)
            st.set_initial(v, Z[:, 2:4].T)
            st.set_initial(a, Z[:, 4:6].T)
            st.set_initial(j, (np.diff(Z[:, 4:6], axis=0) / (T / self.N)).T)
        s1.set_initial(s1.T, T1)
        s3.set_initial(s3.t0, T1 + T2)
        s3.set_initial(s3.T, T3)

    def _angle(self, t) -> float:
        n = self.problem.geometry.frame(np.array([t]), member=0).normal[0]
        return math.atan2(n[1], n[0])

    def _set_last(self, sol, t0_last, t0):
        """Start at the last solution, moved to start at ``t0`` as ours moves its warm start
        (:meth:`~planner.nlp.plane.PlaneProgram.shifted`): the rotation about the disk's
        centre that carries the path from ``t0_last`` to ``t0`` (the stage times are relative
        to ``t0``: unchanged)."""
        da = self._angle(t0) - self._angle(t0_last)
        c, s = math.cos(da), math.sin(da)
        rot = np.array([[c, -s], [s, c]])
        centre = np.asarray(self.problem.geometry.members[0].center, float)[:, None]
        for st, (p, v, a), j in self.stages:
            on = sol(st)
            val = lambda sym: np.atleast_2d(on.sample(sym, grid="control")[1]).T  # noqa: E731
            st.set_initial(p, centre + rot @ (val(p) - centre))
            st.set_initial(v, rot @ val(v))
            st.set_initial(a, rot @ val(a))
            st.set_initial(j, (rot @ val(j))[:, :-1])
        s1, s3 = self.stages[0][0], self.stages[1][0]
        s1.set_initial(s1.T, float(sol.value(s1.T)))
        s3.set_initial(s3.t0, float(sol.value(s3.t0)))
        s3.set_initial(s3.T, float(sol.value(s3.T)))

    def as_ours(self, prog, x, p) -> np.ndarray:
        """The last solution as a point of our program ``prog`` (over ``"X"``; ``x`` one of its
        points, ``p`` its parameters): to evaluate our constraints at rockit's optimum."""
        sol = self._last
        x = np.array(x, float)
        names = prog.names
        idx = lambda name: [i for i, n in enumerate(names) if n == name]  # noqa: E731
        T = [float(sol.value(v)) for v in (self.T1, self.T2, self.T3)]
        for name, value in zip(("T X0 exit", "T2 X0", "T X0 return"), T):
            x[idx(name)[0]] = value
        for (st, (pp, v, a), _), name, rows in zip(self.stages, ("exit", "return"),
                                                   (slice(1, self.N), slice(1, self.N + 1))):
            on = sol(st)
            Z = np.hstack([np.atleast_2d(on.sample(sym, grid="control")[1]) for sym in
                           (pp, v, a)])[rows]
            Z[:, 4:] /= _ACCEL_SCALE
            x[idx(f"knot X0 {name}")] = Z.ravel()
        t0, E1, E2 = p[:3]
        Tx = sum(T)
        e1, e2 = (float(v) for v in self.bm.grow(E1, E2, Tx))
        for name, value in (("t1", t0 + Tx), ("E1_1", e1), ("E2_1", e2),
                            ("on_path_total", T[1]), ("duration_total", Tx)):
            x[idx(name)[0]] = value
        return x

    # -- solving -------------------------------------------------------------------------------
    def solve(self, t0, E1, E2, start, *, vmax, amax, guess=None, warm=False) -> dict:
        """Solve from ``(t0, E1, E2)`` and the reference's ``start``
        (:class:`planner.nlp.plane.PlaneStart`): from ``guess`` (:meth:`guess_from`), or
        ``warm`` from the last solution, moved to ``t0`` (:meth:`_set_last`).

        Returns
        -------
        dict
            ``success``, ``status``, ``iterations``, ``objective`` (``-share`` plus the jerk
            term), ``share``, ``T`` (``T1, T2, T3``), ``wall_ms`` (the whole ``Ocp.solve``
            call: the parameters and guesses set, IPOPT, the solution read).
        """
        ocp = self.ocp
        z0 = start.vector() if hasattr(start, "vector") else np.asarray(start, float)
        for par, val in ((self.t0, t0), (self.E1, E1), (self.E2, E2), (self.z0, z0),
                         (self.vmax, vmax), (self.amax, amax)):
            ocp.set_value(par, val)
        if guess is not None:
            self._set_guess(guess, t0, z0)
        elif warm and self._last is not None:
            self._set_last(self._last, self._last_t0, t0)
        tic = time.perf_counter()
        try:
            sol = ocp.solve()
        except RuntimeError:        # IPOPT failed: rockit raises; its statistics remain
            sol = None
        wall = (time.perf_counter() - tic) * 1e3
        stats = sol.stats if sol is not None else ocp._method.opti.stats()
        ok = sol is not None and bool(stats.get("success", False))
        if ok:
            self._last, self._last_t0 = sol, t0
        value = sol.value if ok else (lambda _: math.nan)
        T = tuple(float(value(x)) for x in (self.T1, self.T2, self.T3))
        return {"success": ok, "status": stats.get("return_status", "unknown"),
                "iterations": int(stats.get("iter_count", 0)),
                "objective": float(value(ocp.objective)), "share": float(value(self.share)),
                "T": T, "wall_ms": wall}


def our_objective(prog, x, p) -> float:
    """The objective of our program over ``"X"`` at its point ``x`` and parameters ``p``:
    ``-T2 / (T1 + T2 + T3)`` plus the integrated squared jerk times ``1e-10`` (the pattern has
    no stable phase: no tie-break term), from the knots' accelerations."""
    names = prog.names
    idx = lambda name: [i for i, n in enumerate(names) if n == name]  # noqa: E731
    T1, T2, T3 = (float(x[idx(n)[0]]) for n in ("T X0 exit", "T2 X0", "T X0 return"))
    path = prog.problem.geometry.path
    t0 = float(p[0])

    def acc(t):
        return np.ravel(path.state(np.array([t]))[2])

    ex = x[idx("knot X0 exit")].reshape(-1, 6)[:, 4:] * _ACCEL_SCALE
    ret = x[idx("knot X0 return")].reshape(-1, 6)[:, 4:] * _ACCEL_SCALE
    A1 = np.vstack([np.asarray(p[7:9], float), ex, acc(t0 + T1)])
    A3 = np.vstack([acc(t0 + T1 + T2), ret])
    jerk2 = sum(float(np.sum((np.diff(A, axis=0) / (T / N)) ** 2)) * T / N
                for A, T, N in ((A1, T1, PIECES["exit"]), (A3, T3, PIECES["return"])))
    return -T2 / (T1 + T2 + T3) + _JERK_WEIGHT * jerk2
