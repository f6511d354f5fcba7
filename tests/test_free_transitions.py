"""Free transitions (via point, entry at speed, brake inside F) and checkpoints in stable phases."""

import casadi as ca
import numpy as np
import pytest

import planner
from planner.problem import as_problem
from planner.certificate import phase_intervals
from planner.nlp import NlpOptions, NlpPolicy
from planner.nlp.program import ProgramKinematics
from planner.plan import PlaybackPolicy
from planner.reference import Reference, Segment
from sim import simulate
from sim.metrics import Violations, figures, violations

VMAX, AMAX = 5.54, 37.6   # the smootherstep design's own peaks on paper-simulation
FREE = NlpOptions(transitions="free")


@pytest.mark.parametrize("a, b, v0, v1", [(0.64, 1.55, -4.0, 0.0),    # brake through the centre
                                          (1.55, 0.016, 0.0, 5.0),    # launch from the far side
                                          (None, -0.06, 0.0, -5.2),   # path -> via point
                                          (-0.06, 0.64, -5.2, -4.1)])
def test_polar_piece_equals_the_reference_anchor_algebra(paper_sim, a, b, v0, v1):
    """The program's division-free polar piece against the Reference's general blend of the
    same segment (end slopes ``v T / dr``): signed distance, squared speed and acceleration."""
    geo = as_problem(paper_sim).geometry
    kin = ProgramKinematics(geo)
    assert kin.polar
    t0, T = 1.3, 0.37
    rad = lambda d: paper_sim.path.radius if d is None else paper_sim.region.radius - d  # noqa
    dr = rad(b) - rad(a)
    ref = Reference(geo, [Segment(t0, t0 + T, a, b, "stable", v0 * T / dr, v1 * T / dr)])
    r = np.linspace(0.0, 1.0, 41)
    x, xd, xdd, _ = ref.sample(t0 + r * T)
    sd_ref = np.linalg.norm(x[:, :2], axis=1) - paper_sim.region.radius
    rs = ca.SX.sym("r")
    f = ca.Function("piece", [rs], list(kin.piece(t0, T, a, b, (v0, v1), rs)))
    sd, v2, a2 = (np.array([float(f(ri)[k]) for ri in r]) for k in range(3))
    assert sd == pytest.approx(sd_ref, abs=1e-5)
    assert v2 == pytest.approx(np.sum(xd[:, :2] ** 2, axis=1), rel=1e-9, abs=1e-9)
    assert a2 == pytest.approx(np.sum(xdd[:, :2] ** 2, axis=1), rel=1e-9, abs=1e-9)


@pytest.fixture(scope="module")
def free_plan():
    sc = planner.load_scenario("paper-simulation")
    return planner.plan(sc, "nlp", cycles=2, vmax=VMAX, amax=AMAX, start="exit", options=FREE)


@pytest.mark.slow     # 3.3 s with its plan
def test_free_transitions_pay_and_stay_certified(paper_sim, free_plan):
    quintic = planner.plan(paper_sim, "nlp", cycles=2, vmax=VMAX, amax=AMAX, start="exit",
                           options=NlpOptions(transitions="quintic"))
    assert free_plan.certificate.passed
    assert free_plan.on_path_share > quintic.on_path_share * 1.05
    # the return crosses the boundary at speed and the stable phase brakes inside F
    ret = [s for s in free_plan.trajectory.segments if s.phase == "return"]
    assert len(ret) == 2 * 2 and ret[1].t1 == pytest.approx(
        [s for s in free_plan.trajectory.segments if s.phase == "stable"][0].t0)
    _, xd, _, _ = free_plan.reference([ret[1].t1 - 1e-7, ret[1].t1 + 1e-7])
    assert np.allclose(xd[0], xd[1], atol=1e-4)
    assert np.linalg.norm(xd[0, :2]) > 3.0


def test_free_reference_is_continuous_and_within_limits(free_plan):
    segs = free_plan.trajectory.segments
    knots = np.array([s.t0 for s in segs[1:]])
    x0, v0, _, _ = free_plan.reference(knots - 1e-8)
    x1, v1, _, _ = free_plan.reference(knots + 1e-8)
    assert np.abs(x1 - x0).max() < 1e-6 and np.abs(v1 - v0).max() < 1e-5
    t = np.arange(0.0, free_plan.duration, 1e-4)
    _, xd, xdd, _ = free_plan.reference(t)
    assert np.linalg.norm(xd[:, :2], axis=1).max() <= VMAX * (1 + 1e-6)
    assert np.linalg.norm(xdd[:, :2], axis=1).max() <= AMAX * (1 + 1e-6)
    # the cycles count the two return blends as one return partition
    w = free_plan.cycles[0].excursion.weights
    assert sum(w) == pytest.approx(1.0) and w[2] > 0.1


@pytest.mark.slow
def test_free_offline_plan_followed_under_adversarial_disturbance(paper_sim):
    p = planner.plan(paper_sim, "nlp", cycles=3, vmax=VMAX, amax=AMAX, options=FREE)
    assert p.certificate.passed
    log, = simulate(paper_sim, lambda s: PlaybackPolicy(s, p), disturbance="adversarial",
                    duration=p.duration)
    assert violations(log, paper_sim) == Violations(0, 0, 0)


@pytest.mark.slow
def test_checkpoints_replan_the_stable_phase_from_new_measurements(paper_sim):
    opts = NlpOptions(transitions="free", remeasure=0.1)
    log, = simulate(paper_sim, lambda s: NlpPolicy(s, opts, vmax=VMAX, amax=AMAX),
                    duration=12.0, disturbance="uniform")
    pol = log.policy
    kinds = [k for _, k in log.switches]
    assert kinds.count("check") >= 3
    # one record per phase, alternating, each spanning its phase of the reference
    sched = pol.schedule
    assert [r.kind for r in sched] == ["stable", "excursion"] * (len(sched) // 2) + (
        ["stable"] if len(sched) % 2 else [])
    phases = phase_intervals(pol.reference)
    assert len(sched) == len(phases)
    for rec, (kind, a, b) in zip(sched, phases):
        assert rec.kind == kind and rec.t0 == pytest.approx(a) and rec.duration == pytest.approx(
            b - a)
    assert sum(len(r.replans) for r in sched) == kinds.count("check")
    assert [c[0] for r in sched for c in r.checks] == [t for t, k in log.switches if k == "check"]
    # the margins of each phase, a stable phase piece by piece from its checkpoints
    from dwellplan.studies import switch_margins
    assert all(m.passed for m in switch_margins(log.policy, paper_sim, log.t[-1]))
    assert all(c.passed for c in pol.certificates) and not pol.fallbacks
    assert figures(log, paper_sim).violations == 0
    # re-measuring ends the first stable phase sooner than planning once from t = 0
    once, = simulate(paper_sim, lambda s: NlpPolicy(s, FREE, vmax=VMAX, amax=AMAX),
                     duration=4.0, disturbance="uniform")
    assert sched[0].duration < once.policy.schedule[0].duration - 0.3


def test_free_options_are_validated():
    with pytest.raises(ValueError, match="remeasure needs transitions = 'free'"):
        NlpOptions(remeasure=0.1)
    with pytest.raises(ValueError, match="remeasure = 0.001: allowed"):
        NlpOptions(transitions="free", remeasure=0.001)
    with pytest.raises(ValueError, match="v_margin = 0.7: allowed"):
        NlpOptions(v_margin=0.7)


@pytest.mark.slow
def test_free_transitions_off_centre_path(paper_sim):
    """A path not concentric with F: the general anchor algebra instead of the polar form."""
    sc = paper_sim.replace(path__center=[0.3, 0.0])
    p = planner.plan(sc, "nlp", cycles=1, vmax=VMAX, amax=AMAX, start="exit", options=FREE)
    smooth = planner.plan(sc, "nlp", cycles=1, vmax=VMAX, amax=AMAX, start="exit")
    assert p.certificate.passed and p.on_path_share > smooth.on_path_share
    knots = np.array([s.t0 for s in p.trajectory.segments[1:]])
    _, v0, _, _ = p.reference(knots - 1e-8)
    _, v1, _, _ = p.reference(knots + 1e-8)
    assert np.abs(v1 - v0).max() < 1e-5     # each slope scaled at its own end of the blend
