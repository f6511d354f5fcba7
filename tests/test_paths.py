"""Paths: formulas, exact derivatives against finite differences, constant-speed waypoint routes."""

import math
import warnings

import numpy as np
import pytest
from scipy.integrate import IntegrationWarning, quad
from scipy.interpolate import CubicSpline

from planner.paths import PATH_KINDS, CirclePath, Lemniscate, WaypointRoute

RNG = np.random.default_rng(7)

LOOP = [(0.0, 0.0), (3.0, -0.5), (4.5, 1.5), (3.0, 3.5), (0.5, 3.0), (-1.0, 1.5)]
ZIGZAG = [(0.0, 0.0), (1.0, 1.0), (2.0, 0.2), (3.5, 1.5), (5.0, 0.0)]


def paths():
    return [
        ("circle", CirclePath((1.0, -2.0), 2.5, 0.4, 0.3)),
        ("circle-cw", CirclePath((0.0, 0.0), 1.5, -1.1, 2.0)),
        ("lemniscate", Lemniscate((0.5, 1.0), 2.0, 0.6, 0.2, angle=0.4)),
        ("lemniscate-rev", Lemniscate((0.0, 0.0), 1.2, -1.3, 1.0)),
        ("route-closed", WaypointRoute(LOOP, 0.7)),
        ("route-open", WaypointRoute(ZIGZAG, 1.3, closed=False)),
    ]


PATHS = paths()
IDS = [p[0] for p in PATHS]


def _lap(g):
    return g.period if g.closed else g.duration


def _away_from_knots(g, t, h):
    """Drop times within 3h of a waypoint passage (the spline's third derivative jumps there)."""
    if not isinstance(g, WaypointRoute):
        return t
    lap = _lap(g)
    knots = np.concatenate([g.waypoint_times, [lap]]) if g.closed else g.waypoint_times
    tau = np.mod(t, lap) if g.closed else t
    return t[np.min(np.abs(tau[:, None] - knots[None]), axis=1) > 3 * h]


@pytest.mark.parametrize("name,g", PATHS, ids=IDS)
def test_derivatives_against_finite_differences(name, g):
    lap = _lap(g)
    h = 1e-5 * lap
    t = np.linspace(0.02 * lap, (0.98 if not g.closed else 2.5) * lap, 97)
    t = _away_from_knots(g, t, h)
    scale = max(g.peak_speed, 1e-3)
    for f, df, order in ((g.position, g.velocity, 1), (g.velocity, g.acceleration, 2),
                         (g.acceleration, g.jerk, 3), (g.heading, g.heading_rate, 1),
                         (g.heading_rate, g.heading_accel, 2)):
        fd = (f(t + h) - f(t - h)) / (2 * h)
        exact = df(t)
        tol = 1e-6 * max(1.0, float(np.max(np.abs(exact))))
        assert np.allclose(fd, exact, atol=tol, rtol=0), (f.__name__, np.max(np.abs(fd - exact)))
    # state() is (position, velocity, acceleration) in one call
    for a, b in zip(g.state(t), (g.position(t), g.velocity(t), g.acceleration(t))):
        assert np.array_equal(a, b)
    # the heading is the tangent angle, unwrapped and continuous
    v = g.velocity(t)
    hd = g.heading(t)
    assert np.allclose(np.cos(hd), v[:, 0] / np.linalg.norm(v, axis=1), atol=1e-12)
    assert np.allclose(np.sin(hd), v[:, 1] / np.linalg.norm(v, axis=1), atol=1e-12)
    dense = np.linspace(0.0, (3.0 if g.closed else 1.0) * lap, 20001)
    assert np.max(np.abs(np.diff(g.heading(dense)))) < 0.05
    assert scale > 0


@pytest.mark.parametrize("name,g", PATHS, ids=IDS)
def test_shapes_and_sampling(name, g):
    t = RNG.uniform(0, _lap(g), size=(3, 4))
    for f in (g.position, g.velocity, g.acceleration, g.jerk):
        assert f(t).shape == (3, 4, 2)
        assert f(1.0).shape == (2,)
    for f in (g.heading, g.heading_rate, g.heading_accel):
        assert f(t).shape == (3, 4)
    s = g.sample(50)
    assert s.shape == (50, 2)
    assert np.allclose(s[0], g.position(0.0))
    if g.closed:
        assert np.allclose(s[-1], s[0], atol=1e-9) and g.duration == math.inf
    else:
        assert g.period == math.inf and np.allclose(s[-1], g.points[-1], atol=1e-9)


@pytest.mark.parametrize("name,g", PATHS, ids=IDS)
def test_peaks_against_dense_sampling(name, g):
    def dense_max(f):
        t = np.linspace(0.0, _lap(g), 20001)
        v = np.linalg.norm(f(t), axis=1)
        k = np.argmax(v)
        fine = np.linspace(t[max(k - 1, 0)], t[min(k + 1, len(t) - 1)], 20001)
        return max(v.max(), np.linalg.norm(f(fine), axis=1).max())
    speed, accel = dense_max(g.velocity), dense_max(g.acceleration)
    assert speed <= g.peak_speed * (1 + 1e-12)
    assert speed >= g.peak_speed * (1 - 1e-9)
    assert accel <= g.peak_accel * (1 + 1e-12)
    assert accel >= g.peak_accel * (1 - 1e-8)          # a kink at a knot: first order


def test_circle_closed_forms():
    c, R, w, ph = np.array([1.0, -2.0]), 2.5, -0.4, 0.3
    g = CirclePath(tuple(c), R, w, ph)
    t = np.linspace(-3, 20, 101)
    phi = ph + w * t
    assert np.allclose(g.angle(t), phi)
    assert np.allclose(g.position(t), c + R * np.stack([np.cos(phi), np.sin(phi)], 1))
    assert np.allclose(np.linalg.norm(g.velocity(t), axis=1), abs(w) * R)
    assert np.allclose(np.linalg.norm(g.acceleration(t), axis=1), w * w * R)
    assert np.allclose(np.linalg.norm(g.jerk(t), axis=1), abs(w) ** 3 * R)
    assert g.peak_speed == abs(w) * R and g.peak_accel == w * w * R
    assert g.period == pytest.approx(2 * math.pi / abs(w)) and g.closed
    assert np.allclose(g.heading_rate(t), w) and np.allclose(g.heading_accel(t), 0.0)
    assert np.allclose(g.heading(t), phi - math.pi / 2)


def test_lemniscate_formula():
    c, a, w, ph, th = np.array([0.5, 1.0]), 2.0, 0.6, 0.2, 0.4
    g = Lemniscate(tuple(c), a, w, ph, angle=th)
    t = RNG.uniform(-10, 30, 200)
    s = ph + w * t
    loc = a * np.stack([np.cos(s), np.sin(s) * np.cos(s)], 1) / (1 + np.sin(s) ** 2)[:, None]
    R = np.array([[math.cos(th), -math.sin(th)], [math.sin(th), math.cos(th)]])
    assert np.allclose(g.position(t), c + loc @ R.T, atol=1e-14)
    # speed |rate| a / sqrt(1 + sin^2 s); peaks at the tips: |rate| a and 3 a rate^2
    assert np.allclose(np.linalg.norm(g.velocity(t), axis=1),
                       abs(w) * a / np.sqrt(1 + np.sin(s) ** 2), atol=1e-13)
    assert g.peak_speed == pytest.approx(abs(w) * a, rel=1e-15)
    assert g.peak_accel == pytest.approx(3 * a * w * w, rel=1e-9)
    assert g.period == pytest.approx(2 * math.pi / w)
    # one lap turns the heading by 0 (the two lobes cancel)
    assert g.heading(g.period) == pytest.approx(g.heading(0.0), abs=1e-9)


def _reference_spline(points, closed):
    P = np.asarray(points, float)
    Q = np.vstack([P, P[:1]]) if closed else P
    u = np.concatenate([[0.0], np.cumsum(np.linalg.norm(np.diff(Q, axis=0), axis=1))])
    cs = CubicSpline(u, Q, bc_type="periodic" if closed else "not-a-knot")
    d = cs.derivative()
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", IntegrationWarning)   # asks for more than 1e-14
        arcs = [quad(lambda x: np.linalg.norm(d(x)), u[i], u[i + 1], epsabs=1e-14,
                     epsrel=1e-14, limit=200)[0] for i in range(len(u) - 1)]
    return cs, np.concatenate([[0.0], np.cumsum(arcs)])


@pytest.mark.parametrize("points,closed,speed", [(LOOP, True, 0.7), (ZIGZAG, False, 1.3),
                                                 ([(0, 0), (1, 0), (0, 1)], True, 2.0)])
def test_route_constant_speed_and_waypoints(points, closed, speed):
    g = WaypointRoute(points, speed, closed=closed)
    cs, S = _reference_spline(points, closed)
    L = S[-1]
    assert g.length == pytest.approx(L, rel=1e-12)
    assert (g.period if closed else g.duration) == pytest.approx(L / speed, rel=1e-12)
    lap = g.period if closed else g.duration
    # every waypoint at arc length / speed (arc lengths by adaptive quadrature here)
    times = S[:len(points)] / speed
    assert np.allclose(g.position(times), np.asarray(points, float), atol=1e-9)
    assert np.allclose(g.waypoint_times, times, atol=1e-11)
    # constant speed
    t = np.linspace(0.0, lap, 3001)
    assert np.allclose(np.linalg.norm(g.velocity(t), axis=1), speed, atol=1e-9, rtol=0)
    # on the reference spline, and the arc length between samples is speed * dt
    p = g.position(t)
    u_fit = _nearest_param(cs, p[::100])
    assert np.allclose(cs(u_fit), p[::100], atol=1e-9)
    fine = np.linspace(0.0, lap, 100001)
    seg = np.linalg.norm(np.diff(g.position(fine), axis=0), axis=1)
    arc = np.concatenate([[0.0], np.cumsum(seg)])
    assert np.allclose(arc, speed * fine, atol=1e-6)
    # finite differences of the position match the velocity
    h = 1e-5
    tt = np.linspace(0.01 * lap, 0.99 * lap, 101)
    assert np.allclose((g.position(tt + h) - g.position(tt - h)) / (2 * h), g.velocity(tt),
                       atol=1e-7)
    # the acceleration is speed^2 times the curvature vector: normal to the velocity
    assert np.allclose(np.sum(g.velocity(tt) * g.acceleration(tt), axis=1), 0.0, atol=1e-9)


def _nearest_param(cs, pts):
    """Spline parameter of the point nearest to each of ``pts``: grid search, then Newton on
    ``(c(u) - x) . c'(u) = 0``."""
    u = np.linspace(cs.x[0], cs.x[-1], 4001)
    k = np.argmin(np.linalg.norm(cs(u)[None] - pts[:, None], axis=-1), axis=1)
    u = u[k]
    d1, d2 = cs.derivative(1), cs.derivative(2)
    for _ in range(30):
        w = cs(u) - pts
        f = np.sum(w * d1(u), axis=1)
        fp = np.sum(d1(u) ** 2, axis=1) + np.sum(w * d2(u), axis=1)
        u = np.clip(u - f / fp, cs.x[0], cs.x[-1])
    return u


def test_closed_route_is_periodic():
    g = WaypointRoute(LOOP, 0.7)
    T = g.period
    for k in (1, 2, -1):
        for f in (g.position, g.velocity, g.acceleration):
            assert np.allclose(f(k * T + 1e-9), f(1e-9), atol=1e-8)
            assert np.allclose(f(k * T - 1e-9), f(k * T + 1e-9), atol=1e-7)
    # C2 at the lap: one-sided finite differences agree
    h = 1e-5
    a_left = (g.velocity(T) - g.velocity(T - h)) / h
    a_right = (g.velocity(T + h) - g.velocity(T)) / h
    assert np.allclose(a_left, a_right, atol=1e-3)
    # the heading gains one full turn per lap of a simple ccw loop
    assert g.heading(T) - g.heading(0.0) == pytest.approx(2 * math.pi, abs=1e-9)
    # a repeated closing point is dropped
    assert WaypointRoute(LOOP + [LOOP[0]], 0.7).points == g.points


def test_route_keeps_recent_evaluations_safely():
    """A waypoint route keeps its last evaluations (the reference asks the same times for the
    state, the heading and its rates): the answer is the one computed anew, at the times
    asked (not a kept one of other times), the caller's arrays are its own, and a pickled
    route does not carry them."""
    import pickle

    g, fresh = WaypointRoute(LOOP, 0.7), WaypointRoute(LOOP, 0.7)
    t = np.linspace(-1.0, 3 * g.period, 500)
    want = fresh._derivs_at(t)
    for _ in range(3):
        got = g._derivs(t)
        assert all(np.array_equal(x, y) for x, y in zip(got, want))
        got[0][:] += 1.0                        # mutating a returned array changes nothing
    assert np.array_equal(g.heading_rate(t), fresh.heading_rate(t))
    t2 = t.copy()
    t2[7] += 1e-3                               # other times: evaluated, not the kept ones
    moved = g.position(t2)
    assert np.array_equal(moved, fresh._derivs_at(t2)[0])
    assert not np.array_equal(moved[7], want[0][7]) and np.array_equal(moved[8:], want[0][8:])
    back = pickle.loads(pickle.dumps(g))
    assert "_recent" not in back.__dict__ and back == g
    assert np.array_equal(back.position(t), want[0])


def test_open_route_clamps():
    g = WaypointRoute(ZIGZAG, 1.3, closed=False)
    D = g.duration
    before, after = np.array([-5.0, -1e-3]), np.array([D + 1e-3, D + 7.0])
    assert np.allclose(g.position(before), ZIGZAG[0]) and np.allclose(g.position(after),
                                                                      ZIGZAG[-1])
    for f in (g.velocity, g.acceleration, g.jerk):
        assert np.array_equal(f(before), np.zeros((2, 2)))
        assert np.array_equal(f(after), np.zeros((2, 2)))
    assert np.array_equal(g.heading_rate(after), [0.0, 0.0])
    assert np.allclose(g.heading(after), g.heading(D))
    assert np.allclose(g.heading(before), g.heading(0.0))
    assert np.allclose(np.linalg.norm(g.velocity([0.0, D]), axis=1), 1.3)
    assert np.allclose(g.position(D), ZIGZAG[-1], atol=1e-12)


@pytest.mark.parametrize("make,pattern", [
    (lambda: WaypointRoute([(0, 0), (1, 0)], 1.0), r"^points: need at least 3"),
    (lambda: WaypointRoute([(0, 0), (1, 0), (0, 0)], 1.0), r"^points: need at least 3"),
    (lambda: WaypointRoute([(0, 0), (1, 0), (1, 0), (0, 1)], 1.0),
     r"^points: points 1 and 2 coincide"),
    (lambda: WaypointRoute([(0, 0), (1, 0), (0, 1), (0, 1)], 1.0, closed=False),
     r"^points: points 2 and 3 coincide"),
    (lambda: WaypointRoute([(0, 0), (1, 0), (0, float("nan"))], 1.0), r"^points: "),
    (lambda: WaypointRoute(LOOP, 0.0), r"^speed = 0: must be > 0$"),
    (lambda: WaypointRoute(LOOP, -1.0), r"^speed = -1: must be > 0$"),
    (lambda: WaypointRoute(LOOP, 1.0, closed="yes"), r"^closed = "),
    (lambda: CirclePath((0, 0), -1.0, 1.0, 0.0), r"^radius = -1: must be > 0$"),
    (lambda: CirclePath((0, 0), 1.0, 0.0, 0.0), r"^rate = 0: must be non-zero"),
    (lambda: Lemniscate((0, 0), 0.0, 1.0, 0.0), r"^half_width = 0: must be > 0$"),
    (lambda: Lemniscate((0, 0), 1.0, 1.0, float("inf")), r"^phase = inf: must be a finite"),
])
def test_validation(make, pattern):
    with pytest.raises(ValueError, match=pattern) as err:
        make()
    assert "\n" not in str(err.value)


def test_path_kinds_table():
    assert PATH_KINDS == {"circle": CirclePath, "lemniscate": Lemniscate,
                          "waypoints": WaypointRoute}
