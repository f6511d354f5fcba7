"""The one-sided growth law ``d/dt ||e2|| <= mu ||e2|| + dbar`` of the tight bounds: its closed
form, never violated in closed loop, attained where it should be, equal to the Lipschitz law
when ``mu = c``."""

import math

import numpy as np
import pytest
from scipy.integrate import solve_ivp

from planner import SmootherstepPolicy
from planner.bounds import BoundModel
from planner.problem import as_problem
from sim.closed_loop import simulate


@pytest.mark.parametrize("mu", [-0.3, 0.0, 0.2])
def test_one_sided_growth_is_the_ode_solution(mu):
    """The growth law with rate ``max(mu, 0)`` (a negative ``mu`` is used as 0 outside);
    the decay law inside with ``mu`` itself."""
    bm = BoundModel(3.0, 3.0, 0.5, 0.1, 0.2025, 1e-4, "tight", mu=mu, growth="one-sided")
    assert bm.inside_rate == 3.0 - mu
    assert np.isfinite(bm.max_dwell(0.0, 0.02)) and np.isfinite(bm.fit_time(0.0, 0.02, 0.6))
    mu = max(mu, 0.0)
    sol = solve_ivp(lambda s, E: mu * E + 0.1, (0.0, 4.0), [0.02], rtol=1e-12, atol=1e-14,
                    dense_output=True)
    s = np.linspace(0.0, 4.0, 9)
    assert np.allclose(bm.tight_e2_out(0.02, s), sol.sol(s)[0], rtol=1e-9, atol=1e-12)
    # reach_time inverts the reach for any sign of mu (E1 = 0: exact)
    level = 0.3
    t = float(bm.reach_time(0.0, 0.02, level))
    assert float(bm.reach(*bm.grow(0.0, 0.02, t))) == pytest.approx(level, rel=1e-10)


def test_paper_simulation_dwell_is_the_lipschitz_one():
    """The linear drift 0.5 x has mu = c = 0.5: the two laws give the same max dwell."""
    pb = as_problem("paper-simulation")
    tight = pb.tight
    assert pb.scenario.one_sided == pb.scenario.lipschitz == 0.5
    for E in (pb.exit_state(), (0.05, 0.1), (0.0, 0.3)):
        a = float(tight.with_growth("one-sided").max_dwell(*E))
        b = float(tight.with_growth("lipschitz").max_dwell(*E))
        assert abs(a - b) <= 1e-12


def test_rotating_current_one_sided_dwell_is_longer():
    pb = as_problem("rotating-current")
    E = pb.exit_state()
    one = float(pb.tight.with_growth("one-sided").max_dwell(*E))
    lip = float(pb.tight.with_growth("lipschitz").max_dwell(*E))
    assert one / lip >= 1.5
    # mu = 0: ||e2|| grows like E2 + dbar s, so the dwell is (sqrt(2 V_M) - E2)/dbar
    assert one == pytest.approx((math.sqrt(2 * pb.V_M) - E[1]) / pb.tight.dbar, rel=1e-9)


def outside_intervals(log):
    """Index ranges ``[i0, i1)`` of the steps where the true state is outside ``F``."""
    out = ~log.inside
    edges = np.flatnonzero(np.diff(out.astype(int)))
    starts = [i + 1 for i in edges if out[i + 1]]
    ends = [i + 1 for i in edges if not out[i + 1]] + [len(out)]
    return [(a, min(b for b in ends if b > a)) for a in starts]


def growth_ratios(name, disturbance, seeds, duration=12.0):
    """Per outside interval, ``||e2||`` over the one-sided bound grown from its start."""
    pb = as_problem(name)
    bm = pb.tight.with_growth("one-sided")
    logs = simulate(pb, SmootherstepPolicy, seeds=seeds, disturbance=disturbance,
                    duration=duration)
    ratios = []
    for log in logs:
        for i0, i1 in outside_intervals(log):
            s = log.t[i0:i1] - log.t[i0]
            bound = bm.tight_e2_out(log.e2[i0], s)
            ratios.append(log.e2[i0:i1] / bound)
    assert len(ratios) >= 3       # excursions seen
    return np.concatenate(ratios)


@pytest.mark.slow
@pytest.mark.parametrize("name", ["rotating-current", "double-gyre"])
def test_one_sided_growth_never_violated_in_closed_loop(name):
    for dist in ("uniform", "adversarial"):
        r = growth_ratios(name, dist, [0, 1])
        assert r.max() <= 1.0 + 1e-9, (name, dist, r.max())


def test_one_sided_growth_attained_by_the_rotation_and_the_adversary():
    """``f = omega x (x - x0)`` has ``e2 . (f(x) - f(xhat)) = 0``, and the adversary pushes along
    ``e2``: ``||e2||`` grows exactly like ``E2 + dbar s`` (to the step's rounding)."""
    r = growth_ratios("rotating-current", "adversarial", [0], duration=8.0)
    assert r.min() >= 1.0 - 1e-6 and r.max() <= 1.0 + 1e-9
