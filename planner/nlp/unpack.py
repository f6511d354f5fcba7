"""The program's solution as typed phases, and the reference segments they make."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ..kinematics import curve_state
from ..reference import Segment

__all__ = ["Piece", "PlannedStable", "PlannedExcursion", "unpack", "phases_to_segments",
           "plane_phases"]

_MIN_PIECE = 1e-9
"""Pieces shorter than this (s) are left out of the reference."""


@dataclass(frozen=True)
class Piece:
    """One blend of a planned phase: ``start -> end`` over ``duration`` with end slopes
    (``None`` anchors: the path); or, with ``curve``, a trajectory in the plane
    (:class:`planner.reference.Segment`), ``start``/``end`` the depths of its end points in
    region ``member``."""

    phase: str
    start: float | None
    end: float | None
    duration: float
    slope0: float = 0.0
    slope1: float = 0.0
    member: int = 0
    curve: tuple | None = None


@dataclass(frozen=True)
class PlannedStable:
    """A planned stable phase.

    Attributes
    ----------
    duration : float
        ``Ta`` (s).
    exit_depth : float
        ``eta``, the depth it ends at (m).
    exit_speed : float
        Radial speed at its end, outward (m/s; zero for the smootherstep blends).
    pieces : tuple of Piece
    """

    duration: float
    exit_depth: float
    exit_speed: float
    pieces: tuple

    kind = "stable"

    @property
    def end_depth(self) -> float:
        return self.exit_depth


@dataclass(frozen=True)
class PlannedExcursion:
    """A planned excursion.

    Attributes
    ----------
    T1, T2, T3 : float
        Exit, on-path and return durations (s): the partition weights are ``T_i / sum T``.
    cushion : float
        ``delta``, the depth it ends at (m).
    entry_speed : float
        Radial speed at its end, inward (m/s).
    pieces : tuple of Piece
    """

    T1: float
    T2: float
    T3: float
    cushion: float
    entry_speed: float
    pieces: tuple

    kind = "excursion"

    @property
    def duration(self) -> float:
        return self.T1 + self.T2 + self.T3

    @property
    def weights(self) -> tuple:
        T = self.duration
        return (self.T1 / T, self.T2 / T, self.T3 / T)

    @property
    def end_depth(self) -> float:
        return self.cushion


def unpack(layout, values) -> tuple:
    """Typed phases from the flat values of the program's solution function.

    ``layout``: per phase ``(kind, summary names, ((label, start is path, end is path), ...))``;
    ``values``: per phase its summary values, then per piece ``(duration, start, end, slope0,
    slope1)``.
    """
    out, k = [], 0
    for kind, names, pieces in layout:
        summary = dict(zip(names, (float(v) for v in values[k:k + len(names)])))
        k += len(names)
        ps = []
        for label, a_path, b_path in pieces:
            T, a, b, s0, s1 = (float(v) for v in values[k:k + 5])
            k += 5
            ps.append(Piece(label, None if a_path else a, None if b_path else b, max(T, 0.0),
                            s0, s1))
        if kind == "stable":
            out.append(PlannedStable(summary["Ta"], summary["eta"], summary["vexit"], tuple(ps)))
        else:
            out.append(PlannedExcursion(summary["T1"], summary["T2"], summary["T3"],
                                        summary["delta"], summary["ventry"], tuple(ps)))
    return tuple(out)


def phases_to_segments(t0: float, depth: float, phases, *, hold: float = 0.0) -> list:
    """Segments of planned phases from ``t0``, the reference at ``depth``; an optional hold at
    that depth first (``hold`` seconds)."""
    segs = []
    t = t0
    if hold > 0:
        segs.append(Segment(t, t + hold, depth, depth, "hold"))
        t += hold
    for ph in phases:
        for p in ph.pieces:
            if p.duration > _MIN_PIECE:
                segs.append(Segment(t, t + p.duration, p.start, p.end, p.phase, p.slope0,
                                    p.slope1, p.member, p.curve))
                t += p.duration
    return segs


def plane_phases(vals, layout, t0: float, geo, moving: bool, exit_pieces: int) -> tuple:
    """The planned phases of the ``"optimal"`` family's program from its solution's values
    ``vals`` (:meth:`planner.nlp.plane.PlaneProgram.unpack`): per phase of ``layout`` its
    summary and its pieces, each ``[T, 4 x 2 curve coefficients]``, a curve piece's end
    depths in region ``member`` found in one signed-distance call per member (the exit's
    last piece ends on the path, a return after the path starts there: no depth)."""
    phases, asks, k, t = [], [], 0, t0

    def ask(m, point, at):      # a depth to find: its index in asks
        asks.append((m, point, at))
        return len(asks) - 1

    for kind, n_sum, pieces in layout:
        summary = vals[k:k + n_sum]
        k += n_sum
        ps = []
        for label, m, on_path in pieces:
            T = max(float(vals[k]), 0.0)
            co = vals[k + 1:k + 9].reshape(4, 2)
            k += 9
            if on_path:
                ps.append(Piece("path", None, None, T, member=m))
                t += T
                continue
            if moving and label == "stable" and not np.any(co[1:]):
                # a hold at rest in the moving region: the riding point's quintics
                dq = float(-geo.members[m].region.signed_distance(co[0]))
                if T > 0:
                    ps += [Piece(label, dq, dq, h, member=m,
                                 curve=tuple(tuple(map(float, c)) for c in cc))
                           for _, h, cc in geo.members[m].ride(co[0], t, t + T)]
                t += T
                continue
            end, _, _ = curve_state([co[i] for i in range(4)], T)
            after_path = bool(ps) and isinstance(ps[-1], Piece) and ps[-1].phase == "path"
            a = None if label == "return" and after_path else ask(m, co[0], t)
            b = None if label == "exit" and len(ps) == exit_pieces - 1 else \
                ask(m, end, t + T)
            ps.append((label, a, b, T, m, tuple(tuple(map(float, c)) for c in co)))
            t += T
        phases.append((kind, summary, ps))
    depth = np.empty(len(asks))
    members = np.array([m for m, _, _ in asks], int)
    for m in np.unique(members):
        idx = np.flatnonzero(members == m)
        pts = np.array([np.asarray(asks[i][1], float) for i in idx]).reshape(-1, 2)
        ts = np.array([asks[i][2] for i in idx], float)
        depth[idx] = -np.asarray(geo.signed_distance(pts, ts, member=int(m)), float)
    out = []
    for kind, summary, ps in phases:
        ps = [q if isinstance(q, Piece) else
              Piece(q[0], None if q[1] is None else float(depth[q[1]]),
                    None if q[2] is None else float(depth[q[2]]), q[3], member=q[4],
                    curve=q[5]) for q in ps]
        last = ps[-1]
        co = np.asarray(last.curve)
        _, v_end, _ = curve_state([co[i] for i in range(co.shape[0])], last.duration)
        speed = float(np.hypot(*v_end))
        if kind == "stable":
            out.append(PlannedStable(float(summary[0]), last.end, speed, tuple(ps)))
        else:
            out.append(PlannedExcursion(*(float(v) for v in summary), last.end, speed,
                                        tuple(ps)))
    return tuple(out)


