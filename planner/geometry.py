"""Regions and paths in the position plane, evaluated on numpy arrays and CasADi symbols alike.

Points are numpy arrays whose last axis holds the two position coordinates (shape ``(..., 2)``),
or CasADi column vectors of shape ``(2, 1)``; a scalar per point has shape ``(...)`` (a 1x1
CasADi expression). Times are numpy arrays of any shape or a CasADi scalar. A region gives its
signed distance and, for a moving query point, the closest boundary point ``x_b(t)`` and the
inward normal ``n(t)`` with their derivatives (a :class:`BoundaryFrame`); a path gives its
state ``(g, g', g'')``. These are all the designs, the certificate and the simulator see.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import casadi as ca
import numpy as np

__all__ = ["Disk", "CirclePath", "BoundaryFrame", "Geometry", "is_symbolic", "normal_speed_range"]


def is_symbolic(x) -> bool:
    """True for CasADi symbols and expressions."""
    return isinstance(x, (ca.SX, ca.MX, ca.DM))


def _dot(a, b):
    if is_symbolic(a) or is_symbolic(b):
        return ca.dot(a, b)
    return np.sum(a * b, axis=-1, keepdims=True)


def _sqrt(x):
    return ca.sqrt(x) if is_symbolic(x) else np.sqrt(x)


def _vec(x, y):
    """Stack two coordinates into a point (numpy ``(..., 2)`` or CasADi ``(2, 1)``)."""
    if is_symbolic(x) or is_symbolic(y):
        return ca.vertcat(x, y)
    x, y = np.broadcast_arrays(np.asarray(x, float), np.asarray(y, float))
    return np.stack([x, y], axis=-1)


def _const(p, like):
    if is_symbolic(like):
        return ca.DM(list(p))
    return np.asarray(p, dtype=float)


def _scalar(x):
    """A per-point scalar: drop the kept last axis of numpy reductions."""
    return x if is_symbolic(x) else x[..., 0]


@dataclass(frozen=True)
class BoundaryFrame:
    """The closest boundary point ``x_b`` to a moving point and the inward unit normal ``n``
    there, each with its first two time derivatives.

    The anchor at depth ``d`` is ``x_b + d n``: affine in the depth, the paper's cushion
    point for ``d = `` the cushion depth and ``x_b`` itself for ``d = 0``.
    """

    point: object
    velocity: object
    acceleration: object
    normal: object
    normal_rate: object
    normal_accel: object

    def as_tuple(self):
        """``(x_b, x_b', x_b'', n, n', n'')`` as :func:`planner.kinematics.blend_state` takes it."""
        return (self.point, self.velocity, self.acceleration, self.normal, self.normal_rate,
                self.normal_accel)

    def offset(self, depth):
        """Position, velocity and acceleration of the anchor ``x_b + depth n``."""
        return (self.point + depth * self.normal, self.velocity + depth * self.normal_rate,
                self.acceleration + depth * self.normal_accel)


@dataclass(frozen=True)
class Disk:
    """A closed disk ``F = {p : ||p - center|| <= radius}``.

    Examples
    --------
    >>> F = Disk((0.0, 0.0), 1.0)
    >>> float(F.signed_distance(np.array([2.0, 0.0])))
    1.0
    """

    center: tuple[float, float]
    radius: float

    def signed_distance(self, p):
        """Signed distance to the boundary, negative inside (shape ``(...)`` or 1x1)."""
        w = p - _const(self.center, p)
        return _scalar(_sqrt(_dot(w, w))) - self.radius

    def gradient(self, p):
        """Unit outward normal, the gradient of the signed distance."""
        w = p - _const(self.center, p)
        return w / _sqrt(_dot(w, w))

    def boundary_frame(self, q, qd, qdd) -> BoundaryFrame:
        """Closest boundary point and inward normal for the moving point ``q(t)``, exact.

        Examples
        --------
        >>> F = Disk((0.0, 0.0), 1.0)
        >>> q, qd, qdd = np.array([2.0, 0.0]), np.array([0.0, 2.0]), np.array([-2.0, 0.0])
        >>> fr = F.boundary_frame(q, qd, qdd)
        >>> [np.round(v, 6).tolist() for v in fr.offset(0.5)]
        [[0.5, 0.0], [0.0, 0.5], [-0.5, 0.0]]
        """
        c = _const(self.center, q)
        w, wd, wdd = q - c, qd, qdd
        r = _sqrt(_dot(w, w))
        u = w / r
        a = _dot(u, wd)                                  # radial rate r'
        ud = (wd - u * a) / r
        udd = (wdd - 2 * ud * a - u * (_dot(ud, wd) + _dot(u, wdd))) / r
        R = self.radius
        return BoundaryFrame(c + R * u, R * ud, R * udd, -u, -ud, -udd)

    def max_depth(self) -> float:
        """The deepest point inside (the centre)."""
        return self.radius


@dataclass(frozen=True)
class CirclePath:
    """A circle followed at constant angular rate: ``g(t) = c + R (cos phi, sin phi)``.

    Examples
    --------
    >>> g = CirclePath((0.0, 0.0), 2.0, math.pi / 5, 0.0)
    >>> g.speed, round(g.accel, 4)
    (1.2566370614359172, 0.7896)
    """

    center: tuple[float, float]
    radius: float
    rate: float
    phase: float

    def angle(self, t):
        """Polar angle ``phi(t)`` (unwrapped)."""
        return self.phase + self.rate * t

    def position(self, t):
        """Position, velocity and acceleration of ``g(t)``."""
        cos, sin = (ca.cos, ca.sin) if is_symbolic(t) else (np.cos, np.sin)
        phi = self.angle(t)
        R, w = self.radius, self.rate
        c = _vec(*self.center) if not is_symbolic(t) else ca.DM(list(self.center))
        p = c + R * _vec(cos(phi), sin(phi))
        v = R * w * _vec(-sin(phi), cos(phi))
        a = -R * w * w * _vec(cos(phi), sin(phi))
        return p, v, a

    @property
    def speed(self) -> float:
        """Speed along the path (m/s)."""
        return abs(self.rate) * self.radius

    @property
    def accel(self) -> float:
        """Centripetal acceleration along the path (m/s^2)."""
        return self.rate ** 2 * self.radius

    @property
    def period(self) -> float:
        """Time for one lap (s)."""
        return 2 * math.pi / abs(self.rate)


@dataclass(frozen=True)
class Geometry:
    """The region, the path and the layout of the state, as the reference needs them.

    Attributes
    ----------
    region, path
        The feedback region ``F`` and the desired path ``g(t)``.
    dim : int
        State dimension.
    position : (int, int)
        The state components that the region and the path constrain (``P``).
    others : "polar-angle" or tuple of float
        The non-position components of the reference.
    """

    region: object
    path: object
    dim: int
    position: tuple[int, int]
    others: object

    def path_state(self, t):
        """``(g, g', g'')`` at time(s) ``t``."""
        return self.path.position(t)

    def frame(self, t, path_state=None) -> BoundaryFrame:
        """The boundary frame at the path point ``g(t)``."""
        g = self.path_state(t) if path_state is None else path_state
        return self.region.boundary_frame(*g)

    def anchor(self, t, depth):
        """Position, velocity, acceleration of the path (``depth is None``) or of the point
        ``depth`` inside ``F`` closest to ``g(t)``."""
        g = self.path_state(t)
        if depth is None:
            return g
        return self.frame(t, g).offset(depth)

    @property
    def concentric(self) -> bool:
        """The path is a circle about the centre of a disk region."""
        return (isinstance(self.path, CirclePath) and isinstance(self.region, Disk)
                and np.allclose(self.path.center, self.region.center, rtol=0, atol=1e-12))

    def radius(self, t, depth):
        """Distance of an anchor from the region's centre (a disk: all anchors lie on one ray)."""
        p = self.anchor(t, depth)[0]
        c = self.region.center
        if is_symbolic(p):
            return ca.norm_2(p - ca.DM(list(c)))
        return np.linalg.norm(p - np.asarray(c), axis=-1)

    def others_at(self, t):
        """Non-position components of the reference and their derivatives, shape ``(N, n-2)``."""
        t = np.atleast_1d(np.asarray(t, float))
        if isinstance(self.others, str):
            val = self.path.angle(t)[:, None]
            return val, np.full_like(val, self.path.rate), np.zeros_like(val)
        val = np.broadcast_to(np.asarray(self.others, float), (t.size, len(self.others)))
        return val.copy(), np.zeros_like(val), np.zeros_like(val)


def normal_speed_range(region, p, v, radius):
    """The least and the largest ``nu(b) . v`` over the boundary points ``b`` within ``radius``
    of ``p`` (``nu``: the outward unit normal at ``b``); ``(+inf, -inf)`` where no boundary point
    is that near.

    It bounds how fast a point that may be anywhere within ``radius`` of ``p`` and on the
    boundary moves across it when it moves at ``v`` (the certificate's condition 6). For a disk
    the boundary points near ``p`` are an arc and the range is in closed form; otherwise it is
    taken over a dense sample of the boundary.

    Parameters
    ----------
    region : Disk or a region with ``boundary_points`` and ``inward_normal``
    p, v : (N, 2) arrays
    radius : (N,) array

    Examples
    --------
    >>> F = Disk((0.0, 0.0), 1.0)
    >>> lo, hi = normal_speed_range(F, np.array([[1.0, 0.0]]), np.array([[-2.0, 1.0]]),
    ...                             np.array([0.0]))
    >>> float(lo[0]), float(hi[0])
    (-2.0, -2.0)
    """
    p, v = np.atleast_2d(p), np.atleast_2d(v)
    radius = np.broadcast_to(np.asarray(radius, float), p.shape[:1])
    if isinstance(region, Disk):
        c, R = np.asarray(region.center, float), float(region.radius)
        w = p - c
        D = np.hypot(w[:, 0], w[:, 1])
        phi = np.arctan2(w[:, 1], w[:, 0])
        with np.errstate(divide="ignore", invalid="ignore"):
            cos_a = (R * R + D * D - radius * radius) / (2.0 * R * D)
        near = (np.abs(D - R) <= radius) | (D == 0) & (radius >= R)
        alpha = np.where(D > 0, np.arccos(np.clip(cos_a, -1.0, 1.0)), np.pi)
        speed = np.hypot(v[:, 0], v[:, 1])
        psi = np.arctan2(v[:, 1], v[:, 0])
        off = np.angle(np.exp(1j * (psi - phi)))          # the direction of v from the arc's middle
        # nu(theta) . v = |v| cos(theta - psi) over theta in [phi - alpha, phi + alpha]
        ends = speed * np.cos(np.abs(off) - alpha)         # at the arc's end nearer to psi
        far = speed * np.cos(np.abs(off) + alpha)          # at the other end
        hi = np.where(np.abs(off) <= alpha, speed, np.maximum(ends, far))
        anti = np.pi - np.abs(off)                         # the angle from the arc to -v
        lo = np.where(anti <= alpha, -speed, np.minimum(ends, far))
        return np.where(near, lo, np.inf), np.where(near, hi, -np.inf)
    members = getattr(region, "members", (region,))
    bpts = np.concatenate([np.asarray(m.boundary_points(2000), float)[:-1] for m in members])
    nu = -np.asarray(region.inward_normal(bpts), float)
    dist = np.hypot(p[:, None, 0] - bpts[None, :, 0], p[:, None, 1] - bpts[None, :, 1])
    proj = v @ nu.T
    inside = dist <= radius[:, None]
    return (np.where(inside, proj, np.inf).min(axis=1), np.where(inside, proj, -np.inf).max(axis=1))
