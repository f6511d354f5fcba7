"""Fuzzing: valid random scenarios give a certified plan that holds, or a typed PlanningError;
any TOML-shaped input gives a scenario or one line."""

import math
import os

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

import planner
from planner.plan import PlaybackPolicy
from planner.policy import PlanningError
from planner.scenario import ScenarioError, scenario_from_dict
from sim import simulate
from sim.metrics import figures, violations

MAX_EXAMPLES = int(os.environ.get("DWELLPLAN_FUZZ_EXAMPLES", "18"))

def scenario_data(f, choose):
    """Valid scenarios over gains, bounds, radii, rates and limits (a dict for scenario_from_dict).

    Every draw satisfies the cross-field conditions by construction: the path outside F, the
    cushion and the initial state inside, ``k2 > c``, limits above the path's own speed and
    acceleration, ``V_T < V_M``. The path may lie closer to F than the largest position error
    the bounds allow (``e_max = 2 sqrt(V_M)``): the certificate's fifth condition (certainly
    outside F while on the path) keeps the true state from touching F there.
    """
    c = f(0.0, 1.0)
    R = f(0.6, 2.0)
    off = f(0.0, 0.3)
    e_max = f(0.5, 1.1) * R
    Rp = R + off + f(0.05, e_max + 2.0)   # the path's closest point: near F or far
    rate = f(0.15, 1.0) * choose([1.0, -1.0])
    e_min = f(0.01, 0.06)
    cushion = f(0.5, 0.95) * R
    ang = f(0.0, 2 * math.pi)
    r0 = f(0.0, 0.5) * R
    phase = f(-3.0, 3.0)   # the heading starts near the path's polar angle, as in the paper
    x0 = [r0 * math.cos(ang), r0 * math.sin(ang), phase + f(-0.3, 0.3)]
    xhat0 = [x0[0] + f(-0.1, 0.1), x0[1] + f(-0.1, 0.1), x0[2] + f(-0.3, 0.3)]
    data = {
        "name": "fuzz",
        "system": {"A": c, "x0": x0, "xhat0": xhat0},
        "disturbance": {"kind": "uniform", "low": 0.0, "high": f(0.005, 0.08)},
        "gains": {"k1": f(1.0, 8.0), "k2": c + f(0.5, 7.0)},
        "bounds": {"e_max": e_max, "e_min": e_min,
                   "method": choose(["paper", "tight"])},
        "region": {"radius": R},
        "path": {"radius": Rp, "center": [off, 0.0], "rate": rate,
                 "phase": phase},
        "design": {"cushion": cushion, "exit_depth": f(0.0, 0.3) * R},
    }
    if choose([False, True]):
        speed = abs(rate) * Rp
        accel = rate ** 2 * Rp
        data["limits"] = {"speed": speed * f(1.5, 8.0), "accel": max(accel * 2.0, f(5.0, 60.0))}
    return data



def seeded(seed: int) -> dict:
    """A scenario from a seeded generator: the same in every process, whatever else it
    imported (Hypothesis's derandomized examples were not: they changed with the test
    modules run before them in the same process)."""
    rng = np.random.default_rng(seed)
    return scenario_data(lambda lo, hi: float(rng.uniform(lo, hi)),
                         lambda options: options[int(rng.integers(len(options)))])


PAPER_LIKE = {"name": "fuzz-paper", "limits": {"speed": 5.54, "accel": 37.6}}
TIGHT_LIMITS = {"name": "fuzz-infeasible", "limits": {"speed": 1.3, "accel": 1.0}}
NEAR_PATH = {"name": "fuzz-near-path",
             "system": {"A": 0.0, "x0": [0, 0, 0], "xhat0": [1e-38, 0, 0]},
             "disturbance": {"high": 0.006575407294733733},
             "gains": {"k1": 1.0, "k2": 5.60809580889114},
             "bounds": {"e_max": 1.370609590519859, "e_min": 0.011871374717076912,
                        "method": "paper"},
             "region": {"radius": 1.5813413224120962},
             "path": {"radius": 1.9146746557454295, "rate": 0.5, "phase": 0.0},
             "design": {"cushion": 0.7906706612060481, "exit_depth": 0.0}}


CERTIFY_FLOOR = 0.8
"""Least share of the fuzzed scenarios that must give a certified plan (measured on seeds 0 to
17: 17 of 18; seed 16 is infeasible, with a typed error naming the initial errors and the
cushion)."""

SAMPLED = "certified; the 1 ms loop exits early, the 0.25 ms loop does not"
"""The outcome of a certified plan whose closed loop sampled at 1 ms shows an early exit that
vanishes at a quarter of the step: the guarantee is the continuous-time one, and the sampled
sliding-mode observer leaves an ``O(dt)`` error floor (``||e2||`` near ``dbar dt``, and a drift
of ``e1`` from ``exp(-k1 t)``) that a tiny ``V_T`` can exceed (seed 13: ``V_T = 2.6e-5``, the
least ``V`` of its first stay 0.75 % above it; docs/DESIGN.md, section 4)."""

MAX_SAMPLED = 1
"""Most such scenarios allowed (measured: 1 of 18, seed 13)."""


def outcome(data) -> str:
    """``"certified"`` (and its closed loop checked), or the kind of the typed PlanningError."""
    try:
        sc = scenario_from_dict(data)
    except ScenarioError as exc:  # the strategy builds valid scenarios only
        raise AssertionError(f"the strategy drew an invalid scenario: {exc}") from None
    try:
        p = planner.plan(sc, "nlp", cycles=2)
    except PlanningError as exc:
        assert exc.kind in ("infeasible", "solver")
        msg = str(exc)
        assert msg and "\n" not in msg and len(msg) < 2000
        return exc.kind.value
    assert p.certificate.passed, p.certificate.failures
    assert p.solver.success
    assert np.isfinite(p.duration) and p.duration > 0
    log, = simulate(sc, lambda s: PlaybackPolicy(s, p), disturbance="adversarial",
                    duration=p.duration)
    fig = figures(log, sc)
    if fig.violations and violations(log, sc).V_M == 0:
        # an early exit of the sampled loop: it must vanish at a quarter of the step
        fine = scenario_from_dict({**data, "simulation": {
            **data.get("simulation", {}), "dt": sc.simulation.dt / 4}})
        log, = simulate(fine, lambda s: PlaybackPolicy(s, p), disturbance="adversarial",
                        duration=p.duration)
        assert figures(log, fine).violations == 0, (violations(log, fine), data)
        return SAMPLED
    assert fig.violations == 0, (violations(log, sc), data)
    if data.get("name") == "fuzz-paper":
        assert fig.max_V <= sc.bounds.V_M
    return "certified"


def test_known_examples_give_their_outcome():
    assert outcome(PAPER_LIKE) == "certified"      # feasible: it must certify
    assert outcome(TIGHT_LIMITS) == "infeasible"   # limits too low: named as infeasible


@pytest.mark.slow   # 5 s: its plan and closed loop are the longest of the three
def test_a_path_nearer_f_than_e_max_gives_its_outcome():
    # a path nearer F than e_max: once certified with 316 early exits
    assert outcome(NEAR_PATH) in ("certified", "infeasible")


@pytest.mark.slow
def test_random_scenarios_give_certified_plans_or_typed_errors():
    """Each of MAX_EXAMPLES seeded random scenarios gives a certified plan whose closed loop
    holds, or a typed error; and enough of them certify that the test says something about
    the planner."""
    seen = [outcome(seeded(seed)) for seed in range(MAX_EXAMPLES)]
    assert seen.count(SAMPLED) <= MAX_SAMPLED, seen
    certified = seen.count("certified") + seen.count(SAMPLED)
    assert certified >= CERTIFY_FLOOR * len(seen), seen


def test_seeded_scenarios_are_valid_and_depend_on_their_seed_only():
    assert seeded(3) == seeded(3) != seeded(4)
    for seed in range(50):
        scenario_from_dict(seeded(seed))


# -- the validator itself: any TOML-shaped input gives a scenario or one ScenarioError line ---

_SECTION_KEYS = {
    "system": ["dim", "drift", "A", "position", "x0", "xhat0"],
    "disturbance": ["kind", "low", "high", "bound"],
    "gains": ["k1", "k2", "observer", "eps"],
    "bounds": ["V_M", "V_T", "method", "e_max", "e_min", "z_max", "z_min"],
    "region": ["kind", "center", "radius"],
    "path": ["kind", "center", "radius", "rate", "phase", "others"],
    "limits": ["speed", "accel"],
    "design": ["partition", "cushion", "alpha", "exit_depth", "v_cross", "cycles", "horizon"],
    "simulation": ["duration", "dt", "seed", "runs"],
}
_scalars = (st.none() | st.booleans() | st.integers(-10 ** 25, 10 ** 25)
            | st.floats(allow_nan=True, allow_infinity=True) | st.text(max_size=12)
            | st.sampled_from(["linear", "zero", "tight", "paper", "high-gain", "polar-angle"]))
_values = st.recursive(_scalars, lambda inner: st.lists(inner, max_size=4)
                       | st.dictionaries(st.text(max_size=6), inner, max_size=3), max_leaves=8)
_keys = st.sampled_from([k for ks in _SECTION_KEYS.values() for k in ks] + ["kk1", "name", ""])


@st.composite
def toml_like(draw):
    data = {}
    for sec in draw(st.lists(st.sampled_from(list(_SECTION_KEYS) + ["gainz"]), max_size=3)):
        if draw(st.integers(0, 9)) == 0:
            data[sec] = draw(_values)  # a section that is not a table
        else:
            data[sec] = draw(st.dictionaries(_keys, _values, max_size=3))
    if draw(st.booleans()):
        data[draw(_keys)] = draw(_values)
    return data


def validated(data) -> None:
    """A scenario, or one short ScenarioError line."""
    try:
        sc = scenario_from_dict(data)
    except ScenarioError as exc:
        msg = str(exc)
        assert msg and "\n" not in msg and len(msg) < 600, msg
        return
    assert sc.system.dim == len(sc.system.x0)


# 400 examples in all: 50 in the quick tier, 350 others in the full one (derandomized: each
# test draws its own fixed examples, seeded by the test)
@settings(max_examples=50, deadline=None, derandomize=True, database=None)
@given(toml_like())
def test_validator_never_raises_anything_but_one_line_scenario_errors(data):
    validated(data)


@pytest.mark.slow
@settings(max_examples=350, deadline=None, derandomize=True, database=None)
@given(toml_like())
def test_validator_never_raises_anything_but_one_line_scenario_errors_more_inputs(data):
    validated(data)
