"""Knife edges: the product's own solves, re-solved from starts 1e-9 apart, end the same.

A solve whose outcome turns on the last bits of its start converges on one processor and not
on another (issue 19: the 9-phase cold solve ended after 500 IPOPT iterations on one machine
and converged on another). Here every family's programs, online and offline, on the built-in
scenarios, are recorded as the product solves them (the ladder's starts: cold, a guess, a warm
start with multipliers), then solved again from that start multiplied elementwise by
``1 + 1e-9 N(0, 1)`` under three fixed seeds. Each must end with the same outcome (IPOPT's
status, where ``Solve_Succeeded`` and ``Solved_To_Acceptable_Level`` are both "converged") and,
when it converged, the same share within ``SHARE_TOL``.

``SHARE_TOL`` is 1e-6 for every family but ``free``, whose program has distinct local optima
2.3e-5 to 3.2e-5 apart in share (measured: 0.4435111 and 0.4435428 from one exit state): a
start 1e-9 away may reach either, and both are certified. Its tolerance is 1e-4 there; a
different basin beyond that, or a solve that stops converging, still fails the test.
"""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest

from planner.nlp import NlpOptions, NlpPolicy, plan_offline
from planner.nlp.plane import PlaneProgram
from planner.nlp.program import ExcursionProgram
from planner.problem import as_problem
from sim import simulate

VMAX, AMAX = 5.54, 37.6
RELATIVE = 1e-9
SEEDS = (0, 1, 2)
SHARE_TOL = {"free": 1e-4}
CONVERGED = {"Solve_Succeeded", "Solved_To_Acceptable_Level"}


class _Enough(Exception):
    """Raised by the recorder once it holds enough solves: the flow stops there."""


def recorded_solves(flow, limit: int) -> list:
    """The first ``limit`` program solves that ``flow()`` makes, as ``(program, args, kwargs,
    solution)``."""
    calls = []
    originals = {cls: cls.solve for cls in (ExcursionProgram, PlaneProgram)}

    def recording(solve):
        def wrapped(self, *args, **kwargs):
            sol = solve(self, *args, **kwargs)
            calls.append((self, args, kwargs, sol))
            if len(calls) >= limit:
                raise _Enough
            return sol
        return wrapped

    for cls, solve in originals.items():
        cls.solve = recording(solve)
    try:
        flow()
    except _Enough:
        pass
    finally:
        for cls, solve in originals.items():
            cls.solve = solve
    return calls


def start_kind(kwargs) -> str:
    if kwargs.get("warm") is not None:
        return "warm"
    return "guess" if kwargs.get("guess") is not None else "cold"


def perturbed(prog, args, kwargs, rng) -> dict:
    """The same solve's arguments, its start multiplied by ``1 + 1e-9 N(0, 1)``."""
    kwargs = dict(kwargs)
    if kwargs.get("warm") is not None:
        w = kwargs["warm"]
        kwargs["warm"] = dataclasses.replace(
            w, x=w.x * (1.0 + RELATIVE * rng.standard_normal(w.x.size)))
    else:
        x0 = kwargs["guess"] if kwargs.get("guess") is not None else prog.initial_guess(*args)
        kwargs["guess"] = x0 * (1.0 + RELATIVE * rng.standard_normal(x0.size))
    return kwargs


def outcome(status: str) -> str:
    return "converged" if status in CONVERGED else status


def knife_edges(calls, per_kind: int = 1) -> list:
    """The recorded solves (the first ``per_kind`` of each program and start kind) whose
    perturbed re-solves end otherwise; ``[]`` when none."""
    seen, found = {}, []
    for prog, args, kwargs, sol in calls:
        key = (prog.pattern, start_kind(kwargs))
        if seen.get(key, 0) >= per_kind:
            continue
        seen[key] = seen.get(key, 0) + 1
        tol = SHARE_TOL.get(prog.options.transitions, 1e-6)
        for seed in SEEDS:
            again = prog.solve(*args, **perturbed(prog, args, kwargs,
                                                  np.random.default_rng(seed)))
            same = outcome(again.status) == outcome(sol.status) and (
                outcome(sol.status) != "converged" or abs(again.share - sol.share) <= tol)
            if not same:
                found.append((key, seed, sol.status, sol.share, again.status, again.share))
    return found


def offline_then_online(scenario, options, duration, *, start="initial", cycles=2):
    def flow():
        plan_offline(scenario, cycles=cycles, options=options, vmax=VMAX, amax=AMAX,
                     start=start)
        sc = as_problem(scenario).scenario.replace(simulation__duration=duration)
        simulate(sc, lambda s: NlpPolicy(s, options, vmax=VMAX, amax=AMAX), seeds=[0])
    return flow


class _EdgeProgram:
    """A program whose solve turns on the last bits of its start: converged to 0.5 from the
    exact guess, else (``status``, ``share``)."""

    pattern = "XS"
    options = NlpOptions()

    def __init__(self, status, share):
        self.status, self.share = status, share

    def initial_guess(self, *args):
        return np.ones(4)

    def solve(self, *args, guess=None, **kwargs):
        exact = guess is None or np.array_equal(guess, np.ones(4))
        status, share = ("Solve_Succeeded", 0.5) if exact else (self.status, self.share)
        return type("Solution", (), {"status": status, "share": share})()


@pytest.mark.parametrize("status, share, edge", [
    ("Maximum_Iterations_Exceeded", 0.5, True),       # stops converging
    ("Solve_Succeeded", 0.5 + 2e-6, True),            # another optimum
    ("Solved_To_Acceptable_Level", 0.5 + 1e-7, False),  # the same, converged
])
def test_the_check_finds_an_edge_in_the_status_or_the_optimum(status, share, edge):
    prog = _EdgeProgram(status, share)
    calls = [(prog, (0.0, 0.0, 0.01, 0.02), {}, prog.solve())]
    assert bool(knife_edges(calls)) is edge


@pytest.mark.slow
@pytest.mark.parametrize("scenario, transitions, duration", [
    ("paper-simulation", None, 8.0),
    ("paper-simulation", "quintic", 6.0),
    ("paper-simulation", "free", 6.0),
    ("paper-experiment", None, 25.0),
])
def test_blend_families_solve_alike_from_starts_1e9_apart(scenario, transitions, duration):
    options = NlpOptions(transitions=transitions) if transitions else NlpOptions()
    calls = recorded_solves(offline_then_online(scenario, options, duration), limit=10)
    kinds = {start_kind(kw) for _, _, kw, _ in calls}
    assert {"cold", "warm"} <= kinds, kinds          # the online loop's warm solves are in
    assert knife_edges(calls) == []


@pytest.mark.slow
@pytest.mark.parametrize("scenario, limit", [("paper-simulation", 5), ("mocap-rectangle", 2)])
def test_the_optimal_family_solves_alike_from_starts_1e9_apart(scenario, limit):
    options = NlpOptions(transitions="optimal")

    def flow():
        if scenario == "paper-simulation":
            plan_offline(scenario, cycles=2, options=options, vmax=VMAX, amax=AMAX,
                         start="exit")
        sc = as_problem(scenario).scenario.replace(simulation__duration=6.0)
        simulate(sc, lambda s: NlpPolicy(s, options, vmax=VMAX, amax=AMAX), seeds=[0])

    calls = recorded_solves(flow, limit=limit)
    assert len(calls) == limit
    assert knife_edges(calls) == []
