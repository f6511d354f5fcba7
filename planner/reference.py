"""The switching trajectory: consecutive blends between the path and points inside F.

One machinery serves every design: a :class:`Reference` is a list of :class:`Segment`, each
blending an anchor into another over its interval (paper eq. 25-26). An anchor is the path
``g(t)`` (:data:`PATH`) or the point at a given depth inside ``F`` along the inward normal at the
boundary point closest to ``g(t)`` (depth 0 is the paper's ``x_b``, the cushion depth its
``x_eps``). Position, velocity and acceleration are exact, from the single definition of
:mod:`planner.kinematics`.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from .geometry import Geometry
from .kinematics import blend_state, curve_state, radial_state, sigma

__all__ = ["PATH", "PHASES", "Segment", "Reference", "CURVE_DEGREE", "curve_table", "curve_sample",
           "START_ERROR", "anchor_state"]

PATH = None
"""Anchor marker: the desired path ``g(t)`` itself."""

PHASES = ("stable", "exit", "path", "return", "hold")
"""Phase labels: stable phase inside ``F``; the excursion's three partitions; a hold."""


@dataclass(frozen=True)
class Segment:
    """A blend from anchor ``start`` to anchor ``end`` over ``[t0, t1)``.

    ``start``/``end`` are depths inside ``F`` (m) or :data:`PATH`. Equal anchors hold.
    ``member`` is the region of ``F`` (an index into its members) whose boundary the depth
    anchors refer to.
    ``slope0``/``slope1`` are the blend's end slopes (:func:`planner.kinematics.sigma`; zero
    for the paper's smootherstep, which starts and ends at rest relative to its anchors).

    ``curve``, when given, makes the segment a trajectory in the plane instead of a blend: the
    polynomial ``sum_k c_k (t - t0)^k`` with coefficients ``curve = ((c0x, c0y), (c1x, c1y),
    ...)`` (:func:`planner.kinematics.curve_state`); ``start``/``end`` then only record the
    depths of its end points inside region ``member`` (``None``: on the path).

    Examples
    --------
    >>> seg = Segment(0.0, 1.0, 0.5, 0.2, "exit", curve=((0.5, 0.0), (0.3, 0.0)))
    >>> seg.is_curve, seg.duration
    (True, 1.0)
    """

    t0: float
    t1: float
    start: float | None
    end: float | None
    phase: str
    slope0: float = 0.0
    slope1: float = 0.0
    member: int = 0
    curve: tuple | None = None

    def __post_init__(self):
        if not (self.t1 > self.t0):
            raise ValueError(f"segment duration must be positive (t0={self.t0}, t1={self.t1})")
        if self.phase not in PHASES:
            raise ValueError(f"phase = {self.phase!r}: allowed: {', '.join(PHASES)}")

    @property
    def duration(self) -> float:
        return self.t1 - self.t0

    @property
    def is_curve(self) -> bool:
        """A trajectory in the plane (``curve``), not a blend of anchors."""
        return self.curve is not None


CURVE_DEGREE = 5
"""Highest degree of a curve segment's polynomial (the tables hold this many + 1 terms)."""


def curve_table(segments) -> tuple:
    """Curve flags ``(S,)`` and coefficients ``(S, CURVE_DEGREE + 1, 2)`` (zeros for blends)
    of segments, as the samplers of the reference (here, the metrics, the closed loop) take
    them."""
    flags = np.array([s.curve is not None for s in segments], bool)
    coef = np.zeros((len(segments), CURVE_DEGREE + 1, 2))
    for k, s in enumerate(segments):
        if s.curve is not None:
            c = np.asarray(s.curve, float)
            if c.ndim != 2 or c.shape[1] != 2 or c.shape[0] > CURVE_DEGREE + 1:
                raise ValueError(f"segment at t0 = {s.t0}: curve must be at most "
                                 f"{CURVE_DEGREE + 1} (x, y) coefficients")
            coef[k, :c.shape[0]] = c
    return flags, coef


def curve_sample(coef, tau, T):
    """Position, velocity, acceleration ``(N, 2)`` of curve rows ``coef`` ``(N, K, 2)`` at
    ``tau`` ``(N,)`` after their starts; held at rest at their ends outside ``[0, T]``."""
    inside = (tau >= 0.0) & (tau <= T)
    tc = np.clip(tau, 0.0, T)[:, None]
    pos, vel, acc = curve_state([coef[:, k] for k in range(coef.shape[1])], tc)
    return pos, vel * inside[:, None], acc * inside[:, None]


@dataclass
class Reference:
    """A switching trajectory ``xbar_d(t)``: consecutive segments over one geometry.

    Examples
    --------
    >>> from planner.problem import as_problem
    >>> geo = as_problem("paper-simulation").geometry
    >>> ref = Reference(geo, [Segment(0.0, 1.0, 0.9, 0.0, "stable")])
    >>> x, xd, xdd, ph = ref.sample([0.0, 1.0])
    >>> np.round(x[:, :2], 6).tolist()
    [[0.1, 0.0], [0.809017, 0.587785]]
    """

    geometry: Geometry
    segments: list[Segment] = field(default_factory=list)
    polar: bool = True
    """Sample a concentric geometry (a circle about a disk's centre) as a radius profile; off:
    by the boundary frame, as every other geometry (the same blend; they agree to rounding)."""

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

    def _table(self):
        """The segments as arrays: start, duration, anchors ``(w, d)`` of both ends, slopes,
        phase codes (rebuilt when segments were added)."""
        n = len(self.segments)
        cached = getattr(self, "_tab", None)
        if cached is not None and cached[0] == n:
            return cached[1]
        segs = self.segments
        col = lambda f: np.array([f(s) for s in segs], float)  # noqa: E731
        tab = {"t0": col(lambda s: s.t0), "T": col(lambda s: s.duration),
               "wA": col(lambda s: 1.0 if s.start is PATH else 0.0),
               "dA": col(lambda s: 0.0 if s.start is PATH or s.is_curve else s.start),
               "wB": col(lambda s: 1.0 if s.end is PATH else 0.0),
               "dB": col(lambda s: 0.0 if s.end is PATH or s.is_curve else s.end),
               "s0": col(lambda s: s.slope0), "s1": col(lambda s: s.slope1),
               "member": np.array([s.member for s in segs], int),
               "phase": np.array([PHASES.index(s.phase) for s in segs])}
        tab["curve"], tab["coef"] = curve_table(segs)
        self._tab = (n, tab)
        return tab

    def sample(self, t):
        """Full-state reference at times ``t``: ``(x, xdot, xddot, phase_index)``.

        Times past the last segment hold its end anchor, times before the first its start
        anchor (zero blend velocity).
        """
        t = np.atleast_1d(np.asarray(t, dtype=float))
        geo = self.geometry
        tab = self._table()
        idx = np.clip(np.searchsorted(tab["t0"], t, side="right") - 1, 0, len(self.segments) - 1)
        t0, T = tab["t0"][idx], tab["T"][idx]
        r = np.clip((t - t0) / T, 0.0, 1.0)
        s0, s1 = tab["s0"][idx], tab["s1"][idx]
        if not (np.any(s0) or np.any(s1)):
            s0 = s1 = 0.0      # the paper's blends: no Hermite terms to add (they add zeros)
        s, ds, dds = sigma(r, s0, s1)
        past, before = t > t0 + T, t < t0
        s = np.where(past, 1.0, np.where(before, 0.0, s))
        ds = np.where(past | before, 0.0, ds)
        dds = np.where(past | before, 0.0, dds)
        if self.polar and geo.concentric:
            # a circle about a disk's centre: every anchor on the ray of g(t), the same blend
            # as a radius profile (docs/DESIGN.md, section 5), without the frame's arithmetic
            R, Rp = geo.region.radius, geo.path.radius
            ra = R - tab["dA"][idx] + tab["wA"][idx] * (Rp - R)
            dr = R - tab["dB"][idx] + tab["wB"][idx] * (Rp - R) - ra
            pos, vel, acc = radial_state(geo.region.center, ra + s * dr, ds * dr / T,
                                         dds * dr / (T * T), geo.path.angle(t), geo.path.rate)
        else:
            g = geo.path_state(t)
            frame = geo.frames(t, tab["member"][idx], g).as_tuple()
            c = lambda a: a[:, None]  # noqa: E731
            pos, vel, acc = blend_state((c(s), c(ds), c(dds)), c(T), frame, g,
                                        (c(tab["wA"][idx]), c(tab["dA"][idx])),
                                        (c(tab["wB"][idx]), c(tab["dB"][idx])))
        curved = tab["curve"][idx]
        if np.any(curved):
            k = np.flatnonzero(curved)
            pos[k], vel[k], acc[k] = curve_sample(tab["coef"][idx[k]], t[k] - t0[k], T[k])
        n, (i, j) = geo.dim, geo.position
        x = np.zeros((t.size, n))
        xd = np.zeros((t.size, n))
        xdd = np.zeros((t.size, n))
        x[:, [i, j]], xd[:, [i, j]], xdd[:, [i, j]] = pos, vel, acc
        other = [k for k in range(n) if k not in (i, j)]
        if other:
            o, od, odd = geo.others_at(t)
            x[:, other], xd[:, other], xdd[:, other] = o, od, odd
        return x, xd, xdd, tab["phase"][idx]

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


START_ERROR = 0.1
"""The estimate error (m, each position component) of the default start: a file that writes
its own region or path and sets neither ``system.x0`` nor ``xhat0`` starts with ``x0`` at the
reference's start and ``xhat0 = x0 + START_ERROR`` on each position component
(``||e1(0)|| = ||e2(0)|| = START_ERROR sqrt 2``)."""


def anchor_state(geometry: Geometry, depth: float, member: int, t0: float = 0.0) -> np.ndarray:
    """The full state of the anchor ``depth`` inside member ``member`` of ``F`` at ``t0``
    (a hold there): the start of an initial plan's reference for ``depth = design.cushion``."""
    probe = Reference(geometry, [Segment(t0, t0 + 1.0, depth, depth, "hold", member=member)])
    return probe.sample([t0])[0][0]
