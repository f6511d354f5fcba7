"""A feedback region that moves: a known rigid motion of its frame, and the region it carries.

A region ``F0`` written at its centre ``o`` (a disk's, ellipse's or rectangle's ``center``, a
polygon's vertex mean) moves by a translation ``c(t)`` and a rotation ``theta(t) = spin t``
about its moving centre:

    F(t) = {o + c(t) + R(theta(t)) (q - o) : q in F0}.

Every query of a moving region is the static region's in its own frame: a world point ``p`` at
time ``t`` is the body point ``q = o + R(-theta) (p - o - c)``, so ``sd(p, t) = sd_0(q)``, the
closest point and the normal are the static ones carried back, and a moving point's frame is
the static frame of its body-frame motion carried back with the rates of the motion.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from functools import cached_property
from typing import ClassVar

import casadi as ca
import numpy as np

from .checks import finite, pair
from .kinematics import curve_state, quintic_coefficients
from .paths import CirclePath, Lemniscate, WaypointRoute, heading_rates
from .regions import BoundaryFrame, is_symbolic

__all__ = ["RegionMotion", "MovingRegion", "MovingUnion", "CarriedPath", "moving_region",
           "MOTION_KINDS", "region_centre"]

MOTION_KINDS = ("circle", "lemniscate", "waypoints", "linear")
"""The kinds of a region's motion."""

RIDE_PIECE = 0.25
"""The longest piece (s) of a reference riding in a moving region (:meth:`MovingRegion.ride`)."""

_TABLE_STEP = 4e-3
"""Step (s) of the B-spline table of a lemniscate's or a route's translation (CasADi)."""


def _J(w):
    """``w`` turned by +90 degrees, ``(..., 2)`` arrays or CasADi columns."""
    if is_symbolic(w):
        return ca.vertcat(-w[1], w[0])
    return np.stack([-w[..., 1], w[..., 0]], axis=-1)


def _turn(w, c, s):
    """``R(theta) w`` with ``c = cos theta``, ``s = sin theta``."""
    if is_symbolic(w):
        return ca.vertcat(c * w[0] - s * w[1], s * w[0] + c * w[1])
    c, s = np.asarray(c)[..., None], np.asarray(s)[..., None]
    return np.concatenate([c * w[..., :1] - s * w[..., 1:], s * w[..., :1] + c * w[..., 1:]],
                          axis=-1)


def region_centre(region) -> tuple[float, float]:
    """The point a region's motion carries: its ``center``, or a polygon's vertex mean.

    Examples
    --------
    >>> from planner.regions import Disk, Polygon
    >>> square = Polygon(((0, 0), (2, 0), (2, 2), (0, 2)))
    >>> region_centre(Disk((1.0, 2.0), 0.5)), region_centre(square)
    ((1.0, 2.0), (1.0, 1.0))
    """
    if hasattr(region, "center"):
        return tuple(float(v) for v in region.center)
    V = np.asarray(region.vertices, float)
    m = V.mean(axis=0)
    return float(m[0]), float(m[1])


@dataclass(frozen=True)
class RegionMotion:
    """A known rigid motion: the translation ``c(t)`` and the rotation ``theta(t) = spin t``.

    ``c(t)`` is ``carrier.position(t) - origin + velocity t``: a circle's or a lemniscate's
    position about the origin (the region orbits where it is written), a waypoint route's
    position minus its first point, or a constant velocity. Build one with :meth:`circle`,
    :meth:`lemniscate`, :meth:`waypoints` or :meth:`linear`.

    Examples
    --------
    >>> m = RegionMotion.circle(radius=1.5, rate=0.2)
    >>> c, v, a = m.translation(0.0)
    >>> c.tolist(), (v.round(12) + 0.0).tolist(), round(m.peak_speed(extent=1.0), 12)
    ([1.5, 0.0], [0.0, 0.3], 0.3)
    >>> RegionMotion.linear((0.1, 0.0), spin=0.05).peak_speed(extent=2.0)
    0.2
    """

    kind: str
    carrier: object = None
    origin: tuple = (0.0, 0.0)
    velocity: tuple = (0.0, 0.0)
    spin: float = 0.0

    def __post_init__(self):
        if self.kind not in MOTION_KINDS:
            raise ValueError(f"motion.kind = {self.kind!r}: must be one of "
                             + ", ".join(f'"{k}"' for k in MOTION_KINDS))
        object.__setattr__(self, "spin", finite(self.spin, "spin"))
        object.__setattr__(self, "velocity", tuple(float(v) for v in pair(self.velocity,
                                                                           "velocity")))

    # -- constructors -------------------------------------------------------------------------
    @classmethod
    def circle(cls, radius, rate, phase=0.0, spin=0.0) -> "RegionMotion":
        """``c(t) = radius (cos(phase + rate t), sin(phase + rate t))``."""
        return cls("circle", CirclePath((0.0, 0.0), radius, rate, phase), spin=spin)

    @classmethod
    def lemniscate(cls, half_width, rate, phase=0.0, angle=0.0, spin=0.0) -> "RegionMotion":
        """``c(t)`` the lemniscate path's position with its centre at the origin."""
        return cls("lemniscate", Lemniscate((0.0, 0.0), half_width, rate, phase, angle),
                   spin=spin)

    @classmethod
    def waypoints(cls, points, speed, closed=True, spin=0.0) -> "RegionMotion":
        """``c(t)`` the route's position minus its first point (``c(0) = 0``)."""
        route = WaypointRoute(points, speed, closed)
        return cls("waypoints", route, origin=route.points[0], spin=spin)

    @classmethod
    def linear(cls, velocity, spin=0.0) -> "RegionMotion":
        """``c(t) = velocity t``."""
        return cls("linear", velocity=velocity, spin=spin)

    # -- the motion ---------------------------------------------------------------------------
    def translation(self, t):
        """``(c, c', c'')`` at time(s) ``t``: ``(..., 2)`` arrays, or CasADi columns of a
        CasADi time (a lemniscate's and a route's from a cubic B-spline table of one lap)."""
        if is_symbolic(t):
            return self._symbolic(t)
        t = np.asarray(t, float)
        vel = np.broadcast_to(np.asarray(self.velocity), t.shape + (2,))
        c = t[..., None] * vel
        if self.carrier is None:
            return c, vel.copy(), np.zeros(t.shape + (2,))
        p, v, a = self.carrier.state(t)
        return p - np.asarray(self.origin) + c, v + vel, a

    def _symbolic(self, t):
        vel = ca.DM(list(self.velocity))
        if self.carrier is None:
            return vel * t, vel, ca.DM.zeros(2)
        if isinstance(self.carrier, CirclePath):
            p, v, a = self.carrier.state(t)
            return p + vel * t, v + vel, a
        out = self._table(self._lap_time(t))
        return out[0:2] - ca.DM(list(self.origin)) + vel * t, out[2:4] + vel, out[4:6]

    def _lap_time(self, t):
        car = self.carrier
        if car.closed:
            return t - car.period * ca.floor(t / car.period)
        return ca.fmin(ca.fmax(t, -1.0), car.duration + 1.0)

    @cached_property
    def _table(self):
        car = self.carrier
        lo, hi = (0.0, car.period) if car.closed else (-1.0, car.duration + 1.0)
        n = int(math.ceil((hi - lo) / _TABLE_STEP)) + 1
        t = np.linspace(lo, hi, n)
        data = np.column_stack(car.state(t))
        return ca.interpolant("motion_table", "bspline", [t], data.ravel(order="C"))

    def angle(self, t):
        """``theta(t) = spin t``."""
        return self.spin * t if is_symbolic(t) else self.spin * np.asarray(t, float)

    @property
    def period(self) -> float:
        """The time after which the region is where it started (``inf``: never)."""
        if self.carrier is None or not self.carrier.closed:
            return math.inf if any(self.velocity) or self.carrier is not None \
                else (2 * math.pi / abs(self.spin) if self.spin else math.inf)
        if any(self.velocity):
            return math.inf
        T = self.carrier.period
        if self.spin == 0.0:
            return T
        turns = abs(self.spin) * T / (2 * math.pi)
        return T if abs(turns - round(turns)) < 1e-12 else math.inf

    def peak_speed(self, extent: float) -> float:
        """The largest speed of a point within ``extent`` of the moving centre:
        ``max |c'| + |spin| extent`` (m/s)."""
        lin = (float(self.carrier.peak_speed) if self.carrier is not None
               else float(np.hypot(*self.velocity)))
        return lin + abs(self.spin) * float(extent)

    def peak_accel(self, extent: float) -> float:
        """The largest acceleration of a point within ``extent`` of the moving centre:
        ``max |c''| + spin^2 extent`` (m/s^2)."""
        car = float(self.carrier.peak_accel) if self.carrier is not None else 0.0
        return car + self.spin ** 2 * float(extent)



# ----------------------------------------------------------------------------------------------
@dataclass(frozen=True)
class MovingRegion:
    """A convex region carried by a :class:`RegionMotion`: ``F(t) = o + c(t) + R(theta)(F0 - o)``.

    Points are ``(..., 2)`` arrays with times broadcast to ``(...)``; the signed distance also
    takes a CasADi point and time (2x1 column, scalar).

    Examples
    --------
    >>> from planner.regions import Disk
    >>> F = MovingRegion(Disk((0.0, 0.0), 1.0), RegionMotion.linear((1.0, 0.0)))
    >>> F.signed_distance([[2.5, 0.0], [2.5, 0.0]], [0.0, 2.0]).tolist()
    [1.5, -0.5]
    >>> F.normal_velocity([3.0, 0.0], 2.0).item()   # the boundary at (3, 0) moves out at 1 m/s
    1.0
    """

    region: object
    motion: RegionMotion
    centre: tuple = field(init=False)

    kind: ClassVar[str] = "moving"

    def __post_init__(self):
        object.__setattr__(self, "centre", region_centre(self.region))

    @property
    def members(self) -> tuple:
        return (self,)

    @property
    def smooth_boundary(self) -> bool:
        return self.region.smooth_boundary

    @property
    def max_depth(self) -> float:
        """The inradius (the motion is rigid)."""
        return float(self.region.max_depth)

    # -- frames -------------------------------------------------------------------------------
    def _pose(self, t):
        """``(c, c', c'', cos theta, sin theta, theta', theta'')`` at ``t``."""
        c, cd, cdd = self.motion.translation(t)
        th = self.motion.angle(t)
        if is_symbolic(t):
            return c, cd, cdd, ca.cos(th), ca.sin(th), self.motion.spin, 0.0
        return c, cd, cdd, np.cos(th), np.sin(th), self.motion.spin, 0.0

    def _o(self, like):
        return ca.DM(list(self.centre)) if is_symbolic(like) else np.asarray(self.centre)

    def to_body(self, p, t):
        """The body point ``q = o + R(-theta)(p - o - c)`` of the world point ``p`` at ``t``."""
        if not is_symbolic(p) and not is_symbolic(t):
            p, t = _broadcast(p, t)
        c, _, _, co, si, _, _ = self._pose(t)
        o = self._o(p if is_symbolic(p) else c)
        return o + _turn(p - o - c, co, -si)

    def to_world(self, q, t):
        """The world point ``o + c + R(theta)(q - o)`` of the body point ``q`` at ``t``."""
        if not is_symbolic(q) and not is_symbolic(t):
            q, t = _broadcast(q, t)
        c, _, _, co, si, _, _ = self._pose(t)
        o = self._o(q if is_symbolic(q) else c)
        return o + c + _turn(q - o, co, si)

    def state_to_body(self, p, v, a, t):
        """The body-frame position, velocity and acceleration of a moving world point.

        With ``w = R(-theta)(p - o - c)``: ``q' = R(-theta)(p' - c') - theta' J w`` and
        ``q'' = R(-theta)(p'' - c'') - 2 theta' J R(-theta)(p' - c') - theta'^2 w
        - theta'' J w`` (``J`` the quarter turn)."""
        c, cd, cdd, co, si, w1, w2 = self._pose(t)
        o = self._o(p if is_symbolic(p) else c)
        w = _turn(p - o - c, co, -si)
        wd = _turn(v - cd, co, -si)
        wdd = _turn(a - cdd, co, -si)
        return o + w, wd - w1 * _J(w), wdd - 2.0 * w1 * _J(wd) - w1 * w1 * w - w2 * _J(w)

    def state_to_world(self, q, qd, qdd, t):
        """The world position, velocity and acceleration of a moving body point: with
        ``u = q - o``, ``p' = c' + R(theta)(u' + theta' J u)`` and ``p'' = c'' +
        R(theta)(u'' + 2 theta' J u' + theta'' J u - theta'^2 u)``."""
        c, cd, cdd, co, si, w1, w2 = self._pose(t)
        o = self._o(q if is_symbolic(q) else c)
        u = q - o
        return (o + c + _turn(u, co, si), cd + _turn(qd + w1 * _J(u), co, si),
                cdd + _turn(qdd + 2.0 * w1 * _J(qd) + w2 * _J(u) - w1 * w1 * u, co, si))

    def vector_to_world(self, n, nd, ndd, t):
        """A body-frame vector field along a motion (a normal) and its rates, in the world."""
        _, _, _, co, si, w1, w2 = self._pose(t)
        return (_turn(n, co, si), _turn(nd + w1 * _J(n), co, si),
                _turn(ndd + 2.0 * w1 * _J(nd) + w2 * _J(n) - w1 * w1 * n, co, si))

    # -- queries ------------------------------------------------------------------------------
    def signed_distance(self, p, t):
        """``sd_0(q)`` of the body point: the exact signed distance to ``F(t)``, negative inside;
        also of a CasADi point and time."""
        return self.region.signed_distance(self.to_body(p, t))

    def contains(self, p, t):
        """``signed_distance(p, t) <= 0``."""
        return self.signed_distance(p, t) <= 0

    def closest_point(self, p, t):
        """The closest boundary point of ``F(t)``, ``(..., 2)``."""
        return self.to_world(self.region.closest_point(self.to_body(p, t)), t)

    def inward_normal(self, p, t):
        """The inward unit normal of ``F(t)`` at the closest boundary point, ``(..., 2)``."""
        p, t = _broadcast(p, t)
        _, _, _, co, si, _, _ = self._pose(t)
        return _turn(self.region.inward_normal(self.to_body(p, t)), co, si)

    def outward_normal(self, p, t):
        """``-inward_normal``."""
        return -self.inward_normal(p, t)

    def boundary_velocity(self, b, t):
        """The velocity of the region's material point at ``b``: ``c' + theta' J (b - o - c)``."""
        b, t = _broadcast(b, t)
        c, cd, _, _, _, w1, _ = self._pose(t)
        return cd + w1 * _J(b - np.asarray(self.centre) - c)

    def normal_velocity(self, p, t):
        """The boundary's outward normal velocity at the closest point to ``p``, ``(...)``: how
        fast ``F(t)`` grows there (negative: it recedes)."""
        b = self.closest_point(p, t)
        nu = self.outward_normal(p, t)
        return np.sum(nu * self.boundary_velocity(b, t), axis=-1)

    def boundary_frame(self, q, qd, qdd, t) -> BoundaryFrame:
        """The closest boundary point of ``F(t)`` to a moving point and the inward normal there,
        with two time derivatives: the static frame of the point's body-frame motion, carried
        back into the world (:meth:`state_to_world`, :meth:`vector_to_world`)."""
        q, qd, qdd = (np.asarray(x, float) for x in (q, qd, qdd))
        q, t = _broadcast(q, t)
        qd, qdd = np.broadcast_to(qd, q.shape), np.broadcast_to(qdd, q.shape)
        body = self.state_to_body(q, qd, qdd, t)
        f = self.region.boundary_frame(*body)
        return BoundaryFrame(*self.state_to_world(f.point, f.velocity, f.acceleration, t),
                             *self.vector_to_world(f.normal, f.normal_rate, f.normal_accel, t))

    def carry(self, body, t0: float, t1: float, piece: float = RIDE_PIECE) -> list:
        """A motion written in the region's frame, ``body(t) -> (q, q', q'')`` (``(N, 2)``
        arrays of times ``(N,)``), as world curves: per piece of at most ``piece`` seconds the
        quintic that matches the carried point's world position, velocity and acceleration at
        both ends (:func:`planner.kinematics.quintic_coefficients`), so C2 across the pieces.

        Returns ``[(start, duration, coefficients (6, 2)), ...]``. The quintic's error is at
        most ``h^6 max |w^(6)| / 46080`` on a piece of ``h`` seconds (``w`` the carried point;
        Hermite interpolation's remainder): under 1e-9 m for the motions of the built-in
        scenarios (tested).
        """
        n = max(1, int(math.ceil((t1 - t0) / piece - 1e-9)))
        knots = np.linspace(t0, t1, n + 1)
        q, qd, qdd = (np.broadcast_to(np.asarray(v, float), (n + 1, 2)) for v in body(knots))
        z = np.hstack(self.state_to_world(q, qd, qdd, knots))
        h = (t1 - t0) / n
        return [(float(knots[k]), h, quintic_coefficients(z[k], z[k + 1], h)) for k in range(n)]

    def ride(self, q, t0: float, t1: float, piece: float = RIDE_PIECE) -> list:
        """The reference at rest in the region's frame at the body point ``q`` over ``[t0,
        t1]``, as world curves (:meth:`carry`).

        Examples
        --------
        >>> from planner.regions import Disk
        >>> F = MovingRegion(Disk((0.0, 0.0), 1.0), RegionMotion.circle(1.5, 0.2))
        >>> [(round(a, 3), round(T, 3)) for a, T, _ in F.ride((0.5, 0.0), 0.0, 0.6)]
        [(0.0, 0.2), (0.2, 0.2), (0.4, 0.2)]
        """
        q = np.asarray(q, float)
        return self.carry(lambda t: (q, np.zeros(2), np.zeros(2)), t0, t1, piece)

    def move(self, a, b, t0: float, T: float, piece: float = RIDE_PIECE) -> list:
        """From rest at the body point ``a`` to rest at ``b`` in the region's frame, the
        smootherstep along the straight line over ``T`` seconds, as world curves
        (:meth:`carry`)."""
        c = quintic_coefficients(np.r_[a, 0, 0, 0, 0], np.r_[b, 0, 0, 0, 0], T)

        def body(t):
            tau = np.clip(np.asarray(t, float) - t0, 0.0, T)[:, None]
            return curve_state(list(c), tau)

        return self.carry(body, t0, t0 + T, piece)

    def boundary_points(self, t, n: int = 400) -> np.ndarray:
        """``(n, 2)`` points of the boundary of ``F(t)`` at one time ``t``."""
        pts = np.asarray(self.region.boundary_points(n), float)
        return self.to_world(pts, np.full(pts.shape[0], float(t)))

    def extent(self) -> float:
        """The largest distance of a point of ``F0`` from the centre ``o`` (m)."""
        pts = np.asarray(self.region.boundary_points(2000), float)
        return float(np.max(np.hypot(*(pts - np.asarray(self.centre)).T)))


def _broadcast(p, t):
    p = np.asarray(p, float)
    t = np.asarray(t, float)
    shape = np.broadcast_shapes(p.shape[:-1], t.shape)
    return np.broadcast_to(p, shape + (2,)), np.broadcast_to(t, shape)


# ----------------------------------------------------------------------------------------------
@dataclass(frozen=True)
class MovingUnion:
    """Disjoint convex regions, each carried by its own motion (a still one for a static member).

    The signed distance is the least member's; the closest point, normal and frame are those of
    the nearest member at that time.

    Examples
    --------
    >>> from planner.regions import Disk
    >>> F = MovingUnion((MovingRegion(Disk((0.0, 0.0), 1.0), RegionMotion.linear((1.0, 0.0))),
    ...                  MovingRegion(Disk((5.0, 0.0), 1.0), RegionMotion.linear((0.0, 0.0)))))
    >>> F.signed_distance([[3.0, 0.0], [3.0, 0.0]], [0.0, 2.5]).tolist(), F.nearest([3.0, 0.0], 2.5)
    ([1.0, -0.5], 0)
    """

    regions: tuple

    kind: ClassVar[str] = "moving union"

    @property
    def members(self) -> tuple:
        return tuple(self.regions)

    @property
    def smooth_boundary(self) -> bool:
        return all(r.smooth_boundary for r in self.regions)

    def signed_distance(self, p, t):
        """The least member's signed distance (also of a CasADi point and time)."""
        if is_symbolic(p) or is_symbolic(t):
            out = self.regions[0].signed_distance(p, t)
            for r in self.regions[1:]:
                out = ca.fmin(out, r.signed_distance(p, t))
            return out
        return np.min(np.stack([r.signed_distance(p, t) for r in self.regions]), axis=0)

    def contains(self, p, t):
        return self.signed_distance(p, t) <= 0

    def nearest(self, p, t):
        """Index of the nearest member at ``t`` (by signed distance), shape ``(...)``."""
        out = np.argmin(np.stack([r.signed_distance(p, t) for r in self.regions]), axis=0)
        return int(out) if np.ndim(out) == 0 else out

    def _choose(self, p, t, what):
        m = np.asarray(self.nearest(p, t))
        vals = np.stack([getattr(r, what)(p, t) for r in self.regions])
        return np.take_along_axis(vals, m[None, ..., None] if vals.ndim > m.ndim + 1
                                  else m[None], axis=0)[0]

    def closest_point(self, p, t):
        return self._choose(p, t, "closest_point")

    def inward_normal(self, p, t):
        return self._choose(p, t, "inward_normal")

    def outward_normal(self, p, t):
        return -self.inward_normal(p, t)

    def normal_velocity(self, p, t):
        return self._choose(p, t, "normal_velocity")

    @property
    def max_depth(self) -> float:
        return max(r.max_depth for r in self.regions)

    def boundary_points(self, t, n: int = 400) -> list:
        """One closed ``(n, 2)`` polyline per member at time ``t``."""
        return [r.boundary_points(t, n) for r in self.regions]


def moving_region(members, motions):
    """The region of ``members`` (convex regions) carried by ``motions`` (one per member, or
    ``None`` for a static one): a :class:`MovingRegion` for one member, else a
    :class:`MovingUnion`.

    Examples
    --------
    >>> from planner.regions import Disk
    >>> type(moving_region([Disk((0.0, 0.0), 1.0)], [RegionMotion.linear((1.0, 0.0))])).__name__
    'MovingRegion'
    """
    still = RegionMotion.linear((0.0, 0.0))
    regs = tuple(MovingRegion(m, still if mo is None else mo) for m, mo in zip(members, motions))
    return regs[0] if len(regs) == 1 else MovingUnion(regs)


@dataclass(frozen=True)
class CarriedPath:
    """A path written in a moving region's frame, in the world:
    ``g_world(t) = o + c(t) + R(theta(t)) (g(t) - o)``.

    It has the interface of :mod:`planner.paths` (``state``, ``position``, ``heading``...). The
    world path repeats only when the motion and the path share a period, so it is treated as
    open over ``horizon`` (its peaks are taken over ``[0, horizon]``).

    Examples
    --------
    >>> from planner.paths import CirclePath
    >>> from planner.regions import Disk
    >>> F = MovingRegion(Disk((0.0, 0.0), 1.0), RegionMotion.linear((0.5, 0.0)))
    >>> g = CarriedPath(CirclePath((0.0, 0.0), 2.0, 0.25), F, horizon=100.0)
    >>> g.position(4.0).round(6).tolist(), g.closed     # (2, 0) + 2 (cos 1, sin 1)
    ([3.080605, 1.682942], False)
    """

    path: object
    region: MovingRegion
    horizon: float

    kind: ClassVar[str] = "carried"
    closed: ClassVar[bool] = False

    @property
    def duration(self) -> float:
        return float(self.horizon)

    @property
    def period(self) -> float:
        return math.inf

    def _derivs(self, t):
        """World position, velocity, acceleration and jerk (the spin is constant:
        ``p''' = c''' + R(theta)(u''' + 3 w J u'' - 3 w^2 u' - w^3 J u)``)."""
        t = np.asarray(t, float)
        u, ud, udd, uddd = self.path._derivs(t)
        p, v, a = self.region.state_to_world(u, ud, udd, t)
        m = self.region.motion
        w = m.spin
        _, _, _, co, si, _, _ = self.region._pose(t)
        u0 = u - np.asarray(self.region.centre)
        cddd = (m.carrier._derivs(t)[3] if m.carrier is not None else np.zeros_like(u))
        j = cddd + _turn(uddd + 3 * w * _J(udd) - 3 * w * w * ud - w ** 3 * _J(u0), co, si)
        return p, v, a, j

    def state(self, t):
        """``(position, velocity, acceleration)``, each ``(..., 2)``."""
        return self._derivs(t)[:3]

    def position(self, t):
        return self._derivs(t)[0]

    def velocity(self, t):
        return self._derivs(t)[1]

    def acceleration(self, t):
        return self._derivs(t)[2]

    def jerk(self, t):
        return self._derivs(t)[3]

    def sample(self, n: int = 400) -> np.ndarray:
        return self.position(np.linspace(0.0, self.horizon, n))

    def heading(self, t):
        """Tangent angle, unwrapped along ``[0, horizon]`` (a grid of it picks the turn)."""
        t = np.asarray(t, float)
        tt, unw = self._heading_table
        v = self._derivs(t)[1]
        raw = np.arctan2(v[..., 1], v[..., 0])
        ref = np.interp(t, tt, unw)
        return raw + 2 * np.pi * np.round((ref - raw) / (2 * np.pi))

    @cached_property
    def _heading_table(self):
        tt = np.linspace(-1.0, self.horizon + 1.0, max(4097, int(self.horizon * 50)))
        v = self._derivs(tt)[1]
        return tt, np.unwrap(np.arctan2(v[:, 1], v[:, 0]))

    def _heading_derivs(self, t):
        return heading_rates(*self._derivs(t)[1:])

    def heading_rate(self, t):
        return self._heading_derivs(t)[0]

    def heading_accel(self, t):
        return self._heading_derivs(t)[1]

    def _peak(self, k):
        t = np.linspace(0.0, self.horizon, max(8193, int(self.horizon * 200)))
        x = self._derivs(t)[k]
        return float(np.max(np.hypot(x[:, 0], x[:, 1])))

    @cached_property
    def peak_speed(self) -> float:
        """The largest speed over ``[0, horizon]`` (sampled every 5 ms or finer)."""
        return self._peak(1)

    @cached_property
    def peak_accel(self) -> float:
        """The largest acceleration over ``[0, horizon]`` (sampled every 5 ms or finer)."""
        return self._peak(2)
