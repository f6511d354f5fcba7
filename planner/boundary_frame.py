"""The moving closest boundary point's frame, :class:`BoundaryFrame`, and the kinematics that
make it: a C2 boundary's from its curvature, a corner's from the unit vector to the point."""

from __future__ import annotations

from dataclasses import dataclass

import casadi as ca
import numpy as np

from .checks import dot

__all__ = ["BoundaryFrame", "is_symbolic", "radial_unit", "select_frames", "smooth_frame"]


def is_symbolic(x) -> bool:
    """True for CasADi symbols and expressions."""
    return isinstance(x, (ca.SX, ca.MX, ca.DM))



@dataclass(frozen=True, eq=False)
class BoundaryFrame:
    """The closest boundary point ``x_b(t)`` and inward unit normal ``n(t)`` with their rates.

    All fields are arrays of shape ``(..., 2)``: ``point`` ``x_b``, ``velocity`` ``x_b'``,
    ``acceleration`` ``x_b''``, ``normal`` ``n``, ``normal_rate`` ``n'``, ``normal_accel`` ``n''``.

    Examples
    --------
    >>> from planner.regions import Disk
    >>> f = Disk((0.0, 0.0), 1.0).boundary_frame([2.0, 0.0], [0.0, 2.0], [0.0, 0.0])
    >>> [(v + 0.0).tolist() for v in (f.point, f.velocity, f.normal)]
    [[1.0, 0.0], [0.0, 1.0], [-1.0, 0.0]]
    """

    point: np.ndarray
    velocity: np.ndarray
    acceleration: np.ndarray
    normal: np.ndarray
    normal_rate: np.ndarray
    normal_accel: np.ndarray

    def reshape(self, shape):
        """The frame with fields of shape ``shape + (2,)``."""
        return BoundaryFrame(*(np.reshape(v, shape + (2,)) for v in (
            self.point, self.velocity, self.acceleration,
            self.normal, self.normal_rate, self.normal_accel)))

    def as_tuple(self):
        """``(x_b, x_b', x_b'', n, n', n'')``, as :func:`planner.kinematics.blend_state`
        takes it."""
        return (self.point, self.velocity, self.acceleration, self.normal, self.normal_rate,
                self.normal_accel)

    def offset(self, depth):
        """Position, velocity and acceleration of the anchor ``x_b + depth n``."""
        if not is_symbolic(depth) and not is_symbolic(self.point):
            depth = np.asarray(depth, float)
            if depth.ndim:
                depth = depth[..., None]
        return (self.point + depth * self.normal, self.velocity + depth * self.normal_rate,
                self.acceleration + depth * self.normal_accel)


def select_frames(frames, idx):
    """Row ``k`` from ``frames[idx[k]]`` (flat frames, ``(N, 2)`` fields)."""
    rows = np.arange(idx.size)
    names = ("point", "velocity", "acceleration", "normal", "normal_rate", "normal_accel")
    return BoundaryFrame(*(np.stack([getattr(f, m) for f in frames])[idx, rows] for m in names))


def smooth_frame(xb, n, kappa, kappa_s, d, qd, qdd):
    """Frame of a C2 boundary from curvature ``kappa`` and its arc-length rate ``kappa_s``.

    The query point is ``q = x_b - d n`` (``d`` the signed distance, ``n`` inward); with the
    counter-clockwise unit tangent ``T`` (``n = perp(T)``, ``T' = kappa n``, ``n' = -kappa T``
    per arc length ``sigma``): ``sigma' = T.q' / (1 + d kappa)`` and
    ``sigma'' = (T.q'' + 2 kappa sigma' n.q' - d kappa_s sigma'^2) / (1 + d kappa)``.
    At a centre of curvature (``1 + d kappa = 0``: a disk's centre, an ellipse's evolute) the
    map is singular and the rates are not finite.
    """
    T = np.stack([n[..., 1], -n[..., 0]], axis=-1)
    den = 1.0 + d * kappa
    with np.errstate(divide="ignore", invalid="ignore"):
        s1 = dot(T, qd) / den
        s2 = (dot(T, qdd) + 2.0 * kappa * s1 * dot(n, qd) - d * kappa_s * s1 * s1) / den
    k_s1 = kappa * s1
    v = s1[..., None] * T
    a = s2[..., None] * T + (k_s1 * s1)[..., None] * n
    nd = -k_s1[..., None] * T
    ndd = -(kappa_s * s1 * s1 + kappa * s2)[..., None] * T - (k_s1 * k_s1)[..., None] * n
    return BoundaryFrame(xb, v, a, n, nd, ndd)


def radial_unit(w, wd, wdd):
    """Unit vector ``u = w/|w|`` with its first two time derivatives (``|w| > 0``)."""
    r = np.sqrt(dot(w, w))
    r = np.where(r > 0, r, 1.0)
    u = w / r[..., None]
    a = dot(u, wd)
    ud = (wd - u * a[..., None]) / r[..., None]
    udd = (wdd - 2.0 * ud * a[..., None]
           - u * (dot(ud, wd) + dot(u, wdd))[..., None]) / r[..., None]
    return u, ud, udd
