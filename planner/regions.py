"""Convex regions F in the position plane and their disjoint unions, with exact closest points."""

from __future__ import annotations

import itertools
import math
from dataclasses import dataclass
from typing import ClassVar

import casadi as ca
import numpy as np

from .boundary_frame import BoundaryFrame, is_symbolic, radial_unit, select_frames, smooth_frame
from .checks import dot, finite, pair, positive, set_fields
from .polygons import chebyshev_centre, check_polygon, corner_tangents, max_corner_radius

__all__ = ["BoundaryFrame", "Disk", "Ellipse", "Rectangle", "Polygon", "Union", "REGION_KINDS",
           "is_symbolic"]


_EPS = float(np.finfo(float).eps)
_SURE = 1e-9
"""Metres beyond an edge's line (or, for an ellipse, of ``|y/axes|^2 - 1``) past which a point
is outside whatever the rounding: :meth:`contains` decides it without the closest point."""


# ----------------------------------------------------------------------------------------------
# small helpers


def _points(p, name="p"):
    p = np.asarray(p, dtype=float)
    if p.ndim == 0 or p.shape[-1] != 2:
        raise ValueError(f"{name}: the last axis must hold the 2 coordinates, got shape {p.shape}")
    return p


def _rot(angle):
    c, s = math.cos(angle), math.sin(angle)
    return np.array([[c, -s], [s, c]])


# ----------------------------------------------------------------------------------------------
# shared interface


class _Region:
    """Methods shared by every region; subclasses provide ``_project`` and ``_frame``.

    ``_project(p)`` maps ``(N, 2)`` points to ``(signed distance (N,), closest (N, 2),
    inward normal (N, 2))``; ``_frame(q, qd, qdd)`` maps ``(N, 2)`` arrays to a flat
    :class:`BoundaryFrame`.
    """

    def _flat(self, p):
        p = _points(p)
        return p.reshape(-1, 2), p.shape[:-1]

    def signed_distance(self, p):
        """Exact Euclidean signed distance to the boundary, negative inside.

        Parameters
        ----------
        p : array_like, shape (..., 2)

        Returns
        -------
        numpy.ndarray, shape (...)

        Examples
        --------
        >>> Disk((0.0, 0.0), 1.0).signed_distance([[2.0, 0.0], [0.0, 0.5]]).tolist()
        [1.0, -0.5]
        """
        q, shape = self._flat(p)
        return self._project(q)[0].reshape(shape)

    def closest_point(self, p):
        """The closest boundary point, shape ``(..., 2)``.

        Examples
        --------
        >>> Disk((0.0, 0.0), 2.0).closest_point([3.0, 4.0]).round(12).tolist()
        [1.2, 1.6]
        """
        q, shape = self._flat(p)
        return self._project(q)[1].reshape(shape + (2,))

    def inward_normal(self, p):
        """Unit inward normal at the closest boundary point, shape ``(..., 2)``.

        Outside ``F`` it is ``(closest - p) / |closest - p|``; on or inside, the inward normal
        of the boundary at the closest point.

        Examples
        --------
        >>> Disk((0.0, 0.0), 2.0).inward_normal([3.0, 4.0]).round(12).tolist()
        [-0.6, -0.8]
        """
        q, shape = self._flat(p)
        return self._project(q)[2].reshape(shape + (2,))

    def contains(self, p):
        """``signed_distance(p) <= 0``, boolean shape ``(...)``.

        Examples
        --------
        >>> Disk((0.0, 0.0), 1.0).contains([[0.5, 0.0], [1.5, 0.0]]).tolist()
        [True, False]
        """
        return self.signed_distance(p) <= 0

    def boundary_frame(self, q, qd, qdd) -> BoundaryFrame:
        """Closest boundary point and inward normal of a moving point, with two time derivatives.

        Parameters
        ----------
        q, qd, qdd : array_like, shape (..., 2)
            Position, velocity and acceleration of the query point (broadcast together).

        Returns
        -------
        BoundaryFrame
            Fields of shape ``(..., 2)``. Where the closest-point map has a kink (between an
            edge's and a corner's cell, or a curvature jump), the one-sided value of the cell
            the point is in; on the common boundary of an edge's and a corner's cell, the edge's.

        Examples
        --------
        >>> f = Disk((0.0, 0.0), 1.0).boundary_frame([2.0, 0.0], [0.0, 2.0], [-2.0, 0.0])
        >>> [(v.round(12) + 0.0).tolist() for v in (f.acceleration, f.normal_rate)]
        [[-1.0, 0.0], [0.0, -1.0]]
        """
        q, qd, qdd = np.broadcast_arrays(_points(q, "q"), _points(qd, "qd"), _points(qdd, "qdd"))
        shape = q.shape[:-1]
        f = self._frame(q.reshape(-1, 2), qd.reshape(-1, 2), qdd.reshape(-1, 2))
        return f.reshape(shape)

    def offset_point(self, q, qd, qdd, depth):
        """The point ``x_b + depth * n`` with its velocity and acceleration (the cushion point).

        Parameters
        ----------
        q, qd, qdd : array_like, shape (..., 2)
            The moving query point, as in :meth:`boundary_frame`.
        depth : float or array_like broadcastable to (...)
            Depth inside the boundary; 0 gives ``x_b``. The result is affine in ``depth``.

        Returns
        -------
        tuple of numpy.ndarray
            Position, velocity and acceleration, each ``(..., 2)``.

        Examples
        --------
        >>> F = Disk((0.0, 0.0), 1.0)
        >>> q, qd, qdd = [2.0, 0.0], [0.0, 2.0], [-2.0, 0.0]
        >>> [np.round(v, 6).tolist() for v in F.offset_point(q, qd, qdd, 0.5)]
        [[0.5, 0.0], [0.0, 0.5], [-0.5, 0.0]]
        """
        f = self.boundary_frame(q, qd, qdd)
        d = np.asarray(depth, dtype=float)[..., None]
        return (f.point + d * f.normal, f.velocity + d * f.normal_rate,
                f.acceleration + d * f.normal_accel)


class _Convex(_Region):
    """A single closed convex region; subclasses add ``_support(u)`` (support function)."""

    @property
    def members(self) -> tuple:
        """The convex members: ``(self,)``."""
        return (self,)

    def nearest(self, p):
        """Index of the nearest member: always 0 (shape ``(...)``)."""
        return np.zeros(_points(p).shape[:-1], dtype=int)

    def bounding_box(self) -> tuple[float, float, float, float]:
        """``(xmin, ymin, xmax, ymax)``, exact (from the support function)."""
        h = self._support(np.array([[-1.0, 0.0], [0.0, -1.0], [1.0, 0.0], [0.0, 1.0]]))
        return (-float(h[0]), -float(h[1]), float(h[2]), float(h[3]))


# ----------------------------------------------------------------------------------------------
# disk


@dataclass(frozen=True)
class Disk(_Convex):
    """The closed disk ``{p : |p - center| <= radius}``.

    At the centre itself (no unique closest point) the closest point is
    ``center + radius * (1, 0)``, the normal ``(-1, 0)``; the frame's rates are not finite there.

    Examples
    --------
    >>> F = Disk((1.0, 0.0), 2.0)
    >>> F.signed_distance([4.0, 0.0]).item(), F.max_depth, F.deepest_point.tolist()
    (1.0, 2.0, [1.0, 0.0])
    """

    center: tuple[float, float]
    radius: float

    kind: ClassVar[str] = "disk"
    smooth_boundary: ClassVar[bool] = True

    def __post_init__(self):
        c = pair(self.center, "center")
        set_fields(self, center=(float(c[0]), float(c[1])), radius=positive(self.radius, "radius"))
        set_fields(self, _c=c, _cx=float(c[0]), _cy=float(c[1]))

    def _project(self, p):
        w = p - self._c
        r = np.sqrt(dot(w, w))
        u = np.where((r > 0)[:, None], w / np.where(r > 0, r, 1.0)[:, None], [1.0, 0.0])
        return r - self.radius, self._c + self.radius * u, -u

    def contains(self, p):
        """``signed_distance(p) <= 0`` by the same arithmetic, without the closest points."""
        q, shape = self._flat(p)
        w = q - self._c
        return (np.sqrt(dot(w, w)) - self.radius <= 0).reshape(shape)

    def contains_point(self, x: float, y: float) -> bool:
        """:meth:`contains` of the one point ``(x, y)``, in Python floats, by the same
        arithmetic.

        Examples
        --------
        >>> F = Disk((0.0, 0.0), 1.0)
        >>> F.contains_point(0.6, 0.8), F.contains_point(1.0, 0.1)
        (True, False)
        """
        dx, dy = x - self._cx, y - self._cy
        return math.sqrt(dx * dx + dy * dy) - self.radius <= 0

    # -- CasADi: the NLP's disk ----------------------------------------------------------------
    def signed_distance(self, p):
        """Exact signed distance, negative inside; also of a CasADi point (a 2x1 column)."""
        if is_symbolic(p):
            return ca.norm_2(p - ca.DM(list(self.center))) - self.radius
        return super().signed_distance(p)

    def gradient(self, p):
        """Unit outward normal at the closest boundary point (the signed distance's
        gradient); also of a CasADi point."""
        if is_symbolic(p):
            w = p - ca.DM(list(self.center))
            return w / ca.norm_2(w)
        return -self.inward_normal(p)

    def boundary_frame(self, q, qd, qdd) -> BoundaryFrame:
        """The closest boundary point and inward normal of a moving point (see the base
        class); also of CasADi expressions (2x1 columns)."""
        if not any(is_symbolic(x) for x in (q, qd, qdd)):
            return super().boundary_frame(q, qd, qdd)
        w, wd, wdd = q - ca.DM(list(self.center)), qd, qdd
        r = ca.norm_2(w)
        u = w / r
        a = ca.dot(u, wd)                                  # radial rate r'
        ud = (wd - u * a) / r
        udd = (wdd - 2 * ud * a - u * (ca.dot(ud, wd) + ca.dot(u, wdd))) / r
        R = self.radius
        return BoundaryFrame(ca.DM(list(self.center)) + R * u, R * ud, R * udd, -u, -ud, -udd)

    def _frame(self, q, qd, qdd):
        d, xb, n = self._project(q)
        k = np.full(d.shape, 1.0 / self.radius)
        return smooth_frame(xb, n, k, np.zeros_like(d), d, qd, qdd)

    def _support(self, u):
        return u @ self._c + self.radius * np.sqrt(dot(u, u))

    @property
    def curvature_bound(self) -> float:
        """Curvature of the boundary, ``1 / radius``."""
        return 1.0 / self.radius

    @property
    def max_depth(self) -> float:
        """Inradius: the radius."""
        return self.radius

    @property
    def deepest_point(self) -> np.ndarray:
        """The centre, shape ``(2,)``."""
        return self._c.copy()

    def boundary_points(self, n: int = 400) -> np.ndarray:
        """``(n, 2)`` points of the circle, the last equal to the first."""
        th = np.linspace(0.0, 2 * np.pi, n - 1, endpoint=False)
        pts = self._c + self.radius * np.stack([np.cos(th), np.sin(th)], axis=-1)
        return np.concatenate([pts, pts[:1]])


# ----------------------------------------------------------------------------------------------
# ellipse


def _ellipse_foot(y0, y1, e0, e1):
    """Closest point of the ellipse ``x0^2/e0^2 + x1^2/e1^2 = 1`` to ``(y0, y1)``, all ``>= 0``.

    Eberly's formulation: ``x_i = e_i^2 y_i / (t + e_i^2)`` with ``t`` the root of
    ``F(t) = sum (e_i y_i / (t + e_i^2))^2 - 1``, solved in ``s = t + e1^2 > 0`` where ``F`` is
    convex and decreasing, by Newton's method safeguarded with a geometric bisection
    bracket ``[max(e1 y1, e0 y0 - e0^2 + e1^2), hypot(e0 y0, e1 y1)]`` until the step is at
    the rounding level (inside and outside alike). ``y1 = 0`` has the closed form. Needs
    ``e0 >= e1 > 0``.
    """
    D = (e0 - e1) * (e0 + e1)
    x0 = np.empty_like(y0)
    x1 = np.empty_like(y1)
    axis = y1 <= 1e-150 * e1                 # on the axis to within 1e-50 of the answer
    if np.any(axis):
        ya = y0[axis]
        inner = ya * e0 < D
        xa = np.where(inner, e0 * e0 * ya / (D if D > 0 else 1.0), e0)
        x0[axis] = xa
        x1[axis] = np.where(inner, e1 * np.sqrt(np.maximum(0.0, 1.0 - (xa / e0) ** 2)), 0.0)
    g = ~axis
    if np.any(g):
        A, B = e0 * y0[g], e1 * y1[g]
        lo = np.maximum(B, A - D)
        hi = np.maximum(np.hypot(A, B), lo)
        s = lo.copy()
        step_old = hi - lo
        fin = np.zeros(s.shape, bool)
        for _ in range(200):
            r0 = A / (s + D)
            r1 = B / s
            f = r0 * r0 + r1 * r1 - 1.0
            fp = -2.0 * (r0 * r0 / (s + D) + r1 * r1 / s)
            lo = np.where(f > 0, s, lo)
            hi = np.where(f < 0, s, hi)
            sn = s - f / fp
            bad = (sn < lo) | (sn > hi) | (np.abs(2.0 * f) > np.abs(step_old * fp))
            sn = np.where(bad, np.sqrt(lo) * np.sqrt(hi), sn)
            step = np.abs(sn - s)
            done = (step <= 2.0 * _EPS * s) | (f == 0)
            s = np.where(fin | (f == 0), s, sn)     # a converged point stays where it ended:
            fin |= done                             # its answer is the same in any batch
            step_old = step
            if np.all(fin):
                break
        x0[g] = e0 * A / (s + D)
        x1[g] = e1 * B / s
    return x0, x1


@dataclass(frozen=True)
class Ellipse(_Convex):
    """The closed ellipse with semi-axes ``(a, b)`` along its axes, rotated by ``angle`` (rad, ccw).

    The closest point is computed in the ellipse's frame by a safeguarded Newton iteration
    (Eberly's parametrisation) to the rounding level, inside and outside.

    Examples
    --------
    >>> F = Ellipse((0.0, 0.0), (2.0, 1.0), angle=math.pi / 2)
    >>> F.signed_distance([[0.0, 3.0], [2.0, 0.0]]).round(12).tolist()
    [1.0, 1.0]
    >>> F.max_depth, F.bounding_box()
    (1.0, (-1.0, -2.0, 1.0, 2.0))
    """

    center: tuple[float, float]
    semi_axes: tuple[float, float]
    angle: float = 0.0

    kind: ClassVar[str] = "ellipse"
    smooth_boundary: ClassVar[bool] = True
    NEWTON_STEPS: ClassVar[int] = 8

    def __post_init__(self):
        c = pair(self.center, "center")
        try:
            ax = [float(v) for v in self.semi_axes]
        except (TypeError, ValueError):
            raise ValueError(f"semi_axes = {self.semi_axes!r}: must be 2 numbers > 0") from None
        if len(ax) != 2:
            raise ValueError(f"semi_axes = {self.semi_axes!r}: must be 2 numbers > 0")
        a, b = (positive(v, f"semi_axes[{i}]") for i, v in enumerate(ax))
        th = finite(self.angle, "angle")
        set_fields(self, center=(float(c[0]), float(c[1])), semi_axes=(a, b), angle=th)
        set_fields(self, _c=c, _R=_rot(th))

    def signed_distance(self, p):
        """Exact signed distance, negative inside; also of a CasADi point (a 2x1 column): the
        largest offset along the outward normal from the feet ``(a cos th, b sin th)`` found
        by :attr:`NEWTON_STEPS` Newton steps from three starting angles (each offset is a lower
        bound, the true foot's the value; the program's, which the certificate checks with the
        exact one).

        Examples
        --------
        >>> import casadi as ca
        >>> F = Ellipse((0.0, 0.0), (2.0, 1.0))
        >>> float(F.signed_distance(ca.DM([3.0, 0.0]))), F.signed_distance([3.0, 0.0]).item()
        (1.0, 1.0)
        """
        if not is_symbolic(p):
            return super().signed_distance(p)
        a, b = self.semi_axes
        y = ca.DM(self._R).T @ (p - ca.DM(list(self.center)))
        # the foot x(th) = (a cos th, b sin th): Newton on the stationarity of |y - x(th)|^2
        # from the scaled angle, a fixed number of steps (smooth in y)
        # in the first quadrant (the foot lies in the point's own quadrant), kept there
        y = ca.vertcat(ca.sqrt(y[0] ** 2 + 1e-18), ca.sqrt(y[1] ** 2 + 1e-18))
        # each foot's offset along its normal is at most the signed distance (the support
        # function of a convex set), so the largest over three starts is the best one
        best = -ca.inf
        for th in (ca.atan2(a * y[1], b * y[0]), 0.0 * y[0], 0.0 * y[0] + 0.5 * math.pi):
            for _ in range(self.NEWTON_STEPS):
                c, s = ca.cos(th), ca.sin(th)
                f = (a * a - b * b) * s * c - y[0] * a * s + y[1] * b * c
                df = (a * a - b * b) * (c * c - s * s) - y[0] * a * c - y[1] * b * s
                df = ca.if_else(ca.fabs(df) < 1e-12, 1e-12, df)
                th = ca.fmin(ca.fmax(th - f / df, 0.0), 0.5 * math.pi)
            c, s = ca.cos(th), ca.sin(th)
            normal = ca.vertcat(b * c, a * s) / ca.sqrt((b * c) ** 2 + (a * s) ** 2)
            best = ca.fmax(best, ca.dot(y - ca.vertcat(a * c, b * s), normal))
        return best

    @property
    def curvature_bound(self) -> float:
        """Largest curvature of the boundary, ``a / b^2`` (``a >= b``)."""
        a, b = max(self.semi_axes), min(self.semi_axes)
        return a / (b * b)

    def _local_foot(self, y):
        a, b = self.semi_axes
        s0 = np.where(y[:, 0] < 0, -1.0, 1.0)
        s1 = np.where(y[:, 1] < 0, -1.0, 1.0)
        z0, z1 = np.abs(y[:, 0]), np.abs(y[:, 1])
        if a >= b:
            x0, x1 = _ellipse_foot(z0, z1, a, b)
        else:
            x1, x0 = _ellipse_foot(z1, z0, b, a)
        return np.stack([s0 * x0, s1 * x1], axis=-1)

    def _to_local(self, p):
        """``(p - c) R``, the points in the ellipse's frame, the products written out (a
        matrix product's kernel may round a batch otherwise than one point)."""
        d0, d1 = p[:, 0] - self._c[0], p[:, 1] - self._c[1]
        R = self._R
        return np.stack([d0 * R[0, 0] + d1 * R[1, 0], d0 * R[0, 1] + d1 * R[1, 1]], axis=-1)

    def _turn_back(self, x):
        """``x R^T``: local vectors in the world frame (written out, as :meth:`_to_local`)."""
        R = self._R
        return np.stack([x[:, 0] * R[0, 0] + x[:, 1] * R[0, 1],
                         x[:, 0] * R[1, 0] + x[:, 1] * R[1, 1]], axis=-1)

    def _project_local(self, p):
        a, b = self.semi_axes
        y = self._to_local(p)
        x = self._local_foot(y)
        dist = np.sqrt(dot(y - x, y - x))
        g = (y[:, 0] / a) ** 2 + (y[:, 1] / b) ** 2 - 1.0
        sd = np.where(g < 0, -dist, dist)
        c, s = x[:, 0] / a, x[:, 1] / b          # cos and sin of the parameter angle
        w = np.sqrt((a * s) ** 2 + (b * c) ** 2)
        n_loc = -np.stack([b * c, a * s], axis=-1) / w[:, None]
        return sd, x, n_loc, c, s, w

    def contains(self, p):
        """``signed_distance(p) <= 0``: ``|y / axes|^2 < 1`` in the ellipse's frame, and the
        signed distance itself only within rounding of the boundary (the same answer, by the
        same arithmetic).

        Examples
        --------
        >>> Ellipse((0.0, 0.0), (2.0, 1.0)).contains([[1.9, 0.0], [2.0, 0.0], [0.0, 1.1]]).tolist()
        [True, True, False]
        """
        q, shape = self._flat(p)
        a, b = self.semi_axes
        y = self._to_local(q)
        g = (y[:, 0] / a) ** 2 + (y[:, 1] / b) ** 2 - 1.0
        out = g < 0
        if np.any(~out & (g <= _SURE)):
            out = self._project_local(q)[0] <= 0
        return out.reshape(shape)

    def _project(self, p):
        sd, x, n_loc, *_ = self._project_local(p)
        return sd, self._c + self._turn_back(x), self._turn_back(n_loc)

    def _frame(self, q, qd, qdd):
        a, b = self.semi_axes
        sd, x, n_loc, c, s, w = self._project_local(q)
        kappa = a * b / w ** 3
        kappa_s = -3.0 * a * b * (a * a - b * b) * s * c / w ** 6
        return smooth_frame(self._c + self._turn_back(x), self._turn_back(n_loc), kappa,
                            kappa_s, sd, qd, qdd)

    def _support(self, u):
        a, b = self.semi_axes
        ul = u @ self._R
        return u @ self._c + np.hypot(a * ul[:, 0], b * ul[:, 1])

    @property
    def max_depth(self) -> float:
        """Inradius: the smaller semi-axis."""
        return min(self.semi_axes)

    @property
    def deepest_point(self) -> np.ndarray:
        """The centre, shape ``(2,)``."""
        return self._c.copy()

    def boundary_points(self, n: int = 400) -> np.ndarray:
        """``(n, 2)`` points of the ellipse, the last equal to the first."""
        th = np.linspace(0.0, 2 * np.pi, n - 1, endpoint=False)
        a, b = self.semi_axes
        pts = self._c + np.stack([a * np.cos(th), b * np.sin(th)], axis=-1) @ self._R.T
        return np.concatenate([pts, pts[:1]])


# ----------------------------------------------------------------------------------------------
# rounded convex polygons


def cosine_range(speed, psi, a, b):
    """The least and the largest ``speed cos(theta - psi)`` over ``theta`` in ``[a, b]``
    (``b - a`` in ``[0, 2 pi]``): at an end of the interval, or ``speed`` (``-speed``) where
    ``psi`` (``psi + pi``) lies inside it. It is ``nu(theta) . v`` over an arc of outward
    normals ``nu(theta) = (cos theta, sin theta)`` for ``v = speed (cos psi, sin psi)``.

    Examples
    --------
    >>> lo, hi = cosine_range(2.0, 0.0, np.array([-0.5, 1.0]), np.array([0.5, 2.0]))
    >>> np.round(lo, 6).tolist(), np.round(hi, 6).tolist()
    ([1.755165, -0.832294], [2.0, 1.080605])
    """
    mid, half = 0.5 * (a + b), 0.5 * (b - a)
    off = np.abs(np.angle(np.exp(1j * (psi - mid))))     # psi's angle from the middle
    ends = speed * np.cos(off - half)                     # at the end nearer to psi
    far = speed * np.cos(off + half)                      # at the other end
    hi = np.where(off <= half, speed, np.maximum(ends, far))
    lo = np.where(math.pi - off <= half, -speed, np.minimum(ends, far))
    return lo, hi


class _RoundedPolygon(_Convex):
    """Convex polygon with corners rounded by arcs of radius ``rho``: ``P_in (+) disk(rho)``.

    ``P_in`` (the *inner polygon*) has the outer edges moved inward by ``rho``; it may be a
    segment or a point when ``rho`` is the largest radius allowed. The signed distance is
    ``sd(P_in) - rho``, exact for convex ``P_in`` inside and out.

    Normal convention: outside ``P_in`` the normal is ``(closest - p)/|closest - p|`` (the edge
    normal in an edge's cell, the direction to the corner in a corner's cell); inside ``P_in``
    (including on its boundary, e.g. a sharp polygon's vertex) the inward normal of the
    nearest edge, the first by index on ties. On the boundary between an edge's and a
    corner's cell the edge's formulas are used.
    """

    smooth_boundary: ClassVar[bool] = False

    def _setup(self, V, rho):
        """``V``: ``(k, 2)`` counter-clockwise vertices, validated; ``rho`` the corner radius."""
        E = np.roll(V, -1, axis=0) - V
        L = np.sqrt(dot(E, E))
        T = E / L[:, None]
        A = np.stack([T[:, 1], -T[:, 0]], axis=-1)                       # outward normals
        tan_half = corner_tangents(V)
        W = V + rho * (tan_half[:, None] * T - A)                         # arc centres
        Lin = np.maximum(0.0, L - rho * (tan_half + np.roll(tan_half, -1)))
        b = dot(A, V)
        c, r = chebyshev_centre(A, b)
        set_fields(self, _V=V, _A=A, _T=T, _W=W, _Lin=Lin, _bin=b - rho, _rho=float(rho),
             _cheb=(c, r), _edges=tuple(zip(*(x.tolist() for x in (
                 A[:, 0], A[:, 1], b - rho, W[:, 0], W[:, 1], T[:, 0], T[:, 1], Lin)))))

    def _offsets(self, q):
        """``b_in - A q``, per point and edge ``(N, k)``: >= 0 inside the inner polygon. The
        products and sums are written out (not a matrix product, whose kernel may fuse them
        differently), so one point's arithmetic in :meth:`contains_point` is the same."""
        A = self._A
        return self._bin[None, :] - (q[:, :1] * A[:, 0] + q[:, 1:] * A[:, 1])

    def _along(self, q):
        """Per point and edge ``(N, k)``: the coordinate along the edge's direction from its
        arc centre (written out, as :meth:`_offsets`)."""
        W, T = self._W, self._T
        return (q[:, :1] - W[:, 0]) * T[:, 0] + (q[:, 1:] - W[:, 1]) * T[:, 1]

    def _classify(self, p):
        """Per point: signed distance, closest point, ``u`` (outward unit), vertex flag, foot."""
        A, T, W, Lin, rho = self._A, self._T, self._W, self._Lin, self._rho
        h = self._offsets(p)                                               # (N, k), >= 0 inside
        inside = np.all(h >= 0, axis=1)
        rows = np.arange(p.shape[0])
        e_in = np.argmin(h, axis=1)
        tau = self._along(p)
        tauc = np.clip(tau, 0.0, Lin)
        foot = W[None] + tauc[..., None] * T[None]
        diff = p[:, None, :] - foot
        dist = np.sqrt(np.sum(diff * diff, axis=-1))
        is_edge = (tau >= 0) & (tau <= Lin) & (Lin > 0)
        dmin = np.min(dist, axis=1)
        score = np.where(dist <= dmin[:, None], np.where(is_edge, 0, 1), 2)
        e_out = np.argmin(score, axis=1)
        d_out = dist[rows, e_out]
        f_out = foot[rows, e_out]
        df = diff[rows, e_out]
        a_out = A[e_out]
        edge_out = is_edge[rows, e_out]
        sgn = np.where(dot(df, a_out) >= 0, 1.0, -1.0)
        safe = np.where(d_out > 0, d_out, 1.0)
        u_out = np.where((edge_out | (d_out <= 0))[:, None], sgn[:, None] * a_out,
                         df / safe[:, None])
        hmin = h[rows, e_in]
        a_in = A[e_in]
        sd = np.where(inside, -hmin, d_out) - rho
        u = np.where(inside[:, None], a_in, u_out)
        closest = np.where(inside[:, None], p + (hmin + rho)[:, None] * a_in,
                           f_out + rho * u_out)
        vertex = ~inside & ~edge_out
        return sd, closest, u, vertex, f_out

    def _project(self, p):
        sd, closest, u, _, _ = self._classify(p)
        return sd, closest, -u

    def contains(self, p):
        """``signed_distance(p) <= 0``, without the closest points: inside the inner polygon, or
        within ``rho`` of it, by the arithmetic of the signed distance (the same answer); a
        point beyond an edge's line by more than ``rho`` is outside at once.

        Examples
        --------
        >>> F = Rectangle((0.0, 0.0), (4.0, 2.0), corner_radius=0.5)
        >>> F.contains([[0.0, 0.0], [1.8, 0.8], [1.9, 0.9], [2.0, 0.0], [2.1, 0.0]]).tolist()
        [True, True, False, True, False]
        """
        q, shape = self._flat(p)
        T, W, Lin, rho = self._T, self._W, self._Lin, self._rho
        h = self._offsets(q)
        out = np.all(h >= 0, axis=1)
        near = ~out & (np.min(h, axis=1) >= -(rho + _SURE))
        if np.any(near):        # the distance to the inner polygon, as _classify finds it
            tau = self._along(q)
            foot = W[None] + np.clip(tau, 0.0, Lin)[..., None] * T[None]
            diff = q[:, None, :] - foot
            dist = np.sqrt(np.sum(diff * diff, axis=-1))
            out |= near & (np.min(dist, axis=1) - rho <= 0)
        return out.reshape(shape)

    def normal_speed_range(self, p, v, radius):
        """The least and the largest ``nu(b) . v`` over the boundary points ``b`` within
        ``radius`` of ``p`` (``nu``: the outward unit normal), exactly; ``(+inf, -inf)`` where
        none is that near (:func:`planner.geometry.normal_speed_range`).

        The boundary is the edges, each at its own normal, and the corner arcs (centre
        ``W``, radius ``rho``), whose normals sweep from one edge's to the next: the arc's
        points within ``radius`` of ``p`` are those with ``cos(theta - beta) >= (D^2 + rho^2
        - radius^2) / (2 rho D)`` (``p - W = D (cos beta, sin beta)``). A sharp corner
        (``rho = 0``) within ``radius`` gives its whole cone of normals.

        Examples
        --------
        >>> F = Rectangle((0.0, 0.0), (4.0, 3.0), corner_radius=0.3)
        >>> lo, hi = F.normal_speed_range(np.array([[0.0, -1.5], [1.9, -1.5], [0.0, 0.0]]),
        ...                               np.array([[0.0, -1.0], [1.0, 0.0], [1.0, 0.0]]),
        ...                               np.array([0.1, 0.5, 0.1]))
        >>> np.round(lo, 4).tolist(), np.round(hi, 4).tolist()
        ([1.0, 0.0, inf], [1.0, 1.0, -inf])
        """
        p, v = np.atleast_2d(np.asarray(p, float)), np.atleast_2d(np.asarray(v, float))
        r = np.broadcast_to(np.asarray(radius, float), p.shape[:1])[:, None]
        A, T, W, Lin, rho = self._A, self._T, self._W, self._Lin, self._rho
        lo = np.full(p.shape[0], np.inf)
        hi = np.full(p.shape[0], -np.inf)
        # the edges: from W + rho A along T for Lin, at the normal A
        S = W + rho * A
        s = np.clip(self._along(p), 0.0, Lin)        # (N, k): along each edge (A . T = 0)
        dx = p[:, :1] - (S[:, 0] + s * T[:, 0])
        dy = p[:, 1:] - (S[:, 1] + s * T[:, 1])
        near = np.sqrt(dx * dx + dy * dy) <= r
        val = v[:, :1] * A[:, 0] + v[:, 1:] * A[:, 1]
        lo = np.minimum(lo, np.where(near, val, np.inf).min(axis=1))
        hi = np.maximum(hi, np.where(near, val, -np.inf).max(axis=1))
        # the corner arcs: normals from the previous edge's to this one's (counter-clockwise)
        phi = np.arctan2(A[:, 1], A[:, 0])
        start = np.roll(phi, 1)
        turn = np.mod(phi - start, 2 * np.pi)
        wx, wy = p[:, :1] - W[:, 0], p[:, 1:] - W[:, 1]
        D = np.sqrt(wx * wx + wy * wy)
        if rho > 0:
            with np.errstate(divide="ignore", invalid="ignore"):
                c = (D * D + rho * rho - r * r) / (2.0 * rho * D)
            c = np.where(D > 0, c, np.where(rho <= r, -1.0, 2.0))
            alpha = np.arccos(np.clip(c, -1.0, 1.0))
            some = c <= 1.0
            beta = np.mod(np.arctan2(wy, wx) - start, 2 * np.pi)   # from the arc's start
        else:           # a sharp corner: its whole cone of normals, where it is that near
            some = D <= r
            alpha, beta = np.full_like(D, np.pi), np.zeros_like(D)
        speed = np.sqrt(v[:, 0] * v[:, 0] + v[:, 1] * v[:, 1])[:, None]
        psi = np.arctan2(v[:, 1], v[:, 0])[:, None]
        for m in (-2 * np.pi, 0.0, 2 * np.pi):  # the window [beta - alpha, beta + alpha] + m
            a0 = np.maximum(0.0, beta - alpha + m)
            a1 = np.minimum(turn, beta + alpha + m)
            ok = some & (a0 <= a1)
            if not np.any(ok):
                continue
            lw, hw = cosine_range(speed, psi, start + a0, start + a1)
            lo = np.minimum(lo, np.where(ok, lw, np.inf).min(axis=1))
            hi = np.maximum(hi, np.where(ok, hw, -np.inf).max(axis=1))
        return lo, hi

    def contains_point(self, x: float, y: float) -> bool:
        """:meth:`contains` of the one point ``(x, y)``, in Python floats, by the same
        arithmetic: a closed loop of a few runs asks it at every step, where the array form's
        calls cost more than the arithmetic.

        Examples
        --------
        >>> F = Rectangle((0.0, 0.0), (4.0, 2.0), corner_radius=0.5)
        >>> [F.contains_point(*q) for q in ([0.0, 0.0], [1.8, 0.8], [1.9, 0.9], [2.0, 0.0],
        ...                                 [2.1, 0.0])]
        [True, True, False, True, False]
        """
        hmin = math.inf
        for a0, a1, b, *_ in self._edges:
            h = b - (a0 * x + a1 * y)
            if h != h:          # NaN: outside, as contains (min would pass it by)
                return False
            hmin = min(hmin, h)
        if hmin >= 0:
            return True
        rho = self._rho
        if hmin < -(rho + _SURE):
            return False
        dmin = math.inf
        for _, _, _, w0, w1, t0, t1, lin in self._edges:
            tc = min(max((x - w0) * t0 + (y - w1) * t1, 0.0), lin)
            dx, dy = x - (w0 + tc * t0), y - (w1 + tc * t1)
            dmin = min(dmin, math.sqrt(dx * dx + dy * dy))
        return dmin - rho <= 0

    def signed_distance(self, p):
        """Exact signed distance, negative inside; also of a CasADi point (a 2x1 column):
        ``sd(P_in) - rho``, the largest edge offset inside ``P_in`` and the distance to its
        nearest edge outside.

        Examples
        --------
        >>> import casadi as ca
        >>> F = Rectangle((0.0, 0.0), (4.0, 2.0), corner_radius=0.5)
        >>> [round(float(F.signed_distance(ca.DM(q))), 12) for q in ([0.0, 0.0], [3.0, 2.0])]
        [-1.0, 1.62132034356]
        """
        if not is_symbolic(p):
            return super().signed_distance(p)
        h = [ca.dot(ca.DM(a), p) - bi for a, bi in zip(self._A, self._bin)]
        dists = []
        for W, T, L in zip(self._W, self._T, self._Lin):
            w = p - ca.DM(W)
            tau = ca.fmin(ca.fmax(ca.dot(ca.DM(T), w), 0.0), float(L))
            dists.append(ca.sqrt(ca.sumsqr(w - tau * ca.DM(T)) + 1e-12))
        hmax, dmin = h[0], dists[0]
        for hi, di in zip(h[1:], dists[1:]):
            hmax, dmin = ca.fmax(hmax, hi), ca.fmin(dmin, di)
        return ca.if_else(hmax <= 0, hmax, dmin) - self._rho

    def edges(self):
        """The straight edges of the boundary: per edge its start point, unit direction,
        length and outward unit normal (``(k, 2)``, ``(k, 2)``, ``(k,)``, ``(k, 2)``)."""
        return self._W + self._rho * self._A, self._T, self._Lin, self._A

    @property
    def curvature_bound(self) -> float:
        """Largest curvature of the boundary: ``1 / corner_radius`` (``inf`` when sharp)."""
        return 1.0 / self._rho if self._rho > 0 else math.inf

    def _frame(self, q, qd, qdd):
        sd, xb, u, vertex, foot = self._classify(q)
        # edge cells (and inside P_in): n constant, x_b moves with the tangential part of q
        v = qd - dot(u, qd)[:, None] * u
        a = qdd - dot(u, qdd)[:, None] * u
        n = -u
        nd = np.zeros_like(q)
        ndd = np.zeros_like(q)
        if np.any(vertex):
            _, ud, udd = radial_unit(q[vertex] - foot[vertex], qd[vertex], qdd[vertex])
            v[vertex] = self._rho * ud
            a[vertex] = self._rho * udd
            nd[vertex] = -ud
            ndd[vertex] = -udd
        return BoundaryFrame(xb, v, a, n, nd, ndd)

    def _support(self, u):
        return np.max(u @ self._W.T, axis=1) + self._rho * np.sqrt(dot(u, u))

    @property
    def max_depth(self) -> float:
        """Exact inradius: unchanged by the rounding (the corner radius is at most the inradius)."""
        return self._cheb[1]

    @property
    def deepest_point(self) -> np.ndarray:
        """A Chebyshev centre (the centre of a largest inscribed disk), shape ``(2,)``."""
        return self._cheb[0].copy()

    def boundary_points(self, n: int = 400) -> np.ndarray:
        """Closed outline, the last point the first: the vertices when sharp, else about ``n``
        points (the corner arcs; the edges join them)."""
        if self._rho == 0:
            return np.concatenate([self._V, self._V[:1]])
        phi = np.arctan2(self._A[:, 1], self._A[:, 0])
        start = np.roll(phi, 1)
        turn = np.mod(phi - start, 2 * np.pi)
        pts = []
        for i in range(len(phi)):
            m = max(2, int(round(n * turn[i] / (2 * np.pi))))
            th = start[i] + np.linspace(0.0, turn[i], m)
            pts.append(self._W[i] + self._rho * np.stack([np.cos(th), np.sin(th)], axis=-1))
        pts = np.concatenate(pts)
        return np.concatenate([pts, pts[:1]])


@dataclass(frozen=True)
class Polygon(_RoundedPolygon):
    """A convex polygon, either orientation (stored counter-clockwise), corners optionally rounded.

    Each corner is replaced by the arc of radius ``corner_radius`` tangent to both of its
    edges: the shape is the inner polygon (edges moved in by ``corner_radius``) plus a disk.
    The radius may be at most the value for which two arcs meet on some edge.

    Examples
    --------
    >>> F = Polygon([(0, 0), (0, 2), (2, 2), (2, 0)])       # clockwise input
    >>> F.vertices[1], F.signed_distance([[1.0, 1.0], [3.0, 3.0]]).round(12).tolist()
    ((2.0, 2.0), [-1.0, 1.414213562373])
    >>> Polygon(F.vertices, corner_radius=0.5).signed_distance([3.0, 3.0]).round(12).item()
    1.62132034356
    """

    vertices: tuple
    corner_radius: float = 0.0

    kind: ClassVar[str] = "polygon"

    def __post_init__(self):
        try:
            V = np.asarray(self.vertices, dtype=float)
        except (TypeError, ValueError):
            raise ValueError("vertices: must be a sequence of (x, y) pairs") from None
        if V.ndim != 2 or V.shape[1] != 2:
            raise ValueError("vertices: must be a sequence of (x, y) pairs")
        if len(V) < 3:
            raise ValueError(f"vertices: need at least 3 vertices, got {len(V)}")
        if not np.all(np.isfinite(V)):
            raise ValueError("vertices: must be finite numbers")
        V = check_polygon(V)
        rho = finite(self.corner_radius, "corner_radius")
        if rho < 0:
            raise ValueError(f"corner_radius = {rho:g}: must be >= 0")
        rmax = max_corner_radius(V)
        if rho > rmax * (1 + 1e-12):
            raise ValueError(f"corner_radius = {rho:g}: at most {rmax:.6g} for this polygon "
                             f"(larger corner arcs would overrun an edge)")
        set_fields(self, vertices=tuple((float(x), float(y)) for x, y in V), corner_radius=rho)
        self._setup(V, rho)


@dataclass(frozen=True)
class Rectangle(_RoundedPolygon):
    """A rectangle of ``size = (width, height)`` centred at ``center``, rotated by ``angle``.

    ``corner_radius`` rounds each corner with an arc tangent to both edges (at most half the
    smaller side; at exactly half the shape is a stadium). Implemented as a rounded polygon.

    Examples
    --------
    >>> F = Rectangle((0.0, 0.0), (4.0, 2.0), corner_radius=0.5)
    >>> F.signed_distance([[0.0, 0.0], [0.0, 2.0]]).round(12).tolist()
    [-1.0, 1.0]
    >>> F.bounding_box()
    (-2.0, -1.0, 2.0, 1.0)
    """

    center: tuple[float, float]
    size: tuple[float, float]
    angle: float = 0.0
    corner_radius: float = 0.0

    kind: ClassVar[str] = "rectangle"

    def __post_init__(self):
        c = pair(self.center, "center")
        try:
            sz = [float(v) for v in self.size]
        except (TypeError, ValueError):
            raise ValueError(f"size = {self.size!r}: must be 2 numbers > 0") from None
        if len(sz) != 2:
            raise ValueError(f"size = {self.size!r}: must be 2 numbers > 0")
        w, h = (positive(v, f"size[{i}]") for i, v in enumerate(sz))
        th = finite(self.angle, "angle")
        rho = finite(self.corner_radius, "corner_radius")
        if rho < 0:
            raise ValueError(f"corner_radius = {rho:g}: must be >= 0")
        if rho > 0.5 * min(w, h):
            raise ValueError(f"corner_radius = {rho:g}: at most {0.5 * min(w, h):g} for this "
                             f"rectangle (half its smaller side)")
        set_fields(self, center=(float(c[0]), float(c[1])), size=(w, h), angle=th,
                   corner_radius=rho)
        half = np.array([[1, -1], [1, 1], [-1, 1], [-1, -1]]) * np.array([w, h]) / 2
        self._setup(c + half @ _rot(th).T, rho)

    def as_polygon(self) -> Polygon:
        """The same shape as a :class:`Polygon` (corners counter-clockwise from the lower right)."""
        return Polygon(tuple(map(tuple, self._V)), corner_radius=self.corner_radius)


# ----------------------------------------------------------------------------------------------
# union


def _gap(A, B):
    """Largest separation ``min_B u.y - max_A u.x`` over unit ``u``: > 0 iff ``A``, ``B`` disjoint.

    Any direction with a positive gap certifies disjointness exactly; overlapping sets have no
    positive gap. The maximum is sampled densely and refined with a bounded scalar search.
    """
    def gap(phi):
        u = np.stack([np.cos(phi), np.sin(phi)], axis=-1).reshape(-1, 2)
        return -A._support(u) - B._support(-u)

    phi = np.linspace(0.0, 2 * np.pi, 4096, endpoint=False)
    g = gap(phi)
    k = int(np.argmax(g))
    best = float(g[k])
    if best <= 0:
        from scipy.optimize import minimize_scalar
        dphi = phi[1] - phi[0]
        res = minimize_scalar(lambda x: -float(gap(np.array(phi[k] + x))[0]),
                              bounds=(-dphi, dphi), method="bounded",
                              options={"xatol": 1e-15})
        best = max(best, -float(res.fun))
    return best


@dataclass(frozen=True)
class Union(_Region):
    """A union of pairwise disjoint convex regions (disks, ellipses, rectangles, polygons).

    The signed distance is the minimum over the members (exact for disjoint convex sets); the
    closest point, normal and frame are those of the nearest member (by signed distance; the
    lowest index on ties). ``boundary_points`` returns a list with one closed polyline per
    member.

    Examples
    --------
    >>> F = Union((Disk((0.0, 0.0), 1.0), Rectangle((5.0, 0.0), (2.0, 2.0))))
    >>> F.signed_distance([[2.0, 0.0], [5.0, 0.5]]).round(12).tolist()
    [1.0, -0.5]
    >>> F.nearest([[2.0, 0.0], [3.5, 0.0]]).tolist(), F.max_depth
    ([0, 1], 1.0)
    """

    regions: tuple

    kind: ClassVar[str] = "union"

    def __post_init__(self):
        try:
            regs = tuple(self.regions)
        except TypeError:
            raise ValueError("regions: must be a sequence of convex regions") from None
        if not regs:
            raise ValueError("regions: need at least one region")
        for i, r in enumerate(regs):
            if not isinstance(r, _Convex):
                raise ValueError(f"regions[{i}]: must be a Disk, Ellipse, Rectangle or Polygon, "
                                 f"got {type(r).__name__}")
        for i, j in itertools.combinations(range(len(regs)), 2):
            if _gap(regs[i], regs[j]) <= 0:
                raise ValueError(f"regions: regions {i} and {j} overlap")
        set_fields(self, regions=regs)

    @property
    def members(self) -> tuple:
        """The convex members."""
        return self.regions

    @property
    def smooth_boundary(self) -> bool:
        """True when every member's boundary is smooth."""
        return all(r.smooth_boundary for r in self.regions)

    def signed_distance(self, p):
        """The least member's signed distance; also of a CasADi point (a 2x1 column).

        Examples
        --------
        >>> import casadi as ca
        >>> F = Union((Disk((0.0, 0.0), 1.0), Disk((5.0, 0.0), 1.0)))
        >>> float(F.signed_distance(ca.DM([3.0, 0.0])))
        1.0
        """
        if not is_symbolic(p):
            return super().signed_distance(p)
        out = self.regions[0].signed_distance(p)
        for r in self.regions[1:]:
            out = ca.fmin(out, r.signed_distance(p))
        return out

    def contains(self, p):
        """In some member: ``signed_distance(p) <= 0`` (the least member's)."""
        return np.logical_or.reduce([r.contains(p) for r in self.regions])

    @property
    def contains_point(self):
        """:meth:`contains` of one point ``(x, y)`` in Python floats (a callable), where every
        member has one (disks and rounded polygons); else ``None``.

        Examples
        --------
        >>> F = Union([Disk((0.0, 0.0), 1.0), Rectangle((3.0, 0.0), (2.0, 2.0))])
        >>> F.contains_point(0.5, 0.0), F.contains_point(3.9, 0.0), F.contains_point(1.5, 0.0)
        (True, True, False)
        """
        tests = [getattr(r, "contains_point", None) for r in self.regions]
        if None in tests:
            return None
        return lambda x, y: any(test(x, y) for test in tests)

    def _all(self, p):
        return [r._project(p) for r in self.regions]

    def _pick(self, p):
        proj = self._all(p)
        idx = np.argmin(np.stack([pr[0] for pr in proj], axis=-1), axis=-1)
        rows = np.arange(p.shape[0])
        out = tuple(np.stack([pr[m] for pr in proj])[idx, rows] for m in range(3))
        return idx, out

    def nearest(self, p):
        """Index of the nearest member (by signed distance), shape ``(...)``."""
        q, shape = self._flat(p)
        return self._pick(q)[0].reshape(shape)

    def _project(self, p):
        return self._pick(p)[1]

    def _frame(self, q, qd, qdd):
        idx = self._pick(q)[0]
        return select_frames([r._frame(q, qd, qdd) for r in self.regions], idx)

    @property
    def max_depth(self) -> float:
        """The largest member's inradius."""
        return max(r.max_depth for r in self.regions)

    @property
    def deepest_point(self) -> np.ndarray:
        """The deepest point of the deepest member, shape ``(2,)``."""
        return max(self.regions, key=lambda r: r.max_depth).deepest_point

    def boundary_points(self, n: int = 400) -> list:
        """A list with one closed ``(m, 2)`` polyline per member."""
        return [r.boundary_points(n) for r in self.regions]

    def bounding_box(self) -> tuple[float, float, float, float]:
        """``(xmin, ymin, xmax, ymax)`` of all members."""
        b = np.array([r.bounding_box() for r in self.regions])
        return (float(b[:, 0].min()), float(b[:, 1].min()),
                float(b[:, 2].max()), float(b[:, 3].max()))


REGION_KINDS = {"disk": Disk, "ellipse": Ellipse, "rectangle": Rectangle, "polygon": Polygon,
                "union": Union}
"""Region classes by the name a scenario uses."""
