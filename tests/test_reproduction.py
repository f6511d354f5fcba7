"""Reproduction of the paper's Section VII simulation, and the experiment scenario running."""

import numpy as np
import pytest

from dwellplan import studies
from planner import SmootherstepPolicy
from sim import simulate
from sim.metrics import average_figures, violations


@pytest.fixture(scope="module")
def runs():
    from planner import load_scenario

    sc = load_scenario("paper-simulation")
    return sc, simulate(sc, SmootherstepPolicy, seeds=range(5))


def test_average_max_dwell_matches_paper(runs):
    sc, logs = runs
    f = average_figures(logs, sc)
    paper = studies.paper_results()
    assert paper["simulation"]["avg_max_dwell_s"] == 2.16
    assert f.avg_max_dwell_s == pytest.approx(paper["simulation"]["avg_max_dwell_s"], abs=0.04)


def test_z_stays_below_09_and_ends_stable_phases_below_002(runs):
    sc, logs = runs
    for log in logs:
        assert log.z.max() < 0.9
        ends = [r.t0 + r.duration for r in log.policy.schedule
                if r.kind == "stable" and r.t0 + r.duration < log.t[-1]]
        assert len(ends) >= 10
        for te in ends:
            assert log.z[int(round(te / 1e-3))] <= 0.02


def test_no_violation_of_the_paper_guarantees(runs):
    sc, logs = runs
    for log in logs:
        assert violations(log, sc).total == 0


def test_paper_experiment_runs_with_appendix_bound(paper_exp):
    assert paper_exp.bounds.method == "single-integrator"
    assert paper_exp.gains.observer == "high-gain"
    logs = simulate(paper_exp, SmootherstepPolicy, seeds=[0], dt=5e-3)
    f = average_figures(logs, paper_exp)
    # order of magnitude of the paper's table (19.85 s max, 3.31 s min dwell)
    assert 10.0 < f.avg_max_dwell_s < 18.3
    assert paper_exp.design.alpha <= f.avg_min_dwell_s < 10.0
    assert f.violations == 0
    assert np.isfinite(f.max_V) and f.max_V < paper_exp.bounds.V_M
