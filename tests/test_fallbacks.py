"""The NLP's safety net (planner.nlp.fallback): at a switch with no certified NLP plan, the rest
of the last certified plan, the paper design's phase or a hold inside F, each certified, said
and counted. The NLP is made to fail cheaply: IPOPT given one iteration, no fast path."""

import warnings

import numpy as np
import pytest

import planner
from planner.nlp import NlpOptions, NlpPolicy
from planner.nlp.fallback import Fallback, FallbackWarning
from planner.policy import PlanningError
from sim.closed_loop import simulate
from sim.jobs import Design
from sim.metrics import average, figures

VMAX, AMAX = 5.54, 39.3
STARVED = NlpOptions(solver_options={"ipopt.max_iter": 1}, fast_path=False,
                     on_failure="fallback")


def _run(scenario, options, duration, vmax=VMAX, amax=AMAX):
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        log, = simulate(scenario, Design("nlp", options, vmax, amax), seeds=[0],
                        duration=duration)
    return log, [w for w in caught if issubclass(w.category, FallbackWarning)]


def _continuous(ref, times):
    """The reference's position and velocity do not jump at the given times."""
    for t in times:
        x, xd = (a for a in ref.sample([t - 1e-9, t + 1e-9])[:2])
        assert np.allclose(x[0, :2], x[1, :2], atol=1e-6), t
        assert np.allclose(xd[0, :2], xd[1, :2], atol=1e-4), t


def test_a_starved_nlp_flies_the_paper_design_certified_and_counts_it(paper_sim):
    log, said = _run(paper_sim, STARVED, 6.0)
    pol = log.policy
    fbs = pol.fallbacks
    # every switch failed (one IPOPT iteration), every one flew a certified fallback
    assert len(fbs) == len(log.switches) >= 4 and all(isinstance(f, Fallback) for f in fbs)
    assert {f.rung for f in fbs} == {"paper"} and [f.t for f in fbs] == [t for t, _ in
                                                                          log.switches]
    assert all(c.passed for c in pol.certificates[-len(fbs):])
    assert len(said) == len(fbs) and "Maximum_Iterations_Exceeded" in str(said[0].message)
    assert "flying the paper design's phase, certified" in str(said[0].message)
    f = figures(log, paper_sim)
    assert f.fallbacks == len(fbs) and f.violations == 0
    assert average([f, f]).fallbacks == 2 * len(fbs)       # summed over runs
    _continuous(pol.reference, [t for t, _ in log.switches[1:]])


@pytest.mark.slow     # 2 s: a closed loop
def test_a_plan_that_solves_leaves_no_fallback(paper_sim):
    log, said = _run(paper_sim, NlpOptions(on_failure="fallback"), 3.0)
    assert not log.policy.fallbacks and not said and figures(log, paper_sim).fallbacks == 0


def test_the_rest_of_the_last_certified_plan_comes_first(paper_sim):
    """A solve that succeeds, then one that fails: the excursion planned at t = 0 is flown,
    certified from the bounds the first certificate left at its start."""
    pol = NlpPolicy(paper_sim, NlpOptions(on_failure="fallback"), vmax=VMAX, amax=AMAX)
    t1 = pol.begin(0.0, *paper_sim_errors(pol))
    planned = [s for s in pol.remaining[0][1]]
    cert = pol.certificates[-1]

    def fails(*a, **k):
        raise PlanningError("starved")
    pol._plan = fails
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        t2 = pol.switch(t1, float(cert.E1[-1]), float(cert.E2[-1]))
    fb, = pol.fallbacks
    assert (fb.rung, fb.kind, fb.t, fb.until) == ("rest", "excursion", t1, t2)
    assert pol.reference.segments[-len(planned):] == planned and pol.certificates[-1].passed
    assert pol.next_kind == "stable" and pol.schedule[-1].kind == "excursion"
    assert "starved" in str(caught[0].message) and "rest of the plan" in str(caught[0].message)


def paper_sim_errors(pol):
    return pol.problem.initial_errors(pol.start_point(0.0))


def test_a_hold_where_nothing_else_certifies_then_the_nlp_again(paper_sim):
    """The paper design's phase refused (made to fail): a hold at the reference's depth,
    the start of a certified stable phase, to the next checkpoint; there the NLP plans again,
    and once it succeeds the run goes on with no more fallbacks."""
    pol = NlpPolicy(paper_sim, STARVED, vmax=VMAX, amax=AMAX)
    pol.paper_phase = lambda *a: None
    e1, e2 = paper_sim_errors(pol)
    with warnings.catch_warnings(record=True):
        warnings.simplefilter("always")
        t = pol.begin(0.0, e1, e2)
    fb, = pol.fallbacks
    assert (fb.rung, fb.kind, fb.until) == ("hold", "stable", t)
    assert t == pytest.approx(paper_sim.design.alpha)       # the retry time
    assert pol.next_kind == "check" and pol.certificates[-1].passed
    seg, = pol.reference.segments
    assert seg.start == seg.end == paper_sim.design.cushion
    # the NLP works again: the check replans the rest of the stable phase, no fallback
    pol.options = NlpOptions(on_failure="fallback")
    pol.programs = NlpPolicy(paper_sim, pol.options, vmax=VMAX, amax=AMAX).programs
    pol.warm = {}
    e1, e2 = (float(v) for v in pol.cbm.decay(e1, e2, t))
    pol.switch(t, e1, e2)
    assert len(pol.fallbacks) == 1 and len(pol.schedule) == 1
    rec, = pol.schedule
    assert rec.kind == "stable" and rec.t0 == 0.0 and rec.checks[0][0] == t


def test_a_hold_in_place_of_an_excursion_extends_the_stable_phase(paper_sim):
    pol = NlpPolicy(paper_sim, STARVED, vmax=VMAX, amax=AMAX)
    pol.paper_phase = lambda *a: None
    with warnings.catch_warnings(record=True):
        warnings.simplefilter("always")
        t = pol.begin(0.0, *paper_sim_errors(pol))     # a hold (the NLP fails)
        pol.next_kind = "excursion"            # as if the stable phase were over
        t2 = pol.switch(t, 0.0, 1e-3)          # the excursion's switch: a hold instead
    assert [(f.kind, f.rung) for f in pol.fallbacks] == [("stable", "hold"),
                                                         ("excursion", "hold")]
    assert pol.next_kind == "excursion" and len(pol.schedule) == 1
    assert pol.schedule[0].duration == pytest.approx(t2)


def test_without_the_fallback_option_the_error_is_raised(paper_sim):
    pol = NlpPolicy(paper_sim, NlpOptions(solver_options={"ipopt.max_iter": 1},
                                          fast_path=False), vmax=VMAX, amax=AMAX)
    pol.paper_phase = None         # not consulted
    before = pol.fallbacks[:]
    with pytest.raises(PlanningError):
        # the paper's design from the initial errors with tight dwell times certifies: it
        # is the policy's own fallback there (not the safety net), so ask for an excursion
        # from a state that leaves no time outside
        pol.next_kind = "excursion"
        pol.switch(0.0, 0.0, 0.5)
    assert pol.fallbacks == before and not pol.reference.segments


def test_offline_a_failed_nlp_plan_is_replaced_by_the_paper_design_certified(paper_sim):
    opts = NlpOptions(solver_options={"ipopt.max_iter": 2}, on_failure="fallback")
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        p = planner.plan(paper_sim, "nlp", cycles=2, options=opts)
    # the paper's own plan from the initial errors fails condition 2; after a hold at the
    # cushion, with tight dwell times, it passes: that one stands in
    assert p.design == "smootherstep" and p.certificate.passed and p.excursions == 2
    assert "Maximum_Iterations_Exceeded" in p.replaces
    seg = p.trajectory.segments[0]
    assert seg.start == seg.end == paper_sim.design.cushion        # the hold
    d = p.to_dict()
    assert d["replaces_nlp"] == {"reason": p.replaces, "certified": True}
    said = [str(w.message) for w in caught]
    assert any("returning the paper design's plan from the initial errors after a hold, "
               "tight dwell times in its place, certified" in m for m in said)
    # a speed limit no plan meets: one error with both designs' numbers
    with pytest.raises(PlanningError) as err:
        planner.plan(paper_sim, "nlp", cycles=2, options=opts, vmax=1.3, amax=37.0)
    msg = str(err.value)
    assert msg.startswith("neither design certifies a plan: the NLP: the excursion needs ")
    assert "the speed limit binds, short by" in msg
    for where in ("from the initial errors: condition 2", "from the initial errors after a "
                  "hold, tight dwell times: "):
        assert where in msg, where
    assert "exit state" not in msg       # a plan certified from another start is no stand-in


def test_the_optimal_family_holds_deep_inside_a_rectangle_when_starved():
    """mocap-rectangle, the plane family with one IPOPT iteration: at t = 0 the reference
    moves to the region's deepest points and holds there (certified), the NLP tried again
    at every retry time (5 s of CPU, most of it the programs' build)."""
    sc = planner.load_scenario("mocap-rectangle")
    opts = NlpOptions(transitions="optimal", solver_options={"ipopt.max_iter": 1},
                      fast_path=False, on_failure="fallback")
    log, said = _run(sc, opts, 1.5, vmax=None, amax=None)
    pol = log.policy
    assert type(pol).__name__ == "PlanePolicy" and len(pol.fallbacks) == len(log.switches)
    assert {f.rung for f in pol.fallbacks} == {"hold"} and len(said) == len(pol.fallbacks)
    # each hold after a hold twice as long (the solver keeps failing): 0.1, 0.2, ...
    spans = [f.until - f.t for f in pol.fallbacks]
    assert spans[1:3] == pytest.approx([0.2, 0.4])
    assert all(c.passed for c in pol.certificates) and figures(log, sc).violations == 0
    first = pol.reference.segments[0]
    assert first.phase == "hold" and first.is_curve        # the move to the deepest point
    _continuous(pol.reference, [s.t0 for s in pol.reference.segments[1:]])
    end = pol.reference.sample([log.t[-1]])[0][0][:2]
    assert -float(pol.geometry.signed_distance(end[None], log.t[-1:])[0]) == \
        pytest.approx(1.0, abs=1e-6)                        # depth 1 m: the deepest


def test_a_moving_plane_reference_brakes_to_rest_before_it_holds():
    """The plane family's reference moving at a switch (as after a launch): the hold starts
    with the quintic brake, continuous in position and velocity, then holds at rest, all
    certified."""
    from planner.nlp.fallback import recover
    from planner.nlp.plane import PlaneStart
    from planner.reference import Segment

    sc = planner.load_scenario("mocap-rectangle")
    opts = NlpOptions(transitions="optimal", solver_options={"ipopt.max_iter": 1},
                      fast_path=False, on_failure="fallback")
    pol = NlpPolicy(sc, opts, vmax=None, amax=8.0)
    p0, v0 = np.array([0.0, 0.3]), np.array([0.6, 0.0])
    pol.reference.extend([Segment(-1.0, 0.0, None, None, "stable", member=0,
                                  curve=(tuple(p0 - v0), tuple(v0)))])
    pol.schedule.append(planner.policy.PhaseRecord("stable", -1.0, 1.0, 0.0, 1e-3, 0.1))
    pol.state = PlaneStart(tuple(p0), tuple(v0), (0.0, 0.0))
    pol.depth = -float(pol.geometry.signed_distance(p0[None], np.array([0.0]))[0])
    with warnings.catch_warnings(record=True):
        warnings.simplefilter("always")
        segs, rec, next_kind, merge = recover(pol, "excursion", 0.0, 0.0, 1e-3,
                                              PlanningError("starved"))
    fb, = pol.fallbacks
    assert fb.rung == "hold" and next_kind == "excursion" and merge
    brake = segs[0]
    assert brake.is_curve and brake.phase == "hold" and brake.t0 == 0.0
    pol.reference.extend(segs)
    _continuous(pol.reference, [s.t0 for s in segs])
    x, xd = (a[0] for a in pol.reference.sample([segs[-1].t1 - 1e-9])[:2])
    assert np.allclose(xd[:2], 0.0, atol=1e-9) and pol.state.at_rest
    assert pol.certificates[-1].passed
