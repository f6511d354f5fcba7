"""Knife edges: the product's own solves, re-solved from starts 1e-9 apart, end the same.

A solve whose outcome turns on the last bits of its start converges on one processor and not
on another (issue 19: the 9-phase cold solve ended after 500 IPOPT iterations on one machine
and converged on another). Here every family's programs, online and offline, on the built-in
scenarios, are recorded as the product solves them (:func:`planner.nlp.record_solves`; the
ladder's starts: cold, a guess, a warm start with multipliers), then solved again from that
start multiplied elementwise by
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

from planner.nlp import NlpOptions, NlpPolicy, SolveRecord, plan_offline, record_solves
from planner.problem import as_problem
from planner.scenario import BUILTIN_SCENARIOS, load_scenario
from planner.scenario.files import fit_defaults
from sim import simulate

VMAX, AMAX = 5.54, 37.6
RELATIVE = 1e-9
SEEDS = (0, 1, 2)
SHARE_TOL = {"free": 1e-4}
CONVERGED = {"Solve_Succeeded", "Solved_To_Acceptable_Level"}


class _Enough(Exception):
    """Raised once the recorder holds enough solves: the flow stops there."""


def recorded_solves(flow, limit: int) -> list[SolveRecord]:
    """The first ``limit`` program solves that ``flow()`` makes (:func:`record_solves`)."""
    def enough(record):
        if len(rec) >= limit:
            raise _Enough

    with record_solves(on_solve=enough) as rec:
        try:
            flow()
        except _Enough:
            pass
    return list(rec.records)


def perturbed(record: SolveRecord, rng) -> dict:
    """The start of a recorded solve multiplied by ``1 + 1e-9 N(0, 1)``: the keyword argument
    that replaces it."""
    w = record.kwargs.get("warm")
    if w is not None:
        return {"warm": dataclasses.replace(
            w, x=w.x * (1.0 + RELATIVE * rng.standard_normal(w.x.size)))}
    x0 = record.kwargs.get("guess")
    if x0 is None:
        x0 = record.program.initial_guess(*record.args)
    return {"guess": x0 * (1.0 + RELATIVE * rng.standard_normal(x0.size))}


def outcome(status: str) -> str:
    return "converged" if status in CONVERGED else status


def knife_edges(records, per_kind: int = 1) -> list:
    """The recorded solves (the first ``per_kind`` of each program and start kind) whose
    perturbed re-solves end otherwise; ``[]`` when none."""
    seen, found = {}, []
    for rec in records:
        key = (rec.program.pattern, rec.start)
        if seen.get(key, 0) >= per_kind:
            continue
        seen[key] = seen.get(key, 0) + 1
        tol = SHARE_TOL.get(rec.program.options.transitions, 1e-6)
        for seed in SEEDS:
            again = rec.solve_again(**perturbed(rec, np.random.default_rng(seed)))
            same = outcome(again.status) == outcome(rec.status) and (
                outcome(rec.status) != "converged" or abs(again.share - rec.share) <= tol)
            if not same:
                found.append((key, seed, rec.status, rec.share, again.status, again.share))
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
    record = SolveRecord(prog, (0.0, 0.0, 0.01, 0.02), {}, prog.solve(), 0.0, 0.0, "main")
    assert bool(knife_edges([record])) is edge


@pytest.mark.slow
@pytest.mark.parametrize("scenario, transitions, duration", [
    ("paper-simulation", None, 8.0),
    ("paper-simulation", "quintic", 6.0),
    ("paper-simulation", "free", 6.0),
    ("paper-experiment", None, 25.0),
])
def test_blend_families_solve_alike_from_starts_1e9_apart(scenario, transitions, duration):
    options = NlpOptions(transitions=transitions) if transitions else NlpOptions()
    records = recorded_solves(offline_then_online(scenario, options, duration), limit=10)
    kinds = {rec.start for rec in records}
    assert {"cold", "warm"} <= kinds, kinds          # the online loop's warm solves are in
    assert knife_edges(records) == []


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

    records = recorded_solves(flow, limit=limit)
    assert len(records) == limit
    assert knife_edges(records) == []


_AROUND = {"name": "knife-edge", "system": {"x0": [0.0, 0.0, 0.0], "xhat0": [0.05, 0.05, 0.0]},
           "path": {"kind": "circle", "radius": 2.0}}
_PENTAGON = [[1.1 * np.cos(a), 1.1 * np.sin(a)] for a in 0.3 + 2 * np.pi * np.arange(5) / 5]
REGION_KINDS = {
    "disk": {"kind": "disk", "center": [0.0, 0.0], "radius": 1.0},
    "rounded rectangle": {"kind": "rectangle", "center": [0.0, 0.0], "size": [2.4, 1.6],
                          "corner_radius": 0.3},
    "rounded polygon": {"kind": "polygon", "vertices": _PENTAGON, "corner_radius": 0.2},
    "sharp rectangle": {"kind": "rectangle", "center": [0.0, 0.0], "size": [2.4, 1.6],
                        "angle": 0.4},
    "sharp polygon": {"kind": "polygon", "vertices": _PENTAGON},
    "ellipse": {"kind": "ellipse", "center": [0.0, 0.0], "semi_axes": [1.2, 0.7], "angle": 0.5},
}
"""One region of each kind inside a circle path of 2 m (the README's ellipse among them; the
polygons sharp too, as a file without ``corner_radius`` makes them), the file's other keys
fitted as ``optimize`` fits them (:func:`planner.scenario.files.fit_defaults`)."""


def _scenario(kind):
    if kind in BUILTIN_SCENARIOS:
        return load_scenario(kind)
    return fit_defaults(dict(_AROUND, region=REGION_KINDS[kind]),
                        BUILTIN_SCENARIOS["paper-simulation"]())


_SLOW = pytest.mark.slow    # about 3 s (the ellipse: 102 iterations), 5.5 s (convoy: its
#                            moving path's distance table is built first) and 2.5 s (the
#                            rounded rectangle and the rounded polygon) of CPU


@pytest.mark.parametrize("kind", ["disk", pytest.param("rounded rectangle", marks=_SLOW),
                                  pytest.param("rounded polygon", marks=_SLOW),
                                  pytest.param("sharp rectangle", marks=_SLOW),
                                  pytest.param("sharp polygon", marks=_SLOW),
                                  pytest.param("ellipse", marks=_SLOW), "carrier",
                                  pytest.param("convoy", marks=_SLOW)])
def test_the_optimal_familys_cold_solve_is_no_knife_edge_on_any_region_kind(kind):
    """The cold solve of one steady cycle (``plan_offline(start="exit")``) on each region kind
    and on both moving regions (carrier: a disk, convoy: a rounded rectangle, in their body
    frames) converges, and from starts 1e-9 apart ends the same."""
    options = NlpOptions(transitions="optimal")

    def flow():
        plan_offline(_scenario(kind), cycles=1, options=options, vmax=VMAX, amax=AMAX,
                     start="exit")

    records = recorded_solves(flow, limit=1)
    assert [r.start for r in records] == ["cold"]
    assert outcome(records[0].status) == "converged", records[0].status
    assert knife_edges(records) == []
