"""Geometry: closed forms, exact derivatives against finite differences, numpy = CasADi."""

import casadi as ca
import numpy as np
import pytest

from planner.geometry import CirclePath, Disk


def test_signed_distance_closed_form():
    F = Disk((1.0, -1.0), 2.0)
    p = np.array([[1.0, -1.0], [4.0, 3.0], [1.0, 1.0]])
    assert F.signed_distance(p) == pytest.approx([-2.0, 3.0, 0.0])


@pytest.mark.parametrize("center", [(0.0, 0.0), (0.3, -0.2)])
def test_boundary_frame_derivatives_match_finite_differences(center):
    F = Disk(center, 1.0)
    g = CirclePath((0.1, 0.2), 2.5, 0.7, 0.3)   # not concentric: the general formula
    t = np.linspace(0.0, 5.0, 11)
    h = 1e-5
    depth = 0.4
    p, v, a = F.boundary_frame(*g.state(t)).offset(depth)
    pp = F.boundary_frame(*g.state(t + h)).offset(depth)[0]
    pm = F.boundary_frame(*g.state(t - h)).offset(depth)[0]
    assert np.allclose(v, (pp - pm) / (2 * h), atol=1e-7)
    assert np.allclose(a, (pp - 2 * p + pm) / h ** 2, atol=1e-4)
    # the offset point lies at the given depth, along the inward normal
    fr = F.boundary_frame(*g.state(t))
    assert F.signed_distance(p) == pytest.approx(-depth)
    assert F.signed_distance(fr.point) == pytest.approx(0.0, abs=1e-12)
    assert np.linalg.norm(fr.normal, axis=1) == pytest.approx(1.0)


def test_numpy_and_casadi_agree():
    F = Disk((0.2, 0.1), 1.0)
    g = CirclePath((0.0, 0.0), 2.0, 0.6, 0.0)
    ts = ca.SX.sym("t")
    dep = ca.SX.sym("d")
    fun = ca.Function("f", [ts, dep], list(F.boundary_frame(*g.state(ts)).offset(dep)))
    for t in (0.0, 1.3, 4.0):
        num = F.boundary_frame(*g.state(np.array(t))).offset(0.3)
        sym = fun(t, 0.3)
        for a, b in zip(num, sym):
            assert np.allclose(np.ravel(a), b.full().ravel())
