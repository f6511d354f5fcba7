"""The reference machinery: smootherstep, exact blend derivatives, continuity."""

import numpy as np
import pytest

from planner.kinematics import sigma, smootherstep
from planner.problem import as_problem
from planner.reference import PATH, Reference, Segment
from planner.smootherstep import excursion_segments


def test_smootherstep_closed_form():
    r = np.linspace(0, 1, 11)
    s, ds, dds = smootherstep(r)
    assert s == pytest.approx(6 * r ** 5 - 15 * r ** 4 + 10 * r ** 3)
    assert (s[0], s[-1], ds[0], ds[-1], dds[0], dds[-1]) == (0, 1, 0, 0, 0, 0)
    assert ds.max() == pytest.approx(1.875)


def _reference(sc):
    geo = as_problem(sc).geometry
    segs = [Segment(0.0, 0.8, 0.9, 0.0, "stable")] + excursion_segments(0.8, (0.6, 0.9, 0.6),
                                                                         0.0, 0.9)
    return Reference(geo, segs)


def test_blend_derivatives_match_finite_differences(paper_sim):
    ref = _reference(paper_sim)
    t = np.linspace(0.01, 2.89, 97)
    h = 1e-5
    x, xd, xdd, _ = ref.sample(t)
    xp, xm = ref.sample(t + h)[0], ref.sample(t - h)[0]
    assert np.allclose(xd, (xp - xm) / (2 * h), atol=1e-6)
    assert np.allclose(xdd, (xp - 2 * x + xm) / h ** 2, atol=2e-3)


def test_reference_is_continuous_at_switches(paper_sim):
    ref = _reference(paper_sim)
    for seg in ref.segments[1:]:
        a = ref.sample([seg.t0 - 1e-9])
        b = ref.sample([seg.t0 + 1e-9])
        assert np.allclose(a[0], b[0], atol=1e-6)   # position
        assert np.allclose(a[1], b[1], atol=1e-5)   # velocity: smootherstep is C1 (and C2)


def test_on_path_segment_is_the_path(paper_sim):
    ref = _reference(paper_sim)
    t = np.linspace(1.45, 2.25, 5)
    pos = ref.position(t)
    g = ref.geometry.path.position(t)
    assert np.allclose(pos, g)
    assert ref.on_path_time() == pytest.approx(0.9)


def test_segment_rejects_bad_input():
    with pytest.raises(ValueError, match="duration must be positive"):
        Segment(1.0, 1.0, 0.0, PATH, "exit")
    with pytest.raises(ValueError, match="allowed"):
        Segment(0.0, 1.0, 0.0, PATH, "cruise")


def test_blend_weight_end_conditions_and_derivatives():
    s0, s1 = 0.7, -1.3
    r = np.linspace(0.0, 1.0, 201)
    s, ds, dds = sigma(r, s0, s1)
    assert (s[0], s[-1], ds[0], ds[-1]) == pytest.approx((0.0, 1.0, s0, s1))
    assert (dds[0], dds[-1]) == pytest.approx((0.0, 0.0), abs=1e-12)
    h = 1e-6
    sp, dsp, _ = sigma(r + h, s0, s1)
    sm, dsm, _ = sigma(r - h, s0, s1)
    assert np.allclose(ds, (sp - sm) / (2 * h), atol=1e-6)
    assert np.allclose(dds, (dsp - dsm) / (2 * h), atol=1e-5)


def test_holds_before_the_first_and_after_the_last_segment(paper_sim):
    ref = _reference(paper_sim)
    x, xd, _, ph = ref.sample([-0.5, ref.t_end + 0.5])
    start = ref.sample([0.0])[0][0]
    assert np.allclose(x[0, :2], ref.geometry.anchor(np.array(-0.5), 0.9)[0])
    assert np.allclose(x[1, :2], ref.geometry.anchor(np.array(ref.t_end + 0.5), 0.9)[0])
    assert np.linalg.norm(start[:2]) == pytest.approx(0.1)
