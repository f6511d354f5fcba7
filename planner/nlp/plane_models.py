"""The regions of ``F`` as the ``"optimal"`` family's program sees them: smooth rows, no
iteration in the graph.

Each member of ``F`` gives the program two things (:mod:`planner.nlp.plane`):

- **membership** ``sd(p) <= -D`` (the reference certainly inside by ``D``), as rows ``<= 0``
  that are smooth in ``p`` and ``D``, exact or conservative against the region's own signed
  distance (:mod:`planner.regions`), with auxiliary variables where that makes them so:

  - a disk: ``sqrt(|p - c|^2 + e^2) - R + D`` (conservative by at most ``e``);
  - a rounded polygon ``P_in (+) disk(rho)``, lifted: a point ``q`` and a depth ``s >= 0`` with
    ``A q <= b_in - s``, ``|p - q|^2 <= r^2``, ``r = rho - D + s >= R_MIN`` (exact but at the
    shrunken inner polygon's corners, where it rounds them by ``R_MIN``); a polygon with
    corners sharper than :data:`CORNER_FLOOR` is seen with them rounded to it, inside it
    (:func:`seen_region`; conservative there);
  - an ellipse ``x' Q x <= 1``, lifted by the S-lemma: the disk of radius ``D`` about ``p``
    lies in the ellipse exactly when some ``nu`` in ``(0, 1/q_max)`` has
    ``(nu - d^2) prod(1 - q_i nu) - nu sum_i q_i y_i^2 prod_{j != i}(1 - q_j nu) >= 0`` (a
    cubic in ``nu``; scaled by the minor semi-axis). ``nu`` is kept ``NU_GAP`` below
    ``1/q_max``: conservative there only.

- **keeping out** ``sd(p) >= D`` (an excursion's transitions clear of the other members of a
  union), lifted by the support function ``h``: a direction ``n`` with ``|n|^2 <= 1`` and
  ``n . p - h(n) >= D``. For a convex region ``sd(p) = max_{|n| <= 1} (n . p - h(n))`` outside
  it, so the rows are exact at the outward normal of the closest point and conservative
  elsewhere; ``h`` is ``n . c + R`` on a disk (``R |n| <= R``), ``n . c + sqrt(n' M n)`` on an
  ellipse (``M`` its shape matrix), ``max_i n . W_i + rho`` on a rounded polygon (``W_i`` its
  arcs' centres): one smooth row per term, no max in the graph;

- **condition 6's model** of the boundary near a sample (:meth:`crossing`): a signed distance
  for the band's gate and the range of the normal speeds ``nu(b) . v`` over the boundary points
  ``b`` within the reach. A polygon's is that of one boundary feature per transition (an edge
  or a corner arc), passed to the program as parameters (:data:`FEATURE`) and chosen from a
  solution's crossing point (:meth:`PolygonModel.features`); a disk's and an ellipse's are
  closed forms. The normals within the reach are those of the feature turned by at most
  ``alpha``, ``sin(alpha) <= s = sat(x)`` (a smooth upper bound of ``min(1, x)``), and the
  range ``vn -+ (|vn| s^2 + |vt| s)`` contains ``{n(phi) . v : |phi| <= alpha}``
  (``vn cos(phi) >= vn - |vn| (1 - cos(phi))`` and ``1 - cos(alpha) <= sin(alpha)^2``).

A moving member (:class:`planner.motion.MovingRegion`) is its region's model at the body-frame
point (:class:`MovingModel`).
"""

from __future__ import annotations

import functools
import math

import casadi as ca
import numpy as np

from ..motion import MovingRegion
from ..polygons import corner_tangents, max_corner_radius
from ..regions import Disk, Ellipse, Polygon

__all__ = ["FEATURE", "R_MIN", "CORNER_FLOOR", "NU_GAP", "MemberModel", "KeepOut", "DiskModel",
           "EllipseModel", "PolygonModel", "MovingModel", "member_model", "seen_region",
           "seen_signed_distance", "saturation", "normal_range"]

FEATURE = 14
"""Parameters of a crossing feature: ``[arc flag, a (2), b, S (2), T (2), L, W (2), m (2), c]``
(an edge's outward normal ``a`` and offset ``b``, start ``S``, direction ``T`` and length
``L``; an arc's centre ``W``, the bisector ``m`` of its normals and the cosine ``c`` of its
half-span)."""

R_MIN = 1e-2
"""The lifted polygon's least ball radius (m): the squared row never degenerates."""

CORNER_FLOOR = 0.2
"""A polygon's corners as the program sees them: rounded to at least this fraction of the
largest radius its edges hold (:class:`PolygonModel`). With sharp corners the membership and
condition 6's rows turn within millimetres and the solves wander (docs/DESIGN.md, section 5:
fuzz seed 29's rectangle, corners of 6 mm, hit IPOPT's iteration limit on every rung)."""

NU_GAP = 1e-3
"""The ellipse's S-lemma multiplier ``nu`` stays this far (relative) below ``1 / q_max``."""

_SMOOTH = 1e-2
"""A disk's distance from its centre is ``sqrt(|p - c|^2 + _SMOOTH^2)`` (m)."""

_EPS_SAT = 1e-4


def _relu(x, e=1e-8):
    return 0.5 * (x + ca.sqrt(x * x + e))


def _abs(x, d=1e-4):
    return ca.sqrt(x * x + d)


def saturation(x):
    """A smooth upper bound of ``min(1, x)`` for ``x >= 0``, at most ``1 + 0.005``.

    Examples
    --------
    >>> [round(float(saturation(x)), 4) for x in (0.0, 0.5, 1.0, 3.0)]
    [0.005, 0.505, 1.0, 1.005]
    """
    return x - 0.5 * ((x - 1.0) + ca.sqrt((x - 1.0) ** 2 + _EPS_SAT)) + 0.5 * math.sqrt(_EPS_SAT)


def normal_range(n, v, s):
    """``(lo, hi)``: bounds on ``n(phi) . v`` over the unit normals ``n(phi)`` within the angle
    ``alpha`` of the unit ``n``, ``sin(alpha) <= s`` (smooth: ``|x| ~ sqrt(x^2 + 1e-4)``)."""
    vn = ca.dot(n, v)
    vt = n[0] * v[1] - n[1] * v[0]
    spread = _abs(vn) * s * s + _abs(vt) * s
    return vn - spread, vn + spread


class MemberModel:
    """A static member of ``F`` for the program (the base: no lifted variables, no feature).

    ``inside(lift, p, D)`` returns rows ``<= 0``; ``lift`` makes auxiliary variables
    (:meth:`planner.nlp.plane.PlaneProgram.lift_var`) and records the site for the start's
    repair (:meth:`site_guess`). ``crossing(p, v, reach, F)`` returns ``(sd, lo, hi)``.
    """

    moving = None

    def __init__(self, region):
        self.region = region

    def gate(self, sd, F):
        """The distance condition 6's gate compares with the reach: ``sd`` (the crossing's)."""
        return sd

    def local(self, p, t=None):
        """The point in the region's own frame (a static region's: itself)."""
        return p

    def features(self, q) -> list:
        """Crossing features near the local point ``q``, nearest first: ``[(distance, F)]``."""
        return [(0.0, np.zeros(FEATURE), None)]

    def site_guess(self, p, D):
        """Values of a site's auxiliary variables (``(n, k)``) that make its rows hold where
        the site's point ``p`` (``(n, 2)``) is inside by ``D`` (``(n,)``); ``None``: none."""
        return None

    def support_terms(self, n) -> list:
        """Expressions whose largest bounds the support function ``h(n)`` for ``|n| <= 1``,
        exactly at ``|n| = 1``."""
        raise NotImplementedError

    def outside(self, lift, p, D, v=None, delta=0.0):
        """Rows ``<= 0`` that put ``p`` outside the region by ``D`` (:class:`KeepOut`): a
        lifted direction ``n``, ``|n|^2 <= 1``, and ``D - (n . p - h) <= 0`` per support term.

        With a velocity ``v`` the half-plane ``n . x >= h + D`` must also hold ``delta``
        before and after: ``D`` grows by ``delta |n . v|`` (the motion across the separating
        line; the caller adds the acceleration's share)."""
        n = lift("lift n", 2, -1.0, 1.0)
        lift.site(self.keep_out, p, D, (n,))
        if v is not None:
            D = D + delta * _abs(ca.dot(n, v), 1e-6)
        return [ca.sumsqr(n) - 1.0] + [D - (ca.dot(n, p) - h) for h in self.support_terms(n)]

    @property
    def keep_out(self) -> "KeepOut":
        """The start's guess of the keeping-out rows' direction (one object per model)."""
        if "_keep_out" not in self.__dict__:
            self._keep_out = KeepOut(self.region)
        return self._keep_out


class KeepOut:
    """The keeping-out rows' site guess: ``n`` the outward unit normal at the region's closest
    point to ``p`` (from the deepest point where ``p`` is inside), which makes the rows hold
    wherever ``sd(p) >= D``.

    Examples
    --------
    >>> KeepOut(Disk((0.0, 0.0), 1.0)).site_guess([[3.0, 4.0]], [0.5]).round(6).tolist()
    [[0.6, 0.8]]
    """

    def __init__(self, region):
        self.region = region

    def site_guess(self, p, D):
        p = np.atleast_2d(np.asarray(p, float))
        away = p - self.region.closest_point(p)
        inside = np.asarray(self.region.signed_distance(p)) <= 0
        away[inside] = p[inside] - np.asarray(self.region.deepest_point, float)
        norm = np.hypot(away[:, 0], away[:, 1])
        return np.where(norm[:, None] > 1e-12, away / np.maximum(norm, 1e-12)[:, None],
                        np.array([1.0, 0.0]))


class DiskModel(MemberModel):
    """A disk: the smoothed distance from its centre; condition 6 about its centre."""

    def __init__(self, region: Disk):
        super().__init__(region)
        self.c = ca.DM(list(region.center))
        self.R = float(region.radius)

    def inside(self, lift, p, D):
        return [ca.sqrt(ca.sumsqr(p - self.c) + _SMOOTH ** 2) - self.R + D]

    def support_terms(self, n):
        return [ca.dot(n, self.c) + self.R]

    def crossing(self, p, v, reach, F):
        w = p - self.c
        r = ca.sqrt(ca.sumsqr(w) + 1e-12)
        lo, hi = normal_range(w / r, v, saturation(reach / self.R))
        return r - self.R, lo, hi


class EllipseModel(MemberModel):
    """An ellipse: membership lifted by the S-lemma (one ``nu`` per site), condition 6 on the
    level set through the sample (the first-order distance ``g / |grad g|`` and its normal),
    the turn from the curvature at the sample's radial projection onto the boundary."""

    def __init__(self, region: Ellipse):
        super().__init__(region)
        self.c = np.asarray(region.center, float)
        self.R = np.asarray(region._R, float)
        self.ax = np.asarray(region.semi_axes, float)
        self.b = float(self.ax.min())
        self.q = (self.b / self.ax) ** 2          # scaled: max q = 1
        self.nu_max = (1.0 - NU_GAP) / float(self.q.max())

    def _y(self, p):
        """Local coordinates over the minor semi-axis."""
        return ca.DM(self.R).T @ (p - ca.DM(self.c)) / self.b

    def row(self, y, d, nu, backend=ca):
        """The S-lemma's cubic (``>= 0`` when the disk fits), for CasADi or numpy."""
        q0, q1 = self.q
        f0, f1 = 1.0 - q0 * nu, 1.0 - q1 * nu
        return (nu - d * d) * f0 * f1 - nu * (q0 * y[0] ** 2 * f1 + q1 * y[1] ** 2 * f0)

    def inside(self, lift, p, D):
        nu = lift("lift nu", 1, 1e-9, self.nu_max)
        lift.site(self, p, D, (nu,))
        return [-self.row(self._y(p), D / self.b, nu)]

    def support_terms(self, n):
        nl = ca.DM(self.R).T @ n
        return [ca.dot(n, ca.DM(self.c))
                + ca.sqrt((self.ax[0] * nl[0]) ** 2 + (self.ax[1] * nl[1]) ** 2 + 1e-12)]

    def site_guess(self, p, D):
        y = ((np.atleast_2d(p) - self.c) @ self.R / self.b).T[:, :, None]   # (2, n, 1)
        d = (np.atleast_1d(D) / self.b)[:, None]
        grid = np.concatenate([np.geomspace(1e-6, self.nu_max, 300)])[None, :]
        val = self.row(y, d, grid, np)
        return grid[0, np.argmax(val, axis=1)][:, None]

    def crossing(self, p, v, reach, F):
        a0, a1 = self.ax
        Y = ca.DM(self.R).T @ (p - ca.DM(self.c))
        Vl = ca.DM(self.R).T @ v
        g = (Y[0] / a0) ** 2 + (Y[1] / a1) ** 2 - 1.0
        grad = ca.vertcat(2.0 * Y[0] / a0 ** 2, 2.0 * Y[1] / a1 ** 2)
        gn = ca.sqrt(ca.sumsqr(grad) + (0.1 / self.b) ** 2)
        f = ca.sqrt(g + 1.0 + 1e-12)
        cs, sn = Y[0] / (a0 * f), Y[1] / (a1 * f)
        w = ca.sqrt((a0 * sn) ** 2 + (a1 * cs) ** 2 + 1e-12)
        kappa = a0 * a1 / w ** 3
        lo, hi = normal_range(grad / gn, Vl, saturation(reach * kappa))
        return g / gn, lo, hi


class PolygonModel(MemberModel):
    """A rounded convex polygon: lifted membership, condition 6 on one feature (parameters).

    Corners rounded less than :data:`CORNER_FLOOR` of the largest radius the edges hold are
    seen rounded to it (``seen``: the same vertices, radius ``rho``): that polygon lies inside
    the region, so its membership rows are conservative, and every normal of the region's
    boundary is one of the seen boundary's within ``pad = (rho - rho_F) max_i tan(phi_i / 2)``
    of it (``rho_F`` the region's radius, ``phi_i`` the turns): an arc's normals in condition
    6 are turned over the reach plus ``pad``, and its gate sees up to ``pad`` less distance
    outside its circle (:meth:`gate`); an edge lies on the region's edge line and turns from
    the seen edge's ends, before the region's corner, ``edge_turn`` times faster where that
    corner turns less than 90 degrees. Keeping out uses the region itself (its support
    function)."""

    def __init__(self, region):
        super().__init__(region)
        V = np.asarray(region._V, float)
        rho_f = float(region.corner_radius)
        seen = seen_region(region)
        self.seen, self.rho = seen, float(seen.corner_radius)
        tan_half = corner_tangents(V)
        # how far the region's boundary points are from the seen ones of the same normal (m)
        self.pad = (self.rho - rho_f) * float(np.max(tan_half))
        # an edge's turn per metre of reach past its end, over the seen radius: where the
        # region's corner (turn phi) is sharper than the seen one, sin(phi) / tan(phi / 2) =
        # 2 cos(phi / 2)^2 (at least 1), so that it is sin(phi) where the reach gets to the
        # region's vertex, rho tan(phi / 2) past the seen edge's end
        self.edge_turn = (1.0 if self.pad == 0.0
                          else max(1.0, float(np.max(2.0 / (1.0 + tan_half ** 2)))))
        self.A, self.bin = np.asarray(seen._A, float), np.asarray(seen._bin, float)
        self.S, self.T, self.L, _ = (np.asarray(x, float) for x in seen.edges())
        self.W = np.asarray(seen._W, float)
        self.centre = np.asarray(seen.deepest_point, float)
        self._support = (np.asarray(region._W, float), rho_f)

    def inside(self, lift, p, D):
        q = lift("lift q", 2, -1e4, 1e4)
        s = lift("lift s", 1, 0.0, 1e4)
        lift.site(self, p, D, (q, s))
        r = self.rho - D + s
        rows = [ca.dot(ca.DM(a), q) - bi + s for a, bi in zip(self.A, self.bin)]
        rows.append((ca.sumsqr(p - q) - r * r) / (2.0 * max(self.rho, R_MIN)))
        rows.append(R_MIN - r)
        return rows

    def gate(self, sd, F):
        """An arc's distance less up to ``pad`` outside its circle (``sd - pad sat(relu(sd)
        / pad)``: the region's boundary is at most ``pad`` nearer there, so the gate is on
        wherever the region's is); itself inside it, and on an edge (the region's edge line)."""
        if self.pad == 0.0:
            return sd
        return sd - F[0] * self.pad * saturation(_relu(sd) / self.pad)

    def support_terms(self, n):
        W, rho = self._support
        return [ca.dot(n, ca.DM(w)) + rho for w in W]

    def site_guess(self, p, D):
        """``s`` the least the rows allow, ``q`` the farthest point towards ``p`` on the segment
        from the inner polygon's Chebyshev centre that keeps ``A q <= b_in - s``."""
        p = np.atleast_2d(p)
        s = np.maximum(0.0, np.atleast_1d(D) - self.rho + R_MIN) + 1e-3
        d = p - self.centre
        ad = d @ self.A.T                                    # (n, k)
        room = self.bin[None, :] - s[:, None] - self.centre @ self.A.T
        lam = np.where(ad > 1e-12, np.maximum(room, 0.0) / np.where(ad > 1e-12, ad, 1.0),
                       np.inf)
        lam = np.clip(lam.min(axis=1), 0.0, 1.0)
        q = self.centre + lam[:, None] * d
        return np.column_stack([q, s])

    def feature(self, kind: str, i: int) -> np.ndarray:
        """The parameter vector of edge ``i`` or of the arc at corner ``i`` (between edges
        ``i - 1`` and ``i``)."""
        if kind == "edge":
            return np.array([0.0, *self.A[i], self.bin[i] + self.rho, *self.S[i], *self.T[i],
                             self.L[i], *self.W[i], *self.A[i], -1.0])
        m = self.A[i - 1] + self.A[i]
        m = m / np.hypot(*m)
        return np.array([1.0, *self.A[i], 0.0, *self.W[i], *self.T[i], 1.0, *self.W[i], *m,
                         float(m @ self.A[i])])

    def features(self, q):
        """Edges and arcs by their distance from ``q``, nearest first: ``[(distance, F,
        (kind, index))]``."""
        q = np.asarray(q, float)
        out = []
        for i in range(len(self.L)):
            tau = float(np.clip(self.T[i] @ (q - self.S[i]), 0.0, self.L[i]))
            out.append((float(np.hypot(*(q - self.S[i] - tau * self.T[i]))), ("edge", i)))
        if self.rho > 0:
            for j, c in enumerate(self.W):
                w = q - c
                a0 = math.atan2(self.A[j - 1][1], self.A[j - 1][0])
                span = (math.atan2(self.A[j][1], self.A[j][0]) - a0) % (2 * math.pi)
                if (math.atan2(w[1], w[0]) - a0) % (2 * math.pi) <= span:
                    d = abs(float(np.hypot(*w)) - self.rho)
                else:
                    d = min(float(np.hypot(*(q - c - self.rho * n)))
                            for n in (self.A[j - 1], self.A[j]))
                out.append((d, ("arc", j)))
        out.sort(key=lambda o: o[0])
        return [(d, self.feature(*f), f) for d, f in out]

    def crossing(self, p, v, reach, F):
        """An edge: its line's offset, its normal turned where the reach passes its ends onto
        the arcs. An arc: the distance from its circle, the normal from its centre turned by
        the reach over the radius; where the direction from the centre leaves the arc's span
        (the circle's inner side, inside ``F``) the distance is lengthened, which relieves the
        gate there."""
        flag, a, b = F[0], F[1:3], F[3]
        S, T, L, W = F[4:6], F[6:8], F[8], F[9:11]
        m, c = F[11:13], F[13]
        rho = max(self.rho, 1e-3)
        reach = reach + self.pad * flag     # an arc: the region's normals, the seen within pad
        w = p - W
        r = ca.sqrt(ca.sumsqr(w) + 1e-12)
        off = 4.0 * self.rho * _relu(c - ca.dot(m, w) / r)
        sd = (1.0 - flag) * (ca.dot(a, p) - b) + flag * (r - self.rho - off)
        n = (1.0 - flag) * a + flag * w / r
        tau = ca.dot(T, p - S)
        excess = _relu(reach - tau) + _relu(tau + reach - L)
        x = ((1.0 - flag) * self.edge_turn * excess + flag * reach) / rho
        lo, hi = normal_range(n, v, saturation(x))
        # an arc's normals are in its own span too: the bisector turned by the half-span;
        # the tighter of the two ranges, by smooth bounds of min and max that keep outside both
        lo_m, hi_m = normal_range(m, v, ca.sqrt(1.0 - c * c + 1e-12))
        e = 1e-4
        lo_a = 0.5 * (lo + lo_m + ca.sqrt((lo - lo_m) ** 2 + e)) - math.sqrt(e)
        hi_a = 0.5 * (hi + hi_m - ca.sqrt((hi - hi_m) ** 2 + e)) + math.sqrt(e)
        lo = (1.0 - flag) * lo + flag * lo_a
        hi = (1.0 - flag) * hi + flag * hi_a
        return sd, lo, hi


class MovingModel:
    """A moving member: its region's model at the body-frame point
    ``q = o + R(-theta)(p - o - c)``; the normal speeds relative to the boundary's, widened by
    ``|spin| reach`` (:func:`planner.geometry.normal_speed_range`)."""

    def __init__(self, member: MovingRegion):
        self.moving = member
        self.base = _static_model(member.region)

    def local(self, p, t=None):
        return self.moving.to_body(p, t)

    def features(self, q):
        return self.base.features(q)

    def gate(self, sd, F):
        return self.base.gate(sd, F)

    def site_guess(self, p, D):
        return self.base.site_guess(p, D)

    def inside(self, lift, p, D, t=None):
        return self.base.inside(lift, self.moving.to_body(p, t), D)

    def outside(self, lift, p, D, t=None, v=None, delta=0.0):
        if v is None:
            return self.base.outside(lift, self.moving.to_body(p, t), D)
        q, qd, _ = self.moving.state_to_body(p, v, ca.DM.zeros(2), t)
        return self.base.outside(lift, q, D, qd, delta)

    def crossing(self, p, v, reach, F, t=None):
        q, qd, _ = self.moving.state_to_body(p, v, ca.DM.zeros(2), t)
        sd, lo, hi = self.base.crossing(q, qd, reach, F)
        w = abs(self.moving.motion.spin) * reach
        return sd, lo - w, hi + w

    def riding(self, q, t):
        """World position, velocity and acceleration of the body point ``q`` at ``t``."""
        zero = ca.DM.zeros(2)
        return self.moving.state_to_world(q, zero, zero, t)


def seen_region(region):
    """The region as the program's rows see it: a polygon whose corners are sharper than
    :data:`CORNER_FLOOR` of the largest radius its edges hold, with its corners rounded to
    that (a :class:`~planner.regions.Polygon` of the same vertices, inside it); any other
    region itself.

    Examples
    --------
    >>> from planner.regions import Rectangle
    >>> seen_region(Rectangle((0.0, 0.0), (4.0, 2.0))).corner_radius
    0.2
    >>> r = Rectangle((0.0, 0.0), (4.0, 2.0), corner_radius=0.5)
    >>> seen_region(r) is r
    True
    """
    if not hasattr(region, "edges"):
        return region
    rounded = _rounded(region)
    return region if rounded is None else rounded


@functools.lru_cache(maxsize=64)
def _rounded(region):
    """The seen polygon of :func:`seen_region`, ``None`` where the region is rounded enough."""
    V = np.asarray(region._V, float)
    rho = CORNER_FLOOR * max_corner_radius(V)
    if rho <= float(region.corner_radius) * (1.0 + 1e-9):
        return None
    return Polygon(tuple(map(tuple, V)), rho)


def seen_signed_distance(geometry, p, t, member: int):
    """``geometry``'s signed distance of ``p`` to its member ``member`` at ``t``, of the
    region the program sees (:func:`seen_region`): the same where the region is itself, else
    at least the region's own (the seen polygon lies inside it). Depths that the program's
    rows must meet at a fixed point (a start, a hold) are measured with it."""
    shape = geometry.members[member]
    if isinstance(shape, MovingRegion):
        return seen_region(shape.region).signed_distance(shape.to_body(p, t))
    return seen_region(shape).signed_distance(p)


def _static_model(region) -> MemberModel:
    if isinstance(region, Disk):
        return DiskModel(region)
    if isinstance(region, Ellipse):
        return EllipseModel(region)
    if hasattr(region, "edges"):
        return PolygonModel(region)
    raise ValueError(f"the optimal family has no model of a {type(region).__name__} region")


class _Static:
    """A static member's model with the program's calling convention (a time argument)."""

    def __init__(self, model):
        self.base = model
        self.moving = None

    def local(self, p, t=None):
        return p

    def features(self, q):
        return self.base.features(q)

    def gate(self, sd, F):
        return self.base.gate(sd, F)

    def site_guess(self, p, D):
        return self.base.site_guess(p, D)

    def inside(self, lift, p, D, t=None):
        return self.base.inside(lift, p, D)

    def outside(self, lift, p, D, t=None, v=None, delta=0.0):
        return self.base.outside(lift, p, D, v, delta)

    def crossing(self, p, v, reach, F, t=None):
        return self.base.crossing(p, v, reach, F)


def member_model(member):
    """The program's model of a member of ``F`` (static or moving)."""
    if isinstance(member, MovingRegion):
        return MovingModel(member)
    return _Static(_static_model(member))
