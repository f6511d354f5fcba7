"""The NLP design: a CasADi program that chooses stable durations, partition durations and depths.

The reference is the paper's family (smootherstep blends between the path and points inside
``F``), so the comparison with the paper's design is like for like. Per stable phase the
program chooses its duration ``Ta`` and its end depth ``eta``; per excursion the partition
durations ``T1, T2, T3`` (hence the weights ``p_i = T_i / sum T``, and the switching times)
and the cushion depth ``delta``. It maximises the share of time on ``x_d`` subject to the
conditions of DESIGN section 4, with the bound state ``(E1, E2)`` chained phase by phase:

1. ``Vbar <= V_M`` at the end of each excursion (``Vbar`` is convex along it);
2. each stable phase certainly inside throughout (reach below the reference's depth at
   every sample), ending with ``Vbar <= V_T``;
3. each excursion ends certainly inside (the cushion constraint);
4. speed and acceleration limits at dense samples of every blend, backed off slightly so
   that the certificate's fine grid agrees.

With ``transitions="free"`` (:class:`NlpOptions`) the blends are free-form quintic pieces
with free end speeds: the exit is one piece from the moving exit point; the return runs in two
pieces through a free via point and arrives at the cushion depth moving; a stable phase brakes
(to rest at a free depth, through the region's centre if that pays), holds and launches.
A stable phase that starts at rest (pattern letter ``"R"``) has no brake.

The programs are built once per structure (phase pattern, scenario, options) and reused;
each solve is warm-started from the last.
"""

from __future__ import annotations

import math
import time
from dataclasses import dataclass, field
from numbers import Real

import casadi as ca
import numpy as np

from .bounds import BoundModel
from .certificate import certify
from .policy import (PhaseRecord, PlanningError, Policy, exit_state, initial_errors,
                     point_at_depth)
from .reference import Geometry, Reference, Segment, blend, blend_shape
from .scenario import Scenario
from .smootherstep import excursion_segments

__all__ = ["NlpOptions", "ExcursionProgram", "ProgramSolution", "NlpPolicy", "plan_offline",
           "hold_time"]

_SPEED_PEAK = 1.875           # max S'(r)
_ACCEL_PEAK = 10 / math.sqrt(3)  # max |S''(r)|


@dataclass(frozen=True)
class NlpOptions:
    """Options of the NLP design.

    Attributes
    ----------
    method : {"tight", "paper", "single-integrator"}
        Bound method of the constraints.
    samples : int
        Samples per blend for the limits and the inside condition.
    backoff : float
        Relative back-off of the sampled limits (the certificate checks the exact ones).
    min_partition : float
        Smallest ``T1``, ``T3`` (s).
    margin : float
        Depth margin (m) kept by the inside and cushion constraints, so that the
        certificate's grid agrees with the program's samples.
    v_margin : float
        Relative margin kept below ``V_T`` and ``V_M``. A sampled closed loop measures the
        errors at the first step after a scheduled switch, up to one step late; inside ``F``
        they have decayed a little by then, so a plan from that measurement is optimistic by
        up to ``exp(2 (k2 - c) dt) - 1`` in ``V`` (0.5 % at ``dt = 1 ms`` on
        ``paper-simulation``). The default covers steps up to 2 ms.
    solver_options : dict
        Passed to ``casadi.nlpsol`` (for example ``{"ipopt.tol": 1e-10}``).
    on_failure : {"error", "warn"}
        What a failed solve does: raise :class:`PlanningError`, or warn and keep the last
        certified plan when one exists.
    transitions : {"smootherstep", "quintic", "free"}
        ``"smootherstep"``: the paper's blends, at rest relative to their anchors at every
        switch (like for like). ``"quintic"``: the same blends with free end slopes
        (:func:`planner.reference.blend_shape`), so the reference keeps its radial speed
        through the switches: it accelerates while the stable phase waits for ``V_T`` and
        crosses the boundary moving. ``"free"``: the return in two blends through a free via
        point, entering ``F`` at speed; the stable phase brakes, holds and launches (see the
        module's notes). Its program is larger and more nonlinear: tens of milliseconds a
        solve, IPOPT with a monotone barrier.
    fast_path : bool
        Warm solves first try Newton's method on the last solve's active set (a few
        hundred microseconds); the result is taken only when it satisfies every constraint with
        multipliers of the right signs, that is when it is the optimum IPOPT would return.
        Otherwise IPOPT runs.
    aggregate : bool
        Gather the samples of each blend into one smooth constraint (Kreisselmeier-Steinhauser,
        conservative by at most ``ln(n)/rho``); otherwise one constraint per sample.
    remeasure : float or None
        Online, with free transitions: while the planned stable phase holds the reference at
        rest inside ``F``, measure the errors again every ``remeasure`` seconds and plan the
        rest of the phase anew (a checkpoint, see :class:`planner.policy.Policy`). The bound
        assumes the worst disturbance; the measured errors usually fall faster, so the
        stable phase ends sooner. ``None``: no checkpoints.
    entry_speed : bool
        With quintic transitions, let the reference also enter ``F`` moving (it then brakes
        in the stable phase). Off by default: in closed loop the stable phase after an
        excursion is short, and braking there costs more than the return saves.
    """

    method: str = "tight"
    samples: int = 9
    backoff: float = 5e-3
    min_partition: float = 0.05
    margin: float = 2e-3
    v_margin: float = 1e-2
    solver_options: dict = field(default_factory=dict)
    on_failure: str = "error"
    transitions: str = "smootherstep"
    remeasure: float | None = None
    entry_speed: bool = False
    aggregate: bool = True
    fast_path: bool = True

    def __post_init__(self):
        for name, allowed in (("method", ("tight", "paper", "single-integrator")),
                              ("on_failure", ("error", "warn")),
                              ("transitions", ("smootherstep", "quintic", "free"))):
            if getattr(self, name) not in allowed:
                raise ValueError(f"{name} = {getattr(self, name)!r}: allowed: "
                                 + ", ".join(repr(a) for a in allowed))
        if (isinstance(self.v_margin, bool) or not isinstance(self.v_margin, Real)
                or not 0.0 <= self.v_margin < 0.5):
            raise ValueError(f"v_margin = {self.v_margin!r}: allowed: 0 <= v_margin < 0.5")
        if self.remeasure is not None:
            if (isinstance(self.remeasure, bool) or not isinstance(self.remeasure, Real)
                    or not 0.01 <= self.remeasure <= 10):
                raise ValueError(f"remeasure = {self.remeasure!r}: allowed: a time from 0.01 "
                                 f"to 10 s, or None (no checkpoints)")
            if self.transitions != "free":
                raise ValueError("remeasure needs transitions = 'free' (the stable phase must "
                                 "hold the reference at rest to be cut at a checkpoint)")

    def key(self):
        return (self.method, self.samples, self.backoff, self.min_partition, self.margin,
                self.v_margin,
                self.transitions, self.entry_speed, self.aggregate, self.fast_path,
                tuple(sorted(self.solver_options.items())))


def hold_time(bm: BoundModel, E1: float, E2: float, depth: float, horizon: float = 10.0):
    """Time the reference must hold at ``depth`` before the state is certainly inside.

    Zero when ``reach(E1, E2) <= depth`` already; ``inf`` when growth wins.

    Examples
    --------
    >>> bm = BoundModel(3.0, 3.0, 0.5, 0.06 * 3 ** 0.5, 0.2025, 1e-4, "tight")
    >>> round(hold_time(bm, 0.61, 0.54, 0.9), 3)
    0.333
    """
    reach = lambda s: bm.reach(*bm.grow(E1, E2, s))  # noqa: E731
    if reach(0.0) <= depth:
        return 0.0
    s = np.linspace(0.0, horizon, 4001)
    ok = np.flatnonzero(np.asarray(reach(s)) <= depth)
    if ok.size == 0:
        return math.inf
    lo, hi = s[ok[0] - 1], s[ok[0]]
    for _ in range(60):
        mid = 0.5 * (lo + hi)
        lo, hi = (lo, mid) if reach(mid) <= depth else (mid, hi)
    return float(hi)


def _limit_samples(M: int) -> np.ndarray:
    """Blend fractions where the limits are imposed: the ends, and clusters of ``M // 3``
    points around the peaks of ``S'`` (0.5) and ``|S''|`` (``0.5 +- 1/sqrt(12)``), where the
    peak speed and acceleration of a blend lie (shifted slightly by the moving anchors)."""
    k = max(1, M // 3)
    peaks = (0.5 - 1 / math.sqrt(12), 0.5, 0.5 + 1 / math.sqrt(12))
    offsets = np.linspace(-0.08, 0.08, k) if k > 1 else np.zeros(1)
    pts = [0.0, 1.0] + [p + o for p in peaks for o in offsets]
    return np.unique(np.clip(pts, 0.0, 1.0))


@dataclass(frozen=True)
class ProgramSolution:
    """Result of one solve of :class:`ExcursionProgram`.

    Attributes
    ----------
    phases : list of dict
        Per phase: ``kind`` and its durations/depths (``Ta``, ``eta``; ``T1, T2, T3, delta``),
        the radial speeds at its end (``vexit`` outward; ``ventry`` inward), the blends' end
        ``slopes``, and with free transitions its ``pieces``
        (``(phase, start, end, duration, slope0, slope1)``, see :func:`phases_to_segments`).
    share : float
        On-path share over the horizon.
    status : str
        IPOPT's return status.
    success : bool
    iterations : int
    solve_ms : float
    """

    phases: list
    share: float
    status: str
    success: bool
    iterations: int
    solve_ms: float


class _Kinematics:
    """Signed distance, squared speed and squared acceleration of a blend, symbolically.

    Every anchor lies on the ray from the region's centre through ``g(t)``. When the path is
    a circle concentric with the disk, that ray turns at the path's rate and each blend is a
    radius profile ``r(t)`` on it, so the exact polar forms
    ``|v|^2 = r'^2 + (r w)^2`` and ``|a|^2 = (r'' - r w^2)^2 + (2 r' w)^2`` replace the
    general anchor algebra (much smaller expressions: faster solves).
    """

    def __init__(self, geo: Geometry):
        self.geo = geo
        reg, path = geo.region, geo.path
        self.polar = (math.dist(reg.center, path.center) < 1e-12)
        self.R = reg.radius
        self.Rp = path.radius
        self.w = path.rate

    def radius(self, t, anchor):
        if self.polar:
            return self.Rp if anchor is None else self.R - anchor
        return self.geo.radius(t, anchor)

    def blend(self, t_start, T, a, b, s0, s1, r):
        """``(signed distance, |v|^2, |a|^2)`` at fraction ``r`` of the blend."""
        if self.polar:
            ra, rb = self.radius(None, a), self.radius(None, b)
            sg, dsg, ddsg = blend_shape(r, s0, s1)
            rr = ra + sg * (rb - ra)
            rd = dsg / T * (rb - ra)
            rdd = ddsg / (T * T) * (rb - ra)
            w = self.w
            return (rr - self.R, rd * rd + (rr * w) ** 2,
                    (rdd - rr * w * w) ** 2 + (2.0 * rd * w) ** 2)
        geo = self.geo
        tt = t_start + r * T
        pos, v, acc = blend(r, T, geo.anchor(tt, a), geo.anchor(tt, b), s0, s1)
        return geo.region.signed_distance(pos), ca.sumsqr(v), ca.sumsqr(acc)

    def piece(self, t_start, T, a, b, ends, r):
        """:meth:`blend` of a free piece whose end radial speeds are given physically:
        ``ends = (v0, v1)`` (outward positive), zero accelerations at both ends.

        The polar form is written without dividing by the radius change, so the program stays
        smooth where a piece barely moves.
        """
        v0, v1 = ends
        if not self.polar:
            # each slope scales the anchors' radial gap at its own end (the path's radius moves)
            t1 = t_start + T
            dr0 = self.radius(t_start, b) - self.radius(t_start, a)
            dr1 = self.radius(t1, b) - self.radius(t1, a)
            return self.blend(t_start, T, a, b, v0 * T / dr0, v1 * T / dr1, r)
        ra, rb = self.radius(None, a), self.radius(None, b)
        S, dS, ddS = blend_shape(r)
        h0, dh0, ddh0 = blend_shape(r, 1.0, 0.0)
        h1, dh1, ddh1 = blend_shape(r, 0.0, 1.0)
        # blend_shape(r, 1, 0) - S = h0 and blend_shape(r, 0, 1) - S = h1
        h0, dh0, ddh0 = h0 - S, dh0 - dS, ddh0 - ddS
        h1, dh1, ddh1 = h1 - S, dh1 - dS, ddh1 - ddS
        dr = rb - ra
        rr = ra + S * dr + T * (v0 * h0 + v1 * h1)
        rd = dS * dr / T + v0 * dh0 + v1 * dh1
        rdd = ddS * dr / (T * T) + (v0 * ddh0 + v1 * ddh1) / T
        w = self.w
        # |rr| - R: a piece may pass through the centre (a negative radius is a point on the
        # far side of the ray); the speed and acceleration forms hold for either sign
        return (ca.sqrt(rr * rr + 1e-12) - self.R, rd * rd + (rr * w) ** 2,
                (rdd - rr * w * w) ** 2 + (2.0 * rd * w) ** 2)

    def path_sd(self, t):
        """Signed distance of ``g(t)`` to ``F``."""
        if self.polar:
            return self.Rp - self.R
        return self.geo.region.signed_distance(self.geo.path.position(t)[0])

    def depth_point_sd(self, t, depth):
        """Signed distance of the anchor at ``depth`` (past the centre: the far side)."""
        if self.polar:
            return ca.sqrt((self.R - depth) ** 2 + 1e-12) - self.R
        return self.geo.region.signed_distance(self.geo.anchor(t, depth)[0])


class ExcursionProgram:
    """One CasADi/IPOPT program over a fixed pattern of phases.

    Parameters
    ----------
    scenario : Scenario
    pattern : str
        Phases in order, ``"S"`` (stable) and ``"X"`` (excursion), for example ``"SXS"``;
        with free transitions also ``"R"``, a stable phase that starts at rest (no brake).
    options : NlpOptions

    The parameters of each solve are the start time, the bound state ``(E1, E2)``, the
    reference's current depth and the speed and acceleration limits.
    """

    def __init__(self, scenario: Scenario, pattern: str, options: NlpOptions):
        if not pattern or set(pattern) - {"S", "R", "X"}:
            raise ValueError(f"pattern = {pattern!r}: letters S, R and X only")
        self.scenario, self.pattern, self.options = scenario, pattern, options
        self.geometry = Geometry.from_scenario(scenario)
        self.bm = BoundModel.from_scenario(scenario, method=options.method)
        self._build()
        self._last = None
        self.fast_solves = 0

    # -- building ------------------------------------------------------------------------
    def _build(self):
        sc, geo, bm, opt = self.scenario, self.geometry, self.bm, self.options
        region = geo.region
        d = sc.design
        M = opt.samples
        quintic = opt.transitions == "quintic"
        kin = _Kinematics(geo)
        self.polar = kin.polar
        self._kin = kin
        # the peaks of a smootherstep blend between anchors on a turning ray lie near those of
        # S' and S'' (clustered samples); otherwise sample uniformly and densely
        clustered = kin.polar and opt.transitions == "smootherstep"
        rs = _limit_samples(M) if clustered else np.linspace(0.0, 1.0, 4 * M + 1)
        rs_inside = np.linspace(0.0, 1.0, 2 * M + 1)
        t0, E1, E2, depth, vmax, amax, vr0 = (ca.SX.sym(n) for n in
                                              ("t0", "E1", "E2", "depth", "vmax", "amax", "vr0"))
        free = opt.transitions == "free"
        w, lbw, ubw, names = [], [], [], []
        g, lbg, ubg, tags = [], [], [], []
        slopes = []
        back = 1.0 - opt.backoff
        Rmax = region.max_depth()
        vfree = 1e3 if quintic else 0.0   # junction speeds: free, or zero (smootherstep)

        def var(name, lo, hi):
            v = ca.SX.sym(name)
            w.append(v), lbw.append(lo), ubw.append(hi), names.append(name)
            return v

        def con(expr, lo, hi, tag):
            g.append(expr), lbg.append(lo), ubg.append(hi), tags.append(tag)

        def upper(exprs, hi, rho, tag):
            # all samples of one blend in one smooth constraint (Kreisselmeier-Steinhauser:
            # KS >= max, by at most ln(n)/rho): a sparse, small program
            if opt.aggregate:
                con(ca.logsumexp(rho * ca.vertcat(*exprs)) / rho, -ca.inf, hi, tag)
            else:
                for e in exprs:
                    con(e, -ca.inf, hi, tag)

        def limits(t_start, T, a, b, s0, s1, tag):
            v2s, a2s = [], []
            for r in rs:
                _, v2, a2 = kin.blend(t_start, T, a, b, s0, s1, r)
                v2s.append(v2 / vmax ** 2)
                a2s.append(a2 / amax ** 2)
            upper(v2s, back ** 2, 400.0, f"speed {tag}")
            upper(a2s, back ** 2, 400.0, f"accel {tag}")

        t, e1, e2, dep, vr = t0, E1, E2, depth, vr0
        on_path, total = 0, 0
        self._var_index = []
        self._pieces = []   # free transitions: per phase, its pieces (label, a, b, expressions)
        self._lifted = []   # (index of t, index of E1, index of E2) after each phase

        def lift(k, t_new, e1_new, e2_new):
            # phase-boundary states as variables: a block-sparse program, linear growth in N
            tv = var(f"t{k + 1}", -ca.inf, ca.inf)
            # no bounds: the equalities define them (bounds would only make active sets
            # degenerate when a bound is zero)
            e1v = var(f"E1_{k + 1}", -ca.inf, ca.inf)
            e2v = var(f"E2_{k + 1}", -ca.inf, ca.inf)
            con(tv - t_new, 0.0, 0.0, f"time {k}")
            con(e1v - e1_new, 0.0, 0.0, f"E1 {k}")
            con(e2v - e2_new, 0.0, 0.0, f"E2 {k}")
            self._lifted.append((len(w) - 3, len(w) - 2, len(w) - 1))
            return tv, e1v, e2v

        def end_excursion(k, e1, e2, Tx, tend, delta):
            # conditions 1 and 3 at the excursion's end: Vbar <= V_M, then certainly inside
            e1, e2 = bm.grow(e1, e2, Tx)
            con(bm.V(e1, e2) / sc.bounds.V_M, -ca.inf, 1.0 - opt.v_margin, f"V_M X{k}")
            con(kin.depth_point_sd(tend, delta) + bm.reach(e1, e2), -ca.inf, -opt.margin,
                f"cushion X{k}")
            return lift(k, tend, e1, e2)

        def centre(t_start, T, a, b, ends, tag):
            # off the polar case, a piece between depths keeps off the region's centre (the
            # anchors' radii are distances there); the polar pieces may pass through it
            if not kin.polar:
                deep = [-kin.piece(t_start, T, a, b, ends, r)[0] / Rmax for r in rs[1:-1]]
                upper(deep, 0.95, 4000.0, f"not past the centre {tag}")

        def piece_limits(t_start, T, a, b, ends, tag):
            v2s, a2s = [], []
            for r in rs:
                _, v2, a2 = kin.piece(t_start, T, a, b, ends, r)
                v2s.append(v2 / vmax ** 2)
                a2s.append(a2 / amax ** 2)
            upper(v2s, back ** 2, 400.0, f"speed {tag}")
            upper(a2s, back ** 2, 400.0, f"accel {tag}")

        for k, kind in enumerate(self.pattern):
            if free and kind in "SR":
                # brake (to rest at depth q), hold at q, launch (to the exit depth, moving);
                # "R", a stable phase from rest: hold and launch only
                rest = kind == "R"
                if rest:
                    Tb, q = 0.0, dep
                else:
                    Tb = var(f"Tb{k}", opt.min_partition, 60.0)
                    q = var(f"q{k}", 0.0, (1.9 if kin.polar else 0.98) * Rmax)
                Th = var(f"Th{k}", 0.0, 60.0)
                Tl = var(f"Tl{k}", opt.min_partition, 60.0)
                eta = var(f"eta{k}", 0.0, 0.98 * Rmax)
                vexit = var(f"vexit{k}", 0.0, 1e3)
                n = 4 if rest else 6
                self._var_index.append((kind, list(range(len(w) - n, len(w)))))
                if not rest:
                    con(q - dep, 0.01, ca.inf, f"brake inward S{k}")
                con(q - eta, 0.02, ca.inf, f"launch outward S{k}")
                sb = (vr, 0.0)
                sl = (0.0, vexit)
                tl = t + Tb + Th
                brake = [] if rest else [("stable", dep, q, Tb, sb)]
                self._pieces.append(brake + [("stable", q, q, Th, None),
                                             ("stable", q, eta, Tl, sl)])
                ins = []
                blends = [(tl, Tl, q, eta, sl, Tb + Th)]
                if not rest:
                    blends.insert(0, (t, Tb, dep, q, sb, 0.0))
                else:
                    E1s, E2s = bm.decay(e1, e2, 0.0)
                    ins.append((kin.depth_point_sd(t, dep) + bm.reach(E1s, E2s)) / Rmax)
                for t_start, T, a, b, sl_, off in blends:
                    for r in rs_inside[1:]:
                        sd = kin.piece(t_start, T, a, b, sl_, r)[0]
                        E1s, E2s = bm.decay(e1, e2, off + r * T)
                        ins.append((sd + bm.reach(E1s, E2s)) / Rmax)
                upper(ins, -opt.margin / Rmax, 4000.0, f"inside S{k}")
                if not rest:
                    centre(t, Tb, dep, q, sb, f"S{k}")
                    piece_limits(t, Tb, dep, q, sb, f"S{k} brake")
                centre(tl, Tl, q, eta, sl, f"S{k} launch")
                piece_limits(tl, Tl, q, eta, sl, f"S{k} launch")
                Ta = Tb + Th + Tl
                con(Ta, d.alpha, ca.inf, f"alpha S{k}")
                e1, e2 = bm.decay(e1, e2, Ta)
                con(bm.V(e1, e2) / sc.bounds.V_T, -ca.inf, 1.0 - opt.v_margin, f"V_T S{k}")
                t, e1, e2 = lift(k, t + Ta, e1, e2)
                dep, vr = eta, vexit
                total = total + Ta
                continue
            if free:
                # exit (one blend from the moving exit point), path, return in two blends
                # through a free via point, arriving at the cushion depth moving
                T1 = var(f"T1_{k}", opt.min_partition, 60.0)
                T2 = var(f"T2_{k}", 0.0, 60.0)
                T3a = var(f"T3a_{k}", opt.min_partition, 60.0)
                T3b = var(f"T3b_{k}", opt.min_partition, 60.0)
                m = var(f"m{k}", -ca.inf, 0.98 * Rmax)
                u = var(f"u{k}", -1e3, 1e3)
                delta = var(f"delta{k}", 0.0, 0.98 * Rmax)
                vin = var(f"ventry{k}", 0.0, 1e3)
                self._var_index.append(("X", list(range(len(w) - 8, len(w)))))
                t3 = t + T1 + T2
                tm = t3 + T3a
                tend = tm + T3b
                con(kin.radius(tm, None) - kin.radius(tm, m), 0.01, ca.inf, f"via inside path X{k}")
                con(delta - m, 0.01, ca.inf, f"via before cushion X{k}")
                s1_ = (vr, 0.0)
                s3a = (0.0, u)
                s3b = (u, -vin)
                self._pieces.append([("exit", dep, None, T1, s1_), ("path", None, None, T2, None),
                                     ("return", None, m, T3a, s3a),
                                     ("return", m, delta, T3b, s3b)])
                piece_limits(t, T1, dep, None, s1_, f"X{k} exit")
                piece_limits(t3, T3a, None, m, s3a, f"X{k} return")
                piece_limits(tm, T3b, m, delta, s3b, f"X{k} entry")
                centre(tm, T3b, m, delta, s3b, f"X{k}")
                if d.v_cross is not None and d.v_cross > 0:
                    # the crossings: in the exit blend and in the first return blend
                    con(m, 0.0, ca.inf, f"via inside F X{k}")
                    dr1 = kin.radius(t, None) - kin.radius(t, dep)
                    self._crossing(var, con, t, T1, dep, None, vr * T1 / dr1, 0.0, +1,
                                   f"X{k} exit")
                    dr3 = kin.radius(tm, m) - kin.radius(tm, None)
                    self._crossing(var, con, t3, T3a, None, m, 0.0, u * T3a / dr3, -1,
                                   f"X{k} return")
                outs = []
                for r in (np.linspace(0.0, 1.0, 5) if not kin.polar else (1.0,)):
                    E1p, E2p = bm.grow(e1, e2, T1 + r * T2)
                    outs.append((bm.reach(E1p, E2p) - kin.path_sd(t + T1 + r * T2)) / Rmax)
                upper(outs, -opt.margin / Rmax, 4000.0, f"outside X{k}")
                Tx = T1 + T2 + T3a + T3b
                t, e1, e2 = end_excursion(k, e1, e2, Tx, tend, delta)
                dep, vr = delta, -vin
                on_path = on_path + T2
                total = total + Tx
                continue
            if kind in "SR":
                Ta = var(f"Ta{k}", d.alpha, 60.0)
                eta = var(f"eta{k}", 0.0, 0.98 * Rmax)
                vexit = var(f"vexit{k}", 0.0, vfree)
                self._var_index.append(("S", [len(w) - 3, len(w) - 2, len(w) - 1]))
                # radial speeds at the ends set the slopes (all anchors lie on one ray)
                dr = kin.radius(t, eta) - kin.radius(t, dep)
                if quintic:
                    con(dr, 0.02, ca.inf, f"outward S{k}")
                    s0, s1 = vr * Ta / dr, vexit * Ta / dr
                else:
                    s0 = s1 = 0.0
                slopes.append((s0, s1))
                ins, centre = [], []
                for r in rs_inside[1:]:
                    sr = r * Ta
                    sd = kin.blend(t, Ta, dep, eta, s0, s1, r)[0]
                    E1s, E2s = bm.decay(e1, e2, sr)
                    ins.append((sd + bm.reach(E1s, E2s)) / Rmax)
                    centre.append(-sd / Rmax)
                upper(ins, -opt.margin / Rmax, 4000.0, f"inside S{k}")
                if quintic:
                    upper(centre, 0.98, 4000.0, f"not past the centre S{k}")
                limits(t, Ta, dep, eta, s0, s1, f"S{k}")
                e1, e2 = bm.decay(e1, e2, Ta)
                con(bm.V(e1, e2) / sc.bounds.V_T, -ca.inf, 1.0 - opt.v_margin, f"V_T S{k}")
                t, e1, e2 = lift(k, t + Ta, e1, e2)
                dep, vr = eta, vexit
                total = total + Ta
            else:
                T1 = var(f"T1_{k}", opt.min_partition, 60.0)
                T2 = var(f"T2_{k}", 0.0, 60.0)
                T3 = var(f"T3_{k}", opt.min_partition, 60.0)
                delta = var(f"delta{k}", 0.0, Rmax)
                ventry = var(f"ventry{k}", 0.0, vfree if opt.entry_speed else 0.0)
                self._var_index.append(("X", [len(w) - 5, len(w) - 4, len(w) - 3, len(w) - 2,
                                              len(w) - 1]))
                t3 = t + T1 + T2
                tend = t3 + T3
                if quintic:
                    s0_1 = vr * T1 / (kin.radius(t, None) - kin.radius(t, dep))
                    s1_3 = ventry * T3 / (kin.radius(tend, None) - kin.radius(tend, delta))
                else:
                    s0_1 = s1_3 = 0.0
                slopes.append((s0_1, 0.0))
                slopes.append((0.0, s1_3))
                limits(t, T1, dep, None, s0_1, 0.0, f"X{k} exit")
                limits(t3, T3, None, delta, 0.0, s1_3, f"X{k} return")
                if d.v_cross is not None and d.v_cross > 0:
                    self._crossing(var, con, t, T1, dep, None, s0_1, 0.0, +1, f"X{k} exit")
                    self._crossing(var, con, t3, T3, None, delta, 0.0, s1_3, -1,
                                   f"X{k} return")
                # condition 5: on the path, the reach stays off F (it grows along the path)
                outs = []
                for r in (np.linspace(0.0, 1.0, 5) if not kin.polar else (1.0,)):
                    E1p, E2p = bm.grow(e1, e2, T1 + r * T2)
                    sd_g = kin.path_sd(t + T1 + r * T2)
                    outs.append((bm.reach(E1p, E2p) - sd_g) / Rmax)
                upper(outs, -opt.margin / Rmax, 4000.0, f"outside X{k}")
                Tx = T1 + T2 + T3
                t, e1, e2 = end_excursion(k, e1, e2, Tx, tend, delta)
                dep, vr = delta, -ventry
                on_path = on_path + T2
                total = total + Tx
        # the share as a ratio of two lifted sums: the objective's Hessian is then 2x2, not
        # dense over every duration of the horizon
        P = var("on_path_total", 0.0, ca.inf)
        D = var("duration_total", 1e-3, ca.inf)
        con(P - on_path, 0.0, 0.0, "on-path sum")
        con(D - total, 0.0, 0.0, "duration sum")
        share = P / D
        p = ca.vertcat(t0, E1, E2, depth, vmax, amax, vr0)
        nlp = {"x": ca.vertcat(*w), "p": p, "f": -share, "g": ca.vertcat(*g)}
        base = {"ipopt.print_level": 0, "print_time": False, "ipopt.sb": "yes",
                "ipopt.tol": 1e-8, "ipopt.max_iter": 500,
                # the free transitions' program is more nonlinear: the adaptive barrier update
                # wanders there, the monotone one converges (about 10x fewer iterations)
                "ipopt.mu_strategy": "monotone" if free else "adaptive"}
        base.update(self.options.solver_options)
        self._solver = ca.nlpsol("excursion_program", "ipopt", nlp, base)
        self._warm_solver = self._solver
        if free:
            # warm solves start at the last optimum: a small barrier parameter keeps them there
            warm = {"ipopt.warm_start_init_point": "yes", "ipopt.mu_init": 1e-4,
                    "ipopt.warm_start_bound_push": 1e-6, "ipopt.warm_start_mult_bound_push": 1e-6}
            warm.update(self.options.solver_options)
            self._warm_solver = ca.nlpsol("excursion_program_warm", "ipopt", nlp, {**base, **warm})
        self._iP, self._iD = len(w) - 2, len(w) - 1   # the share is P / D
        flat = [v for pair in slopes for v in pair]
        self._slopes = ca.Function("slopes", [ca.vertcat(*w), p], [ca.vertcat(*flat)])
        if free:
            # per piece: duration, start and end depths (0 for the path), end radial speeds
            pieces = []
            for phase in self._pieces:
                for _, a, b, T, sl in phase:
                    pieces += [T, 0.0 if a is None else a, 0.0 if b is None else b]
                    pieces += list(sl) if sl is not None else [0.0] * 2
            self._piece_fun = ca.Function("pieces", [ca.vertcat(*w), p], [ca.vertcat(*pieces)])
        self._g_fun = ca.Function("g", [ca.vertcat(*w), p], [ca.vertcat(*g)])
        # the KKT system for the active-set fast path (Newton on the last active set)
        W, G = ca.vertcat(*w), ca.vertcat(*g)
        lam = ca.SX.sym("lam", G.shape[0])
        lag = -share + ca.dot(lam, G)
        grad, _ = ca.gradient(lag, W), None
        # one dense output (gradient, constraints, Jacobian, Hessian): one conversion a call
        Jg = ca.densify(ca.jacobian(G, W))
        Hl = ca.densify(ca.hessian(lag, W)[0])
        self._kkt = ca.Function("kkt", [W, lam, p], [ca.vertcat(grad, G, ca.vec(Jg.T),
                                                                ca.vec(Hl))])
        self.lbw, self.ubw = np.array(lbw), np.array(ubw)
        self.lbg, self.ubg = np.array(lbg), np.array(ubg)
        self.var_names, self.tags = names, tags
        self.n_var = len(w)

    def _crossing(self, var, con, t_start, T, a, b, s0, s1, sign, tag):
        """Minimum normal speed ``v_cross`` where the blend crosses the boundary."""
        geo = self.geometry
        rc = var(f"rc {tag}", 1e-3, 1.0 - 1e-3)
        tt = t_start + rc * T
        pos, v, _ = blend(rc, T, geo.anchor(tt, a), geo.anchor(tt, b), s0, s1)
        con(geo.region.signed_distance(pos), 0.0, 0.0, f"crossing {tag}")
        con(sign * ca.dot(geo.region.gradient(pos), v), self.scenario.design.v_cross, ca.inf,
            f"v_cross {tag}")

    # -- solving ---------------------------------------------------------------------------
    def last_point(self, t0: float):
        """The last successful solution with its switching times shifted to start at ``t0``,
        or ``None``."""
        if self._last is None:
            return None
        x, _, _, t_last = self._last
        x = x.copy()
        x[[i for i, _, _ in self._lifted]] += t0 - t_last
        return x

    def initial_guess(self, t0: float, E1: float, E2: float, depth: float):
        """A guess built like the paper's design: its dwell times and weights."""
        sc = self.scenario
        bm = self.bm
        d = sc.design
        x = np.array([0.7 if "return" in n else 0.3 for n in self.var_names])  # rc guesses
        e1, e2, t = E1, E2, t0
        free = self.options.transitions == "free"
        R = sc.region.radius
        dep = depth
        for (kind, idx), lifted in zip(self._var_index, self._lifted):
            if free and kind in "SR":
                Ta = max(d.alpha, float(bm.min_dwell(e1, e2))) * 1.2 + 0.2
                q = min(max(dep + 0.05, 0.85 * R), 0.97 * R)
                eta = min(0.05 + 3 * math.sqrt(2 * sc.bounds.V_T), 0.5 * R)
                Tb = 0.1 if kind == "S" else 0.0
                x[idx] = ([Tb, q] if kind == "S" else []) + [max(0.0, Ta - 0.45), 0.35, eta,
                                                             1.0]
                Ta = Tb + 0.35 + max(0.0, Ta - 0.45)
                e1, e2 = (float(v) for v in bm.decay(e1, e2, Ta))
                t += Ta
                dep = eta
            elif free:
                Tx = 0.9 * float(bm.max_dwell(e1, e2))
                gap = abs(math.dist(sc.path.center, sc.region.center) - sc.path.radius) - R
                delta = min(0.95 * R, 0.95 * d.cushion + 0.05)
                # a smootherstep-like excursion, its return split at its midpoint (where a
                # smootherstep blend is at its top speed, 1.875 times the mean)
                T3 = 0.22 * Tx
                x[idx] = [0.18 * Tx, 0.6 * Tx, 0.5 * T3, 0.5 * T3, 0.5 * (delta - gap),
                          -1.875 * (gap + delta) / T3, delta, 0.0]
                e1, e2 = (float(v) for v in bm.grow(e1, e2, Tx))
                t += Tx
                dep = delta
            elif kind in "SR":
                Ta = max(d.alpha, float(bm.min_dwell(e1, e2))) * 1.5 + 0.2
                eta = min(0.05 + 3 * math.sqrt(2 * sc.bounds.V_T), 0.5 * sc.region.radius)
                x[idx] = [Ta, eta, 0.0]
                e1, e2 = (float(v) for v in bm.decay(e1, e2, Ta))
                t += Ta
            else:
                Tx = 0.8 * float(bm.max_dwell(e1, e2))
                x[idx] = [0.35 * Tx, 0.3 * Tx, 0.35 * Tx,
                          min(0.95 * sc.region.radius, 0.95 * d.cushion + 0.05), 0.0]
                e1, e2 = (float(v) for v in bm.grow(e1, e2, Tx))
                t += Tx
            x[list(lifted)] = [t, e1, e2]
        on_path = sum(x[idx[1]] for kind, idx in self._var_index if kind == "X")
        x[-2:] = [on_path, t - t0]
        return np.clip(x, self.lbw, self.ubw)

    def solve(self, t0: float, E1: float, E2: float, depth: float, *, vmax=None, amax=None,
              warm: bool = True, guess=None, radial_speed: float = 0.0) -> ProgramSolution:
        """Solve from the bound state ``(E1, E2)`` at ``t0``, the reference at ``depth``
        moving at ``radial_speed`` (outward positive; zero for smootherstep transitions)."""
        lim = self.scenario.limits
        vmax = vmax if vmax is not None else (lim.speed if lim.speed is not None else 1e6)
        amax = amax if amax is not None else (lim.accel if lim.accel is not None else 1e6)
        p = np.array([t0, E1, E2, depth, vmax, amax, radial_speed], float)
        args = dict(p=p, lbx=self.lbw, ubx=self.ubw, lbg=self.lbg, ubg=self.ubg)
        if guess is not None:
            args["x0"] = guess
        elif warm and self._last is not None:
            x0, lam_x, lam_g, t_last = self._last
            x0 = x0.copy()
            x0[[i for i, _, _ in self._lifted]] += t0 - t_last   # shift the switching times
            args.update(x0=x0, lam_x0=lam_x, lam_g0=lam_g)
        else:
            args["x0"] = self.initial_guess(t0, E1, E2, depth)
        tic = time.perf_counter()
        if warm and guess is None and self._last is not None and self.options.fast_path:
            fast = self._active_set_newton(args["x0"], args["lam_x0"], args["lam_g0"], p)
            if fast is not None:
                xv, lam_x, lam_g = fast
                ms = (time.perf_counter() - tic) * 1e3
                self._last = (xv, lam_x, lam_g, t0)
                self.fast_solves += 1
                return ProgramSolution(self._unpack(xv, p), self._share_of(xv),
                                       "Active_Set_Newton", True, 0, ms)
        solver = self._warm_solver if "lam_x0" in args else self._solver
        sol = solver(**args)
        ms = (time.perf_counter() - tic) * 1e3
        stats = solver.stats()
        status = stats.get("return_status", "unknown")
        success = bool(stats.get("success", False))
        xv = np.array(sol["x"]).ravel()
        if success:
            self._last = (xv, np.array(sol["lam_x"]).ravel(), np.array(sol["lam_g"]).ravel(), t0)
        return ProgramSolution(self._unpack(xv, p), self._share_of(xv), status, success,
                               int(stats.get("iter_count", 0)), ms)

    def _share_of(self, xv) -> float:
        return float(xv[self._iP] / xv[self._iD])

    def _active_set_newton(self, x0, lam_x0, lam_g0, p, *, tol=1e-7, max_iter=8):
        """Re-solve the KKT conditions on the last solve's active set (Newton's method).

        Returns ``(x, lam_x, lam_g)`` when it converges to a point that satisfies every
        constraint and whose multipliers have the right signs (so it is the same optimum IPOPT
        would find), else ``None``.
        """
        act_tol = 1e-8
        eq = self.lbg == self.ubg
        A = np.flatnonzero(eq | (np.abs(lam_g0) > act_tol))
        fixed = self.lbw == self.ubw
        B = np.flatnonzero(fixed | (np.abs(lam_x0) > act_tol))
        # which side is active: IPOPT's multipliers are positive at upper bounds
        bA = np.where(eq[A] | (lam_g0[A] > 0), self.ubg[A], self.lbg[A])
        bB = np.where(fixed[B] | (lam_x0[B] > 0), self.ubw[B], self.lbw[B])
        if not (np.all(np.isfinite(bA)) and np.all(np.isfinite(bB))):
            return None
        n, nA, nB = x0.size, A.size, B.size
        x, lamA, lamB = x0.copy(), lam_g0[A].copy(), lam_x0[B].copy()
        p_dm = ca.DM(p)     # converted once: the parameters do not change in the loop
        for _ in range(max_iter):
            lam = np.zeros(self.lbg.size)
            lam[A] = lamA
            out = self._kkt(x, lam, p_dm).full().ravel()
            m = self.lbg.size
            grad, gv = out[:n], out[n:n + m]
            J = out[n + m:n + m + m * n].reshape(m, n)
            H = out[n + m + m * n:].reshape(n, n)
            r1 = grad.copy()
            r1[B] += lamB
            res = np.concatenate([r1, gv[A] - bA, x[B] - bB])
            if np.max(np.abs(res)) < tol:
                break
            K = np.zeros((n + nA + nB, n + nA + nB))
            K[:n, :n] = H
            K[:n, n:n + nA] = J[A].T
            K[n:n + nA, :n] = J[A]
            K[:n, n + nA:][B, np.arange(nB)] = 1.0
            K[n + nA:, :n][np.arange(nB), B] = 1.0
            if not (np.all(np.isfinite(K)) and np.all(np.isfinite(res))):
                return None
            # a tiny primal-dual regularisation keeps K regular when the active constraints
            # are dependent (Newton's residual is still evaluated exactly)
            K[np.arange(n), np.arange(n)] += 1e-10
            K[np.arange(n, K.shape[0]), np.arange(n, K.shape[0])] -= 1e-10
            try:
                step = np.linalg.solve(K, -res)
            except np.linalg.LinAlgError:
                return None
            x = x + step[:n]
            lamA = lamA + step[n:n + nA]
            lamB = lamB + step[n + nA:]
            if np.max(np.abs(step)) < 1e-10:
                # converged quadratically: the residual after this step is of order step^2
                gv = np.array(self._g_fun(x, p)).ravel()
                break
        else:
            return None
        slack = 1e-7
        if np.any(gv < self.lbg - slack) or np.any(gv > self.ubg + slack):
            return None
        if np.any(x < self.lbw - slack) or np.any(x > self.ubw + slack):
            return None
        ineqA = ~eq[A]
        sideA = lam_g0[A] > 0
        if np.any(ineqA & sideA & (lamA < -act_tol)) or np.any(ineqA & ~sideA & (lamA > act_tol)):
            return None
        sideB = lam_x0[B] > 0
        freeB = ~fixed[B]
        if (np.any(freeB & sideB & (lamB < -act_tol))
                or np.any(freeB & ~sideB & (lamB > act_tol))):
            return None
        lam_g = np.zeros(self.lbg.size)
        lam_g[A] = lamA
        lam_x = np.zeros(self.lbw.size)
        lam_x[B] = lamB
        return x, lam_x, lam_g

    def _unpack(self, xv, p):
        phases = []
        if self.options.transitions == "free":
            return self._unpack_free(xv, p)
        sl = np.array(self._slopes(xv, p)).ravel()
        k = 0
        for kind, idx in self._var_index:
            # IPOPT may relax bounds by ~1e-8: clamp to them so segments never overlap
            vals = [float(min(max(xv[i], self.lbw[i]), self.ubw[i])) for i in idx]
            if kind in "SR":
                phases.append({"kind": "stable", "Ta": vals[0], "eta": vals[1],
                               "vexit": vals[2], "slopes": (float(sl[k]), float(sl[k + 1]))})
                k += 2
            else:
                phases.append({"kind": "excursion", "T1": vals[0], "T2": vals[1],
                               "T3": vals[2], "delta": vals[3], "ventry": vals[4],
                               "slopes": (float(sl[k]), float(sl[k + 1]),
                                          float(sl[k + 2]), float(sl[k + 3]))})
                k += 4
        return phases

    def _unpack_free(self, xv, p):
        """Phases of the free transitions, each with its ``pieces``:
        ``(phase, start, end, duration, s0, s1)`` (``None``: the path), the physical end
        speeds turned into the blend's slopes."""
        vals = np.array(self._piece_fun(xv, p)).ravel().reshape(-1, 5)
        phases, row, t = [], 0, float(p[0])

        def radius(tt, a):
            # the program's own radii (polar: signed, a depth past the centre is negative)
            return float(np.ravel(self._kin.radius(np.array([tt]), a))[0])
        for (kind, idx), meta in zip(self._var_index, self._pieces):
            v = [float(min(max(xv[i], self.lbw[i]), self.ubw[i])) for i in idx]
            pieces = []
            for label, a, b, _, _ in meta:
                T, da, db, v0, v1 = (float(c) for c in vals[row])
                row += 1
                T = max(T, 0.0)
                da = None if a is None else da
                db = None if b is None else db
                dr0 = radius(t, db) - radius(t, da)
                dr1 = radius(t + T, db) - radius(t + T, da)
                sl = ((0.0, 0.0) if label == "path" or dr0 == 0.0 or dr1 == 0.0
                      else (v0 * T / dr0, v1 * T / dr1))
                pieces.append((label, da, db, T) + sl)
                t += T
            if kind in "SR":
                Tb, q, Th, Tl, eta, vexit = v if kind == "S" else [0.0, 0.0] + v
                phases.append({"kind": "stable", "Ta": Tb + Th + Tl, "eta": eta, "vexit": vexit,
                               "pieces": pieces})
            else:
                T1, T2, T3a, T3b, m, u, delta, vin = v
                phases.append({"kind": "excursion", "T1": T1, "T2": T2, "T3": T3a + T3b,
                               "delta": delta, "ventry": vin, "pieces": pieces})
        return phases

    def violation(self, t0, E1, E2, depth, xv, vmax=1e6, amax=1e6, radial_speed=0.0):
        """Constraint values minus their bounds (positive: violated), with their tags."""
        p = np.array([t0, E1, E2, depth, vmax, amax, radial_speed], float)
        gv = np.array(self._g_fun(xv, p)).ravel()
        return np.maximum(gv - self.ubg, self.lbg - gv), self.tags


def phases_to_segments(t0: float, depth: float, phases, *, hold: float = 0.0):
    """Segments of a solved phase list, starting at ``t0`` with the reference at ``depth``."""
    segs = []
    t = t0
    if hold > 0:
        segs.append(Segment(t, t + hold, depth, depth, "hold"))
        t += hold
    for ph in phases:
        if "pieces" in ph:
            for label, a, b, T, s0, s1 in ph["pieces"]:
                if T > 1e-9:
                    segs.append(Segment(t, t + T, a, b, label, s0, s1))
                    t += T
            depth = ph["eta"] if ph["kind"] == "stable" else ph["delta"]
            continue
        if ph["kind"] == "stable":
            s0, s1 = ph.get("slopes", (0.0, 0.0))
            segs.append(Segment(t, t + ph["Ta"], depth, ph["eta"], "stable", s0, s1))
            t += ph["Ta"]
            depth = ph["eta"]
        else:
            dur = (ph["T1"], ph["T2"], ph["T3"])
            segs += excursion_segments(t, dur, depth, ph["delta"],
                                       slopes=ph.get("slopes", (0.0, 0.0, 0.0, 0.0)))
            t += sum(dur)
            depth = ph["delta"]
    return segs


class _Programs:
    """Built programs, shared by policies of the same scenario (building costs ~0.1-1 s)."""

    cache: dict = {}

    @classmethod
    def get(cls, scenario, pattern, options):
        key = (scenario, pattern, options.key())
        if key not in cls.cache:
            if len(cls.cache) > 32:
                cls.cache.clear()
            cls.cache[key] = ExcursionProgram(scenario, pattern, options)
        return cls.cache[key]


def diagnose(scenario: Scenario, bm: BoundModel, E1: float, E2: float, start: str,
             vmax=None, amax=None) -> tuple[str, bool]:
    """One line naming the condition that makes the program infeasible, with its numbers.

    Returns ``(message, definite)``: ``definite`` when a lower bound on the time the
    transitions need already exceeds what the bounds allow (no certified plan exists).
    """
    sc = scenario
    R = sc.region.radius
    gap = abs(math.dist(sc.path.center, sc.region.center) - sc.path.radius) - R
    vmax = vmax or sc.limits.speed
    amax = amax or sc.limits.accel

    def t_min(D):
        out = 0.0
        if vmax:
            out = max(out, _SPEED_PEAK * D / vmax)
        if amax:
            out = max(out, math.sqrt(_ACCEL_PEAK * D / amax))
        return out

    if start == "X" and bm.V(E1, E2) >= sc.bounds.V_M:
        return (f"V = {bm.V(E1, E2):.4g} at the exit already exceeds V_M = {sc.bounds.V_M:g}",
                True)
    if start == "S":
        e1, e2 = (float(v) for v in bm.decay(E1, E2, 60.0))
        if bm.V(e1, e2) > sc.bounds.V_T:
            return (f"V_T = {sc.bounds.V_T:g} is not reachable inside F: the bound settles at "
                    f"{bm.V(e1, e2):.4g} (raise V_T)", True)
        E1, E2 = exit_state(sc)
    Tmax = float(bm.max_dwell(E1, E2))
    need = t_min(gap) + t_min(gap + float(bm.reach(*bm.grow(E1, E2, Tmax))))
    reach_end = float(bm.reach(*bm.grow(E1, E2, Tmax)))
    if reach_end > R:
        Tfit = _max_fit(bm, E1, E2, R)
        if need > Tfit:
            return (f"the excursion needs {need:.3g} s to reach the path and return (speed "
                    f"limit {_fmt(vmax)} m/s, accel limit {_fmt(amax)} m/s^2) but the cushion "
                    f"fits inside F (radius {R:g} m) only for {Tfit:.3g} s outside: raise the "
                    f"limits or V_M", True)
    if need > Tmax:
        return (f"the excursion needs {need:.3g} s to reach the path and return (speed limit "
                f"{_fmt(vmax)} m/s, accel limit {_fmt(amax)} m/s^2) but the max dwell is "
                f"{Tmax:.3g} s: raise the limits or V_M", True)
    return (f"no certified plan found from ||e1|| = {E1:.4g}, ||e2|| = {E2:.4g} "
            f"(max dwell {Tmax:.3g} s, transitions need at least {need:.3g} s)", False)


def _fmt(v):
    return "none" if v is None else f"{v:.4g}"


def _max_fit(bm, E1, E2, R):
    lo, hi = 0.0, 60.0
    for _ in range(60):
        mid = 0.5 * (lo + hi)
        lo, hi = (mid, hi) if float(bm.reach(*bm.grow(E1, E2, mid))) <= R else (lo, mid)
    return lo


def _tightened(cert, vmax, amax):
    """Limits shrunk by the excess the certificate found between the program's samples, or
    ``None`` when the certificate failed for another reason."""
    if any(not f.startswith("condition 4") for f in cert.failures):
        return None
    v = vmax if vmax is None or cert.peak_speed <= vmax else vmax * vmax / cert.peak_speed * 0.999
    a = amax if amax is None or cert.peak_accel <= amax else amax * amax / cert.peak_accel * 0.999
    return v, a


@dataclass(frozen=True)
class _Fallback:
    """A solution-like record of a phase planned by the fallback design."""

    phases: list
    share: float = float("nan")
    status: str = "fallback"
    success: bool = True
    iterations: int = 0
    solve_ms: float = 0.0


class NlpPolicy(Policy):
    """The NLP design as an online policy: at each scheduled switch, replan from the measured
    errors over ``design.horizon`` cycles (ending with a stable phase) and apply the first
    phase; every planned horizon passes the certificate. With ``options.remeasure`` a stable
    phase that holds the reference at rest is applied only up to the next checkpoint, where
    the rest of it is planned anew (from rest: the ``"R"`` program).

    Parameters
    ----------
    scenario : Scenario
    options : NlpOptions, optional
    vmax, amax : float, optional
        Limits (default: the scenario's, else none).
    """

    name = "nlp"

    def __init__(self, scenario: Scenario, options: NlpOptions | None = None, *, vmax=None,
                 amax=None):
        super().__init__(scenario)
        self.options = options or NlpOptions()
        step = self.options.remeasure
        if step is not None and step < scenario.simulation.dt:
            raise ValueError(f"remeasure = {step:g} s is shorter than the simulation step "
                             f"dt = {scenario.simulation.dt:g} s")
        self.vmax = vmax if vmax is not None else scenario.limits.speed
        self.amax = amax if amax is not None else scenario.limits.accel
        self.cbm = BoundModel.from_scenario(scenario, method=self.options.method)
        H = scenario.design.horizon
        self.programs = {"S": _Programs.get(scenario, "S" + "XS" * H, self.options),
                         "X": _Programs.get(scenario, "XS" * H, self.options)}
        if self.options.transitions == "free":
            # a stable phase that starts at rest (at t = 0 and at checkpoints) has no brake
            self.programs["R"] = _Programs.get(scenario, "R" + "XS" * H, self.options)
        self.certificates = []
        self.radial_speed = 0.0   # of the reference at the end of the applied phases
        self.fallbacks = []       # (time, why) of the phases planned by the fallback

    def _plan(self, start, t, e1, e2):
        prog = self.programs[start]
        if start == "S" and "R" in self.programs and self.radial_speed == 0.0:
            prog = self.programs["R"]
        hold = 0.0
        E1, E2 = e1, e2
        if start == "S":
            # the reference's distance to the boundary (a depth past the centre: the far side)
            R = self.scenario.region.radius
            room = R - abs(R - self.depth)
            hold = hold_time(self.cbm, e1, e2, room - self.options.margin)
            if not math.isfinite(hold):
                raise PlanningError(f"the state cannot be certified inside F from ||e1|| = "
                                    f"{e1:.4g}, ||e2|| = {e2:.4g} at depth {self.depth:.3g} m")
            if hold > 0:
                if abs(self.radial_speed) > 1e-9:
                    raise PlanningError(f"the state is not certainly inside at the end of the "
                                        f"excursion (t = {t:.3f} s) and the reference is moving",
                                        "solver")
                E1, E2 = (float(v) for v in self.cbm.grow(e1, e2, hold))
        limits = self.scenario.limits.__class__(self.vmax, self.amax)
        failures = []
        # retry policy: the warm start, then a cold start from the paper-like guess, then a
        # perturbed guess; a plan is only taken when it passes the certificate
        attempts = ["warm", "cold", "perturbed"]
        if prog.last_point(t) is not None:
            # the last solution as a plain start point (no multipliers, the cold barrier)
            attempts.insert(1, "last point")
        vm, am = self.vmax, self.amax
        while attempts:
            attempt = attempts.pop(0)
            guess = None
            if attempt == "last point":
                guess = np.clip(prog.last_point(t + hold), prog.lbw, prog.ubw)
            if attempt == "perturbed":
                rng = np.random.default_rng(len(self.schedule))
                base = prog.initial_guess(t + hold, E1, E2, self.depth)
                guess = np.clip(base * rng.uniform(0.8, 1.2, base.size), prog.lbw, prog.ubw)
            sol = prog.solve(t + hold, E1, E2, self.depth, vmax=vm, amax=am,
                             warm=attempt != "cold" and guess is None, guess=guess,
                             radial_speed=self.radial_speed)
            if not sol.success:
                failures.append(f"{attempt}: IPOPT {sol.status}")
                continue
            segs = phases_to_segments(t, self.depth, sol.phases, hold=hold)
            cert = certify(Reference(self.geometry, list(segs)), self.scenario, e1, e2,
                           limits=limits, first_stable_relaxed=self._before_first_exit())
            if cert.passed:
                self.certificates.append(cert)
                return sol, segs, hold
            failures.append(f"{attempt}: certificate: {cert.failures[0]}")
            tighter = _tightened(cert, vm, am)
            if tighter is not None and attempt != "tightened":
                # a peak between the samples: shrink the sampled limits by the excess, retry
                vm, am = tighter
                attempts.insert(0, "tightened")
        fallback = self._fallback(start, t, e1, e2, hold, limits)
        if fallback is not None:
            self.fallbacks.append((t, "; ".join(failures)))
            return fallback
        msg, definite = diagnose(self.scenario, self.cbm, E1, E2, start, self.vmax, self.amax)
        statuses = [f for f in failures if "IPOPT" in f]
        kind = "infeasible" if definite or any("Infeasible" in f for f in statuses) else "solver"
        raise PlanningError(f"{msg} [{'; '.join(dict.fromkeys(failures))}]", kind)

    def _fallback(self, start, t, e1, e2, hold, limits):
        """The paper's design with tight dwell times, taken only if it passes the certificate."""
        sc, bm = self.scenario, self.cbm
        d = sc.design
        E1, E2 = (float(v) for v in bm.grow(e1, e2, hold)) if hold > 0 else (e1, e2)
        if start == "S":
            eta = max(d.exit_depth, 3 * math.sqrt(2 * sc.bounds.V_T) + 2 * self.options.margin)
            for factor in (1.0, 1.5, 2.0, 3.0):
                Ta = max(d.alpha, float(bm.min_dwell(E1, E2))) * factor + 0.05
                s0 = self._slope_from(t + hold, self.depth, eta, Ta)
                ph = {"kind": "stable", "Ta": Ta, "eta": eta, "vexit": 0.0,
                      "pieces": [("stable", self.depth, eta, Ta, s0, 0.0)]}
                segs = phases_to_segments(t, self.depth, [ph], hold=hold)
                cert = certify(Reference(self.geometry, list(segs)), sc, e1, e2, limits=limits,
                               first_stable_relaxed=self._before_first_exit())
                if cert.passed:
                    self.certificates.append(cert)
                    return _Fallback([ph]), segs, hold
            return None
        Tx = float(bm.max_dwell(E1, E2))
        for factor in (0.9, 0.75, 0.6):
            T = Tx * factor
            dur = [p * T for p in d.partition]
            s0 = self._slope_from(t, self.depth, None, dur[0])
            ph = {"kind": "excursion", "T1": dur[0], "T2": dur[1], "T3": dur[2],
                  "delta": d.cushion, "ventry": 0.0,
                  "pieces": [("exit", self.depth, None, dur[0], s0, 0.0),
                             ("path", None, None, dur[1], 0.0, 0.0),
                             ("return", None, d.cushion, dur[2], 0.0, 0.0)]}
            segs = phases_to_segments(t, self.depth, [ph])
            e1x, e2x = (float(v) for v in bm.grow(E1, E2, T))
            tail = max(d.alpha, float(bm.min_dwell(e1x, e2x))) + 0.1
            check = segs + [Segment(t + T, t + T + tail, d.cushion, d.cushion, "hold")]
            cert = certify(Reference(self.geometry, check), sc, e1, e2, limits=limits)
            if cert.passed:
                self.certificates.append(cert)
                return _Fallback([ph]), segs, 0.0
        return None

    def _before_first_exit(self):
        """Still in the first stable phase (its start may exceed V_M)."""
        return not any(r.kind == "excursion" for r in self.schedule)

    def _slope_from(self, t, depth_from, depth_to, T):
        """Start slope that keeps the reference's current radial speed."""
        if self.radial_speed == 0.0:
            return 0.0
        dr = float(self.geometry.radius(np.array([t]), depth_to)[0]
                   - self.geometry.radius(np.array([t]), depth_from)[0])
        return self.radial_speed * T / dr

    def _first_phase(self, t, segs, hold, ph):
        """The segments of the hold and the first planned phase."""
        end = t + hold + (ph["Ta"] if ph["kind"] == "stable" else ph["T1"] + ph["T2"] + ph["T3"])
        return [s for s in segs if s.t1 <= end + 1e-9]

    def _cut_at_checkpoint(self, first):
        """The segments up to the next checkpoint, when the phase holds long enough."""
        step = self.options.remeasure
        if step is None:
            return first
        for i, seg in enumerate(first):
            if seg.phase == "stable" and seg.start == seg.end and seg.duration > step + 0.02:
                self.checkpoint = True
                self.depth, self.radial_speed = seg.start, 0.0
                return first[:i] + [Segment(seg.t0, seg.t0 + step, seg.start, seg.end,
                                            "stable")]
        return first

    def plan_stable(self, t, e1, e2):
        sol, segs, hold = self._plan("S", t, e1, e2)
        ph = sol.phases[0]
        first = self._first_phase(t, segs, hold, ph)
        self.depth = ph["eta"]
        self.radial_speed = ph["vexit"]
        first = self._cut_at_checkpoint(first)
        dur = first[-1].t1 - t
        return first, PhaseRecord("stable", t, dur, e1, e2, float(self.cbm.min_dwell(e1, e2)),
                                  exit_depth=ph["eta"], solve_ms=sol.solve_ms,
                                  iterations=sol.iterations)

    def plan_excursion(self, t, e1, e2):
        sol, segs, _ = self._plan("X", t, e1, e2)
        ph = sol.phases[0]
        first = self._first_phase(t, segs, 0.0, ph)
        Tx = first[-1].t1 - t
        self.depth = ph["delta"]
        self.radial_speed = -ph["ventry"]
        return first, PhaseRecord("excursion", t, Tx, e1, e2, float(self.cbm.max_dwell(e1, e2)),
                                  weights=(ph["T1"] / Tx, ph["T2"] / Tx, ph["T3"] / Tx),
                                  cushion=ph["delta"], solve_ms=sol.solve_ms,
                                  iterations=sol.iterations)


def plan_offline(scenario: Scenario, *, cycles: int | None = None, options=None, vmax=None,
                 amax=None, start: str = "initial"):
    """One program over ``cycles`` excursions, worst-case bounds chained.

    ``start="initial"`` plans from the scenario's initial errors (a first stable phase, then
    ``cycles`` excursions each followed by a stable phase); ``start="exit"`` plans steady cycles
    from the exit state ``Vbar = V_T`` at the exit depth (excursions first).

    Returns ``(reference, solution, certificate, (E1_0, E2_0), hold)``; raises
    :class:`PlanningError` when no certified plan exists.
    """
    if start not in ("initial", "exit"):
        raise ValueError(f"start = {start!r}: allowed: 'initial', 'exit'")
    options = options or NlpOptions()
    N = cycles or scenario.design.cycles
    geo = Geometry.from_scenario(scenario)
    cbm = BoundModel.from_scenario(scenario, method=options.method)
    vmax = vmax if vmax is not None else scenario.limits.speed
    amax = amax if amax is not None else scenario.limits.accel
    if start == "exit":
        depth = scenario.design.exit_depth
        E1, E2 = exit_state(scenario)
        hold, e1, e2 = 0.0, E1, E2
        pattern = "XS" * N
    else:
        depth = scenario.design.cushion
        E1, E2 = initial_errors(scenario, point_at_depth(geo, depth))
        hold = hold_time(cbm, E1, E2, depth - 2 * options.margin)
        if not math.isfinite(hold):
            raise PlanningError(f"the initial state cannot be certified inside F: ||e1(0)|| = "
                                f"{E1:.4g}, ||e2(0)|| = {E2:.4g}, cushion depth {depth:g} m")
        e1, e2 = ((float(v) for v in cbm.grow(E1, E2, hold)) if hold > 0 else (E1, E2))
        # free transitions: the first stable phase starts at rest, no brake
        pattern = ("R" if options.transitions == "free" else "S") + "XS" * N
    prog = _Programs.get(scenario, pattern, options)
    limits = scenario.limits.__class__(vmax, amax)
    failures = []
    base = prog.initial_guess(hold, e1, e2, depth)
    rng = np.random.default_rng(0)
    attempts = [0, 1, 2]     # the paper-like guess, then two perturbed ones
    vm, am, tightened = vmax, amax, False
    while attempts:
        attempt = attempts.pop(0)
        guess = base if attempt == 0 else np.clip(base * rng.uniform(0.8, 1.2, base.size),
                                                  prog.lbw, prog.ubw)
        sol = prog.solve(hold, e1, e2, depth, vmax=vm, amax=am, guess=guess)
        if not sol.success:
            failures.append(f"IPOPT {sol.status}")
            continue
        ref = Reference(geo, phases_to_segments(0.0, depth, sol.phases, hold=hold))
        cert = certify(ref, scenario, E1, E2, limits=limits,
                       first_stable_relaxed=start == "initial")
        if cert.passed:
            return ref, sol, cert, (E1, E2), hold
        failures.append(f"certificate: {cert.failures[0]}")
        tighter = _tightened(cert, vm, am)
        if tighter is not None and not tightened:
            # a peak between the samples: shrink the sampled limits by the excess, retry
            vm, am, tightened = tighter[0], tighter[1], True
            attempts.insert(0, attempt)
    msg, definite = diagnose(scenario, cbm, e1, e2, pattern[0].replace("R", "S"), vmax, amax)
    kind = "infeasible" if definite or any("Infeasible" in f for f in failures) else "solver"
    raise PlanningError(f"{msg} [{'; '.join(dict.fromkeys(failures))}]", kind)
