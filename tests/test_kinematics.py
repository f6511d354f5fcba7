"""The reference kinematics, defined once: its numpy, float and CasADi evaluations agree."""

import casadi as ca
import numpy as np
import pytest

from planner import SmootherstepPolicy
from planner.kinematics import (PATH_ANCHOR, blend_position, blend_state, depth_anchor, hermite,
                                radial_blend, radial_norms, sigma, sigma_value, smootherstep)
from planner.nlp.program import ProgramKinematics
from planner.problem import as_problem
from planner.reference import PATH, Reference, Segment
from sim import simulate

ANCHORS = [(0.9, 0.05, 0.0, 2.0), (0.05, PATH, 0.7, 0.0), (PATH, 0.6, 0.0, 0.4),
           (0.3, 0.3, 0.0, 0.0)]


def _anchor(d):
    return PATH_ANCHOR if d is PATH else depth_anchor(d)


@pytest.fixture(params=["concentric", "off-centre"])
def problem(request, paper_sim):
    sc = paper_sim if request.param == "concentric" else paper_sim.replace(
        path__center=[0.3, -0.2])
    return as_problem(sc)


@pytest.mark.parametrize("a, b, s0, s1", ANCHORS)
def test_numpy_and_casadi_evaluations_agree(problem, a, b, s0, s1):
    geo = problem.geometry
    t0, T = 0.7, 0.45
    ts = ca.SX.sym("t")
    r = (ts - t0) / T
    g = geo.path_state(ts)
    sym = blend_state(sigma(r, s0, s1), T, geo.frame(ts, g).as_tuple(), g, _anchor(a),
                      _anchor(b))
    f = ca.Function("blend", [ts], list(sym))
    t = np.linspace(t0, t0 + T, 13)
    g = geo.path_state(t)
    rr = ((t - t0) / T)[:, None]
    num = blend_state(tuple(v for v in sigma(rr, s0, s1)), T, geo.frame(t, g).as_tuple(), g,
                      _anchor(a), _anchor(b))
    for k, tk in enumerate(t):
        for q in range(3):
            assert np.allclose(f(tk)[q].full().ravel(), num[q][k], rtol=1e-12, atol=1e-12)


@pytest.mark.parametrize("a, b, s0, s1", ANCHORS)
def test_polar_form_is_the_frame_form_on_a_turning_ray(paper_sim, a, b, s0, s1):
    pb = as_problem(paper_sim)
    geo = pb.geometry
    assert geo.concentric
    R, Rp, w = paper_sim.region.radius, paper_sim.path.radius, paper_sim.path.rate
    rad = lambda d: Rp if d is PATH else R - d  # noqa: E731
    t0, T = 0.2, 0.6
    ref = Reference(geo, [Segment(t0, t0 + T, a, b, "stable", s0, s1)])
    r = np.linspace(0.0, 1.0, 31)
    x, xd, xdd, _ = ref.sample(t0 + r * T)
    rho = radial_blend(r, T, rad(a), rad(b), s0, s1)
    v2, a2 = radial_norms(*rho, w)
    assert np.linalg.norm(x[:, :2], axis=1) == pytest.approx(np.abs(rho[0]), abs=1e-12)
    assert np.sum(xd[:, :2] ** 2, axis=1) == pytest.approx(v2, rel=1e-12, abs=1e-12)
    assert np.sum(xdd[:, :2] ** 2, axis=1) == pytest.approx(a2, rel=1e-10, abs=1e-10)
    if rad(b) != rad(a):   # the division-free quintic is the same curve
        dr = rad(b) - rad(a)
        h = hermite(r, T, rad(a), rad(b), s0 * dr / T, s1 * dr / T)
        for u, v in zip(h, rho):
            assert u == pytest.approx(v, rel=1e-12, abs=1e-12)


def test_smootherstep_is_the_closed_form_and_sigma_value_its_value():
    r = np.linspace(0.0, 1.0, 101)
    s, ds, dds = smootherstep(r)
    assert s == pytest.approx(6 * r ** 5 - 15 * r ** 4 + 10 * r ** 3, abs=1e-14)
    assert ds == pytest.approx(30 * r ** 4 - 60 * r ** 3 + 30 * r ** 2, abs=1e-13)
    assert dds == pytest.approx(120 * r ** 3 - 180 * r ** 2 + 60 * r, abs=1e-12)
    assert np.array_equal(sigma_value(r, 0.3, -0.2), sigma(r, 0.3, -0.2)[0])


def test_floats_and_arrays_give_the_same_bits():
    """The closed loop evaluates one run in Python floats and many in arrays: the same
    definition gives the same numbers either way, so a run does not depend on its batch."""
    rng = np.random.default_rng(4)
    r = rng.uniform(0, 1, 50)
    s0, s1 = rng.normal(size=50), rng.normal(size=50)
    arr = sigma_value(r, s0, s1)
    assert all(sigma_value(float(a), float(b), float(c)) == v
               for a, b, c, v in zip(r, s0, s1, arr))
    xb, n, g = rng.normal(size=(3, 50))
    wA, dA, dW, dD = rng.uniform(size=(4, 50))
    pos = blend_position(arr, xb, n, g, wA, dA, dW, dD)
    assert all(blend_position(*(float(v[k]) for v in (arr, xb, n, g, wA, dA, dW, dD))) == pos[k]
               for k in range(50))


def test_the_simulator_follows_the_reference_the_policy_planned(paper_sim):
    log, = simulate(paper_sim, SmootherstepPolicy, duration=6.0)
    x = log.policy.reference.sample(log.t)[0]
    assert np.abs(log.xbar - x).max() < 1e-12


@pytest.mark.parametrize("a, b, s0, s1", ANCHORS)
def test_program_kinematics_match_the_reference(problem, a, b, s0, s1):
    """The NLP's symbolic kinematics (polar or general) against the sampled reference."""
    geo = problem.geometry
    kin = ProgramKinematics(geo)
    t0, T = 0.9, 0.5
    rs = ca.SX.sym("r")
    f = ca.Function("k", [rs], list(kin.blend(t0, T, a, b, s0, s1, rs)))
    ref = Reference(geo, [Segment(t0, t0 + T, a, b, "stable", s0, s1)])
    r = np.linspace(0.0, 1.0, 17)
    x, xd, xdd, _ = ref.sample(t0 + r * T)
    sd = geo.region.signed_distance(x[:, :2])
    got = np.array([[float(f(ri)[k]) for k in range(3)] for ri in r])
    assert got[:, 0] == pytest.approx(sd, abs=1e-12)
    assert got[:, 1] == pytest.approx(np.sum(xd[:, :2] ** 2, axis=1), rel=1e-10)
    assert got[:, 2] == pytest.approx(np.sum(xdd[:, :2] ** 2, axis=1), rel=1e-9, abs=1e-9)
