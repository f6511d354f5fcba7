"""The NLP design: certified, never worse than the smootherstep grid, limits, failures, API."""

import warnings

import numpy as np
import pytest

import planner
from planner.grid import best_smootherstep
from planner.nlp import NlpOptions
from planner.plan import PlaybackPolicy
from planner.policy import PlanningError
from sim import simulate
from sim.metrics import figures

VMAX, AMAX = 5.54, 37.6   # the smootherstep design's own peaks on paper-simulation


@pytest.mark.slow
def test_nlp_never_worse_than_best_smootherstep_grid(paper_sim):
    grid = best_smootherstep(paper_sim, cycles=2, vmax=VMAX, amax=AMAX)
    assert grid is not None and grid.certificate.passed
    nlp = planner.plan(paper_sim, "nlp", cycles=2, vmax=VMAX, amax=AMAX, start="exit")
    assert nlp.certificate.passed
    assert nlp.on_path_share >= grid.on_path_share


def test_limits_hold_on_a_fine_grid(paper_sim):
    # two cycles: the program of the other two-cycle plans here (the limits are parameters)
    p = planner.plan(paper_sim, "nlp", cycles=2, vmax=4.0, amax=30.0)
    t = np.arange(0.0, p.duration, 1e-4)
    _, xd, xdd, _ = p.reference(t)
    assert np.linalg.norm(xd[:, :2], axis=1).max() <= 4.0 * (1 + 1e-6)
    assert np.linalg.norm(xdd[:, :2], axis=1).max() <= 30.0 * (1 + 1e-6)


@pytest.mark.parametrize("vmax, amax", [(1.3, 37.0), (5.0, 3.0)])
def test_infeasible_scenario_gives_one_line_reason(paper_sim, vmax, amax):
    with pytest.raises(PlanningError) as err:
        planner.plan(paper_sim, "nlp", cycles=2, vmax=vmax, amax=amax)
    msg = str(err.value)
    assert err.value.kind == "infeasible"
    assert "\n" not in msg and "the excursion needs" in msg and "max dwell" in msg


def test_offline_reference_in_closed_loop_adversarial_has_no_violation(paper_sim):
    # two cycles (the program of the other plans here; five took 7 s more to build)
    p = planner.plan(paper_sim, "nlp", cycles=2, vmax=VMAX, amax=AMAX)
    assert p.certificate.passed
    log, = simulate(paper_sim, lambda s: PlaybackPolicy(s, p), disturbance="adversarial",
                    duration=p.duration)
    f = figures(log, paper_sim)
    assert f.violations == 0
    assert f.max_V <= paper_sim.bounds.V_M
    assert f.on_path_share == pytest.approx(p.on_path_share, rel=1e-3)


def test_plan_api_fields_and_solver_statistics(paper_sim):
    p = planner.plan(paper_sim, "nlp", cycles=2, vmax=VMAX, amax=AMAX)
    assert p.solver.status == "Solve_Succeeded" and p.solver.attempts == ("cold: certified",)
    assert p.solver.success and p.solver.iterations > 0
    assert len(p.cycles) == 3 and p.cycles[0].excursion.weights[1] > 0.4
    assert sum(p.cycles[0].excursion.weights) == pytest.approx(1.0)
    d = p.to_dict()
    assert d["schema"] == "dwellplan.plan/1" and d["certificate"]["passed"]
    ax = p.plot()
    assert ax.get_xlabel() == "x (m)"


def test_solver_options_pass_through_and_failure_policy(paper_sim):
    opts = NlpOptions(solver_options={"ipopt.max_iter": 2})
    with pytest.raises(PlanningError) as err:
        planner.plan(paper_sim, "nlp", cycles=2, vmax=VMAX, amax=AMAX, options=opts)
    assert err.value.kind == "solver" and "Maximum_Iterations_Exceeded" in str(err.value)
    # the fallback is taken only when it passes the certificate: from the initial errors the
    # paper's design does not, from the exit state (no limits) it does
    with pytest.raises(PlanningError, match="fallback fails the certificate"):
        planner.plan(paper_sim, "nlp", cycles=2, vmax=VMAX, amax=AMAX, options=opts,
                     on_failure="warn")
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        p = planner.plan(paper_sim, "nlp", cycles=2, options=opts, on_failure="warn",
                         start="exit")
    assert p.design == "smootherstep" and p.certificate.passed
    assert any("NLP failed" in str(w.message) for w in caught)


@pytest.mark.parametrize("method", ["paper", "tight"])
def test_bound_methods_selectable_and_ordered(paper_sim, method):
    p = planner.plan(paper_sim, "nlp", cycles=2, vmax=VMAX, amax=AMAX, start="exit",
                     options=NlpOptions(method=method))
    assert p.certificate.passed and p.method == method
    if method == "paper":
        tight = planner.plan(paper_sim, "nlp", cycles=2, vmax=VMAX, amax=AMAX, start="exit")
        assert tight.on_path_share > p.on_path_share


@pytest.mark.parametrize("transitions", [
    "paper-blends",
    # its program takes 7 s to build; the free family is planned in the quick tier by
    # tests/test_free_transitions.py
    pytest.param("free", marks=pytest.mark.slow)])
def test_crossing_speed_option(paper_sim, transitions):
    sc = paper_sim.replace(design__v_cross=1.0, design__exit_depth=0.05)
    p = planner.plan(sc, "nlp", cycles=2, vmax=VMAX, amax=AMAX, start="exit",
                     options=NlpOptions(transitions=transitions))
    assert p.certificate.passed
    t = np.arange(0.0, p.duration, 1e-4)
    x, xd, _, _ = p.reference(t)
    r = np.linalg.norm(x[:, :2], axis=1)
    k = np.flatnonzero(np.diff(np.sign(r - 1.0)) != 0)
    radial = np.abs(np.sum(x[k, :2] * xd[k, :2], axis=1) / r[k])
    assert k.size >= 3 and radial.min() >= 1.0 * (1 - 1e-2)   # grid point next to the crossing


def test_quintic_transitions_option_pays_and_stays_certified(paper_sim):
    smooth = planner.plan(paper_sim, "nlp", cycles=2, vmax=VMAX, amax=AMAX, start="exit")
    quintic = planner.plan(paper_sim, "nlp", cycles=2, vmax=VMAX, amax=AMAX, start="exit",
                           options=NlpOptions(transitions="quintic"))
    assert quintic.certificate.passed
    assert quintic.on_path_share > smooth.on_path_share
    # the reference keeps its radial speed through the switch from stable phase to exit
    seg = [s for s in quintic.trajectory.segments if s.phase == "exit"][1]
    _, xd, _, _ = quintic.reference([seg.t0 - 1e-7, seg.t0 + 1e-7])
    assert np.allclose(xd[0], xd[1], atol=1e-4)
    assert np.linalg.norm(xd[0, :2]) > paper_sim.path.rate * 1.0 + 0.5


def test_options_are_validated():
    with pytest.raises(ValueError, match="transitions = 'bang': allowed"):
        NlpOptions(transitions="bang")


@pytest.mark.slow     # 2.6 s; the quick tier has test_fallbacks'
def test_failed_solves_fall_back_to_a_certified_paper_phase(paper_sim):
    """IPOPT stopped after 2 iterations: retries fail, the certified fallback flies."""
    from planner.nlp import NlpPolicy

    opts = NlpOptions(solver_options={"ipopt.max_iter": 2})
    log, = simulate(paper_sim, lambda s: NlpPolicy(s, opts, vmax=VMAX, amax=AMAX),
                    duration=10.0, disturbance="adversarial")
    pol = log.policy
    assert len(pol.fallbacks) == len(pol.schedule) >= 4
    assert "cold: IPOPT Maximum_Iterations_Exceeded" in map(str, pol.fallbacks[0][1])
    assert all(c.passed for c in pol.certificates)
    assert figures(log, paper_sim).violations == 0


def test_active_set_fast_path_finds_the_ipopt_optimum(paper_sim):
    from planner.nlp import ExcursionProgram

    sc = paper_sim.replace(limits__speed=VMAX, limits__accel=AMAX)
    fast = ExcursionProgram(sc, "XS", NlpOptions(fast_path=True))
    slow = ExcursionProgram(sc, "XS", NlpOptions(fast_path=False))
    wa = fast.solve(0.0, 0.0, 0.0141, 0.03).warm_start
    wb = slow.solve(0.0, 0.0, 0.0141, 0.03).warm_start
    statuses = []
    for k in range(6):
        args = (0.3 * k, 1e-4 * k, 0.0141 * (1 - 0.03 * k), 0.03)
        a, b = fast.solve(*args, warm=wa), slow.solve(*args, warm=wb)
        wa, wb = a.warm_start, b.warm_start
        assert a.success and b.success
        statuses.append((a.status, b.status))
        assert a.share == pytest.approx(b.share, rel=1e-6)
        x, s = a.phases
        y, u = b.phases
        for key in ("T1", "T2", "T3", "cushion"):
            assert getattr(x, key) == pytest.approx(getattr(y, key), rel=1e-5, abs=1e-7), key
        # a terminal exit depth is free
        assert s.duration == pytest.approx(u.duration, rel=1e-5, abs=1e-7)
    assert sum(a == "Active_Set_Newton" for a, _ in statuses) >= 5
    assert not any(b == "Active_Set_Newton" for _, b in statuses)
