"""The closed loop: true-state switching, step adequacy, batched runs equal single runs."""

import numpy as np
import pytest

from planner.problem import as_problem
from planner import SmootherstepPolicy
from sim import simulate
from sim.metrics import FIGURES, figures


def test_law_is_decided_by_the_true_state(paper_sim):
    log, = simulate(paper_sim, SmootherstepPolicy, duration=8.0)
    F = log.policy.geometry.region
    sd = F.signed_distance(log.x[:, :2])
    assert np.array_equal(log.inside, sd <= 0)
    # outside, the estimation error never decreases (predictor only); inside it may
    out = ~log.inside[:-1] & ~log.inside[1:]
    assert np.all(np.diff(log.e2)[out] > -1e-12)
    assert np.any(np.diff(log.e2)[log.inside[:-1] & log.inside[1:]] < 0)


def test_tight_bound_attained_in_closed_loop(paper_sim):
    """Adversarial disturbance outside F: ||e2|| follows the tight bound exactly."""
    log, = simulate(paper_sim, SmootherstepPolicy, duration=6.0, disturbance="adversarial")
    bm = as_problem(paper_sim).tight
    t_out = [tc for tc, k in log.crossings if k == "out"][0]
    t_in = [tc for tc, k in log.crossings if k == "in" and tc > t_out][0]
    k0, k1 = int(round(t_out / 1e-3)), int(round(t_in / 1e-3)) - 1
    s = log.t[k0:k1] - log.t[k0]
    assert log.e2[k0:k1] == pytest.approx(bm.tight_e2_out(log.e2[k0], s), rel=2e-3)


@pytest.mark.parametrize("kind", [
    "adversarial",                                   # the sliding mode's switching: quick
    pytest.param("none", marks=pytest.mark.slow)])   # the same code, no disturbance: 2-4 s
def test_halving_the_step_moves_figures_by_less_than_one_percent(paper_sim, kind):
    f = [figures(simulate(paper_sim, SmootherstepPolicy, duration=12.0, dt=dt,
                          disturbance=kind)[0], paper_sim) for dt in (1e-3, 5e-4)]
    for key in ("on_path_share", "avg_max_dwell_s", "avg_min_dwell_s", "max_V", "max_z_norm",
                "time_out_per_cycle_s", "time_in_per_cycle_s", "peak_speed", "peak_accel"):
        assert getattr(f[1], key) == pytest.approx(getattr(f[0], key), rel=0.01), key


def test_batched_runs_equal_single_runs(paper_sim):
    seeds = [3, 4, 5]
    batch = simulate(paper_sim, SmootherstepPolicy, seeds=seeds, duration=6.0)
    for seed, log in zip(seeds, batch):
        single, = simulate(paper_sim, SmootherstepPolicy, seeds=[seed], duration=6.0)
        assert np.array_equal(single.x, log.x)
        assert single.crossings == log.crossings


def test_every_figure_is_reported(paper_sim):
    log, = simulate(paper_sim, SmootherstepPolicy, duration=6.0)
    f = figures(log, paper_sim)
    assert list(f.as_dict()) == list(FIGURES)
    assert all(np.isfinite(v) for v in f.as_dict().values())
