"""Any region, any path: the built-in geometries, the smoothed anchors, several regions, the
command on them, and fuzzing over random valid geometries."""

import math
import tomllib

import numpy as np
import pytest
from hypothesis import HealthCheck, Phase, given, settings
from hypothesis import strategies as st

import planner
from dwellplan.cli import main
from planner.geometry import smoothed_frame
from planner.plan import PlaybackPolicy
from planner.policy import PlanningError
from planner.problem import as_problem
from planner.scenario import BUILTIN_SCENARIOS, ScenarioError, scenario_from_dict, scenario_to_toml
from sim import SimulationError, simulate
from sim.metrics import figures, violations

NEW = ["mocap-rectangle", "two-zones"]


@pytest.mark.parametrize("name", list(BUILTIN_SCENARIOS))
def test_builtins_round_trip_through_toml(name):
    sc = BUILTIN_SCENARIOS[name]()
    text = scenario_to_toml(sc)
    assert scenario_from_dict(tomllib.loads(text)) == sc
    if name == "two-zones":
        assert text.count("[[regions]]") == 2
    if name == "mocap-rectangle":
        assert "points = [[" in text


@pytest.mark.slow
@pytest.mark.parametrize("name", NEW)
def test_the_papers_design_runs_on_the_new_geometries(name):
    sc = planner.load_scenario(name)
    logs = simulate(sc, planner.SmootherstepPolicy, seeds=[0], duration=12.0)
    f = figures(logs[0], sc)
    assert all(np.isfinite(v) for k, v in f.as_dict().items() if k != "out_in_ratio")
    assert f.violations == 0 and f.on_path_share > 0.1
    # the reference follows the path while on it, and stays smooth: finite peaks
    assert f.peak_speed < 50 and f.peak_accel < 500


def test_smoothed_anchors_keep_the_reference_smooth_at_the_corners():
    """A rectangle's closest-point map has kinks (the curvature jumps between an edge and a
    corner arc): without smoothing the anchor's velocity jumps there; smoothed, it is continuous
    and its acceleration is finite."""
    sc = planner.load_scenario("mocap-rectangle")
    raw = as_problem(sc.replace(design__anchor_smoothing=0.0)).geometry
    smooth = as_problem(sc).geometry
    t = np.arange(0.0, 12.0, 1e-3)
    v_raw = raw.frame(t).velocity
    v_smooth = smooth.frame(t).velocity
    jump_raw = np.abs(np.diff(v_raw, axis=0)).max()
    jump_smooth = np.abs(np.diff(v_smooth, axis=0)).max()
    assert jump_raw > 0.2 and jump_smooth < 0.01
    # the smoothed frame's derivatives are those of its position (finite differences)
    h = 1e-5
    tk = np.linspace(0.3, 11.0, 23)
    fr = smooth.frame(tk)
    fp, fm = smooth.frame(tk + h), smooth.frame(tk - h)
    assert np.allclose(fr.velocity, (fp.point - fm.point) / (2 * h), atol=1e-6)
    assert np.allclose(fr.acceleration, (fp.point - 2 * fr.point + fm.point) / h ** 2, atol=2e-3)
    assert np.allclose(fr.normal_rate, (fp.normal - fm.normal) / (2 * h), atol=1e-6)
    # the smoothed anchors stay inside F at the cushion depth
    region = smooth.region
    pts = smooth.frame(t).offset(sc.design.cushion)[0]
    assert region.signed_distance(pts).max() < 0


def test_smoothing_is_a_kernel_mean_of_the_exact_frame():
    F = planner.geometry.Disk((0.0, 0.0), 1.0)
    g = planner.geometry.CirclePath((0.0, 0.0), 2.0, 0.5)
    exact = lambda u: F.boundary_frame(*g.state(u))  # noqa: E731
    t = np.array([0.0, 1.3, 2.0])
    fr = smoothed_frame(exact, t, 0.4)
    # a mean of boundary points of a disk lies inside it, close to the boundary
    r = np.hypot(*fr.point.T)
    assert np.all((r < 1.0) & (r > 0.97))
    # and it does not depend on the other times evaluated with it
    for k in range(3):
        one = smoothed_frame(exact, t[k:k + 1], 0.4)
        assert np.array_equal(one.point[0], fr.point[k])


@pytest.mark.slow
def test_an_excursion_returns_to_the_region_nearest_its_end():
    sc = planner.load_scenario("two-zones")
    log, = simulate(sc, planner.SmootherstepPolicy, duration=30.0)
    ref = log.policy.reference
    geo = ref.geometry
    for seg in ref.segments:
        if seg.phase == "return":
            assert seg.member == int(geo.nearest(seg.t1))
    members = {s.member for s in ref.segments}
    assert members == {0, 1}                # it visits both regions
    assert violations(log, sc).total == 0


@pytest.mark.slow
def test_the_command_skips_a_named_blend_family_off_a_disk_and_a_circle(tmp_path, capsys):
    """A blend family named off the disk and circle: with both designs the paper's runs alone,
    said in a warning; with the NLP alone, one line and exit 2 (without the flag the NLP runs
    the optimal family there: tests/test_optimal.py)."""
    assert main(["mocap-rectangle", "--transitions", "paper-blends", "--runs", "1",
                 "--duration", "6", "--no-figures"]) == 0
    out, err = capsys.readouterr()
    assert ("skipped the NLP design: the NLP's paper-blends transitions handle a disk region "
            "and a circle path") in err
    assert "nlp transitions" not in out and "smootherstep" in out
    assert main(["two-zones", "--design", "nlp", "--transitions", "quintic",
                 "--out", str(tmp_path / "o")]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and err[0].startswith(
        "optimize: --design nlp: the NLP's quintic transitions")
    assert not (tmp_path / "o").exists()


# -- fuzzing over random valid geometries ---------------------------------------------------------

GEO = settings(max_examples=12, deadline=None, derandomize=True, database=None,
               phases=[Phase.explicit, Phase.generate],
               suppress_health_check=[HealthCheck.too_slow, HealthCheck.filter_too_much])


@st.composite
def geometries(draw):
    """A region (of any kind, rotated, offset; sometimes two) with a path around it (a circle,
    a lemniscate through two regions, or a waypoint route), the simulation's vehicle."""
    f = lambda lo, hi: draw(st.floats(lo, hi, allow_nan=False))  # noqa: E731
    kind = draw(st.sampled_from(["disk", "ellipse", "rectangle", "polygon", "two"]))
    cx, cy = f(-0.5, 0.5), f(-0.5, 0.5)
    ang = f(0.0, math.pi)
    size = f(0.8, 1.4)
    if kind == "disk":
        regions = [{"kind": "disk", "center": [cx, cy], "radius": size}]
    elif kind == "ellipse":
        regions = [{"kind": "ellipse", "center": [cx, cy], "semi_axes": [size, size * f(0.5, 1.0)],
                    "angle": ang}]
    elif kind == "rectangle":
        w, h = 2 * size, 2 * size * f(0.6, 1.0)
        regions = [{"kind": "rectangle", "center": [cx, cy], "size": [w, h], "angle": ang,
                    "corner_radius": f(0.0, 0.4) * min(w, h) / 2}]
    elif kind == "polygon":
        n = draw(st.integers(3, 7))
        th = np.sort(np.array([f(0, 2 * math.pi) for _ in range(n)]))
        th = th[np.r_[True, np.diff(th) > 0.35]]
        if th.size < 3:
            th = np.array([0.0, 2.1, 4.2])
        pts = [[cx + size * math.cos(a), cy + size * math.sin(a)] for a in th]
        regions = [{"kind": "polygon", "vertices": pts, "corner_radius": f(0.0, 0.1)}]
    else:
        regions = [{"kind": "disk", "center": [-2.4, 0.0], "radius": f(0.45, 0.6)},
                   {"kind": "ellipse", "center": [2.4, 0.0], "semi_axes": [0.6, 0.45],
                    "angle": ang}]
    path_kind = "lemniscate" if kind == "two" else draw(st.sampled_from(["circle", "waypoints"]))
    if path_kind == "circle":
        path = {"kind": "circle", "center": [0.0, 0.0], "radius": f(2.8, 3.6), "rate": 0.35,
                "others": "polar-angle"}
    elif path_kind == "waypoints":
        R = f(2.8, 3.6)
        k = draw(st.integers(4, 8))
        pts = [[R * math.cos(2 * math.pi * i / k) * f(0.9, 1.1),
                R * math.sin(2 * math.pi * i / k) * f(0.9, 1.1)] for i in range(k)]
        path = {"kind": "waypoints", "points": pts, "speed": f(0.8, 1.4), "others": "heading"}
    else:
        path = {"kind": "lemniscate", "half_width": 3.8, "rate": 0.22, "others": "heading"}
    depth = min(r.get("radius", 0.4) for r in regions) * 0.5
    start = regions[0]["center"] if "center" in regions[0] else [cx, cy]
    data = {"name": "fuzz-geometry", "path": path,
            "system": {"x0": [start[0] + 0.05, start[1], 0.0],
                       "xhat0": [start[0] + 0.1, start[1] + 0.05, 0.2]},
            "bounds": {"V_M": 0.04, "V_T": 1e-4},
            "design": {"cushion": depth, "exit_depth": 0.0}}
    if len(regions) > 1:
        data["regions"] = regions
    else:
        data["region"] = regions[0]
    return data


@pytest.mark.slow
def test_random_geometries_run_and_certified_plans_hold():
    """The paper's design runs in closed loop on any valid geometry without numerical failure,
    and a certified offline plan (steady cycles) has no violation under the adversarial
    disturbance."""
    outcomes = []

    @GEO
    @given(geometries())
    def check(data):
        try:
            sc = scenario_from_dict(data)
        except ScenarioError as exc:       # a draw the strategy did not make valid
            outcomes.append(f"invalid: {exc}")
            return
        try:
            log, = simulate(sc, planner.SmootherstepPolicy, duration=8.0)
        except SimulationError as exc:
            raise AssertionError(f"{exc} for {data}") from None
        assert np.all(np.isfinite(log.x)) and np.all(np.isfinite(log.xbar))
        try:
            p = planner.plan(sc, "smootherstep", cycles=2, start="exit")
        except PlanningError:
            outcomes.append("not certified")
            return
        assert p.certificate.passed
        # the steady plan starts from the exit state: the state where it starts, the estimate
        # on the reference, the estimation error within the exit state's (Vbar = V_T)
        start = p.reference([0.0])[0][0]
        err = np.zeros_like(start)
        err[:2] = 0.6 * math.sqrt(as_problem(sc).V_T)
        sc0 = sc.replace(system__x0=tuple(start + err), system__xhat0=tuple(start))
        run, = simulate(sc0, lambda s: PlaybackPolicy(s, p), disturbance="adversarial",
                        duration=p.duration)
        assert violations(run, sc).total == 0, data
        outcomes.append("certified")

    check()
    assert len(outcomes) >= 12
    assert sum(o.startswith("invalid") for o in outcomes) <= 3, outcomes
    assert outcomes.count("certified") >= 4, outcomes


@pytest.mark.slow
@pytest.mark.parametrize("name, design", [("paper-simulation", "nlp"),
                                          ("paper-experiment", "nlp"),
                                          ("mocap-rectangle", "smootherstep"),
                                          ("two-zones", "smootherstep")])
def test_certificate_margins_hold_between_samples(name, design):
    """The certificate's 1 ms grid against a 0.25 ms one (docs/DESIGN.md, Geometry, Sampling):
    the same verdict, no depth margin of the coarse grid more than 0.1 mm above the fine
    grid's (nor the V_M margin by 1e-4 of V_M), and the least crossing speed positive on both."""
    from planner.certificate import certify

    kw = ({"vmax": 5.5, "amax": 38.0} if name == "paper-simulation" else {}) if design == "nlp" \
        else {}
    p = planner.plan(name, design=design, start="exit", cycles=3, **kw)
    e1, e2 = p.initial_errors
    coarse = certify(p.trajectory, p.problem, e1, e2, dt=1e-3)
    fine = certify(p.trajectory, p.problem, e1, e2, dt=2.5e-4)
    assert coarse.passed and fine.passed
    for key, slack in (("outside", 1e-4), ("inside", 1e-4), ("cushion", 1e-4),
                       ("V_M", 1e-4 * p.problem.V_M)):
        a, b = getattr(coarse.margins, key), getattr(fine.margins, key)
        assert a == b == math.inf or a <= b + slack, (key, a, b)
    assert fine.margins.crossing > 0 and coarse.margins.crossing > 0


def test_two_zones_starts_at_its_reference_with_a_small_estimate_error():
    """two-zones' start is the default of a file with its own geometry: ``x0 = x_d(0)`` (its
    heading along the path) and ``xhat0`` 0.1 m off on each position component. From its old
    start (heading 0 against pi/2, ||e1(0)|| = 1.288) no design certifies a plan
    (tests/test_optimal.py keeps that case)."""
    from planner.problem import as_problem
    from planner.reference import START_ERROR

    sc = planner.load_scenario("two-zones")
    pb = as_problem(sc)
    assert np.allclose(sc.system.x0, pb.reference_start, atol=1e-12)
    assert np.allclose(np.subtract(sc.system.xhat0, sc.system.x0), [START_ERROR, START_ERROR, 0])
    E1, E2 = pb.initial_errors(pb.reference_start)
    assert (E1, E2) == pytest.approx((START_ERROR * 2 ** 0.5, START_ERROR * 2 ** 0.5))
