"""Regions and paths in the position plane, evaluated on numpy arrays and CasADi symbols alike.

Points are numpy arrays whose last axis holds the two position coordinates (shape ``(..., 2)``),
or CasADi column vectors of shape ``(2, 1)``. Times are numpy arrays of any shape or a CasADi
scalar. A region and a path are the only geometry the designs see, so other shapes slot in
by implementing the same few methods.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import casadi as ca
import numpy as np

from .scenario import PathSpec, Region

__all__ = ["Disk", "CirclePath", "region_from_spec", "path_from_spec", "is_symbolic"]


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


@dataclass(frozen=True)
class Disk:
    """A closed disk ``F = {p : ||p - center|| <= radius}``.

    Examples
    --------
    >>> F = Disk((0.0, 0.0), 1.0)
    >>> float(F.signed_distance(np.array([2.0, 0.0]))[0])
    1.0
    """

    center: tuple[float, float]
    radius: float

    def signed_distance(self, p):
        """Signed distance to the boundary, negative inside (shape ``(..., 1)`` or 1x1)."""
        w = p - _const(self.center, p)
        return _sqrt(_dot(w, w)) - self.radius

    def gradient(self, p):
        """Unit outward normal, the gradient of the signed distance."""
        w = p - _const(self.center, p)
        return w / _sqrt(_dot(w, w))

    def offset_point(self, q, qd, qdd, depth):
        """The point at ``depth`` inside the boundary, closest to the moving point ``q(t)``.

        ``depth = 0`` gives ``x_b`` (the closest boundary point); ``depth > 0`` the cushion
        point ``x_b + depth * inward normal``. Returns position, velocity and acceleration,
        exact from the derivatives of ``q``.

        Examples
        --------
        >>> F = Disk((0.0, 0.0), 1.0)
        >>> q, qd, qdd = np.array([2.0, 0.0]), np.array([0.0, 2.0]), np.array([-2.0, 0.0])
        >>> [np.round(v, 6).tolist() for v in F.offset_point(q, qd, qdd, 0.5)]
        [[0.5, 0.0], [0.0, 0.5], [-0.5, 0.0]]
        """
        c = _const(self.center, q)
        w, wd, wdd = q - c, qd, qdd
        r = _sqrt(_dot(w, w))
        u = w / r
        a = _dot(u, wd)                                  # radial rate r'
        ud = (wd - u * a) / r
        udd = (wdd - 2 * ud * a - u * (_dot(ud, wd) + _dot(u, wdd))) / r
        rho = self.radius - depth
        return c + rho * u, rho * ud, rho * udd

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


def region_from_spec(spec: Region) -> Disk:
    """The region object of a scenario's ``[region]`` section."""
    return Disk(tuple(spec.center), spec.radius)


def path_from_spec(spec: PathSpec) -> CirclePath:
    """The path object of a scenario's ``[path]`` section."""
    return CirclePath(tuple(spec.center), spec.radius, spec.rate, spec.phase)
