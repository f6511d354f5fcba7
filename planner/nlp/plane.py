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

from ..kinematics import curve_state, jerk_piece
from ..problem import as_problem
from .options import NlpOptions
from .plane_path import path_model
from .plane_starts import at_depth, continuous, quintic_guess
from .plane_models import FEATURE, member_model
from .plane_newton import FAST_FAILED, warm_newton
from .plane_solvers import solvers
from .program import Builder, ProgramSolution, WarmStart, tracked_time
from .recorder import recorded
from .unpack import plane_phases

__all__ = ["PlaneStart", "PlaneProgram", "program", "PIECES", "quintic_guess"]

PIECES = {"exit": 8, "return": 8, "brake": 6, "launch": 6}
"""Pieces per transition."""

_ACCEL_SCALE = 10.0
"""The knots' accelerations are variables in units of this (m/s^2): all variables near 1."""

_REGULARISE = 1e-10
"""Weight of the integrated squared jerk in the objective (a tie-break where no limit binds)."""

_TIE_BREAK = 1e-3
"""Weight of the stable phases' braking and launching time in the objective (per second)."""

BRAKE_MARGIN = 5e-3
"""Extra depth margin of a brake's samples (m)."""

_GATE = 40.0
"""Relief of the crossing condition per metre that a sample lies beyond the band (m/s/m)."""

JUNCTION = 0.03
"""A transition's crossing whose second-nearest boundary feature is within this of its nearest
(m) is near a junction: the solve offers the other as an alternative
(:func:`planner.nlp.ladder.best_alternative`)."""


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


class _Lift:
    """What a member's model makes its lifted variables with: ``lift(name, n, lo, hi)`` and
    ``lift.site(model, p, D, variables)``."""

    def __init__(self, prog):
        self.var, self.site = prog.lift_var, prog.lift_site

    def __call__(self, name, n, lo, hi):
        return self.var(name, n, lo, hi)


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
        self.path = path_model(pb)
        self.models = [member_model(m) for m in pb.geometry.members]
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
        step = ["block", z0, None, T, N, []]       # for the continuity repair
        self._steps.append(step)
        for k in range(N):
            z = Z[-1]
            if k == N - 1 and end is not None:
                znew = end(T)
                step[2] = znew
            else:
                knot = self._var(f"knot {name}", -1e4, 1e4, 6)
                self._knots.append(len(self.names) - 6)
                step[5].append(knot)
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

        With the samples (knots and mid-pieces, ``h / 2`` apart) covering the transition
        (``h`` given): every time is within ``h / 4`` of a sample, where the depth is at most
        about ``|q'| h / 4`` less (``q'`` the velocity, a moving region's in its body frame:
        the first-order term; the certificate judges the rest) and the reach at most its
        value ``h / 4`` earlier (it decays). So the sample is held that much deeper: between
        samples the reference moves relative to the boundary, and the brake rides the reach
        (a plan on carrier failed its certificate by 3 cm between samples 60 ms apart
        without it; on a rounded polygon of the fuzz a 1.36 s brake of 0.227 s pieces left
        the certainly-inside set for 56 ms, by 0.3 mm, and its ``Vbar`` ended at 1.37 V_T)."""
        bm, opt = self.bm, self.options
        for tau, p, v in samples:
            ts = t0 + offset + tau
            if h is not None:
                qd = (self.models[member].moving.state_to_body(p, v, ca.DM.zeros(2), ts)[1]
                      if self.moving else v)
                E1s, E2s = bm.decay(e1, e2, offset + ca.fmax(tau - 0.25 * h, 0.0))
                D = (bm.reach(E1s, E2s) + opt.margin + extra
                     + 0.25 * h * ca.sqrt(ca.sumsqr(qd) + 1e-6))
            else:
                E1s, E2s = bm.decay(e1, e2, offset + tau)
                D = bm.reach(E1s, E2s) + opt.margin + extra
            for expr in self._member_rows(member, p, D, ts):
                self._con(expr, -ca.inf, 0.0, f"inside {tag}")

    def _member_rows(self, member, p, D, t, outside=None):
        """Rows ``<= 0`` that put ``p`` inside ``member`` by ``D`` at ``t`` (``outside = (v,
        delta)``: out of it by ``D``, also ``delta`` before and after at the velocity ``v``),
        its model's (:mod:`planner.nlp.plane_models`); a site of lifted rows keeps them for
        :meth:`repair`."""
        n = len(self._sites)
        model = self.models[member]
        if outside is None:
            rows = model.inside(self._lifter, p, D, t)
        else:
            rows = model.outside(self._lifter, p, D, t, *outside)
        if len(self._sites) > n:
            model, q, Dq, sym = self._sites[-1]
            self._sites[-1] = (model, q, Dq, sym, ca.vertcat(*rows))
        return rows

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
        F = ca.SX.sym(f"feature {tag}", FEATURE)
        self.features.append((tag, member, F, [model.local(p, t0 + offset + tau)
                                               for tau, p, _ in samples]))
        for tau, p, v in samples:
            E1s, E2s = bm.grow(e1, e2, offset + tau)
            reach = bm.reach(E1s, E2s)
            ts = t0 + offset + tau
            sd, lo, hi = model.crossing(p, v, reach, F, ts)
            if outward:
                rate = lo - bm.c * E2s - bm.k1 * E1s - bm.dbar
            else:       # beyond the band's outer edge the gate outweighs k2 (sd - reach)
                rate = -(hi + bm.c * E2s + k2 * sd + kE1 * E1s + bm.dbar * (1.0 + sign))
            # how far beyond the band, smooth: (sd^2 - reach^2) / (2 reach) ~ |sd| - reach
            sg = model.gate(sd, F)
            gap = (sg * sg - reach * reach) / (2.0 * reach + 1e-9)
            self._con(rate + _GATE * relu(gap), 0.02, ca.inf, f"single crossing {tag}")

    def _clear(self, member, samples, h, e1, e2, offset, tag, t0):
        """A transition's samples (of the region ``member`` it leaves or enters) outside every
        other member of ``F`` by the reach and the margin, between the samples too.

        The samples (knots and mid-pieces) are ``h / 2`` apart, so every time is within
        ``delta = h / 4`` of one, where the reach is at most its value ``delta`` later (it
        grows) and the reference has crossed the sample's separating line by at most
        ``delta |n . v| + 7 amax h^2 / 192`` (a piece's jerk is at most ``2 amax / h``:
        ``amax delta^2 / 2 + (2 amax / h) delta^3 / 6``)."""
        others = [j for j in range(len(self.models)) if j != member]
        delta = 0.25 * h
        amax = self.params[10]
        for tau, p, v in samples if others else ():
            D = (self.bm.reach(*self.bm.grow(e1, e2, offset + tau + delta))
                 + self.options.margin + 7.0 / 192.0 * amax * h * h)
            for j in others:
                for expr in self._member_rows(j, p, D, t0 + offset + tau, outside=(v, delta)):
                    self._con(expr, -ca.inf, 0.0, f"clear {tag}")

    def _lift(self, k, t, e1, e2):
        tv = self._var(f"t{k + 1}", -ca.inf, ca.inf)
        e1v = self._var(f"E1_{k + 1}", -ca.inf, ca.inf)
        e2v = self._var(f"E2_{k + 1}", -ca.inf, ca.inf)
        self._con(ca.vertcat(tv - t, e1v - e1, e2v - e2), 0.0, 0.0, f"lift {k}")
        n = len(self.names)
        self.lifted.append((n - 3, n - 2, n - 1))
        self._steps.append(["lift", ca.vertcat(t, e1, e2), n - 3])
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
        # condition 6 in both transitions, and clear of the union's other members (a state
        # in the reach there would cross into F the wrong way)
        self._crossing(m_out, S1, e1, e2, 0.0, True, f"{tag} exit", t)
        self._crossing(m_back, S3, e1, e2, T1 + T2, False, f"{tag} return", t)
        for m, samples, h, offset, name in ((m_out, S1, h1, 0.0, "exit"),
                                            (m_back, S3, h3, T1 + T2, "return")):
            self._clear(m, samples, h, e1, e2, offset, f"{tag} {name}", t)
        # conditions 1 and 3 at its end
        e1n, e2n = bm.grow(e1, e2, Tx)
        self._con(bm.V(e1n, e2n) / pb.V_M, -ca.inf, 1.0 - opt.v_margin, f"V_M {tag}")
        for expr in self._member_rows(m_back, Z3[-1][0:2],
                                               bm.reach(e1n, e2n) + opt.margin, t + Tx):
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
        return tracked_time(self.bm, d.tolerance, e1, e2, T1, T2, *self.params[11:14])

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
        for expr in self._member_rows(m, Zl[-1][0:2], bm.reach(e1n, e2n)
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
        self.features, self._sites, self._pending, self._steps = [], [], [], []
        self._knots = []        # the first index of each knot's six variables
        self._lifter, self._phase = _Lift(self), 0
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
            self._phase = k
            if kind == "X":
                state = self._excursion(k, state, where, m)
            else:
                state = self._stable(k, kind, state, m)
            self.slices.append((slice(w0, len(self.names)), slice(g0, len(self.lbg))))
            where = m
        P = self._var("on_path_total", 0.0, ca.inf)
        D = self._var("duration_total", 1e-3, ca.inf)
        self._con(ca.vertcat(P - self.on_path, D - self.total), 0.0, 0.0, "sums")
        self._iP, self._iD = len(self.names) - 2, len(self.names) - 1
        self.n_base = len(self.names)
        # the lifted variables of the members' rows, after the sums, grouped by phase
        self.lift_slices = []
        for k in range(len(self.pattern)):
            w0 = len(self.names)
            for phase, sym, lo, hi, name in self._pending:
                if phase == k:
                    self.w.append(sym)
                    n = sym.shape[0]
                    self.lbw += [lo] * n
                    self.ubw += [hi] * n
                    self.names += [name] * n
            self.lift_slices.append(slice(w0, len(self.names)))
        self.params += [F for _, _, F, _ in self.features]
        W, G, p = ca.vertcat(*self.w), ca.vertcat(*self.g), ca.vertcat(*self.params)
        f = -P / D + _REGULARISE * self._jerk2 + _TIE_BREAK * self._moving
        self.fast = None     # the warm fast path's KKT system (planner.nlp.plane_newton)
        nlp = {"x": W, "p": p, "f": f, "g": G}
        self._solver, self._warm_solver, self._capped = solvers(nlp, self.options.solver_options,
                                                                self.moving)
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
        self._site_fun = ca.Function("sites", [W, p], [ca.horzcat(
            *[ca.vertcat(q, D) for _, q, D, _, _ in self._sites] or [ca.DM.zeros(3, 0)])])
        self._site_viol = ca.Function("site_violation", [W, p], [ca.vertcat(
            *[ca.mmax(r) for *_, r in self._sites] or [ca.DM.zeros(0, 1)])])
        self._sample_fun = ca.Function("samples", [W, p], [ca.horzcat(
            *[ca.horzcat(*pts) for _, _, _, pts in self.features] or [ca.DM.zeros(2, 0)])])
        offsets, pos = {}, 0
        for sym in self.w:
            offsets[id(sym)] = pos
            pos += sym.shape[0]
        # a site's variables were made one after another: contiguous
        self._site_index = [(model, offsets[id(syms[0])], sum(v.shape[0] for v in syms))
                            for model, _, _, syms, _ in self._sites]
        # the continuity repair's steps, in the order of the chain: a transition's start state,
        # fixed end (or none), duration, pieces and knot offsets; a lift's values and offset
        self._chain = []
        for step in self._steps:
            if step[0] == "block":
                _, z0, zend, T, N, knots = step
                out = ca.vertcat(z0, zend if zend is not None else ca.DM.zeros(6), T)
                self._chain.append(("block", ca.Function("block", [W, p], [out]), N,
                                    zend is not None, [offsets[id(k)] for k in knots]))
            else:
                self._chain.append(("lift", ca.Function("lift", [W, p], [step[1]]), step[2]))
        self._sums_fun = ca.Function("sums", [W, p], [ca.vertcat(self.on_path, self.total)])
        self._defect = ca.Function("defect", [W, p], [ca.mmax(ca.fabs(G[np.flatnonzero(
            [t.startswith(("continuity", "lift", "sums")) for t in self.tags]).tolist()]))])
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
        return np.concatenate([[t0, E1, E2], start.vector(), [vmax, amax, *model],
                               np.zeros(FEATURE * len(self.features))])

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

    def spliced(self, t0, E1, E2, start: PlaneStart, same=None, last=None, vmax=None,
                amax=None) -> WarmStart:
        """A start for a solve at ``t0``: ``same``, this program's last solution (moved by
        :meth:`shifted`), or :meth:`initial_guess`; its leading phases replaced by the phases
        that ``last = (program, warm start)``, the latest solve (of any pattern, whose first
        phase has just been flown), planned after its first one: the receding horizon, exact
        in any geometry. The phases after the spliced ones are guessed anew from where the
        spliced ones end (continuous: a splice onto ``same``'s later phases broke the
        continuity rows by up to 5.5), within the limits ``vmax`` and ``amax`` (default the
        problem's: the guess after mocap-rectangle's splices broke the solve's like-for-like
        acceleration limit by 13-74 m/s^2), and the lifted variables repaired where their rows
        fail. Multipliers are those of ``same`` (zeros without it)."""
        if same is not None:
            x, lam_x, lam_g = self.shifted(same, t0), same.lam_x.copy(), same.lam_g.copy()
            g = same.g.copy() if same.g is not None else None
        else:
            x = self.initial_guess(t0, E1, E2, start, vmax, amax)
            lam_x, lam_g = np.zeros(self.n_var), np.zeros(self.lbg.size)
            g = None
        # the rows' values at the solutions spliced in: which lay on their bounds (a row of
        # unknown value, NaN, is on none: the fast path takes it as inactive)
        g = np.full(self.lbg.size, np.nan) if g is None else g
        n = self.splice_length(last)
        if n:
            prog, ws = last
            for k in range(n):
                self.take_phase(k, prog, k + 1, ws, x, lam_x, lam_g, g)
            if n < len(self.pattern):
                # the rest guessed from the spliced phases' end state, continuous with them
                t, e1, e2, z = self.phase_end(x, n - 1)
                x = self._guess(x, n, t0, t, e1, e2, z, vmax, amax)
                lam_x[self.slices[n][0].start:self.n_base] = 0.0
                lam_g[self.slices[n][1].start:] = 0.0
                g[self.slices[n][1].start:] = np.nan
        x[self._iP] = sum(x[i] for i, nm in enumerate(self.names) if nm.startswith("T2 "))
        x[self._iD] = x[self.lifted[-1][0]] - t0
        x = self.repair(x, self.parameters(t0, E1, E2, start))
        return WarmStart(x, lam_x, lam_g, t0, g)

    def splice_length(self, last) -> int:
        """How many of this program's leading phases :meth:`spliced` takes from ``last =
        (program, warm start)``, the latest solve: its phases after its first one, while they
        are of the same kind (not ``"R"``), in the same member and of the same size; 0 without
        ``last``. On a union, 0 for a choice of regions whose first excursion returns
        elsewhere than the latest plan's."""
        if last is None:
            return 0
        prog = last[0]
        n = 0
        for k, (kind, m) in enumerate(zip(self.pattern, self.members)):
            j = k + 1
            if (j >= len(prog.pattern) or prog.pattern[j] != kind or kind == "R"
                    or prog.members[j] != m or not self._same_size(k, prog, j)):
                break
            n = k + 1
        return n

    def _same_size(self, k: int, other, j: int) -> bool:
        """Phase ``k`` of this program and phase ``j`` of ``other`` have as many variables,
        lifted ones too (another member's lifted rows differ)."""
        (wa, _), (wb, _) = self.slices[k], other.slices[j]
        la, lb = self.lift_slices[k], other.lift_slices[j]
        return wa.stop - wa.start == wb.stop - wb.start and la.stop - la.start == lb.stop - lb.start

    def take_phase(self, k: int, other, j: int, ws: WarmStart, x, lam_x, lam_g, g) -> bool:
        """Phase ``j`` of the solution ``ws`` of the program ``other`` (its point, multipliers
        and row values) written into phase ``k`` of the arrays ``x, lam_x, lam_g, g`` of this
        one, in place; ``False``, nothing written, where the two phases differ in size
        (another member's lifted rows)."""
        if not self._same_size(k, other, j):
            return False
        (wa, ga), (wb, gb) = self.slices[k], other.slices[j]
        la, lb = self.lift_slices[k], other.lift_slices[j]
        x[wa], lam_x[wa] = ws.x[wb], ws.lam_x[wb]
        x[la], lam_x[la] = ws.x[lb], ws.lam_x[lb]
        lam_g[ga] = ws.lam_g[gb]
        g[ga] = ws.g[gb] if ws.g is not None else np.nan
        return True

    def phase_end(self, x, k: int):
        """``(t, e1, e2, z)`` at the end of phase ``k`` of the point ``x``: the time, the bound
        state and the reference's state ``z = (p, v, a)`` (the accelerations in m/s^2)."""
        stop = self.slices[k][0].stop
        t, e1, e2 = (float(v) for v in x[stop - 3:stop])
        z = np.array(x[stop - 9:stop - 3], float)
        z[4:] *= _ACCEL_SCALE
        return t, e1, e2, z

    # -- the lifted variables and the crossing features ------------------------------------
    def lift_var(self, name, n, lo, hi):
        """An auxiliary variable of a member's rows (:mod:`planner.nlp.plane_models`), placed
        after the sums with its phase's others."""
        sym = ca.SX.sym(name, n)
        self._pending.append((self._phase, sym, lo, hi, name))
        return sym

    def lift_site(self, model, p, D, sym):
        """Record a site of lifted rows: its model, local point, depth and variables (a tuple,
        made one after another)."""
        self._sites.append((model, p, D, sym))

    def repair(self, x, p, every: bool = False) -> np.ndarray:
        """``x`` with each site's lifted variables set by the model's closed-form guess
        (:meth:`~planner.nlp.plane_models.MemberModel.site_guess`) where its rows fail by more
        than the guess's (``every``: at every site)."""
        if not self._sites:
            return x
        x = np.array(x, float)
        vals = np.array(self._site_fun(x, p))
        viol = np.array(self._site_viol(x, p)).ravel()
        y = x.copy()
        groups = {}
        for i, (model, off, n) in enumerate(self._site_index):
            groups.setdefault(id(model), (model, []))[1].append(i)
        for model, idx in groups.values():
            g = model.site_guess(vals[:2, idx].T, vals[2, idx])
            for row, i in zip(g, idx):
                _, off, n = self._site_index[i]
                y[off:off + n] = row
        y = np.clip(y, self.lbw, self.ubw)
        if every:
            return y
        better = np.array(self._site_viol(y, p)).ravel() < viol
        for i, (model, off, n) in enumerate(self._site_index):
            if better[i] and viol[i] > 1e-9:
                x[off:off + n] = y[off:off + n]
        return x

    def continuous(self, x, p, tol: float = 1e-7) -> np.ndarray:
        """``x`` with its transitions' knots made continuous along the chain, each from where
        the one before it ends (:func:`planner.nlp.plane_starts.continuous`: the accelerations
        kept, the least change of them that meets a fixed end), the lifted times and bound
        states and the sums recomputed; ``x`` itself where its continuity, lift and sums rows
        hold within ``tol``."""
        x = np.array(x, float)
        if float(self._defect(x, p)) <= tol:
            return x
        for step in self._chain:
            if step[0] == "lift":
                x[step[2]:step[2] + 3] = np.array(step[1](x, p)).ravel()
                continue
            _, fun, N, fixed, offs = step
            out = np.array(fun(x, p)).ravel()
            z0, zend, T = out[0:6], out[6:12], max(out[12], 1e-6)
            acc = np.zeros((N, 2))
            for k, o in enumerate(offs):
                acc[k] = _ACCEL_SCALE * x[o + 4:o + 6]
            if fixed:
                acc[-1] = zend[4:6]
            Z = continuous(z0, acc, T / N, zend if fixed else None)
            for k, o in enumerate(offs):
                x[o:o + 4] = Z[k, 0:4]
                x[o + 4:o + 6] = Z[k, 4:6] / _ACCEL_SCALE
        x[[self._iP, self._iD]] = np.array(self._sums_fun(x, p)).ravel()
        return x

    def crossing_candidates(self, x, p) -> dict:
        """Per transition (``tag``), the features near its crossing point, nearest first:
        ``[(distance, F, name)]``. The crossing is where the samples' exact signed distance
        changes sign (linearly between them), else the sample nearest the boundary."""
        P = np.array(self._sample_fun(x, p))
        out, col = {}, 0
        for tag, member, _, pts in self.features:
            q = P[:, col:col + len(pts)].T
            col += len(pts)
            model = self.models[member]
            sd = np.asarray(model.base.region.signed_distance(q), float)
            cp = q[int(np.argmin(np.abs(sd)))]
            for i in range(len(sd) - 1):
                if sd[i] * sd[i + 1] <= 0 and sd[i] != sd[i + 1]:
                    w = sd[i] / (sd[i] - sd[i + 1])
                    cp = q[i] + w * (q[i + 1] - q[i])
                    break
            out[tag] = model.features(cp)
        return out

    def with_features(self, p, choice: dict) -> np.ndarray:
        """The parameters ``p`` with the crossing features of ``choice`` (tag -> ``F``)."""
        p = np.array(p, float)
        for i, (tag, _, _, _) in enumerate(self.features):
            if tag in choice:
                p[14 + FEATURE * i:14 + FEATURE * (i + 1)] = choice[tag]
        return p

    def crossing_choice(self, x, p):
        """The nearest feature per transition, and the alternative: the same with one
        transition's next feature where it lies within :data:`JUNCTION` of the crossing (the
        transition nearest a junction only)."""
        choice, gap, alt = self._nearest_and_next(x, p)
        # the one nearest a junction: each costs a warm solve and a certificate (on
        # mocap-rectangle's 6-cycle plan two doubled the offline CPU, 15.7 -> 30.6 s, both
        # certified at a lower share)
        return choice, ((alt,) if alt is not None and gap <= JUNCTION else ())

    def neighbour_choice(self, x, p) -> dict | None:
        """The nearest feature per transition but one: the transition whose next feature is
        nearest its crossing takes that one, however far (the ladder's ``"neighbour"`` rung);
        ``None`` where no transition has a next feature."""
        return self._nearest_and_next(x, p)[2]

    def _nearest_and_next(self, x, p):
        """``(choice, gap, alternative)``: the nearest feature per transition; the least gap,
        over the transitions with a next feature, from the nearest to the next; and the
        choice with that transition's next feature (the first such transition on a tie;
        ``None``, and an infinite gap, where there is none)."""
        cands = self.crossing_candidates(x, p)
        choice = {t: c[0][1] for t, c in cands.items()}
        gap, alt = np.inf, None
        for t, c in cands.items():
            if len(c) > 1 and c[1][2] is not None and c[1][0] - c[0][0] < gap:
                gap, alt = c[1][0] - c[0][0], dict(choice, **{t: c[1][1]})
        return choice, gap, alt

    def _crossing_holds(self, x, p, choice: dict, tol: float = 1e-6) -> bool:
        """Whether the point ``x`` keeps condition 6's rows on the crossing features
        ``choice`` (tag -> ``F``) to ``tol``."""
        g = self.constraints(x, self.with_features(p, choice))[self._crossing_rows]
        return bool(np.all(g >= self.lbg[self._crossing_rows] - tol))

    @staticmethod
    def _same(a: dict, b: dict) -> bool:
        return a.keys() == b.keys() and all(np.array_equal(a[k], b[k]) for k in a)

    def initial_guess(self, t0, E1, E2, start: PlaneStart, vmax=None, amax=None) -> np.ndarray:
        """A guess like the paper's design, its transitions quintics between anchors, each
        slowed until it keeps within the speed and acceleration limits; the lifted variables
        from their closed forms."""
        x = self._guess(np.zeros(self.n_var), 0, t0, t0, E1, E2, start.vector(), vmax, amax)
        # not made continuous here (the ladder's "continuous" rung does, after "cold"): its
        # sampled quintics break the constant-jerk rows (by 0.69 on mocap-rectangle's SXSXS
        # guess), and repaired, mocap-rectangle's and convoy's cold solves took 108 and 177
        # iterations instead of 158 and 253, but the README's ellipse's 10-cycle plan hit the
        # iteration limit (183 s of CPU against 26 s)
        return self.repair(x, self.parameters(t0, E1, E2, start), every=True)

    def _guess(self, x, first, t_start, t0, E1, E2, z0, vmax=None, amax=None) -> np.ndarray:
        """:meth:`initial_guess`'s values of the phases from ``first`` on, from the state
        ``(t0, E1, E2, z0)`` (the program starting at ``t_start``), into ``x``."""
        pb, bm, geo = self.problem, self.bm, self.problem.geometry
        lim = pb.limits
        vmax = vmax if vmax is not None else lim.speed
        amax = amax if amax is not None else lim.accel
        back = 0.9 * (1.0 - self.options.backoff)
        x = np.array(x, float)
        names = self.names
        pos = {"i": self.slices[first][0].start}

        def put(values):
            values = np.atleast_1d(np.asarray(values, float)).ravel()
            x[pos["i"]:pos["i"] + values.size] = values
            pos["i"] += values.size

        def fitted(z0, z1, T, N, Tmax=None):
            """``T``, lengthened (at most to ``Tmax``) until the quintic keeps the limits."""
            for _ in range(8):
                zz = z1(T) if callable(z1) else z1
                Z, _ = quintic_guess(z0, zz, T, 4 * N)
                ratio = 0.0
                if vmax:
                    ratio = max(ratio, float(np.hypot(Z[:, 2], Z[:, 3]).max()) / (back * vmax))
                if amax:
                    ratio = max(ratio, math.sqrt(float(np.hypot(Z[:, 4], Z[:, 5]).max())
                                                 / (back * amax)))
                if ratio <= 1.0 or (Tmax is not None and T >= Tmax):
                    break
                T = min(T * ratio * 1.05, Tmax) if Tmax is not None else T * ratio * 1.05
            return T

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

        def deep(t, depth, m):
            """The anchor at ``depth``, moved towards the member's deepest point until it is
            that deep (on a polygon the normal from the boundary crosses the medial axis)."""
            p = anchor(t, depth, m)
            return np.concatenate([at_depth(geo, p[:2], depth, t, m), p[2:]])

        def rest(q, t, m):
            """The state at rest at ``q`` (riding in a moving region: ``q`` its body point)."""
            if not self.moving:
                return np.concatenate([q, np.zeros(4)])
            z = geo.members[m].state_to_world(q, np.zeros(2), np.zeros(2), t)
            return np.concatenate(z)

        t, e1, e2, z = float(t0), float(E1), float(E2), np.asarray(z0, float)
        R = pb.max_depth
        for kind, m in list(zip(self.pattern, self.members))[first:]:
            if kind == "X":
                Tx = 0.9 * float(bm.max_dwell(e1, e2))
                T1 = fitted(z, lambda T: path6(t + T), 0.15 * Tx, PIECES["exit"], 0.45 * Tx)
                e1n, e2n = (float(v) for v in bm.grow(e1, e2, Tx))
                depth = min(0.9 * R, float(bm.reach(e1n, e2n)) + 0.05)
                zend = np.concatenate([deep(t + Tx, depth, m)[:2], np.zeros(4)])
                if self.moving:     # arriving at the region's own velocity
                    zend = rest(geo.members[m].to_body(zend[:2], t + Tx), t + Tx, m)
                T3 = fitted(path6(t + 0.8 * Tx), zend, 0.2 * Tx, PIECES["return"],
                            0.5 * Tx)
                T2 = max(Tx - T1 - T3, 0.0)
                block(z, path6(t + T1), T1, PIECES["exit"], True)
                put(T2)
                block(path6(t + T1 + T2), zend, T3, PIECES["return"], False)
                Tx = T1 + T2 + T3
                e1n, e2n = (float(v) for v in bm.grow(e1, e2, Tx))
                t, e1, e2, z = t + Tx, e1n, e2n, zend
            else:
                Ta = max(pb.design.alpha, float(bm.min_dwell(e1, e2))) * 1.2 + 0.2
                if kind == "R":
                    q = z[:2]
                elif self.moving:   # the body point of the anchor where the brake ends
                    q = geo.members[m].to_body(deep(t + 0.15, 0.85 * R, m)[:2], t + 0.15)
                else:
                    q = deep(t, 0.85 * R, m)[:2]
                if self.moving and kind == "R":
                    q = geo.members[m].to_body(q, t)
                Tb = 0.0 if kind == "R" else fitted(z, rest(q, t + 0.15, m), 0.15,
                                                    PIECES["brake"], 0.5 * Ta)
                zq = rest(q, t + Tb, m)
                if kind != "R":
                    put(q)
                    block(z, zq, Tb, PIECES["brake"], True)
                e1n, e2n = (float(v) for v in bm.decay(e1, e2, Ta))
                depth = min(0.5 * R, float(bm.reach(e1n, e2n)) + 0.02)
                ze = np.concatenate([deep(t + Ta, depth, m)[:2], np.zeros(4)])
                if self.moving:     # launched from the riding point, leaving at its velocity
                    ze[2:] = rest(geo.members[m].to_body(ze[:2], t + Ta), t + Ta, m)[2:]
                Tl = fitted(rest(q, t + Ta - 0.2, m), ze, 0.2, PIECES["launch"], 0.5 * Ta)
                Th = max(0.0, Ta - Tb - Tl)
                Ta = Tb + Th + Tl
                e1n, e2n = (float(v) for v in bm.decay(e1, e2, Ta))
                put(Th)
                block(rest(q, t + Tb + Th, m), ze, Tl, PIECES["launch"], False)
                t, e1, e2, z = t + Ta, e1n, e2n, ze
            put([t, e1, e2])
        assert pos["i"] == self.n_base - 2, (pos["i"], self.n_base)
        on_path = sum(x[i] for i, nm in enumerate(names) if nm.startswith("T2 "))
        put([on_path, t - t_start])
        return np.clip(x, self.lbw, self.ubw)

    @recorded
    def solve(self, t0, E1, E2, depth: PlaneStart, *, vmax=None, amax=None, warm=None,
              guess=None, radial_speed: float = 0.0, rate=None,
              features=None, fast_path=None, fast_only: bool = False) -> ProgramSolution:
        """Solve from the bound state ``(E1, E2)`` at ``t0``, the reference in the state
        ``depth`` (a :class:`PlaneStart`; the name is the ladder's, which calls every family
        alike; ``radial_speed`` is unused: the start state holds the velocity).

        ``warm``: start from that solution (moved by :meth:`shifted`) and its multipliers;
        ``guess``: from that point; neither: :meth:`initial_guess`. The lifted variables are
        repaired where their rows fail (:meth:`repair`). From a point without multipliers the
        program is first solved without condition 6, then from that optimum with its
        multipliers where it keeps condition 6 and without them (the cold barrier) where it
        does not. Condition 6 is on the crossing feature
        per transition read off the start (or that relaxed solution), solved again once if the
        solution's crossing has moved to another feature; ``features`` (tag -> ``F``) fixes
        them instead. ``rate``: the tracked objective's error model, as
        :meth:`planner.nlp.ExcursionProgram.solve`. A warm solve first tries Newton's method
        on the last solve's active set (:mod:`planner.nlp.plane_newton`; ``fast_path``: whether,
        default the options'), IPOPT where its point is not taken; with ``fast_only`` (and
        ``warm``) IPOPT does not run: a fast path that is not taken is a failed solve of status
        :data:`FAST_FAILED` and no iterations.
        """
        if fast_only and warm is None:
            raise ValueError("fast_only needs a warm start (warm=...)")
        start = depth
        p = self.parameters(t0, E1, E2, start, vmax, amax, rate)
        # a warm solve's iterates kept to the limits' box (from a guess it cost iterations)
        lbx, ubx = self.box(p) if (warm is not None and guess is None) else (self.lbw, self.ubw)
        args = dict(p=p, lbx=lbx, ubx=ubx, lbg=self.lbg, ubg=self.ubg)
        solver = None
        if guess is not None:
            args["x0"] = self.repair(guess, p)
        elif warm is not None:
            args.update(x0=self.repair(self.continuous(self.shifted(warm, t0), p), p),
                        lam_x0=warm.lam_x, lam_g0=warm.lam_g)
            if self._capped is not None:
                if not isinstance(self._capped, ca.Function):
                    self._capped = self._capped()
                solver = self._capped
        else:
            args["x0"] = self.initial_guess(t0, E1, E2, start, vmax, amax)
        tic = time.perf_counter()
        iters, first = 0, None
        if "lam_x0" not in args:
            # from a guess: first without the crossing condition (smooth and easy), then all
            # of it from there
            relaxed = dict(args, lbg=np.where(self._crossing_rows, -np.inf, self.lbg))
            first = self._solver(**relaxed)
            iters += int(self._solver.stats().get("iter_count", 0))
            if self._solver.stats().get("success", False):
                args["x0"] = first["x"]
            else:
                first = None
        x_at = np.array(args["x0"]).ravel()
        choice, alts = (features, ()) if features is not None else self.crossing_choice(x_at, p)
        if first is not None and self._crossing_holds(x_at, p, choice):
            # a warm start (with multipliers) only from a point the rows keep: from the
            # relaxed optimum that broke condition 6 (by 0.57-5.1 on 6 fuzz seeds), it took
            # 65-1000 iterations where the cold barrier took 53-334
            args.update(lam_x0=first["lam_x"], lam_g0=first["lam_g"])
        if solver is None:
            solver = self._warm_solver if "lam_x0" in args else self._solver
        fast_path = self.options.fast_path if fast_path is None else fast_path
        if warm is not None and guess is None and fast_path:
            fast = warm_newton(self, x_at, warm, p, choice, t0, tic, fixed=features is not None)
            if fast is not None:
                return fast
        if fast_only:
            return ProgramSolution((), float("nan"), FAST_FAILED, False, 0,
                                   (time.perf_counter() - tic) * 1e3)
        args["p"] = self.with_features(p, choice)
        sol = solver(**args)
        stats = solver.stats()
        iters += int(stats.get("iter_count", 0))
        success = bool(stats.get("success", False))
        xv = np.array(sol["x"]).ravel()
        if success and features is None:
            moved, alts = self.crossing_choice(xv, args["p"])
            if not self._same(moved, choice):
                # the crossing moved to another feature: once more, warm, on that one
                again = self._warm_solver(**dict(args, x0=sol["x"], lam_x0=sol["lam_x"],
                                                 lam_g0=sol["lam_g"],
                                                 p=self.with_features(p, moved)))
                st = self._warm_solver.stats()
                iters += int(st.get("iter_count", 0))
                if st.get("success", False):
                    sol, stats, choice = again, st, moved
                    xv = np.array(sol["x"]).ravel()
                    _, alts = self.crossing_choice(xv, self.with_features(p, moved))
        ms = (time.perf_counter() - tic) * 1e3
        status = stats.get("return_status", "unknown")
        pf = self.with_features(p, choice)
        ws = (WarmStart(xv, np.array(sol["lam_x"]).ravel(), np.array(sol["lam_g"]).ravel(), t0,
                        np.array(sol["g"]).ravel()) if success else None)
        return ProgramSolution(self.unpack(xv, pf), self.share_of(xv), status, success,
                               iters, ms, ws, tuple(alts) if success else ())

    def box(self, p) -> tuple:
        """The variables' bounds of a warm solve with the parameters ``p``: the program's,
        with each knot's velocity and acceleration components within the limits ``vmax`` and
        ``amax`` (``p[9]``, ``p[10]``).

        Every knot has the rows ``|v| <= (1 - backoff) vmax`` and ``|a| <= (1 - backoff)
        amax``, so the box leaves the feasible set as it is and is never active at a
        solution. It keeps IPOPT's iterates from the accelerations of hundreds of m/s^2 that
        a brake's knots took in two-zones' warm solves that ran to the iteration limit.
        The same warm solves (every warm IPOPT solve of a 30 s mission, seed 0, from its
        recorded start), without and with it: two-zones 5,023 against 4,010 iterations, 9
        against 5 at the limit (seed 1: 4,940 against 4,774, 7 and 7); convoy 994 against
        885, 1 against 0; mocap-rectangle 925 against 892. From a guess it cost iterations
        (two-zones' cold solves 1,159 against 2,162), so those keep the program's bounds.

        Examples
        --------
        >>> from planner.problem import as_problem
        >>> from planner.nlp import NlpOptions
        >>> prog = program(as_problem("paper-simulation"), "XS", NlpOptions(transitions="optimal"))
        >>> p = prog.parameters(0.0, 0.0, 0.01, PlaneStart((0.976, 0.0), (0.5, 0.0)), 5.5, 40.0)
        >>> lo, hi = prog.box(p)
        >>> k = prog._knots[0]
        >>> hi[k:k + 6].tolist()
        [10000.0, 10000.0, 5.5, 5.5, 4.0, 4.0]
        >>> changed = (lo != prog.lbw) | (hi != prog.ubw)      # the knots' v and a only
        >>> int(changed.sum()) == 4 * len(prog._knots)
        True
        """
        lo, hi = self.lbw.copy(), self.ubw.copy()
        if self._knots:
            k = np.asarray(self._knots)
            v, a = float(p[9]), float(p[10]) / _ACCEL_SCALE
            for j, lim in ((2, v), (3, v), (4, a), (5, a)):
                lo[k + j] = np.maximum(lo[k + j], -lim)
                hi[k + j] = np.minimum(hi[k + j], lim)
        return lo, hi

    def share_of(self, xv) -> float:
        return float(xv[self._iP] / xv[self._iD])

    def constraints(self, x, p) -> np.ndarray:
        return np.array(self._g_fun(x, p)).ravel()

    def unpack(self, xv, p) -> tuple:
        """The planned phases of a point of the program, each piece a curve
        (:class:`~planner.nlp.unpack.Piece` with ``curve``), by
        :func:`~planner.nlp.unpack.plane_phases`."""
        x = np.minimum(np.maximum(xv, self.lbw), self.ubw)
        vals = np.array(self._solution_fun(x, p)).ravel()
        return plane_phases(vals, self._layout, float(p[0]), self.problem.geometry,
                            self.moving, PIECES["exit"])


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
