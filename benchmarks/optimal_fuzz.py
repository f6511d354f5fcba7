"""The optimal family on random valid geometries: ``python -m benchmarks.optimal_fuzz [COUNT]``.

A seeded generator draws :data:`COUNT` geometries: ellipses up to aspect ratio 5, rounded
rectangles, rounded convex polygons of 3 to 8 edges with corner radii from 0 to half the
inradius, unions of two, some of them moving; paths circles, lemniscates and closed waypoint
loops around them. Each is planned by ``planner.plan(sc, design="nlp")`` with the optimal
family (one steady cycle from the exit state) and flown by its online policy in a short closed
loop. Each must end in a certified NLP plan and a closed loop without violations, or in a typed
infeasibility (:class:`~planner.policy.PlanningError` of kind ``"infeasible"``) whose message
gives its numbers. A solver failure, an uncertified plan or a violation is a failure.

This is a measurement, not a test yet (issue 29): on 40 seeds it takes about 8 minutes of CPU,
and 16 of them fail today. ``python -m benchmarks.optimal_fuzz`` prints each seed's outcome
and the tally; tests/test_optimal_fuzz.py checks the generator.
"""

from __future__ import annotations

import math
import re
import warnings

import numpy as np
import planner
from planner.nlp import NlpOptions
from planner.policy import PlanningError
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


def geometry(seed: int) -> dict:
    """One valid-looking scenario (a dict for :func:`fit_defaults`) from ``seed``."""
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
    start = regions[0].get("center") or np.mean(regions[0]["vertices"], axis=0).tolist()
    data = {"name": f"fuzz-{seed}", "path": path,
            "system": {"x0": [start[0] + 0.05, start[1], 0.0],
                       "xhat0": [start[0] + 0.1, start[1] + 0.05, 0.2]}}
    if len(regions) > 1:
        data["regions"] = regions
    else:
        data["region"] = regions[0]
    return data


def outcome(seed: int) -> str:
    """``"certified"``, ``"invalid"`` (the generator's draw refused by the scenario's checks),
    ``"infeasible: ..."`` (typed, with numbers) or ``"failed: ..."`` (a solver failure, an
    uncertified plan, a violation, an infeasibility without numbers)."""
    try:
        sc = fit_defaults(geometry(seed), BUILTIN_SCENARIOS["paper-simulation"]())
    except ScenarioError:
        return "invalid"
    options = NlpOptions(transitions="optimal")
    try:
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")
            p = planner.plan(sc, design="nlp", cycles=1, start="exit", options=options,
                             vmax=VMAX, amax=AMAX, on_failure="error")
            if not p.certificate.passed:
                return f"failed: not certified: {p.certificate.failures[0]}"
            log, = simulate(sc, lambda s: planner.NlpPolicy(s, options, vmax=VMAX, amax=AMAX),
                            seeds=[0], duration=6.0)
    except PlanningError as exc:
        if exc.kind != "infeasible" or not re.search(r"\d", str(exc)):
            return f"failed: {exc.kind.value}: {exc}"
        return f"infeasible: {exc}"
    v = violations(log, sc)
    return "certified" if v.total == 0 else f"failed: {v}"


def main(argv=None) -> int:
    """Print each seed's outcome and the tally; exit 1 when any failed."""
    import argparse
    import collections
    import time

    ap = argparse.ArgumentParser(prog="python -m benchmarks.optimal_fuzz",
                                 description=__doc__.splitlines()[0])
    ap.add_argument("count", nargs="?", type=int, default=COUNT, help="seeds 0..COUNT-1")
    args = ap.parse_args(argv)
    tally = collections.Counter()
    t0 = time.process_time()
    for seed in range(args.count):
        out = outcome(seed)
        tally[out.split(":", 1)[0]] += 1
        print(f"seed {seed:3d}: {out[:200]}", flush=True)
    print(", ".join(f"{k} {v}" for k, v in sorted(tally.items()))
          + f"; {time.process_time() - t0:.0f} s of CPU")
    return 1 if tally["failed"] else 0


if __name__ == "__main__":
    raise SystemExit(main())
