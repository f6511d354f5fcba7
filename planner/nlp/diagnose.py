"""Why no certified plan exists: the binding condition, named with its numbers."""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from ..policy import FailureKind, PlanningError
from ..roots import least_satisfying
from .settle import lowest_reach

__all__ = ["Diagnosis", "diagnose", "planning_error", "turn_time", "SPEED_PEAK", "ACCEL_PEAK"]

SPEED_PEAK = 1.875
"""Largest ``S'(r)`` of the smootherstep: a blend's peak speed over its mean."""

ACCEL_PEAK = 10 / math.sqrt(3)
"""Largest ``|S''(r)|`` of the smootherstep."""


@dataclass(frozen=True)
class Diagnosis:
    """One line naming the condition, and whether it proves that no certified plan exists
    (``definite``: a lower bound on the time the transitions need already exceeds what the
    bounds allow)."""

    message: str
    definite: bool


def _fmt(v):
    return "none" if v is None else f"{v:.4g}"


def diagnose(problem, bm, E1: float, E2: float, start: str, vmax=None,
             amax=None, peaks=(SPEED_PEAK, ACCEL_PEAK)) -> Diagnosis:
    """Name the condition that makes the program infeasible, with its numbers.

    ``start`` is the phase the program starts with (``"S"`` or ``"X"``), ``(E1, E2)`` the
    bound state there. ``peaks``: a transition's peak speed and acceleration over those of a
    rest-to-rest move at its mean speed, the lower bounds of its time (the smootherstep's by
    default; ``(1.0, 0.0)``, the speed limit alone, for transitions of any shape and end
    speeds, the ``"optimal"`` family's).

    Examples
    --------
    >>> from planner.problem import as_problem
    >>> pb = as_problem("paper-simulation")
    >>> dg = diagnose(pb, pb.tight, 0.0, 0.01, "X", vmax=1.3, amax=37.0)
    >>> dg.definite
    True
    >>> print(dg.message.split(": ", 1)[1])
    the speed limit binds, short by 1.09 s; raise the speed limit to at least 1.82 m/s, or V_M

    Condition 6 against the speed limit, where the return cannot cross back fast enough:

    >>> print(_crossing_limit(pb, 0.0, 0.01, pb.path_clearance, 1.0, 37.0,
    ...                       (SPEED_PEAK, ACCEL_PEAK), 2.71))
    ... # doctest: +NORMALIZE_WHITESPACE
    condition 6 against the speed limit: the route is 1 m from F, so the reference is outside
    at least 1.88 s before it returns, and by then a state on the boundary may be pushed out at
    1.38 m/s, faster than the reference may cross back (speed limit 1 m/s): the return would
    have to begin within 1.42 s of leaving, short by 0.459 s. Raise the speed limit to at least
    1.16 m/s, or bring the route within 0.755 m of F (0.245 m closer)

    (checked after the time budget, which here binds first.)
    """
    pb = problem
    R = pb.max_depth
    gap = pb.path_clearance
    vmax = vmax or pb.limits.speed
    amax = amax or pb.limits.accel

    def t_min(D, v=vmax, a=amax):
        out = 0.0
        if v:
            out = max(out, peaks[0] * D / v)
        if a and peaks[1]:
            out = max(out, math.sqrt(peaks[1] * D / a))
        return out

    if start == "X" and bm.V(E1, E2) >= pb.V_M:
        return Diagnosis(f"V = {bm.V(E1, E2):.4g} at the exit already exceeds V_M = "
                         f"{pb.V_M:g}", True)
    if start == "S":
        e1, e2 = (float(v) for v in bm.decay(E1, E2, 60.0))
        if bm.V(e1, e2) > pb.V_T:
            return Diagnosis(f"V_T = {pb.V_T:g} is not reachable inside F: the bound settles at "
                             f"{bm.V(e1, e2):.4g} (raise V_T)", True)
        # a stable phase may last past V = V_T (the exit state), the bound decaying further:
        # what proves anything is the max dwell from where it settles, the least bound
        E1, E2 = (float(v) for v in bm.decay(*pb.exit_state(), 60.0))
    Tmax = float(bm.max_dwell(E1, E2))
    if start == "S":
        at_VT = float(bm.max_dwell(*pb.exit_state()))
        small = lambda x: f"{x:.3g}" if x > 1e-12 else "0"  # noqa: E731
        settled = (f" (after a stable phase long enough for the bound to settle at ||e1|| = "
                   f"{small(E1)}, ||e2|| = {small(E2)}; {at_VT:.3g} s from V = V_T)")
    else:
        settled = ""
    reach_end = float(bm.reach(*bm.grow(E1, E2, Tmax)))
    any_shape = not peaks[1]
    # turning at the accel limit outside F bounds the time on one convex region standing still
    # (the distance to it is convex there; not to a union's other member, nor a moving region)
    turns = any_shape and len(pb.geometry.members) == 1 and not pb.geometry.moving

    def total(v, a, reach=reach_end):
        """The transitions' least time: a rest-to-rest move's out and back (the blend
        families), or, for transitions of any shape (:func:`turn_time`), out to the path and
        back across the boundary, then to the reach's depth at the speed limit."""
        if any_shape:
            return 2.0 * turn_time(gap, v, a if turns else None) + (reach / v if v else 0.0)
        return t_min(gap, v, a) + t_min(gap + reach, v, a)

    need = total(vmax, amax)
    limits = f"(speed limit {_fmt(vmax)} m/s, accel limit {_fmt(amax)} m/s^2)"
    how = ""
    if turns and amax and vmax:
        how = (f" ({2 * turn_time(gap, vmax, amax):.3g} s out to the path and back across the "
               f"boundary, turning at the accel limit, then {reach_end / vmax:.3g} s to the "
               f"reach's depth {reach_end:.3g} m)")

    def raise_to(T, other="V_M"):
        """The limits that would bring the transitions' least time within ``T``."""
        out = []
        if vmax:
            v = _least(lambda v: total(v, amax) <= T, vmax)
            if v is not None:
                out.append(f"the speed limit to at least {v:.3g} m/s")
        if amax and (peaks[1] or turns):
            a = _least(lambda a: total(vmax, a) <= T, amax)
            if a is not None:
                out.append(f"the accel limit to at least {a:.3g} m/s^2")
        if not out and vmax and amax and (peaks[1] or turns):
            # neither alone: both, each term of the time shortened by f = need / T
            f = need / T
            out.append(f"both, the speed limit to at least {vmax * f:.3g} m/s and the accel "
                       f"limit to at least {amax * f * f:.3g} m/s^2")
        return "raise " + (" or ".join(out) + f", or {other}" if out else other)

    which = ("the speed limit" if total(vmax, None) >= total(None, amax) else "the accel limit")
    if reach_end > R:
        Tfit = float(bm.fit_time(E1, E2, R))
        if need > Tfit:
            return Diagnosis(f"the excursion needs {need:.3g} s to reach the path and return "
                             f"{limits} but the cushion fits inside F (depth {R:g} m at most) "
                             f"only for {Tfit:.3g} s outside: {which} binds, short by "
                             f"{need - Tfit:.3g} s; {raise_to(Tfit, 'deepen F')}", True)
    if need > Tmax and (not any_shape or _short_throughout(
            bm, E1, E2, Tmax, 2.0 * turn_time(gap, vmax, amax if turns else None), vmax)):
        return Diagnosis(f"the excursion needs {need:.3g} s to reach the path and return "
                         f"{limits}{how} but the max dwell is {Tmax:.3g} s{settled}: {which} "
                         f"binds, "
                         f"short by {need - Tmax:.3g} s; {raise_to(Tmax)}", True)
    # the largest bound an excursion starts from: the exit state's (V <= V_T, so neither norm
    # above sqrt(2 V_T)), or the measured one
    upper = ((math.sqrt(2.0 * pb.V_T),) * 2 if start == "S" else (E1, E2))
    crossing = _crossing_limit(pb, E1, E2, gap, vmax, amax, peaks, Tmax, upper, turns)
    if crossing is not None:
        return Diagnosis(crossing, True)
    source = (f"{pb.describe_errors(*pb.exit_state(), 'exit')}, or less{settled}"
              if start == "S" else
              f"the bound state where the excursion starts, ||e1|| = {E1:.4g}, ||e2|| = "
              f"{E2:.4g}")
    return Diagnosis(f"no certified plan found from {source} "
                     f"(max dwell {Tmax:.3g} s, transitions need at least {need:.3g} s "
                     f"{limits}: {Tmax - need:.3g} s to spare; no bound here proves it "
                     f"infeasible: the solver did not find it)", False)


def turn_time(D: float, v=None, a=None) -> float:
    """The least time a reference takes from a convex region's boundary out to ``D`` from it
    and at rest in the normal direction there (and, reversed, back), whatever its shape and
    start speed: outside ``F`` the signed distance ``z`` has ``|z'| <= v`` and ``z'' >= -a``
    (the distance to a convex set is convex: ``z'' = n . p'' + p'^T H p'``, ``H >= 0``), so
    ``z' <= min(v, a (t_peak - t))``: ``sqrt(2 D / a)`` where ``D <= v^2 / (2 a)``, else
    ``D / v + v / (2 a)``.

    Examples
    --------
    >>> round(turn_time(1.0, 1.5, 8.0), 6), turn_time(1.0, 2.0), round(turn_time(1.0, a=8.0), 6)
    (0.760417, 0.5, 0.5)
    """
    if v and a:
        return math.sqrt(2.0 * D / a) if D <= v * v / (2.0 * a) else D / v + v / (2.0 * a)
    if v:
        return D / v
    if a:
        return math.sqrt(2.0 * D / a)
    return 0.0


def _short_throughout(bm, E1, E2, Tmax, outside, vmax, n: int = 400) -> bool:
    """No end time ``T <= Tmax`` of an excursion meets ``T >= outside + reach(T) / vmax``
    (the time outside, then inward to the reach's depth at ``T``): checked on a grid of
    ``T``, each interval's end against the least reach over it (the reach is convex: its
    least value ``r(s*)`` where ``s*`` lies inside, else at an end)."""
    if not vmax:
        return outside > Tmax
    s_star, r_star = lowest_reach(bm, E1, E2)
    T = np.linspace(0.0, Tmax, n + 1)
    r = np.asarray(bm.reach(*bm.grow(E1, E2, T)), float)
    low = np.minimum(r[:-1], r[1:])
    low = np.where((T[:-1] <= s_star) & (s_star <= T[1:]), np.minimum(low, r_star), low)
    return bool(np.all(T[1:] < outside + low / vmax))


def _least(ok, x0: float):
    """:func:`planner.roots.least_satisfying` to 1e-4 relative, ``None`` past 1e4 ``x0``."""
    return least_satisfying(ok, x0, rtol=1e-4, limit=1e4)


def _crossing_need(tb, E1: float, E2: float, s: float) -> float:
    """The inward speed condition 6 asks of the reference where it returns into ``F`` and is
    as far outside ``F`` as the reach (``sd = E1 + E2``, the edge of the band where a state may
    be on the boundary), ``s`` seconds after the bounds ``(E1, E2)`` began to grow
    (:func:`planner.certificate.crossing_rates`, its inward rate set to zero), bounded below:
    the terms in ``E1`` left out (they are ``>= 0``), ``E2`` grown over ``s``."""
    if tb.observer == "high-gain":
        k2, sq = tb.k2 + tb.dbar ** 2 / tb.eps, 0.0
    else:
        k2, sq = tb.k2, math.sqrt(2.0)
    e2 = float(tb.tight_e2_out(E2, s))
    return (tb.c + k2) * e2 + tb.dbar * (1.0 + sq)


def _lowest_at_boundary(tb, E1: float, E2: float):
    """The least bounds the state can have where the excursion's exit reaches the boundary:
    ``E2`` decayed to its floor inside ``F`` at most (the exit may linger inside)."""
    floor = float(tb.tight_e2_in(E2, 1e3))
    return 0.0, min(E2, floor)


def _band_time(tb, gap, v, a, upper):
    """For transitions of any shape: the least time after leaving ``F`` at which the return
    reaches the band's outer edge (``sd = reach``): out to the route (``gap`` from ``F``) and
    from there back to ``sd = reach(s)``, each :func:`turn_time` at the limits (``a = None``:
    the speed term alone), the reach at its largest, grown from ``upper``. The least ``s`` with
    ``s >= turn(gap) + turn(gap - reach(s))``: the right side falls as the reach grows, so
    bisection on ``[0, rhs(0)]``."""
    E1u, E2u = upper

    def rhs(t):
        r = float(tb.tight_e1(E1u, t) + tb.tight_e2_out(E2u, t))
        return turn_time(gap, v, a) + turn_time(max(gap - r, 0.0), v, a)

    lo, hi = 0.0, rhs(0.0)
    for _ in range(60):
        mid = 0.5 * (lo + hi)
        lo, hi = (lo, mid) if mid >= rhs(mid) else (mid, hi)
    return lo


def _crossing_limit(pb, E1, E2, gap, vmax, amax, peaks, Tmax, upper=None, turns=False):
    """Condition 6 against the speed limit: the return crosses into ``F`` at least as late as
    the exit takes to reach the route (``gap`` from ``F``) at the limits, and there it must move
    inward faster than :func:`_crossing_need`; the reference's normal speed is at most
    ``vmax``. For transitions of any shape (``peaks[1] = 0``) the time is that of
    :func:`_band_time` (out and back to the band's edge; turning at the accel limit where
    ``turns``), the reach grown from ``upper`` (the largest bound the excursion can start
    from; default ``(E1, E2)``). The message when no plan can meet it, with the margin in
    seconds (the time outside after which the crossing asks more than the limit, against the
    least time outside) and the speed limit that would do; ``None`` when the bound does not
    prove it."""
    tb = pb.tight
    if not vmax or tb.rate < 0 or pb.geometry.moving:   # (a moving boundary has its own speed)
        return None
    e1, e2 = _lowest_at_boundary(tb, E1, E2)
    any_shape = not peaks[1]
    upper = (E1, E2) if upper is None else upper

    def t_reach(v, a=amax, g=gap):
        if any_shape:
            return _band_time(tb, g, v, a if turns else None, upper)
        out = peaks[0] * g / v
        if a and peaks[1]:
            out = max(out, math.sqrt(peaks[1] * g / a))
        return out

    T_lb = t_reach(vmax)
    if _crossing_need(tb, e1, e2, T_lb) <= vmax:
        return None
    # the time outside after which the crossing asks more than the limit
    lo, hi = 0.0, T_lb
    if _crossing_need(tb, e1, e2, 0.0) > vmax:
        T_allow = 0.0
    else:
        for _ in range(60):
            mid = 0.5 * (lo + hi)
            lo, hi = (mid, hi) if _crossing_need(tb, e1, e2, mid) <= vmax else (lo, mid)
        T_allow = lo
    # the speed limit at which the bound no longer proves it: need(t_reach(v)) <= v
    v_lo, v_hi = vmax, vmax
    while _crossing_need(tb, e1, e2, t_reach(v_hi)) > v_hi and v_hi < 1e4:
        v_lo, v_hi = v_hi, 2 * v_hi
    for _ in range(60):
        mid = 0.5 * (v_lo + v_hi)
        v_lo, v_hi = (mid, v_hi) if _crossing_need(tb, e1, e2, t_reach(mid)) > mid else \
            (v_lo, mid)
    need_v = _crossing_need(tb, e1, e2, T_lb)
    if any_shape:
        # the route's clearance whose least time outside is T_allow (it rises with the gap)
        g_lo, g_hi = 0.0, gap
        for _ in range(60):
            mid = 0.5 * (g_lo + g_hi)
            g_lo, g_hi = (mid, g_hi) if t_reach(vmax, g=mid) <= T_allow else (g_lo, mid)
        near = g_lo
        accel = ""
        if turns and amax and _crossing_need(tb, e1, e2, t_reach(vmax, None)) <= vmax:
            a_lo, a_hi = amax, amax
            while _crossing_need(tb, e1, e2, t_reach(vmax, a_hi)) > vmax:
                a_lo, a_hi = a_hi, 2 * a_hi
            for _ in range(60):
                mid = 0.5 * (a_lo + a_hi)
                a_lo, a_hi = ((mid, a_hi) if _crossing_need(tb, e1, e2, t_reach(vmax, mid))
                              > vmax else (a_lo, mid))
            accel = f", or the accel limit to at least {a_hi:.3g} m/s^2"
        how = (f"turning at the accel limit {amax:g} m/s^2" if turns and amax else
               "at the speed limit")
        return (f"condition 6 against the speed limit: the route is {gap:.4g} m from F, so the "
                f"return reaches the edge of the band where a state may be on the boundary "
                f"(sd = reach) at least {T_lb:.3g} s after leaving (out to the route and back, "
                f"{how}), and by then a state on the boundary may be pushed out at "
                f"{need_v:.3g} m/s, faster than the reference may cross back (speed limit "
                f"{vmax:g} m/s): it would have to be back within {T_allow:.3g} s of leaving, "
                f"short by {T_lb - T_allow:.3g} s. Raise the speed limit to at least "
                f"{v_hi:.3g} m/s{accel}, or bring the route within {near:.3g} m of F "
                f"({gap - near:.3g} m closer)")
    # the route's clearance that the speed limit would allow: reached within T_allow
    near = T_allow * vmax / peaks[0]
    if amax and peaks[1]:
        near = min(near, amax * T_allow ** 2 / peaks[1])
    return (f"condition 6 against the speed limit: the route is {gap:.4g} m from F, so the "
            f"reference is outside at least {T_lb:.3g} s before it returns, and by then a "
            f"state on the boundary may be pushed out at {need_v:.3g} m/s, faster than the "
            f"reference may cross back (speed limit {vmax:g} m/s): the return would have to "
            f"begin within {T_allow:.3g} s of leaving, short by {T_lb - T_allow:.3g} s. Raise "
            f"the speed limit to at least {v_hi:.3g} m/s, or bring the route within "
            f"{near:.3g} m of F ({gap - near:.3g} m closer)")


def planning_error(problem, bm, E1, E2, start, vmax, amax, attempts,
                   peaks=(SPEED_PEAK, ACCEL_PEAK)) -> PlanningError:
    """The error for a ladder that found no certified plan: the diagnosis and the attempts.

    Infeasible when the diagnosis is definite or IPOPT found the program infeasible;
    otherwise a solver failure.
    """
    dg = diagnose(problem, bm, E1, E2, start, vmax, amax, peaks)
    infeasible = dg.definite or any(a.infeasible for a in attempts)
    lines = "; ".join(dict.fromkeys(str(a) for a in attempts))
    said = (f" [{lines}]" if lines else
            " (not solved: the bound proves it)" if dg.definite else "")
    return PlanningError(dg.message + said,
                         FailureKind.INFEASIBLE if infeasible else FailureKind.SOLVER, attempts,
                         proven=dg.definite)    # a bound proves that no certified plan exists
