"""The disturbances that test a learner: the gust (Ornstein-Uhlenbeck about a mean, clipped)
and the step (a mean that changes at a given time), against their closed forms."""

import math

import numpy as np
import pytest

from planner import SmootherstepPolicy
from planner.scenario import Disturbance as Spec
from sim import simulate
from sim.closed_loop import Disturbance


def _gust(mean, sigma, tau, bound, dim=2):
    spec = Spec(kind="gust", mean=mean, sigma=sigma, tau=tau, bound=bound)
    return Disturbance("gust", dim, bound, spec=spec)


def test_the_gust_has_its_mean_spread_and_correlation_time():
    dt, tau, sigma = 0.01, 0.05, 0.02
    d = _gust(0.03, sigma, tau, bound=10.0)
    rngs = [np.random.default_rng(s) for s in range(400)]
    state = np.stack([d.gust_start(r) for r in rngs])
    x = d.gust_block(rngs, state, 200, dt) - 0.03        # (runs, steps, dim), about the mean
    a = math.exp(-dt / tau)
    n = x.size
    assert abs(x.mean()) < 4 * sigma * math.sqrt((1 + a) / (1 - a) / n)
    assert x.std() == pytest.approx(sigma, rel=0.02)
    lag1 = np.mean(x[:, 1:] * x[:, :-1]) / np.mean(x * x)
    lag5 = np.mean(x[:, 5:] * x[:, :-5]) / np.mean(x * x)
    assert lag1 == pytest.approx(a, abs=0.02)
    assert lag5 == pytest.approx(a ** 5, abs=0.03)


def test_the_gust_is_clipped_to_the_bound_and_blocks_continue_the_stream():
    d = _gust([0.05, 0.0], 0.1, 0.2, bound=0.1)
    r1, r2 = np.random.default_rng(7), np.random.default_rng(7)
    s1, s2 = d.gust_start(r1)[None], d.gust_start(r2)[None]
    one = d.gust_block([r1], s1, 300, 1e-3)
    two = np.concatenate([d.gust_block([r2], s2, 100, 1e-3), d.gust_block([r2], s2, 200, 1e-3)], 1)
    assert np.array_equal(one, two)
    norm = np.linalg.norm(one[0], axis=1)
    assert norm.max() <= 0.1 * (1 + 1e-12) and np.isclose(norm, 0.1).any()


def _disturbance_outside(log, dt):
    """``d_k`` recovered outside ``F`` from ``e2_{k+1} = phi e2_k + gam d_k`` (A = 0.5 I, ZOH)."""
    phi, gam = math.exp(0.5 * dt), math.expm1(0.5 * dt) / 0.5
    e2 = log.x - log.xhat
    out = ~log.inside[:-1] & ~log.inside[1:]
    return log.t[:-1][out], ((e2[1:] - phi * e2[:-1]) / gam)[out]


def test_the_step_changes_the_mean_at_its_time(paper_sim):
    sc = paper_sim.replace(disturbance__kind="step", disturbance__step_time=10.0)
    log, = simulate(sc, SmootherstepPolicy, duration=20.0)
    t, d = _disturbance_outside(log, 1e-3)
    before, after = d[t < 10.0], d[t >= 10.0]
    assert len(before) > 1000 and len(after) > 1000
    se = 0.06 / math.sqrt(12) / math.sqrt(min(len(before), len(after)))
    assert np.abs(before.mean(0)).max() < 5 * se
    assert np.abs(after.mean(0) - 0.03).max() < 5 * se
    assert d.min() >= -0.03 - 1e-9 and d.max() <= 0.06 + 1e-9


@pytest.mark.parametrize("kind", ["gust", "step"])
def test_a_run_alone_equals_the_same_seed_in_a_batch(paper_sim, kind):
    batch = simulate(paper_sim, SmootherstepPolicy, seeds=[3, 4, 5], duration=6.0,
                     disturbance=kind)
    single, = simulate(paper_sim, SmootherstepPolicy, seeds=[4], duration=6.0, disturbance=kind)
    assert np.array_equal(single.x, batch[1].x)
    other, = simulate(paper_sim, SmootherstepPolicy, seeds=[5], duration=6.0, disturbance=kind)
    assert not np.array_equal(other.x, single.x)


def test_an_override_takes_the_scenarios_range():
    g = Spec().as_kind("gust", 3)
    assert (g.kind, g.mean, g.tau) == ("gust", 0.03, 1.0)
    assert g.sigma == pytest.approx(0.06 / math.sqrt(12))
    s = Spec().as_kind("step", 3)
    assert (s.low, s.high, s.before, s.step_time) == (0.0, 0.06, 0.0, 15.0)
    assert s.dbar(3) == pytest.approx(0.06 * math.sqrt(3))
