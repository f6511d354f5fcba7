"""A waypoint route that keeps to its polygon: straight legs joined by circular corner arcs.

Users give the corners of a route. A C2 spline through a few corners swings wide (six corners
of a 6 m x 5 m loop: up to 0.6 m outside the polygon). :func:`fillet_route` replaces each
corner ``P_i`` (turn ``phi_i``, the angle between the leg into it and the leg out of it) by the
arc of radius ``R`` tangent to both legs: it touches them at ``tau_i = R tan(|phi_i| / 2)``
before and after ``P_i``, and passes ``R (1 / cos(phi_i / 2) - 1)`` inside the corner. The
C2 spline of :class:`planner.paths.WaypointRoute` then runs through knots on those legs and
arcs (at most ``R`` apart on a leg, 15 degrees apart on an arc), so the route keeps the
reference's smoothness (continuous acceleration, bounded jerk) and follows the legs and the
arcs to within a small fraction of ``R`` (:func:`route_deviation` measures it; the tests bound
it at 2 % of ``R``).

:func:`route_deviation` is the largest distance from a route's samples to its polygon (its
legs and, when rounded, its arcs): what a scenario compares against ``path.deviation``.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

__all__ = ["Fillet", "fillets", "fillet_route", "route_deviation", "ARC_STEP", "RouteWarning",
           "warn_route"]

ARC_STEP = math.radians(15.0)
"""The largest angle between consecutive knots on a corner arc."""


@dataclass(frozen=True)
class Fillet:
    """The arc rounding one corner: it leaves the leg in at ``a``, joins the leg out at ``b``,
    about ``center``, turning by ``turn`` (rad, counter-clockwise positive)."""

    corner: int
    a: np.ndarray
    b: np.ndarray
    center: np.ndarray
    turn: float

    def points(self, step: float = ARC_STEP) -> np.ndarray:
        """Points on the arc from ``a`` (included) to ``b`` (excluded), at most ``step``
        apart in angle."""
        n = max(2, math.ceil(abs(self.turn) / step))
        r0 = self.a - self.center
        out = []
        for k in range(n):
            th = self.turn * k / n
            c, s = math.cos(th), math.sin(th)
            out.append(self.center + np.array([c * r0[0] - s * r0[1], s * r0[0] + c * r0[1]]))
        return np.array(out)


def _unit(v):
    return v / np.linalg.norm(v)


def fillets(points, radius: float, closed: bool) -> list:
    """The corner arcs of radius ``radius`` of the polygon through ``points`` (every vertex of
    a closed one, the inner vertices of an open one; none where the legs are collinear).

    Raises ``ValueError`` naming the corners when the arcs of a leg's two ends need more than
    the leg, or when the route turns back on itself at a corner.
    """
    P = np.asarray(points, float)
    n = len(P)
    corners = range(n) if closed else range(1, n - 1)
    out = {}
    for i in corners:
        d_in, d_out = _unit(P[i] - P[i - 1]), _unit(P[(i + 1) % n] - P[i])
        turn = math.atan2(d_in[0] * d_out[1] - d_in[1] * d_out[0], float(d_in @ d_out))
        if abs(turn) < 1e-9:
            continue
        if abs(turn) > math.pi - 1e-3:
            raise ValueError(f"points: the route turns back on itself at point {i}: it cannot "
                             f"be rounded (corner_radius)")
        tau = radius * math.tan(abs(turn) / 2)
        left = np.array([-d_in[1], d_in[0]]) * math.copysign(1.0, turn)
        a = P[i] - tau * d_in
        out[i] = Fillet(i, a, P[i] + tau * d_out, a + radius * left, turn)
    legs = range(n) if closed else range(n - 1)
    for i in legs:
        j = (i + 1) % n
        need = sum(float(np.linalg.norm(f.b - P[i]) if k == i else np.linalg.norm(f.a - P[j]))
                   for k, f in ((i, out.get(i)), (j, out.get(j))) if f is not None)
        length = float(np.linalg.norm(P[j] - P[i]))
        if need > length * (1 + 1e-9):
            raise ValueError(f"corner_radius = {radius:g}: the arcs at points {i} and {j} need "
                             f"{need:.4g} m of the {length:.4g} m leg between them (a smaller "
                             f"corner_radius fits)")
    return [out[i] for i in sorted(out)]


def fillet_route(points, radius: float, closed: bool) -> np.ndarray:
    """The knots of a route along the legs of ``points`` with each corner rounded by an arc of
    ``radius``: every leg's straight part cut in pieces of at most ``radius``, every arc in
    pieces of at most :data:`ARC_STEP`.

    Examples
    --------
    >>> K = fillet_route([(0, 0), (4, 0), (4, 3), (0, 3)], 0.5, True)
    >>> bool(np.all(np.abs(np.hypot(*(K[(K[:, 0] > 3.5) & (K[:, 1] < 0.5)] - (3.5, 0.5)).T)
    ...                    - 0.5) < 1e-12))                     # the corner at (4, 0): its arc
    True
    """
    P = np.asarray(points, float)
    n = len(P)
    arcs = {f.corner: f for f in fillets(P, radius, closed)}
    knots = []
    for i in range(n if closed else n - 1):
        j = (i + 1) % n
        if i in arcs:
            knots.extend(arcs[i].points())
            start = arcs[i].b
        else:
            start = P[i]
        end = arcs[j].a if j in arcs else P[j]
        span = float(np.linalg.norm(end - start))
        pieces = max(1, math.ceil(span / radius - 1e-9)) if span > 1e-9 else 0
        knots.extend(start + (end - start) * k / pieces for k in range(pieces))
    if not closed:
        knots.append(P[-1])
    K = np.array(knots)
    keep = np.r_[True, np.linalg.norm(np.diff(K, axis=0), axis=1) > 1e-9 * max(1.0, radius)]
    return K[keep]


def _segment_distance(X, p, q):
    d = q - p
    s = np.clip(((X - p) @ d) / float(d @ d), 0.0, 1.0)
    return np.linalg.norm(X - (p + s[:, None] * d), axis=1)


def _arc_distance(X, f: Fillet):
    r0 = f.a - f.center
    R = float(np.linalg.norm(r0))
    rel = X - f.center
    ang = np.arctan2(r0[0] * rel[:, 1] - r0[1] * rel[:, 0], rel @ r0) * math.copysign(1.0, f.turn)
    on = (ang >= 0) & (ang <= abs(f.turn))
    ends = np.minimum(np.linalg.norm(X - f.a, axis=1), np.linalg.norm(X - f.b, axis=1))
    return np.where(on, np.abs(np.linalg.norm(rel, axis=1) - R), ends)


def route_deviation(samples, points, radius: float, closed: bool) -> tuple[float, np.ndarray]:
    """The largest distance from ``samples`` (``(N, 2)``, points of a route) to the polygon of
    ``points`` (its straight legs, and its corner arcs when ``radius > 0``), and the sample
    where it is reached.

    Examples
    --------
    >>> d, at = route_deviation([(2.0, 0.5), (1.0, -0.1)], [(0, 0), (4, 0), (4, 3)], 0.0, False)
    >>> round(d, 6), at.tolist()
    (0.5, [2.0, 0.5])
    """
    X = np.asarray(samples, float)
    P = np.asarray(points, float)
    n = len(P)
    arcs = {f.corner: f for f in (fillets(P, radius, closed) if radius > 0 else [])}
    best = np.full(len(X), np.inf)
    for i in range(n if closed else n - 1):
        j = (i + 1) % n
        p = arcs[i].b if i in arcs else P[i]
        q = arcs[j].a if j in arcs else P[j]
        if np.linalg.norm(q - p) > 1e-12:
            best = np.minimum(best, _segment_distance(X, p, q))
    for f in arcs.values():
        best = np.minimum(best, _arc_distance(X, f))
    k = int(np.argmax(best))
    return float(best[k]), X[k]


class RouteWarning(UserWarning):
    """A waypoint route strays from its polygon by more than ``path.deviation``."""


def warn_route(problem, stacklevel: int = 3) -> None:
    """Warn (:class:`RouteWarning`) when the problem's route strays from its polygon
    (:attr:`planner.problem.Problem.route_warning`)."""
    import warnings

    message = problem.route_warning
    if message:
        warnings.warn(f"{problem.name}: {message}", RouteWarning, stacklevel=stacklevel)
