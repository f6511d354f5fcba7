"""Regions: exact distances, closest points, frames and depths against independent computations."""

import math

import numpy as np
import pytest
from scipy.spatial import cKDTree

from planner.regions import (REGION_KINDS, BoundaryFrame, Disk, Ellipse, Polygon, Rectangle,
                             Union)

RNG = np.random.default_rng(20240611)


# ----------------------------------------------------------------------------------------------
# independent boundary samples (built from the definitions, not from the module's code)


def _rot(th):
    return np.array([[math.cos(th), -math.sin(th)], [math.sin(th), math.cos(th)]])


def _ccw(V):
    V = np.asarray(V, float)
    area = 0.5 * np.sum(V[:, 0] * np.roll(V[:, 1], -1) - np.roll(V[:, 0], -1) * V[:, 1])
    return V if area > 0 else V[::-1]


def _line_meet(p1, d1, p2, d2):
    """Intersection of the lines p1 + s d1 and p2 + t d2."""
    M = np.array([d1, -d2]).T
    s, _ = np.linalg.solve(M, p2 - p1)
    return p1 + s * d1


def samples_polygon(V, rho, spacing=2e-4):
    """Dense samples of the rounded polygon: inner vertices by offset-line intersection, then
    straight pieces and corner arcs."""
    V = _ccw(V)
    k = len(V)
    E = np.roll(V, -1, axis=0) - V
    T = E / np.linalg.norm(E, axis=1)[:, None]
    A = np.stack([T[:, 1], -T[:, 0]], axis=1)
    W = np.array([_line_meet(V[i - 1] - rho * A[i - 1], T[i - 1], V[i] - rho * A[i], T[i])
                  for i in range(k)])
    pts = []
    for i in range(k):
        a0, a1 = A[i - 1], A[i]
        phi0 = math.atan2(a0[1], a0[0])
        turn = (math.atan2(a1[1], a1[0]) - phi0) % (2 * math.pi)
        if rho > 0:
            m = max(2, int(rho * turn / spacing) + 2)
            th = phi0 + np.linspace(0, turn, m)
            pts.append(W[i] + rho * np.stack([np.cos(th), np.sin(th)], axis=1))
        p, q = W[i] + rho * a1, W[(i + 1) % k] + rho * a1
        m = max(2, int(np.linalg.norm(q - p) / spacing) + 2)
        s = np.linspace(0, 1, m)[:, None]
        pts.append(p + s * (q - p))
    S = np.concatenate(pts)
    keep = np.linalg.norm(S - np.roll(S, 1, axis=0), axis=1) > 1e-12     # drop repeats
    return S[keep]


def samples_ellipse(c, ax, th, n=60000):
    t = np.linspace(0, 2 * np.pi, n, endpoint=False)
    return np.asarray(c) + np.stack([ax[0] * np.cos(t), ax[1] * np.sin(t)], 1) @ _rot(th).T


def samples_disk(c, r, n=40000):
    return samples_ellipse(c, (r, r), 0.0, n)


def rect_vertices(c, size, th):
    half = np.array([[1, -1], [1, 1], [-1, 1], [-1, -1]]) * np.asarray(size) / 2
    return np.asarray(c) + half @ _rot(th).T


def sampled_side(S, p):
    """Distance to the nearest sample of a convex counter-clockwise outline, and whether ``p``
    is inside (behind the outline's local outward normal there)."""
    d, k = cKDTree(S).query(p)
    t = S[(k + 1) % len(S)] - S[k - 1]
    return d, np.sum((p - S[k]) * np.stack([t[:, 1], -t[:, 0]], 1), axis=1) < 0


def spacing(S):
    """Largest gap between consecutive samples of a closed outline."""
    return float(np.max(np.linalg.norm(np.diff(np.vstack([S, S[:1]]), axis=0), axis=1)))


PENTAGON = [(0.0, 0.0), (2.0, -0.5), (3.2, 1.0), (2.0, 2.6), (0.2, 2.0)]
TRIANGLE = [(0.0, 0.0), (3.0, 0.5), (1.0, 2.5)]


def cases():
    """(name, region, list of per-member sample arrays)."""
    out = [
        ("disk", Disk((0.5, -1.0), 1.3), [samples_disk((0.5, -1.0), 1.3)]),
        ("ellipse", Ellipse((1.0, 2.0), (2.0, 0.6), 0.7), [samples_ellipse((1, 2), (2, 0.6), 0.7)]),
        ("ellipse-tall", Ellipse((0.0, 0.0), (0.5, 1.5), -0.3),
         [samples_ellipse((0, 0), (0.5, 1.5), -0.3)]),
        ("rect-sharp", Rectangle((1.0, -0.5), (3.0, 1.2), 0.4),
         [samples_polygon(rect_vertices((1, -0.5), (3, 1.2), 0.4), 0.0)]),
        ("rect-rounded", Rectangle((1.0, -0.5), (3.0, 1.2), 0.4, corner_radius=0.35),
         [samples_polygon(rect_vertices((1, -0.5), (3, 1.2), 0.4), 0.35)]),
        ("stadium", Rectangle((0.0, 0.0), (3.0, 1.0), 0.0, corner_radius=0.5),
         [samples_polygon(rect_vertices((0, 0), (3, 1), 0.0), 0.5)]),
        ("pentagon-ccw", Polygon(PENTAGON), [samples_polygon(PENTAGON, 0.0)]),
        ("pentagon-cw-rounded", Polygon(PENTAGON[::-1], corner_radius=0.4),
         [samples_polygon(PENTAGON, 0.4)]),
        ("triangle-rounded", Polygon(TRIANGLE, corner_radius=0.3),
         [samples_polygon(TRIANGLE, 0.3)]),
    ]
    u_members = [Ellipse((-3.0, 0.0), (1.0, 0.5), 0.3), Polygon(PENTAGON, corner_radius=0.2),
                 Disk((1.5, 5.0), 1.0)]
    out.append(("union", Union(tuple(u_members)),
                [samples_ellipse((-3, 0), (1, 0.5), 0.3), samples_polygon(PENTAGON, 0.2),
                 samples_disk((1.5, 5.0), 1.0)]))
    return out


CASES = cases()
IDS = [c[0] for c in CASES]


def query_points(S_all, box, n_far=1500, n_near=1500):
    xmin, ymin, xmax, ymax = box
    pad = 1.5
    far = RNG.uniform([xmin - pad, ymin - pad], [xmax + pad, ymax + pad], size=(n_far, 2))
    base = S_all[RNG.integers(0, len(S_all), n_near)]
    near = base + RNG.normal(scale=0.02, size=base.shape)
    return np.concatenate([far, near])


@pytest.mark.parametrize("name,F,samples", CASES, ids=IDS)
def test_distance_and_closest_point_against_dense_samples(name, F, samples):
    S = np.concatenate(samples)
    assert len(S) >= 20000
    h = max(spacing(s) for s in samples)
    p = query_points(S, F.bounding_box())
    sd = F.signed_distance(p)
    cp = F.closest_point(p)
    n = F.inward_normal(p)
    assert sd.shape == (len(p),) and cp.shape == p.shape and n.shape == p.shape

    # nearest sample to each query point (k-d tree, exact nearest neighbour)
    tree = cKDTree(S)
    dmin, arg = tree.query(p)
    # the exact distance is below the sampled minimum and within the sampling resolution
    assert np.all(np.abs(sd) <= dmin + 1e-12)
    assert np.all(dmin - np.abs(sd) <= h)

    # sign: inside the sampled outline (points clearly off the boundary)
    inside = np.zeros(len(p), bool)
    for s in samples:
        inside |= sampled_side(s, p)[1]
    clear = np.abs(sd) > 2 * h
    assert np.array_equal(sd[clear] < 0, inside[clear])
    assert np.array_equal(F.contains(p), sd <= 0)

    # the closest point is a boundary point at that distance, and p = x_b - sd n
    assert np.allclose(np.linalg.norm(p - cp, axis=1), np.abs(sd), atol=1e-12, rtol=0)
    assert np.all(tree.query(cp)[0] <= h)
    assert np.allclose(F.signed_distance(cp), 0.0, atol=1e-12)
    assert np.allclose(np.linalg.norm(n, axis=1), 1.0, atol=1e-14)
    assert np.allclose(cp - sd[:, None] * n, p, atol=1e-12, rtol=0)

    # outside a convex set, |s - x_b|^2 <= |p - s|^2 - |p - x_b|^2 for every s in it
    sizes = np.cumsum([0] + [len(s) for s in samples])
    member_of_arg = np.searchsorted(sizes, arg, side="right") - 1
    same = member_of_arg == F.nearest(p)
    out = (sd > 0) & same
    gap = np.sum((S[arg[out]] - cp[out]) ** 2, axis=1)
    assert np.all(gap <= dmin[out] ** 2 - sd[out] ** 2 + 1e-12)
    # elsewhere the nearest member is a near tie
    assert np.all(dmin[~same] - np.abs(sd[~same]) <= h)
    # outside: n = (closest - p) / |closest - p|
    far = sd > 1e-6
    w = cp[far] - p[far]
    assert np.allclose(n[far], w / np.linalg.norm(w, axis=1)[:, None], atol=1e-9)


def test_random_rounded_polygons_against_samples():
    """Random convex hulls, random corner radii up to the largest allowed (from the edge
    lengths and turning angles, computed here)."""
    from scipy.spatial import ConvexHull
    rng = np.random.default_rng(3)
    done = 0
    while done < 12:
        pts = rng.normal(size=(rng.integers(3, 12), 2)) * rng.uniform(0.5, 3.0, 2)
        V = pts[ConvexHull(pts).vertices]
        E = np.roll(V, -1, axis=0) - V
        L = np.linalg.norm(E, axis=1)
        T = E / L[:, None]
        Tp = np.roll(T, 1, axis=0)
        turn = np.arctan2(Tp[:, 0] * T[:, 1] - Tp[:, 1] * T[:, 0], np.sum(Tp * T, axis=1))
        if np.min(np.pi - turn) < 0.05:
            continue        # needle corners: the samples built here lose digits, not F
        done += 1
        rmax = np.min(L / (np.tan(turn / 2) + np.roll(np.tan(turn / 2), -1)))
        rho = rng.choice([0.0, rng.uniform(0, 1), 1.0]) * rmax
        order = V if rng.uniform() < 0.5 else V[::-1]
        F = Polygon(tuple(map(tuple, order)), corner_radius=rho)
        with pytest.raises(ValueError, match="^corner_radius = "):
            Polygon(tuple(map(tuple, order)), corner_radius=1.01 * rmax)
        S = samples_polygon(V, rho, spacing=1e-3)
        h = spacing(S)
        p = query_points(S, F.bounding_box(), 500, 500)
        sd = F.signed_distance(p)
        dmin, _ = cKDTree(S).query(p)
        assert np.all(np.abs(sd) <= dmin + 1e-12) and np.all(dmin - np.abs(sd) <= h)
        d, inside = sampled_side(S, p)
        clear = np.abs(sd) > 2 * h
        assert np.array_equal(sd[clear] < 0, inside[clear])
        cp, n = F.closest_point(p), F.inward_normal(p)
        assert np.allclose(cp - sd[:, None] * n, p, atol=1e-12)
        assert np.all(cKDTree(S).query(cp)[0] <= h)
        assert F.signed_distance(F.deepest_point) == pytest.approx(-F.max_depth, abs=1e-12)


def test_shapes_and_members():
    F = Rectangle((0, 0), (2, 1), corner_radius=0.2)
    p = RNG.normal(size=(3, 4, 2))
    assert F.signed_distance(p).shape == (3, 4)
    assert F.closest_point(p).shape == (3, 4, 2)
    assert F.inward_normal(p).shape == (3, 4, 2)
    assert F.nearest(p).shape == (3, 4) and not F.nearest(p).any()
    assert F.contains(p).dtype == bool
    assert F.signed_distance([0.0, 0.0]).shape == ()
    f = F.boundary_frame(p, np.ones((4, 2)), 0.0 * p)
    assert isinstance(f, BoundaryFrame) and f.normal_accel.shape == (3, 4, 2)
    assert F.members == (F,)
    U = Union((F, Disk((5, 0), 1)))
    assert U.members[1] == Disk((5, 0), 1)
    assert U.nearest(np.array([[4.5, 0.0], [0.0, 0.0]])).tolist() == [1, 0]
    assert isinstance(U.boundary_points(), list) and len(U.boundary_points(50)) == 2
    with pytest.raises(ValueError, match="p: "):
        F.signed_distance([1.0, 2.0, 3.0])


def test_disk_closed_forms():
    c, R = np.array([0.5, -1.0]), 1.3
    F = Disk(tuple(c), R)
    p = RNG.uniform(-4, 4, size=(500, 2))
    r = np.linalg.norm(p - c, axis=1)
    assert np.allclose(F.signed_distance(p), r - R, atol=1e-14)
    assert np.allclose(F.closest_point(p), c + R * (p - c) / r[:, None], atol=1e-14)
    assert np.allclose(F.inward_normal(p), -(p - c) / r[:, None], atol=1e-14)
    assert F.max_depth == R and np.array_equal(F.deepest_point, c)
    assert F.bounding_box() == pytest.approx((c[0] - R, c[1] - R, c[0] + R, c[1] + R))
    # the centre: a documented choice, still a boundary point; the frame is singular there
    assert np.allclose(F.closest_point(c), c + [R, 0.0])
    assert np.allclose(F.inward_normal(c), [-1.0, 0.0])
    f = F.boundary_frame(c, [1.0, 0.0], [0.0, 0.0])                    # no warning raised
    assert np.array_equal(f.point, c + [R, 0.0]) and not np.all(np.isfinite(f.velocity))


@pytest.mark.parametrize("ax,th", [((2.0, 0.6), 0.7), ((0.5, 1.5), -0.3), ((1.0, 1.0), 0.2),
                                   ((5.0, 0.01), 0.0)])
def test_ellipse_normal_condition(ax, th):
    c = np.array([1.0, 2.0])
    F = Ellipse(tuple(c), ax, th)
    a, b = ax
    D = abs(a * a - b * b)
    # random points inside and out, points near the evolute's cusps and on the axes
    pts_loc = np.concatenate([
        np.hstack([RNG.uniform(-2 * a, 2 * a, (3000, 1)), RNG.uniform(-2 * b, 2 * b, (3000, 1))]),
        np.array([[D / a, 0], [D / a * (1 - 1e-9), 1e-9], [D / a * (1 + 1e-9), 1e-12],
                  [0, 0], [0.1 * a, 0], [0, 0.3 * b], [-a, 0], [0, -b], [3 * a, 1e-300]]),
    ])
    p = c + pts_loc @ _rot(th).T
    x = F.closest_point(p)
    y = (x - c) @ _rot(th)
    # on the ellipse, to the rounding of y = R^T (x - c) (amplified by 1/b for a thin one)
    tol_on = 16 * np.finfo(float).eps * (1 + np.linalg.norm(c)) * max(a, b) / min(a, b)
    assert np.allclose((y[:, 0] / a) ** 2 + (y[:, 1] / b) ** 2, 1.0, atol=tol_on, rtol=0)
    grad = (np.stack([y[:, 0] / a ** 2, y[:, 1] / b ** 2], 1)) @ _rot(th).T
    grad /= np.linalg.norm(grad, axis=1)[:, None]
    w = p - x
    # rounding in x moves the normal by kappa * eps * scale: allow for the largest curvature
    kmax = max(a, b) / min(a, b) ** 2
    tol = 64 * np.finfo(float).eps * max(a, b) * (1 + np.linalg.norm(w, axis=1) * kmax)
    assert np.all(np.abs(w[:, 0] * grad[:, 1] - w[:, 1] * grad[:, 0]) <= tol)
    tol_n = 1e-13 + 64 * np.finfo(float).eps * (1 + np.linalg.norm(c)) * kmax
    assert np.allclose(F.inward_normal(p), -grad, atol=tol_n, rtol=0)
    # the signed distance is 0 on the boundary and has the sign of the implicit function
    B = samples_ellipse(c, ax, th, 997)
    assert np.max(np.abs(F.signed_distance(B))) < 1e-14 * max(a, b, 1)
    g = (pts_loc[:, 0] / a) ** 2 + (pts_loc[:, 1] / b) ** 2 - 1
    sd = F.signed_distance(p)
    assert np.array_equal(sd[np.abs(g) > 1e-9] < 0, g[np.abs(g) > 1e-9] < 0)
    assert F.max_depth == min(ax) and np.array_equal(F.deepest_point, c)


def test_rounded_rectangle_matches_box_sdf():
    """The usual rounded-box signed distance, an independent closed form."""
    c, size, th, rho = np.array([0.3, -0.2]), np.array([3.0, 1.6]), 0.5, 0.45
    F = Rectangle(tuple(c), tuple(size), th, rho)
    p = RNG.uniform(-4, 4, size=(4000, 2))
    q = np.abs((p - c) @ _rot(th)) - size / 2 + rho
    sdf = np.linalg.norm(np.maximum(q, 0), axis=1) + np.minimum(np.max(q, axis=1), 0) - rho
    assert np.allclose(F.signed_distance(p), sdf, atol=1e-13)
    P = Polygon(tuple(map(tuple, rect_vertices(c, size, th))), corner_radius=rho)
    assert np.allclose(P.signed_distance(p), sdf, atol=1e-13)
    assert np.allclose(P.closest_point(p), F.closest_point(p), atol=1e-13)
    assert F.bounding_box() == pytest.approx(P.bounding_box(), abs=1e-14)
    assert np.allclose(F.as_polygon().signed_distance(p), sdf, atol=1e-13)


@pytest.mark.parametrize("name,F,samples", CASES, ids=IDS)
def test_bounding_box_and_boundary_points(name, F, samples):
    S = np.concatenate(samples)
    box = F.bounding_box()
    assert box == pytest.approx((S[:, 0].min(), S[:, 1].min(), S[:, 0].max(), S[:, 1].max()),
                                abs=1e-6)
    outlines = F.boundary_points(300)
    outlines = outlines if isinstance(outlines, list) else [outlines]
    assert len(outlines) == len(F.members)
    for B in outlines:
        assert B.ndim == 2 and B.shape[1] == 2
        assert np.array_equal(B[0], B[-1])
        assert np.max(np.abs(F.signed_distance(B))) < 1e-12


# ----------------------------------------------------------------------------------------------
# max depth


def _grid(box, n):
    xs = np.linspace(box[0], box[2], n)
    ys = np.linspace(box[1], box[3], n)
    X, Y = np.meshgrid(xs, ys)
    return np.stack([X.ravel(), Y.ravel()], 1), max(xs[1] - xs[0], ys[1] - ys[0])


def _sample_depth(G, samples):
    """Depth of grid points from the samples alone: the distance to the nearest boundary
    sample inside a member's outline, -inf outside. ~2000 samples per member suffice: a
    sampled distance d' exceeds the true d by at most spacing^2 / (8 d)."""
    depth = np.full(len(G), -np.inf)
    for s in samples:
        d, inside = sampled_side(s[::max(1, len(s) // 2000)], G)
        depth[inside] = np.maximum(depth[inside], d[inside])
    return depth


@pytest.mark.parametrize("name,F,samples", CASES, ids=IDS)
def test_max_depth_against_grid_search(name, F, samples):
    G, step = _grid(F.bounding_box(), 161)
    depth = _sample_depth(G, samples)
    g = G[np.argmax(depth)]
    # refine around the coarse optimum (the depth of a convex set is concave)
    Gf, fine = _grid((g[0] - 2 * step, g[1] - 2 * step, g[0] + 2 * step, g[1] + 2 * step), 81)
    best = max(depth.max(), _sample_depth(Gf, samples).max())
    h = max(spacing(s[::max(1, len(s) // 2000)]) for s in samples)
    assert best <= F.max_depth + h ** 2 / (4 * F.max_depth)
    assert best >= F.max_depth - 0.71 * step
    assert best >= F.max_depth - 5 * fine
    assert F.signed_distance(F.deepest_point) == pytest.approx(-F.max_depth, abs=1e-12)
    assert F.deepest_point.shape == (2,)


def test_polygon_depth_exact_and_unchanged_by_rounding():
    # triangle 3-4-5: inradius (a + b - c) / 2 = 1 at (1, 1)
    tri = [(0, 0), (4, 0), (0, 3)]
    for rho in (0.0, 0.4, 1.0):
        F = Polygon(tri, corner_radius=rho)
        assert F.max_depth == pytest.approx(1.0, abs=1e-14)
        assert np.allclose(F.deepest_point, [1.0, 1.0], atol=1e-14)
    # the largest radius turns the triangle into its incircle
    F = Polygon(tri, corner_radius=1.0)
    p = RNG.uniform(-2, 5, (500, 2))
    assert np.allclose(F.signed_distance(p), np.linalg.norm(p - 1.0, axis=1) - 1.0, atol=1e-12)
    R = Rectangle((0, 0), (4, 2), 0.3, corner_radius=0.7)
    assert R.max_depth == pytest.approx(1.0, abs=1e-14)
    many = [(math.cos(t), math.sin(t)) for t in np.linspace(0, 2 * np.pi, 61)[:-1]]
    P = Polygon(many)                                  # > 40 edges: LP then exact polish
    assert P.max_depth == pytest.approx(math.cos(math.pi / 60), abs=1e-13)
    assert np.allclose(P.deepest_point, 0.0, atol=1e-12)


def test_smooth_boundary_flags():
    assert Disk((0, 0), 1).smooth_boundary and Ellipse((0, 0), (2, 1)).smooth_boundary
    assert not Rectangle((0, 0), (2, 1)).smooth_boundary
    assert not Rectangle((0, 0), (2, 1), corner_radius=0.2).smooth_boundary
    assert not Polygon(TRIANGLE, corner_radius=0.1).smooth_boundary
    assert Union((Disk((0, 0), 1), Ellipse((5, 0), (2, 1)))).smooth_boundary
    assert not Union((Disk((0, 0), 1), Polygon([(4, 0), (6, 0), (5, 1)]))).smooth_boundary


# ----------------------------------------------------------------------------------------------
# moving closest point


def _motion(q0, v, a, w=1.3, amp=0.05):
    """A smooth query motion and its exact derivatives."""
    q0, v, a = (np.asarray(x, float) for x in (q0, v, a))

    def q(t):
        t = np.asarray(t, float)[..., None]
        wig = amp * np.concatenate([np.sin(w * t), np.cos(1.7 * w * t)], -1)
        dwig = amp * np.concatenate([w * np.cos(w * t), -1.7 * w * np.sin(1.7 * w * t)], -1)
        ddwig = amp * np.concatenate([-w * w * np.sin(w * t),
                                      -(1.7 * w) ** 2 * np.cos(1.7 * w * t)], -1)
        return q0 + v * t + 0.5 * a * t * t + wig, v + a * t + dwig, a + 0 * t + ddwig
    return q


def _fd_check(F, q, ts, h=1e-4, tol=2e-6, depth=0.3):
    qt, qdt, qddt = q(ts)
    f = F.boundary_frame(qt, qdt, qddt)
    assert np.allclose(f.point, F.closest_point(qt), atol=1e-13)
    assert np.allclose(f.normal, F.inward_normal(qt), atol=1e-13)
    for fun, d1, d2 in ((F.closest_point, f.velocity, f.acceleration),
                        (F.inward_normal, f.normal_rate, f.normal_accel)):
        xp, x0, xm = fun(q(ts + h)[0]), fun(qt), fun(q(ts - h)[0])
        fd1 = (xp - xm) / (2 * h)
        assert np.allclose(fd1, d1, atol=tol), np.abs(fd1 - d1).max()
        assert np.allclose((xp - 2 * x0 + xm) / h ** 2, d2, atol=50 * tol), \
            np.abs((xp - 2 * x0 + xm) / h ** 2 - d2).max()
    # the cushion point: finite differences of its position against its rates
    P, Pd, Pdd = F.offset_point(qt, qdt, qddt, depth)
    Pp = F.offset_point(*q(ts + h), depth)[0]
    Pm = F.offset_point(*q(ts - h), depth)[0]
    assert np.allclose((Pp - Pm) / (2 * h), Pd, atol=tol)
    assert np.allclose((Pp - 2 * P + Pm) / h ** 2, Pdd, atol=50 * tol)
    return f


TS = np.linspace(-0.5, 0.5, 21)


def test_frame_disk_and_ellipse():
    _fd_check(Disk((0.5, -1.0), 1.3), _motion((3.0, 0.0), (0.2, 1.0), (-0.5, 0.1)), TS)
    _fd_check(Disk((0.5, -1.0), 1.3), _motion((0.9, -0.4), (0.2, 0.3), (-0.5, 0.1)), TS)  # inside
    E = Ellipse((1.0, 2.0), (2.0, 0.6), 0.7)
    _fd_check(E, _motion((4.0, 3.5), (-0.8, 0.6), (0.3, -0.2)), TS)
    _fd_check(E, _motion((1.0, 4.0), (1.0, -0.2), (0.0, 0.4)), TS)
    # inside, near the boundary (off the medial axis, 1 + d kappa > 0)
    th = 0.7
    b = np.array([1.0, 2.0]) + np.array([2.0 * math.cos(1.0), 0.6 * math.sin(1.0)]) @ _rot(th).T
    _fd_check(E, _motion(b + 0.03 * (np.array([1.0, 2.0]) - b), (0.05, -0.05), (0.0, 0.0),
                         amp=0.005), TS)
    # a very elongated ellipse (large curvature variation)
    _fd_check(Ellipse((0, 0), (3.0, 0.4), -0.2), _motion((3.3, 0.2), (0.1, 0.5), (0.0, -0.3)),
              TS, tol=5e-6)


def test_frame_rounded_polygon_cells():
    R = Rectangle((0.0, 0.0), (4.0, 2.0), 0.0, corner_radius=0.5)   # inner box +-1.5 x +-0.5
    # edge cell (above the top edge): n constant, x_b moves with q's tangential part
    f = _fd_check(R, _motion((0.0, 2.0), (0.4, 0.3), (0.1, -0.2)), TS)
    assert np.allclose(f.normal, [0.0, -1.0]) and np.allclose(f.normal_rate, 0.0)
    # corner cell (beyond the top-right corner)
    _fd_check(R, _motion((2.3, 1.4), (0.2, -0.1), (0.1, 0.2)), TS)
    # inside the inner box and in the band between the inner box and the boundary
    _fd_check(R, _motion((0.2, 0.1), (0.3, -0.05), (0.0, 0.1), amp=0.02), TS)
    _fd_check(R, _motion((1.8, 0.7), (0.02, 0.03), (0.0, 0.0), amp=0.01), TS)
    # a rotated rounded polygon, clockwise input
    P = Polygon(PENTAGON[::-1], corner_radius=0.4)
    _fd_check(P, _motion((4.0, 1.0), (0.1, 0.4), (0.0, -0.1)), TS)       # corner near (3.2, 1)
    _fd_check(P, _motion((1.0, -1.2), (0.3, 0.0), (0.0, 0.1)), TS)       # first edge


def test_frame_sharp_vertex():
    F = Polygon(PENTAGON)
    v = np.array([3.2, 1.0])
    q = _motion((4.2, 1.1), (0.1, 0.3), (0.0, -0.1), amp=0.02)
    f = _fd_check(F, q, TS)
    assert np.allclose(f.point, v) and np.allclose(f.velocity, 0) and np.allclose(f.acceleration, 0)
    qt = q(TS)[0]
    assert np.allclose(f.normal, (v - qt) / np.linalg.norm(v - qt, axis=1)[:, None])
    _fd_check(F, _motion((1.0, -1.5), (0.3, 0.0), (0.0, 0.1), amp=0.02), TS)  # first edge
    # on the vertex itself: the normal of an adjacent edge (documented choice)
    n = F.inward_normal(v)
    E = np.array(PENTAGON)
    edges = [E[2] - E[1], E[3] - E[2]]
    normals = [np.array([-e[1], e[0]]) / np.linalg.norm(e) for e in edges]
    assert any(np.allclose(n, m) for m in normals)


def test_frame_union_uses_nearest_member():
    U = Union((Disk((0, 0), 1.0), Ellipse((5.0, 0.0), (1.5, 0.7), 0.3)))
    _fd_check(U, _motion((1.5, 0.5), (0.1, 0.2), (0.0, 0.1)), TS)
    _fd_check(U, _motion((5.2, 1.5), (0.1, -0.2), (0.1, 0.0)), TS)


def test_frame_kink_is_one_sided():
    """Crossing from the top edge's cell into the corner's: x_b's velocity jumps."""
    rho, y = 0.5, 2.0
    R = Rectangle((0.0, 0.0), (4.0, 2.0), 0.0, corner_radius=rho)   # corner centre (1.5, 0.5)

    def frame(t):
        return R.boundary_frame([1.5 + t, y], [1.0, 0.0], [0.0, 0.0])

    r = y - 0.5
    assert np.allclose(frame(-1e-9).velocity, [1.0, 0.0])                 # edge: tangential q'
    assert np.allclose(frame(1e-9).velocity, [rho / r, 0.0], atol=1e-8)    # arc: rho / (rho + d)
    assert np.allclose(frame(0.0).velocity, [1.0, 0.0])                   # the edge's value
    # the acceleration jumps too (0 on the edge, centripetal on the arc side)
    assert np.allclose(frame(-1e-9).acceleration, 0.0)
    assert np.allclose(frame(1e-9).acceleration, [0.0, -rho / r ** 2], atol=1e-7)
    # each side is the limit of its own cell's values
    assert np.allclose(frame(1e-9).velocity, frame(1e-5).velocity, atol=1e-5)
    # sharp corners: x_b stops dead at the vertex
    S = Rectangle((0.0, 0.0), (4.0, 2.0))
    assert np.allclose(S.boundary_frame([2.0 + 1e-9, 2.0], [1.0, 0.0], [0.0, 0.0]).velocity, 0.0)
    assert np.allclose(S.boundary_frame([2.0 - 1e-9, 2.0], [1.0, 0.0], [0.0, 0.0]).velocity,
                       [1.0, 0.0])


def test_offset_point_is_affine_in_depth():
    for F in (Ellipse((1.0, 2.0), (2.0, 0.6), 0.7), Polygon(PENTAGON, corner_radius=0.3),
              Union((Disk((0, 0), 1.0), Rectangle((4, 0), (2, 2), 0.2, 0.3)))):
        q, qd, qdd = (RNG.normal(size=(50, 2)) * 3, RNG.normal(size=(50, 2)),
                      RNG.normal(size=(50, 2)))
        f = F.boundary_frame(q, qd, qdd)
        depth = RNG.uniform(0, 1, 50)
        P = F.offset_point(q, qd, qdd, depth)
        for got, base, rate in zip(P, (f.point, f.velocity, f.acceleration),
                                   (f.normal, f.normal_rate, f.normal_accel)):
            assert np.array_equal(got, base + depth[:, None] * rate)
        P0 = F.offset_point(q, qd, qdd, 0.0)
        P1 = F.offset_point(q, qd, qdd, 1.0)
        for k in range(3):
            assert np.array_equal(P0[k], (f.point, f.velocity, f.acceleration)[k])
            assert np.allclose(P[k], P0[k] + depth[:, None] * (P1[k] - P0[k]), atol=1e-12)
        # scalar depth and a depth broadcast over a grid of query points
        G = F.offset_point(q.reshape(5, 10, 2), qd.reshape(5, 10, 2), qdd.reshape(5, 10, 2),
                           np.linspace(0, 1, 10))
        assert G[0].shape == (5, 10, 2)


# ----------------------------------------------------------------------------------------------
# validation


@pytest.mark.parametrize("make,pattern", [
    (lambda: Polygon([(0, 0), (2, 0), (1, 0.3), (2, 2), (0, 2)]),
     r"^vertices: the polygon is not convex \(turn at vertex 2\)$"),
    (lambda: Polygon([(0, 0), (1, 1), (1, 0), (0, 1)]), r"^vertices: .*self-intersecting"),
    (lambda: Polygon([(0, 0), (2, 0.5), (1, 2), (-0.5, 0.5), (1.8, 1.6)]),
     r"^vertices: .*self-intersecting"),                             # pentagram-like
    (lambda: Polygon([(0, 0), (1, 0)]), r"^vertices: need at least 3"),
    (lambda: Polygon([(0, 0), (1, 1), (2, 2)]), r"^vertices: .*zero area"),
    (lambda: Polygon([(0, 0), (1, 0), (1, 0), (0, 1)]), r"^vertices: vertices 1 and 2 coincide"),
    (lambda: Polygon([(0, 0), (1, 0), (2, 0), (1, 1)]), r"^vertices: no turn at vertex 1"),
    (lambda: Polygon([(0, 0), (1, 0), (float("nan"), 1)]), r"^vertices: "),
    (lambda: Polygon([(0, 0), (4, 0), (0, 3)], corner_radius=1.01),
     r"^corner_radius = 1.01: at most 1 for this polygon"),
    (lambda: Polygon([(0, 0), (4, 0), (0, 3)], corner_radius=-0.1),
     r"^corner_radius = -0.1: must be >= 0$"),
    (lambda: Rectangle((0, 0), (3.0, 1.6), corner_radius=0.9),
     r"^corner_radius = 0.9: at most 0.8 for this rectangle \(half its smaller side\)$"),
    (lambda: Rectangle((0, 0), (0.0, 1.6)), r"^size\[0\] = 0: must be > 0$"),
    (lambda: Ellipse((0, 0), (2.0, -1.0)), r"^semi_axes\[1\] = -1: must be > 0$"),
    (lambda: Ellipse((0, 0), (0.0, 1.0)), r"^semi_axes\[0\] = 0: must be > 0$"),
    (lambda: Ellipse((0, 0), (1.0,)), r"^semi_axes = "),
    (lambda: Disk((0, 0), 0.0), r"^radius = 0: must be > 0$"),
    (lambda: Disk((0, float("inf")), 1.0), r"^center = "),
    (lambda: Union((Disk((0, 0), 1), Disk((5, 0), 1), Disk((1.5, 0), 0.6))),
     r"^regions: regions 0 and 2 overlap$"),
    (lambda: Union((Disk((0, 0), 3), Rectangle((0.5, 0), (1, 1)))),     # containment
     r"^regions: regions 0 and 1 overlap$"),
    (lambda: Union((Rectangle((0, 0), (2, 2)), Rectangle((2, 0), (2, 2)))),  # touching
     r"^regions: regions 0 and 1 overlap$"),
    (lambda: Union(()), r"^regions: need at least one region$"),
    (lambda: Union((Disk((0, 0), 1), Union((Disk((5, 0), 1),)))), r"^regions\[1\]: must be a"),
])
def test_validation(make, pattern):
    with pytest.raises(ValueError, match=pattern) as err:
        make()
    assert "\n" not in str(err.value)


def test_valid_edge_cases():
    # the largest corner radius of a rectangle gives a stadium; a square, a disk
    S = Rectangle((0, 0), (2.0, 2.0), 0.3, corner_radius=1.0)
    p = RNG.uniform(-3, 3, (400, 2))
    assert np.allclose(S.signed_distance(p), np.linalg.norm(p, axis=1) - 1.0, atol=1e-12)
    # nearly touching but disjoint members are accepted
    U = Union((Disk((0, 0), 1.0), Disk((2.0 + 1e-9, 0), 1.0)))
    assert U.signed_distance([1.0 + 5e-10, 0.0]) == pytest.approx(5e-10, abs=1e-15)
    E = Union((Ellipse((0, 0), (2, 1)), Polygon([(2.01, -1), (4, -1), (4, 1), (2.01, 1)])))
    assert E.nearest([2.005, 0.0]) in (0, 1)
    # either orientation stores the same counter-clockwise polygon
    a, b = Polygon(PENTAGON), Polygon(PENTAGON[::-1])
    p = RNG.uniform(-1, 4, (300, 2))
    assert np.allclose(a.signed_distance(p), b.signed_distance(p), atol=1e-14)
    assert set(a.vertices) == set(b.vertices)
    assert Polygon(PENTAGON) == Polygon(PENTAGON)
    hash(Disk((0, 0), 1.0))


def test_region_kinds_table():
    assert REGION_KINDS == {"disk": Disk, "ellipse": Ellipse, "rectangle": Rectangle,
                            "polygon": Polygon, "union": Union}


@pytest.mark.parametrize("name,F,samples", CASES, ids=IDS)
def test_contains_is_the_sign_of_the_signed_distance_bit_for_bit(name, F, samples):
    """The closed loop asks ``contains`` at every step, without the closest points: the same
    verdict as ``signed_distance <= 0`` for far points, points near the boundary, points on it
    (the boundary samples) and a hair either side of it, in batches and one at a time (a point
    on the boundary may be judged otherwise alone than in a batch, by both: the matrix
    product's rounding depends on the batch)."""
    S = np.concatenate(samples)
    S = S[RNG.integers(0, len(S), 300)]
    box = F.bounding_box()
    n = F.inward_normal(S)
    hair = np.concatenate([S + 1e-13 * n, S - 1e-13 * n, S + 1e-10 * n, S - 1e-10 * n])
    Q = query_points(S, box, 300, 300)
    P = np.concatenate([Q, F.closest_point(Q), S, hair])
    want = F.signed_distance(P) <= 0
    assert np.array_equal(F.contains(P), want)
    assert want.any() and not want.all()
    one = [bool(F.contains(p[None])[0]) for p in P[::37]]
    assert one == [bool(F.signed_distance(p[None])[0] <= 0) for p in P[::37]]
    assert F.contains(P.reshape(-1, 1, 2)).shape == (len(P), 1)


@pytest.mark.parametrize("region", [
    Disk((0.3, -0.2), 0.7), Rectangle((0.0, 0.0), (4.0, 3.0), corner_radius=0.3),
    Polygon([(0, 0), (3, 0), (4, 2), (1, 3)], corner_radius=0.2), Polygon([(0, 0), (2, 0), (1, 2)]),
    Union([Disk((-2.0, 0.0), 0.6), Rectangle((1.0, 0.0), (2.0, 1.0), corner_radius=0.5)])])
def test_one_point_at_a_time_is_the_array_test(region):
    """``contains_point`` (Python floats, the closed loop's test for up to 16 runs) answers
    as ``contains`` on points spread over the box, on points within 1e-12 of the boundary,
    and on the boundary points themselves."""
    rng = np.random.default_rng(7)
    lo, hi = np.array(region.bounding_box()).reshape(2, 2)
    p = rng.uniform(lo - 0.5, hi + 0.5, (3000, 2))
    _, q, _ = region._project(p) if not isinstance(region, Union) else region._pick(p)[1]
    n = rng.normal(size=(3000, 2))
    near = q + 1e-12 * n / np.linalg.norm(n, axis=1)[:, None]
    odd = np.array([[np.nan, 0.0], [0.0, np.nan], [np.inf, 0.0], [-np.inf, np.inf]])
    pts = np.concatenate([p, q, near, odd])
    with np.errstate(invalid="ignore"):
        want = region.contains(pts)
    got = np.array([region.contains_point(float(x), float(y)) for x, y in pts])
    assert np.array_equal(got, want)
    assert 0.2 < want[:3000].mean() < 0.9 and 0 < want[3000:9000].mean() < 1


@pytest.mark.parametrize("region", [
    Disk((0.3, -0.2), 0.7), Ellipse((0.5, -1.0), (2.0, 0.4), angle=0.7),
    Ellipse((2.1, 0.0), (0.6, 0.45), angle=0.3),
    Rectangle((0.0, 0.0), (4.0, 3.0), corner_radius=0.3),
    Polygon([(0, 0), (3, 0), (4, 2), (1, 3)], corner_radius=0.2), Polygon([(0, 0), (2, 0), (1, 2)]),
    Union([Disk((-2.0, 0.0), 0.6), Ellipse((1.0, 0.0), (1.0, 0.5), angle=0.2)])])
def test_a_point_gets_the_same_answer_alone_or_in_a_batch(region):
    """Signed distance, closest point and inward normal of a point do not depend on the other
    points asked with it (a plan's depths are found in one call: the same bits as one by
    one). The ellipse's Newton iteration keeps each point where it converged, and its
    rotation is written out, not a matrix product."""
    rng = np.random.default_rng(11)
    lo, hi = np.array(region.bounding_box()).reshape(2, 2)
    p = np.concatenate([rng.uniform(lo - 1.0, hi + 1.0, (200, 2)),
                        rng.uniform(lo, hi, (200, 2))])
    sd, q, n = region.signed_distance(p), region.closest_point(p), region.inward_normal(p)
    for k in range(0, len(p), 7):
        one = p[k:k + 1]
        assert region.signed_distance(one)[0] == sd[k]
        assert np.array_equal(region.closest_point(one)[0], q[k])
        assert np.array_equal(region.inward_normal(one)[0], n[k])


def _dense_boundary(region, h=2e-4):
    """An independent dense outline of a rounded polygon and its outward normals: its corner
    arcs from ``boundary_points`` (counter-clockwise) and the straight edges between them,
    interpolated every ``h``; each chord's midpoint, with the chord turned clockwise as its
    normal."""
    arcs = np.asarray(region.boundary_points(4000), float)
    out = [arcs[:1]]
    for a, b in zip(arcs[:-1], arcs[1:]):
        n = max(1, int(np.ceil(np.linalg.norm(b - a) / h)))
        out.append(a + (b - a) * (np.arange(1, n + 1) / n)[:, None])
    P = np.concatenate(out)
    d = np.diff(P, axis=0)
    keep = np.hypot(d[:, 0], d[:, 1]) > 0
    d = d[keep] / np.hypot(d[keep, 0], d[keep, 1])[:, None]
    return 0.5 * (P[:-1] + P[1:])[keep], np.stack([d[:, 1], -d[:, 0]], axis=-1)


@pytest.mark.parametrize("region", [
    Rectangle((0.0, 0.0), (4.0, 3.0), corner_radius=0.3),
    Polygon([(0, 0), (3, 0), (4, 2), (1, 3)], corner_radius=0.2),
    Polygon([(math.cos(a), math.sin(a)) for a in np.linspace(0, 2 * math.pi, 6)[:-1]],
            corner_radius=0.4),
    Polygon([(0, 0), (3, 0), (4, 2), (1, 3)])])
def test_the_polygons_normal_speed_range_is_the_dense_boundarys(region):
    """Condition 6's range of ``nu . v`` over the boundary within a radius, against a dense
    outline (edges included: before, the sample held only the corner arcs, and a point at an
    edge's middle found no boundary near). The exact range lies within the dense outline's
    over radii ``r - 2h`` and ``r + 2h``."""
    from planner.geometry import normal_speed_range

    rng = np.random.default_rng(3)
    h = 2e-4
    B, nu = _dense_boundary(region, h)
    lo_box, hi_box = np.array(region.bounding_box()).reshape(2, 2)
    p = rng.uniform(lo_box - 0.4, hi_box + 0.4, (300, 2))
    if region.corner_radius == 0:
        p[:4] = np.asarray(region.vertices, float)      # at the sharp corners themselves
    v = rng.normal(size=(300, 2))
    r = rng.uniform(0.05, 0.6, 300)
    lo, hi = normal_speed_range(region, p, v, r)
    d = np.hypot(p[:, None, 0] - B[None, :, 0], p[:, None, 1] - B[None, :, 1])
    proj = v @ nu.T
    inner, outer = d <= (r - 2 * h)[:, None], d <= (r + 2 * h)[:, None]
    lo_in, hi_in = np.where(inner, proj, np.inf).min(1), np.where(inner, proj, -np.inf).max(1)
    lo_out, hi_out = np.where(outer, proj, np.inf).min(1), np.where(outer, proj, -np.inf).max(1)
    tol = 1e-3 * np.hypot(v[:, 0], v[:, 1])
    assert np.all(lo <= lo_in + tol) and np.all(hi >= hi_in - tol)
    if region.corner_radius > 0:    # a sharp corner gives its whole cone: wider, conservative
        assert np.all(lo >= lo_out - tol) and np.all(hi <= hi_out + tol)
    edge_middle = np.isfinite(lo_in) & np.isfinite(lo)
    assert edge_middle.sum() > 100 and np.isinf(lo[~np.isfinite(lo_out)]).all()


def test_the_ellipses_normal_speed_range_is_its_samples_at_every_row():
    """An ellipse's range is taken over its 2000 boundary samples at the rows within reach of
    the boundary only: every row equals the range over all samples, and far rows are
    ``(+inf, -inf)``."""
    from planner.geometry import normal_speed_range

    F = Ellipse((0.3, -0.2), (1.2, 0.7), 0.5)
    rng = np.random.default_rng(5)
    p = rng.uniform(-2.0, 2.0, (400, 2))
    v = rng.normal(size=(400, 2))
    r = rng.uniform(0.05, 0.5, 400)
    lo, hi = normal_speed_range(F, p, v, r)
    B = np.asarray(F.boundary_points(2000), float)[:-1]
    nu = -np.asarray(F.inward_normal(B), float)
    d = np.hypot(p[:, None, 0] - B[None, :, 0], p[:, None, 1] - B[None, :, 1])
    near = d <= r[:, None]
    proj = v @ nu.T
    assert np.array_equal(np.isinf(lo), ~near.any(1)) and np.array_equal(np.isinf(hi), ~near.any(1))
    assert np.allclose(lo, np.where(near, proj, np.inf).min(1), rtol=0, atol=1e-12)
    assert np.allclose(hi, np.where(near, proj, -np.inf).max(1), rtol=0, atol=1e-12)
    assert 50 < np.isfinite(lo).sum() < 350


def test_a_union_of_one_member_has_its_members_normal_speed_range():
    from planner.geometry import normal_speed_range

    rng = np.random.default_rng(11)
    p, v, r = rng.uniform(-2, 2, (50, 2)), rng.normal(size=(50, 2)), rng.uniform(0.1, 0.8, 50)
    for m in (Disk((0.2, 0.1), 0.9), Ellipse((0.0, 0.0), (1.2, 0.7), 0.5),
              Rectangle((0.0, 0.0), (2.0, 1.5), corner_radius=0.2)):
        got, want = normal_speed_range(Union((m,)), p, v, r), normal_speed_range(m, p, v, r)
        assert np.array_equal(got[0], want[0]) and np.array_equal(got[1], want[1])
        assert np.isfinite(got[0]).sum() > 5


@pytest.mark.parametrize("sides", [3, 4, 64])
def test_the_chebyshev_centre_of_a_polygon_is_its_incircle(sides):
    """:func:`planner.polygons.chebyshev_centre` against closed forms: a regular polygon's
    centre and apothem (64 sides: the LP picks the candidates), and a 3-4-5 right triangle's
    incircle (centre (1, 1), radius 1)."""
    from planner.polygons import chebyshev_centre

    if sides == 3:
        A = np.array([[0.0, -1.0], [-1.0, 0.0], [3.0, 4.0]]) / np.array([[1.0], [1.0], [5.0]])
        b = np.array([0.0, 0.0, 12.0 / 5.0])
        centre, radius = (1.0, 1.0), 1.0
    else:
        th = 2 * np.pi * np.arange(sides) / sides
        A = np.column_stack([np.cos(th), np.sin(th)])
        b = 2.0 + A @ np.array([0.3, -0.7])
        centre, radius = (0.3, -0.7), 2.0
    c, r = chebyshev_centre(A, b)
    assert np.allclose(c, centre, atol=1e-9) and abs(r - radius) < 1e-9
