"""The certificate (docs/DESIGN.md, section 4): worst-case error bounds along a reference.

It evaluates the reference itself on a fine grid and shares no code with the NLP's symbolic
constraints. The tight norm bounds are used whatever method planned the reference, since they
are the sharpest valid ones: a plan certified here is safe for every disturbance within
``dbar``.
"""

from __future__ import annotations

import math
from dataclasses import asdict, dataclass, field, replace
from enum import Enum, IntEnum

import numpy as np

from .bounds import BoundModel
from .geometry import normal_speed_range
from .problem import as_problem
from .reference import PHASES, Reference

__all__ = ["Certificate", "Condition", "Cause", "Failure", "Margins", "certify",
           "crossing_rates", "phase_intervals", "propagate_e2", "propagate_e2_loop",
           "LIMIT_RTOL"]

LIMIT_RTOL = 1e-6
"""A peak speed or acceleration above its limit by more than this (relative) breaks it
(condition 4; ``optimize``'s table uses the same rule for a closed loop's peaks)."""


class Condition(IntEnum):
    """The six conditions of a certified plan (docs/DESIGN.md, section 4).

    Examples
    --------
    >>> Condition(3).name
    'CUSHION'
    """

    V_M = 1
    """``Vbar <= V_M`` after the first stable phase."""
    STABLE_INSIDE = 2
    """Each stable phase certainly inside until ``Vbar <= V_T``."""
    CUSHION = 3
    """Each excursion ends certainly inside (the cushion constraint)."""
    LIMITS = 4
    """The reference's speed and acceleration limits."""
    OUTSIDE_ON_PATH = 5
    """On the path the state is certainly outside ``F``."""
    SINGLE_CROSSING = 6
    """Where the state may be on the boundary, it crosses it once: outward in an exit, inward
    otherwise."""


class Cause(str, Enum):
    """How a condition failed."""

    V_M_EXCEEDED = "V_M exceeded"
    NEVER_INSIDE = "never certainly inside"
    V_T_NOT_REACHED = "V_T not reached"
    MAY_LEAVE = "may leave F before V_T"
    CUSHION_SHORT = "ends not certainly inside"
    SPEED = "speed"
    ACCEL = "accel"
    MAY_TOUCH = "may touch F on the path"
    MAY_REENTER = "may re-enter F in an exit"
    MAY_REEXIT = "may leave F again after entering"


@dataclass(frozen=True)
class Failure:
    """One failed condition, at the first time it fails.

    Attributes
    ----------
    condition : Condition
    cause : Cause
    t : float
        The time it fails (s); for a whole phase, its start; ``inf`` for the limits.
    message : str
        One line with its numbers.
    hint : str
        What to change, when the failure is the start's (the initial errors, the start the
        plan expects and the keys to set); ``str()`` appends it to the message.
    """

    condition: Condition
    cause: Cause
    t: float
    message: str
    hint: str = ""

    def __str__(self) -> str:
        return f"{self.message}; {self.hint}" if self.hint else self.message


@dataclass(frozen=True)
class Margins:
    """The certificate's margins, all ``>= 0`` when it passes; ``inf`` where the plan has no
    such phase or no such limit. Each is in its condition's units, read up to
    :attr:`Certificate.margins_until`: a failed condition's margin is its value in the phase
    where it first fails, not where the bounds have diverged afterwards.

    Attributes
    ----------
    V_M : float
        ``V_M - max Vbar`` after the first stable phase.
    inside : float
        Smallest depth of the state's reach while a stable phase must stay inside (m); for a
        stable phase never certainly inside, its largest (negative) depth; ``-inf`` when
        ``Vbar`` does not fall to ``V_T`` in a stable phase.
    cushion : float
        Smallest depth of the reach at the end of an excursion (m).
    outside : float
        Smallest distance to ``F`` of the reach while on the path (m).
    crossing : float
        Smallest speed (m/s) at which a state on the boundary crosses it the planned way
        (condition 6).
    speed, accel : float
        Limit minus peak.
    """

    V_M: float = math.inf
    inside: float = math.inf
    cushion: float = math.inf
    outside: float = math.inf
    crossing: float = math.inf
    speed: float = math.inf
    accel: float = math.inf

    def as_dict(self) -> dict:
        """JSON-ready: ``None`` where there is no such margin."""
        return {k: None if v == math.inf else float(v) for k, v in asdict(self).items()}


@dataclass(frozen=True)
class Certificate:
    """Outcome of :func:`certify`.

    Attributes
    ----------
    passed : bool
        All six conditions hold.
    margins : Margins
    failures : tuple of Failure
        The first failures, in time order (the cause before its consequences).
    more_failures : int
        Failures after those listed.
    margins_until : float
        The margins are read up to this time (s): the reference's end when it passes, else
        the end of the phase in which a condition first fails (past it the bounds describe a
        state the certificate no longer holds, and diverge).
    t, E1, E2, Vbar, certain : numpy arrays
        The grid and the propagated bounds (``certain``: the state is certainly inside).
    peak_speed, peak_accel : float
        Of the reference's position components.

    Examples
    --------
    >>> from planner import plan
    >>> cert = plan("paper-simulation", design="nlp", cycles=2, vmax=5.5, amax=38.0).certificate
    >>> cert.passed, cert.failures, cert.margins.V_M > 0
    (True, (), True)
    """

    passed: bool
    margins: Margins
    failures: tuple
    t: np.ndarray = field(repr=False)
    E1: np.ndarray = field(repr=False)
    E2: np.ndarray = field(repr=False)
    Vbar: np.ndarray = field(repr=False)
    certain: np.ndarray = field(repr=False)
    peak_speed: float = 0.0
    peak_accel: float = 0.0
    more_failures: int = 0
    margins_until: float = math.inf

    def failed(self, *, condition: Condition | None = None, cause: Cause | None = None) -> bool:
        """Whether a listed failure has this condition (and cause)."""
        return any((condition is None or f.condition == condition)
                   and (cause is None or f.cause == cause) for f in self.failures)

    def summary(self) -> dict:
        """JSON-ready summary: passed, margins, failures, peaks."""
        lines = [str(f) for f in self.failures]     # with the hint of a start
        if self.more_failures:
            lines.append(f"... and {self.more_failures} more failures after these")
        return {"passed": bool(self.passed), "margins": self.margins.as_dict(),
                "margins_until_s": float(self.margins_until),
                "failures": lines, "peak_speed": float(self.peak_speed),
                "peak_accel": float(self.peak_accel)}


def _status(sd, E1, E2, k):
    """Certainly inside over step ``k`` (both ends), with ``E2`` at the step's start."""
    return (sd[k] + E1[k] + E2 <= 0.0) & (sd[k + 1] + E1[k + 1] + E2 <= 0.0)


def propagate_e2_loop(bm: BoundModel, grid, sd, E1, E2_0):
    """Step-by-step propagation of the ``||e2||`` bound (reference implementation)."""
    E2 = np.empty_like(grid)
    certain = np.zeros(grid.size, dtype=bool)
    E2[0] = E2_0
    h = np.diff(grid)
    for k in range(grid.size - 1):
        ok = bool(_status(sd, E1, E2[k], k))
        certain[k] = ok
        E2[k + 1] = bm.tight_e2_in(E2[k], h[k]) if ok else bm.tight_e2_out(E2[k], h[k])
    certain[-1] = sd[-1] + E1[-1] + E2[-1] <= 0.0
    return E2, certain


def propagate_e2(bm: BoundModel, grid, sd, E1, E2_0, max_runs: int = 200):
    """Propagate the ``||e2||`` bound along the grid: the inside law while certainly inside.

    The same result as :func:`propagate_e2_loop`, run by run: while the status holds, ``E2``
    follows one closed-form law from the run's start (the laws compose exactly), so each run
    is one vectorised pass. Falls back to the loop when the status flips too often (more
    than ``max_runs`` runs, of fewer than 64 steps on average).
    """
    n = grid.size
    E2 = np.empty(n)
    certain = np.zeros(n, dtype=bool)
    E2[0] = E2_0
    k, runs = 0, 0
    while k < n - 1:
        runs += 1
        if runs > max_runs and runs * 64 > n:      # many short runs: the status chatters
            return propagate_e2_loop(bm, grid, sd, E1, E2_0)
        c = bool(_status(sd, E1, E2[k], k))
        law = bm.tight_e2_in if c else bm.tight_e2_out
        # the run's end: the first step with another status, looked for in windows that
        # double (a long plan has many runs: the work stays linear in its length)
        width = 256
        while True:
            stop = min(n, k + width + 1)
            e2 = law(E2[k], grid[k:stop] - grid[k])          # E2 at j = k..stop-1
            st = _status(sd[k:stop], E1[k:stop], e2[:-1], np.arange(stop - 1 - k))
            flips = np.flatnonzero(st != c)
            if flips.size or stop == n:
                break
            width *= 2
        end = k + (flips[0] if flips.size else stop - 1 - k)
        E2[k + 1:end + 1] = e2[1:end - k + 1]
        certain[k:end] = c
        k = end
    certain[-1] = sd[-1] + E1[-1] + E2[-1] <= 0.0
    return E2, certain


def crossing_rates(bm: BoundModel, region, pos, vel, sd, E1, E2, phase, t=None):
    """The speed at which a state that may be on the boundary crosses it the planned way, at
    each sample where it may be there (``|sd| <= E1 + E2``, off the path); ``nan`` elsewhere.
    For a moving region (times ``t``), ``nu . xbar'`` is relative to the boundary's own normal
    velocity (:func:`planner.geometry.normal_speed_range`).

    On the boundary at a point ``b`` with outward normal ``nu``, the state moves across at
    ``nu . x'`` with ``x' = xbar' + (f(x) - f(xhat)) - k1 e1 + d`` outside ``F`` and, inside,
    ``- v_r`` besides (docs/DESIGN.md, section 2). With ``b`` within the reach of the
    reference, the support inequality ``nu . (y - b) <= sd(y)`` and the bounds:

    - in an exit (predictor), outward at least
      ``min_b nu . xbar' - c E2 - k1 E1 - dbar``;
    - elsewhere (observer), inward at least
      ``-(max_b nu . xbar' + c E2 + k2' sd(xbar) + k E1 + dbar (1 + s sqrt 2))``, with
      ``k2' = k2`` and ``s = 1`` for the sliding-mode observer (``k2 + dbar^2/eps`` and
      ``s = 0`` for the high-gain one), ``k = k2' - k1`` when ``k2' >= k1``, else ``k1 + k2'``.

    A positive rate everywhere means one crossing per transition. Returns the least rate over
    the samples and its index, or ``None`` when the state is never possibly on the boundary.
    """
    band = (np.abs(sd) <= E1 + E2) & (phase != PHASES.index("path"))
    if not np.any(band):
        return None
    idx = np.flatnonzero(band)
    lo, hi = normal_speed_range(region, pos[idx], vel[idx], (E1 + E2)[idx],
                                None if t is None else np.asarray(t)[idx])
    e1, e2 = E1[idx], E2[idx]
    out = phase[idx] == PHASES.index("exit")
    if bm.observer == "high-gain":
        k2, sign = bm.k2 + bm.dbar ** 2 / bm.eps, 0.0
    else:
        k2, sign = bm.k2, math.sqrt(2.0)
    kE1 = k2 - bm.k1 if k2 >= bm.k1 else bm.k1 + k2
    outward = lo - bm.c * e2 - bm.k1 * e1 - bm.dbar
    inward = -(hi + bm.c * e2 + k2 * sd[idx] + kE1 * e1 + bm.dbar * (1.0 + sign))
    rate = np.where(out, outward, inward)
    k = int(np.argmin(rate))
    return float(rate[k]), int(idx[k])


def _at_the_start(failure: Failure, pb, E1_0: float, E2_0: float) -> Failure:
    """A failure of the first stable phase from the initial errors, with those errors, the
    start the plan expects and the keys to set."""
    if failure.condition != Condition.STABLE_INSIDE or failure.t > 1e-12:
        return failure
    return replace(failure, hint=f"from {pb.describe_errors(E1_0, E2_0, 'initial')}; "
                                 f"{pb.start_advice()}")


def phase_intervals(reference: Reference):
    """Consecutive ``("stable"|"excursion", t0, t1)`` intervals of a reference."""
    out = []
    for seg in reference.segments:
        kind = "stable" if seg.phase in ("stable", "hold") else "excursion"
        if out and out[-1][0] == kind:
            out[-1] = (kind, out[-1][1], seg.t1)
        else:
            out.append((kind, seg.t0, seg.t1))
    return out


def _conditions(reference, pb, grid, ph, pos, vel, sd, E1, E2, Vbar, certain, t0, t1,
                first_stable_relaxed):
    """Conditions 1, 2, 3, 5 and 6 of :func:`certify` on its grid up to ``t1``: the failures
    and the margins (``V_M`` in units of ``V``, the others in m and m/s)."""
    bm, V_M, V_T = pb.tight, pb.V_M, pb.V_T
    depth_margin = -(sd + E1 + E2)

    failures = []
    m = {"V_M": math.inf, "inside": math.inf, "cushion": math.inf, "outside": math.inf,
         "crossing": math.inf, "speed": math.inf, "accel": math.inf}
    tol = 1e-9
    phases = [(k, a, b) for k, a, b in phase_intervals(reference) if b > t0 and a < t1]
    intervals = [(k, max(a, t0), min(b, t1)) for k, a, b in phases]
    phase_ends = [b for _, _, b in phases]
    # condition 1: Vbar <= V_M after the first stable phase
    start1 = t0
    if first_stable_relaxed and intervals and intervals[0][0] == "stable":
        start1 = intervals[0][2]
    m1 = grid >= start1 - 1e-12
    if np.any(m1):
        k = int(np.argmax(np.where(m1, Vbar, -np.inf)))
        m["V_M"] = float(V_M - Vbar[k])
        if m["V_M"] < -tol:
            failures.append(Failure(Condition.V_M, Cause.V_M_EXCEEDED, float(grid[k]),
                                    f"condition 1: Vbar reaches {Vbar[k]:.4g} > V_M = {V_M:g} "
                                    f"at t = {grid[k]:.3f} s"))
    for n_ph, (kind, a, b) in enumerate(intervals):
        mask = (grid >= a - 1e-12) & (grid <= b + 1e-12)
        idx = np.flatnonzero(mask)
        end = phase_ends[n_ph]     # where the phase ends (past t1 when the check stops in it)
        if kind == "stable":
            # condition 2: certainly inside until Vbar <= V_T, reached within the phase
            cert_idx = idx[certain[idx]]
            if cert_idx.size == 0:
                failures.append(Failure(
                    Condition.STABLE_INSIDE, Cause.NEVER_INSIDE, float(a),
                    f"condition 2: the state is never certainly inside during the stable phase "
                    f"[{a:.3f}, {b:.3f}] s"))
                m["inside"] = min(m["inside"], float(np.max(depth_margin[idx])))
                continue
            kc = cert_idx[0]
            after = idx[idx >= kc]
            low = after[Vbar[after] <= V_T * (1 + 1e-9)]
            if low.size == 0:
                failures.append(Failure(
                    Condition.STABLE_INSIDE, Cause.V_T_NOT_REACHED, float(a),
                    f"condition 2: Vbar only falls to {Vbar[after].min():.4g} > V_T = {V_T:g} "
                    f"in the stable phase [{a:.3f}, {b:.3f}] s"))
                m["inside"] = -math.inf
                continue
            ks = low[0]
            window = np.arange(kc, ks + 1)
            m["inside"] = min(m["inside"], float(np.min(depth_margin[window])))
            if not np.all(certain[window[:-1]]):
                kbad = window[:-1][~certain[window[:-1]]][0]
                failures.append(Failure(
                    Condition.STABLE_INSIDE, Cause.MAY_LEAVE, float(grid[kbad]),
                    f"condition 2: the state may leave F at t = {grid[kbad]:.3f} s before "
                    f"Vbar <= V_T (reach {E1[kbad] + E2[kbad]:.4f} m, depth "
                    f"{-sd[kbad]:.4f} m)"))
        elif n_ph + 1 < len(intervals) or (end <= t1 + 1e-12 and end < reference.t_end):
            # condition 3: the excursion ends certainly inside (the cushion constraint), when
            # a phase follows it (also when the check stops at its end)
            kend = idx[-1]
            m["cushion"] = min(m["cushion"], float(depth_margin[kend]))
            if depth_margin[kend] < -tol:
                failures.append(Failure(
                    Condition.CUSHION, Cause.CUSHION_SHORT, float(grid[kend]),
                    f"condition 3: the excursion ending at t = {grid[kend]:.3f} s leaves a "
                    f"reach of {E1[kend] + E2[kend]:.4f} m at depth {-sd[kend]:.4f} m"))
    # condition 5 (ours): on the path the state is certainly outside F, so it cannot touch F
    # and leave it again before V has fallen to V_T (an unplanned, too short stay)
    on_path = ph == PHASES.index("path")
    if np.any(on_path):
        out_margin = sd - (E1 + E2)
        k = int(np.argmin(np.where(on_path, out_margin, np.inf)))
        m["outside"] = float(out_margin[k])
        if out_margin[k] < -tol:
            failures.append(Failure(
                Condition.OUTSIDE_ON_PATH, Cause.MAY_TOUCH, float(grid[k]),
                f"condition 5: on the path at t = {grid[k]:.3f} s the reach "
                f"{E1[k] + E2[k]:.4f} m exceeds the distance to F {sd[k]:.4f} m: the state may "
                f"touch F"))
    # condition 6 (ours), like condition 1, from the first stable phase's end when it starts
    # from the initial errors (Assumption 1: the agent starts in F)
    later = grid >= start1 - 1e-12
    crossing = crossing_rates(bm, reference.geometry.region, pos[later], vel[later],
                              sd[later], E1[later], E2[later], ph[later], grid[later])
    if crossing is not None:
        crossing = (crossing[0], int(np.flatnonzero(later)[crossing[1]]))
    if crossing is not None:
        rate, k = crossing
        m["crossing"] = float(rate)
        if rate < -tol:
            out = ph[k] == PHASES.index("exit")
            failures.append(Failure(
                Condition.SINGLE_CROSSING, Cause.MAY_REENTER if out else Cause.MAY_REEXIT,
                float(grid[k]),
                f"condition 6: at t = {grid[k]:.3f} s a state on the boundary may move "
                f"{'back into' if out else 'out of'} F at {-rate:.3g} m/s (reach "
                f"{E1[k] + E2[k]:.4f} m, the reference {abs(sd[k]):.4f} m "
                f"{'outside' if sd[k] > 0 else 'inside'} F): it may cross the boundary again"))
    return failures, m


def certify(reference: Reference, problem, E1_0: float, E2_0: float, *,
            t0: float | None = None, t1: float | None = None, limits=None, dt: float = 1e-3,
            first_stable_relaxed: bool | None = None) -> Certificate:
    """Check the six conditions of docs/DESIGN.md, section 4, on ``reference`` from the
    bounds at ``t0``.

    Conditions 1-4 are the paper's; the fifth and sixth are ours: while on the path the state is
    certainly outside ``F``, and where it may be on the boundary it crosses it once (a state
    that touches ``F`` and leaves again before ``V`` has fallen to ``V_T`` breaks the min
    dwell).

    Parameters
    ----------
    reference : Reference
    problem : Problem
        The compiled scenario (a Scenario is compiled).
    E1_0, E2_0 : float
        Bounds on ``||e1(t0)||`` and ``||e2(t0)||``.
    t0, t1 : float, optional
        The interval checked (default: the whole reference). An excursion that ends within
        it, with a phase after it in the reference, is checked for condition 3 (also when
        the interval stops at its end).
    limits : Limits, optional
        Speed and acceleration limits (default: the scenario's).
    dt : float
        Grid step (s); the grid also contains every segment end.
    first_stable_relaxed : bool, optional
        Conditions 1 and 6 start after the first stable phase (the initial ``V`` may exceed
        ``V_M``, and the agent starts in ``F``: Assumption 1). Default: when the check starts at
        the reference's start.

    Examples
    --------
    >>> from planner.problem import as_problem
    >>> from planner.reference import Segment
    >>> pb = as_problem("paper-simulation")
    >>> ref = Reference(pb.geometry, [Segment(0.0, 1.0, 0.9, 0.5, "stable")])
    >>> certify(ref, pb, 0.01, 0.01).passed
    True
    """
    pb = as_problem(problem)
    bm = pb.tight
    limits = pb.limits if limits is None else limits
    t0 = reference.t_start if t0 is None else t0
    t1 = reference.t_end if t1 is None else t1
    if first_stable_relaxed is None:
        first_stable_relaxed = abs(t0 - reference.t_start) < 1e-12
    knots = [s.t0 for s in reference.segments] + [reference.t_end]
    n = max(2, int(math.ceil((t1 - t0) / dt)) + 1)
    grid = np.unique(np.concatenate([np.linspace(t0, t1, n),
                                     [k for k in knots if t0 <= k <= t1]]))
    x, xd, xdd, ph = reference.sample(grid)
    i, j = reference.geometry.position
    pos = x[:, [i, j]]
    sd = reference.geometry.signed_distance(pos, grid)
    E1 = bm.tight_e1(E1_0, grid - t0)
    E2, certain = propagate_e2(bm, grid, sd, E1, E2_0)
    Vbar = bm.V(E1, E2)
    failures, m = _conditions(reference, pb, grid, ph, pos, xd[:, [i, j]], sd, E1, E2, Vbar,
                              certain, t0, t1, first_stable_relaxed)
    read_until = float(grid[-1])
    first = min((f.t for f in failures), default=math.inf)
    if math.isfinite(first):
        # past the phase where a condition first fails, the bounds describe a state the
        # certificate no longer holds and diverge: the margins are read up to that phase's end
        ends = [b for _, a, b in phase_intervals(reference) if b >= first - 1e-12]
        read_until = min(t1, ends[0]) if ends else t1
        keep = grid <= read_until + 1e-12
        _, m = _conditions(reference, pb, grid[keep], ph[keep], pos[keep], xd[keep][:, [i, j]],
                           sd[keep], E1[keep], E2[keep], Vbar[keep], certain[keep], t0,
                           read_until, first_stable_relaxed)
    speed = np.linalg.norm(xd[:, [i, j]], axis=1)
    accel = np.linalg.norm(xdd[:, [i, j]], axis=1)
    peak_v, peak_a = float(speed.max()), float(accel.max())
    for name, cause, peak, lim in (("speed", Cause.SPEED, peak_v, limits.speed),
                                   ("accel", Cause.ACCEL, peak_a, limits.accel)):
        if lim is not None:
            m[name] = lim - peak
            if peak > lim * (1 + LIMIT_RTOL):
                failures.append(Failure(Condition.LIMITS, cause, math.inf,
                                        f"condition 4: peak {name} {peak:.4g} exceeds the limit "
                                        f"{lim:g}"))
    failures.sort(key=lambda f: f.t)   # earliest first: the cause before its consequences
    if first_stable_relaxed and abs(t0) < 1e-12 and not np.allclose(
            (E1_0, E2_0), pb.exit_state(), rtol=1e-9, atol=1e-12):
        failures = [_at_the_start(f, pb, E1_0, E2_0) for f in failures]
    more = 0
    if len(failures) > 6:   # a failure early in a plan cascades through the later phases
        failures, more = failures[:5], len(failures) - 5
    return Certificate(not failures, Margins(**m), tuple(failures), grid, E1, E2, Vbar,
                       certain, peak_v, peak_a, more, read_until)
