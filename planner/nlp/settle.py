"""Where a reference at rest settles until the state is certainly inside ``F``: the point, the
move there under the limits and the hold, or why no point will do, with the margin in seconds.

While the state is not certainly inside, the bound grows (:meth:`planner.bounds.BoundModel.grow`)
whether the reference moves or holds; the reach ``r(s) = reach(grow(E1, E2, s))`` is convex in
``s`` (it falls while the ``e1`` bound decays, to its least value at ``s*``, then rises). A
point ``q`` of depth ``d`` certifies from the level ``L = d - margin`` when the move there ends
no later than the last time ``s2(L)`` with ``r(s2) <= L``; the state is then certainly inside at
``max(T(q), s1(L))``, ``s1(L)`` the first such time (:meth:`~planner.bounds.BoundModel.hold_time`),
``T(q)`` the move's duration (:func:`move_time`).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from ..policy import PlanningError
from ..roots import bisect, bracket, least_satisfying

__all__ = ["MOVE_FLOOR", "Settle", "LimitInfeasible", "move_time", "lowest_reach", "last_time",
           "settle_point"]

MOVE_FLOOR = 0.2
"""The shortest move (s), whatever the limits."""

SPEED_PEAK = 1.875
"""Largest ``S'(r)`` of the smootherstep: the move's peak speed over its mean."""

ACCEL_PEAK = 10.0 / math.sqrt(3.0)
"""Largest ``|S''(r)|`` of the smootherstep."""

GRID = 41
"""Candidate points per side of the member's bounding box, then as many again around the best."""


def move_time(D, vmax=None, amax=None):
    """The duration of a rest-to-rest smootherstep move over ``D`` metres, as fast as the limits
    allow: ``max(0.2, 1.875 D / vmax, sqrt(10 / sqrt(3) D / amax))``.

    Examples
    --------
    >>> float(move_time(1.0, vmax=1.875, amax=100.0)), float(move_time(0.01))
    (1.0, 0.2)
    """
    T = np.maximum(MOVE_FLOOR, 0.0 * np.asarray(D, float))
    if vmax:
        T = np.maximum(T, SPEED_PEAK * np.asarray(D, float) / vmax)
    if amax:
        T = np.maximum(T, np.sqrt(ACCEL_PEAK * np.asarray(D, float) / amax))
    return T


def _reach(bm, E1, E2):
    return lambda s: bm.reach(*bm.grow(E1, E2, s))


def lowest_reach(bm, E1: float, E2: float) -> tuple[float, float]:
    """``(s*, r(s*))``: when the reach from ``(E1, E2)`` stops falling outside ``F``, and its
    value there (``s* = 0`` where it only rises).

    Examples
    --------
    >>> from planner.problem import as_problem
    >>> bm = as_problem("mocap-rectangle").bound_model("tight")
    >>> s, r = lowest_reach(bm, 1.612, 0.3317)
    >>> round(s, 2), round(r, 3)
    (0.82, 0.743)
    """
    r = _reach(bm, E1, E2)
    step = 1e-7
    slope = lambda s: r(s + step) - r(s)  # noqa: E731
    if slope(0.0) > 0:
        return 0.0, float(r(0.0))
    top = float(bracket(slope, (), start=1.0, limit=1e3))
    s = float(bisect(slope, 0.0, top if math.isfinite(top) else 1e3))
    return s, float(r(s))


def last_time(bm, E1: float, E2: float, level, lowest: tuple[float, float] | None = None):
    """``s2``: the last time the reach from ``(E1, E2)`` is at most ``level`` (elementwise;
    ``nan`` where it never is, ``inf`` where it stays below for 1e3 s).

    Examples
    --------
    >>> from planner.problem import as_problem
    >>> bm = as_problem("mocap-rectangle").bound_model("tight")
    >>> s2 = float(last_time(bm, 1.612, 0.3317, 1.0))
    >>> round(s2, 4), round(float(bm.reach(*bm.grow(1.612, 0.3317, s2))), 9)
    (1.5889, 1.0)
    """
    s_star, r_star = lowest or lowest_reach(bm, E1, E2)
    level = np.asarray(level, float)
    r = _reach(bm, E1, E2)
    h = lambda s: r(s) - level  # noqa: E731  (rising after s*)
    hi = bracket(h, level.shape, start=s_star + 1.0, limit=1e3)
    s2 = bisect(h, np.full(level.shape, s_star), np.where(np.isfinite(hi), hi, 1e3))
    return np.where(level < r_star, np.nan, np.where(np.isfinite(hi), s2, np.inf))


@dataclass(frozen=True)
class Settle:
    """A point to settle at, in the frame the search ran in, and its times.

    Attributes
    ----------
    point : numpy.ndarray
        The target, shape ``(2,)``.
    depth : float
        Its depth inside the member (m).
    move : float
        The move's duration there (s), :func:`move_time`.
    hold : float
        The hold after the move until the state is certainly inside (s).
    deepest : bool
        The target is the member's deepest point.
    """

    point: np.ndarray
    depth: float
    move: float
    hold: float
    deepest: bool


class LimitInfeasible(PlanningError):
    """No point certifies only because the move there is too slow under the limits: a typed
    infeasibility (``kind = "infeasible"``) with its numbers.

    Attributes
    ----------
    binding : str
        ``"speed"`` or ``"acceleration"``: the limit that sets the nearest move's time.
    move : float
        That move's time (s).
    allowed : float
        The last time the bound allows it to end (s); the margin is ``move - allowed``.
    speed, accel : float or None
        The least speed (acceleration) limit that would do, the other unchanged; ``None`` where
        that one alone would not.
    point : numpy.ndarray
        Where that move goes (the search's frame), ``depth`` (m) deep.
    """

    def __init__(self, message, *, binding, move, allowed, speed, accel, point, depth, proven):
        super().__init__(message, proven=proven)
        self.binding, self.move, self.allowed = binding, float(move), float(allowed)
        self.speed, self.accel = speed, accel
        self.point, self.depth = np.asarray(point, float), float(depth)

    @property
    def margin(self) -> float:
        """``move - allowed`` (s): how much quicker the move must be."""
        return self.move - self.allowed


@dataclass(frozen=True)
class Shortfall:
    """The candidate that comes nearest when none certifies: the move's time against the last
    time the bound allows (``allowed``), and where."""

    point: np.ndarray
    depth: float
    distance: float
    move: float
    allowed: float


def _candidates(region, p):
    """The member's deepest point, then a grid over its bounding box (inside points only)."""
    deep = np.asarray(region.deepest_point, float)
    x0, y0, x1, y1 = region.bounding_box()
    xs, ys = np.meshgrid(np.linspace(x0, x1, GRID), np.linspace(y0, y1, GRID))
    return np.vstack([deep[None], np.column_stack([xs.ravel(), ys.ravel()])])


def _evaluate(region, p, Q, bm, E1, E2, margin, lowest):
    depth = -np.asarray(region.signed_distance(Q), float).reshape(-1)
    D = np.hypot(*(Q - p).T)
    s2 = last_time(bm, E1, E2, depth - margin, lowest)
    return depth, D, s2


def _first_grid(region, p, bm, E1, E2, margin):
    """The candidates of :func:`_candidates` and what does not depend on the limits:
    ``(lowest, Q, depth, D, s2, s1)``, ``s1`` the first time the state is certainly inside
    there (``inf`` where it never is)."""
    p = np.asarray(p, float)
    lowest = lowest_reach(bm, E1, E2)
    Q = _candidates(region, p)
    depth, D, s2 = _evaluate(region, p, Q, bm, E1, E2, margin, lowest)
    ok = ~np.isnan(s2)
    s1 = np.where(ok, np.asarray(bm.hold_time(E1, E2, np.where(ok, depth - margin, 1e3)),
                                 float), np.inf)
    return lowest, Q, depth, D, s2, s1


def _search(region, p, bm, E1, E2, margin, vmax, amax, first=None, settle=True):
    """``(settle, shortfall)``: the quickest certifying point (the deepest point where it
    certifies), or ``None`` and the candidate of least shortfall (``None`` when no depth the
    member has lets the bound fall). ``first``: :func:`_first_grid`, when already made;
    ``settle=False``: only whether some point certifies (``(True, None)`` or ``(None, _)``)."""
    p = np.asarray(p, float)
    lowest, Q, depth, D, s2, s1 = first or _first_grid(region, p, bm, E1, E2, margin)
    ok = ~np.isnan(s2)
    if not ok.any():
        return None, None
    T = move_time(D, vmax, amax)
    fits = ok & (T <= s2)
    if fits[0]:
        return Settle(Q[0], float(depth[0]), float(T[0]), float(max(0.0, s1[0] - T[0])),
                      True), None
    if fits.any() and not settle:
        return True, None
    # refine around the best: the quickest certifying or, when none, the least shortfall
    x0, y0, x1, y1 = region.bounding_box()
    h = np.array([x1 - x0, y1 - y0]) / (GRID - 1)
    score = np.where(fits, np.maximum(T, s1), np.where(ok, 1e6 + T - s2, np.inf))
    c = Q[int(np.argmin(score))]
    xs, ys = np.meshgrid(np.linspace(c[0] - h[0], c[0] + h[0], GRID),
                         np.linspace(c[1] - h[1], c[1] + h[1], GRID))
    Q2 = np.column_stack([xs.ravel(), ys.ravel()])
    d2, D2, s22 = _evaluate(region, p, Q2, bm, E1, E2, margin, lowest)
    T2 = move_time(D2, vmax, amax)
    fits2 = ~np.isnan(s22) & (T2 <= s22)
    if not settle:
        return (True, None) if fits2.any() else (None, None)
    if fits.any() or fits2.any():
        s12 = np.asarray(bm.hold_time(E1, E2, np.where(fits2, d2 - margin, 1e3)), float)
        total = np.concatenate([np.where(fits, np.maximum(T, s1), np.inf),
                                np.where(fits2, np.maximum(T2, s12), np.inf)])
        Qa, da, Ta, s1a = (np.concatenate(v) for v in ((Q, Q2), (depth, d2), (T, T2),
                                                        (s1, s12)))
        i = int(np.argmin(total))
        return Settle(Qa[i], float(da[i]), float(Ta[i]), float(max(0.0, s1a[i] - Ta[i])),
                      False), None
    Qa, da, Da, Ta, s2a = (np.concatenate(v) for v in ((Q, Q2), (depth, d2), (D, D2), (T, T2),
                                                        (s2, s22)))
    i = int(np.nanargmin(np.where(np.isnan(s2a), np.inf, Ta - s2a)))
    return None, Shortfall(Qa[i], float(da[i]), float(Da[i]), float(Ta[i]), float(s2a[i]))


def _fits_with(region, p, bm, E1, E2, margin, vmax, amax, first=None) -> bool:
    """Some grid point certifies with the limits ``(vmax, amax)``."""
    return _search(region, p, bm, E1, E2, margin, vmax, amax, first, settle=False)[0] is not None


def _least(ok, x0: float):
    """:func:`planner.roots.least_satisfying` to 1e-3 relative, ``None`` past 1e3 ``x0``."""
    return least_satisfying(ok, x0, rtol=1e-3, limit=1e3)


def _proven(region, p, bm, E1, E2, vmax, amax) -> bool:
    """A bound proves that no reference under the limits, from rest at ``p``, brings the state
    certainly inside: a point ``D`` away is at most ``min(R, d0 + D)`` deep (the depth is
    1-Lipschitz), reached no sooner than ``max(D / vmax, sqrt(2 D / amax))`` (any shape, any
    end speed), by when the least reach ahead is ``r(max(that, s*))``. Both sides rise with
    ``D``, so the check on a grid of ``D`` compares each point's reach with the next point's
    depth."""
    s_star, _ = lowest_reach(bm, E1, E2)
    d0 = -float(region.signed_distance(np.asarray(p, float)))
    R = float(region.max_depth)
    Ds = np.linspace(0.0, max(R - d0, 0.0), 2001)
    t = np.zeros_like(Ds)
    if vmax:
        t = np.maximum(t, Ds / vmax)
    if amax:
        t = np.maximum(t, np.sqrt(2.0 * Ds / amax))
    r = np.asarray(bm.reach(*bm.grow(E1, E2, np.maximum(t, s_star))), float)
    deep = np.minimum(R, d0 + np.append(Ds[1:], Ds[-1]))
    return bool(np.all(r > deep))


def settle_point(region, p, bm, E1: float, E2: float, margin: float, vmax=None, amax=None,
                 *, uncertifiable=None, limits_note: str = "") -> Settle:
    """Where a reference at rest at ``p`` settles: the member's deepest point where the move
    there certifies (what the planner always did), else the point of ``region`` whose move and
    hold bring the state certainly inside soonest (a grid over its bounding box, refined around
    the best).

    Raises a proven :class:`PlanningError` from ``uncertifiable(where)`` (the caller's message
    about the errors) when the bound never falls to the member's depth, and a
    :class:`LimitInfeasible` naming the limits and the margin in seconds when it would with a
    quicker move: the nearest candidate's move time against the last time the bound allows, and the
    limits that would do (bisection on each, by the same search); proven where
    :func:`_proven` proves it.

    Examples
    --------
    >>> from planner.problem import as_problem
    >>> from planner.regions import Rectangle
    >>> bm = as_problem("mocap-rectangle").bound_model("tight")
    >>> F = Rectangle((0.0, 0.0), (3.0, 2.0), corner_radius=0.3)
    >>> st = settle_point(F, (-0.7608, -0.2922), bm, 1.612, 0.3317, 0.002, 1.5, 8.0)
    >>> st.deepest, round(st.move + st.hold, 2) < 1.0
    (False, True)
    """
    p = np.asarray(p, float)
    first = _first_grid(region, p, bm, E1, E2, margin)
    found, short = _search(region, p, bm, E1, E2, margin, vmax, amax, first)
    if found is not None:
        return found
    args = (region, p, bm, E1, E2, margin)
    say = uncertifiable or (lambda where: f"the state cannot be certified inside F {where}")
    R = float(region.max_depth)
    if short is None or not _fits_with(*args, None, None, first):
        raise PlanningError(say(f"even at the deepest point (depth {R:.3g} m)"), proven=True)
    T, s2 = short.move, short.allowed
    tv = SPEED_PEAK * short.distance / vmax if vmax else 0.0
    ta = math.sqrt(ACCEL_PEAK * short.distance / amax) if amax else 0.0
    named = []
    if vmax:
        named.append(f"the speed limit {vmax:g} m/s")
    if amax:
        named.append(f"the acceleration limit {amax:g} m/s^2")
    binding = "speed" if tv >= ta else "acceleration"
    raise_, v, a = [], None, None
    if vmax:
        v = _least(lambda v: _fits_with(*args, v, amax, first), vmax)
        if v is not None:
            raise_.append(f"the speed limit to at least {v:.3g} m/s")
    if amax:
        a = _least(lambda a: _fits_with(*args, vmax, a, first), amax)
        if a is not None:
            raise_.append(f"the acceleration limit to at least {a:.3g} m/s^2")
    if not raise_:
        f = _least(lambda f: _fits_with(*args, vmax and vmax * f, amax and amax * f * f,
                                        first), 1.0)
        if f is not None:
            raise_.append(f"both, the speed limit to at least {vmax * f:.3g} m/s and the "
                          f"acceleration limit to at least {amax * f * f:.3g} m/s^2")
    fix = "raise " + " or ".join(raise_) if raise_ else "raise the limits"
    msg = say(
        f"under the limits{limits_note}: the nearest move that could do it, "
        f"{short.distance:.3g} m to a point {short.depth:.3g} m deep, takes {T:.3g} s at "
        f"{' and '.join(named)} (the {binding} limit binds), but the bound's reach exceeds "
        f"that depth after {s2:.3g} s: short by {T - s2:.3g} s. A move of at most {s2:.3g} s "
        f"would do: {fix}")
    raise LimitInfeasible(msg, binding=binding, move=T, allowed=s2, speed=v, accel=a,
                          point=short.point, depth=short.depth,
                          proven=_proven(region, p, bm, E1, E2, vmax, amax))
