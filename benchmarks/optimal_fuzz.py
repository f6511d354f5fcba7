"""The NLP on random valid geometries: ``python -m benchmarks.optimal_fuzz [COUNT]``.

A seeded generator draws geometries: ellipses up to aspect ratio 5, rounded rectangles,
rounded convex polygons of 3 to 8 edges with corner radii from 0 to half the inradius, unions
of two, some of them moving; paths circles, lemniscates and closed waypoint loops around them;
on even seeds the default start (``x_d(0)``, the estimate 0.1 m off), on odd ones the vehicle
at the region's centre. Each goes through the default command path: ``planner.plan(sc,
design="nlp", cycles=1)`` (the geometry's family, from the initial errors), then the online
policy in a short closed loop with the command's safety net (``on_failure="fallback"``). Each
must end in a certified NLP plan and a closed loop without violations, or in a typed
infeasibility (:class:`~planner.policy.PlanningError` of kind ``"infeasible"``) whose message
gives its numbers; a solver failure, an uncertified plan or a violation is a failure. A
fallback (a switch the safety net flew) is counted: a miss, not a failure.

``python -m benchmarks.optimal_fuzz`` prints each seed's outcome, the tally and the fallback
share (``--offline CYCLES --seeds 1,22``: those seeds' offline plans of that many cycles);
``tests/test_optimal_fuzz.py`` runs the same :func:`outcome` on the first :data:`COUNT` valid
seeds (full tier).
"""

from __future__ import annotations

import math
import re
import warnings
from dataclasses import dataclass

import numpy as np
import planner
from planner.nlp import NlpOptions
from planner.policy import PlanningError
from planner.problem import as_problem
from planner.scenario import BUILTIN_SCENARIOS, ScenarioError
from planner.scenario.files import fit_defaults
from sim import simulate
from sim.metrics import violations

COUNT = 40
VMAX, AMAX = 5.54, 37.6
"""Limits of the plans: paper-simulation's like-for-like ones (the fuzz keeps the
simulation's vehicle)."""


def _polygon(rng, c, size):
    n = int(rng.integers(3, 9))
    # vertices on a circle about c, jittered from even angles: convex, c well inside
    th = 2 * math.pi * (np.arange(n) + rng.uniform(-0.25, 0.25, n)) / n + rng.uniform(0, 6.3)
    pts = np.column_stack([c[0] + size * np.cos(th), c[1] + size * np.sin(th)])
    n = len(pts)
    edge = [pts[(i + 1) % n] - pts[i] for i in range(n)]
    # the inradius about c, and the largest radius whose arcs fit on every edge (an arc at an
    # interior angle theta takes r / tan(theta / 2) of each edge)
    inr = min(abs(float(e[0] * (c - q)[1] - e[1] * (c - q)[0])) / np.linalg.norm(e)
              for e, q in zip(edge, pts))

    def cot_half(i):
        a, b = -edge[i - 1], edge[i]
        theta = math.acos(float(a @ b) / (np.linalg.norm(a) * np.linalg.norm(b)))
        return 1.0 / math.tan(theta / 2)

    fit = min(np.linalg.norm(edge[i]) / (cot_half(i) + cot_half((i + 1) % n)) for i in range(n))
    return {"kind": "polygon", "vertices": pts.round(4).tolist(),
            "corner_radius": float(rng.uniform(0.0, 1.0) * min(0.5 * inr, 0.95 * fit))}


def geometry(seed: int, sharp: bool = False) -> dict:
    """One valid-looking scenario (a dict for :func:`fit_defaults`) from ``seed``; with
    ``sharp`` its rectangles' and polygons' corners sharp (``corner_radius = 0``, as a file
    without the key makes them)."""
    rng = np.random.default_rng(seed)
    kinds = ["ellipse", "rectangle", "polygon", "two"]
    kind = kinds[seed % len(kinds)]
    c = rng.uniform(-0.3, 0.3, 2)
    size = float(rng.uniform(0.8, 1.3))
    ang = float(rng.uniform(0.0, math.pi))
    if kind == "ellipse":
        region = {"kind": "ellipse", "center": c.tolist(),
                  "semi_axes": [size, size / float(rng.uniform(1.0, 5.0))], "angle": ang}
    elif kind == "rectangle":
        w, h = 2 * size, 2 * size * float(rng.uniform(0.5, 1.0))
        region = {"kind": "rectangle", "center": c.tolist(), "size": [w, h], "angle": ang,
                  "corner_radius": float(rng.uniform(0.0, 0.5)) * min(w, h) / 2}
    elif kind == "polygon":
        region = _polygon(rng, c, size)
    if kind == "two":
        regions = [{"kind": "disk", "center": [-2.4, 0.0], "radius": float(rng.uniform(0.5, 0.7))},
                   {"kind": "ellipse", "center": [2.4, 0.0],
                    "semi_axes": [0.7, 0.7 / float(rng.uniform(1.0, 1.6))], "angle": ang}]
        path = {"kind": "lemniscate", "half_width": 3.8, "rate": 0.22, "others": "heading"}
    else:
        regions = [region]
        R = float(rng.uniform(2.6, 3.4))
        if seed % 3 == 0:
            path = {"kind": "circle", "center": [0.0, 0.0], "radius": R, "rate": 0.35,
                    "others": "polar-angle"}
        else:
            k = int(rng.integers(4, 9))
            pts = [[R * math.cos(2 * math.pi * i / k) * float(rng.uniform(0.95, 1.05)),
                    R * math.sin(2 * math.pi * i / k) * float(rng.uniform(0.95, 1.05))]
                   for i in range(k)]
            path = {"kind": "waypoints", "points": pts, "speed": float(rng.uniform(0.8, 1.3)),
                    "closed": True, "others": "heading"}
        if seed % 5 == 1:       # moving, its route with it
            regions[0]["motion"] = {"kind": "linear",
                                    "velocity": [float(rng.uniform(-0.2, 0.2)), 0.0]}
            path.update(frame="region", others="heading")
    if sharp:
        for r in regions:
            if r["kind"] in ("rectangle", "polygon"):
                r["corner_radius"] = 0.0
    data = {"name": f"fuzz-{seed}", "path": path}
    if seed % 2:            # the vehicle at the region's centre, the estimate 0.1 m off
        start = regions[0].get("center") or np.mean(regions[0]["vertices"], axis=0).tolist()
        data["system"] = {"x0": [start[0] + 0.05, start[1], 0.0],
                          "xhat0": [start[0] + 0.1, start[1] + 0.05, 0.2]}
    if len(regions) > 1:
        data["regions"] = regions
    else:
        data["region"] = regions[0]
    return data


def scenario(seed: int, sharp: bool = False):
    """The seed's scenario (paper-simulation's vehicle and bounds), or ``None`` where the
    scenario's checks refuse the draw."""
    try:
        return fit_defaults(geometry(seed, sharp), BUILTIN_SCENARIOS["paper-simulation"]())
    except ScenarioError:
        return None


def valid_seeds(count: int = 40) -> list:
    """The first ``count`` seeds whose draws are valid scenarios."""
    seeds, seed = [], 0
    while len(seeds) < count:
        if scenario(seed) is not None:
            seeds.append(seed)
        seed += 1
    return seeds


@dataclass(frozen=True)
class Outcome:
    """How one geometry ended.

    Attributes
    ----------
    kind : {"certified", "infeasible", "failed", "invalid"}
        A certified NLP plan and a closed loop without violations; a typed infeasibility
        with numbers; anything else; a draw the scenario's checks refuse.
    message : str
        The reason (empty when certified).
    family : str
        The NLP family that ran.
    fallbacks : int
        Switches of the closed loop flown by the safety net.
    """

    kind: str
    message: str = ""
    family: str = ""
    fallbacks: int = 0

    def __str__(self) -> str:
        tail = f", {self.fallbacks} fallbacks" if self.fallbacks else ""
        return f"{self.kind} ({self.family}{tail}){': ' + self.message if self.message else ''}"


LOOP = 4.0
"""The closed loop's mission (s): the first stable phase, an exit and the first switches."""


def outcome(seed: int, duration: float = LOOP) -> Outcome:
    """The seed's geometry through ``plan`` and a closed loop of ``duration`` s
    (module docstring).

    Examples
    --------
    >>> out = outcome(9, duration=2.0)
    >>> out.kind, out.family
    ('certified', 'optimal')
    """
    sc = scenario(seed)
    if sc is None:
        return Outcome("invalid")
    family = as_problem(sc).default_transitions
    fallbacks = []
    try:
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")
            p = planner.plan(sc, design="nlp", cycles=1, vmax=VMAX, amax=AMAX,
                             on_failure="error")
            if not p.certificate.passed:
                return Outcome("failed", f"not certified: {p.certificate.failures[0]}", family)
            opts = NlpOptions(transitions=family, on_failure="fallback")

            def policy(s):
                pol = planner.NlpPolicy(s, opts, vmax=VMAX, amax=AMAX)
                fallbacks.append(pol)
                return pol

            log, = simulate(sc, policy, seeds=[0], duration=duration)
    except PlanningError as exc:
        if exc.kind != "infeasible" or not re.search(r"\d", str(exc)):
            return Outcome("failed", f"{exc.kind.value}: {exc}", family)
        return Outcome("infeasible", str(exc), family)
    n = sum(len(pol.fallbacks) for pol in fallbacks)
    v = violations(log, sc)
    if v.total:
        return Outcome("failed", str(v), family, n)
    return Outcome("certified", "", family, n)


@dataclass(frozen=True)
class OfflineOutcome:
    """How a seed's offline plan of several cycles ended.

    Attributes
    ----------
    kind : str
        ``"certified"``, ``"infeasible"`` (a typed error naming its numbers) or ``"failed"``.
    status : str
        The plan's solver status (``"Receding_Horizon"``: laid cycle by cycle), else ``""``.
    share : float
        Its planned on-path share (``nan`` without a plan).
    attempts : tuple of str
        The ladder's attempts.
    """

    kind: str
    status: str = ""
    share: float = math.nan
    attempts: tuple = ()

    def __str__(self) -> str:
        head = f"{self.kind} {self.status} {self.share:.4f}" if self.status else self.kind
        return f"{head} [{'; '.join(self.attempts)}]"


def offline_outcome(seed: int, cycles: int) -> OfflineOutcome:
    """The seed's offline plan of ``cycles`` cycles from the initial errors, with its
    geometry's family (:func:`planner.nlp.plan_offline`, the fuzz's limits).

    Examples
    --------
    >>> str(offline_outcome(9, 1)).startswith("certified Solve_Succeeded")
    True
    """
    from planner.nlp import plan_offline

    sc = scenario(seed)
    if sc is None:
        return OfflineOutcome("invalid")
    family = as_problem(sc).default_transitions
    try:
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")
            off = plan_offline(sc, cycles=cycles, options=NlpOptions(transitions=family),
                               vmax=VMAX, amax=AMAX)
    except PlanningError as exc:
        kind = "infeasible" if exc.kind == "infeasible" else "failed"
        return OfflineOutcome(kind, attempts=(str(exc).splitlines()[0][:200],))
    kind = "certified" if off.certificate.passed else "failed"
    return OfflineOutcome(kind, off.solution.status, off.solution.share,
                          tuple(str(a) for a in off.attempts))


@dataclass(frozen=True)
class PlanOutcome:
    """The seed's one-cycle plan from the initial errors (``outcome``'s first step) and its
    solves.

    Attributes
    ----------
    kind : str
        ``"certified"``, ``"infeasible"`` (a typed error naming its numbers), ``"failed"`` or
        ``"invalid"``.
    share : float
        Its planned on-path share (``nan`` without a plan).
    iterations, at_limit, solves : int
        IPOPT iterations over every rung, the solves that ended at the iteration limit, the
        solves.
    """

    kind: str
    share: float = math.nan
    iterations: int = 0
    at_limit: int = 0
    solves: int = 0

    def __str__(self) -> str:
        return (f"{self.kind} share {self.share:.4f}, {self.iterations} iterations in "
                f"{self.solves} solves, {self.at_limit} at the iteration limit")


def plan_outcome(seed: int, sharp: bool = False) -> PlanOutcome:
    """``planner.plan(sc, design="nlp", cycles=1)`` of the seed's geometry (``sharp``: its
    polygons' corners sharp), its solves recorded.

    Examples
    --------
    >>> plan_outcome(9).kind
    'certified'
    """
    from planner.nlp import record_solves

    sc = scenario(seed, sharp)
    if sc is None:
        return PlanOutcome("invalid")
    kind, share = "failed", math.nan
    with record_solves() as rec, warnings.catch_warnings():
        warnings.simplefilter("ignore")
        try:
            p = planner.plan(sc, design="nlp", cycles=1, vmax=VMAX, amax=AMAX,
                             on_failure="error")
            kind = "certified" if p.certificate.passed else "failed"
            share = p.on_path_share
        except PlanningError as exc:
            kind = "infeasible" if exc.kind == "infeasible" else "failed"
    records = rec.records
    return PlanOutcome(kind, share, sum(r.iterations for r in records),
                       sum(r.status == "Maximum_Iterations_Exceeded" for r in records),
                       len(records))


def main(argv=None) -> int:
    """Print each seed's outcome, the tally and the fallback share; exit 1 when any failed.
    With ``--offline CYCLES``: each seed's offline plan of that many cycles instead."""
    import argparse
    import collections
    import time

    ap = argparse.ArgumentParser(prog="python -m benchmarks.optimal_fuzz",
                                 description=__doc__.splitlines()[0])
    ap.add_argument("count", nargs="?", type=int, default=COUNT, help="valid seeds")
    ap.add_argument("--offline", type=int, metavar="CYCLES",
                    help="the offline plan of CYCLES cycles only, per seed")
    ap.add_argument("--seeds", help="these seeds (comma-separated) instead of the first COUNT "
                                    "valid ones")
    ap.add_argument("--plan", action="store_true",
                    help="the one-cycle plan only, per seed, with its solves' iterations")
    ap.add_argument("--sharp", action="store_true",
                    help="the rectangles' and polygons' corners sharp (with --plan)")
    args = ap.parse_args(argv)
    seeds = ([int(s) for s in args.seeds.split(",")] if args.seeds
             else valid_seeds(args.count))
    tally, flown = collections.Counter(), 0
    t0 = time.process_time()
    if args.plan:
        totals = collections.Counter()
        for seed in seeds:
            t = time.process_time()
            out = plan_outcome(seed, args.sharp)
            tally[out.kind] += 1
            totals.update(iterations=out.iterations, at_limit=out.at_limit)
            print(f"seed {seed:3d} ({time.process_time() - t:5.1f} s): {out}", flush=True)
        print(", ".join(f"{k} {v}" for k, v in sorted(tally.items()))
              + f"; {totals['iterations']} iterations, {totals['at_limit']} at the iteration "
              f"limit; {time.process_time() - t0:.1f} s of CPU")
        return 1 if tally["failed"] else 0
    if args.offline is not None:
        for seed in seeds:
            t = time.process_time()
            out = offline_outcome(seed, args.offline)
            tally[out.kind] += 1
            print(f"seed {seed:3d} ({time.process_time() - t:5.1f} s): {str(out)[:300]}",
                  flush=True)
        print(", ".join(f"{k} {v}" for k, v in sorted(tally.items()))
              + f"; {time.process_time() - t0:.0f} s of CPU")
        return 1 if tally["failed"] else 0
    for seed in seeds:
        t = time.process_time()
        out = outcome(seed)
        tally[out.kind] += 1
        flown += out.fallbacks > 0
        print(f"seed {seed:3d} ({time.process_time() - t:5.1f} s): {str(out)[:240]}", flush=True)
    print(", ".join(f"{k} {v}" for k, v in sorted(tally.items()))
          + f"; closed loops with a fallback: {flown} of {args.count}"
          + f"; {time.process_time() - t0:.0f} s of CPU")
    return 1 if tally["failed"] else 0


if __name__ == "__main__":
    raise SystemExit(main())
