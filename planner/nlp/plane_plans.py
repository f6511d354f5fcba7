"""The ``"optimal"`` family online and offline: plans whose transitions are trajectories in the
plane (:mod:`planner.nlp.plane`), certified like every other family's."""

from __future__ import annotations

import itertools
import math
import warnings

import numpy as np

from ..certificate import certify
from ..policy import FailureKind, PhaseRecord, PlanningError, PlanningWarning, Policy
from ..problem import as_problem
from ..reference import Reference, Segment
from .diagnose import diagnose, planning_error
from .ladder import Attempt, LadderResult, Outcome, best_alternative, climb
from .offline import STARTS, OfflinePlan
from .options import NlpOptions
from .plane import PlaneStart, program
from .plane_models import seen_region, seen_signed_distance
from .plane_receding import RecedingFailed, chunks, receding_point, receding_solution
from .settle import LimitInfeasible, move_time, settle_point
from .unpack import phases_to_segments

__all__ = ["PlanePolicy", "plan_offline_plane", "end_state", "hold_segment", "move_segment",
           "rest_segments", "rest_start", "start_point"]

PEAKS = (1.0, 0.0)
"""The diagnosis's lower bound on a transition's time: for transitions of any shape and end
speed, the program's: the speed limit, and on one convex region standing still the turn at the
accel limit (:func:`planner.nlp.diagnose.turn_time`)."""


def end_state(segment: Segment) -> PlaneStart:
    """The state at the end of a curve segment, as the reference has it there.

    Examples
    --------
    >>> end_state(hold_segment(0.0, 1.0, (1.0, 2.0), 0)).p
    (1.0, 2.0)
    """
    from ..kinematics import curve_state

    c = np.asarray(segment.curve, float)
    p, v, a = curve_state([c[k] for k in range(c.shape[0])], segment.duration)
    return PlaneStart(tuple(map(float, p)), tuple(map(float, v)), tuple(map(float, a)))


def hold_segment(t0: float, t1: float, point, member: int, depth: float | None = None,
                 phase: str = "hold") -> Segment:
    """The reference at rest at ``point`` over ``[t0, t1]`` (a constant curve)."""
    x, y = (float(v) for v in point)
    return Segment(t0, t1, depth, depth, phase, member=member, curve=((x, y),))


def rest_segments(geometry, t0: float, t1: float, point, member: int,
                  depth: float | None = None, phase: str = "hold") -> list:
    """The reference at rest over ``[t0, t1]`` where it is at ``t0``: at ``point`` in the
    world (:func:`hold_segment`), or in a moving region at rest in its frame, riding
    (:meth:`planner.motion.MovingRegion.ride`, from the body point of ``point`` at ``t0``)."""
    if not geometry.moving:
        return [hold_segment(t0, t1, point, member, depth, phase)]
    m = geometry.members[member]
    q = m.to_body(np.asarray(point, float), t0)
    return [Segment(a, a + h, depth, depth, phase, member=member,
                    curve=tuple(tuple(map(float, c)) for c in cc))
            for a, h, cc in m.ride(q, t0, t1)]


def rest_start(geometry, point, t: float, member: int) -> PlaneStart:
    """The state at rest at ``point`` at ``t``: in the world, or riding in a moving region."""
    if not geometry.moving:
        return PlaneStart.rest(point)
    m = geometry.members[member]
    z = m.state_to_world(m.to_body(np.asarray(point, float), t), np.zeros(2), np.zeros(2), t)
    return PlaneStart(*(tuple(map(float, v)) for v in z), rides=True)


def move_segment(t0: float, a, b, member: int, vmax=None, amax=None) -> Segment:
    """The reference from rest at ``a`` to rest at ``b`` along the straight line, a quintic in
    time (the smootherstep), as fast as the limits allow (at least 0.2 s).

    Examples
    --------
    >>> seg = move_segment(0.0, (0.0, 0.0), (1.0, 0.0), 0, vmax=1.875, amax=100.0)
    >>> seg.duration, end_state(seg).p
    (1.0, (1.0, 0.0))
    """
    a, b = np.asarray(a, float), np.asarray(b, float)
    T = float(move_time(float(np.hypot(*(b - a))), vmax, amax))
    d = b - a
    coeffs = (tuple(a), (0.0, 0.0), (0.0, 0.0), tuple(10.0 * d / T ** 3),
              tuple(-15.0 * d / T ** 4), tuple(6.0 * d / T ** 5))
    return Segment(t0, t0 + T, None, None, "hold", member=member,
                   curve=tuple(tuple(map(float, c)) for c in coeffs))


def start_point(problem, depth: float, member: int, t: float = 0.0) -> np.ndarray:
    """The reference's start point at ``depth`` inside ``member``: the anchor
    (:meth:`planner.problem.Problem.point_at_depth`), moved towards the member's deepest point
    where it is shallower than ``depth`` (the inward normal from a polygon's boundary point
    crosses its medial axis: on mocap-rectangle the anchor at the 0.9 m cushion is 0.708 m
    deep), so that the hold computed with ``depth`` holds there.

    Examples
    --------
    >>> from planner.problem import as_problem
    >>> pb = as_problem("mocap-rectangle")
    >>> p = start_point(pb, 0.9, 0)
    >>> round(-float(pb.geometry.signed_distance(p[None], 0.0)[0]), 6)
    0.9
    """
    from .plane_starts import at_depth

    pb = as_problem(problem)
    pos = list(pb.geometry.position)
    return at_depth(pb.geometry, pb.point_at_depth(depth, t, member)[pos], depth, t, member)


def _members_after(pattern, choice, start_member):
    """Members per phase: a stable phase stays where the reference is; an excursion returns to
    its chosen member."""
    out, where, it = [], start_member, iter(choice)
    for kind in pattern:
        if kind == "X":
            where = next(it)
        out.append(where)
    return tuple(out)


def _candidates(pb, pattern, start_member):
    """Every choice of the region each excursion returns to."""
    n = len(pb.geometry.members)
    X = pattern.count("X")
    return [_members_after(pattern, c, start_member)
            for c in itertools.product(range(n), repeat=X)]


def _fitting(warm, prog):
    """``warm``, the last solution of the program of the same pattern and regions, where its
    sizes are ``prog``'s; else ``None``.

    The policy keeps one warm start per pattern and regions returned to, from either start
    region: a start, which the certificate judges. Programs from two start regions of one
    kind and size have the same variables and rows (two-zones: keyed by the start region as
    well, a 30 s mission took 100 s of CPU against 78 s). Members of other sizes give other
    rows: on a union of a rounded pentagon and a disk, the ``XS`` program that returns to the
    disk has 465 rows from the pentagon and 533 from the disk, and the warm start of one made
    the other's fast path fail on the arrays' shapes (an internal error).

    Examples
    --------
    >>> from types import SimpleNamespace as NS
    >>> prog = NS(n_var=3, lbg=np.zeros(2))
    >>> _fitting(NS(x=np.zeros(3), lam_g=np.zeros(2)), prog) is not None
    True
    >>> _fitting(NS(x=np.zeros(3), lam_g=np.zeros(4)), prog) is None
    True
    """
    if warm is None or warm.x.size != prog.n_var or warm.lam_g.size != prog.lbg.size:
        return None
    return warm


DEEP_RUNGS = ("continuous", "perturbed", "neighbour")
"""The rungs an online switch tries on a choice of regions only where no choice certified at
its other rungs (:func:`_passes`)."""


def _passes(rungs: list, worked: str | None) -> tuple:
    """``(first, deep)``: the rungs every choice of regions climbs first, and the
    :data:`DEEP_RUNGS` kept for a second pass, climbed only where no choice certified in the
    first (``worked``, the rung of the choice's last certified plan, stays in the first).

    With one region there is one choice, and its ladder is one climb of all its rungs. On a
    union, a choice whose warm and cold solves failed waits: on the fuzz's seed 31 (a
    disk and an ellipse, a lemniscate), the first plan's choice that returns to the disk
    failed cold at the iteration limit, then its continuous guess ran to the limit too (30.7 s
    of CPU), and its perturbed guess certified after 1,112 iterations, while the choice that
    goes on to the ellipse certified cold in 224.

    The second pass is a climb of its own: it starts at the switch's limits, not at limits a
    ``"tightened"`` retry of the first pass shrank, and may tighten once itself.

    Examples
    --------
    >>> _passes(["warm", "last point", "cold", "continuous", "perturbed"], None)
    (['warm', 'last point', 'cold'], ['continuous', 'perturbed'])
    >>> _passes(["fast", "continuous", "warm", "cold", "perturbed"], "continuous")
    (['fast', 'continuous', 'warm', 'cold'], ['perturbed'])
    """
    deep = [r for r in rungs if r in DEEP_RUNGS and r != worked]
    return [r for r in rungs if r not in deep], deep


def _rungs_after(rungs: list, worked: str | None, warm: bool, spliced: bool = True) -> list:
    """The ladder's rungs for a program whose last certified plan came from the rung
    ``worked``: where that was a start of its own (``"cold"``, ``"continuous"`` or
    ``"perturbed"``: the last solution did not serve), that rung comes first, after the fast
    path alone (``"fast"``, where there is a warm start: ``warm``); else ``rungs`` as they
    are. A warm start that took no phase of the latest plan (``spliced`` false: on a union, a
    choice whose first excursion returns elsewhere than the latest plan's, not at a start at
    rest, which splices nothing) is the program's
    own solution of an earlier switch, moved: ``"cold"`` comes first then too, after the fast
    path. On two-zones' 30 s missions (seeds 0, 1, 2, 6) that took 6,899, 8,781, 6,905 and
    5,707 iterations against 11,676, 14,886, 14,426 and 13,894, with 1 to 3 solves at an
    iteration limit against 8 to 10, the shares within 0.0002.

    On two-zones the choice of regions that loses at a switch is such a program: over a 30 s
    mission (seed 0) its spliced warm start broke a brake's acceleration rows by 4 to 1000
    m/s^2 at 10 excursion switches, 7 of those warm solves ran to the iteration cap (300), and
    its cold solves certified in 90 to 140 iterations. Over four missions (seeds 2 to 5, both
    with the cold solves' acceptable termination) this order took 58,406 iterations against
    62,867, 43 solves at an iteration limit against 54, at the same shares. A program whose
    last plan came from its last solution (``"warm"``, ``"last point"``) keeps the order:
    moving ``"last point"`` first as well doubled mocap-rectangle's iterations (1,123 to
    2,232), where the warm solve serves.

    Examples
    --------
    >>> _rungs_after(["warm", "last point", "cold", "continuous"], "cold", True)
    ['fast', 'cold', 'warm', 'last point', 'continuous']
    >>> _rungs_after(["warm", "last point", "cold"], "last point", True)
    ['warm', 'last point', 'cold']
    >>> _rungs_after(["cold", "continuous", "perturbed"], "continuous", False)
    ['continuous', 'cold', 'perturbed']
    >>> _rungs_after(["warm", "last point", "cold", "continuous"], "warm", True, spliced=False)
    ['fast', 'cold', 'warm', 'last point', 'continuous']
    """
    own = ("cold", "continuous", "perturbed")
    if not spliced and worked not in own:
        worked = "cold"
    if worked not in own or worked not in rungs:
        return rungs
    return (["fast"] if warm else []) + [worked] + [r for r in rungs if r != worked]


def settle_at(pb, bm, margin: float, t: float, p, m: int, e1: float, e2: float, vmax=None,
              amax=None):
    """The move of a reference at rest at ``p`` (time ``t``) to where it settles in member
    ``m`` (:func:`planner.nlp.settle.settle_point`: the deepest point where the move there
    certifies, else the point where the state is certainly inside soonest) and the hold there
    until the bound from the errors ``(e1, e2)`` fits its depth less ``margin``: ``(segments,
    duration, state at their end)``. In a moving region both are written in its frame
    (:meth:`planner.motion.MovingRegion.move`, ``ride``), the move's body-frame speed and
    acceleration under the limits less the region's own (the world's are at most their sum).
    A :class:`PlanningError` (infeasible) when no point certifies: proven when the bound
    never falls to the member's depth, and naming the limits and the margin in seconds when a
    quicker move would do.
    """
    member = pb.geometry.members[m]
    say = lambda where: pb.uncertifiable(e1, e2, t, where)  # noqa: E731
    if pb.geometry.moving:
        a = member.to_body(np.asarray(p, float), t)
        ext = member.extent()
        sv, sa = member.motion.peak_speed(ext), member.motion.peak_accel(ext)
        vmax = None if vmax is None else vmax - sv
        amax = None if amax is None else amax - sa
        if (vmax is not None and vmax <= 0) or (amax is not None and amax <= 0):
            raise PlanningError(f"the region moves as fast as the limits allow the reference "
                                f"(speed {sv:.4g} m/s, acceleration {sa:.4g} m/s^2)")
        st = settle_point(seen_region(member.region), a, bm, e1, e2, margin, vmax, amax,
                          uncertifiable=say,
                          limits_note=f" less the region's own speed {sv:.3g} m/s and "
                                      f"acceleration {sa:.3g} m/s^2")
    else:
        st = settle_point(seen_region(member), p, bm, e1, e2, margin, vmax, amax,
                          uncertifiable=say)
    deep, T, rest = np.asarray(st.point, float), st.move, st.hold
    if not pb.geometry.moving:
        move = move_segment(t, p, deep, m, vmax, amax)
        pre = [move] + ([hold_segment(t + T, t + T + rest, deep, m, st.depth)] if rest else [])
        return pre, T + rest, PlaneStart.rest(tuple(deep))
    pre = [Segment(s0, s0 + h, None, None, "hold", member=m,
                   curve=tuple(tuple(map(float, c)) for c in cc))
           for s0, h, cc in member.move(a, deep, t, T)]
    if rest:
        pre += rest_segments(pb.geometry, t + T, t + T + rest, end_state(pre[-1]).p, m,
                             st.depth)
    e = end_state(pre[-1])
    return pre, T + rest, PlaneStart(e.p, e.v, e.a, rides=True)


class PlanePolicy(Policy):
    """The ``"optimal"`` family online: at each scheduled switch, replan from the measured
    errors over ``design.horizon`` cycles, with every choice of the region each excursion
    returns to, and fly the first phase of the best certified plan. ``NlpPolicy(problem,
    NlpOptions(transitions="optimal"))`` makes one.

    With ``options.remeasure`` a stable phase that holds the reference at rest is flown only up
    to the next checkpoint, where the rest of it is planned anew from the measured errors.

    Examples
    --------
    >>> from planner.nlp import NlpPolicy
    >>> pol = NlpPolicy("paper-simulation", NlpOptions(transitions="optimal"), vmax=5.54,
    ...                 amax=39.3)
    >>> type(pol).__name__, pol.state.at_rest, [round(x, 3) for x in pol.state.p]
    ('PlanePolicy', True, [0.1, 0.0])
    """

    name = "nlp"

    def __init__(self, problem, options: NlpOptions | None = None, *, vmax=None, amax=None):
        super().__init__(problem)
        pb = self.problem
        self.options = options or NlpOptions(transitions="optimal")
        step = self.options.remeasure
        if step is not None and step < pb.scenario.simulation.dt:
            raise ValueError(f"remeasure = {step:g} s is shorter than the simulation step "
                             f"dt = {pb.scenario.simulation.dt:g} s")
        self.vmax = vmax if vmax is not None else pb.limits.speed
        self.amax = amax if amax is not None else pb.limits.accel
        self.cbm = pb.bound_model(self.options.method)
        self.state = rest_start(pb.geometry, pb.point_at_depth(self.depth, 0.0, self.member)
                                [list(pb.geometry.position)], 0.0, self.member)
        self.warm = {}
        self._last = None     # (program, warm start) of the latest certified solve
        self.certified_by = {}  # (pattern, start region, regions) -> the rung of its last plan
        self.certificates = []
        self.fallbacks = []
        self.remaining = []
        self.learner = self.make_learner()
        self._proof = None     # the diagnosis from the exit state, once (planner.nlp.diagnose)

    # -- planning ------------------------------------------------------------------------------
    def _plan(self, kind, t, e1, e2):
        """``(solution, segments)`` of the best certified plan from the measured errors."""
        pb, opt, bm = self.problem, self.options, self.cbm
        H = pb.design.horizon
        if kind == "X":
            pattern = "XS" * H
        else:       # in a moving region: at rest in its frame
            rest = self.state.rides if pb.geometry.moving else self.state.at_rest
            pattern = ("R" if rest else "S") + "XS" * H
        hold, E1, E2, pre = 0.0, e1, e2, []
        if pattern[0] == "R":
            pre, hold = self.settle(t, e1, e2)
            if hold > 0:
                E1, E2 = (float(v) for v in bm.grow(e1, e2, hold))
        if pattern[0] in "RS":    # a bound that proves no excursion from the exit state
            if self._proof is None:     # (the same at every stable switch): no solve
                self._proof = diagnose(pb, bm, E1, E2, "S", self.vmax, self.amax, PEAKS)
            if self._proof.definite:
                raise planning_error(pb, bm, E1, E2, "S", self.vmax, self.amax, (), PEAKS)
        relaxed = not any(r.kind == "excursion" for r in self.schedule)
        best, attempts, deeper = None, [], []
        choices = _candidates(pb, pattern, self.member)
        for members in choices:
            prog = program(pb, pattern, opt, members, self.member)
            key = (pattern, members)
            same = _fitting(self.warm.get(key), prog)
            warm = None
            if same is not None or self._last is not None:
                warm = prog.spliced(t + hold, E1, E2, self.state, same, self._last,
                                    self.vmax, self.amax)
            rungs = ((["warm"] if same is not None else []) + (["last point"] if warm else [])
                     + ["cold", "continuous", "perturbed", "neighbour"])
            worked = self.certified_by.get((pattern, self.member, members))
            # (a start at rest splices nothing, by design: its order stays)
            rungs = _rungs_after(rungs, worked, same is not None,
                                 spliced=len(choices) == 1 or same is None
                                 or pattern[0] == "R" or prog.splice_length(self._last) > 0)
            rungs, deep = _passes(rungs, worked) if len(choices) > 1 else (rungs, [])
            common = dict(
                t0=t + hold, E1=E1, E2=E2, depth=self.state, vmax=self.vmax, amax=self.amax,
                segments_of=lambda sol: pre + phases_to_segments(t + hold, 0.0, sol.phases),
                certify=lambda segs, lim: certify(Reference(self.geometry, list(segs)), pb, e1,
                                                  e2, limits=lim, first_stable_relaxed=relaxed),
                rate=self.error_rate())
            res = climb(prog, rungs, warm=warm, rng=np.random.default_rng(len(self.schedule)),
                        **common)
            if not res.found and deep:
                deeper.append((members, prog, res, deep, common, warm))
                continue
            best, attempts = self._keep(pattern, members, prog, res, common, best, attempts)
        if best is None:        # no choice of regions certified: the deep rungs, each choice
            for members, prog, res, deep, common, warm in deeper:
                # from the first pass's last point, else the choice's warm start (the
                # "neighbour" rung's start; the guesses' rungs do not read it)
                more = climb(prog, deep, rng=np.random.default_rng(len(self.schedule)),
                             warm=res.warm_start or warm, **common)
                res = LadderResult(more.solution, more.segments, more.certificate,
                                   res.attempts + more.attempts,
                                   more.warm_start or res.warm_start)
                best, attempts = self._keep(pattern, members, prog, res, common, best,
                                            attempts)
        else:
            for members, _, res, _, _, _ in deeper:
                attempts += list(res.attempts)
                if res.warm_start is not None:
                    self.warm[(pattern, members)] = res.warm_start
        if best is not None:
            best, best_prog = best
            self._last = (best_prog, best.solution.warm_start)
            self.certificates.append(best.certificate)
            return best.solution, best.segments, hold
        error = planning_error(pb, bm, E1, E2, pattern[0].replace("R", "S"), self.vmax,
                               self.amax, attempts, PEAKS)
        if opt.on_failure == "warn" and self.remaining and \
                abs(self.remaining[0][1][0].t0 - t) < 1e-6:
            warnings.warn(f"{error}; flying the rest of the plan certified at the previous "
                          f"switch", PlanningWarning, stacklevel=3)
            self.fallbacks.append((t, tuple(attempts)))
            return None
        raise error

    def _keep(self, pattern, members, prog, res, common, best, attempts):
        """Take one choice of regions' ladder result: remember its rung and warm start, try
        its crossing's alternatives, and keep ``(result, program)`` of the largest share."""
        if res.found and res.attempts[-1].name != "fast":
            self.certified_by[(pattern, self.member, members)] = res.attempts[-1].name
        res = best_alternative(prog, res, **common)
        if res.warm_start is not None:
            self.warm[(pattern, members)] = res.warm_start
        attempts = attempts + list(res.attempts)
        if res.found and (best is None or res.solution.share > best[0].solution.share):
            best = (res, prog)
        return best, attempts

    def settle(self, t, e1, e2):
        """Segments that bring the reference, at rest, to where the state is certainly inside:
        a hold where it is, or (when the reach never fits there) a move and a hold where it settles
        (:func:`settle_at`); and their duration."""
        pb, opt, bm = self.problem, self.options, self.cbm
        depth = -float(seen_signed_distance(pb.geometry, np.asarray(self.state.p, float), t,
                                            self.member))
        hold = float(bm.hold_time(e1, e2, depth - opt.margin))
        if math.isfinite(hold):
            pre = (rest_segments(pb.geometry, t, t + hold, self.state.p, self.member, depth)
                   if hold else [])
            if pre and pb.geometry.moving:
                e = end_state(pre[-1])
                self.state = PlaneStart(e.p, e.v, e.a, rides=True)
            return pre, hold
        pre, T, self.state = settle_at(pb, bm, opt.margin, t, self.state.p, self.member, e1,
                                        e2, self.vmax, self.amax)
        return pre, T

    def _split(self, segs, t_first_end):
        """The segments up to the first planned phase's end, and the rest by phase."""
        first = [s for s in segs if s.t1 <= t_first_end + 1e-9]
        rest, chunk = [], []
        kind = None
        for s in segs[len(first):]:
            k = "excursion" if s.phase in ("exit", "path", "return") else "stable"
            if chunk and k != kind:
                rest.append((kind, chunk))
                chunk = []
            kind = k
            chunk.append(s)
        if chunk:
            rest.append((kind, chunk))
        return first, rest

    def arrive(self, segs):
        """Take the state and region at the end of the flown segments."""
        self.state = end_state(segs[-1])
        self.member = segs[-1].member
        self.depth = float(-seen_signed_distance(
            self.problem.geometry, np.asarray(self.state.p, float), segs[-1].t1, self.member))

    def _cut_at_checkpoint(self, first):
        """The segments up to the next checkpoint, when the phase holds long enough, and the
        segments after it."""
        step = self.options.remeasure
        if step is None:
            return first, []
        for i, seg in enumerate(first):
            at_rest = seg.curve is not None and not np.any(np.asarray(seg.curve)[1:])
            if seg.phase == "stable" and at_rest and seg.duration > step + 0.02:
                self.checkpoint = True
                cut = seg.t0 + step
                head = hold_segment(seg.t0, cut, seg.curve[0], seg.member, seg.start, "stable")
                tail = hold_segment(cut, seg.t1, seg.curve[0], seg.member, seg.start, "stable")
                return first[:i] + [head], [tail] + first[i + 1:]
        return first, []

    def take_remaining(self, kind):
        k, segs = self.remaining.pop(0)
        if k != kind:
            raise PlanningError(f"the rest of the previous plan starts with a {k} phase, not "
                                f"a {kind} phase", FailureKind.SOLVER)
        self.arrive(segs)
        return segs

    def plan_stable(self, t, e1, e2):
        planned = self._plan("S", t, e1, e2)
        if planned is None:
            segs = self.take_remaining("stable")
            return segs, PhaseRecord("stable", t, segs[-1].t1 - t, e1, e2,
                                     float(self.cbm.min_dwell(e1, e2)), exit_depth=self.depth)
        sol, segs, hold = planned
        ph = sol.phases[0]
        first, rest = self._split(segs, t + hold + ph.duration)
        first, after = self._cut_at_checkpoint(first)
        self.remaining = ([("stable", after)] if after else []) + rest
        self.arrive(first)
        return first, PhaseRecord("stable", t, first[-1].t1 - t, e1, e2,
                                  float(self.cbm.min_dwell(e1, e2)), exit_depth=ph.exit_depth,
                                  solve_ms=sol.solve_ms, iterations=sol.iterations)

    def plan_excursion(self, t, e1, e2):
        planned = self._plan("X", t, e1, e2)
        if planned is None:
            segs = self.take_remaining("excursion")
            return segs, PhaseRecord.flown_excursion(t, segs, e1, e2, self.cbm.max_dwell(e1, e2),
                                                     self.depth)
        sol, segs, _ = planned
        ph = sol.phases[0]
        first, self.remaining = self._split(segs, t + ph.duration)
        self.arrive(first)
        Tx = first[-1].t1 - t
        return first, PhaseRecord("excursion", t, Tx, e1, e2, float(self.cbm.max_dwell(e1, e2)),
                                  weights=(ph.T1 / Tx, ph.T2 / Tx, ph.T3 / Tx),
                                  cushion=ph.cushion, solve_ms=sol.solve_ms,
                                  iterations=sol.iterations)


def _receding(prog, res, common):
    """``res`` with the plan laid from short solves (:mod:`planner.nlp.plane_receding`)
    tried after it: the result, certified, or ``res`` with the attempt added. A solve of the
    long program from that point is not tried: on a rounded pentagon's 10-cycle plan it ran to
    IPOPT's iteration limit (1085 iterations) from a point whose rows held to 1e-8. It comes
    before the ``"continuous"`` rung: there that rung failed too, and the plan took 116 s of
    CPU with this one after it against 56 s before it; on two-zones' 6-cycle plan, where
    ``"continuous"`` certified before the cold solves' acceptable termination
    (:data:`planner.nlp.plane_solvers.ACCEPTABLE`; ``"cold"`` certifies it since), the
    chain's first short solve failed first (2000 iterations, 8.4 s)."""
    if len(chunks(prog.pattern)) < 2:     # one cycle: the short program is the long one
        return res
    at = {k: common[k] for k in ("t0", "E1", "E2", "vmax", "amax")}
    try:
        point = receding_point(prog, at["t0"], at["E1"], at["E2"], common["depth"], at["vmax"],
                               at["amax"])
    except RecedingFailed as exc:
        tried = Attempt("receding horizon", str(exc), Outcome.SOLVER_FAILED)
        return LadderResult(None, [], None, res.attempts + (tried,), res.warm_start)
    sol = receding_solution(prog, point)
    segs = common["segments_of"](sol)
    cert = common["certify"](segs, type(prog.problem.limits)(at["vmax"], at["amax"]))
    if cert.passed:
        tried = Attempt("receding horizon", sol.status, Outcome.CERTIFIED, solve_ms=sol.solve_ms)
        return LadderResult(sol, segs, cert, res.attempts + (tried,), sol.warm_start)
    tried = Attempt("receding horizon", sol.status, Outcome.NOT_CERTIFIED, cert.failures[0],
                    sol.solve_ms)
    return LadderResult(None, [], None, res.attempts + (tried,), res.warm_start)


def _offline_members(pb, bm, pattern, t, E1, E2):
    """The region each excursion of an offline plan returns to: the one nearest the path at
    the end of the excursion of the paper-like schedule (its dwell times from the bounds)."""
    geo = pb.geometry
    out, where = [], pb.start_member
    for kind in pattern:
        if kind == "X":
            Tx = 0.9 * float(bm.max_dwell(E1, E2))
            E1, E2 = (float(v) for v in bm.grow(E1, E2, Tx))
            t += Tx
            where = int(geo.nearest(np.array([t]))[0])
        else:
            Ta = max(pb.design.alpha, float(bm.min_dwell(E1, E2))) * 1.2 + 0.2
            E1, E2 = (float(v) for v in bm.decay(E1, E2, Ta))
            t += Ta
        out.append(where)
    return tuple(out)


def plan_offline_plane(problem, *, cycles: int | None = None, options: NlpOptions | None = None,
                       vmax=None, amax=None, start: str = "initial"):
    """:func:`planner.nlp.plan_offline` for the ``"optimal"`` family: one program over
    ``cycles`` excursions, worst-case bounds chained, certified.

    Examples
    --------
    >>> off = plan_offline_plane("paper-simulation", cycles=1, vmax=5.5, amax=38.0,
    ...                          options=NlpOptions(transitions="optimal"))
    >>> off.certificate.passed, off.solution.success
    (True, True)
    """
    pb = as_problem(problem)
    if start not in STARTS:
        raise ValueError(f"start = {start!r}: allowed: {', '.join(map(repr, STARTS))}")
    options = options or NlpOptions(transitions="optimal")
    N = cycles or pb.design.cycles
    bm = pb.bound_model(options.method)
    vmax = vmax if vmax is not None else pb.limits.speed
    amax = amax if amax is not None else pb.limits.accel
    member = pb.start_member
    pos = list(pb.geometry.position)
    if start == "exit":
        depth = pb.exit_depth(method=options.method)
        point = pb.point_at_depth(depth, 0.0, member)[pos]
        region = getattr(pb.geometry.members[member], "region", pb.geometry.members[member])
        if seen_region(region) is not region:   # as deep in the polygon the program sees:
            point = start_point(pb, depth, member)  # the anchor may be at a sharp corner
        E1, E2 = pb.exit_state()
        hold, e1, e2, pattern, pre = 0.0, E1, E2, "XS" * N, []
    else:
        # the reference starts at x_d(0) (Problem.reference_start: the anchor at the cushion,
        # where the default x0 and every message about the start put it), and its hold is
        # computed with that point's own depth, shallower than the cushion where the inward
        # normal crosses a polygon's medial axis (0.708 m against 0.9 m on mocap-rectangle)
        full = pb.point_at_depth(pb.design.cushion, 0.0, member)
        point = np.asarray(full, float)[pos]
        depth = min(pb.design.cushion, -float(seen_signed_distance(pb.geometry, point, 0.0,
                                                                   member)))
        E1, E2 = pb.initial_errors(full)
        hold = float(bm.hold_time(E1, E2, depth - 2 * options.margin))
        pattern = "R" + "XS" * N
        first = rest_start(pb.geometry, point, 0.0, member)
        if math.isfinite(hold):
            pre = rest_segments(pb.geometry, 0.0, hold, point, member, depth) if hold > 0 else []
            if pre:
                first = end_state(pre[-1])
        else:       # as the online policy: a move and a hold where the state settles
            try:
                pre, hold, first = settle_at(pb, bm, 2 * options.margin, 0.0, point, member,
                                              E1, E2, vmax, amax)
            except LimitInfeasible:     # a quicker move would do: it says so
                raise
            except PlanningError:
                raise PlanningError(pb.start_failure(E1, E2, depth), proven=True) from None
        e1, e2 = ((float(v) for v in bm.grow(E1, E2, hold)) if hold > 0 else (E1, E2))
    start_kind = pattern[0].replace("R", "S")
    if diagnose(pb, bm, e1, e2, start_kind, vmax, amax, PEAKS).definite:    # proven: no solve
        raise planning_error(pb, bm, e1, e2, start_kind, vmax, amax, (), PEAKS)
    members = _offline_members(pb, bm, pattern, hold, e1, e2)
    prog = program(pb, pattern, options, members, member)
    if start == "exit":
        first = rest_start(pb.geometry, point, 0.0, member)
    common = dict(
        t0=hold, E1=e1, E2=e2, depth=first, vmax=vmax, amax=amax,
        segments_of=lambda sol: pre + phases_to_segments(hold, 0.0, sol.phases),
        certify=lambda segs, lim: certify(Reference(pb.geometry, list(segs)), pb, E1, E2,
                                          limits=lim, first_stable_relaxed=start == "initial"))
    # no alternative crossing features offline: on mocap-rectangle's 6-cycle plan one took
    # 222 warm iterations (15.7 -> 29.8 s of CPU) for a lower share (0.4147 against 0.4165)
    rng = np.random.default_rng(0)
    res = climb(prog, ["cold"], rng=rng, **common)
    if not res.found:       # each cycle planned alone, as online, then the other guesses
        res = _receding(prog, res, common)
    if not res.found:
        more = climb(prog, ["continuous", "perturbed"], rng=rng, **common)
        res = LadderResult(more.solution, more.segments, more.certificate,
                           res.attempts + more.attempts, more.warm_start)
    if not res.found:
        raise planning_error(pb, bm, e1, e2, pattern[0].replace("R", "S"), vmax, amax,
                             res.attempts, PEAKS)
    return OfflinePlan(Reference(pb.geometry, list(res.segments)), res.solution,
                       res.certificate, (E1, E2), hold, res.attempts)
