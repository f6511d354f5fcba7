"""The ``"optimal"`` family: the transitions optimised directly as trajectories in the plane.

The other families place the transitions along the inward normal at the boundary point closest
to the path (depths and radial speeds), which ties them to a disk and a circle about its
centre. Here the exit, the return and the motion inside ``F`` during the stable phase are
trajectories of the reference's position, by direct multiple shooting: per transition ``N``
pieces of equal duration ``T / N`` with the position, velocity and acceleration at the knots
as variables and a constant jerk per piece (the change of the acceleration over it) as the
control. The reference is C2: its acceleration is continuous and piecewise linear, so its
largest norm over a piece is at a knot. Every constraint is written with the region's own
signed distance (CasADi versions of :mod:`planner.regions`) and the bound model's own growth
and decay (:mod:`planner.bounds`):

- speed at the knots and mid-pieces, acceleration at the knots (exact there);
- a stable phase (brake to rest, hold, launch) certainly inside ``F`` at every knot and
  mid-piece, the bound decaying; ``Vbar <= V_T`` at its end, the exit point
  ``Builder.EXIT_MARGIN`` deeper than the reach (condition 2);
- an excursion: the exit ends on the path at a free time (position, velocity and acceleration
  of ``g`` there), the path is followed for a free time, the return starts from it; on the path
  the reach stays off ``F`` (condition 5); it ends certainly inside the region it returns to
  (condition 3) with ``Vbar <= V_M`` (condition 1); where the state may be on the boundary it
  crosses it once (condition 6, with the program's model of the boundary normals within the
  reach);
- the objective: the share of time on the path over the horizon.

So the program chooses when to leave (the stable phase's hold), where the exit meets the path
and where the return leaves it, the exit and re-entry points, and with several regions the one
to return to (one program per candidate: :func:`program`). A stable phase that starts at rest
(``"R"``) has no brake. The path enters through its own symbolic state when it has one (a
circle), otherwise through a cubic B-spline table of its state and of its distance to ``F``.
"""

from __future__ import annotations

import math
import time
from collections import OrderedDict
from dataclasses import dataclass

import casadi as ca
import numpy as np

from ..kinematics import curve_state, jerk_piece, quintic_coefficients
from ..paths import CirclePath
from ..problem import as_problem
from ..motion import MovingRegion
from ..regions import Disk
from .options import NlpOptions
from .program import Builder, ProgramSolution, WarmStart, tracked_time
from .recorder import recorded
from .unpack import Piece, PlannedExcursion, PlannedStable

__all__ = ["PlaneStart", "PlaneProgram", "program", "PIECES", "quintic_guess"]

PIECES = {"exit": 8, "return": 8, "brake": 6, "launch": 6}
"""Pieces per transition."""

_ACCEL_SCALE = 10.0
"""The knots' accelerations are variables in units of this (m/s^2): all variables near 1."""

_REGULARISE = 1e-10
"""Weight of the integrated squared jerk in the objective (a tie-break where no limit binds)."""

_TIE_BREAK = 1e-3
"""Weight of the stable phases' braking and launching time in the objective (per second)."""

WARM_ITERATIONS = 150
"""IPOPT's iteration limit of a warm solve (from a solution and its multipliers) in a moving
region; the ladder's next rung follows."""

PLANE_MU_INIT = 1e-3
"""IPOPT's initial barrier parameter of a cold solve here (IPOPT's default: 0.1)."""

BRAKE_MARGIN = 2e-2
"""Extra depth margin of a brake's samples (m)."""

_GATE = 40.0
"""Relief of the crossing condition per metre that a sample lies beyond the band (m/s/m)."""


@dataclass(frozen=True)
class PlaneStart:
    """The reference's state where a program starts: position, velocity, acceleration.

    Examples
    --------
    >>> PlaneStart.rest((1.0, 2.0)).at_rest
    True
    """

    p: tuple
    v: tuple = (0.0, 0.0)
    a: tuple = (0.0, 0.0)
    rides: bool = False
    """At rest in a moving region's frame (its velocity and acceleration the region's)."""

    @classmethod
    def rest(cls, p) -> "PlaneStart":
        return cls(tuple(float(x) for x in p))

    @property
    def at_rest(self) -> bool:
        return not any(self.v) and not any(self.a)

    def vector(self) -> np.ndarray:
        return np.array([*self.p, *self.v, *self.a], float)


# -- the geometry, symbolically --------------------------------------------------------------
class _PathModel:
    """The path's state ``(g, g', g'')`` and the signed distance ``sd_F(g(t))`` for the program:
    exact for a circle (and a disk region), from a cubic B-spline table otherwise."""

    STEP = 4e-3
    """Table step (s)."""

    def __init__(self, geometry, horizon: float = 0.0):
        self.geo = geometry
        path, region = geometry.path, geometry.region
        self.exact = isinstance(path, CirclePath)
        # a moving region whose translation has a closed form (a circle, a constant velocity):
        # the symbolic path in its symbolic frame
        closed_form = geometry.moving and all(m.motion.kind in ("circle", "linear")
                                              for m in geometry.members)
        self.exact_sd = self.exact and (isinstance(region, Disk) or closed_form)
        if self.exact and self.exact_sd:
            return
        if geometry.moving:
            # sd(g(t), t) repeats with neither the path nor the motion alone: one table over
            # the plans' horizon
            self.period = None
            lo, hi = -1.0, float(horizon) + 1.0
        elif path.closed:
            self.period = float(path.period)
            lo, hi = -0.125 * self.period, 1.125 * self.period
        else:
            self.period = None
            lo, hi = -1.0, float(path.duration) + 1.0
        self.lo, self.hi = lo, hi
        n = int(math.ceil((hi - lo) / self.STEP)) + 1
        t = np.linspace(lo, hi, n)
        g, gd, gdd = path.state(t)
        sd = np.asarray(geometry.signed_distance(g, t), float)
        data = np.column_stack([g, gd, gdd, sd])        # (n, 7)
        self.table = ca.interpolant("path_table", "bspline", [t], data.ravel(order="C"))

    def _local(self, t):
        if self.period is not None:
            return t - self.period * ca.floor(t / self.period)
        return ca.fmin(ca.fmax(t, self.lo), self.hi)

    def state(self, t):
        """``vertcat(g, g', g'')`` at a symbolic time."""
        if self.exact:
            return ca.vertcat(*self.geo.path.state(t))
        return self.table(self._local(t))[:6]

    def sd(self, t):
        """``sd_F(g(t))``."""
        if self.exact_sd:
            return self.geo.signed_distance(ca.vertcat(*self.geo.path.state(t))[:2], t)
        return self.table(self._local(t))[6]


class _MemberModel:
    """A member of ``F`` for the program: its signed distance and its outward normal (the
    gradient), and a model of the range of the boundary's normal speeds within a reach
    (:func:`planner.geometry.normal_speed_range`, which the certificate evaluates exactly)."""

    SMOOTH = 1e-2
    """A disk's distance from its centre is ``sqrt(|p - c|^2 + SMOOTH^2)`` (m): smooth
    through the centre, and never below the exact one (conservative inside)."""

    def __init__(self, member):
        self.member = member
        x = ca.SX.sym("x", 2)
        if isinstance(member, Disk):
            sd = ca.sqrt(ca.sumsqr(x - ca.DM(list(member.center))) + self.SMOOTH ** 2) \
                - member.radius
        else:
            sd = member.signed_distance(x)
        self.fun = ca.Function("member_sd", [x], [sd, ca.jacobian(sd, x).T])
        self.kappa = float(getattr(member, "curvature_bound", math.inf))
        self.edges = member.edges() if hasattr(member, "edges") else None

    def sd(self, p, t=None):
        return self.fun(p)[0]

    def inside(self, p, D, t=None):
        """Constraint expressions, all ``<= 0`` exactly when ``sd(p) <= -D``.

        A rounded polygon ``P_in (+) disk(rho)``: ``sd = sd(P_in) - rho``, so ``sd <= -D`` is
        each edge's offset ``h_i(p) <= rho - D`` together with ``dist(p, P_in)^2 <=
        relu(rho - D)^2`` (the one implies the other on each side of ``D = rho``): smooth,
        where the signed distance has kinks along the medial axis. Otherwise ``sd(p) + D``.
        """
        if self.edges is None:
            return [self.fun(p)[0] + D]
        m = self.member
        rho = m.corner_radius
        h = [ca.dot(ca.DM(a), p) - bi for a, bi in zip(m._A, m._bin)]
        dists = []
        for W, T, L in zip(m._W, m._T, m._Lin):
            w = p - ca.DM(W)
            tau = ca.fmin(ca.fmax(ca.dot(ca.DM(T), w), 0.0), float(L))
            dists.append(ca.sumsqr(w - tau * ca.DM(T)))
        hmax, d2 = h[0], dists[0]
        for hi, di in zip(h[1:], dists[1:]):
            hmax, d2 = ca.fmax(hmax, hi), ca.fmin(d2, di)
        d2 = ca.if_else(hmax <= 0, 0.0, d2)
        slack = ca.fmax(rho - D, 0.0)
        return [hi - (rho - D) for hi in h] + [d2 - slack * slack]

    def normal_speeds(self, p, v, reach, t=None):
        """``(lo, hi)``: models of the least and largest ``nu(b) . v`` over the boundary
        points ``b`` within ``reach`` of ``p``.

        A smooth boundary: the normal at the closest point, turned by at most ``alpha``,
        ``sin(alpha) = min(1, reach kappa)`` (``kappa`` the curvature bound; exact for a disk's
        arc as ``reach -> 0``). A rounded polygon: each edge's normal, counted only when the edge
        is within the reach (a smooth gate), and the corners' normals towards ``p``.
        """
        if self.edges is None:
            sd, n = self.fun(p)
            n = n / ca.sqrt(ca.sumsqr(n) + 1e-12)
            vn = ca.dot(n, v)
            # smooth and conservative: |v_t| and |v_n| with a 1 cm/s floor, and
            # min(vn, vn c) >= vn c - |vn| (1 - c), max(vn, vn c) <= vn c + |vn| (1 - c)
            vt = ca.sqrt(ca.fmax(ca.sumsqr(v) - vn * vn, 0.0) + 1e-4)
            s_a = ca.fmin(1.0, reach * self.kappa)
            c_a = ca.sqrt(ca.fmax(1.0 - s_a * s_a, 0.0) + 1e-12)
            spread = ca.sqrt(vn * vn + 1e-4) * (1.0 - c_a) + vt * s_a
            return vn * c_a - spread, vn * c_a + spread
        S, T, L, A = self.edges
        rho = float(self.member.corner_radius)
        lows, highs = [], []
        relu = lambda x: 0.5 * (x + ca.sqrt(x * x + 1e-8))  # noqa: E731
        for s0, d, length, a in zip(S, T, L, A):
            w = p - ca.DM(s0)
            tau = ca.fmin(ca.fmax(ca.dot(ca.DM(d), w), 0.0), float(length))
            dist = ca.sqrt(ca.sumsqr(w - tau * ca.DM(d)) + 1e-12)
            nv = ca.dot(ca.DM(a), v)
            far = _GATE * 10.0 * relu(dist - reach)
            lows.append(nv + far)
            highs.append(nv - far)
        if rho > 0:
            W = S - rho * A        # the arc centres
            for c in W:
                w = p - ca.DM(c)
                r = ca.sqrt(ca.sumsqr(w) + 1e-12)
                nv = ca.dot(w / r, v)
                far = _GATE * 10.0 * relu(ca.fabs(r - rho) - reach)
                lows.append(nv + far)
                highs.append(nv - far)
        k = 200.0
        return (-ca.logsumexp(-k * ca.vertcat(*lows)) / k,
                ca.logsumexp(k * ca.vertcat(*highs)) / k)


class _MovingMemberModel(_MemberModel):
    """A member that moves (:class:`planner.motion.MovingRegion`): the static model of its
    region at the body-frame point ``q = o + R(-theta)(p - o - c)`` of each sample's time. The
    normal speeds are relative to the boundary's (:func:`planner.geometry.normal_speed_range`):
    the body-frame velocity's, widened by ``|spin| reach``."""

    def __init__(self, member: MovingRegion):
        super().__init__(member.region)
        self.moving = member

    def sd(self, p, t=None):
        return super().sd(self.moving.to_body(p, t))

    def inside(self, p, D, t=None):
        return super().inside(self.moving.to_body(p, t), D)

    def normal_speeds(self, p, v, reach, t=None):
        q, qd, _ = self.moving.state_to_body(p, v, ca.DM.zeros(2), t)
        lo, hi = super().normal_speeds(q, qd, reach)
        w = abs(self.moving.motion.spin) * reach
        return lo - w, hi + w

    def riding(self, q, t):
        """World position, velocity and acceleration of the body point ``q`` at ``t``."""
        zero = ca.DM.zeros(2)
        return self.moving.state_to_world(q, zero, zero, t)


_PATH_MODELS: OrderedDict = OrderedDict()


def _path_model(pb) -> _PathModel:
    """The path model of a problem, built once (its table is the costly part)."""
    if pb not in _PATH_MODELS:
        _PATH_MODELS[pb] = _PathModel(pb.geometry, horizon=_horizon(pb))
        while len(_PATH_MODELS) > 8:
            _PATH_MODELS.popitem(last=False)
    return _PATH_MODELS[pb]


def _horizon(pb) -> float:
    """The times a moving region's program plans over: the mission and a minute more (s)."""
    return max(float(pb.scenario.simulation.duration), 120.0) + 60.0


def _member_model(member):
    return _MovingMemberModel(member) if isinstance(member, MovingRegion) else \
        _MemberModel(member)


def quintic_guess(z0, z1, T, n):
    """Knot states ``(n + 1, 6)`` and jerks ``(n, 2)`` of the quintic from the state ``z0`` to
    ``z1`` (position, velocity, acceleration) over ``T``: the initial guess of a transition.

    Examples
    --------
    >>> Z, U = quintic_guess(np.zeros(6), np.array([1.0, 0, 0, 0, 0, 0]), 1.0, 4)
    >>> (Z[-1].round(12) + 0.0).tolist(), float(Z[2, 0].round(12))
    ([1.0, 0.0, 0.0, 0.0, 0.0, 0.0], 0.5)
    """
    c = quintic_coefficients(z0, z1, T)
    tau = np.linspace(0.0, T, n + 1)[:, None]
    pos, vel, acc = curve_state(list(c), tau)
    mid = (tau[:-1] + tau[1:]) / 2
    jerk = 6 * c[3] + 24 * c[4] * mid + 60 * c[5] * mid ** 2
    return np.hstack([pos, vel, acc]), jerk


# -- the program -----------------------------------------------------------------------------
class PlaneProgram:
    """One program of the ``"optimal"`` family over a pattern of phases.

    Parameters
    ----------
    problem : Problem
    pattern : str
        ``"X"`` excursions, ``"S"`` stable phases entered moving, ``"R"`` a stable phase that
        starts at rest (the first letter only).
    options : NlpOptions
    members : tuple of int
        Per phase, the region of ``F`` it is in (a stable phase) or returns to (an excursion).
    start_member : int
        The region the reference starts in.

    The parameters of each solve are the start time, the bound state ``(E1, E2)``, the
    reference's state (:class:`PlaneStart`) and the limits.

    Examples
    --------
    >>> prog = program("paper-simulation", "XS", NlpOptions(transitions="optimal"))
    >>> start = PlaneStart((0.976, 0.0), (0.5, 0.0))
    >>> sol = prog.solve(0.0, 0.0, 0.0139, start, vmax=5.54, amax=37.6)
    >>> sol.success, [type(ph).__name__ for ph in sol.phases], round(sol.share, 2)
    (True, ['PlannedExcursion', 'PlannedStable'], 0.45)
    """

    def __init__(self, problem, pattern: str, options: NlpOptions, members=None,
                 start_member: int = 0):
        if not pattern or set(pattern) - {"S", "R", "X"} or "R" in pattern[1:]:
            raise ValueError(f"pattern = {pattern!r}: letters S and X, and R first only")
        self.problem = pb = as_problem(problem)
        self.pattern, self.options = pattern, options
        n_members = len(pb.geometry.members)
        self.members = tuple(members) if members is not None else (0,) * len(pattern)
        if len(self.members) != len(pattern) or any(not 0 <= m < n_members
                                                    for m in self.members):
            raise ValueError(f"members = {members!r}: one index below {n_members} per phase")
        self.start_member = int(start_member)
        self.bm = pb.bound_model(options.method)
        self.moving = pb.geometry.moving     # "R": at rest in the moving region's frame
        self.path = _path_model(pb)
        self.models = [_member_model(m) for m in pb.geometry.members]
        self._build()

    # -- variables and constraints -----------------------------------------------------------
    def _var(self, name, lo, hi, n=1):
        v = ca.SX.sym(name, n)
        self.w.append(v)
        self.lbw += [lo] * n
        self.ubw += [hi] * n
        self.names += [name] * n
        return v

    def _con(self, expr, lo, hi, tag):
        expr = ca.vec(expr)
        self.g.append(expr)
        self.lbg += [lo] * expr.shape[0]
        self.ubg += [hi] * expr.shape[0]
        self.tags += [tag] * expr.shape[0]

    def _block(self, name, z0, N, Tlo, end=None):
        """A transition of ``N`` pieces from the state ``z0``; ``end(T)`` the state it must
        end at (``None``: free). The knots' positions, velocities and accelerations are the
        variables (the accelerations scaled by :data:`_ACCEL_SCALE`); each piece's jerk is the
        change of the acceleration over it. Returns its duration, piece duration, knot states,
        the coefficients of its pieces and samples ``(tau, p, v)`` at the knots and
        mid-pieces."""
        T = self._var(f"T {name}", Tlo, 60.0)
        h = T / N
        Z, coeffs, mids, quarters = [z0], [], [], []
        for k in range(N):
            z = Z[-1]
            if k == N - 1 and end is not None:
                znew = end(T)
            else:
                knot = self._var(f"knot {name}", -1e4, 1e4, 6)
                znew = ca.vertcat(knot[0:4], _ACCEL_SCALE * knot[4:6])
            jerk = (znew[4:6] - z[4:6]) / h
            co, (pe, ve, _) = jerk_piece(z[0:2], z[2:4], z[4:6], jerk, h)
            self._con(znew[0:4] - ca.vertcat(pe, ve), 0.0, 0.0, f"continuity {name}")
            self._jerk2 = self._jerk2 + ca.sumsqr(jerk) * h
            mp, mv, _ = curve_state(co, 0.5 * h)
            mids.append(((k + 0.5) * h, mp, mv))
            quarters += [curve_state(co, f * h)[1] for f in (0.25, 0.75)]
            Z.append(znew)
            coeffs.append(co)
        # limits: speed at the knots and the quarters of the pieces, acceleration at the knots
        # (its norm is convex over a piece, where it is linear)
        back2 = (1.0 - self.options.backoff) ** 2
        vmax, amax = self.params[9], self.params[10]
        last = N + 1 if end is None else N
        for z in Z[1:last]:
            self._con(ca.sumsqr(z[2:4]) / vmax ** 2, -ca.inf, back2, f"speed {name}")
            self._con(ca.sumsqr(z[4:6]) / amax ** 2, -ca.inf, back2, f"accel {name}")
        for mv in [mv for _, _, mv in mids] + quarters:
            self._con(ca.sumsqr(mv) / vmax ** 2, -ca.inf, back2, f"speed {name}")
        knots = [(k * h, Z[k][0:2], Z[k][2:4]) for k in range(N + 1)]
        return T, h, Z, coeffs, knots + mids

    def _inside(self, member, samples, e1, e2, offset, tag, extra=0.0, t0=0.0, h=None):
        """Condition 2 at samples ``(tau, p, v)``: certainly inside, the bound decaying, by
        the depth margin (and ``extra``); ``t0 + offset + tau`` is a sample's time.

        In a moving region, with the samples (knots and mid-pieces, ``h / 2`` apart) covering
        the transition: every time is within ``h / 4`` of a sample, where the depth is at most
        ``|q'| h / 4`` less (``q'`` the body-frame velocity) and the reach at most its value
        ``h / 4`` earlier (it decays). So the sample is held that much deeper: between samples
        the reference moves relative to the boundary, and the brake rides the reach (a plan on
        carrier failed its certificate by 3 cm between samples 60 ms apart without it)."""
        bm, opt = self.bm, self.options
        for tau, p, v in samples:
            ts = t0 + offset + tau
            if self.moving and h is not None:
                _, qd, _ = self.models[member].moving.state_to_body(p, v, ca.DM.zeros(2), ts)
                E1s, E2s = bm.decay(e1, e2, offset + ca.fmax(tau - 0.25 * h, 0.0))
                D = (bm.reach(E1s, E2s) + opt.margin + extra
                     + 0.25 * h * ca.sqrt(ca.sumsqr(qd) + 1e-6))
            else:
                E1s, E2s = bm.decay(e1, e2, offset + tau)
                D = bm.reach(E1s, E2s) + opt.margin + extra
            for expr in self.models[member].inside(p, D, ts):
                self._con(expr, -ca.inf, 0.0, f"inside {tag}")

    def _crossing(self, member, samples, e1, e2, offset, outward, tag, t0=0.0):
        """Condition 6 at samples ``(tau, p, v)`` of a transition: where the state may be on
        the boundary (``|sd| <= reach``), it crosses it the planned way
        (:func:`planner.certificate.crossing_rates`), relieved beyond the band."""
        bm = self.bm
        if bm.observer == "high-gain":
            k2, sign = bm.k2 + bm.dbar ** 2 / bm.eps, 0.0
        else:
            k2, sign = bm.k2, math.sqrt(2.0)
        kE1 = k2 - bm.k1 if k2 >= bm.k1 else bm.k1 + k2
        relu = lambda x: 0.5 * (x + ca.sqrt(x * x + 1e-6))  # noqa: E731
        model = self.models[member]
        for tau, p, v in samples:
            E1s, E2s = bm.grow(e1, e2, offset + tau)
            reach = bm.reach(E1s, E2s)
            ts = t0 + offset + tau
            sd = model.sd(p, ts)
            lo, hi = model.normal_speeds(p, v, reach, ts)
            if outward:
                rate = lo - bm.c * E2s - bm.k1 * E1s - bm.dbar
            else:       # beyond the band's outer edge the gate outweighs k2 (sd - reach)
                rate = -(hi + bm.c * E2s + k2 * sd + kE1 * E1s + bm.dbar * (1.0 + sign))
            # how far beyond the band, smooth: (sd^2 - reach^2) / (2 reach) ~ |sd| - reach
            gap = (sd * sd - reach * reach) / (2.0 * reach + 1e-9)
            self._con(rate + _GATE * relu(gap), 0.02, ca.inf, f"single crossing {tag}")

    def _lift(self, k, t, e1, e2):
        tv = self._var(f"t{k + 1}", -ca.inf, ca.inf)
        e1v = self._var(f"E1_{k + 1}", -ca.inf, ca.inf)
        e2v = self._var(f"E2_{k + 1}", -ca.inf, ca.inf)
        self._con(ca.vertcat(tv - t, e1v - e1, e2v - e2), 0.0, 0.0, f"lift {k}")
        n = len(self.names)
        self.lifted.append((n - 3, n - 2, n - 1))
        return tv, e1v, e2v

    def _excursion(self, k, state, m_out, m_back):
        t, e1, e2, z = state
        bm, opt, pb = self.bm, self.options, self.problem
        tag = f"X{k}"
        path = self.path
        T1, h1, Z1, C1, S1 = self._block(f"{tag} exit", z, PIECES["exit"], opt.min_partition,
                                         end=lambda T: path.state(t + T))
        T2 = self._var(f"T2 {tag}", 0.0, 60.0)
        tl = t + T1 + T2
        T3, h3, Z3, C3, S3 = self._block(f"{tag} return", path.state(tl), PIECES["return"],
                                         opt.min_partition)
        Tx = T1 + T2 + T3
        # condition 5: on the path the reach stays off F
        # (the distance is constant along a circle about a still disk's centre: its ends)
        for r in np.linspace(0.0, 1.0, 2 if path.exact_sd and not self.moving else 9):
            E1p, E2p = bm.grow(e1, e2, T1 + r * T2)
            self._con(path.sd(t + T1 + r * T2) - bm.reach(E1p, E2p), opt.margin, ca.inf,
                      f"outside {tag}")
        # condition 6 in both transitions
        self._crossing(m_out, S1, e1, e2, 0.0, True, f"{tag} exit", t)
        self._crossing(m_back, S3, e1, e2, T1 + T2, False, f"{tag} return", t)
        # conditions 1 and 3 at its end
        e1n, e2n = bm.grow(e1, e2, Tx)
        self._con(bm.V(e1n, e2n) / pb.V_M, -ca.inf, 1.0 - opt.v_margin, f"V_M {tag}")
        for expr in self.models[m_back].inside(Z3[-1][0:2], bm.reach(e1n, e2n) + opt.margin,
                                               t + Tx):
            self._con(expr, -ca.inf, 0.0, f"cushion {tag}")
        self.on_path = self.on_path + self._objective_time(e1, e2, T1, T2)
        self.total = self.total + Tx
        pieces = ([("exit", h1, co, m_out) for co in C1] + [("path", T2, None, m_back)]
                  + [("return", h3, co, m_back) for co in C3])
        self.phases.append(("excursion", [T1, T2, T3], pieces))
        t, e1, e2 = self._lift(k, t + Tx, e1n, e2n)
        return t, e1, e2, Z3[-1]

    def _objective_time(self, e1, e2, T1, T2):
        """What an excursion adds to the objective: its time on the path, or with
        ``design.objective = "tracked"`` its tracked time by the error model
        (:func:`planner.nlp.program.tracked_time`; parameters ``rate``, ``exit_error``,
        ``exit_fraction``)."""
        d = self.problem.design
        if d.objective != "tracked":
            return T2
        return tracked_time(self.bm, d.tolerance, e1, e2, T1, T2, *self.params[-3:])

    def _stable(self, k, kind, state, m):
        t, e1, e2, z = state
        bm, opt, pb = self.bm, self.options, self.problem
        tag = f"S{k}"
        zero = ca.DM.zeros(4)
        pieces = []
        # at rest at q: in the world, or in a moving region's frame (q its body point), riding
        rest = ((lambda tr: ca.vertcat(*self.models[m].riding(q, tr))) if self.moving
                else (lambda tr: ca.vertcat(q, zero)))
        if kind == "R":
            Tb, q, brake = 0.0, z[0:2], []
            if self.moving:     # riding from the start: its body point
                q = self.models[m].moving.to_body(z[0:2], t)
        else:
            q = self._var(f"rest {tag}", -1e4, 1e4, 2)
            Tb, hb, _, Cb, brake = self._block(f"{tag} brake", z, PIECES["brake"], 0.02,
                                               end=lambda T: rest(t + T))
            pieces += [("stable", hb, co, m) for co in Cb]
        Th = self._var(f"hold {tag}", 0.0, 60.0)
        pieces.append(("stable", Th, (q, zero[:2], zero[:2], zero[:2]), m))
        if self.moving:     # the riding point within the limits (at the hold's ends, middle)
            back2 = (1.0 - opt.backoff) ** 2
            for f in (0.0, 0.5, 1.0):
                zr = rest(t + Tb + f * Th)
                self._con(ca.sumsqr(zr[2:4]) / self.params[9] ** 2, -ca.inf, back2,
                          f"speed {tag} hold")
                self._con(ca.sumsqr(zr[4:6]) / self.params[10] ** 2, -ca.inf, back2,
                          f"accel {tag} hold")
        Tl, hl, Zl, Cl, launch = self._block(f"{tag} launch", rest(t + Tb + Th),
                                             PIECES["launch"], 0.02)
        pieces += [("stable", hl, co, m) for co in Cl]
        Ta = Tb + Th + Tl
        self._con(Ta, pb.design.alpha, ca.inf, f"alpha {tag}")
        # the stable phase's length is set by V_T; of it, brake and launch as short as they
        # can be, the rest a hold at rest (where checkpoints can cut it)
        self._moving = self._moving + Tb + Tl
        # the brake (after its first knot, the cushion) keeps BRAKE_MARGIN off the reach:
        # its shape is otherwise free, and a brake riding the reach between the samples would
        # leave the certificate's finer grid
        self._inside(m, brake[1:], e1, e2, 0.0, tag, BRAKE_MARGIN, t,
                     None if kind == "R" else hb)
        self._inside(m, launch, e1, e2, Tb + Th, tag, t0=t, h=hl)
        e1n, e2n = bm.decay(e1, e2, Ta)
        self._con(bm.V(e1n, e2n) / pb.V_T, -ca.inf, 1.0 - opt.v_margin, f"V_T {tag}")
        for expr in self.models[m].inside(Zl[-1][0:2], bm.reach(e1n, e2n)
                                          + Builder.EXIT_MARGIN, t + Ta):
            self._con(expr, -ca.inf, 0.0, f"exit room {tag}")
        self.total = self.total + Ta
        self.phases.append(("stable", [Ta], pieces))
        t, e1, e2 = self._lift(k, t + Ta, e1n, e2n)
        return t, e1, e2, Zl[-1]

    def _build(self):
        self.w, self.lbw, self.ubw, self.names = [], [], [], []
        self.g, self.lbg, self.ubg, self.tags = [], [], [], []
        self.lifted, self.phases = [], []
        self.on_path, self.total, self._jerk2, self._moving = 0, 0, 0, 0
        names = ("t0", "E1", "E2", "px", "py", "vx", "vy", "ax", "ay", "vmax", "amax", "rate",
                 "exit_error", "exit_fraction")
        self.params = [ca.SX.sym(n) for n in names]
        t0, E1, E2 = self.params[:3]
        state = (t0, E1, E2, ca.vertcat(*self.params[3:9]))
        where = self.start_member
        self.slices = []    # per phase: its variables and its constraints, as index ranges
        for k, (kind, m) in enumerate(zip(self.pattern, self.members)):
            w0, g0 = len(self.names), len(self.lbg)
            if kind == "X":
                state = self._excursion(k, state, where, m)
            else:
                state = self._stable(k, kind, state, m)
            self.slices.append((slice(w0, len(self.names)), slice(g0, len(self.lbg))))
            where = m
        P = self._var("on_path_total", 0.0, ca.inf)
        D = self._var("duration_total", 1e-3, ca.inf)
        self._con(ca.vertcat(P - self.on_path, D - self.total), 0.0, 0.0, "sums")
        W, G, p = ca.vertcat(*self.w), ca.vertcat(*self.g), ca.vertcat(*self.params)
        f = -P / D + _REGULARISE * self._jerk2 + _TIE_BREAK * self._moving
        opts = {"ipopt.print_level": 0, "print_time": False, "ipopt.sb": "yes",
                "ipopt.tol": 1e-8, "ipopt.max_iter": 1000, "ipopt.mu_strategy": "monotone"}
        opts.update(self.options.solver_options)
        nlp = {"x": W, "p": p, "f": f, "g": G}
        # cold solves (from a guess) start with a small barrier parameter: from IPOPT's 0.1,
        # starts 1e-9 apart ended differently (Restoration_Failed, or another local optimum;
        # tests/test_knife_edges.py)
        cold = {"ipopt.mu_init": PLANE_MU_INIT}
        if self.moving:
            # in a moving region the monotone update took 895 iterations on a relaxed SXS
            # solve that the adaptive one capped at the same barrier took in tens (a 30 s
            # mission: 23.7 s of solving against 7.4 s)
            cold.update({"ipopt.mu_strategy": "adaptive", "ipopt.mu_max": PLANE_MU_INIT})
        cold.update(self.options.solver_options)
        self._solver = ca.nlpsol("plane_program", "ipopt", nlp, {**opts, **cold})
        # warm solves start at the last optimum: the adaptive barrier update stays there
        warm = {"ipopt.warm_start_init_point": "yes", "ipopt.mu_strategy": "adaptive",
                "ipopt.warm_start_bound_push": 1e-6, "ipopt.warm_start_mult_bound_push": 1e-6}
        warm.update(self.options.solver_options)
        self._warm_solver = ca.nlpsol("plane_program_warm", "ipopt", nlp, {**opts, **warm})
        self._capped = None
        if self.moving:     # a warm start that does not converge soon is not one: the ladder
            # goes on to its next rung (built on first use)
            capped = {**opts, **warm, "ipopt.max_iter": WARM_ITERATIONS,
                      **self.options.solver_options}
            self._capped = lambda: ca.nlpsol("plane_program_capped", "ipopt", nlp, capped)
        self._iP, self._iD = len(self.names) - 2, len(self.names) - 1
        outs, layout = [], []
        for kind, summary, pieces in self.phases:
            outs += summary
            layout.append((kind, len(summary), [(lab, m, co is None) for lab, _, co, m in pieces]))
            for _, T, co, _ in pieces:
                outs.append(T)
                outs += [c for pair in (co or ()) for c in (pair[0], pair[1])] or [0.0] * 8
        self._solution_fun = ca.Function("solution", [W, p], [ca.vertcat(*outs)])
        self._layout = layout
        self._g_fun = ca.Function("g", [W, p], [G])
        self.lbw, self.ubw = np.array(self.lbw, float), np.array(self.ubw, float)
        self.lbg, self.ubg = np.array(self.lbg, float), np.array(self.ubg, float)
        self._crossing_rows = np.array([t.startswith("single crossing") for t in self.tags])
        self.n_var = W.shape[0]
        self._index()

    def _index(self):
        """Where the planar quantities sit in the variables (the warm start's transform)."""
        names = self.names
        self._points, self._vectors, self._times = [], [], [i for i, _, _ in self.lifted]
        i = 0
        while i < len(names):
            n = names[i]
            if n.startswith("knot"):
                self._points.append(i)
                self._vectors += [i + 2, i + 4]
                i += 6
            elif n.startswith("rest"):
                self._points.append(i)
                i += 2
            else:
                i += 1

    # -- solving ---------------------------------------------------------------------------
    def parameters(self, t0, E1, E2, start: PlaneStart, vmax=None, amax=None, rate=None):
        lim = self.problem.limits
        vmax = vmax if vmax is not None else (lim.speed if lim.speed is not None else 1e3)
        amax = amax if amax is not None else (lim.accel if lim.accel is not None else 1e4)
        model = (self.bm.dbar, 1e6, 0.0) if rate is None else rate
        return np.concatenate([[t0, E1, E2], start.vector(), [vmax, amax, *model]])

    def _frame(self, t, member=None):
        """Origin and angle of a member's boundary frame at the path point ``g(t)``."""
        member = self.start_member if member is None else member
        fr = self.problem.geometry.frame(np.array([t]), member=member)
        n = fr.normal[0]
        return fr.point[0], math.atan2(n[1], n[0])

    def shifted(self, warm: WarmStart, t0: float) -> np.ndarray:
        """The warm start's solution moved to start at ``t0``: its times shifted, and each
        phase's points and vectors carried by the rigid motion between the boundary frames at
        that phase's old and new start times (the symmetry of a circle about a disk's centre,
        an approximation elsewhere)."""
        x = warm.x.copy()
        dt = t0 - warm.t0
        starts = [warm.t0] + [warm.x[i] for i, _, _ in self.lifted[:-1]]
        P = np.array(self._points, int)
        V = np.array(self._vectors, int)
        for (ws, _), t_old, kind, m, prev in zip(self.slices, starts, self.pattern,
                                                 self.members,
                                                 (self.start_member,) + self.members):
            member = prev if kind == "X" else m
            (o0, a0), (o1, a1) = self._frame(t_old, member), self._frame(t_old + dt, member)
            c, s = math.cos(a1 - a0), math.sin(a1 - a0)
            rot = np.array([[c, -s], [s, c]])
            for idx, shift in ((P, True), (V, False)):
                idx = idx[(idx >= ws.start) & (idx < ws.stop)]
                if self.moving:     # a rest point is a body point: it moves with its region
                    idx = np.array([i for i in idx if not self.names[i].startswith("rest")],
                                   int)
                if idx.size:
                    xy = np.stack([x[idx], x[idx + 1]], axis=-1)
                    xy = ((xy - o0) @ rot.T + o1) if shift else xy @ rot.T
                    x[idx], x[idx + 1] = xy[:, 0], xy[:, 1]
        x[self._times] += dt
        return x

    def spliced(self, t0, E1, E2, start: PlaneStart, same=None, last=None) -> WarmStart:
        """A start for a solve at ``t0``: ``same``, this program's last solution (moved by
        :meth:`shifted`), or :meth:`initial_guess`; its leading phases replaced by the phases
        that ``last = (program, warm start)``, the latest solve (of any pattern, whose first
        phase has just been flown), planned after its first one: the receding horizon, exact
        in any geometry. Multipliers are those of ``same`` (zeros without it)."""
        if same is not None:
            x, lam_x, lam_g = self.shifted(same, t0), same.lam_x.copy(), same.lam_g.copy()
        else:
            x = self.initial_guess(t0, E1, E2, start)
            lam_x, lam_g = np.zeros(self.n_var), np.zeros(self.lbg.size)
        if last is not None:
            prog, ws = last
            for k, (kind, m) in enumerate(zip(self.pattern, self.members)):
                j = k + 1
                if (j >= len(prog.pattern) or prog.pattern[j] != kind or kind == "R"
                        or prog.members[j] != m):
                    break
                (wa, ga), (wb, gb) = self.slices[k], prog.slices[j]
                x[wa], lam_x[wa] = ws.x[wb], ws.lam_x[wb]
                lam_g[ga] = ws.lam_g[gb]
        x[self._iP] = sum(x[i] for i, n in enumerate(self.names) if n.startswith("T2 "))
        x[self._iD] = x[self.lifted[-1][0]] - t0
        return WarmStart(x, lam_x, lam_g, t0)

    def initial_guess(self, t0, E1, E2, start: PlaneStart) -> np.ndarray:
        """A guess like the paper's design, its transitions quintics between anchors."""
        pb, bm, geo = self.problem, self.bm, self.problem.geometry
        x = np.zeros(self.n_var)
        names = self.names
        pos = {"i": 0}

        def put(values):
            values = np.atleast_1d(np.asarray(values, float)).ravel()
            x[pos["i"]:pos["i"] + values.size] = values
            pos["i"] += values.size

        def block(z0, z1, T, N, end_fixed):
            put(T)
            Z, _ = quintic_guess(z0, z1, T, N)
            Z[:, 4:] /= _ACCEL_SCALE
            for k in range(N - 1 if end_fixed else N):
                put(Z[k + 1])

        def path6(t):
            return np.concatenate([v[0] for v in geo.path_state(np.array([t]))])

        def anchor(t, depth, m):
            return geo.anchor(np.array([t]), depth, m)[0][0]

        def rest(q, t, m):
            """The state at rest at ``q`` (riding in a moving region: ``q`` its body point)."""
            if not self.moving:
                return np.concatenate([q, np.zeros(4)])
            z = geo.members[m].state_to_world(q, np.zeros(2), np.zeros(2), t)
            return np.concatenate(z)

        t, e1, e2, z = t0, E1, E2, start.vector()
        R = pb.max_depth
        for kind, m in zip(self.pattern, self.members):
            if kind == "X":
                Tx = 0.9 * float(bm.max_dwell(e1, e2))
                T1, T3 = 0.15 * Tx, 0.2 * Tx
                T2 = Tx - T1 - T3
                block(z, path6(t + T1), T1, PIECES["exit"], True)
                put(T2)
                e1n, e2n = (float(v) for v in bm.grow(e1, e2, Tx))
                depth = min(0.9 * R, float(bm.reach(e1n, e2n)) + 0.05)
                zend = np.concatenate([anchor(t + Tx, depth, m), np.zeros(4)])
                if self.moving:     # arriving at the region's own velocity
                    zend = rest(geo.members[m].to_body(zend[:2], t + Tx), t + Tx, m)
                block(path6(t + T1 + T2), zend, T3, PIECES["return"], False)
                t, e1, e2, z = t + Tx, e1n, e2n, zend
            else:
                Ta = max(pb.design.alpha, float(bm.min_dwell(e1, e2))) * 1.2 + 0.2
                Tb = 0.0 if kind == "R" else 0.15
                Tl = 0.2
                if kind == "R":
                    q = z[:2]
                elif self.moving:   # the body point of the anchor where the brake ends
                    q = geo.members[m].to_body(anchor(t + Tb, min(0.9 * R, 0.85 * R), m),
                                               t + Tb)
                else:
                    q = anchor(t, min(0.9 * R, 0.85 * R), m)
                if self.moving and kind == "R":
                    q = geo.members[m].to_body(q, t)
                zq = rest(q, t + Tb, m)
                if kind != "R":
                    put(q)
                    block(z, zq, Tb, PIECES["brake"], True)
                Th = max(0.0, Ta - Tb - Tl)
                put(Th)
                e1n, e2n = (float(v) for v in bm.decay(e1, e2, Ta))
                depth = min(0.5 * R, float(bm.reach(e1n, e2n)) + 0.02)
                ze = np.concatenate([anchor(t + Ta, depth, m), np.zeros(4)])
                if self.moving:     # launched from the riding point, leaving at its velocity
                    ze[2:] = rest(geo.members[m].to_body(ze[:2], t + Ta), t + Ta, m)[2:]
                block(rest(q, t + Tb + Th, m), ze, Tl, PIECES["launch"], False)
                t, e1, e2, z = t + Ta, e1n, e2n, ze
            put([t, e1, e2])
        on_path = 0.0
        i = 0
        while i < len(names):
            if names[i].startswith("T2 "):
                on_path += x[i]
            i += 1
        put([on_path, t - t0])
        assert pos["i"] == self.n_var, (pos["i"], self.n_var)
        return np.clip(x, self.lbw, self.ubw)

    @recorded
    def solve(self, t0, E1, E2, depth: PlaneStart, *, vmax=None, amax=None, warm=None,
              guess=None, radial_speed: float = 0.0, rate=None) -> ProgramSolution:
        """Solve from the bound state ``(E1, E2)`` at ``t0``, the reference in the state
        ``depth`` (a :class:`PlaneStart`; the name is the ladder's, which calls every family
        alike; ``radial_speed`` is unused: the start state holds the velocity).

        ``warm``: start from that solution (moved by :meth:`shifted`) and its multipliers;
        ``guess``: from that point; neither: :meth:`initial_guess`. ``rate``: the tracked
        objective's error model, as :meth:`planner.nlp.ExcursionProgram.solve`.
        """
        start = depth
        p = self.parameters(t0, E1, E2, start, vmax, amax, rate)
        args = dict(p=p, lbx=self.lbw, ubx=self.ubw, lbg=self.lbg, ubg=self.ubg)
        if guess is not None:
            args["x0"] = guess
        elif warm is not None:
            args.update(x0=self.shifted(warm, t0), lam_x0=warm.lam_x, lam_g0=warm.lam_g)
            if self._capped is not None:
                if not isinstance(self._capped, ca.Function):
                    self._capped = self._capped()
                solver = self._capped
        else:
            args["x0"] = self.initial_guess(t0, E1, E2, start)
        tic = time.perf_counter()
        iters = 0
        if "lam_x0" not in args:
            # from a guess: first without the crossing condition (smooth and easy), then all
            # of it from there
            relaxed = dict(args, lbg=np.where(self._crossing_rows, -np.inf, self.lbg))
            first = self._solver(**relaxed)
            iters += int(self._solver.stats().get("iter_count", 0))
            if self._solver.stats().get("success", False):
                args.update(x0=first["x"], lam_x0=first["lam_x"], lam_g0=first["lam_g"])
        if warm is None or self._capped is None:
            solver = self._warm_solver if "lam_x0" in args else self._solver
        sol = solver(**args)
        ms = (time.perf_counter() - tic) * 1e3
        stats = solver.stats()
        iters += int(stats.get("iter_count", 0))
        status = stats.get("return_status", "unknown")
        success = bool(stats.get("success", False))
        xv = np.array(sol["x"]).ravel()
        ws = (WarmStart(xv, np.array(sol["lam_x"]).ravel(), np.array(sol["lam_g"]).ravel(), t0)
              if success else None)
        return ProgramSolution(self.unpack(xv, p), self.share_of(xv), status, success,
                               iters, ms, ws)

    def share_of(self, xv) -> float:
        return float(xv[self._iP] / xv[self._iD])

    def constraints(self, x, p) -> np.ndarray:
        return np.array(self._g_fun(x, p)).ravel()

    def unpack(self, xv, p) -> tuple:
        """The planned phases of a point of the program, each piece a curve
        (:class:`~planner.nlp.unpack.Piece` with ``curve``)."""
        x = np.minimum(np.maximum(xv, self.lbw), self.ubw)
        vals = np.array(self._solution_fun(x, p)).ravel()
        geo = self.problem.geometry
        out, k = [], 0
        t = float(p[0])

        def depth(m, point, at):
            return float(-geo.signed_distance(np.asarray(point, float), at, member=m))

        for kind, n_sum, pieces in self._layout:
            summary = vals[k:k + n_sum]
            k += n_sum
            ps = []
            for label, m, on_path in pieces:
                T = max(float(vals[k]), 0.0)
                co = vals[k + 1:k + 9].reshape(4, 2)
                k += 9
                if on_path:
                    ps.append(Piece("path", None, None, T, member=m))
                    t += T
                    continue
                if self.moving and label == "stable" and not np.any(co[1:]):
                    # a hold at rest in the moving region: the riding point's quintics
                    dq = float(-geo.members[m].region.signed_distance(co[0]))
                    if T > 0:
                        ps += [Piece(label, dq, dq, h, member=m,
                                     curve=tuple(tuple(map(float, c)) for c in cc))
                               for _, h, cc in geo.members[m].ride(co[0], t, t + T)]
                    t += T
                    continue
                end, _, _ = curve_state([co[i] for i in range(4)], T)
                a = None if label == "return" and ps and ps[-1].phase == "path" else \
                    depth(m, co[0], t)
                b = None if label == "exit" and len(ps) == PIECES["exit"] - 1 else \
                    depth(m, end, t + T)
                ps.append(Piece(label, a, b, T, member=m,
                                curve=tuple(tuple(map(float, c)) for c in co)))
                t += T
            last = ps[-1]
            co = np.asarray(last.curve)
            _, v_end, _ = curve_state([co[i] for i in range(co.shape[0])], last.duration)
            speed = float(np.hypot(*v_end))
            if kind == "stable":
                out.append(PlannedStable(float(summary[0]), last.end, speed, tuple(ps)))
            else:
                out.append(PlannedExcursion(*(float(v) for v in summary), last.end, speed,
                                            tuple(ps)))
        return tuple(out)


_CACHE: OrderedDict = OrderedDict()


def program(problem, pattern: str, options: NlpOptions, members=None,
            start_member: int = 0) -> PlaneProgram:
    """The program of ``(problem, pattern, options, members, start_member)``, built on first
    use and shared (it holds no state between solves)."""
    pb = as_problem(problem)
    members = tuple(members) if members is not None else (0,) * len(pattern)
    key = (pb, pattern, options.key(), members, int(start_member))
    if key in _CACHE:
        _CACHE.move_to_end(key)
        return _CACHE[key]
    prog = PlaneProgram(pb, pattern, options, members, start_member)
    _CACHE[key] = prog
    while len(_CACHE) > 32:
        _CACHE.popitem(last=False)
    return prog
