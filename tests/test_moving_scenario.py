"""The scenario side of a moving feedback region: the keys, the compiled shapes against closed
forms, the checks sampled over the mission (a brief crossing cannot be missed), the built-ins."""

import math
import tomllib
from pathlib import Path

import numpy as np
import pytest
from command import optimize

import planner.reachable as reachable_module
import planner.scenario as scenario_module
import planner.scenario.files as scenario_files
import planner.shapes as shapes_module
from planner.motion import CarriedPath, MovingRegion, MovingUnion
from planner.paths import WaypointRoute
from planner.motion import RegionMotion
from planner.regions import Disk, Ellipse, Polygon, Rectangle, Union
from planner.scenario import (
    BUILTIN_SCENARIOS,
    Motion,
    Region,
    ScenarioError,
    load_scenario,
    sampled_lower_bound,
    scenario_from_dict,
    scenario_to_toml,
)

W = math.pi / 5     # the paper-simulation path's rate


def _disk_crossing(depth, *, resolution=None, monkeypatch=None):
    """A static unit disk (the start) and a disk of 0.3 m falling at 3 m/s past the paper's
    path circle (radius 2, rate pi/5) so that at t = 10 s, when the path is at (2, 0), the
    falling disk's centre is at (2.3 - depth, 0): the path is ``depth`` inside it for a few ms
    (``depth < 0``: that far outside)."""
    if monkeypatch is not None:
        monkeypatch.setattr(shapes_module, "MOVING_RESOLUTION", resolution)
    return scenario_from_dict({
        "regions": [{"kind": "disk", "center": [0.0, 0.0], "radius": 1.0},
                    {"kind": "disk", "center": [2.3 - depth, 30.0], "radius": 0.3,
                     "motion": {"kind": "linear", "velocity": [0.0, -3.0]}}],
        "design": {"cushion": 0.25}, "simulation": {"duration": 12.0}})


def _true_path_distance(sc, step=1e-5):
    """``sd(g(t), t)`` near t = 10 s on a grid far finer than the scenario's."""
    t = np.arange(9.9, 10.1, step)
    g = sc.shapes.path.position(t)
    return float(np.min(sc.shapes.region.signed_distance(g, t)))


# -- keys -------------------------------------------------------------------------------------

def test_a_static_scenario_compiles_as_before():
    sh = BUILTIN_SCENARIOS["paper-simulation"]().shapes
    assert not sh.moving and sh.horizon is None and sh.clearance_bound is None
    assert isinstance(sh.region, Disk) and len(sh.samples[0]) == shapes_module.PATH_SAMPLES + 1


def test_motion_keeps_its_kind_keys_and_needs_the_required_ones():
    m = Motion(kind="lemniscate", half_width=1.0, rate=0.1, radius=3.0, angle=0.2)
    assert m.radius is None and m.angle == 0.2
    with pytest.raises(ScenarioError, match=r"^region\.motion\.points = \(not set\): required"):
        Motion(kind="waypoints", speed=1.0)
    with pytest.raises(ScenarioError, match=r"^region\.motion\.rate = 0\.0: must be non-zero"):
        Motion(kind="circle", radius=1.0, rate=0.0)
    with pytest.raises(ScenarioError, match=r"^region\.motion\.points: points 0 and 1 coincide"):
        Motion(kind="waypoints", points=((0, 0), (0, 0), (1, 1)), speed=1.0)


def test_each_motion_kind_builds_the_motion_it_names():
    cases = [(Motion(kind="circle", radius=1.5, rate=0.2, phase=0.3, spin=0.1),
              lambda t: 1.5 * np.array([math.cos(0.3 + 0.2 * t), math.sin(0.3 + 0.2 * t)])),
             (Motion(kind="linear", velocity=(0.1, -0.2)), lambda t: np.array([0.1, -0.2]) * t),
             (Motion(kind="waypoints", points=((1, 1), (3, 1), (3, 2)), speed=0.5, closed=False),
              lambda t: WaypointRoute(((1, 1), (3, 1), (3, 2)), 0.5, False).position(t)
              - np.array([1.0, 1.0]))]                # the route less its first point
    for spec, c in cases:
        m = spec.build()
        for t in (0.0, 1.0, 2.5):
            np.testing.assert_allclose(m.translation(t)[0], c(t), atol=1e-12)
        assert m.spin == spec.spin


def test_motion_tables_round_trip_through_toml_for_one_region_and_several():
    sc = BUILTIN_SCENARIOS["two-zones"]()
    moving = sc.replace(region=(sc.regions[0], Region(
        kind="ellipse", center=(2.1, 0.0), semi_axes=(0.6, 0.45), angle=0.3,
        motion=Motion(kind="circle", radius=0.1, rate=0.3, spin=0.2))))
    text = scenario_to_toml(moving)
    assert "[regions.motion]\nkind = \"circle\"\nradius = 0.1  # m\n" in text
    assert tomllib.loads(text)["regions"][1]["motion"]["spin"] == 0.2
    assert scenario_from_dict(tomllib.loads(text)) == moving
    assert moving.shapes.moving and isinstance(moving.shapes.region, MovingUnion)
    for name in ("carrier", "convoy"):
        sc = BUILTIN_SCENARIOS[name]()
        assert scenario_from_dict(tomllib.loads(scenario_to_toml(sc))) == sc


def test_dotted_overrides_of_the_motion():
    sc = BUILTIN_SCENARIOS["carrier"]()
    faster = sc.replace({"region.motion.rate": 0.1, "region.motion.spin": 0.05})
    assert (faster.region.motion.rate, faster.region.motion.spin,
            faster.region.motion.radius) == (0.1, 0.05, 1.5)
    assert faster.region.radius == sc.region.radius
    with pytest.raises(ScenarioError, match=r"unknown key of \[region.motion\]; did you mean "
                                            r"'rate'\?"):
        sc.replace({"region.motion.rat": 0.1})
    with pytest.raises(ScenarioError, match=r"^region\.motion\.velocity = \(not set\): "
                                            r"required for a 'linear' motion"):
        sc.replace({"region.motion.kind": "linear"})
    linear = sc.replace({"region.motion.kind": "linear", "region.motion.velocity": (0.1, 0.0),
                         "system.x0": (0.1, 0.2, 0.0), "system.xhat0": (0.2, 0.3, 0.5)})
    assert linear.region.motion == Motion(kind="linear", velocity=(0.1, 0.0))
    static = BUILTIN_SCENARIOS["paper-simulation"]()
    with pytest.raises(ScenarioError, match=r"^region\.motion\.radius = \(not set\)"):
        static.replace({"region.motion.rate": 0.1})


def test_a_sweep_varies_a_motion_key():
    from dwellplan.sweep import SweepError, sweep_from_dict

    spec = sweep_from_dict({"scenario": "carrier", "designs": ["smootherstep"],
                            "grid": {"region.motion.rate": [0.1, 0.15]}})
    assert [p.scenario.region.motion.rate for p in spec.points] == [0.1, 0.15]
    with pytest.raises(SweepError, match="has no motion"):
        sweep_from_dict({"designs": ["smootherstep"], "grid": {"region.motion.rate": [0.1]}})


def test_defaults_fit_where_the_region_is_at_time_zero(tmp_path):
    f = tmp_path / "orbit.toml"
    f.write_text("[region.motion]\nkind = \"circle\"\nradius = 1.5\nrate = 0.2\nphase = 1.0\n"
                 "[path]\nradius = 3.5\nrate = 0.35\n")
    sc = load_scenario(f)
    centre = 1.5 * np.array([math.cos(1.0), math.sin(1.0)])     # the disk's centre at t = 0
    # the file has its own region and path: the state starts at the reference's start, 0.9 m
    # (the cushion) inside the unit disk where it is at t = 0, on its radius towards g(0) =
    # (3.5, 0) (issue 31)
    g0 = np.array([3.5, 0.0])
    start = centre + 0.1 * (g0 - centre) / np.linalg.norm(g0 - centre)
    np.testing.assert_allclose(sc.system.x0[:2], start, atol=1e-9)
    depth = float(sc.shapes.region.signed_distance(np.array(sc.system.x0[:2]), 0.0))
    assert depth == pytest.approx(-0.9, abs=1e-9)


# -- compiled shapes against closed forms -----------------------------------------------------

def test_carrier_distances_are_the_closed_form_at_each_sample_time():
    sc = BUILTIN_SCENARIOS["carrier"]()
    sh = sc.shapes
    t, g = sh.samples[0], sh.samples[1]
    assert isinstance(sh.region, MovingRegion) and sh.horizon == sc.simulation.duration
    assert t[0] == 0.0 and t[-1] == sc.simulation.duration
    w = math.pi / 9
    np.testing.assert_allclose(g, 3.5 * np.column_stack([np.cos(w * t), np.sin(w * t)]),
                               atol=1e-12)
    centre = 1.5 * np.column_stack([np.cos(0.2 * t), np.sin(0.2 * t)])
    np.testing.assert_allclose(sh.distances, np.hypot(*(g - centre).T) - 1.0, atol=1e-12)
    # the least distance 3.5 - 1.5 - 1 = 1 m is at t = 0 (the two angles agree)
    assert abs(sh.clearance - 1.0) < 1e-12
    lip = 3.5 * w + 0.3                     # the path's speed plus the disk's
    h = t[1] - t[0]
    assert lip * h / 2 <= shapes_module.MOVING_RESOLUTION
    assert sh.clearance_bound == pytest.approx(sampled_lower_bound(sh.distances, h, lip),
                                               abs=1e-12)
    assert 1.0 - shapes_module.MOVING_RESOLUTION <= sh.clearance_bound < 1.0


def test_convoy_path_is_the_route_carried_by_the_translation():
    sc = BUILTIN_SCENARIOS["convoy"]()
    sh, route = sc.shapes, sc.path.shape()
    assert isinstance(sh.path, CarriedPath) and sh.path.path == route
    t = sh.samples[0]
    np.testing.assert_allclose(sh.samples[1], route.position(t) + np.outer(t, (0.25, 0.0)),
                               atol=1e-12)
    np.testing.assert_allclose(sh.samples[2], route.velocity(t) + np.array([0.25, 0.0]),
                               atol=1e-12)
    # riding with the region, the route keeps its distance to the deck: mocap-rectangle's
    deck = BUILTIN_SCENARIOS["mocap-rectangle"]().shapes.region
    np.testing.assert_allclose(sh.distances, deck.signed_distance(route.position(t)),
                               atol=1e-12)


def test_a_carried_circle_turns_at_the_closed_form_rate():
    sc = scenario_from_dict({"region": {"motion": {"kind": "linear", "velocity": [0.3, 0.1]}},
                             "path": {"frame": "region"}})
    assert sc.path.others == "heading"      # the polar angle is a world circle's
    t = sc.shapes.samples[0]
    v = 2.0 * W * np.column_stack([-np.sin(W * t), np.cos(W * t)]) + np.array([0.3, 0.1])
    a = -2.0 * W * W * np.column_stack([np.cos(W * t), np.sin(W * t)])
    rate = (v[:, 0] * a[:, 1] - v[:, 1] * a[:, 0]) / np.sum(v * v, axis=1)
    assert sc.shapes.max_turn_rate == pytest.approx(float(np.max(np.abs(rate))), rel=1e-9)


def test_anchors_of_a_moving_union_are_the_nearest_placed_members():
    sc = _disk_crossing(-0.5)
    region = sc.shapes.region
    t = np.array([0.0, 9.5, 10.0, 12.0])
    g, gd, gdd = sc.shapes.path.state(t)
    foot, normal = shapes_module.anchors(region, g, gd, gdd, t)
    for k, tk in enumerate(t):
        placed = Union((Disk((0.0, 0.0), 1.0), Disk((2.8, 30.0 - 3.0 * tk), 0.3)))
        np.testing.assert_allclose(foot[k], placed.closest_point(g[k:k + 1])[0], atol=1e-12)
        np.testing.assert_allclose(normal[k], placed.inward_normal(g[k:k + 1])[0], atol=1e-12)


def test_the_box_in_time_holds_the_moving_region():
    sc = BUILTIN_SCENARIOS["carrier"]()
    member = sc.shapes.region
    t = sc.shapes.samples[0][::50]
    x0, y0, x1, y1 = reachable_module.box_in_time(member, t)
    tt = np.linspace(0.0, 30.0, 777)
    pts = np.concatenate([member.boundary_points(s, 200) for s in tt])
    assert np.all((pts[:, 0] >= x0) & (pts[:, 0] <= x1) & (pts[:, 1] >= y0) & (pts[:, 1] <= y1))
    # the orbit 1.5 m plus the radius 1 m: the box is at most a few mm larger
    assert max(abs(v) for v in (x0, y0, x1, y1)) < 2.5 + 0.01


def test_the_sampled_lower_bound_is_a_bound():
    rng = np.random.default_rng(3)
    for _ in range(20):     # f(t) = a sin(w t + p), |f'| <= a w
        a, w, p = rng.uniform(0.1, 2.0), rng.uniform(0.5, 20.0), rng.uniform(0, 6.3)
        t = np.linspace(0.0, 1.0, 41)
        lo = sampled_lower_bound(a * np.sin(w * t + p), t[1] - t[0], a * w)
        fine = np.linspace(0.0, 1.0, 200001)
        assert lo <= float(np.min(a * np.sin(w * fine + p))) + 1e-12


# -- checks over the mission ------------------------------------------------------------------

def test_a_brief_crossing_of_the_path_is_refused():
    sc_clear = _disk_crossing(-0.02)        # 2 cm clear at t = 10 s: accepted
    assert _true_path_distance(sc_clear) == pytest.approx(0.02, abs=1e-6)
    assert sc_clear.shapes.clearance == pytest.approx(0.02, abs=1e-4)
    assert sc_clear.shapes.clearance_bound <= _true_path_distance(sc_clear)
    with pytest.raises(ScenarioError, match=r"^path: enters F at t = (9\.99[89]|10\.00[0-2]) "
                                            r"s, .* and goes 9\.\d+e-05 m deep"):
        _disk_crossing(1e-4)                # 0.1 mm deep for about 4 ms around t = 10 s


def test_a_crossing_between_coarse_samples_is_still_refused(monkeypatch):
    # samples every 23 ms over a 4 ms dip: none lands in it, the margin refuses it
    coarse = {"MOVING_RESOLUTION": 0.05, "PATH_SAMPLES": 500}
    for name, value in coarse.items():
        monkeypatch.setattr(shapes_module, name, value)
    monkeypatch.setattr(scenario_module.Scenario, "_check_cross_fields", lambda self: None)
    sc = _disk_crossing(1e-4)
    assert sc.shapes.samples[0][1] > 0.02
    assert _true_path_distance(sc) < 0 < sc.shapes.clearance
    monkeypatch.undo()
    for name, value in coarse.items():
        monkeypatch.setattr(shapes_module, name, value)
    with pytest.raises(ScenarioError, match=r"^path: comes within .* it may enter F between "
                                            r"the samples"):
        _disk_crossing(1e-4)


def _falling_member(gap):
    """A unit disk at the origin and a disk of 0.3 m falling at 0.5 m/s whose edge passes
    ``gap`` from the unit disk's at t = 10 s (``gap < 0``: they overlap), the path a circle of
    3 m well outside both."""
    return scenario_from_dict({
        "regions": [{"kind": "disk", "center": [0.0, 0.0], "radius": 1.0},
                    {"kind": "disk", "center": [1.3 + gap, 5.0], "radius": 0.3,
                     "motion": {"kind": "linear", "velocity": [0.0, -0.5]}}],
        "path": {"radius": 3.0, "rate": 0.3}, "design": {"cushion": 0.25},
        "simulation": {"duration": 12.0}})


def test_members_that_meet_at_some_time_are_refused():
    assert _falling_member(0.05).shapes.moving
    with pytest.raises(ScenarioError, match=r"^regions: regions 0 and 1 overlap at t = "
                                            r"(9\.[89]\d\d|10\.[01]\d\d) s"):
        _falling_member(-2e-3)              # 2 mm deep for about 0.3 s around t = 10 s
    with pytest.raises(ScenarioError, match=r"^regions: regions 0 and 1 come within 0\.003 m "
                                            r"of each other at t = 10\.0\d\d s"):
        _falling_member(3e-3)
    with pytest.raises(ScenarioError, match=r"^regions: regions 0 and 1 overlap$"):
        scenario_from_dict({"regions": [
            {"kind": "disk", "center": [0.0, 0.0], "radius": 1.0},
            {"kind": "disk", "center": [1.5, 0.0], "radius": 0.6},
            {"kind": "disk", "center": [0.0, -5.0], "radius": 0.3,
             "motion": {"kind": "linear", "velocity": [0.0, -1.0]}}],
            "design": {"cushion": 0.25}})


@pytest.mark.parametrize("gap", [0.05, 3e-3, -2e-3])
def test_the_coarse_pass_gives_the_verdict_of_every_sample(monkeypatch, gap):
    """Sampling every ``_COARSE``-th time first and then only the intervals it cannot clear
    gives the outcome and the message of sampling every time."""
    def outcome():
        try:
            return _falling_member(gap).shapes.moving
        except ScenarioError as exc:
            return str(exc)
    coarse = outcome()
    monkeypatch.setattr(shapes_module, "_COARSE", 1)
    assert outcome() == coarse


def test_one_region_inside_another_is_an_overlap():
    with pytest.raises(ScenarioError, match=r"^regions: regions 0 and 1 overlap at t = 0\.000"):
        scenario_from_dict({"regions": [
            {"kind": "disk", "center": [0.0, 0.0], "radius": 1.0},
            {"kind": "disk", "center": [0.2, 0.0], "radius": 0.3,
             "motion": {"kind": "circle", "radius": 0.1, "rate": 0.2}}],
            "design": {"cushion": 0.25}})


def test_limits_must_exceed_the_region_speed_and_accel():
    sc = BUILTIN_SCENARIOS["carrier"]()
    spin = sc.replace({"region.motion.spin": 1.5})
    with pytest.raises(ScenarioError, match=r"^limits\.speed = 1\.8: the moving region's "
                                            r"points move at up to 1\.8 m/s"):
        spin.replace(limits__speed=1.8)         # 1.5 x 0.2 + 1.5 x 1 = 1.8
    with pytest.raises(ScenarioError, match=r"^limits\.accel = 2\.31: .* up to 2\.31 m/s\^2"):
        spin.replace(limits__accel=2.31)        # 1.5 x 0.2^2 + 1.5^2 x 1 = 2.31
    assert spin.replace(limits__speed=1.81, limits__accel=2.32).limits.speed == 1.81


def test_the_cushion_must_stay_inside_the_moving_region():
    sc = BUILTIN_SCENARIOS["carrier"]()
    assert sc.replace(design__cushion=1.0).design.cushion == 1.0
    with pytest.raises(ScenarioError, match=r"^design\.cushion = 1\.01: the cushion point must "
                                            r"lie inside F"):
        sc.replace(design__cushion=1.01)
    with pytest.raises(ScenarioError, match=r"^system\.x0 = .*inside F \(Assumption 1\) at t "
                                            r"= 0$"):
        sc.replace(system__x0=(0.1, 0.2, 0.0))   # the disk is at (1.5, 0) at t = 0


# -- built-ins and the command ----------------------------------------------------------------

@pytest.mark.parametrize("name", ["carrier", "convoy"])
def test_the_moving_built_ins_ride_well_within_the_path_limits(name):
    sc = BUILTIN_SCENARIOS[name]()
    sh = sc.shapes
    assert sh.moving and sh.clearance_bound > 0.9
    v = max(shapes_module.member_speed(m) for m in sh.region.members)
    assert v <= 0.3 + 1e-12 and v < 0.25 * sh.path.peak_speed


def test_the_command_refuses_a_motion_in_one_line(tmp_path):
    path = Path(__file__).parent / "malformed" / "motion_path_enters_F.toml"
    r = optimize(str(path), "--out", str(tmp_path / "out"))
    assert r.returncode == 2 and "Traceback" not in r.stderr
    assert r.stderr.startswith("optimize: path: enters F at t = ") and r.stderr.count("\n") == 1
    assert not (tmp_path / "out").exists()


@pytest.mark.parametrize("shape", [
    Disk((0.3, 0.0), 0.8),
    Ellipse((0.0, 0.0), (1.2, 0.4), angle=0.4),
    Rectangle((0.0, 0.0), (2.0, 1.0), angle=0.2),
    Rectangle((0.0, 0.0), (2.0, 1.0), corner_radius=0.3),
    Polygon(((0.0, 0.0), (2.0, -0.3), (2.4, 1.5), (0.3, 1.9)), corner_radius=0.1)])
def test_the_outline_covers_the_boundary_within_the_resolution(shape):
    member = MovingRegion(shape, RegionMotion.linear((0.0, 0.0)))
    res = shapes_module.UNION_RESOLUTION
    pts = shapes_module.outline(member, res)
    assert np.all(shape.signed_distance(pts) <= 1e-12)          # in the member
    assert np.max(np.hypot(*np.diff(pts, axis=0).T)) <= res / 2 + 1e-12
    fine = np.asarray(shape.boundary_points(3000), float)
    fine = np.concatenate([a + np.outer(np.linspace(0, 1, 30), b - a)
                           for a, b in zip(fine[:-1], fine[1:])])   # edges of a sharp one too
    fine = fine[np.abs(shape.signed_distance(fine)) < 1e-6]      # on the boundary
    near = min(len(fine), 4000)
    fine = fine[np.linspace(0, len(fine) - 1, near).astype(int)]
    gaps = np.min(np.hypot(*(fine[:, None, :] - pts[None, :, :]).transpose(2, 0, 1)), axis=1)
    assert np.max(gaps) <= res
    # the extent bounds every boundary point's distance from the centre, tightly
    r = np.max(np.hypot(*(fine - np.asarray(member.centre)).T))
    assert r <= shapes_module.extent(member) + 1e-12
    if isinstance(shape, (Disk, Ellipse)) or shape.corner_radius == 0:
        assert shapes_module.extent(member) - r < 1e-3


def test_a_sharp_polygon_near_a_moving_member_is_not_refused():
    sc = scenario_from_dict({
        "regions": [{"kind": "rectangle", "center": [0.0, 0.0], "size": [1.6, 1.6]},
                    {"kind": "disk", "center": [0.0, 1.2], "radius": 0.3,
                     "motion": {"kind": "linear", "velocity": [0.05, 0.0]}}],
        "path": {"radius": 3.0, "rate": 0.3}, "design": {"cushion": 0.25},
        "simulation": {"duration": 12.0}})
    assert sc.shapes.moving         # 0.1 m apart along the whole mission
    with pytest.raises(ScenarioError, match=r"regions 0 and 1 overlap"):
        sc.replace({"region": (sc.regions[0], Region(
            kind="disk", center=(0.0, 1.05), radius=0.3,
            motion=Motion(kind="linear", velocity=(0.05, 0.0))))})


@pytest.mark.slow     # 2.1 s
def test_random_motions_build_or_refuse_in_one_line():
    rng = np.random.default_rng(22)
    regions = [{"kind": "disk", "radius": 0.8},
               {"kind": "ellipse", "semi_axes": [1.0, 0.6], "angle": 0.3},
               {"kind": "rectangle", "size": [1.6, 1.2], "corner_radius": 0.2},
               {"kind": "polygon", "vertices": [[-0.8, -0.7], [0.9, -0.6], [0.5, 0.9]]}]
    built = refused = 0
    for _ in range(12):
        kind = str(rng.choice(["circle", "lemniscate", "waypoints", "linear"]))
        motion = {"kind": kind, "spin": float(rng.uniform(-0.3, 0.3))}
        if kind == "circle":
            motion.update(radius=float(rng.uniform(0.05, 1.0)), rate=float(rng.uniform(0.05, 0.4)))
        elif kind == "lemniscate":
            motion.update(half_width=float(rng.uniform(0.05, 1.0)),
                          rate=float(rng.uniform(0.05, 0.4)))
        elif kind == "waypoints":
            motion.update(points=rng.uniform(-0.5, 0.5, (3, 2)).tolist(),
                          speed=float(rng.uniform(0.05, 0.3)))
        else:
            motion.update(velocity=rng.uniform(-0.1, 0.1, 2).tolist())
        region = {**regions[int(rng.integers(len(regions)))], "motion": motion}
        try:
            sc = scenario_files.fit_defaults(      # as a file: the defaults fitted
                {"region": region, "simulation": {"duration": 10.0}},
                BUILTIN_SCENARIOS["paper-simulation"]())
        except ScenarioError as exc:
            assert "\n" not in str(exc)
            assert str(exc).split(" ")[0].rstrip(":") in (
                "path", "regions", "system.x0", "design.cushion", "design.exit_depth",
                "region.motion.points")
            refused += 1
            continue
        sh = sc.shapes
        assert sh.moving and sh.clearance_bound > 0 and sh.clearance >= sh.clearance_bound
        start = np.array(sc.system.x0[:2])
        assert float(sh.region.signed_distance(start, 0.0)) < 0
        built += 1
    assert built >= 6 and built + refused == 12


def test_every_motion_key_is_documented_in_the_reference():
    from dataclasses import fields

    from planner.keys import KEYS, unit_of
    from planner.scenario import scenario_reference

    assert [f.name for f in fields(Motion) if f.name not in KEYS["region.motion"]] == []
    page = scenario_reference()
    assert "### region.motion" in page and "(not in planner/keys.py yet" not in page
    assert "| `radius` | float or None | m | (required) |" in page
    assert unit_of("regions.motion", "velocity") == "m/s" and "frame" in KEYS["path"]
