"""The certificate: it passes safe references and fails broken ones, naming the condition."""

import dataclasses

from planner.certificate import Cause, Condition, certify
from planner.plan import plan
from planner.problem import as_problem
from planner.reference import Reference, Segment
from planner.smootherstep import excursion_segments


def test_deep_stable_phase_passes(paper_sim):
    ref = Reference(as_problem(paper_sim).geometry, [Segment(0.0, 2.0, 0.9, 0.3, "stable")])
    cert = certify(ref, paper_sim, 0.01, 0.01)
    assert cert.passed and cert.margins.inside > 0


def test_broken_plan_fails_the_certificate(paper_sim):
    p = plan(paper_sim, "nlp", cycles=2, vmax=5.5, amax=38.0)
    assert p.certificate.passed
    # make the last excursion end on the boundary instead of at its cushion depth
    segs = list(p.trajectory.segments)
    k = max(i for i, s in enumerate(segs) if s.phase == "return")
    segs[k] = dataclasses.replace(segs[k], end=0.0)
    segs[k + 1] = dataclasses.replace(segs[k + 1], start=0.0)
    broken = Reference(p.trajectory.geometry, segs)
    cert = certify(broken, paper_sim, *p.initial_errors)
    assert not cert.passed
    assert cert.failed(condition=Condition.CUSHION)
    assert any(f.message.startswith("condition 3") for f in cert.failures)


def test_too_long_excursion_fails_condition_1(paper_sim):
    geo = as_problem(paper_sim).geometry
    segs = [Segment(0.0, 0.5, 0.9, 0.05, "stable")] + excursion_segments(0.5, (0.5, 3.0, 0.6),
                                                                          0.05, 0.9)
    segs.append(Segment(segs[-1].t1, segs[-1].t1 + 2.0, 0.9, 0.05, "stable"))
    cert = certify(Reference(geo, segs), paper_sim, 0.001, 0.001, first_stable_relaxed=False)
    assert cert.failed(condition=Condition.V_M, cause=Cause.V_M_EXCEEDED)
    f = next(f for f in cert.failures if f.condition == Condition.V_M)
    assert f.message.startswith("condition 1") and f"t = {f.t:.3f} s" in f.message


def test_speed_limit_checked(paper_sim):
    geo = as_problem(paper_sim).geometry
    ref = Reference(geo, excursion_segments(0.0, (0.3, 0.5, 0.3), 0.0, 0.9))
    lim = paper_sim.limits.__class__(2.0, None)
    cert = certify(ref, paper_sim, 0.001, 0.001, limits=lim)
    assert cert.failed(condition=Condition.LIMITS, cause=Cause.SPEED)
    assert any("peak speed" in f.message for f in cert.failures)
    assert cert.margins.speed < 0 and cert.margins.accel == float("inf")


def test_run_by_run_propagation_equals_the_step_loop(paper_sim):
    import numpy as np

    from planner.certificate import propagate_e2, propagate_e2_loop

    p = plan(paper_sim, "nlp", cycles=2, vmax=5.5, amax=38.0)
    bm = as_problem(paper_sim).tight
    grid = np.linspace(0.0, p.duration, 20001)
    pos = p.trajectory.position(grid)
    sd = p.trajectory.geometry.region.signed_distance(pos)
    for E1_0, E2_0 in ((0.6, 0.5), (0.01, 0.001), (0.0, 0.3)):
        E1 = bm.tight_e1(E1_0, grid)
        a, ca_ = propagate_e2(bm, grid, sd, E1, E2_0)
        b, cb = propagate_e2_loop(bm, grid, sd, E1, E2_0)
        assert np.allclose(a, b, rtol=1e-9, atol=1e-12)
        assert np.mean(ca_ == cb) > 0.9999


def test_failures_come_in_time_order_and_margins_are_typed(paper_sim):
    """A broken plan's failures are listed earliest first; the margins are numbers (inf where a
    plan has no such phase or limit), and the JSON summary writes null for those."""
    geo = as_problem(paper_sim).geometry
    segs = [Segment(0.0, 0.5, 0.9, 0.05, "stable")] + excursion_segments(0.5, (0.5, 3.0, 0.6),
                                                                          0.05, 0.2)
    segs.append(Segment(segs[-1].t1, segs[-1].t1 + 0.3, 0.2, 0.05, "stable"))
    cert = certify(Reference(geo, segs), paper_sim, 0.001, 0.001, first_stable_relaxed=False)
    times = [f.t for f in cert.failures]
    assert len(times) >= 2 and times == sorted(times)
    summary = cert.summary()
    assert summary["margins"]["speed"] is None and summary["margins"]["V_M"] < 0
    assert summary["failures"] == [f.message for f in cert.failures]
