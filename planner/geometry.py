"""The geometry the designs see: the region F, the path, the state's layout, anchors and frames.

The shapes are :mod:`planner.regions` (a disk, ellipse, rectangle, polygon, or a disjoint union)
and :mod:`planner.paths` (a circle, lemniscate or waypoint route). :class:`Geometry` gives, at
times ``t``, the path's state ``(g, g', g'')`` and the *boundary frame* of a region member: the
boundary point ``x_b(t)`` closest to ``g(t)`` and the inward normal ``n(t)`` there, with their
derivatives (the paper's ``x_b`` and cushion point ``x_b + depth n``). Where the closest-point
map has kinks (a polygon's corners; a curvature jump between an edge and a corner arc) the
frame is averaged over a short time window with a smooth kernel, so that the anchors stay
smooth. Points are ``(..., 2)`` numpy arrays or, for a disk and a circle (the NLP's), CasADi
``(2, 1)`` columns.
"""

from __future__ import annotations

import functools
from dataclasses import dataclass

import numpy as np

from .motion import MovingRegion, MovingUnion
from .paths import CirclePath
from .regions import BoundaryFrame, Disk, cosine_range, is_symbolic

__all__ = ["Geometry", "BoundaryFrame", "Disk", "CirclePath", "is_symbolic",
           "normal_speed_range", "smoothed_frame"]

_NODES = 8
"""Kernel nodes per half window of the smoothed frame."""


def _kernel(s, tau):
    """``K(s) = (1 - (s/tau)^2)^4`` on ``|s| < tau`` (C3) and its first two derivatives."""
    x = s / tau
    inside = np.abs(x) < 1.0
    u = np.where(inside, 1.0 - x * x, 0.0)
    k = u ** 4
    k1 = -8.0 * x * u ** 3 / tau
    k2 = (-8.0 * u ** 3 + 48.0 * x * x * u ** 2) / (tau * tau)
    return k, np.where(inside, k1, 0.0), np.where(inside, k2, 0.0)


def smoothed_frame(frame_at, t, tau: float) -> BoundaryFrame:
    """A boundary frame averaged over ``[t - tau, t + tau]``: the kernel-weighted mean of the
    exact frame at the fixed nodes ``j h`` (``h = tau / 8``), with exact derivatives of that
    mean (the quotient rule on the kernel's derivatives).

    The mean of points at a depth of a convex region is at least that deep, so the smoothed
    anchors stay inside ``F``; the nodes do not move with ``t``, so the value at a time does not
    depend on the other times evaluated with it.

    Parameters
    ----------
    frame_at : callable
        ``frame_at(times) -> BoundaryFrame`` of the exact frame, fields ``(N, 2)``.
    t : array of times
    tau : float
        The half window (s).

    Examples
    --------
    >>> F = Disk((0.0, 0.0), 1.0)
    >>> g = CirclePath((0.0, 0.0), 2.0, 0.5)
    >>> fr = smoothed_frame(lambda u: F.boundary_frame(*g.state(u)), np.array([0.0]), 0.2)
    >>> bool(np.hypot(*fr.point[0]) < 1.0), bool(np.hypot(*fr.point[0]) > 0.999)
    (True, True)
    """
    t = np.asarray(t, float)
    shape = t.shape
    t = t.ravel()
    h = tau / _NODES
    j0 = np.rint(t / h).astype(np.int64)
    lo, hi = int(j0.min()) - _NODES, int(j0.max()) + _NODES
    nodes = np.arange(lo, hi + 1) * h
    fr = frame_at(nodes)
    idx = j0[:, None] + np.arange(-_NODES, _NODES + 1)[None, :] - lo     # (N, 2*8+1)
    k, k1, k2 = _kernel(t[:, None] - nodes[idx], tau)
    W, W1, W2 = k.sum(1), k1.sum(1), k2.sum(1)

    def mean(F):
        A = np.einsum("nk,nkd->nd", k, F[idx])
        A1 = np.einsum("nk,nkd->nd", k1, F[idx])
        A2 = np.einsum("nk,nkd->nd", k2, F[idx])
        v = A / W[:, None]
        d1 = (A1 - v * W1[:, None]) / W[:, None]
        d2 = (A2 - 2.0 * d1 * W1[:, None] - v * W2[:, None]) / W[:, None]
        return v, d1, d2

    p, pd, pdd = mean(fr.point)
    n, nd, ndd = mean(fr.normal)
    out = BoundaryFrame(p, pd, pdd, n, nd, ndd)
    return out.reshape(shape)


@dataclass(frozen=True)
class Geometry:
    """The region, the path and the layout of the state, as the reference needs them.

    Attributes
    ----------
    region
        The feedback region ``F`` (:mod:`planner.regions`; a ``Union`` for several), or a
        region that moves (:mod:`planner.motion`): then every query takes the time.
    path
        The desired path ``g(t)`` (:mod:`planner.paths`).
    dim : int
        State dimension.
    position : (int, int)
        The state components that the region and the path constrain (``P``).
    others : "polar-angle", "heading" or tuple of float
        The non-position components of the reference.
    smoothing : float
        The half window (s) of the frame of a member whose boundary is not smooth (0: none).

    Examples
    --------
    >>> from planner.problem import as_problem
    >>> geo = as_problem("paper-simulation").geometry
    >>> geo.position, type(geo.region).__name__, type(geo.path).__name__
    ((0, 1), 'Disk', 'CirclePath')
    """

    region: object
    path: object
    dim: int
    position: tuple[int, int]
    others: object
    smoothing: float = 0.0

    @classmethod
    def of_scenario(cls, sc) -> "Geometry":
        """The geometry of a checked scenario: its region and path objects (``sc.shapes``),
        the state layout, ``others`` and the design's anchor smoothing."""
        return cls(sc.shapes.region, sc.shapes.path, sc.system.dim, tuple(sc.system.position),
                   sc.path.others, sc.design.anchor_smoothing)

    @property
    def members(self) -> tuple:
        """The convex regions whose union is ``F``."""
        return self.region.members

    @property
    def moving(self) -> bool:
        """``F`` moves (:mod:`planner.motion`)."""
        return isinstance(self.region, (MovingRegion, MovingUnion))

    def signed_distance(self, p, t=None, member: int | None = None):
        """The signed distance of ``p`` to ``F`` (or to one member) at time(s) ``t``; the
        time is needed only when ``F`` moves. Also of a CasADi point and time."""
        shape = self.region if member is None else self.members[member]
        if self.moving:
            if t is None:
                raise ValueError("a moving region's signed distance needs the time")
            return shape.signed_distance(p, t)
        return shape.signed_distance(p)

    def contains(self, p, t=None):
        """``P x`` in ``F(t)``: ``signed_distance(p, t) <= 0``."""
        return self.signed_distance(p, t) <= 0

    def nearest_member(self, p, t=None):
        """The index of the member nearest to the point(s) ``p`` (at ``t``)."""
        if len(self.members) == 1:
            return np.zeros(np.shape(p)[:-1], dtype=int)
        return self.region.nearest(p, t) if self.moving else self.region.nearest(p)

    def path_state(self, t):
        """``(g, g', g'')`` at time(s) ``t``."""
        return self.path.state(t)

    def nearest(self, t) -> np.ndarray:
        """The index of the member nearest to ``g(t)`` (one region: 0, no path evaluated)."""
        if len(self.members) == 1:
            return np.zeros(np.shape(t), dtype=int)
        return self.nearest_member(self.path.position(t), t)

    def smoothed(self, member: int) -> bool:
        """The frame of ``member`` is smoothed (its boundary has kinks)."""
        return self.smoothing > 0 and not self.members[member].smooth_boundary

    def frame(self, t, path_state=None, member: int | None = None) -> BoundaryFrame:
        """The boundary frame of ``member`` (default: the single region, or the member nearest
        to ``g(t)``) at the path point ``g(t)``."""
        if member is None and len(self.members) > 1:
            m = self.nearest(t)
            frames = [self.frame(t, path_state, member=k) for k in range(len(self.members))]
            pick = lambda f: np.choose(m[..., None], [getattr(fr, f) for fr in frames])  # noqa
            return BoundaryFrame(*(pick(f) for f in ("point", "velocity", "acceleration",
                                                      "normal", "normal_rate", "normal_accel")))
        member = 0 if member is None else member
        shape = self.members[member]
        if self.moving:
            at = lambda u, g: shape.boundary_frame(*g, u)  # noqa: E731
        else:
            at = lambda u, g: shape.boundary_frame(*g)  # noqa: E731
        if self.smoothed(member) and not is_symbolic(t):
            return smoothed_frame(lambda u: at(u, self.path_state(u)), t, self.smoothing)
        g = self.path_state(t) if path_state is None else path_state
        return at(t, g)

    def frames(self, t, members, path_state=None) -> BoundaryFrame:
        """The frame at each time ``t[k]`` of its own member ``members[k]`` (arrays ``(N,)``)."""
        t = np.asarray(t, float)
        g = self.path_state(t) if path_state is None else path_state
        members = np.broadcast_to(np.asarray(members, int), t.shape)
        if len(self.members) == 1:
            return self.frame(t, g, 0)
        out = [np.zeros(t.shape + (2,)) for _ in range(6)]
        for m in np.unique(members):
            sel = members == m
            fr = self.frame(t[sel], tuple(v[sel] for v in g), int(m))
            for o, v in zip(out, fr.as_tuple()):
                o[sel] = v
        return BoundaryFrame(*out)

    def anchor(self, t, depth, member: int | None = None):
        """Position, velocity, acceleration of the path (``depth is None``) or of the point
        ``depth`` inside ``F`` along the inward normal at ``x_b(t)``."""
        g = self.path_state(t)
        if depth is None:
            return g
        return self.frame(t, g, member).offset(depth)

    @property
    def concentric(self) -> bool:
        """The path is a circle about the centre of a disk region."""
        return (isinstance(self.path, CirclePath) and isinstance(self.region, Disk)
                and np.allclose(self.path.center, self.region.center, rtol=0, atol=1e-12))

    def radius(self, t, depth):
        """Distance of an anchor from a disk region's centre (all anchors lie on one ray)."""
        import casadi as ca

        p = self.anchor(t, depth)[0]
        c = self.region.center
        if is_symbolic(p):
            return ca.norm_2(p - ca.DM(list(c)))
        return np.linalg.norm(p - np.asarray(c), axis=-1)

    def others_at(self, t):
        """Non-position components of the reference and their derivatives, shape ``(N, n-2)``."""
        t = np.atleast_1d(np.asarray(t, float))
        if self.others == "polar-angle":
            val = self.path.angle(t)[:, None]
            return val, np.full_like(val, self.path.rate), np.zeros_like(val)
        if self.others == "heading":
            return (self.path.heading(t)[:, None], self.path.heading_rate(t)[:, None],
                    self.path.heading_accel(t)[:, None])
        val = np.broadcast_to(np.asarray(self.others, float), (t.size, len(self.others)))
        return val.copy(), np.zeros_like(val), np.zeros_like(val)


@functools.lru_cache(maxsize=64)
def _boundary_normals(region):
    """A convex region's dense boundary sample (2000 points) and its outward normals, made
    once per region (read-only)."""
    bpts = np.asarray(region.boundary_points(2000), float)[:-1]
    nu = -np.asarray(region.inward_normal(bpts), float)
    bpts.flags.writeable = nu.flags.writeable = False
    return bpts, nu


def normal_speed_range(region, p, v, radius, t=None):
    """The least and the largest ``nu(b) . v`` over the boundary points ``b`` within ``radius``
    of ``p`` (``nu``: the outward unit normal at ``b``); ``(+inf, -inf)`` where no boundary point
    is that near. For a moving region (times ``t``) the speed is relative to the boundary's:
    ``nu(b) . (v - v_b(b))``.

    It bounds how fast a point that may be anywhere within ``radius`` of ``p`` and on the
    boundary moves across it when it moves at ``v`` (the certificate's condition 6). For a disk
    the boundary points near ``p`` are an arc and the range is in closed form, for a rounded or
    sharp polygon too (:meth:`planner.regions.Polygon.normal_speed_range`); for an ellipse it
    is taken over a dense sample of the boundary (2000 points), at the rows within ``radius``
    of the boundary.

    Parameters
    ----------
    region : a region of :mod:`planner.regions`
    p, v : (N, 2) arrays
    radius : (N,) array
    t : (N,) array, optional
        The times, for a moving region. In the region's frame the boundary stands still and
        the point moves at its body-frame velocity ``q'`` (:meth:`planner.motion.MovingRegion.
        state_to_body`); the boundary point ``b`` moves at ``v_b(b) = v_b(p) + theta' J (b -
        p)``, so ``nu . (v - v_b(b))`` is the body-frame ``nu_0 . q'`` within
        ``|theta'| |b - p| <= |theta'| radius``: the range widens by that (exact without spin).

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
    if isinstance(region, (MovingRegion, MovingUnion)):
        t = np.broadcast_to(np.asarray(t, float), p.shape[:1])
        lo, hi = np.full(p.shape[0], np.inf), np.full(p.shape[0], -np.inf)
        for m in region.members:
            q, qd, _ = m.state_to_body(p, v, np.zeros_like(v), t)
            a, b = normal_speed_range(m.region, q, qd, radius)
            w = abs(m.motion.spin) * radius
            lo, hi = np.minimum(lo, a - w), np.maximum(hi, b + w)
        return lo, hi
    if isinstance(region, Disk):
        c, R = np.asarray(region.center, float), float(region.radius)
        w = p - c
        D = np.hypot(w[:, 0], w[:, 1])
        phi = np.arctan2(w[:, 1], w[:, 0])
        with np.errstate(divide="ignore", invalid="ignore"):
            cos_a = (R * R + D * D - radius * radius) / (2.0 * R * D)
        near = (np.abs(D - R) <= radius) | (D == 0) & (radius >= R)
        alpha = np.where(D > 0, np.arccos(np.clip(cos_a, -1.0, 1.0)), np.pi)
        # nu(theta) . v = |v| cos(theta - psi) over theta in [phi - alpha, phi + alpha]
        lo, hi = cosine_range(np.hypot(v[:, 0], v[:, 1]), np.arctan2(v[:, 1], v[:, 0]),
                              phi - alpha, phi + alpha)
        return np.where(near, lo, np.inf), np.where(near, hi, -np.inf)
    if hasattr(region, "normal_speed_range"):       # a rounded polygon: exact
        return region.normal_speed_range(p, v, radius)
    if not (len(region.members) == 1 and region.members[0] is region):   # a union: each member
        lo, hi = np.full(p.shape[0], np.inf), np.full(p.shape[0], -np.inf)
        for m in region.members:
            a, b = normal_speed_range(m, p, v, radius)
            lo, hi = np.minimum(lo, a), np.maximum(hi, b)
        return lo, hi
    bpts, nu = _boundary_normals(region)
    lo = np.full(p.shape[0], np.inf)
    hi = np.full(p.shape[0], -np.inf)
    # no boundary point is nearer than |sd|: only the rows within reach of the boundary
    rows = np.flatnonzero(np.abs(region.signed_distance(p)) <= radius + 1e-9)
    for a in range(0, rows.size, 256):          # in blocks: memory ~ 256 x boundary samples
        k = rows[a:a + 256]
        pb, vb, rb = p[k], v[k], radius[k]
        dist = np.hypot(pb[:, None, 0] - bpts[None, :, 0], pb[:, None, 1] - bpts[None, :, 1])
        proj = vb[:, :1] * nu[:, 0] + vb[:, 1:] * nu[:, 1]
        inside = dist <= rb[:, None]
        lo[k] = np.where(inside, proj, np.inf).min(axis=1)
        hi[k] = np.where(inside, proj, -np.inf).max(axis=1)
    return lo, hi
