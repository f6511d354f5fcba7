"""The switching trajectory: smootherstep blends between the path and points inside F.

One machinery serves both designs: a :class:`Reference` is a list of :class:`Segment`, each
blending an anchor ``A(t)`` into an anchor ``B(t)`` with ``S(rho)`` (paper eq. 25-26). An
anchor is the path ``g(t)`` or the point at a given depth inside ``F`` closest to ``g(t)``
(depth 0 is the paper's ``x_b``, the cushion depth its ``x_eps``). Position, velocity and
acceleration are exact (product and chain rules on analytic parts), for numpy and CasADi.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import casadi as ca
import numpy as np

from .geometry import CirclePath, Disk, is_symbolic, path_from_spec, region_from_spec
from .scenario import Scenario

__all__ = ["PATH", "PHASES", "Segment", "Reference", "Geometry", "smootherstep", "blend",
           "blend_shape"]

PATH = None
"""Anchor marker: the desired path ``g(t)`` itself."""

PHASES = ("stable", "exit", "path", "return", "hold")
"""Phase labels: stable phase inside ``F``; the excursion's three partitions; a hold."""


def smootherstep(r):
    """``S(r) = 6 r^5 - 15 r^4 + 10 r^3`` and its first two derivatives.

    Examples
    --------
    >>> [float(v) for v in smootherstep(0.5)]
    [0.5, 1.875, 0.0]
    """
    r2 = r * r
    s = r2 * r * (10.0 + r * (-15.0 + 6.0 * r))
    ds = 30.0 * r2 * (1.0 - r) * (1.0 - r)
    dds = 60.0 * r * (1.0 - r) * (1.0 - 2.0 * r)
    return s, ds, dds


def blend_shape(r, s0=0.0, s1=0.0):
    """The blend weight ``sigma(r)`` and its derivatives: smootherstep plus quintic Hermite terms.

    ``sigma = S + s0 h0 + s1 h1`` with ``h0 = r - 6r^3 + 8r^4 - 3r^5`` and
    ``h1 = -4r^3 + 7r^4 - 3r^5``: ``sigma(0) = 0``, ``sigma(1) = 1``, ``sigma'(0) = s0``,
    ``sigma'(1) = s1``, ``sigma''(0) = sigma''(1) = 0``. With ``s0 = s1 = 0`` it is the paper's
    smootherstep.

    Examples
    --------
    >>> [round(float(v), 6) for v in blend_shape(1.0, 0.5, 2.0)]
    [1.0, 2.0, 0.0]
    """
    s, ds, dds = smootherstep(r)
    if isinstance(s0, (int, float)) and isinstance(s1, (int, float)) and s0 == 0 and s1 == 0:
        return s, ds, dds
    r2 = r * r
    r3 = r2 * r
    h0 = r - 6 * r3 + 8 * r3 * r - 3 * r3 * r2
    dh0 = 1 - 18 * r2 + 32 * r3 - 15 * r3 * r
    ddh0 = -36 * r + 96 * r2 - 60 * r3
    h1 = -4 * r3 + 7 * r3 * r - 3 * r3 * r2
    dh1 = -12 * r2 + 28 * r3 - 15 * r3 * r
    ddh1 = -24 * r + 84 * r2 - 60 * r3
    return s + s0 * h0 + s1 * h1, ds + s0 * dh0 + s1 * dh1, dds + s0 * ddh0 + s1 * ddh1


def blend(r, T, A, B, s0=0.0, s1=0.0):
    """``H(sigma(r), B, A) = sigma B + (1 - sigma) A`` with exact derivatives, ``r = (t - t0)/T``.

    ``A`` and ``B`` are ``(position, velocity, acceleration)`` triples; ``s0``, ``s1`` the end
    slopes of :func:`blend_shape` (zero: the paper's smootherstep blend).
    """
    s, ds, dds = blend_shape(r, s0, s1)
    (a, ad, add), (b, bd, bdd) = A, B
    diff, diffd = b - a, bd - ad
    pos = a + s * diff
    vel = ad + s * diffd + (ds / T) * diff
    acc = add + s * (bdd - add) + 2.0 * (ds / T) * diffd + (dds / (T * T)) * diff
    return pos, vel, acc


@dataclass(frozen=True)
class Geometry:
    """The region, the path and the layout of the state, as the reference needs them."""

    region: object
    path: object
    dim: int
    position: tuple[int, int]
    others: object  # "polar-angle" or tuple of constants

    @classmethod
    def from_scenario(cls, sc: Scenario) -> "Geometry":
        """The geometry of a scenario."""
        return cls(region_from_spec(sc.region), path_from_spec(sc.path), sc.system.dim,
                   sc.system.position, sc.path.others)

    def anchor(self, t, depth):
        """Position, velocity, acceleration of an anchor at time(s) ``t``."""
        g = self.path.position(t)
        if depth is PATH:
            return g
        return self.region.offset_point(*g, depth)

    @property
    def concentric(self) -> bool:
        """The path is a circle about the region's centre."""
        return (isinstance(self.path, CirclePath) and isinstance(self.region, Disk)
                and np.allclose(self.path.center, self.region.center, rtol=0, atol=1e-12))

    def radius(self, t, depth):
        """Distance of an anchor from the region's centre (all anchors lie on one ray)."""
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


@dataclass(frozen=True)
class Segment:
    """A blend from anchor ``start`` to anchor ``end`` over ``[t0, t1)``.

    ``start``/``end`` are depths inside ``F`` (m) or :data:`PATH`. Equal anchors hold.
    ``slope0``/``slope1`` are the blend's end slopes (:func:`blend_shape`; zero for the
    paper's smootherstep, which starts and ends at rest relative to its anchors).
    """

    t0: float
    t1: float
    start: float | None
    end: float | None
    phase: str
    slope0: float = 0.0
    slope1: float = 0.0

    def __post_init__(self):
        if not (self.t1 > self.t0):
            raise ValueError(f"segment duration must be positive (t0={self.t0}, t1={self.t1})")
        if self.phase not in PHASES:
            raise ValueError(f"phase = {self.phase!r}: allowed: {', '.join(PHASES)}")

    @property
    def duration(self) -> float:
        return self.t1 - self.t0


@dataclass
class Reference:
    """A switching trajectory ``xbar_d(t)``: consecutive segments over one geometry.

    Examples
    --------
    >>> from planner.scenario import BUILTIN_SCENARIOS
    >>> geo = Geometry.from_scenario(BUILTIN_SCENARIOS["paper-simulation"]())
    >>> ref = Reference(geo, [Segment(0.0, 1.0, 0.9, 0.0, "stable")])
    >>> x, xd, xdd, ph = ref.sample([0.0, 1.0])
    >>> np.round(x[:, :2], 6).tolist()
    [[0.1, 0.0], [0.809017, 0.587785]]
    """

    geometry: Geometry
    segments: list[Segment] = field(default_factory=list)

    @property
    def t_start(self) -> float:
        return self.segments[0].t0

    @property
    def t_end(self) -> float:
        return self.segments[-1].t1

    def extend(self, segments) -> None:
        """Append segments; each must start where the last one ended."""
        for seg in segments:
            if self.segments and abs(seg.t0 - self.segments[-1].t1) > 1e-9:
                raise ValueError(f"segment starts at {seg.t0}, the reference ends at "
                                 f"{self.segments[-1].t1}")
            self.segments.append(seg)

    def sample(self, t, *, general: bool = False):
        """Full-state reference at times ``t``: ``(x, xdot, xddot, phase_index)``.

        Times past the last segment hold its end anchor (zero blend velocity). When the path
        is concentric with the region, every anchor lies on the ray at the path's angle and
        the reference is a radius profile on it, evaluated in one vectorised pass (the same
        values as the general anchor algebra, which ``general=True`` forces).
        """
        t = np.atleast_1d(np.asarray(t, dtype=float))
        geo = self.geometry
        t0s = np.array([s.t0 for s in self.segments])
        idx = np.clip(np.searchsorted(t0s, t, side="right") - 1, 0, len(self.segments) - 1)
        if geo.concentric and not general:
            pos, vel, acc = self._polar(t, idx)
        else:
            pos, vel, acc = self._general(t, idx)
        n, (i, j) = geo.dim, geo.position
        x = np.zeros((t.size, n))
        xd = np.zeros((t.size, n))
        xdd = np.zeros((t.size, n))
        x[:, [i, j]], xd[:, [i, j]], xdd[:, [i, j]] = pos, vel, acc
        other = [k for k in range(n) if k not in (i, j)]
        if other:
            o, od, odd = geo.others_at(t)
            x[:, other], xd[:, other], xdd[:, other] = o, od, odd
        codes = np.array([PHASES.index(s.phase) for s in self.segments])
        phase = codes[idx]
        return x, xd, xdd, phase

    def _polar(self, t, idx):
        geo = self.geometry
        R, Rp, w = geo.region.radius, geo.path.radius, geo.path.rate
        segs = self.segments
        rad = lambda a: Rp if a is PATH else R - a  # noqa: E731
        rA = np.array([rad(s.start) for s in segs])[idx]
        rB = np.array([rad(s.end) for s in segs])[idx]
        T = np.array([s.duration for s in segs])[idx]
        t0 = np.array([s.t0 for s in segs])[idx]
        s0 = np.array([s.slope0 for s in segs])[idx]
        s1 = np.array([s.slope1 for s in segs])[idx]
        rho = np.clip((t - t0) / T, 0.0, 1.0)
        sg, dsg, ddsg = blend_shape(rho, s0, s1)
        past = t > t0 + T          # past the last segment: its end anchor
        before = t < t0            # before the first one: its start anchor
        sg = np.where(past, 1.0, np.where(before, 0.0, sg))
        dsg = np.where(past | before, 0.0, dsg)
        ddsg = np.where(past | before, 0.0, ddsg)
        dr = rB - rA
        r = rA + sg * dr
        rd = dsg / T * dr
        rdd = ddsg / (T * T) * dr
        phi = geo.path.angle(t)
        u = np.stack([np.cos(phi), np.sin(phi)], axis=-1)
        up = np.stack([-u[:, 1], u[:, 0]], axis=-1)
        c = np.asarray(geo.region.center, float)
        pos = c + r[:, None] * u
        vel = rd[:, None] * u + (r * w)[:, None] * up
        acc = (rdd - r * w * w)[:, None] * u + (2.0 * rd * w)[:, None] * up
        return pos, vel, acc

    def _general(self, t, idx):
        geo = self.geometry
        pos = np.zeros((t.size, 2))
        vel = np.zeros((t.size, 2))
        acc = np.zeros((t.size, 2))
        for k in np.unique(idx):
            seg = self.segments[k]
            m = idx == k
            tk = t[m]
            r = np.clip((tk - seg.t0) / seg.duration, 0.0, 1.0)[:, None]
            A = geo.anchor(tk, seg.start)
            if seg.start == seg.end:
                p, v, a = A
            else:
                B = geo.anchor(tk, seg.end)
                past = (tk > seg.t1)[:, None]
                before = (tk < seg.t0)[:, None]
                p, v, a = blend(r, seg.duration, A, B, seg.slope0, seg.slope1)
                # past the last segment its end anchor, before the first its start anchor
                p, v, a = (np.where(past, B[0], np.where(before, A[0], p)),
                           np.where(past, B[1], np.where(before, A[1], v)),
                           np.where(past, B[2], np.where(before, A[2], a)))
            pos[m], vel[m], acc[m] = p, v, a
        return pos, vel, acc

    def position(self, t):
        """Position part ``P xbar_d(t)``, shape ``(N, 2)``."""
        x = self.sample(t)[0]
        return x[:, list(self.geometry.position)]

    def on_path_time(self, t0: float | None = None, t1: float | None = None) -> float:
        """Time spent on the path segments within ``[t0, t1]``."""
        t0 = self.t_start if t0 is None else t0
        t1 = self.t_end if t1 is None else t1
        return sum(max(0.0, min(s.t1, t1) - max(s.t0, t0))
                   for s in self.segments if s.phase == "path")
