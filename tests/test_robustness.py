"""Guards of the simulator and of validation, the thin-margin check, and the robustness study."""

import math
import re

import numpy as np
import pytest

import planner
import planner.scenario as scenario_module
from dwellplan.report import plan_margins, thin_margins
from planner import SmootherstepPolicy
from planner.plan import PlaybackPolicy
from planner.scenario import MAX_GAIN_STEP, MAX_STEPS, Scenario, ScenarioError
from sim import SimulationError, simulate
from sim.closed_loop import MAX_SAMPLES
from sim.robustness import EFFECTS, RobustnessRow, carry, format_table, robustness

LIMITS = {"speed": 5.54, "accel": 37.6}


@pytest.fixture(scope="module")
def nominal_plan():
    return planner.plan("paper-simulation", "smootherstep", cycles=1)


@pytest.fixture
def unchecked(monkeypatch):
    """Scenarios built without the cross-field conditions (to reach the simulator's guards)."""
    monkeypatch.setattr(Scenario, "_check_cross_fields", lambda self: None)


def test_validation_refuses_a_gain_the_fixed_step_cannot_follow(paper_sim):
    with pytest.raises(ScenarioError) as err:
        paper_sim.replace(gains__k1=2500.0)
    assert str(err.value).startswith("gains.k1 = 2500.0: k1 x simulation.dt = 2500 x 0.001 s "
                                     "= 2.5; at most 0.2 is allowed")
    ok = paper_sim.replace(gains__k1=MAX_GAIN_STEP / paper_sim.simulation.dt)
    assert ok.gains.k1 == pytest.approx(200.0)


def test_non_finite_state_stops_the_run_with_its_time(paper_sim, nominal_plan, unchecked):
    """k1 dt = 2.5: the discrete loop multiplies e1 by -1.5 each step and overflows."""
    sc = paper_sim.replace(gains__k1=2500.0)
    with pytest.raises(SimulationError) as err:
        simulate(sc, lambda s: PlaybackPolicy(s, nominal_plan), duration=4.0)
    m = re.fullmatch(r"non-finite state at t = (\d+\.\d+) s in run seed 0: the closed loop "
                     r"diverged", str(err.value))
    assert m, str(err.value)
    # |1.5|^k passes 1e308 near k = 1750 steps
    t_stop = float(m.group(1))
    assert t_stop > 1.0 and t_stop < 2.5


def test_the_documented_gain_step_limit_of_divergence(paper_sim, nominal_plan, unchecked):
    """Below 2 per step the loop stays bounded, above 2 it diverges (what validation says)."""
    ok, = simulate(paper_sim.replace(gains__k1=1900.0),
                   lambda s: PlaybackPolicy(s, nominal_plan), duration=3.0)
    assert np.all(np.isfinite(ok.x)) and ok.e1.max() < 1.0
    with pytest.raises(SimulationError, match="non-finite state"):
        simulate(paper_sim.replace(gains__k1=2100.0),
                 lambda s: PlaybackPolicy(s, nominal_plan), duration=12.0)


def test_memory_guard_refuses_before_running_with_its_estimate(paper_sim):
    made = []
    with pytest.raises(SimulationError) as err:
        simulate(paper_sim, lambda s: made.append(1), seeds=range(5000))
    msg = str(err.value)
    assert msg.startswith("simulation too large: 5000 runs x 30001 steps x 3 states would need "
                          "about ")
    gib = float(re.search(r"about (\d+\.\d) GiB", msg).group(1))
    assert gib == pytest.approx(5000 * 30001 * 3 * 24 / 2 ** 30, abs=0.05)
    assert 5000 * 30001 * 3 * 3 > MAX_SAMPLES and made == []
    with pytest.raises(SimulationError, match="simulation too large: 1 runs x 1000000001 steps"):
        simulate(paper_sim, SmootherstepPolicy, duration=1e6)


def test_validation_refuses_absurd_step_counts_with_the_estimate(paper_sim):
    with pytest.raises(ScenarioError) as err:
        paper_sim.replace(simulation__duration=1e5, simulation__dt=1e-6)
    assert str(err.value) == ("simulation.dt = 1e-06: with simulation.duration = 100000 s gives "
                              "1e+11 steps per run; at most 5e+07 steps are allowed (enlarge dt "
                              "or shorten the duration)")
    ok = paper_sim.replace(simulation__duration=MAX_STEPS * 1e-3)
    assert ok.simulation.duration == pytest.approx(5e4)


def test_scenario_limits_are_module_constants():
    assert scenario_module.MAX_STEPS == 5e7 and scenario_module.MAX_MAGNITUDE == 1e9
    assert scenario_module.MAX_GAIN_STEP < 2.0


def test_plan_margins_skip_the_approach_of_the_first_stable_phase():
    p = planner.plan("paper-simulation", "nlp", cycles=2, vmax=LIMITS["speed"],
                     amax=LIMITS["accel"])
    cert = p.certificate.margins
    m = plan_margins(p)
    # the certificate's inside margin includes the instant the state first becomes certainly
    # inside (about 0 by construction); the stable phases that start inside keep more
    assert m.inside >= cert.inside - 1e-12
    assert m.inside > 2e-3
    assert m.cushion == pytest.approx(cert.cushion)
    assert m.V_M_share == pytest.approx(cert.V_M / p.scenario.bounds.V_M)
    assert thin_margins(p) == []
    warn, = thin_margins(p, depth=1.0, vm_share=0.5)
    assert warn.startswith("nlp offline plan has thin certificate margins (V_M margin ")
    assert "inside margin" in warn and "cushion margin" in warn and "\n" not in warn


def test_uncertified_plan_is_reported(nominal_plan):
    warn, = thin_margins(nominal_plan)
    assert warn.startswith("smootherstep offline plan is not certified: condition ")


def test_robustness_study_finds_where_the_bound_breaks(paper_sim):
    rows = robustness(paper_sim, designs=["nlp"], effects={"disturbance_scale": [1.0, 1.5]},
                      seeds=[0], duration=6.0, limits=LIMITS)
    nominal, beyond = rows
    assert (nominal.design, nominal.effect, nominal.level) == ("nlp", "disturbance_scale", 1.0)
    assert nominal.holds and nominal.max_V_over_V_M < 1.0
    # 1.5 dbar against a plan sized to dbar: the errors outgrow the bounds, so V exceeds V_M or
    # the planner finds no certified phase from the measured errors (it refuses), and the
    # study says so
    assert not beyond.holds
    assert (beyond.V_M_violations >= 1 and beyond.max_V_over_V_M > 1.0) or (
        beyond.refused == 1 and "no certified plan" in beyond.reason)
    assert carry(rows) == {("nlp", "disturbance_scale"): 1.0}
    table = format_table(rows).splitlines()
    assert len(table) == 4 and table[2].startswith("| nlp | disturbance_scale | 1 | 0 (0/0/0)")


def test_robustness_counts_refusals_apart(paper_sim, monkeypatch):
    import sim.robustness as rob

    def refuse(sc, make, seeds, **kw):
        raise planner.PlanningError("no certified phase from the measured errors", "solver")
    monkeypatch.setattr(rob, "simulate", refuse)
    row, = robustness(paper_sim, designs=["smootherstep"], effects={"actuator_lag": [0.01]},
                      seeds=[0, 1], duration=2.0)
    assert (row.refused, row.runs, row.violations) == (2, 2, 0)
    assert math.isnan(row.max_V_over_V_M) and not row.holds
    assert row.reason == "no certified phase from the measured errors"
    assert carry([row]) == {("smootherstep", "actuator_lag"): None}


def test_robustness_rejects_unknown_effects_and_designs(paper_sim):
    with pytest.raises(ValueError, match="effect = 'wind'"):
        robustness(paper_sim, effects={"wind": [1.0]})
    with pytest.raises(ValueError, match="design = 'pid'"):
        robustness(paper_sim, designs=["pid"])
    assert all(levels[0] == {"actuator_lag": 0.0, "measurement_noise": 0.0,
                             "disturbance_scale": 1.0}[k] for k, levels in EFFECTS.items())


def test_rows_are_frozen():
    r = RobustnessRow("nlp", "actuator_lag", 0.0, 1, 0, 0, 0, 0, 0, 0.5, 0.4)
    with pytest.raises(AttributeError):
        r.level = 1.0
