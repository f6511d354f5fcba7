"""The NLP's safety net online: at a switch with no certified NLP plan, a certified fallback."""

from __future__ import annotations

import math
import warnings
from dataclasses import dataclass, replace

import numpy as np

from ..certificate import certify
from ..policy import PhaseRecord, PlanningError, PlanningWarning
from ..reference import Reference, Segment
from ..smootherstep import excursion_segments

__all__ = ["Fallback", "FallbackWarning", "RUNGS", "RETRY_DOUBLINGS", "recover", "brake_segment",
           "retry_time"]

RUNGS = ("rest", "paper", "hold")
"""The fallbacks, in the order they are tried: the rest of the last certified plan; the paper
design's phase; a hold deep inside ``F``."""

_FLOWN = {"rest": "the rest of the plan certified at the previous switch",
          "paper": "the paper design's phase",
          "hold": "a hold inside F"}


class FallbackWarning(PlanningWarning):
    """A switch of an NLP policy flew a fallback (``on_failure="fallback"``): the message names
    the switch, the NLP's error and what was flown instead."""


@dataclass(frozen=True)
class Fallback:
    """One switch flown by the safety net (:func:`recover`).

    Attributes
    ----------
    t : float
        The switch (s).
    kind : {"stable", "excursion"}
        The phase the NLP was to plan there.
    rung : {"rest", "paper", "hold"}
        What was flown instead (:data:`RUNGS`), certified from the measured errors (the rest
        of the last plan: from the bounds its certificate left at the switch).
    until : float
        The end of what was flown: the next switch, where the NLP plans again (s).
    reason : str
        The NLP's error at the switch.
    """

    t: float
    kind: str
    rung: str
    until: float
    reason: str


RETRY_DOUBLINGS = 5
"""A hold that follows holds, with no NLP plan between them, lasts twice as long as the one
before, up to ``2 ** RETRY_DOUBLINGS`` times the first: a solver that keeps failing is not
asked again at every step."""


def retry_time(policy, t: float | None = None) -> float:
    """How long a hold lasts before the NLP is tried again: the checkpoint step
    (``options.remeasure``), else the scenario's ``design.alpha`` (at least 50 ms); doubled for
    each hold before it in an unbroken chain ending at ``t`` (:data:`RETRY_DOUBLINGS` at
    most)."""
    step = policy.options.remeasure
    base = float(step) if step is not None else max(policy.problem.design.alpha, 0.05)
    n = 0
    for fb in reversed(policy.fallbacks):
        if t is None or not isinstance(fb, Fallback) or fb.rung != "hold" or \
                abs(fb.until - t) > 1e-9:
            break
        n, t = n + 1, fb.t
    return base * 2.0 ** min(n, RETRY_DOUBLINGS)


def brake_segment(t0: float, p0, v0, a0, T: float, member: int, depth=None) -> Segment:
    """The quintic in the plane from ``(p0, v0, a0)`` at ``t0`` to rest at
    ``p0 + v0 T / 2 + a0 T^2 / 12`` at ``t0 + T`` (the point where the velocity's and the
    acceleration's carry stop it with no jerk to spare: both ends of the curve continuous in
    position, velocity and acceleration).

    Examples
    --------
    >>> from planner.kinematics import curve_state
    >>> seg = brake_segment(0.0, (0.0, 0.0), (1.0, 0.0), (0.0, 0.0), 0.5, 0)
    >>> [tuple(round(float(x), 9) for x in v) for v in curve_state(
    ...     [np.asarray(c) for c in seg.curve], 0.5)]
    [(0.25, 0.0), (0.0, 0.0), (0.0, 0.0)]
    """
    p0, v0, a0 = (np.asarray(x, float) for x in (p0, v0, a0))
    p1 = p0 + v0 * T / 2 + a0 * T * T / 12
    # p(T) = p1, p'(T) = 0, p''(T) = 0 for c3, c4, c5 (c0, c1, c2 from the start)
    M = np.array([[T ** 3, T ** 4, T ** 5], [3 * T ** 2, 4 * T ** 3, 5 * T ** 4],
                  [6 * T, 12 * T ** 2, 20 * T ** 3]])
    rhs = np.stack([p1 - p0 - v0 * T - a0 * T * T / 2, -v0 - a0 * T, -a0])
    c345 = np.linalg.solve(M, rhs)
    coeffs = (p0, v0, a0 / 2, *c345)
    return Segment(t0, t0 + T, depth, depth, "hold", member=member,
                   curve=tuple(tuple(map(float, c)) for c in coeffs))


def _limits(policy):
    return type(policy.problem.limits)(policy.vmax, policy.amax)


def _certify(policy, segs, e1, e2, relaxed):
    return certify(Reference(policy.geometry, list(segs)), policy.problem, e1, e2,
                   limits=_limits(policy), first_stable_relaxed=relaxed)


def _continuous(policy, segs, tol=1e-6) -> bool:
    """The segments start where the reference ends, in position and velocity."""
    ref = policy.reference
    if not ref.segments:
        return True
    t = segs[0].t0
    x0, v0 = (a[0] for a in ref.sample([t])[:2])
    x1, v1 = (a[0] for a in Reference(policy.geometry, list(segs)).sample([t])[:2])
    pos = list(policy.geometry.position)
    return bool(np.all(np.abs(x0[pos] - x1[pos]) <= tol) and
                np.all(np.abs(v0[pos] - v1[pos]) <= tol * 100))


def _end_state(policy, segs):
    """Position, velocity, acceleration of the reference's position at its end."""
    x, v, a = (arr[0] for arr in Reference(policy.geometry, list(segs)).sample(
        [segs[-1].t1 - 1e-12])[:3])
    pos = list(policy.geometry.position)
    return x[pos], v[pos], a[pos]


def _plane(policy) -> bool:
    return hasattr(policy, "state")


def _saved(policy):
    return {k: getattr(policy, k) for k in ("state", "depth", "member", "radial_speed", "remaining")
            if hasattr(policy, k)}


def _restore(policy, saved):
    for k, v in saved.items():
        setattr(policy, k, v)


# -- the rungs ---------------------------------------------------------------------------------
def _rest(policy, kind, t, e1, e2):
    """The next phase of the last certified horizon, certified from the bounds its
    certificate left at the switch (the measured errors lie within them)."""
    rest = getattr(policy, "remaining", None)
    if not rest or not policy.certificates or rest[0][0] != kind \
            or abs(rest[0][1][0].t0 - t) > 1e-6:
        return None
    segs = list(rest[0][1])
    later = segs + [s for _, chunk in rest[1:] for s in chunk]
    last = policy.certificates[-1]
    if later[-1].t1 > last.t[-1] + 1e-9:       # not covered by the last certificate
        if abs(segs[0].t0 - last.t[-1]) > 1e-6:
            return None
        cert = certify(Reference(policy.geometry, later), policy.problem, float(last.E1[-1]),
                       float(last.E2[-1]), t1=segs[-1].t1, limits=_limits(policy),
                       first_stable_relaxed=False)
        if not cert.passed:
            return None
        policy.certificates.append(cert)
    segs = policy.take_remaining(kind)
    if kind == "stable":
        rec = PhaseRecord("stable", t, segs[-1].t1 - t, e1, e2,
                          float(policy.cbm.min_dwell(e1, e2)), exit_depth=policy.depth)
    else:
        rec = PhaseRecord.flown_excursion(t, segs, e1, e2, policy.cbm.max_dwell(e1, e2),
                                          policy.depth)
    return segs, rec


def _paper(policy, kind, t, e1, e2, relaxed):
    """The paper design's phase from the reference's end, when it starts there (in position
    and velocity) and passes the certificate."""
    if hasattr(policy, "paper_phase"):          # the radial families: their own, with slopes
        return policy.paper_phase(kind, t, e1, e2)
    pb, bm, d = policy.problem, policy.cbm, policy.problem.design
    if pb.geometry.moving:      # the plane policy's state at rest in the region's frame
        return None
    if kind == "stable":
        for factor in (1.0, 1.5, 2.0, 3.0):
            Ta = max(d.alpha, float(bm.min_dwell(e1, e2))) * factor
            if not math.isfinite(Ta):
                return None
            segs = [Segment(t, t + Ta, policy.depth, d.exit_depth, "stable",
                            member=policy.member)]
            if not _continuous(policy, segs):
                return None
            cert = _certify(policy, segs, e1, e2, relaxed)
            if cert.passed:
                policy.certificates.append(cert)
                policy.depth = d.exit_depth
                _plane_arrive(policy, segs)
                return segs, PhaseRecord("stable", t, Ta, e1, e2, float(bm.min_dwell(e1, e2)),
                                         exit_depth=d.exit_depth)
        return None
    Tx = float(bm.max_dwell(e1, e2))
    for factor in (0.9, 0.75, 0.6):
        T = Tx * factor
        if not T > 0.05:
            return None
        back = int(policy.geometry.nearest(t + T))
        segs = excursion_segments(t, tuple(p * T for p in d.partition), policy.depth,
                                  d.cushion, members=(policy.member, back))
        if not _continuous(policy, segs):
            return None
        e1x, e2x = (float(v) for v in bm.grow(e1, e2, T))
        tail = max(d.alpha, float(bm.min_dwell(e1x, e2x))) + 0.1
        check = segs + [Segment(t + T, t + T + tail, d.cushion, d.cushion, "hold",
                                member=back)]
        cert = _certify(policy, check, e1, e2, False)
        if cert.passed:
            policy.certificates.append(cert)
            policy.depth, policy.member = d.cushion, back
            _plane_arrive(policy, segs)
            return segs, PhaseRecord("excursion", t, T, e1, e2, Tx, weights=d.partition,
                                     cushion=d.cushion)
    return None


def _plane_arrive(policy, segs):
    """The plane policy's state at the end of a phase of the paper's design (at rest)."""
    if _plane(policy):
        from .plane import PlaneStart

        p, _, _ = _end_state(policy, segs)
        policy.state = PlaneStart.rest(tuple(map(float, p)))


def _hold(policy, kind, t, e1, e2, relaxed):
    """The reference held at rest inside ``F`` for :func:`retry_time`: where it is, or (when
    the state is not certainly inside there) at the region's deepest point; a reference that
    is moving brakes first."""
    h = retry_time(policy, t)
    if _plane(policy):
        return _hold_plane(policy, t, e1, e2, h, relaxed)
    if abs(policy.radial_speed) > 1e-9:
        return None
    R = policy.problem.max_depth
    for depth in dict.fromkeys((policy.depth, R)):
        pre = []
        if depth != policy.depth:
            pre.append(Segment(t, t + 1.0, policy.depth, depth, "stable",
                               member=policy.member))
        a = pre[-1].t1 if pre else t
        segs = _held(policy, pre, lambda b, L: [Segment(a, b + L, depth, depth, "stable",
                                                        member=policy.member)],
                     a, h, e1, e2, relaxed)
        if segs is not None:
            policy.depth, policy.radial_speed = depth, 0.0
            return segs
    return None


HOLD_SPANS = (1.0, 2.0, 4.0, 8.0, 16.0, 32.0)
"""Lengths (s) of the hold that certifies a fallback hold: the hold flown up to the next switch
is the start of a stable phase that passes the certificate (its ``V_T`` reached)."""


def _held(policy, pre, hold, b, h, e1, e2, relaxed):
    """``pre`` and the hold from ``b`` to ``b + h`` (``hold(b, L)``: the segments of a hold
    from ``b`` over ``L`` seconds), when ``pre`` and a hold of the first length of
    :data:`HOLD_SPANS` (at least ``h``) that passes the certificate do: the hold flown is
    the start of a certified stable phase."""
    for L in sorted({h, *HOLD_SPANS}):
        if L < h:
            continue
        cert = _certify(policy, pre + hold(b, L), e1, e2, relaxed)
        if cert.passed:
            policy.certificates.append(cert)
            return pre + hold(b, h)
    return None


def _hold_plane(policy, t, e1, e2, h, relaxed):
    from .plane import PlaneStart
    from .plane_plans import rest_segments

    pb = policy.problem
    st = policy.state
    starts = [[]]
    if not (st.at_rest or st.rides):
        if pb.geometry.moving:
            return None
        amax = policy.amax or 10.0
        speed = float(np.hypot(*st.v))
        starts = [[brake_segment(t, st.p, st.v, st.a, max(0.1, f * speed / amax),
                                 policy.member)] for f in (2.0, 3.0, 5.0, 8.0)]
    saved = _saved(policy)
    for pre in starts:
        _restore(policy, saved)
        a = pre[-1].t1 if pre else t
        if pre:
            p, _, _ = _end_state(policy, pre)
            policy.state = PlaneStart.rest(tuple(map(float, p)))
        E1, E2 = (float(v) for v in policy.cbm.grow(e1, e2, a - t)) if pre else (e1, e2)
        try:
            settle, T = policy.settle(a, E1, E2)     # where the state is certainly inside
        except PlanningError:
            continue
        segs = pre + settle
        b = a + T
        p, _, _ = _end_state(policy, segs) if segs else (np.asarray(policy.state.p), 0, 0)
        depth = -float(pb.geometry.signed_distance(np.asarray(p, float), b,
                                                   member=policy.member))
        if segs and not _continuous(policy, segs):
            continue
        p = tuple(map(float, p))
        segs = _held(policy, segs, lambda b, L: rest_segments(pb.geometry, b, b + L, p,
                                                              policy.member, depth, "stable"),
                     b, h, e1, e2, relaxed)
        if segs is not None:
            policy.arrive(segs)
            return segs
    _restore(policy, saved)
    return None


# -- the chain ---------------------------------------------------------------------------------
def recover(policy, kind: str, t: float, e1: float, e2: float, error: PlanningError):
    """The first fallback of :data:`RUNGS` that passes the certificate, at a switch where the
    NLP found no certified plan; ``None`` when none does.

    Returns ``(segments, record, next_kind, merge)``: the segments to fly, the schedule's
    record, the phase of the next switch and whether the record continues the last one (a
    hold in place of an excursion extends the stable phase before it; a hold in place of a
    stable phase is followed by a checkpoint, where the NLP plans the rest of it). Each
    fallback is appended to ``policy.fallbacks`` (:class:`Fallback`) and said in a
    :class:`FallbackWarning`. Only with ``policy.options.on_failure = "fallback"``; else
    ``None``.
    """
    if policy.options.on_failure != "fallback":
        return None
    if error.proven and (kind == "stable" or not policy.schedule):
        # a bound proves no excursion certifiable from the exit state (or from the start):
        # the scenario is infeasible, not the solver short of iterations
        return None
    relaxed = not any(r.kind == "excursion" for r in policy.schedule)
    saved = _saved(policy)
    out = None
    for rung in RUNGS:
        _restore(policy, saved)
        if rung == "rest":
            got = _rest(policy, kind, t, e1, e2)
            if got is not None:
                segs, rec = got
                out = (segs, rec, "excursion" if kind == "stable" else "stable", False)
        elif rung == "paper":
            got = _paper(policy, kind, t, e1, e2, relaxed)
            if got is not None:
                segs, rec = got
                out = (segs, rec, "excursion" if kind == "stable" else "stable", False)
        else:
            segs = _hold(policy, kind, t, e1, e2, relaxed)
            if segs is not None:
                rec = PhaseRecord("stable", t, segs[-1].t1 - t, e1, e2,
                                  float(policy.cbm.min_dwell(e1, e2)), exit_depth=policy.depth)
                # in place of an excursion: the stable phase before it goes on
                merge = kind == "excursion" and bool(policy.schedule) and \
                    policy.schedule[-1].kind == "stable"
                out = (segs, rec, "excursion" if kind == "excursion" else "check", merge)
        if out is not None:
            break
    if out is None:
        _restore(policy, saved)
        return None
    segs, rec, next_kind, merge = out
    if rung != "rest":
        policy.remaining = []           # the last horizon's times no longer fit
    reason = " ".join(str(error).split())
    fb = Fallback(t, kind, rung, float(segs[-1].t1), reason)
    policy.fallbacks.append(fb)
    warnings.warn(f"t = {t:.3f} s: no certified NLP {kind} plan ({reason}); flying "
                  f"{_FLOWN[rung]}, certified, to {fb.until:.3f} s, where the NLP plans again",
                  FallbackWarning, stacklevel=4)
    return segs, replace(rec, solve_ms=0.0), next_kind, merge
