"""A scenario's region and path built as objects, sampled once, with the path's clearance from F
(static or moving)."""

from __future__ import annotations

import math
from collections import OrderedDict
from dataclasses import dataclass

import numpy as np

from .scenario.validation import ScenarioError, built, fail

__all__ = [
    "Shapes", "still", "anchors", "PATH_SAMPLES", "build_shapes", "MOVING_RESOLUTION",
    "UNION_RESOLUTION", "MAX_MOVING_SAMPLES", "sampled_lower_bound", "extent", "member_speed",
    "member_accel", "outline",
]


@dataclass(frozen=True)
class Shapes:
    """A scenario's region and path objects, built once when it is checked.

    Attributes
    ----------
    region : a region of :mod:`planner.regions` (a ``Union`` for several)
    path : a path of :mod:`planner.paths`
    samples : (t, g, g', g'')
        The path sampled over one lap (or the whole open route); for a moving region over the
        whole mission, every ``h`` with ``L h / 2 <= MOVING_RESOLUTION``
        (:func:`_moving_geometry`).
    distances : array
        The signed distance of each sample to ``F`` (to ``F(t_k)`` for a moving region).
    clearance : float
        The least distance from the path to ``F`` (m): exact for a circle and a disk, else the
        least over the samples.
    max_turn_rate : float
        The largest rate at which the path's direction turns (rad/s).
    horizon : float or None
        A moving region's (:attr:`moving`): the samples then span ``[0, horizon]``, the
        simulation's duration, and ``distances`` are ``sd(g(t_k), t_k)`` at their times;
        ``None`` for a static region.
    clearance_bound : float or None
        A moving region's: a lower bound on ``sd(g(t), t)`` over the whole horizon, between
        the samples too (:func:`sampled_lower_bound`); ``None`` for a static region.

    Examples
    --------
    >>> from planner.scenario import BUILTIN_SCENARIOS
    >>> sh = BUILTIN_SCENARIOS["carrier"]().shapes
    >>> sh.moving, sh.horizon, round(sh.clearance, 6), sh.clearance_bound > 0.99
    (True, 30.0, 1.0, True)
    """

    region: object
    path: object
    samples: tuple
    distances: np.ndarray
    clearance: float
    max_turn_rate: float
    horizon: float | None = None
    clearance_bound: float | None = None

    @property
    def moving(self) -> bool:
        """Some region has a motion: ``region`` is a ``MovingRegion`` or a ``MovingUnion``
        (:mod:`planner.motion`), whose every query takes the time."""
        return self.horizon is not None


def still(member):
    """The static region of a moving member (its shape in its own frame), else the member."""
    return member.region if hasattr(member, "motion") else member


def anchors(region, g, gd, gdd, t=None):
    """The closest boundary points of ``F`` (``F(t)`` at the times ``t``) to the moving point
    ``g`` and the inward normals there, ``(N, 2)`` each; a union's from its nearest member."""
    if t is None:
        frame = region.boundary_frame(g, gd, gdd)
        return frame.point, frame.normal
    frames = [m.boundary_frame(g, gd, gdd, t) for m in region.members]
    if len(frames) == 1:
        return frames[0].point, frames[0].normal
    k = np.asarray(region.nearest(g, t))
    pick = lambda name: np.stack([getattr(f, name) for f in frames])[k, np.arange(k.size)]  # noqa
    return pick("point"), pick("normal")


PATH_SAMPLES = 4000
"""Samples of the path (one lap or the whole route) behind the geometric checks."""


SHAPES_KEPT = 32
"""Built shapes kept (:func:`build_shapes`); the least recently used is dropped beyond this."""

_BUILT: OrderedDict = OrderedDict()


def build_shapes(sc) -> Shapes:
    """Build and sample the scenario's region and path.

    They depend on the scenario's regions, path and simulation only (and this module's
    sampling settings), so scenarios that share those (a scenario and its ``replace`` with
    other gains, say) share one :class:`Shapes`, built once; its sample arrays are read-only.

    Examples
    --------
    >>> from planner.scenario import BUILTIN_SCENARIOS
    >>> sc = BUILTIN_SCENARIOS["mocap-rectangle"]()
    >>> build_shapes(sc.replace({"gains.k1": 2.0})) is build_shapes(sc)
    True
    >>> build_shapes(sc.replace({"path.speed": 1.0})) is build_shapes(sc)
    False
    """
    key = (sc.regions, sc.path, sc.simulation, PATH_SAMPLES, MOVING_RESOLUTION,
           UNION_RESOLUTION, MAX_MOVING_SAMPLES, _COARSE)      # and the sampling's settings
    if key in _BUILT:
        _BUILT.move_to_end(key)
        return _BUILT[key]
    shapes = _build_shapes(sc)
    for a in (*shapes.samples, shapes.distances):
        a.flags.writeable = False
    _BUILT[key] = shapes
    while len(_BUILT) > SHAPES_KEPT:
        _BUILT.popitem(last=False)
    return shapes


def _build_shapes(sc) -> Shapes:
    from . import regions

    specs = sc.regions
    members = [r.shape() for r in specs]
    if any(r.motion is not None for r in specs):
        return _moving_geometry(sc, members)
    if sc.path.frame == "region":
        fail("path.frame", sc.path.frame, "a path in the frame of the one moving region, but "
                                           "no region has a motion ([region.motion]): use "
                                           "frame = 'world'")
    if len(members) == 1:
        region = members[0]
    else:
        region = built("regions", lambda: regions.Union(tuple(members)))
    path = sc.path.shape()
    lap = path.period if path.closed else path.duration
    t = np.linspace(0.0, lap, PATH_SAMPLES + 1)
    g, gd, gdd = path.state(t)
    dist = region.signed_distance(g)
    clear = float(dist.min())
    if isinstance(region, regions.Disk) and sc.path.kind == "circle" and clear > 0:
        gap = math.dist(sc.path.center, region.center)
        clear = abs(gap - sc.path.radius) - region.radius
    turn = (abs(sc.path.rate) if sc.path.kind == "circle"
            else float(np.max(np.abs(path.heading_rate(t)))))
    return Shapes(region, path, (t, g, gd, gdd), dist, clear, turn)


MOVING_RESOLUTION = 1e-3
"""Largest drop (m) of the path's distance to a moving ``F`` between two samples: it sets the
time step of the samples (:func:`sampled_lower_bound`)."""


UNION_RESOLUTION = 1e-2
"""Largest drop (m) of the gap between two moving members between two samples in time, and the
spacing of the boundary points that sample it."""


MAX_MOVING_SAMPLES = 400_000
"""At most this many times sample the path against a moving region (a coarser step then
widens the margin of :func:`sampled_lower_bound`, it never hides a crossing)."""


def sampled_lower_bound(values: np.ndarray, step: float, lipschitz: float) -> float:
    """A lower bound on ``f`` over ``[t_0, t_N]`` from its samples every ``step``, when ``f``
    changes at most at ``lipschitz`` per second: between ``t_k`` and ``t_k+1``, ``f(t) >=
    max(f_k - L (t - t_k), f_k+1 - L (t_k+1 - t)) >= (f_k + f_k+1 - L step) / 2``.

    Examples
    --------
    >>> sampled_lower_bound(np.array([1.0, 1.0, 3.0]), 0.5, 2.0)
    0.5
    >>> sampled_lower_bound(np.abs(np.linspace(-1, 1, 3)), 1.0, 1.0)   # |t| on [-1, 1]: 0
    0.0
    """
    v = np.asarray(values, float)
    if v.size == 1:
        return float(v[0])
    return float(np.min(0.5 * (v[:-1] + v[1:] - lipschitz * step)))


def extent(member) -> float:
    """An upper bound on the distance of a point of a moving member's ``F0`` from its centre
    ``o`` (m): a disk's radius, an ellipse's larger semi-axis, and for a (rounded) polygon the
    farthest vertex of the sharp polygon (the rounded one lies inside it, and a distance is
    largest over a convex polygon at a vertex).

    Examples
    --------
    >>> from planner.motion import MovingRegion, RegionMotion
    >>> from planner.regions import Disk, Rectangle
    >>> still = RegionMotion.linear((0.0, 0.0))
    >>> extent(MovingRegion(Disk((1.0, 0.0), 0.5), still))
    0.5
    >>> extent(MovingRegion(Rectangle((1.0, 0.0), (2.0, 2.0), corner_radius=0.5), still))
    1.4142135623730951
    """
    from .regions import Disk, Ellipse, Rectangle

    r = member.region
    if isinstance(r, Disk):
        return float(r.radius)
    if isinstance(r, Ellipse):
        return float(max(r.semi_axes))
    V = np.asarray((r.as_polygon() if isinstance(r, Rectangle) else r).vertices, float)
    return float(np.max(np.hypot(*(V - np.asarray(member.centre)).T)))


def member_speed(member) -> float:
    """An upper bound on the speed of a moving member's points: ``max |c'| + |spin| extent``."""
    return float(member.motion.peak_speed(extent(member)))


def member_accel(member) -> float:
    """An upper bound on the acceleration of its points: ``max |c''| + spin^2 extent``."""
    return float(member.motion.peak_accel(extent(member)))


def _moving_geometry(sc, members) -> Shapes:
    """A moving ``F`` (``planner.motion.moving_region``) and the path sampled over the mission.

    The path's distance ``s(t) = sd(g(t), t)`` changes at most at ``L = max |g'| + max_i V_i``,
    ``V_i`` the speed bound of member ``i``'s points (:func:`member_speed`): at a fixed point
    ``d sd/dt = -v_n(b)``, the outward normal velocity of the boundary at the closest point
    ``b`` (a rotation's part along ``p - b`` is tangent), and ``sd`` is 1-Lipschitz in the point.
    Sampled every ``h <= 2 MOVING_RESOLUTION / L``, ``s(t) >= (s_k + s_k+1 - L h)/2``
    (:func:`sampled_lower_bound`), so the path stays outside ``F`` at every time when that
    bound is positive: a crossing between samples cannot be missed.
    """
    from .motion import CarriedPath, moving_region

    specs = sc.regions
    region = moving_region(members, [None if r.motion is None else r.motion.build()
                                     for r in specs])
    movers = [m for m, r in zip(region.members, specs) if r.motion is not None]
    if len(region.members) > 1:
        _union_in_time(region, sc.simulation.duration)
    base = sc.path.shape()
    T = sc.simulation.duration
    path = base
    if sc.path.frame == "region":
        if len(movers) > 1:
            fail("path.frame", sc.path.frame,
                  f"a path in the frame of the one moving region, but {len(movers)} regions "
                  f"have a motion: write the path in the world (frame = 'world')")
        path = CarriedPath(base, movers[0], horizon=T)
    span = T if base.closed else min(T, base.duration)
    lip = float(path.peak_speed) + max(member_speed(m) for m in region.members)
    n = int(min(max(math.ceil(span * lip / (2 * MOVING_RESOLUTION)), PATH_SAMPLES),
                MAX_MOVING_SAMPLES))
    t = np.linspace(0.0, span, n + 1)
    g, gd, gdd = path.state(t)
    dist = np.asarray(region.signed_distance(g, t), float)
    bound = sampled_lower_bound(dist, span / n, lip)
    if sc.path.frame == "region":
        turn = float(np.max(np.abs(path.heading_rate(t))))
    elif sc.path.kind == "circle":
        turn = abs(sc.path.rate)
    else:
        lap = base.period if base.closed else base.duration
        turn = float(np.max(np.abs(base.heading_rate(np.linspace(0.0, lap,
                                                                 PATH_SAMPLES + 1)))))
    return Shapes(region, path, (t, g, gd, gdd), dist, float(dist.min()), turn, span, bound)


def outline(member, res: float) -> np.ndarray:
    """Points of a member's ``F0`` outline at most ``res / 2`` apart: ``boundary_points`` with
    enough points that a curved part's chords are at most ``res / 2`` (``4 length / res``: an
    ellipse's perimeter is at least ``4 a``), each segment cut into equal pieces."""
    ring = np.asarray(member.region.boundary_points(400), float)
    length = float(np.sum(np.hypot(*np.diff(ring, axis=0).T)))
    ring = np.asarray(member.region.boundary_points(max(400, math.ceil(4 * length / res))),
                      float)
    seg = np.diff(ring, axis=0)
    pieces = np.maximum(1, np.ceil(np.hypot(*seg.T) / (0.5 * res))).astype(int)
    out = [ring[i] + np.outer(np.arange(k) / k, seg[i]) for i, k in enumerate(pieces)]
    return np.concatenate(out)


_COARSE = 16
"""The stride of the first, coarse pass of :func:`_union_in_time` (in fine samples)."""


def _union_in_time(region, duration: float) -> None:
    """Refuse members of a moving union that overlap at some time of ``[0, duration]``.

    For convex members ``A``, ``B`` the gap ``min(min over dB of sd_A, min over dA of sd_B)``
    is their distance when disjoint and ``<= 0`` when they meet (one inside the other
    included). It changes at most at ``V_A + V_B`` (the members' speed bounds). Each boundary
    is sampled by its outline (``boundary_points``: on the boundary, curved parts by chords of
    at most ``s/2``, ``s = UNION_RESOLUTION``) cut into pieces of at most ``s/2``: the samples
    lie in the member (convexity), so a sample inside the other member is an overlap, and every
    boundary point is within ``s`` of a sample (on an edge ``s/4``; on an arc of chord
    ``c <= s/2`` and turn ``phi``, ``c / (2 cos(phi/2))``), so sampling raises the gap by at
    most ``s``. The pair is disjoint at every time when :func:`sampled_lower_bound` minus ``s``
    is positive. The samples are every ``s / (2 (V_A + V_B))``, first every ``_COARSE``-th of
    them: where the bound over two neighbouring coarse samples already clears ``s``, the samples
    between them cannot lower it, and only the other intervals are sampled in full.
    """
    import itertools

    from . import regions

    regs = region.members
    for i, j in itertools.combinations(range(len(regs)), 2):
        a, b = regs[i], regs[j]
        lip = member_speed(a) + member_speed(b)
        if lip == 0.0:
            try:
                regions.Union((a.region, b.region))
            except ValueError:
                raise ScenarioError(f"regions: regions {i} and {j} overlap") from None
            continue
        edges = [outline(m, UNION_RESOLUTION) for m in (a, b)]
        spacing = UNION_RESOLUTION
        n = int(min(max(math.ceil(duration * lip / (2 * UNION_RESOLUTION)), 200), 20000))
        t = np.linspace(0.0, duration, n + 1)
        gap = np.full(t.size, np.inf)        # inf: a sample not computed
        where = np.zeros((t.size, 2))

        def sample(idx):
            """``gap`` and ``where`` at the samples ``idx``."""
            for pts, own, other in ((edges[1], b, a), (edges[0], a, b)):
                for lo in range(0, idx.size, 256):
                    ii = idx[lo:lo + 256]
                    tt = t[ii, None] + np.zeros(len(pts))
                    w = own.to_world(np.broadcast_to(pts, tt.shape + (2,)), tt)
                    d = np.asarray(other.signed_distance(w, tt), float)
                    kk = np.argmin(d, axis=1)
                    dk = d[np.arange(d.shape[0]), kk]
                    better = dk < gap[ii]
                    gap[ii[better]] = dk[better]
                    where[ii[better]] = w[np.arange(d.shape[0]), kk][better]

        # coarse to fine: every COARSE-th sample first; an interval between two of them whose
        # own sampled bound clears the spacing holds at every time of it, so its samples
        # in between change nothing above; the rest are sampled every duration / n
        coarse = np.unique(np.r_[np.arange(0, n + 1, _COARSE), n])
        sample(coarse)
        lo_k, hi_k = coarse[:-1], coarse[1:]
        clear = 0.5 * (gap[lo_k] + gap[hi_k] - lip * (t[hi_k] - t[lo_k])) - spacing > 0
        low = np.inf
        for i0, i1 in zip(lo_k[~clear], hi_k[~clear]):
            sample(np.arange(i0 + 1, i1))
            low = min(low, sampled_lower_bound(gap[i0:i1 + 1], duration / n, lip) - spacing)
        k = int(np.argmax(gap <= 0)) if np.any(gap <= 0) else int(np.argmin(gap))
        at = f"t = {t[k]:.3f} s, near ({where[k, 0] + 0.0:.3f}, {where[k, 1] + 0.0:.3f})"
        if gap[k] <= 0:     # the first sample where they meet
            raise ScenarioError(f"regions: regions {i} and {j} overlap at {at} (the members of "
                                f"F must stay disjoint at every time)")
        if low <= 0:
            raise ScenarioError(f"regions: regions {i} and {j} come within {gap[k]:.3g} m of "
                                f"each other at {at}: they may meet between the samples "
                                f"(every {duration / n:.3g} s, the members moving at up to "
                                f"{lip:.3g} m/s together); keep them farther apart")
