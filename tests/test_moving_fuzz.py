"""Fuzzing a moving region: random valid motions of a feedback disk, each ending certified with
0 violations for both designs, or in a typed infeasibility (a scenario error, exit 2; a
planning error, exit 3) -- never anything else."""

import math

import numpy as np
import pytest

import sim
from planner.policy import PlanningError
from planner.problem import as_problem
from planner.scenario import Motion, ScenarioError, load_scenario
from planner.smootherstep import SmootherstepPolicy

DURATION = 10.0


def _draw(rng):
    """A random motion of paper-simulation's disk (radius 1) and a path that stays clear of it:
    a world circle about a circle motion's orbit, else a circle written in the region's frame.
    Region speeds up to 0.6 m/s, spins up to 0.15 rad/s (a disk's spin changes nothing of its
    shape but moves its frame)."""
    kind = rng.choice(["circle", "linear", "lemniscate", "waypoints"])
    spin = float(rng.uniform(-0.15, 0.15))
    speed = float(rng.uniform(0.05, 0.6))
    if kind == "circle":
        radius = float(rng.uniform(0.2, 1.5))
        motion = {"kind": "circle", "radius": radius, "rate": speed / radius,
                  "phase": float(rng.uniform(0, 2 * math.pi)), "spin": spin}
        path = {"path.radius": 1.0 + radius + float(rng.uniform(0.8, 1.4)),
                "path.rate": float(rng.choice([-1, 1]) * rng.uniform(0.25, 0.45))}
        frame = "world"
    else:
        if kind == "linear":
            ang = rng.uniform(0, 2 * math.pi)
            motion = {"kind": "linear", "velocity": [speed * math.cos(ang), speed * math.sin(ang)]}
        elif kind == "lemniscate":
            hw = float(rng.uniform(0.5, 2.0))
            motion = {"kind": "lemniscate", "half_width": hw, "rate": speed / hw,
                      "angle": float(rng.uniform(0, math.pi))}
        else:
            pts = rng.uniform(-2.0, 2.0, (4, 2))
            motion = {"kind": "waypoints", "points": pts.tolist(), "speed": speed}
        motion["spin"] = spin
        path = {"path.radius": float(rng.uniform(1.8, 2.4)),
                "path.rate": float(rng.choice([-1, 1]) * rng.uniform(0.25, 0.45))}
        frame = "region"
    # the start where paper-simulation's is, relative to the region where it is at t = 0, and
    # the reference's third component constant (paper-simulation's polar angle is a world one)
    c0 = Motion(**{k: tuple(map(tuple, v)) if k == "points" else
                   (tuple(v) if k == "velocity" else v)
                   for k, v in motion.items()}).build().translation(0.0)[0]
    start = {"system.x0": [0.1 + c0[0], 0.2 + c0[1], 0.0],
             "system.xhat0": [0.2 + c0[0], 0.3 + c0[1], 0.5235987755982988]}
    return {"region.motion": motion, "path.frame": frame, "path.others": [0.0], **path, **start}


@pytest.mark.slow
@pytest.mark.parametrize("seed", [11, 12, 13, 21])    # circle, lemniscate, waypoints, linear
def test_random_motions_end_certified_or_typed(seed):
    from dwellplan.report import like_for_like_limits
    from planner.nlp import NlpPolicy

    rng = np.random.default_rng(seed)
    changes = _draw(rng)
    try:
        sc = load_scenario("paper-simulation").replace(changes)
    except ScenarioError as exc:        # typed: the command's exit 2
        assert str(exc).count("\n") == 0
        return
    pb = as_problem(sc)
    paper = sim.simulate(pb, SmootherstepPolicy, seeds=[seed], duration=DURATION)
    assert sim.average_figures(paper, pb).violations == 0
    lim = like_for_like_limits(pb, duration=DURATION)
    pols = []

    def make(p):
        pols.append(NlpPolicy(p, vmax=lim.speed, amax=lim.accel))
        return pols[-1]

    try:
        logs = sim.simulate(pb, make, seeds=[seed], duration=DURATION)
    except PlanningError:               # typed: the command's exit 3
        return
    f = sim.average_figures(logs, pb)
    assert f.violations == 0, changes
    assert pols[0].certificates and all(c.passed for c in pols[0].certificates), changes
