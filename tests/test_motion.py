"""A moving region's geometry against the static region placed at each time, and against finite
differences in time."""

import math

import casadi as ca
import numpy as np
import pytest

from planner.motion import MovingRegion, RegionMotion
from planner.regions import Disk, Ellipse, Polygon, Rectangle

MOTIONS = {
    "circle": RegionMotion.circle(1.5, 0.2, phase=0.3, spin=0.1),
    "lemniscate": RegionMotion.lemniscate(2.0, 0.15, phase=0.1, angle=0.4, spin=-0.07),
    "waypoints": RegionMotion.waypoints([(0, 0), (2, 0.5), (1, 2), (-1, 1)], 0.3, spin=0.05),
    "linear": RegionMotion.linear((0.12, -0.05), spin=0.2),
    "still": RegionMotion.linear((0.0, 0.0)),
}

REGIONS = {
    "disk": Disk((0.4, -0.2), 1.1),
    "ellipse": Ellipse((0.0, 0.5), (1.4, 0.7), angle=0.3),
    "rectangle": Rectangle((-0.3, 0.1), (2.0, 1.2), angle=0.2, corner_radius=0.25),
    "polygon": Polygon(((0.0, 0.0), (2.0, -0.3), (2.4, 1.5), (0.3, 1.9))),
}


def _placed(region, motion, t):
    """The static region ``F(t)``, built from the written region's own parameters."""
    o = np.asarray(MovingRegion(region, motion).centre)
    c = motion.translation(t)[0]
    th = float(motion.angle(t))
    R = np.array([[math.cos(th), -math.sin(th)], [math.sin(th), math.cos(th)]])
    move = lambda q: tuple(o + c + R @ (np.asarray(q, float) - o))  # noqa: E731
    if isinstance(region, Disk):
        return Disk(move(region.center), region.radius)
    if isinstance(region, Ellipse):
        return Ellipse(move(region.center), region.semi_axes, region.angle + th)
    if isinstance(region, Rectangle):
        return Rectangle(move(region.center), region.size, region.angle + th,
                         region.corner_radius)
    return Polygon(tuple(move(v) for v in region.vertices), region.corner_radius)


def _points(rng, n=40):
    return rng.uniform(-4.0, 4.0, (n, 2))


@pytest.mark.parametrize("rname", REGIONS)
@pytest.mark.parametrize("mname", MOTIONS)
def test_queries_match_the_static_region_placed_at_each_time(rname, mname):
    region, motion = REGIONS[rname], MOTIONS[mname]
    F = MovingRegion(region, motion)
    rng = np.random.default_rng(7)
    for t in (0.0, 3.7, 21.0):
        G = _placed(region, motion, t)
        p = _points(rng) + motion.translation(t)[0]
        tt = np.full(len(p), t)
        np.testing.assert_allclose(F.signed_distance(p, tt), G.signed_distance(p), atol=1e-10)
        np.testing.assert_allclose(F.closest_point(p, tt), G.closest_point(p), atol=1e-10)
        np.testing.assert_allclose(F.inward_normal(p, tt), G.inward_normal(p), atol=1e-9)
        assert np.array_equal(F.contains(p, tt), G.contains(p))


@pytest.mark.parametrize("mname", MOTIONS)
def test_translation_rates_are_the_derivatives(mname):
    m = MOTIONS[mname]
    t = np.linspace(0.5, 30.0, 13)
    h = 1e-5
    c, cd, cdd = m.translation(t)
    fd1 = (m.translation(t + h)[0] - m.translation(t - h)[0]) / (2 * h)
    fd2 = (m.translation(t + h)[1] - m.translation(t - h)[1]) / (2 * h)
    np.testing.assert_allclose(cd, fd1, atol=1e-7)
    np.testing.assert_allclose(cdd, fd2, atol=1e-6)
    np.testing.assert_allclose(m.angle(t), m.spin * t)


@pytest.mark.parametrize("rname", REGIONS)
@pytest.mark.parametrize("mname", ["circle", "waypoints", "linear"])
def test_normal_velocity_is_minus_the_time_rate_of_the_distance(rname, mname):
    """At a fixed point, ``d sd(p, t) / dt = -v_n`` (the boundary moving out brings it nearer)."""
    F = MovingRegion(REGIONS[rname], MOTIONS[mname])
    rng = np.random.default_rng(3)
    t = 5.3
    p = _points(rng, 60) + MOTIONS[mname].translation(t)[0]
    h = 1e-6
    fd = (F.signed_distance(p, t + h) - F.signed_distance(p, t - h)) / (2 * h)
    vn = F.normal_velocity(p, np.full(len(p), t))
    # away from the medial axis (where the closest point jumps) the two agree
    sd = F.signed_distance(p, t)
    ok = sd > -0.05
    assert ok.sum() >= 30
    np.testing.assert_allclose(fd[ok], -vn[ok], atol=1e-6)


@pytest.mark.parametrize("rname", ["disk", "ellipse", "rectangle"])
@pytest.mark.parametrize("mname", ["circle", "lemniscate", "linear"])
def test_boundary_frame_rates_are_the_derivatives(rname, mname):
    """The frame of a moving query point against finite differences of the closest point and
    the normal in time."""
    F = MovingRegion(REGIONS[rname], MOTIONS[mname])
    w, R = 0.13, 3.2

    def q(t):
        t = np.asarray(t, float)[..., None]
        u = np.concatenate([np.cos(w * t), np.sin(w * t)], axis=-1)
        un = np.concatenate([-np.sin(w * t), np.cos(w * t)], axis=-1)
        return R * u, R * w * un, -R * w * w * u

    t = np.linspace(1.0, 40.0, 9)
    f = F.boundary_frame(*q(t), t)
    h = 1e-4
    fp, fm = F.boundary_frame(*q(t + h), t + h), F.boundary_frame(*q(t - h), t - h)
    np.testing.assert_allclose(f.point, F.closest_point(q(t)[0], t), atol=1e-10)
    np.testing.assert_allclose(f.normal, F.inward_normal(q(t)[0], t), atol=1e-10)
    np.testing.assert_allclose(f.velocity, (fp.point - fm.point) / (2 * h), atol=1e-6)
    np.testing.assert_allclose(f.acceleration, (fp.velocity - fm.velocity) / (2 * h), atol=1e-6)
    np.testing.assert_allclose(f.normal_rate, (fp.normal - fm.normal) / (2 * h), atol=1e-6)
    np.testing.assert_allclose(f.normal_accel, (fp.normal_rate - fm.normal_rate) / (2 * h),
                               atol=1e-5)


def test_a_still_motion_gives_the_static_frame():
    region = REGIONS["ellipse"]
    F = MovingRegion(region, MOTIONS["still"])
    rng = np.random.default_rng(1)
    q, qd, qdd = rng.normal(size=(3, 20, 2)) * 3
    a, b = F.boundary_frame(q, qd, qdd, np.zeros(20)), region.boundary_frame(q, qd, qdd)
    for x, y in zip(a.as_tuple(), b.as_tuple()):
        np.testing.assert_allclose(x, y, atol=1e-12)


@pytest.mark.parametrize("mname", MOTIONS)
def test_body_and_world_states_are_inverse_and_consistent(mname):
    F = MovingRegion(REGIONS["polygon"], MOTIONS[mname])
    t = np.linspace(0.0, 25.0, 7)
    q = np.stack([np.cos(t), np.sin(2 * t)], axis=-1)
    qd = np.stack([-np.sin(t), 2 * np.cos(2 * t)], axis=-1)
    qdd = np.stack([-np.cos(t), -4 * np.sin(2 * t)], axis=-1)
    p, pd, pdd = F.state_to_world(q, qd, qdd, t)
    back = F.state_to_body(p, pd, pdd, t)
    for x, y in zip(back, (q, qd, qdd)):
        np.testing.assert_allclose(x, y, atol=1e-10)
    h = 1e-5

    def world(s):
        s = np.asarray(s)
        return F.to_world(np.stack([np.cos(s), np.sin(2 * s)], axis=-1), s)

    np.testing.assert_allclose(pd, (world(t + h) - world(t - h)) / (2 * h), atol=1e-7)
    np.testing.assert_allclose(pdd, (world(t + h) - 2 * world(t) + world(t - h)) / h ** 2,
                               atol=2e-4)


@pytest.mark.parametrize("rname", ["disk", "rectangle"])
@pytest.mark.parametrize("mname", MOTIONS)
def test_casadi_signed_distance_matches_numpy(rname, mname):
    F = MovingRegion(REGIONS[rname], MOTIONS[mname])
    p, t = ca.SX.sym("p", 2), ca.SX.sym("t")
    fn = ca.Function("sd", [p, t], [F.signed_distance(p, t)])
    rng = np.random.default_rng(5)
    pts = _points(rng, 15)
    for k, tk in enumerate(np.linspace(0.3, 50.0, 15)):
        want = float(F.signed_distance(pts[k], tk))
        # a lemniscate's and a route's translation comes from a B-spline table (4 ms step)
        tol = 1e-6 if MOTIONS[mname].kind in ("lemniscate", "waypoints") else 1e-10
        assert abs(float(fn(pts[k], tk)) - want) < tol


def test_peak_speed_bounds_the_boundary_speed():
    m = MOTIONS["lemniscate"]
    F = MovingRegion(REGIONS["rectangle"], m)
    t = np.linspace(0.0, 2 * math.pi / 0.15, 2001)
    pts = F.region.boundary_points(64)
    speed = [np.max(np.hypot(*F.boundary_velocity(F.to_world(pts, np.full(len(pts), s)), s).T))
             for s in t[::20]]
    bound = m.peak_speed(F.extent())
    assert max(speed) <= bound + 1e-12
    assert max(speed) >= 0.9 * bound            # and it is not loose


def test_bad_motion_kind_names_the_field():
    with pytest.raises(ValueError, match='motion.kind = "spiral"|motion.kind = \'spiral\''):
        RegionMotion("spiral")


def test_carried_path_rates_are_the_derivatives():
    from planner.motion import CarriedPath
    from planner.paths import WaypointRoute
    F = MovingRegion(REGIONS["rectangle"], MOTIONS["circle"])
    g = CarriedPath(WaypointRoute([(3, 0), (0, 3), (-3, 0), (0, -3.5)], 0.4), F, horizon=80.0)
    t = np.linspace(1.0, 70.0, 11)
    h = 1e-5
    p, v, a, j = g._derivs(t)
    for k, (x, dx) in enumerate(((p, v), (v, a), (a, j))):
        fd = (g._derivs(t + h)[k] - g._derivs(t - h)[k]) / (2 * h)
        np.testing.assert_allclose(dx, fd, atol=2e-6 * 10 ** k)
    # in the region's frame it is the written path
    np.testing.assert_allclose(F.to_body(p, t), g.path.position(t), atol=1e-12)
    fd_heading = (g.heading(t + h) - g.heading(t - h)) / (2 * h)
    np.testing.assert_allclose(g.heading_rate(t), fd_heading, atol=1e-6)
    assert g.peak_speed >= np.max(np.hypot(*v.T))


def test_union_picks_the_nearest_member_at_each_time():
    from planner.motion import moving_region
    A, B = REGIONS["disk"], Rectangle((6.0, 0.0), (1.0, 1.0))
    F = moving_region([A, B], [RegionMotion.linear((-1.0, 0.0)), None])
    p = np.array([[3.0, 0.0], [3.0, 0.0]])
    t = np.array([0.0, 4.0])
    np.testing.assert_allclose(F.signed_distance(p, t),
                               [np.hypot(2.6, 0.2) - 1.1, 2.5])
    assert F.nearest(p, t).tolist() == [0, 1]
    np.testing.assert_allclose(F.closest_point(p, t)[1], [5.5, 0.0])
    np.testing.assert_allclose(F.normal_velocity(p, t), [-2.6 / np.hypot(2.6, 0.2), 0.0])


@pytest.mark.parametrize("mname", ["circle", "lemniscate", "waypoints", "linear"])
def test_riding_curves_follow_the_riding_point(mname):
    """The reference at rest in the region's frame: its quintic pieces are the riding point to
    1e-9 m and C2 at the knots."""
    from planner.kinematics import curve_state
    F = MovingRegion(REGIONS["rectangle"], MOTIONS[mname])
    q = (0.2, 0.3)
    pieces = F.ride(q, 2.0, 5.3)
    assert abs(pieces[-1][0] + pieces[-1][1] - 5.3) < 1e-12
    prev = None
    for t0, h, c in pieces:
        assert h <= 0.25 + 1e-12
        tau = np.linspace(0.0, h, 11)
        pos, vel, acc = curve_state(list(c), tau[:, None])
        want = F.state_to_world(np.broadcast_to(q, (11, 2)), np.zeros((11, 2)),
                                np.zeros((11, 2)), t0 + tau)
        np.testing.assert_allclose(pos, want[0], atol=1e-9)
        np.testing.assert_allclose(vel, want[1], atol=1e-7)
        if prev is not None:
            for a, b in zip(prev, (pos[0], vel[0], acc[0])):
                np.testing.assert_allclose(a, b, atol=1e-12)
        prev = (pos[-1], vel[-1], acc[-1])
