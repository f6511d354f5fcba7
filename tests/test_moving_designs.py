"""The designs, the certificate and the closed loop in a moving region, against independent
computations: a Galilean shift of a static plan, the closed loop's own inside test, a still
motion."""

import math

import numpy as np
import pytest

import sim
from planner.certificate import certify
from planner.problem import as_problem
from planner.reference import Reference
from planner.scenario import load_scenario
from planner.smootherstep import SmootherstepPolicy, steady_cycles

VELOCITY = (0.3, -0.2)


def _pair():
    """paper-simulation (with a heading reference) and the same with its region and path
    translating at ``VELOCITY``: the same plan seen from a moving frame."""
    base = load_scenario("paper-simulation").replace({"path.others": "heading"})
    moving = base.replace({"region.motion": {"kind": "linear", "velocity": list(VELOCITY)},
                           "path.frame": "region"})
    return as_problem(base), as_problem(moving)


def test_a_translating_frame_changes_no_margin_of_the_certificate():
    """Region and path translating together at a constant velocity: the paper design's plan is
    the static plan plus ``v t``, and every margin but the limits' is the static one (the
    distances, the bounds and the speeds relative to the boundary are the same)."""
    static, moving = _pair()
    ref_s, cert_s = steady_cycles(static, static.design.partition, static.design.cushion)
    segs = ref_s.segments
    ref_m = Reference(moving.geometry, list(segs))
    t = np.linspace(0.0, ref_s.t_end, 997)
    np.testing.assert_allclose(ref_m.position(t), ref_s.position(t) + np.outer(t, VELOCITY),
                               atol=1e-9)
    cert_m = certify(ref_m, moving, *moving.exit_state(), first_stable_relaxed=False)
    assert cert_s.passed and cert_m.passed
    for name in ("V_M", "inside", "cushion", "outside", "crossing"):
        a, b = getattr(cert_s.margins, name), getattr(cert_m.margins, name)
        assert a == b or abs(a - b) < 1e-9, (name, a, b)
    # the limits see the world speed: higher by the frame's
    assert cert_m.peak_speed > cert_s.peak_speed


def test_closed_loop_feedback_is_the_true_state_in_the_region_at_each_step():
    pb = as_problem("carrier")
    log, = sim.simulate(pb, SmootherstepPolicy, seeds=[3], duration=4.0)
    pos = log.x[:, list(pb.geometry.position)]
    want = pb.geometry.contains(pos, log.t)
    assert np.array_equal(log.inside, want)
    assert want.any() and not want.all()      # it went out and came back


def test_a_still_motion_gives_the_static_closed_loop():
    base = load_scenario("paper-simulation")
    still = base.replace({"region.motion": {"kind": "linear", "velocity": [0.0, 0.0]}})
    assert as_problem(still).geometry.moving
    a, = sim.simulate(as_problem(base), SmootherstepPolicy, seeds=[1], duration=6.0)
    b, = sim.simulate(as_problem(still), SmootherstepPolicy, seeds=[1], duration=6.0)
    np.testing.assert_allclose(b.xbar, a.xbar, atol=1e-9)
    np.testing.assert_allclose(b.x, a.x, atol=1e-6)
    assert np.array_equal(a.inside, b.inside)


def test_the_blend_families_refuse_a_moving_region():
    from planner.nlp import ExcursionProgram, NlpOptions, NlpPolicy
    pb = as_problem("carrier")
    with pytest.raises(ValueError, match="transitions = 'paper-blends'.*optimal"):
        ExcursionProgram(pb, "XS", NlpOptions())
    assert type(NlpPolicy(pb)).__name__ == "PlanePolicy"     # the default there


@pytest.mark.slow
def test_the_optimal_family_flies_certified_plans_in_a_moving_region():
    """carrier, one seed: every plan the NLP flies passes its certificate, 0 violations, and it
    spends more time on the path than the paper's design."""
    from planner.nlp import NlpPolicy
    from dwellplan.report import like_for_like_limits

    pb = as_problem("carrier")
    lim = like_for_like_limits(pb, duration=12.0)
    pols = []

    def make(p):
        pols.append(NlpPolicy(p, vmax=lim.speed, amax=lim.accel))
        return pols[-1]

    logs = sim.simulate(pb, make, seeds=[2], duration=12.0)
    f = sim.average_figures(logs, pb)
    paper = sim.average_figures(sim.simulate(pb, SmootherstepPolicy, seeds=[2], duration=12.0),
                                pb)
    assert f.violations == 0 and paper.violations == 0
    assert pols[0].certificates and all(c.passed for c in pols[0].certificates)
    assert not pols[0].fallbacks
    assert f.on_path_share > 1.3 * paper.on_path_share
    assert math.isfinite(f.on_path_share)
