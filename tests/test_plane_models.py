"""The optimal family's smooth rows (planner/nlp/plane_models.py) against each region's own
signed distance: membership exact or conservative, no iteration or kink in the graph, and
condition 6's normal-speed range containing the true one."""

from __future__ import annotations

import math

import casadi as ca
import numpy as np
import pytest

from planner.motion import MovingRegion
from planner.nlp import NlpOptions
from planner.nlp.plane import PlaneProgram, at_depth
from planner.nlp.plane_models import (CORNER_FLOOR, FEATURE, R_MIN, DiskModel, EllipseModel,
                                      PolygonModel, member_model, normal_range, saturation)
from planner.polygons import max_corner_radius
from planner.nlp.plane_plans import start_point
from planner.problem import as_problem
from planner.regions import Disk, Ellipse, Polygon, Rectangle

ELLIPSES = [Ellipse((0.3, -0.2), (1.2, 0.7), 0.5), Ellipse((0.0, 0.0), (5.0, 1.0), 1.0),
            Ellipse((1.0, 2.0), (0.8, 0.8))]
POLYGONS = [Rectangle((0.0, 0.0), (4.0, 3.0), corner_radius=0.3),
            Polygon([(0, 0), (3, 0), (4, 2), (1, 3)], corner_radius=0.2),
            Polygon([(0, 0), (2, 0), (1, 2)]),
            Polygon([(math.cos(a), math.sin(a)) for a in np.linspace(0, 2 * math.pi, 6)[:-1]],
                    corner_radius=0.4)]
SOME_POLYGONS = [POLYGONS[0], pytest.param(POLYGONS[1], marks=pytest.mark.slow),
                 pytest.param(POLYGONS[2], marks=pytest.mark.slow), POLYGONS[3]]
"""The polygons, two of them in the full run only (a sampled check takes 1-1.5 s each)."""


def _points(region, n, rng):
    lo, hi = np.array(region.bounding_box()).reshape(2, 2)
    return rng.uniform(lo - 0.3, hi + 0.3, (n, 2)), rng.uniform(0.0, region.max_depth, n)


class _Sink:
    """The program side of the models' lifted variables, for a model alone."""

    def __init__(self):
        self.vars, self.sites = [], []

    def __call__(self, name, n, lo, hi):
        v = ca.SX.sym(name, n)
        self.vars.append((v, lo, hi))
        return v

    def site(self, model, p, D, syms):
        self.sites.append(syms)


def _rows(model, p, D):
    """Rows of the model at numeric ``p``, ``D`` as a function of its lifted variables."""
    sink = _Sink()
    rows = model.inside(sink, ca.DM(p), D)
    syms = [v for v, _, _ in sink.vars]
    lo = np.concatenate([[lo] * v.shape[0] for v, lo, _ in sink.vars]) if syms else []
    hi = np.concatenate([[hi] * v.shape[0] for v, _, hi in sink.vars]) if syms else []
    z = ca.vertcat(*syms) if syms else ca.SX.zeros(0)
    return ca.Function("rows", [z], [ca.vertcat(*rows)]), z, np.asarray(lo), np.asarray(hi)


_KINKS = {ca.OP_FMIN, ca.OP_FMAX, ca.OP_IF_ELSE_ZERO, ca.OP_FABS, ca.OP_FLOOR, ca.OP_CEIL,
          ca.OP_SIGN, ca.OP_LT, ca.OP_LE}


def _no_kinks(expr):
    """The graph of ``expr`` holds no fmin, fmax, if_else, abs, floor or comparison."""
    f = ca.Function("f", ca.symvar(expr), [expr])
    ops = {f.instruction_id(k) for k in range(f.n_instructions())}
    return not ops & _KINKS


@pytest.mark.parametrize("region", ELLIPSES)
def test_the_ellipse_s_lemma_row_is_exact_up_to_its_gap(region):
    """Where the row holds at its best ``nu`` (the model's own guess, on a fine grid) the
    point is inside by ``D`` (never otherwise), and every point inside by ``D`` plus 2 mm has
    such a ``nu``."""
    m = EllipseModel(region)
    rng = np.random.default_rng(1)
    P, D = _points(region, 4000, rng)
    sd = region.signed_distance(P)
    nu = m.site_guess(P, D)[:, 0]
    y = ((P - m.c) @ m.R / m.b).T
    holds = m.row(y, D / m.b, nu, np) >= 0
    assert holds.any() and (~holds).any()
    assert np.all(sd[holds] <= -D[holds] + 1e-9)
    assert not np.any((sd <= -D - 2e-3) & ~holds)


def test_the_ellipse_rows_are_smooth_and_hold_no_iteration():
    m = EllipseModel(ELLIPSES[1])
    p, D, v = ca.SX.sym("p", 2), ca.SX.sym("D"), ca.SX.sym("v", 2)
    sink = _Sink()
    rows = ca.vertcat(*m.inside(sink, p, D))
    sd, lo, hi = m.crossing(p, v, D, ca.DM.zeros(FEATURE))
    for expr in (rows, sd, lo, hi):
        assert _no_kinks(expr)
    # the old symbolic distance had a Newton loop with clamps: the check sees them
    assert not _no_kinks(ELLIPSES[1].signed_distance(p))
    assert ca.Function("h", [p, D, *[s for s, _, _ in sink.vars]],
                       [ca.hessian(rows[0], p)[0]]).n_nodes() < 200


@pytest.mark.parametrize("region", POLYGONS[:2])
def test_the_polygon_rows_are_smooth(region):
    m = PolygonModel(region)
    p, D, v, F = ca.SX.sym("p", 2), ca.SX.sym("D"), ca.SX.sym("v", 2), ca.SX.sym("F", FEATURE)
    rows = ca.vertcat(*m.inside(_Sink(), p, D))
    assert all(_no_kinks(e) for e in (rows, *m.crossing(p, v, D, F)))
    assert not _no_kinks(region.signed_distance(p))


@pytest.mark.parametrize("region", SOME_POLYGONS)
def test_the_lifted_polygon_rows_are_conservative(region):
    """Any ``(q, s)`` within the bounds where the rows hold puts ``p`` inside by ``D``
    (``sd(P_in)`` is 1-Lipschitz): random lifted points that satisfy them, checked against the
    region's own signed distance."""
    m = PolygonModel(region)
    rng = np.random.default_rng(2)
    P, D = _points(region, 300, rng)
    checked = 0
    for p, d in zip(P, D):
        f, _, lo, hi = _rows(m, p, d)
        for _ in range(30):
            z = np.concatenate([p + rng.normal(0.0, 0.2, 2), [rng.uniform(0.0, 1.0)]])
            if np.all(np.array(f(z)).ravel() <= 0) and np.all(z >= lo):
                checked += 1
                assert region.signed_distance(p[None])[0] <= -d + 1e-9
    assert checked > 15


@pytest.mark.parametrize("region", SOME_POLYGONS)
def test_the_lifted_polygon_rows_are_exact(region):
    """Every point inside by ``D`` has the witness of the exactness argument (``q`` its
    closest point in ``P_in`` and ``s = 0``, or ``q = p`` and ``s = D - rho``, each ``s``
    raised to keep ``r >= R_MIN``), where the rows hold; conservative only within
    ``R_MIN`` of the shrunken inner polygon's corners. On a polygon with corners sharper than
    the floor (the triangle) they are exact against the polygon the program sees."""
    m = PolygonModel(region)
    region = m.seen         # a sharp polygon's are exact against its corners rounded
    rng = np.random.default_rng(3)
    P, D = _points(region, 2000, rng)
    sd = region.signed_distance(P)
    rho = m.rho
    inside = np.flatnonzero(sd <= -D - R_MIN)
    assert inside.size > 50
    for i in inside:
        p, d = P[i], D[i]
        if d <= rho - R_MIN:
            _, _, _, _, foot = region._classify(p[None])
            h = region._bin - region._A @ p
            q = p if np.all(h >= 0) else foot[0]
            z = np.concatenate([q, [0.0]])
        else:
            z = np.concatenate([p, [d - rho + R_MIN]])
        f, _, _, _ = _rows(m, p, d)
        assert np.all(np.array(f(z)).ravel() <= 1e-9), (p, d)


@pytest.mark.parametrize("region", POLYGONS + ELLIPSES)
def test_the_guessed_lifted_variables_satisfy_the_rows_where_the_point_is_deep(region):
    model = member_model(region).base
    rng = np.random.default_rng(4)
    P, D = _points(region, 400, rng)
    deep = region.signed_distance(P) <= -D - 0.05
    for p, d in zip(P[deep], D[deep]):
        f, _, lo, hi = _rows(model, p, d)
        z = model.site_guess(p[None], np.array([d]))[0]
        assert np.all(np.array(f(z)).ravel() <= 1e-9) and np.all(z >= lo) and np.all(z <= hi)


def test_the_disk_row_is_conservative_by_its_smoothing():
    region = Disk((1.0, -1.0), 1.5)
    m = DiskModel(region)
    rng = np.random.default_rng(5)
    P, D = _points(region, 500, rng)
    row = np.array([float(m.inside(None, ca.DM(p), d)[0]) for p, d in zip(P, D)])
    sd = region.signed_distance(P)
    assert np.all(sd[row <= 0] <= -D[row <= 0])
    assert np.all(row[sd <= -D - 1e-2] <= 0)


def test_the_saturation_bounds_min_one_x_from_above_smoothly():
    x = np.linspace(0.0, 5.0, 2001)
    s = np.array([float(saturation(v)) for v in x])
    assert np.all(s >= np.minimum(1.0, x)) and s.max() <= 1.0051


def test_the_normal_range_contains_every_turned_normal():
    rng = np.random.default_rng(6)
    for _ in range(300):
        th, alpha = rng.uniform(0, 2 * math.pi), rng.uniform(0, math.pi / 2)
        v = rng.normal(size=2) * 3
        n = np.array([math.cos(th), math.sin(th)])
        lo, hi = (float(x) for x in normal_range(ca.DM(n), ca.DM(v), math.sin(alpha)))
        phi = np.linspace(-alpha, alpha, 401)
        speeds = np.cos(th + phi) * v[0] + np.sin(th + phi) * v[1]
        assert lo <= speeds.min() + 1e-12 and hi >= speeds.max() - 1e-12


def test_a_polygon_arc_feature_range_contains_the_normals_within_the_reach():
    """An arc's model: every boundary point within the reach of a sample near the corner has
    its normal's speed inside the model's range (the boundary sampled densely)."""
    region = POLYGONS[0]
    m = PolygonModel(region)
    B = region.boundary_points(4000)
    normals = -region.inward_normal(B)
    rng = np.random.default_rng(7)
    corner = m.W[0]
    checked = 0
    for _ in range(400):
        p = corner + rng.normal(0.0, 0.3, 2)
        v = rng.normal(size=2) * 2
        reach = rng.uniform(0.02, 0.6)
        near = np.hypot(*(B - p).T) <= reach
        if not near.any():
            continue
        dist, F, name = m.features(p)[0]
        if name != ("arc", 0):
            continue
        _, lo, hi = (float(x) for x in m.crossing(ca.DM(p), ca.DM(v), reach, ca.DM(F)))
        speeds = normals[near] @ v
        assert lo <= speeds.min() + 1e-9 and hi >= speeds.max() - 1e-9
        checked += 1
    assert checked > 30


_HEXAGON = [(math.cos(a), 0.7 * math.sin(a)) for a in np.linspace(0, 2 * math.pi, 7)[:-1]]
SHARP = [Rectangle((0.0, 0.0), (4.0, 3.0), angle=0.3),
         Rectangle((0.5, 0.0), (2.0, 1.2), corner_radius=0.05),
         Polygon(_HEXAGON), Polygon(_HEXAGON, corner_radius=0.03)]
"""Polygons with corners sharper than the program's floor (sharp, or rounded less), every
turn at most 90 degrees."""


_SLOW_SHARP = [SHARP[0]] + [pytest.param(r, marks=pytest.mark.slow) for r in SHARP[1:]]
"""The sharp rectangle in the quick tier, the others (0.3-0.5 s each) in the full run."""


@pytest.mark.parametrize("region", _SLOW_SHARP + [pytest.param(POLYGONS[2],
                                                               marks=pytest.mark.slow)])
def test_a_sharp_polygon_is_seen_inside_it_with_its_normals_within_the_pad(region):
    """The polygon the program sees has the same vertices and corners of the floor's radius:
    it lies inside the region (``sd_F <= sd_seen``), and ``pad`` is the largest distance
    between the region's and the seen boundary's points of the same outward normal (their
    support points, from a dense outline of each: an independent computation)."""
    m = PolygonModel(region)
    V = np.asarray(region._V)
    assert m.rho == pytest.approx(CORNER_FLOOR * max_corner_radius(V), rel=1e-12)
    rng = np.random.default_rng(11)
    P, _ = _points(region, 3000, rng)
    assert np.all(region.signed_distance(P) <= m.seen.signed_distance(P) + 1e-12)
    th = np.linspace(0.0, 2 * math.pi, 1500, endpoint=False)
    n = np.stack([np.cos(th), np.sin(th)], axis=-1)
    seen, own = m.seen.boundary_points(40000), np.asarray(region.boundary_points(40000))
    gap = 0.0       # the farthest region point from the seen ones of its normal (support sets)
    for k in range(len(th)):
        hs, ho = seen @ n[k], own @ n[k]
        S, R = seen[hs >= hs.max() - 1e-9], own[ho >= ho.max() - 1e-9]
        d = np.hypot(R[:, None, 0] - S[None, :, 0], R[:, None, 1] - S[None, :, 1])
        gap = max(gap, float(d.min(axis=1).max()))
    assert m.pad - 2e-3 <= gap <= m.pad + 1e-4, (gap, m.pad)     # the outlines spaced 1e-4 m


def test_a_polygon_rounded_past_the_floor_is_seen_as_it_is():
    for region in (as_problem("mocap-rectangle").geometry.region, POLYGONS[0], POLYGONS[3]):
        m = PolygonModel(region)
        assert m.seen is region and m.pad == 0.0 and m.rho == region.corner_radius


ACUTE_MISSES = ("one feature's range turns its normal by at most 90 degrees: where the reach "
                "passes a corner that turns more (this quadrilateral's 108 degrees) it misses "
                "the normals beyond, sharp or rounded (corners of 0.2 m: 11 of 352 samples, "
                "by up to 0.37 m/s); the certificate, exact, rejects the plans where it "
                "matters")


@pytest.mark.parametrize("region", _SLOW_SHARP + [pytest.param(
    POLYGONS[1], marks=[pytest.mark.slow, pytest.mark.xfail(strict=True, reason=ACUTE_MISSES)])])
def test_a_polygon_crossing_range_contains_the_regions_normals_within_the_reach(region):
    """Condition 6's model of the nearest feature (of the seen polygon, the reach widened by
    ``pad``) against the region's own exact range (``normal_speed_range``, the certificate's:
    a sharp corner's whole cone), at samples about the vertices; where the region's boundary
    is within the reach, the feature's distance is within the gate's band. Without the pad
    the sharp rectangle's ranges miss (the check can fail)."""
    m = PolygonModel(region)
    V = np.asarray(region._V)

    def misses(pad):
        rng = np.random.default_rng(7)
        m.pad, out, checked = pad, 0, 0
        for _ in range(250):
            p = V[rng.integers(len(V))] + rng.normal(0.0, 0.3, 2)
            v = rng.normal(size=2) * 2
            reach = rng.uniform(0.02, 0.6)
            lo_t, hi_t = (float(np.ravel(x)[0]) for x in
                          region.normal_speed_range(p[None], v[None], reach))
            if not np.isfinite(lo_t):
                continue
            _, F, _ = m.features(p)[0]
            sd, lo, hi = (float(x) for x in m.crossing(ca.DM(p), ca.DM(v), reach, ca.DM(F)))
            sg = float(m.gate(ca.DM(sd), ca.DM(F)))
            out += (lo > lo_t + 1e-9) or (hi < hi_t - 1e-9) or abs(sg) > reach + 1e-9
            checked += 1
        return out, checked

    pad = m.pad
    out, checked = misses(pad)
    assert checked > 120 and out == 0, f"{out} of {checked} samples missed"
    if region is SHARP[0]:
        assert misses(0.0)[0] > 10


ELLIPSE_RANGE_MISSES = ("the ellipse's model takes the turn of the normals within the reach "
                        "from the curvature at the sample's radial projection: off a circle "
                        "it misses boundary points' normal speeds (README's ellipse's shape: 57 "
                        "of 249 samples, by up to 1.3 m/s); the certificate, exact, rejects "
                        "the plans where it matters (a user's 2 x 0.5 m ellipse: condition 6 "
                        "at the receding horizon's SXS from 4.43 s)")


@pytest.mark.parametrize("region", [
    pytest.param(ELLIPSES[0], marks=pytest.mark.xfail(strict=True, reason=ELLIPSE_RANGE_MISSES)),
    pytest.param(ELLIPSES[1], marks=pytest.mark.xfail(strict=True, reason=ELLIPSE_RANGE_MISSES)),
    pytest.param(Ellipse((0.0, 0.0), (2.0, 0.5), 0.3),
                 marks=pytest.mark.xfail(strict=True, reason=ELLIPSE_RANGE_MISSES)),
    ELLIPSES[2]])
def test_an_ellipse_crossing_range_contains_the_normals_within_the_reach(region):
    """As the polygon's arc above: every boundary point within the reach of a sample near the
    boundary has its normal's speed inside the model's range. Holds on a circle; off it, not
    yet (strict: a fix makes these fail until the marks go)."""
    m = EllipseModel(region)
    B = region.boundary_points(4000)
    normals = -region.inward_normal(B)
    rng = np.random.default_rng(7)
    misses = checked = 0
    worst = 0.0
    for _ in range(300):
        p = B[rng.integers(len(B))] + rng.normal(0.0, 0.15, 2)
        v = rng.normal(size=2) * 2
        reach = rng.uniform(0.02, 0.6)
        near = np.hypot(*(B - p).T) <= reach
        if not near.any():
            continue
        _, lo, hi = (float(x) for x in m.crossing(ca.DM(p), ca.DM(v), reach, None))
        speeds = normals[near] @ v
        miss = max(lo - speeds.min(), speeds.max() - hi)
        misses += bool(miss > 1e-9)
        worst = max(worst, miss)
        checked += 1
    assert checked > 200 and misses == 0, (f"{misses} of {checked} samples have a normal speed "
                                           f"outside the range, by up to {worst:.3g} m/s")


@pytest.mark.parametrize("name", ["mocap-rectangle",
                                  # the same lifted rows in the body frame (2 s): full tier
                                  pytest.param("convoy", marks=pytest.mark.slow)])
def test_a_program_on_each_geometry_has_one_site_per_membership_row(name):
    """Polygons (static and moving in the body frame) get lifted sites; the initial guess
    fills them so that their rows hold wherever the guessed point is deep enough."""
    prog = PlaneProgram(name, "XS", NlpOptions(transitions="optimal"))
    assert prog._sites and prog.n_var > prog.n_base
    assert len(prog.features) == 2          # the exit and the return
    pb = as_problem(name)
    x = prog.initial_guess(0.0, 0.0, 0.0141, _start(pb))
    assert np.all(np.isfinite(x)) and x.shape == (prog.n_var,)


def _start(pb):
    from planner.nlp.plane_plans import rest_start
    return rest_start(pb.geometry, start_point(pb, 0.5, 0), 0.0, 0)


def test_the_start_point_is_as_deep_as_the_cushion_on_a_polygon():
    """The anchor along the boundary normal crosses a rectangle's medial axis (0.708 m deep
    for the 0.9 m cushion on mocap-rectangle); the start point is moved until it is 0.9 m."""
    pb = as_problem("mocap-rectangle")
    pos = list(pb.geometry.position)
    anchor = pb.point_at_depth(0.9)[pos]
    assert -pb.geometry.signed_distance(anchor[None], 0.0)[0] < 0.8
    p = start_point(pb, 0.9, 0)
    assert -pb.geometry.signed_distance(p[None], 0.0)[0] == pytest.approx(0.9, abs=1e-9)
    # a point already deep enough stays; a depth beyond the region's is its deepest point
    assert np.array_equal(at_depth(pb.geometry, p, 0.5, 0.0, 0), p)
    deepest = at_depth(pb.geometry, p, 5.0, 0.0, 0)
    assert -pb.geometry.signed_distance(deepest[None], 0.0)[0] == pytest.approx(
        pb.geometry.members[0].max_depth)


def test_a_moving_members_model_is_its_regions_in_the_body_frame():
    pb = as_problem("convoy")
    member = pb.geometry.members[0]
    assert isinstance(member, MovingRegion)
    model = member_model(member)
    p, t = ca.DM([0.3, -0.2]), 1.7
    q = np.array(model.local(p, t)).ravel()
    assert np.allclose(q, np.asarray(member.to_body(np.array([0.3, -0.2]), t)).ravel())


def test_the_continuity_repair_integrates_the_programs_pieces_and_meets_a_fixed_end():
    """:func:`planner.nlp.continuity.integrate` against the kinematics' own constant-jerk piece
    (:func:`planner.kinematics.jerk_piece`), and a repaired transition lands on its fixed end
    with the least change of its inner accelerations (any other landing change is larger)."""
    from planner.kinematics import jerk_piece
    from planner.nlp.plane_starts import continuous, integrate

    rng = np.random.default_rng(3)
    z0, acc, h = rng.normal(size=6), rng.normal(size=(5, 2)), 0.13
    P, V = integrate(z0, acc, h)
    p, v, a = z0[0:2], z0[2:4], z0[4:6]
    for k in range(5):
        _, (p, v, _) = jerk_piece(p, v, a, (acc[k] - a) / h, h)
        a = acc[k]
        assert np.allclose(P[k], p, atol=1e-12) and np.allclose(V[k], v, atol=1e-12)
    end = rng.normal(size=6)
    Z = continuous(z0, acc, h, end)
    assert np.allclose(Z[-1], end)
    P, V = integrate(z0, Z[:, 4:6], h)
    assert np.allclose(P[-1], end[0:2], atol=1e-10) and np.allclose(V[-1], end[2:4], atol=1e-10)
    change = Z[:-1, 4:6] - acc[:-1]

    def landing(d):         # the end's position and velocity (x axis) after the change d
        P, V = integrate(z0, np.vstack([acc[:-1] + d, end[4:6]]), h)
        return np.array([P[-1, 0], V[-1, 0]])

    M = np.column_stack([landing(np.outer(np.eye(4)[i], [1.0, 0.0])) - landing(np.zeros((4, 2)))
                         for i in range(4)])
    for _ in range(5):      # any other landing change: this one plus a move that keeps the end
        d = rng.normal(size=4)
        keep = d - np.linalg.pinv(M) @ (M @ d)
        other = change.copy()
        other[:, 0] += keep
        assert np.allclose(landing(other), landing(change), atol=1e-9)
        assert np.linalg.norm(change) <= np.linalg.norm(other) + 1e-12


def test_a_broken_start_is_repaired_onto_the_programs_continuity_rows():
    """A start of the program with every variable perturbed by 5 % breaks the continuity,
    lift and sums rows; :meth:`PlaneProgram.continuous` puts it back on them (the rows'
    residual below 1e-9), and leaves a start that is on them unchanged."""
    from planner.nlp.plane import PlaneStart, program

    pb = as_problem("mocap-rectangle")
    prog = program(pb, "SXS", NlpOptions(transitions="optimal"))
    st = PlaneStart(tuple(start_point(pb, 0.9, 0)), (0.3, 0.1))
    x = prog.initial_guess(0.0, 0.0, 0.05, st)
    p = prog.parameters(0.0, 0.0, 0.05, st)
    rows = np.array([t.startswith(("continuity", "lift", "sums")) for t in prog.tags])
    noisy = x * (1.0 + 0.05 * np.random.default_rng(0).standard_normal(x.size))
    assert np.abs(prog.constraints(noisy, p)[rows]).max() > 0.1
    fixed = prog.continuous(noisy, p)
    assert np.abs(prog.constraints(fixed, p)[rows]).max() < 1e-9
    assert np.array_equal(prog.continuous(fixed, p), fixed)


def test_the_best_certified_alternative_feature_is_kept():
    """:func:`planner.nlp.ladder.best_alternative` solves each alternative choice of the
    crossing features warm with those features, and keeps the certified plan of the largest
    share: a better one that fails the certificate is not taken, nor a poorer certified one."""
    from types import SimpleNamespace

    from planner.nlp.ladder import LadderResult, Outcome, best_alternative
    from planner.nlp.program import ProgramSolution
    from planner.scenario import Limits

    def solution(share, alternatives=()):
        return ProgramSolution((), share, "Solve_Succeeded", True, 5, 1.0, f"warm {share}",
                               alternatives)

    shares = {"a": 0.50, "b": 0.70, "c": 0.60}      # "b" fails its certificate
    seen = []

    class Program:
        problem = SimpleNamespace(limits=Limits())

        def solve(self, t0, E1, E2, depth, *, vmax, amax, warm, features):
            seen.append((warm, features["X0 return"]))
            return solution(shares[features["X0 return"]])

    first = solution(0.55, ({"X0 return": "a"}, {"X0 return": "b"}, {"X0 return": "c"}))
    res = LadderResult(first, ["segments"], "certificate", (), first.warm_start)
    out = best_alternative(Program(), res, t0=0.0, E1=0.0, E2=0.01, depth=None,
                           segments_of=lambda sol: [sol.share],
                           certify=lambda segs, lim: SimpleNamespace(
                               passed=segs[0] != 0.70, failures=["condition 6"]))
    assert seen == [("warm 0.55", "a"), ("warm 0.55", "b"), ("warm 0.55", "c")]
    assert out.solution.share == 0.60 and out.segments == [0.60]
    assert [a.outcome for a in out.attempts] == [Outcome.CERTIFIED, Outcome.NOT_CERTIFIED,
                                                 Outcome.CERTIFIED]


def test_the_neighbour_rung_solves_on_the_next_feature_of_the_transition_nearest_a_junction(
        monkeypatch):
    """The ladder's ``"neighbour"`` rung (:func:`planner.nlp.ladder.climb`) solves from the
    warm start with condition 6 on :meth:`PlaneProgram.neighbour_choice` of its point, fixed;
    it is skipped, with no attempt, where there is no next feature. On mocap-rectangle at 25.9
    s of a tracked mission (seed 4, ``--remeasure 0.5``) every other rung failed on the
    nearest feature (an edge 1.8 mm from the crossing, its corner arc 74 mm) and the warm
    solve on the arc certified in 22 iterations."""
    from types import SimpleNamespace

    from planner.nlp import ladder
    from planner.nlp.ladder import Outcome, climb
    from planner.nlp.program import ProgramSolution
    from planner.scenario import Limits

    seen = []

    class Program:
        problem = SimpleNamespace(limits=Limits())
        lbw, ubw = np.zeros(2), np.ones(2)

        def __init__(self, neighbour):
            self.neighbour = neighbour

        def shifted(self, warm, t0):
            return np.full(2, 0.5)

        def parameters(self, *args):
            return np.zeros(3)

        def neighbour_choice(self, x, p):
            return self.neighbour

        def solve(self, t0, E1, E2, depth, *, vmax, amax, radial_speed, warm=None,
                  features=None, **kw):
            seen.append((warm, features))
            ok = features is not None
            return ProgramSolution((), 0.4, "Solve_Succeeded" if ok else "Infeasible", ok, 22,
                                   1.0, "its warm start" if ok else None)

    common = dict(t0=25.9, E1=2e-4, E2=1e-4, depth=None, warm="the spliced start",
                  segments_of=lambda sol: ["segment"],
                  certify=lambda segs, lim: SimpleNamespace(passed=True))
    res = climb(Program({"X0 exit": "arc 1"}), ["warm", "neighbour"], **common)
    assert seen == [("the spliced start", None), ("the spliced start", {"X0 exit": "arc 1"})]
    assert [(a.name, a.outcome) for a in res.attempts] == [
        ("warm", Outcome.SOLVER_FAILED), ("neighbour", Outcome.CERTIFIED)]
    seen.clear()
    res = climb(Program(None), ["warm", "neighbour"], **common)
    assert seen == [("the spliced start", None)] and not res.found
    assert [a.name for a in res.attempts] == ["warm"]
    # a plan that fails only on a limit between the samples: the tightened retry keeps the
    # neighbour's features (without them the solve would read the nearest ones again)
    seen.clear()
    failures = iter([SimpleNamespace(passed=False, failures=["limits"]),
                     SimpleNamespace(passed=True)])
    monkeypatch.setattr(ladder, "tightened", lambda cert, vm, am: (vm, am))
    climb(Program({"X0 exit": "arc 1"}), ["warm", "neighbour"],
          **dict(common, certify=lambda segs, lim: next(failures)))
    assert seen == [("the spliced start", None), ("the spliced start", {"X0 exit": "arc 1"}),
                    ("its warm start", {"X0 exit": "arc 1"})]


@pytest.mark.slow   # 3 s: a program built
def test_the_neighbour_choice_moves_one_transition_to_its_next_feature():
    """:meth:`PlaneProgram.neighbour_choice` on mocap-rectangle's rounded rectangle: the
    nearest feature per transition, but the transition of the least gap from its nearest to
    its next feature takes the next one; where that gap is within ``JUNCTION`` it is
    :meth:`PlaneProgram.crossing_choice`'s alternative."""
    from planner.nlp.plane import JUNCTION, PlaneStart, program

    pb = as_problem("mocap-rectangle")
    prog = program(pb, "XS", NlpOptions(transitions="optimal"))
    for start in (PlaneStart((1.38, 0.36), (3.98, 6.74)), PlaneStart((1.2, -0.9), (0.2, -7.6))):
        p = prog.parameters(0.0, 2e-4, 1e-4, start, 8.4, 39.5)
        x = prog.initial_guess(0.0, 2e-4, 1e-4, start, 8.4, 39.5)
        cands = prog.crossing_candidates(x, p)
        nearest, alts = prog.crossing_choice(x, p)
        neighbour = prog.neighbour_choice(x, p)
        gaps = {t: c[1][0] - c[0][0] for t, c in cands.items() if len(c) > 1}
        moved = min(gaps, key=gaps.get)
        for t, c in cands.items():
            assert np.array_equal(neighbour[t], c[1][1] if t == moved else c[0][1])
            assert np.array_equal(nearest[t], c[0][1])
        if gaps[moved] <= JUNCTION:
            assert len(alts) == 1 and prog._same(alts[0], neighbour)
        else:
            assert alts == ()


# -- keeping out of the other members of a union ---------------------------------------------
KEEP_OUT = [Disk((0.5, -0.3), 0.8)] + ELLIPSES + POLYGONS


def _keep_out(model):
    """The keeping-out rows as a function of their direction ``n``, ``p`` and ``D``."""
    sink = _Sink()
    p, D = ca.SX.sym("p", 2), ca.SX.sym("D")
    rows = model.outside(sink, p, D)
    (n, _, _), = sink.vars
    return ca.Function("rows", [n, p, D], [ca.vertcat(*rows)])


def _model(region):
    return member_model(region).base


def _outside(region, n, seed, pad, least):
    """``n`` random points about ``region`` (its box padded by ``pad``), those at least
    ``least`` outside it, and their signed distances."""
    lo, hi = np.array(region.bounding_box()).reshape(2, 2)
    pts = np.random.default_rng(seed).uniform(lo - pad, hi + pad, (n, 2))
    sd = np.asarray(region.signed_distance(pts))
    return pts[sd > least], sd[sd > least]


@pytest.mark.parametrize("region", KEEP_OUT)
def test_the_keeping_out_rows_are_exact_at_the_normal_and_conservative_elsewhere(region):
    """``sd(p) = max_{|n| <= 1} min_i (n . p - h_i(n))`` outside a convex region: on a fine
    grid of unit directions the best value is the region's own signed distance, and no
    direction of the unit disk gives more (so the rows never let ``p`` closer than ``D``)."""
    rng = np.random.default_rng(5)
    model = _model(region)
    pts, sd = _outside(region, 14, 7, 1.5, 0.02)
    ang = np.linspace(0.0, 2 * math.pi, 2001)
    unit = np.column_stack([np.cos(ang), np.sin(ang)])
    inner = rng.uniform(-1, 1, (400, 2))
    inner = inner[np.hypot(inner[:, 0], inner[:, 1]) <= 1.0]
    f = _keep_out(model)
    for p, d in zip(pts, sd):
        # rows are D - (n . p - h_i) after |n|^2 - 1: the value n . p - max_i h_i
        val = lambda ns: -np.array(f(ns.T, p, 0.0))[1:].max(axis=0)    # noqa: E731
        k = int(np.argmax(val(unit)))       # refined about the grid's best direction
        fine = ang[k] + np.linspace(-4e-3, 4e-3, 4001)
        best = val(np.column_stack([np.cos(fine), np.sin(fine)])).max()
        assert abs(best - d) <= 4e-6 * max(1.0, d)      # the fine grid: 2e-6 rad
        assert val(inner).max() <= d + 1e-9


@pytest.mark.parametrize("region", KEEP_OUT)
def test_the_keeping_out_guess_satisfies_the_rows_where_the_point_is_out_by_D(region):
    model = _model(region)
    pts, sd = _outside(region, 80, 6, 1.0, 0.01)
    guess = model.keep_out.site_guess(pts, 0.999 * sd)
    rows = np.array(_keep_out(model)(guess.T, pts.T, 0.999 * sd[None, :]))
    assert rows.shape[1] == len(pts) and np.all(rows <= 1e-9)


@pytest.mark.parametrize("region", KEEP_OUT)
def test_the_keeping_out_rows_are_smooth(region):
    sink = _Sink()
    p, v = ca.SX.sym("p", 2), ca.SX.sym("v", 2)
    rows = _model(region).outside(sink, p, ca.SX.sym("D"), v, 0.05)
    assert _no_kinks(ca.vertcat(*rows))


def test_a_constant_jerk_piece_crosses_a_line_by_at_most_the_keeping_out_sweep():
    """Between the samples (``h / 2`` apart) the reference crosses a sample's separating line
    ``n . x = const`` by at most ``delta |n . v| + 7 amax h^2 / 192``, ``delta = h / 4``, on a
    piece of constant jerk whose end accelerations are within ``amax``
    (:meth:`planner.nlp.plane.PlaneProgram._clear`); checked densely on random pieces, at the
    knot and mid-piece samples both ways."""
    rng = np.random.default_rng(8)
    m = 4000
    amax, h = rng.uniform(1.0, 40.0, m), rng.uniform(0.01, 0.3, m)

    def turn():
        t = rng.uniform(0, 2 * math.pi, m)
        return np.stack([np.cos(t), np.sin(t)], 1)

    a0 = (amax * rng.uniform(0, 1, m))[:, None] * turn()
    a1 = (amax * rng.uniform(0, 1, m))[:, None] * turn()
    p0, v0, n = rng.normal(0, 1, (m, 2)), rng.normal(0, 3, (m, 2)), turn()
    j = (a1 - a0) / h[:, None]
    at = lambda t: (p0 + v0 * t + a0 * t * t / 2 + j * t ** 3 / 6,            # noqa: E731
                    v0 + a0 * t + j * t * t / 2)
    worst = 0.0
    for f in (0.0, 0.5, 1.0):            # the samples: a knot, the mid-piece, the next knot
        ts = (f * h)[:, None]
        xs, vs = (np.sum(n * z, axis=1)[:, None] for z in at(ts))
        taus = np.clip(ts + np.linspace(-0.25, 0.25, 41)[None, :] * h[:, None], 0.0, h[:, None])
        xt = np.stack([np.sum(n * at(taus[:, [k]])[0], axis=1) for k in range(41)], 1)
        bound = h[:, None] / 4 * np.abs(vs) + 7 * (amax * h * h)[:, None] / 192
        worst = max(worst, float(((xs - xt) / bound).max()))
    assert worst <= 1.0 + 1e-12 and worst > 0.5      # sound, and not loose by a factor 2
