"""The learned error model of the tracked objective: its fit and estimate against closed forms,
in closed loop, and nothing that certifies depends on it."""

import math

import numpy as np
import pytest

from planner.certificate import certify
from planner.learning import MIN_FIT_S, Forgetful, RateEstimator, fitted_rate, growth
from planner.nlp import ExcursionProgram, NlpOptions, NlpPolicy
from planner.problem import as_problem
from planner.reference import Reference
from planner.scenario import ScenarioError
from planner.nlp.unpack import phases_to_segments
from planner.policy import Policy
from sim import simulate


@pytest.mark.parametrize("c", [0.0, 0.5, 2.0])
def test_the_fit_inverts_the_growth_law(c):
    for e0, rate, s in [(0.0, 0.03, 1.0), (0.01, 0.1, 0.3), (0.005, 0.0, 2.0)]:
        assert fitted_rate(c, e0, growth(c, e0, rate, s), s) == pytest.approx(rate, abs=1e-12)
    # c = 0: a straight line; otherwise the tight bound's own law (BoundModel.tight_e2_out)
    assert growth(0.0, 0.01, 0.02, 3.0) == pytest.approx(0.07)
    assert growth(0.5, 0.01, 0.1, 1.0) == pytest.approx(0.01 * math.e ** 0.5
                                                        + 0.2 * (math.e ** 0.5 - 1))


def test_the_forgetting_weighted_mean_has_its_closed_form():
    lam, prior, x, n = 0.3, 0.1, 0.04, 5
    f = Forgetful(prior, lam)
    for _ in range(n):
        f.add(x)
    w_samples = (1 - lam ** n) / (1 - lam)
    assert f.mean == pytest.approx((lam ** n * prior + w_samples * x) / (lam ** n + w_samples))
    assert f.spread == pytest.approx(0.0, abs=1e-9)
    f.add(0.06)     # now the latest weighs 1, the older ones lam^k
    w = np.array([lam ** k for k in range(n, 0, -1)] + [1.0])
    xs = np.array([x] * n + [0.06])
    m = np.sum(w * xs) / w.sum()
    assert f.spread == pytest.approx(math.sqrt(np.sum(w * (xs - m) ** 2) / w.sum()))


def test_the_estimator_starts_at_the_worst_case_follows_a_change_and_keeps_the_bound():
    est = RateEstimator(0.1, 0.5, 0.014, margin=1.0, forgetting=0.3)
    assert (est.rate, est.exit_error) == (0.1, 0.014)
    t = 0.0
    for rate in [0.02] * 6 + [0.08] * 6:
        est.crossing(t, False, 0.001)
        est.crossing(t + 1.0, True, growth(0.5, 0.001, rate, 1.0))
        t += 3.0
    assert [s.rate for s in est.samples] == pytest.approx([0.02] * 6 + [0.08] * 6)
    assert est.samples[5].planned == pytest.approx(0.02, abs=2e-3)   # the prior forgotten
    assert est.rate == pytest.approx(0.08, abs=2e-3)                   # and the change followed
    assert est.exit_error == pytest.approx(0.001, abs=1e-4)
    assert est.exit_fraction == 0.0              # no exit located in a blend yet: from its start
    for f in (0.2, 0.2, 0.2):
        est.exit_at(f)
    assert est.exit_fraction == pytest.approx(0.2 * (1 - 0.3 ** 3) / (1 - 0.3 ** 4), abs=1e-9)
    est.crossing(t, False, 0.001)
    est.crossing(t + MIN_FIT_S / 2, True, 0.5)      # too short a stay: no sample
    assert len(est.samples) == 12
    est.crossing(t + 5, False, 0.0)
    est.crossing(t + 6, True, 10.0)                 # beyond the bound: clipped to dbar
    assert est.samples[-1].rate > 0.1 and est.rate <= 0.1


@pytest.mark.slow     # 2.2 s: a closed loop
def test_a_constant_drift_gives_its_rate_back_in_closed_loop(paper_sim):
    """d = (0.03, 0.03, 0.03) at every step, f = 0.5 x: outside F the position error grows
    exactly by the law at rate ||P d|| = 0.03 sqrt(2) (up to the direction of the small
    error at the exit)."""
    sc = paper_sim.replace(disturbance__low=0.03, disturbance__high=0.03,
                           disturbance__bound=0.06 * math.sqrt(3), design__objective="tracked")
    log, = simulate(sc, lambda p: NlpPolicy(p, vmax=5.54, amax=39.3), duration=12.0)
    samples = log.policy.learner.samples
    assert len(samples) >= 2
    for s in samples:
        assert s.rate == pytest.approx(0.03 * math.sqrt(2), rel=0.03)
    assert log.policy.error_rate()[0] == pytest.approx(0.03 * math.sqrt(2), rel=0.05)


def test_no_constraint_and_no_certificate_depends_on_the_error_model(paper_sim):
    pb = as_problem(paper_sim.replace(design__objective="tracked"))
    prog = ExcursionProgram(pb, "XS", NlpOptions())
    worst = prog.solve(0.0, 1e-4, 0.005, 0.02, vmax=5.54, amax=39.3)
    learned = prog.solve(0.0, 1e-4, 0.005, 0.02, vmax=5.54, amax=39.3,
                         rate=(0.03, 1e-3, 0.3))
    assert worst.success and learned.success
    # the learned model plans longer on the path
    assert learned.phases[0].T2 > worst.phases[0].T2 + 0.2
    for xv in (worst.warm_start.x, learned.warm_start.x):
        a, tags = prog.violation(0.0, 1e-4, 0.005, 0.02, xv, 5.54, 39.3)
        b, _ = prog.violation(0.0, 1e-4, 0.005, 0.02, xv, 5.54, 39.3,
                              rate=(0.03, 1e-3, 0.3))
        differ = {tags[i] for i in np.flatnonzero(a != b)}
        assert differ and all(t.startswith("tracked within the tolerance") for t in differ)
    # the certificate takes the problem's worst-case bounds whatever the error model says
    segs = phases_to_segments(0.0, 0.02, learned.phases)
    certs = [certify(Reference(pb.geometry, list(segs)), as_problem(pb.scenario.replace(
        design__error_model=m, design__error_margin=3.0)), 1e-4, 0.005,
        limits=type(pb.limits)(5.54, 39.3)) for m in ("learned", "worst-case")]
    assert certs[0].passed and certs[1].passed
    assert np.array_equal(certs[0].E2, certs[1].E2) and np.array_equal(certs[0].Vbar,
                                                                        certs[1].Vbar)


def test_the_settings_are_checked_in_one_line(paper_sim):
    with pytest.raises(ScenarioError, match=r"^design.error_model = \"learnt\": allowed: "
                                            r"'learned', 'worst-case'; did you mean 'learned'"):
        paper_sim.replace(design__error_model="learnt")
    with pytest.raises(ScenarioError, match=r"^design.error_margin = -1: must be >= 0"):
        paper_sim.replace(design__error_margin=-1)
    with pytest.raises(ScenarioError, match=r"^design.error_forgetting = 0: must be > 0"):
        paper_sim.replace(design__error_forgetting=0)
    # which designs learn: the policies' common rule (Policy.make_learner), on the base class
    # (no program built); the NLP policy's own learner below and in the closed-loop test above
    tracked = paper_sim.replace(design__objective="tracked")
    assert Policy(paper_sim).make_learner() is None   # the on-path objective learns nothing
    assert isinstance(Policy(tracked).make_learner(), RateEstimator)
    assert Policy(tracked.replace(design__error_model="worst-case")).make_learner() is None
    assert NlpPolicy(paper_sim).learner is None       # the default programs: shared, quick


@pytest.mark.slow   # 7 s: the programs of two tracked problems
def test_the_nlp_policy_learns_for_the_learned_error_model_only(paper_sim):
    tracked = paper_sim.replace(design__objective="tracked")
    assert NlpPolicy(tracked).learner is not None
    assert NlpPolicy(tracked.replace(design__error_model="worst-case")).learner is None
