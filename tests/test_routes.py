"""A waypoint route that keeps to its polygon (issue 31, item 4): straight legs and circular
corner arcs against their closed forms, the deviation bound, and the warning of a spline that
swings wide of sparse corners."""

import math
import warnings

import numpy as np
import pytest
from command import optimize

import planner
from planner.paths import WaypointRoute
from planner.problem import as_problem
from planner.routes import RouteWarning, fillet_route, fillets, route_deviation
from planner.scenario import ScenarioError, scenario_from_dict

# six sparse corners around a 4 m x 3 m area (x in [0, 4], y in [0, 3]), 1 m out
SPARSE = [(-1.0, -1.0), (2.0, -1.0), (5.0, -1.0), (5.0, 4.0), (2.0, 4.0), (-1.0, 4.0)]
SHAPES = [SPARSE, [(0, 0), (3, 0), (1.5, 2.5)], [(0, 0), (4, 0), (4, 1), (0.5, 1.2), (0, 3)]]


def _lab(**path):
    return scenario_from_dict({
        "region": {"kind": "rectangle", "center": [2.0, 1.5], "size": [4.0, 3.0],
                   "corner_radius": 0.25},
        "path": {"kind": "waypoints", "points": [list(p) for p in SPARSE], "speed": 1.0,
                 "others": "heading", **path}})


def _samples(g, n=40000):
    return g.position(np.linspace(0.0, g.period if g.closed else g.duration, n + 1))


def test_the_spline_through_sparse_corners_swings_wide_and_is_reported():
    sc = _lab()
    d, at = sc.path.deviation_from_polygon()
    # 0.89 m out, beyond the left leg x = -1 halfway up (the "about (4.4, 4.2)" is
    # the same swing on its own corners)
    assert d == pytest.approx(0.893, abs=2e-3) and at[0] == pytest.approx(-1.0 - d, abs=1e-6)
    msg = as_problem(sc).route_warning
    assert msg.startswith(f"the waypoint route strays {d:.3g} m from the polygon")
    assert f"({at[0]:.3g}, {at[1]:.3g})" in msg and "path.deviation = 0.2 m" in msg
    assert "path.corner_radius > 0" in msg
    with pytest.warns(RouteWarning, match=r"strays 0\.893 m"), warnings.catch_warnings():
        warnings.simplefilter("ignore", planner.policy.UncertifiedPlanWarning)
        planner.plan(sc, "smootherstep", cycles=1)


@pytest.mark.parametrize("closed", [True, False])
@pytest.mark.parametrize("radius", [0.25, 0.5, 1.0])
@pytest.mark.parametrize("shape", range(len(SHAPES)))
def test_a_rounded_route_keeps_within_two_percent_of_its_radius(shape, radius, closed):
    points = SHAPES[shape]
    try:
        knots = fillet_route(points, radius, closed)
    except ValueError as exc:                  # the arcs do not fit a leg: said, with numbers
        assert "corner_radius" in str(exc) and "leg between them" in str(exc)
        return
    g = WaypointRoute(knots, 1.0, closed)
    d, _ = route_deviation(_samples(g), points, radius, closed)
    assert d <= 0.02 * radius


def test_the_arcs_match_their_closed_forms():
    radius = 0.5
    for f in fillets(SPARSE, radius, True):
        P = np.array(SPARSE[f.corner])
        tau = radius * math.tan(abs(f.turn) / 2)
        assert np.linalg.norm(f.a - P) == pytest.approx(tau)
        assert np.linalg.norm(f.b - P) == pytest.approx(tau)
        assert np.linalg.norm(f.a - f.center) == pytest.approx(radius)
        assert np.linalg.norm(f.b - f.center) == pytest.approx(radius)
        on = f.points()
        assert np.allclose(np.linalg.norm(on - f.center, axis=1), radius)
    # the four right-angle turns and the two straight-through points
    assert sorted(round(abs(f.turn), 12) for f in fillets(SPARSE, radius, True)) == \
        [round(math.pi / 2, 12)] * 4
    # the route passes r (1 / cos(phi / 2) - 1) inside each right-angle corner (sqrt 2 - 1) r
    g = WaypointRoute(fillet_route(SPARSE, radius, True), 1.0)
    X = _samples(g)
    for corner in [(-1.0, -1.0), (5.0, -1.0), (5.0, 4.0), (-1.0, 4.0)]:
        gap = float(np.min(np.linalg.norm(X - corner, axis=1)))
        assert gap == pytest.approx((math.sqrt(2) - 1) * radius, rel=0.03)


def test_a_rounded_route_is_c2_and_its_peak_acceleration_near_the_arcs():
    radius, speed = 0.5, 1.2
    g = WaypointRoute(fillet_route(SPARSE, radius, True), speed)
    t = np.linspace(0.0, g.period, 200001)
    v, a = g.velocity(t), g.acceleration(t)
    assert np.allclose(np.linalg.norm(v, axis=1), speed)
    step = np.max(np.linalg.norm(np.diff(a, axis=0), axis=1))
    assert step < 1e-2                        # no jump in the acceleration
    peak = float(np.max(np.linalg.norm(a, axis=1)))
    assert speed ** 2 / radius * 0.99 <= peak <= 1.25 * speed ** 2 / radius
    assert float(g.peak_accel) == pytest.approx(peak, rel=1e-3)


def test_a_rounded_lab_route_is_not_reported_and_is_planned():
    sc = _lab(corner_radius=0.5)
    d, _ = sc.path.deviation_from_polygon()
    assert d <= 0.01 and as_problem(sc).route_warning is None
    with warnings.catch_warnings():
        warnings.simplefilter("error", RouteWarning)
        warnings.simplefilter("ignore", planner.policy.UncertifiedPlanWarning)
        planner.plan(sc, "smootherstep", cycles=1)


def test_bad_corner_radii_are_one_line_errors():
    with pytest.raises(ScenarioError, match=r"^path\.corner_radius = 3: the arcs at points 2 "
                                            r"and 3 need 6 m of the 5 m leg between them"):
        _lab(corner_radius=3.0)
    with pytest.raises(ScenarioError, match=r"^path\.corner_radius = -0\.1: "):
        _lab(corner_radius=-0.1)
    with pytest.raises(ScenarioError, match=r"^path\.deviation = 0(\.0)?: must be > 0$"):
        _lab(deviation=0.0)


# a closed loop and an offline plan in a subprocess (13 s of CPU); quick: the same warning through
# the API (test_the_spline_through_sparse_corners_swings_wide_and_is_reported)
@pytest.mark.slow
def test_optimize_prints_the_route_warning_with_its_numbers(tmp_path):
    f = tmp_path / "sparse.toml"
    f.write_text('[region]\nkind = "rectangle"\ncenter = [2.0, 1.5]\nsize = [4.0, 3.0]\n'
                 'corner_radius = 0.25\n[path]\nkind = "waypoints"\npoints = '
                 + str([list(p) for p in SPARSE]) + '\nspeed = 1.0\nothers = "heading"\n')
    r = optimize(str(f), "--design", "smootherstep", "--runs", "1", "--duration", "1",
                 "--no-figures")
    assert r.returncode == 0, r.stderr
    line, = [ln for ln in r.stderr.splitlines() if "RouteWarning" in ln]
    assert line.startswith("optimize: warning: RouteWarning: sparse: the waypoint route strays "
                           "0.893 m from the polygon")
