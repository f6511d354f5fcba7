"""One CasADi/IPOPT program over a pattern of phases: its variables, constraints and solve.

The program chooses, per stable phase, its duration and end depth, and per excursion its
partition durations (hence the weights and switching times) and its cushion depth; the
family (:mod:`planner.nlp.families`) says how each phase's transitions are shaped. It
maximises the on-path share subject to the conditions of docs/DESIGN.md, section 4, with the
bound state ``(E1, E2)`` chained phase by phase. The program is built once and holds no state
between solves: the warm start of a solve is an argument (:class:`WarmStart`), kept by whoever
solves (a policy keeps its own), so a run's result never depends on another run's solves.
"""

from __future__ import annotations

import math
import time
from dataclasses import dataclass

import casadi as ca
import numpy as np

from ..kinematics import blend_state, hermite, radial_blend, radial_norms, sigma
from ..problem import as_problem
from .families import FAMILIES
from .evaluate import BufferedFunction
from .newton import active_set_newton
from .options import NlpOptions
from .plane_solvers import derivatives_of
from .recorder import recorded
from .unpack import unpack

__all__ = ["ExcursionProgram", "ProgramSolution", "WarmStart", "ProgramKinematics", "Builder",
           "limit_samples", "PARAMETERS", "tracked_limit", "tracked_time", "TIE_BREAK"]


PARAMETERS = ("t0", "E1", "E2", "depth", "vmax", "amax", "vr0", "rate", "exit_error",
              "exit_fraction")
"""The parameters of a solve, in order (:meth:`ExcursionProgram.parameters`); ``rate``,
``exit_error`` and ``exit_fraction`` are the tracked objective's error model (the drift rate,
``dbar`` for the worst case; the position error it grows from at an exit when less than the
bound state's, ``1e6`` for the worst case; the fraction of the exit blend before the growth
starts, 0 for the worst case), read by the objective only."""

MU_INIT = 0.01
"""IPOPT's initial barrier parameter and the cap of its adaptive update (IPOPT's defaults:
0.1 and 1e5); tests/test_knife_edges.py measures what it keeps from the processor's rounding."""


TIE_BREAK = 1e-3
"""Weight of the time on the path in the tracked objective: among plans of equal tracked time
(none, at a tolerance no plan reaches) the longer time on the path wins."""


def tracked_limit(bm, tol, e1, e2, T1, rate, e_exit, fraction=0.0):
    """How long the predicted position error stays within ``tol`` on the path after an exit
    blend of ``T1`` from the bound state ``(e1, e2)``: ``reach_time(e1, min(e2, e_exit), tol,
    rate) - (1 - fraction) T1`` (negative: not at all), the growth starting ``fraction`` of the
    way through the exit blend; the tracked objective's error model (docs/DESIGN.md, "The
    tracked objective"; the worst case is ``rate = dbar``, ``e_exit`` large, ``fraction = 0``).
    CasADi.

    Examples
    --------
    >>> from planner.problem import as_problem
    >>> bm = as_problem("paper-simulation").tight
    >>> worst = float(tracked_limit(bm, 0.1, 0.0, 0.01, 0.0, bm.dbar, 1e6))
    >>> learned = float(tracked_limit(bm, 0.1, 0.0, 0.01, 0.0, 0.042, 1e-3))
    >>> round(worst, 4), round(learned, 4)
    (0.6916, 1.5446)
    """
    return bm.reach_time(e1, ca.fmin(e2, e_exit), tol, rate=rate) - (1.0 - fraction) * T1


SMOOTH = 1e-2
"""Smoothing (s) of the minimum and maximum in :func:`tracked_time`."""


def tracked_time(bm, tol, e1, e2, T1, T2, rate, e_exit, fraction):
    """The tracked time of an excursion as one smooth expression, ``min(T2, max(0, limit))``
    (:func:`tracked_limit`; both smoothed by ``SMOOTH``: by at most ``SMOOTH / 2`` s), plus
    the tie-break ``TIE_BREAK T2``:
    the objective term of a program that adds no variables for it (the optimal family's; the
    radial families write the same minimum with a variable and two constraints)."""
    limit = tracked_limit(bm, tol, e1, e2, T1, rate, e_exit, fraction)
    pos = 0.5 * (limit + ca.sqrt(limit * limit + SMOOTH ** 2))
    low = 0.5 * (T2 + pos - ca.sqrt((T2 - pos) ** 2 + SMOOTH ** 2))
    return low + TIE_BREAK * T2


def limit_samples(M: int) -> np.ndarray:
    """Blend fractions where the limits are imposed: the ends, and clusters of ``M // 3``
    points around the peaks of ``S'`` (0.5) and ``|S''|`` (``0.5 +- 1/sqrt(12)``), where the
    peak speed and acceleration of a blend lie (shifted slightly by the moving anchors).

    Examples
    --------
    >>> limit_samples(3).round(3).tolist()
    [0.0, 0.211, 0.5, 0.789, 1.0]
    """
    k = max(1, M // 3)
    peaks = (0.5 - 1 / math.sqrt(12), 0.5, 0.5 + 1 / math.sqrt(12))
    offsets = np.linspace(-0.08, 0.08, k) if k > 1 else np.zeros(1)
    pts = [0.0, 1.0] + [p + o for p in peaks for o in offsets]
    return np.unique(np.clip(pts, 0.0, 1.0))


@dataclass(frozen=True)
class WarmStart:
    """The state a warm solve starts from: the last solution, its multipliers, its start
    time (the switching times are shifted to the new start) and its constraint values (which
    constraints lay on their bounds)."""

    x: np.ndarray
    lam_x: np.ndarray
    lam_g: np.ndarray
    t0: float
    g: np.ndarray | None = None


@dataclass(frozen=True)
class ProgramSolution:
    """Result of one solve of :class:`ExcursionProgram`.

    Attributes
    ----------
    phases : tuple of PlannedStable and PlannedExcursion
        The planned phases in order, each with its pieces (:mod:`planner.nlp.unpack`).
    share : float
        On-path share over the horizon (with ``design.objective = "tracked"``: the certified
        tracked share, the objective).
    status : str
        IPOPT's return status, or ``"Active_Set_Newton"`` for the fast path.
    success : bool
    iterations : int
    solve_ms : float
    warm_start : WarmStart or None
        What the next warm solve starts from (``None`` when the solve failed).
    alternatives : tuple of dict
        Other crossing features to try (the optimal family near an edge-arc junction).
    """

    phases: tuple
    share: float
    status: str
    success: bool
    iterations: int
    solve_ms: float
    warm_start: WarmStart | None = None
    alternatives: tuple = ()
    """Other choices of the optimal family's crossing features worth certifying
    (:meth:`planner.nlp.plane.PlaneProgram.solve`)."""

    INFEASIBLE_STATUSES = ("Infeasible_Problem_Detected",)

    @property
    def infeasible(self) -> bool:
        """IPOPT found the program locally infeasible."""
        return self.status in self.INFEASIBLE_STATUSES


class ProgramKinematics:
    """The reference's kinematics as the program needs them, symbolically.

    The definitions are :mod:`planner.kinematics`'; this adapter picks their evaluation:
    polar (:func:`~planner.kinematics.radial_blend`) when the path is a circle about a disk's
    centre, the general frame form (:func:`~planner.kinematics.blend_state`) otherwise.
    """

    def __init__(self, geometry):
        self.geo = geometry
        reg, path = geometry.region, geometry.path
        self.polar = geometry.concentric
        self.R = reg.radius
        self.Rp = getattr(path, "radius", None)
        self.w = getattr(path, "rate", None)

    def radius(self, t, anchor):
        """Distance of an anchor from the region's centre (polar: a depth past the centre
        gives a negative radius, the far side of the ray)."""
        if self.polar:
            return self.Rp if anchor is None else self.R - anchor
        return self.geo.radius(t, anchor)

    def _general(self, t_start, T, a, b, s0, s1, r):
        geo = self.geo
        tt = t_start + r * T
        g = geo.path_state(tt)
        frame = geo.frame(tt, g).as_tuple()
        anchor = lambda d: (1.0, 0.0) if d is None else (0.0, d)  # noqa: E731
        pos, v, acc = blend_state(sigma(r, s0, s1), T, frame, g, anchor(a), anchor(b))
        return geo.region.signed_distance(pos), ca.sumsqr(v), ca.sumsqr(acc)

    def blend(self, t_start, T, a, b, s0, s1, r):
        """``(signed distance, |v|^2, |a|^2)`` at fraction ``r`` of a blend with slopes."""
        if not self.polar:
            return self._general(t_start, T, a, b, s0, s1, r)
        rho = radial_blend(r, T, self.radius(None, a), self.radius(None, b), s0, s1)
        return (rho[0] - self.R, *radial_norms(*rho, self.w))

    def piece(self, t_start, T, a, b, ends, r):
        """:meth:`blend` of a free piece whose end radial speeds are given physically:
        ``ends = (v0, v1)`` (outward positive), zero accelerations at both ends.

        The polar form is written without dividing by the radius change
        (:func:`~planner.kinematics.hermite`), so the program stays smooth where a piece
        barely moves; its signed distance is ``|rho| - R``: a piece may pass through the
        centre (a negative radius is a point on the far side of the ray).
        """
        v0, v1 = ends
        if not self.polar:
            # each slope scales the anchors' radial gap at its own end (the path's radius moves)
            t1 = t_start + T
            dr0 = self.radius(t_start, b) - self.radius(t_start, a)
            dr1 = self.radius(t1, b) - self.radius(t1, a)
            return self._general(t_start, T, a, b, v0 * T / dr0, v1 * T / dr1, r)
        rho = hermite(r, T, self.radius(None, a), self.radius(None, b), v0, v1)
        return (ca.sqrt(rho[0] * rho[0] + 1e-12) - self.R, *radial_norms(*rho, self.w))

    def crossing_terms(self, t_start, T, a, b, slopes, r, *, ends=None):
        """``(sd, v_n, v_t)`` of a blend (``slopes``) or a free piece (``ends``) at fraction
        ``r``: the signed distance, and the velocity's components along the outward normal
        and across it (its magnitude) at the reference's ray from the disk's centre."""
        if self.polar:
            if ends is None:
                rho, rho_d, _ = radial_blend(r, T, self.radius(None, a), self.radius(None, b),
                                             *slopes)
            else:
                rho, rho_d, _ = hermite(r, T, self.radius(None, a), self.radius(None, b),
                                        *ends)
            D = ca.sqrt(rho * rho + 1e-12)
            return D - self.R, rho * rho_d / D, ca.sqrt((rho * self.w) ** 2 + 1e-12)
        if ends is not None:
            v0, v1 = ends
            t1 = t_start + T
            slopes = (v0 * T / (self.radius(t_start, b) - self.radius(t_start, a)),
                      v1 * T / (self.radius(t1, b) - self.radius(t1, a)))
        geo = self.geo
        tt = t_start + r * T
        g = geo.path_state(tt)
        anchor = lambda d: (1.0, 0.0) if d is None else (0.0, d)  # noqa: E731
        pos, v, _ = blend_state(sigma(r, *slopes), T, geo.frame(tt, g).as_tuple(), g, anchor(a),
                                anchor(b))
        w = pos - ca.DM(list(geo.region.center))
        D = ca.sqrt(ca.sumsqr(w) + 1e-12)
        vn = ca.dot(w, v) / D
        return D - self.R, vn, ca.sqrt(ca.fmax(ca.sumsqr(v) - vn * vn, 0.0) + 1e-12)

    def path_sd(self, t):
        """Signed distance of ``g(t)`` to ``F``."""
        if self.polar:
            return self.Rp - self.R
        return self.geo.region.signed_distance(self.geo.path_state(t)[0])

    def depth_point_sd(self, t, depth):
        """Signed distance of the anchor at ``depth`` (past the centre: the far side)."""
        if self.polar:
            return ca.sqrt((self.R - depth) ** 2 + 1e-12) - self.R
        return self.geo.region.signed_distance(self.geo.anchor(t, depth)[0])


class Builder:
    """Collects the variables and constraints of one program; the families call it."""

    def __init__(self, problem, options: NlpOptions):
        pb = problem
        if pb.geometry.moving:
            raise ValueError(f"transitions = {options.transitions!r}: the blend families plan "
                             f"in a region that stands still; a moving region is planned by "
                             f"transitions = 'optimal'")
        self.problem, self.options = pb, options
        self.bm = pb.bound_model(options.method)
        self.kin = ProgramKinematics(pb.geometry)
        self.Rmax = float(pb.geometry.region.max_depth)
        M = options.samples
        clustered = self.kin.polar and options.transitions == "paper-blends"
        # the peaks of a smootherstep blend between anchors on a turning ray lie near those of
        # S' and S'' (clustered samples); otherwise sample uniformly and densely
        self.rs = limit_samples(M) if clustered else np.linspace(0.0, 1.0, 4 * M + 1)
        self.rs_inside = np.linspace(0.0, 1.0, 2 * M + 1)
        self.params = [ca.SX.sym(n) for n in PARAMETERS]
        self.w, self.lbw, self.ubw, self.names = [], [], [], []
        self.g, self.lbg, self.ubg, self.tags = [], [], [], []
        self.var_index = []   # per phase: (pattern letter, indices of its variables)
        self.lifted = []      # per phase: (index of t, index of E1, index of E2) after it
        self.phases = []      # per phase: its summary and pieces, as expressions
        self.on_path, self.total = 0, 0
        self.objective_time = 0   # on the path, or on it within the tolerance ("tracked")

    # -- variables and constraints ---------------------------------------------------------
    def var(self, name, lo, hi):
        v = ca.SX.sym(name)
        self.w.append(v), self.lbw.append(lo), self.ubw.append(hi), self.names.append(name)
        return v

    def con(self, expr, lo, hi, tag):
        self.g.append(expr), self.lbg.append(lo), self.ubg.append(hi), self.tags.append(tag)

    def upper(self, exprs, hi, rho, tag):
        """All samples of one blend in one smooth constraint (Kreisselmeier-Steinhauser: KS >=
        max, by at most ln(n)/rho), or one constraint per sample."""
        if self.options.aggregate:
            self.con(ca.logsumexp(rho * ca.vertcat(*exprs)) / rho, -ca.inf, hi, tag)
        else:
            for e in exprs:
                self.con(e, -ca.inf, hi, tag)

    def limits(self, samples, tag):
        """Speed and acceleration limits at the samples ``(sd, |v|^2, |a|^2)`` of a blend,
        backed off."""
        vmax, amax = self.params[4], self.params[5]
        back2 = (1.0 - self.options.backoff) ** 2
        self.upper([v2 / vmax ** 2 for _, v2, _ in samples], back2, 400.0, f"speed {tag}")
        self.upper([a2 / amax ** 2 for _, _, a2 in samples], back2, 400.0, f"accel {tag}")

    def blend_limits(self, t_start, T, a, b, s0, s1, tag):
        self.limits([self.kin.blend(t_start, T, a, b, s0, s1, r) for r in self.rs], tag)

    def piece_limits(self, t_start, T, a, b, ends, tag):
        self.limits([self.kin.piece(t_start, T, a, b, ends, r) for r in self.rs], tag)

    def lift(self, k, t_new, e1_new, e2_new):
        """Phase-boundary states as variables: a block-sparse program, linear growth in N."""
        # no bounds: the equalities define them (bounds would only make active sets
        # degenerate when a bound is zero)
        tv = self.var(f"t{k + 1}", -ca.inf, ca.inf)
        e1v = self.var(f"E1_{k + 1}", -ca.inf, ca.inf)
        e2v = self.var(f"E2_{k + 1}", -ca.inf, ca.inf)
        self.con(tv - t_new, 0.0, 0.0, f"time {k}")
        self.con(e1v - e1_new, 0.0, 0.0, f"E1 {k}")
        self.con(e2v - e2_new, 0.0, 0.0, f"E2 {k}")
        n = len(self.w)
        self.lifted.append((n - 3, n - 2, n - 1))
        return tv, e1v, e2v

    TIE_BREAK = TIE_BREAK

    EXIT_MARGIN = 1e-2
    """How much deeper than the reach a stable phase ends (m): room for the exit to gain speed
    before the state may touch the boundary (condition 6), as ``Problem.exit_depth``."""

    def end_stable(self, k, e1, e2, Ta, t_end, eta):
        """``Vbar <= V_T`` at the stable phase's end (its min dwell met), and the exit point
        :attr:`EXIT_MARGIN` deeper than the reach."""
        bm, opt = self.bm, self.options
        e1, e2 = bm.decay(e1, e2, Ta)
        self.con(bm.V(e1, e2) / self.problem.V_T, -ca.inf, 1.0 - opt.v_margin, f"V_T S{k}")
        self.con(self.kin.depth_point_sd(t_end, eta) + bm.reach(e1, e2), -ca.inf,
                 -self.EXIT_MARGIN, f"exit room S{k}")
        return e1, e2

    def end_excursion(self, k, e1, e2, Tx, tend, delta):
        """Conditions 1 and 3 at the excursion's end: ``Vbar <= V_M``, then certainly inside."""
        bm, opt = self.bm, self.options
        e1, e2 = bm.grow(e1, e2, Tx)
        self.con(bm.V(e1, e2) / self.problem.V_M, -ca.inf, 1.0 - opt.v_margin, f"V_M X{k}")
        self.con(self.kin.depth_point_sd(tend, delta) + bm.reach(e1, e2), -ca.inf, -opt.margin,
                 f"cushion X{k}")
        return e1, e2

    def inside(self, samples, tag):
        """Condition 2 at samples ``(signed distance, E1, E2)``: certainly inside."""
        bm, opt = self.bm, self.options
        self.upper([(sd + bm.reach(E1s, E2s)) / self.Rmax for sd, E1s, E2s in samples],
                   -opt.margin / self.Rmax, 4000.0, f"inside {tag}")

    def outside(self, t, e1, e2, T1, T2, tag):
        """Condition 5: on the path the reach stays off ``F`` (it grows along the path)."""
        bm, kin, opt = self.bm, self.kin, self.options
        outs = []
        for r in (np.linspace(0.0, 1.0, 5) if not kin.polar else (1.0,)):
            E1p, E2p = bm.grow(e1, e2, T1 + r * T2)
            outs.append((bm.reach(E1p, E2p) - kin.path_sd(t + T1 + r * T2)) / self.Rmax)
        self.upper(outs, -opt.margin / self.Rmax, 4000.0, f"outside {tag}")

    def single_crossing(self, t_start, T, a, b, e1, e2, offset, tag, *, outward,
                        slopes=(0.0, 0.0), ends=None, whole=False):
        """Condition 6 over a blend that may cross the boundary: wherever the state may be on
        it (``|sd| <= reach``), it crosses the planned way (:func:`planner.certificate.
        crossing_rates`, with the arc of boundary points within the reach bounded by
        ``sin(alpha) <= reach / R``). ``(e1, e2)`` is the bound state ``offset`` seconds before
        the blend starts (outside ``F``, growing).

        - An exit (``outward``) speeds up as it leaves, so its least rate in the band is where
          it enters it: it is certainly inside at a free fraction ``r_i`` (``-sd - reach >=
          0``), and the rate is imposed at samples of ``[r_i, 1]``, relaxed by 20 m/s per metre
          that a sample lies beyond the band, certainly outside (a smooth ``max(0, x)``,
          ``(x + sqrt(x^2 + 1e-6))/2``, 0.5 mm at the band's edge).
        - An inward blend asks most at the band's outer edge (the observer's pull grows with
          the reference's distance outside ``F``): it is outside the band at a free fraction
          ``r_e`` (``sd - reach >= 0``) and the rate, with the signed distance clipped to the
          band (``min(sd, reach)``), is imposed at samples of ``[r_e, 1]`` (``whole=True``: of
          the whole blend).

        The samples are gathered in one smooth minimum (below the minimum by at most
        ``ln(n)/200``), at least 0.02 m/s.
        """
        bm, kin = self.bm, self.kin
        R = kin.R
        if bm.observer == "high-gain":
            k2, sign = bm.k2 + bm.dbar ** 2 / bm.eps, 0.0
        else:
            k2, sign = bm.k2, math.sqrt(2.0)
        kE1 = k2 - bm.k1 if k2 >= bm.k1 else bm.k1 + k2

        def at(r):
            sd, vn, vt = kin.crossing_terms(t_start, T, a, b, slopes, r, ends=ends)
            E1s, E2s = bm.grow(e1, e2, offset + r * T)
            return sd, vn, vt, E1s, E2s, bm.reach(E1s, E2s)

        relu = lambda x: 0.5 * (x + ca.sqrt(x * x + 1e-6))  # noqa: E731
        if whole:
            lo = 0.0
        else:
            lo = self.var(f"band in {tag}", 0.0, 1.0)
            sd, *_, reach = at(lo)
            self.con(-sd - reach if outward else sd - reach, 0.0, ca.inf,
                     f"{'certainly inside' if outward else 'outside the band'} at its entry "
                     f"{tag}")
        terms = []
        for q in np.linspace(0.0, 1.0, len(self.rs_inside)):
            sd, vn, vt, E1s, E2s, reach = at(lo + q * (1.0 - lo))
            s_a = ca.fmin(1.0, reach / R)
            c_a = ca.sqrt(ca.fmax(1.0 - s_a * s_a, 0.0) + 1e-12)
            if outward:
                rate = (ca.fmin(vn, vn * c_a) - vt * s_a - bm.c * E2s - bm.k1 * E1s - bm.dbar
                        + 20.0 * relu(sd - reach))
            else:
                rate = -(ca.fmax(vn, vn * c_a) + vt * s_a + bm.c * E2s
                         + k2 * ca.fmin(sd, reach) + kE1 * E1s + bm.dbar * (1.0 + sign))
            terms.append(rate)
        rho = 200.0
        self.con(-ca.logsumexp(-rho * ca.vertcat(*terms)) / rho, 0.02, ca.inf,
                 f"single crossing {tag}")

    def crossing(self, t_start, T, a, b, s0, s1, sign, tag):
        """Minimum normal speed ``v_cross`` where the blend crosses the boundary."""
        geo = self.problem.geometry
        rc = self.var(f"rc {tag}", 1e-3, 1.0 - 1e-3)
        tt = t_start + rc * T
        g = geo.path_state(tt)
        anchor = lambda d: (1.0, 0.0) if d is None else (0.0, d)  # noqa: E731
        pos, v, _ = blend_state(sigma(rc, s0, s1), T, geo.frame(tt, g).as_tuple(), g,
                                anchor(a), anchor(b))
        self.con(geo.region.signed_distance(pos), 0.0, 0.0, f"crossing {tag}")
        self.con(sign * ca.dot(geo.region.gradient(pos), v), self.problem.design.v_cross,
                 ca.inf, f"v_cross {tag}")

    def close_stable(self, k, t, e1, e2, Ta, eta, vexit, pieces):
        """End stable phase ``k`` (from ``t``, bound state ``(e1, e2)`` there, ``Ta`` long):
        its ``V_T`` and exit-room conditions, its record (summary and pieces ``(label, start,
        end, duration, slope0, slope1)``; ``None`` anchors: the path) and its lifted end
        state. Returns the state the next phase starts from."""
        e1, e2 = self.end_stable(k, e1, e2, Ta, t + Ta, eta)
        self.phases.append(("stable", {"Ta": Ta, "eta": eta, "vexit": vexit}, pieces))
        t, e1, e2 = self.lift(k, t + Ta, e1, e2)
        self.total = self.total + Ta
        return t, e1, e2, eta, vexit

    def close_excursion(self, k, t, e1, e2, durations, delta, ventry, pieces):
        """End excursion ``k``: conditions 1 and 3 at its end, its record and its lifted end
        state; ``durations`` are its exit, on-path and return times."""
        T1, T2, T3 = durations
        Tx = T1 + T2 + T3
        design = self.problem.design
        if design.objective == "tracked":
            # the tracked time on the path: until the reach, growing from the excursion's
            # start at the error model's rate (dbar: the certified tracked time), exceeds the
            # tolerance (a closed-form lower bound of that time)
            tracked = self.var(f"tracked {k}", 0.0, ca.inf)
            limit = tracked_limit(self.bm, design.tolerance, e1, e2, T1, *self.params[7:10])
            self.con(T2 - tracked, 0.0, ca.inf, f"tracked within the path X{k}")
            self.con(0.5 * (limit + ca.sqrt(limit * limit + 1e-12)) - tracked, 0.0, ca.inf,
                     f"tracked within the tolerance X{k}")
            # ties (a tolerance no plan certifies) go to the longer time on the path
            self.objective_time = self.objective_time + tracked + self.TIE_BREAK * T2
        else:
            self.objective_time = self.objective_time + T2
        e1, e2 = self.end_excursion(k, e1, e2, Tx, t + Tx, delta)
        self.phases.append(("excursion", {"T1": T1, "T2": T2, "T3": T3, "delta": delta,
                                          "ventry": ventry}, pieces))
        t, e1, e2 = self.lift(k, t + Tx, e1, e2)
        self.on_path = self.on_path + T2
        self.total = self.total + Tx
        return t, e1, e2, delta, -ventry


def _fraction_guess(name: str) -> float:
    """The initial guess of a variable that is a fraction of a blend (the crossing points and
    the band of condition 6); the others are overwritten by the families' guesses."""
    if name.startswith("band in"):
        return 0.02 if name.endswith("exit") else 0.3
    return 0.7 if "return" in name else 0.3


class ExcursionProgram:
    """One CasADi/IPOPT program over a fixed pattern of phases.

    Parameters
    ----------
    problem : Problem
        The compiled scenario (a Scenario is compiled).
    pattern : str
        Phases in order, ``"S"`` (stable) and ``"X"`` (excursion), for example ``"SXS"``;
        with free transitions also ``"R"``, a stable phase that starts at rest (no brake).
    options : NlpOptions

    The parameters of each solve are the start time, the bound state ``(E1, E2)``, the
    reference's current depth and radial speed, and the speed and acceleration limits.

    Examples
    --------
    >>> prog = ExcursionProgram("paper-simulation", "XS", NlpOptions())
    >>> sol = prog.solve(0.0, 0.0, 0.01, 0.02, vmax=5.54, amax=37.6)
    >>> sol.success, [type(ph).__name__ for ph in sol.phases]
    (True, ['PlannedExcursion', 'PlannedStable'])
    """

    def __init__(self, problem, pattern: str, options: NlpOptions | None = None):
        if not pattern or set(pattern) - {"S", "R", "X"}:
            raise ValueError(f"pattern = {pattern!r}: letters S, R and X only")
        options = options or NlpOptions()
        if "R" in pattern and options.transitions != "free":
            raise ValueError(f"pattern = {pattern!r}: 'R' needs transitions = 'free'")
        self.problem = as_problem(problem)
        self.pattern, self.options = pattern, options
        self.family = FAMILIES[options.transitions]
        self.bm = self.problem.bound_model(options.method)
        self._build()

    # -- building ------------------------------------------------------------------------
    def _build(self):
        b = Builder(self.problem, self.options)
        self.polar = b.kin.polar
        t0, E1, E2, depth, vmax, amax, vr0, *_model = b.params
        state = (t0, E1, E2, depth, vr0)
        for k, kind in enumerate(self.pattern):
            if kind == "X":
                state = self.family.excursion(b, k, state)
            else:
                state = self.family.stable(b, k, kind, state)
        # the share as a ratio of two lifted sums: the objective's Hessian is then 2x2, not
        # dense over every duration of the horizon; the time on the path, or on it within the
        # tolerance (design.objective = "tracked")
        P = b.var("on_path_total", 0.0, ca.inf)
        D = b.var("duration_total", 1e-3, ca.inf)
        b.con(P - b.objective_time, 0.0, 0.0, "on-path sum")
        b.con(D - b.total, 0.0, 0.0, "duration sum")
        share = P / D
        W, G, p = ca.vertcat(*b.w), ca.vertcat(*b.g), ca.vertcat(*b.params)
        nlp = {"x": W, "p": p, "f": -share, "g": G}
        free = self.options.transitions == "free"
        base = {"ipopt.print_level": 0, "print_time": False, "ipopt.sb": "yes",
                "ipopt.tol": 1e-8, "ipopt.max_iter": 500, "ipopt.mu_strategy": "adaptive",
                # the barrier parameter starts at, and never rises above, MU_INIT: IPOPT's
                # adaptive update may raise it to its mu_max (1e5), and against an objective
                # of order 0.01 (a share's gradient) a barrier of 4 drove the durations to
                # the centre of their [0.1, 60] s box, where the bounds have decayed to
                # nothing and the solve wandered (DESIGN "Solving the program")
                "ipopt.mu_init": MU_INIT, "ipopt.mu_max": MU_INIT}
        base.update(self.options.solver_options)
        self._solver = ca.nlpsol("excursion_program", "ipopt", nlp, base)
        self._warm_solver = self._solver
        if free:
            # warm solves start at the last optimum: a small barrier parameter keeps them there
            warm = {"ipopt.warm_start_init_point": "yes", "ipopt.mu_init": 1e-4,
                    "ipopt.warm_start_bound_push": 1e-6, "ipopt.warm_start_mult_bound_push": 1e-6}
            warm.update(self.options.solver_options)
            self._warm_solver = ca.nlpsol("excursion_program_warm", "ipopt", nlp,
                                          {**base, **derivatives_of(self._solver), **warm})
        self._iP, self._iD = len(b.w) - 2, len(b.w) - 1   # the share is P / D
        # every number of the solution's phases in one function: summaries, then pieces
        outs, layout = [], []
        for kind, summary, pieces in b.phases:
            outs += list(summary.values())
            for label, a, bb, T, s0, s1 in pieces:
                outs += [T, 0.0 if a is None else a, 0.0 if bb is None else bb, s0, s1]
            layout.append((kind, tuple(summary), tuple((label, a is None, bb is None)
                                                       for label, a, bb, *_ in pieces)))
        self._solution_fun = ca.Function("solution", [W, p], [ca.vertcat(*outs)])
        self._layout = layout
        self._g_fun = ca.Function("g", [W, p], [G])
        self._symbols = (W, G, p, -share)
        self._kkt = self._c = None     # the fast path's KKT system: built on first use
        self._solution_eval = None     # _solution_fun on numpy buffers: built on first use
        self.lbw, self.ubw = np.array(b.lbw), np.array(b.ubw)
        self.lbg, self.ubg = np.array(b.lbg), np.array(b.ubg)
        self.var_names, self.tags = b.names, b.tags
        self.var_index, self.lifted = b.var_index, b.lifted
        self.n_var = len(b.w)

    def kkt_functions(self, W, G, p, f) -> list:
        """The KKT system in pieces, for C (:mod:`planner.ccode`), from the program's own
        expressions: ``kkt_base(x, p)`` the objective's gradient and Hessian and every
        constraint; ``kkt_eq(x, lam_eq, p)`` the equalities' Jacobian and the Hessian of their
        multiplier-weighted sum; ``kkt_g<i>(x, p)`` the gradient and Hessian of inequality
        ``i``. A Newton step evaluates only the inequalities in its active set."""
        dense = lambda e: ca.densify(e)  # noqa: E731
        eq = np.flatnonzero(np.array(self.lbg) == np.array(self.ubg))
        GE = ca.vertcat(*[G[int(i)] for i in eq])
        lamE = ca.SX.sym("lam_eq", eq.size)
        funs = [ca.Function("kkt_base", [W, p], [dense(ca.gradient(f, W)), dense(G),
                                                 ca.vec(dense(ca.hessian(f, W)[0]))]),
                ca.Function("kkt_eq", [W, lamE, p],
                            [ca.vec(dense(ca.jacobian(GE, W)).T),
                             ca.vec(dense(ca.hessian(ca.dot(lamE, GE), W)[0]))])]
        for i in np.flatnonzero(np.array(self.lbg) != np.array(self.ubg)):
            gi = G[int(i)]
            funs.append(ca.Function(f"kkt_g{i}", [W, p], [dense(ca.gradient(gi, W)),
                                                          ca.vec(dense(ca.hessian(gi, W)[0]))]))
        return funs

    def prepare_fast_path(self) -> None:
        """Build the fast path's KKT system now (:meth:`kkt_system`; as C with ``codegen``)
        rather than at the first warm solve: an online policy builds it before its first
        switch. Programs that are never warm-solved (offline plans) never build it."""
        if self._kkt is not None:
            return
        W, G, p, f = self._symbols
        lam = ca.SX.sym("lam", G.shape[0])
        lag = f + ca.dot(lam, G)
        # one dense output (gradient, constraints, Jacobian, Hessian): one conversion a call
        Jg = ca.densify(ca.jacobian(G, W))
        Hl = ca.densify(ca.hessian(lag, W)[0])
        # common subexpressions evaluated once (the Hessian of a smooth maximum repeats its
        # terms): the same numbers, about a third fewer instructions
        self._kkt = ca.Function("kkt", [W, lam, p], [ca.vertcat(ca.gradient(lag, W), G,
                                                                ca.vec(Jg.T), ca.vec(Hl))],
                                {"cse": True})
        self._kkt_eval = BufferedFunction(self._kkt)   # called on numpy buffers, no DM
        if self.options.codegen:
            self._c = self._compiled_kkt(W, G, p, f)

    def export_c(self, directory) -> list:
        """Write the C of this program's fast-path KKT system (:meth:`kkt_functions`) and its
        library into ``directory`` as ``kkt_<pattern>.c``, ``.h`` and ``.so``
        (:func:`planner.ccode.export`), and ``kkt_<pattern>.json``: the variables' and
        constraints' names and bounds and the parameters' names, what a Newton loop on a
        target needs besides the C. Returns the paths."""
        import json
        from pathlib import Path

        from ..ccode import export

        name = f"kkt_{self.pattern}"
        paths = export(self.kkt_functions(*self._symbols), directory, name)
        finite = lambda v: [float(a) if np.isfinite(a) else None for a in v]  # noqa: E731
        layout = {"pattern": self.pattern, "parameters": list(PARAMETERS),
                  "variables": list(self.var_names), "lbx": finite(self.lbw),
                  "ubx": finite(self.ubw), "constraints": list(self.tags),
                  "lbg": finite(self.lbg), "ubg": finite(self.ubg),
                  "equalities": [int(i) for i in np.flatnonzero(self.lbg == self.ubg)],
                  "inequality_functions": {int(i): f"kkt_g{i}"
                                           for i in np.flatnonzero(self.lbg != self.ubg)},
                  "objective": "minimise -x[on_path_total] / x[duration_total]"}
        meta = Path(directory) / f"{name}.json"
        meta.write_text(json.dumps(layout, indent=1))
        return paths + [meta]

    def _compiled_kkt(self, W, G, p, f):
        """The pieces of :meth:`kkt_functions` as C (built once, cached on disk)."""
        from ..ccode import build

        lib = build(self.kkt_functions(W, G, p, f), f"kkt_{self.pattern}")
        eq = np.flatnonzero(self.lbg == self.ubg)
        return {"base": lib["kkt_base"], "eq": lib["kkt_eq"], "eq_index": eq,
                "g": {int(i): lib[f"kkt_g{i}"] for i in np.flatnonzero(self.lbg != self.ubg)}}

    # -- solving ---------------------------------------------------------------------------
    def nominal_state(self, excursion=None, *, first: bool = False, vmax=None, amax=None):
        """The state a phase of this pattern typically starts from: ``(E1, E2, depth,
        radial speed)``. An exit from the exit state at :meth:`Problem.exit_depth`; a stable
        phase from the end of the nominal excursion of the program ``excursion`` (pattern
        ``"XS"``: at its cushion, moving as it arrives, within the limits ``vmax``, ``amax``),
        or ``None`` when that has no solution; with ``first``, the first stable phase of a
        mission: from the scenario's initial errors at the cushion point, grown over the hold
        before the state is certainly inside."""
        pb, opt = self.problem, self.options
        if first and self.pattern[0] != "X":
            depth = pb.design.cushion
            E1, E2 = pb.initial_errors(pb.point_at_depth(depth))
            hold = float(self.bm.hold_time(E1, E2, depth - opt.margin))
            if not math.isfinite(hold):
                return None
            if hold > 0:
                E1, E2 = (float(v) for v in self.bm.grow(E1, E2, hold))
            return E1, E2, depth, 0.0
        E1, E2 = pb.exit_state()
        E2 *= math.sqrt(1.0 - opt.v_margin)
        depth = pb.exit_depth(method=opt.method)
        if self.pattern[0] == "X":
            return E1, E2, depth, 0.0
        sol = excursion.solve(0.0, E1, E2, depth, vmax=vmax, amax=amax)
        if not sol.success:
            return None
        _, i_e1, i_e2 = excursion.lifted[0]
        ex = sol.phases[0]
        speed = 0.0 if self.pattern[0] == "R" else -ex.entry_speed
        return float(sol.warm_start.x[i_e1]), float(sol.warm_start.x[i_e2]), ex.cushion, speed

    def shifted(self, warm: WarmStart, t0: float) -> np.ndarray:
        """The warm start's solution with its switching times shifted to start at ``t0``."""
        x = warm.x.copy()
        x[[i for i, _, _ in self.lifted]] += t0 - warm.t0
        return x

    def initial_guess(self, t0: float, E1: float, E2: float, depth: float) -> np.ndarray:
        """A guess built like the paper's design: its dwell times and weights."""
        x = np.array([_fraction_guess(n) for n in self.var_names])  # blend fractions
        state = (t0, E1, E2, depth)
        for (kind, idx), lifted in zip(self.var_index, self.lifted):
            values, state = self.family.guess(self, kind, state)
            x[idx] = values
            x[list(lifted)] = state[:3]
        on_path = sum(x[idx[1]] for kind, idx in self.var_index if kind == "X")
        x[-2:] = [on_path, state[0] - t0]
        return np.clip(x, self.lbw, self.ubw)

    def parameters(self, t0, E1, E2, depth, vmax=None, amax=None, radial_speed=0.0,
                   rate=None):
        """The parameter vector of a solve (limits default to the scenario's, else none; the
        error model ``rate = (drift rate, exit error, exit fraction)`` to the worst case,
        ``(dbar, 1e6, 0)``)."""
        lim = self.problem.limits
        vmax = vmax if vmax is not None else (lim.speed if lim.speed is not None else 1e6)
        amax = amax if amax is not None else (lim.accel if lim.accel is not None else 1e6)
        model = (self.bm.dbar, 1e6, 0.0) if rate is None else rate
        return np.array([t0, E1, E2, depth, vmax, amax, radial_speed, *model], float)

    @recorded
    def solve(self, t0: float, E1: float, E2: float, depth: float, *, vmax=None, amax=None,
              warm: WarmStart | None = None, guess=None,
              radial_speed: float = 0.0, rate=None) -> ProgramSolution:
        """Solve from the bound state ``(E1, E2)`` at ``t0``, the reference at ``depth``
        moving at ``radial_speed`` (outward positive; zero for smootherstep transitions);
        ``rate``: the tracked objective's error model, ``(drift rate, exit error, exit
        fraction)`` (default the worst case: ``dbar`` from the bound state, from the start).

        ``warm``: start from that solution and its multipliers (the fast path first, when
        enabled); ``guess``: start from that point, no multipliers; neither: the paper-like
        :meth:`initial_guess`.
        """
        p = self.parameters(t0, E1, E2, depth, vmax, amax, radial_speed, rate)
        args = dict(p=p, lbx=self.lbw, ubx=self.ubw, lbg=self.lbg, ubg=self.ubg)
        if guess is not None:
            args["x0"] = guess
        elif warm is not None:
            args.update(x0=self.shifted(warm, t0), lam_x0=warm.lam_x, lam_g0=warm.lam_g)
        else:
            args["x0"] = self.initial_guess(t0, E1, E2, depth)
        tic = time.perf_counter()
        if "lam_x0" in args and self.options.fast_path:
            fast = active_set_newton(self, args["x0"], args["lam_x0"], args["lam_g0"], p,
                                     g0=warm.g)
            if fast is not None:
                xv, lam_x, lam_g, gv = fast
                ms = (time.perf_counter() - tic) * 1e3
                return ProgramSolution(self.unpack(xv, p), self.share_of(xv),
                                       "Active_Set_Newton", True, 0, ms,
                                       WarmStart(xv, lam_x, lam_g, t0, gv))
        solver = self._warm_solver if "lam_x0" in args else self._solver
        sol = solver(**args)
        ms = (time.perf_counter() - tic) * 1e3
        stats = solver.stats()
        status = stats.get("return_status", "unknown")
        success = bool(stats.get("success", False))
        xv = np.array(sol["x"]).ravel()
        ws = (WarmStart(xv, np.array(sol["lam_x"]).ravel(), np.array(sol["lam_g"]).ravel(), t0,
                        np.array(sol["g"]).ravel()) if success else None)
        return ProgramSolution(self.unpack(xv, p), self.share_of(xv), status, success,
                               int(stats.get("iter_count", 0)), ms, ws)

    def share_of(self, xv) -> float:
        """The on-path share of a point of the program."""
        return float(xv[self._iP] / xv[self._iD])

    def unpack(self, xv, p) -> tuple:
        """The planned phases of a point of the program (:func:`planner.nlp.unpack.unpack`)."""
        # IPOPT may relax bounds by ~1e-8: clamp to them so segments never overlap
        x = np.minimum(np.maximum(xv, self.lbw), self.ubw)
        if self._solution_eval is None:
            self._solution_eval = BufferedFunction(self._solution_fun)
        return unpack(self._layout, self._solution_eval(x, p)[0])

    def kkt(self, x, lam, p):
        """Gradient of the Lagrangian, constraints, Jacobian and Hessian, in one vector."""
        self.prepare_fast_path()
        return self._kkt(x, lam, p)

    def kkt_system(self, x, lam, p, A):
        """``(gradient of the Lagrangian, constraints, Jacobian rows A, Hessian of the
        Lagrangian)`` at ``x`` with the multipliers ``lam`` (zero outside the active rows
        ``A``), numpy arrays; by the generated C when built with ``codegen``. ``p``: from
        :meth:`newton_parameters`."""
        n, m = self.n_var, self.lbg.size
        self.prepare_fast_path()
        c = self._c
        if c is None:
            out = self._kkt_eval(x, lam, p)[0]
            J = out[n + m:n + m + m * n].reshape(m, n)
            return out[:n], out[n:n + m], J[A], out[n + m + m * n:].reshape(n, n)
        gf, gv, hf = c["base"](x, p)
        grad, gv, H = gf.copy(), gv.copy(), hf.reshape(n, n).copy()
        E = c["eq_index"]
        je, he = c["eq"](x, lam[E], p)
        JE = je.reshape(E.size, n)
        grad += JE.T @ lam[E]
        H += he.reshape(n, n)
        rows = {int(i): k for k, i in enumerate(E)}
        JA = np.empty((len(A), n))
        for k, i in enumerate(A):
            i = int(i)
            if i in rows:
                JA[k] = JE[rows[i]]
            else:
                gi, hi = c["g"][i](x, p)
                JA[k] = gi
                grad += lam[i] * gi
                H += lam[i] * hi.reshape(n, n)
        return grad, gv, JA, H

    def newton_parameters(self, p):
        """The parameters as :meth:`kkt_system` and :meth:`constraints` take them in a loop
        (converted once)."""
        return np.asarray(p, float).ravel()

    def constraints(self, x, p) -> np.ndarray:
        """The constraint values at ``x``."""
        if self._c is not None:
            return self._c["base"](x, np.asarray(p, float))[1].copy()
        return np.array(self._g_fun(x, p)).ravel()

    def violation(self, t0, E1, E2, depth, xv, vmax=1e6, amax=1e6, radial_speed=0.0,
                  rate=None):
        """Constraint values minus their bounds (positive: violated), with their tags."""
        gv = self.constraints(xv, self.parameters(t0, E1, E2, depth, vmax, amax, radial_speed,
                                                  rate))
        return np.maximum(gv - self.ubg, self.lbg - gv), self.tags



