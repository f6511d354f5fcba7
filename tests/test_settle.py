"""Where a reference at rest settles under the limits (issue 29 item 7): a certified point when
one exists, else a typed infeasibility naming the limit and the margin in seconds, checked
against an independent computation (bisection on the move's duration through the bound
model's own ``grow`` and ``hold_time``; the move's time from its closed form)."""

import math

import numpy as np
import pytest
from command import optimize
from scipy.optimize import brentq

from planner.nlp.diagnose import diagnose, turn_time
from planner.nlp.settle import (ACCEL_PEAK, SPEED_PEAK, LimitInfeasible, last_time, move_time,
                                settle_point)
from planner.policy import PlanningError
from planner.problem import as_problem
from planner.regions import Rectangle
from planner.scenario import load_scenario, scenario_to_toml

START = (-0.7608, -0.2922)
"""mocap-rectangle's reference start (the anchor at the 0.9 m cushion, 0.708 m deep)."""
ERRORS = (1.612, 0.3317)
"""Its initial errors from the built-in's x0 and xhat0."""
MARGIN = 0.002


@pytest.fixture(scope="module")
def bm():
    return as_problem("mocap-rectangle").bound_model("tight")


@pytest.fixture(scope="module")
def F():
    return Rectangle((0.0, 0.0), (3.0, 2.0), corner_radius=0.3)


def _certifies_after(bm, T, depth):
    """The hold after a move of ``T`` s ends: the bound grown over the move, then
    ``hold_time`` at ``depth`` less the margin (finite: the state is certainly inside)."""
    e1, e2 = (float(v) for v in bm.grow(*ERRORS, T))
    return math.isfinite(float(bm.hold_time(e1, e2, depth - MARGIN)))


def _depth(F, q):
    return -float(F.signed_distance(np.asarray(q, float)))


def test_the_lab_limits_move_to_a_nearer_point_that_certifies(bm, F):
    """At 1.5 m/s and 8 m/s^2 the move to the deepest point (0.5, 0) takes 1.62 s and the
    bound never falls after it; a point 0.9 m deep 0.27 m away certifies after 0.43 s."""
    deep = np.asarray(F.deepest_point)
    T_deep = float(move_time(np.hypot(*(deep - START)), 1.5, 8.0))
    assert T_deep == pytest.approx(1.6178, abs=1e-4)
    assert not _certifies_after(bm, T_deep, F.max_depth)
    st = settle_point(F, START, bm, *ERRORS, MARGIN, 1.5, 8.0)
    assert not st.deepest
    D = float(np.hypot(*(st.point - START)))
    assert st.move == pytest.approx(max(0.2, SPEED_PEAK * D / 1.5,
                                        math.sqrt(ACCEL_PEAK * D / 8.0)), rel=1e-12)
    assert st.depth == pytest.approx(_depth(F, st.point), abs=1e-12)
    # independently: after the move and the hold the reach fits the depth less the margin
    e1, e2 = (float(v) for v in bm.grow(*ERRORS, st.move + st.hold))
    assert float(bm.reach(e1, e2)) <= st.depth - MARGIN + 1e-9
    assert st.move + st.hold < T_deep


def test_without_limits_the_deepest_point_is_kept(bm, F):
    """Where the move to the deepest point certifies, it is the target (as before)."""
    st = settle_point(F, START, bm, *ERRORS, MARGIN)
    assert st.deepest and st.move == 0.2
    assert _certifies_after(bm, 0.2, F.max_depth)


def test_last_time_is_where_the_hold_stops_certifying(bm):
    """``last_time`` against bisection on the move's duration through ``grow``/``hold_time``."""
    for level in (0.8, 0.95, 1.0):
        s2 = float(last_time(bm, *ERRORS, level))
        lo, hi = 0.9, 5.0        # past the reach's least point (0.82 s): certifies, then not
        for _ in range(60):
            mid = 0.5 * (lo + hi)
            e1, e2 = (float(v) for v in bm.grow(*ERRORS, mid))
            lo, hi = ((mid, hi) if math.isfinite(float(bm.hold_time(e1, e2, level)))
                      else (lo, mid))
        assert s2 == pytest.approx(lo, abs=1e-9)
    assert math.isnan(float(last_time(bm, *ERRORS, 0.7)))     # below the least reach, 0.743


@pytest.mark.parametrize("vmax, amax, binding", [(0.05, 8.0, "speed"), (1.5, 0.2, "acceleration")])
def test_a_move_too_slow_is_a_typed_infeasibility_with_the_margin(bm, F, vmax, amax, binding):
    """The nearest candidate's move time against the last time the bound allows: the margin
    in seconds, checked by bisection on the move's duration; the limit it names is where
    the search starts to certify."""
    with pytest.raises(LimitInfeasible) as info:
        settle_point(F, START, bm, *ERRORS, MARGIN, vmax, amax)
    exc = info.value
    assert exc.kind == "infeasible" and exc.binding == binding
    msg = str(exc)
    assert f"(the {binding} limit binds)" in msg
    assert f"short by {exc.margin:.3g} s" in msg and exc.margin > 0
    # independently: the depth the message names certifies after a move of `allowed` s, and
    # no later (bisection on T through grow and hold_time)
    assert f"a point {exc.depth:.3g} m deep" in msg
    assert exc.depth == pytest.approx(_depth(F, exc.point), abs=1e-12)
    s = np.linspace(0.0, 3.0, 30001)          # the reach's least point, by a scan
    lo = float(s[np.argmin(bm.reach(*bm.grow(*ERRORS, s)))])
    assert _certifies_after(bm, lo, exc.depth)
    hi = 5.0
    for _ in range(50):
        mid = 0.5 * (lo + hi)
        lo, hi = (mid, hi) if _certifies_after(bm, mid, exc.depth) else (lo, mid)
    assert exc.allowed == pytest.approx(lo, abs=1e-9)
    assert not _certifies_after(bm, exc.move, exc.depth)
    # the limit it names: just above it a point certifies, just below none does
    if binding == "speed":
        assert f"raise the speed limit to at least {exc.speed:.3g} m/s" in msg
        settle_point(F, START, bm, *ERRORS, MARGIN, exc.speed * 1.002, amax)
        with pytest.raises(LimitInfeasible):
            settle_point(F, START, bm, *ERRORS, MARGIN, exc.speed * 0.99, amax)
    else:
        assert f"raise the acceleration limit to at least {exc.accel:.3g} m/s^2" in msg
        settle_point(F, START, bm, *ERRORS, MARGIN, vmax, exc.accel * 1.002)
        with pytest.raises(LimitInfeasible):
            settle_point(F, START, bm, *ERRORS, MARGIN, vmax, exc.accel * 0.98)


def test_proven_only_where_no_reference_could_do_it(bm, F):
    """0.05 m/s: the nearest point deep enough (0.745 m, 0.037 m away) is reached no sooner
    than 0.74 s at any shape, before the bound's 0.84 s: not proven. 0.03 m/s: 1.24 s, and
    no point is deep enough by then: proven."""
    with pytest.raises(LimitInfeasible) as slow:
        settle_point(F, START, bm, *ERRORS, MARGIN, 0.05, 8.0)
    assert not slow.value.proven
    with pytest.raises(LimitInfeasible) as slower:
        settle_point(F, START, bm, *ERRORS, MARGIN, 0.03, 8.0)
    assert slower.value.proven


def test_no_depth_lets_the_bound_fall_names_the_start(bm, F):
    """Errors whose least reach exceeds the member's depth: the start's fault, proven."""
    with pytest.raises(PlanningError) as info:
        settle_point(F, START, bm, 3.0, 1.0, MARGIN, 1.5, 8.0)
    assert not isinstance(info.value, LimitInfeasible)
    assert info.value.proven and "even at the deepest point (depth 1 m)" in str(info.value)


@pytest.mark.parametrize("v, a", [(1.5, 8.0), (0.3, 8.0), (1.5, 0.5), (2.0, None), (None, 8.0)])
def test_turn_time_against_the_bang_bang_profile(v, a):
    """The least time to cover D ending at zero normal speed, z' <= min(v, a (T - t)):
    the distance that profile covers in T, inverted by brentq."""
    D = 1.0

    def covered(T):
        if a is None:
            return v * T
        if v is None or T <= v / a:
            return 0.5 * a * T * T
        return v * v / (2 * a) + v * (T - v / a)

    assert turn_time(D, v, a) == pytest.approx(brentq(lambda T: covered(T) - D, 0, 100),
                                               rel=1e-9)


def _lab_file(tmp_path, speed, accel):
    """mocap-rectangle as ``optimize mocap-rectangle --show-scenario`` prints it, with a lab
    robot's limits set, as a user writes them."""
    text = scenario_to_toml(load_scenario("mocap-rectangle"))
    text = text.replace("# speed is not set (m/s)", f"speed = {speed}").replace(
        "# accel is not set (m/s^2)", f"accel = {accel}")
    f = tmp_path / "lab.toml"
    f.write_text(text)
    return f


def test_the_lab_limits_a_little_lower_are_a_proven_infeasibility_in_one_line(tmp_path):
    """At 1.4 m/s and 8 m/s^2 the start settles (a point 0.9 m deep) and the first stable
    switch's diagnosis proves that no excursion fits: out to the route (1.61 m from F) and back
    across the boundary, turning at the accel limit, 2 (1.61 / 1.4 + 1.4 / 16) s, then the
    reach's depth at 1.4 m/s, against the max dwell from where the bound settles: exit 2, the
    limit, the margin in seconds and the limit that would do, without a solve."""
    pb = as_problem(load_scenario(_lab_file(tmp_path, 1.4, 8.0)))
    gap, bm = pb.path_clearance, pb.bound_model("tight")
    Tmax = float(bm.max_dwell(0.0, 0.0))
    reach = float(bm.reach(*bm.grow(0.0, 0.0, Tmax)))
    need = 2 * (gap / 1.4 + 1.4 / 16.0) + reach / 1.4
    # the speed limit that would do: need(v) = Tmax, by brentq on the same closed form
    v_star = brentq(lambda v: 2 * (gap / v + v / 16.0) + reach / v - Tmax, 1.4, 10.0)
    r = optimize(str(_lab_file(tmp_path, 1.4, 8.0)), "--design", "nlp", "--runs", "1",
                 "--duration", "2", "--no-figures", "--out", str(tmp_path / "o"))
    assert r.returncode == 2 and "Traceback" not in r.stderr
    line = r.stderr.strip().splitlines()[-1]
    assert line.startswith("optimize: infeasible scenario: the excursion needs ")
    for text in (f"needs {need:.3g} s", "(speed limit 1.4 m/s, accel limit 8 m/s^2)",
                 f"the max dwell is {Tmax:.3g} s", f"short by {need - Tmax:.3g} s",
                 f"raise the speed limit to at least {v_star:.3g} m/s",
                 "not solved: the bound proves it"):
        assert text in line, text


def test_the_policy_settles_the_lab_start_within_the_limits(tmp_path):
    """The online policy's settle on the lab file: the move and hold of settle_point, at most
    1.5 m/s and 8 m/s^2 along it (sampled), ending at rest where the state is certified."""
    from planner.kinematics import curve_state
    from planner.nlp import NlpOptions
    from planner.nlp.plane_plans import PlanePolicy

    pb = as_problem(load_scenario(_lab_file(tmp_path, 1.5, 8.0)))
    pol = PlanePolicy(pb, NlpOptions(transitions="optimal"))
    E1, E2 = pb.initial_errors(pb.point_at_depth(pb.design.cushion, 0.0, pol.member))
    st = settle_point(pb.geometry.members[pol.member], pol.state.p, pol.cbm, E1, E2,
                      pol.options.margin, 1.5, 8.0)
    pre, T = pol.settle(0.0, E1, E2)
    assert T == pytest.approx(st.move + st.hold, abs=1e-12) and pol.state.at_rest
    assert np.allclose(pol.state.p, st.point)
    move = pre[0]
    c = [np.asarray(move.curve, float)[k] for k in range(len(move.curve))]
    for tau in np.linspace(0.0, move.duration, 201):
        _, v, a = curve_state(c, tau)
        assert np.hypot(*v) <= 1.5 * (1 + 1e-9) and np.hypot(*a) <= 8.0 * (1 + 1e-9)
    e1, e2 = (float(x) for x in pol.cbm.grow(E1, E2, T))
    assert float(pol.cbm.reach(e1, e2)) <= st.depth - pol.options.margin + 1e-9


def test_the_lab_limits_are_a_proven_condition_6_infeasibility_with_its_margin(tmp_path):
    """At 1.5 m/s and 8 m/s^2: out to the route (1.61 m) and back to the band's edge
    (sd = reach, the reach at its largest from V = V_T), turning at the accel limit, takes
    s = turn(gap) + turn(gap - reach(s)); by then condition 6 asks more inward speed than
    1.5 m/s. Written out independently: reach(s) = sqrt(2 V_T) (exp(-k1 s) + exp(c s))
    + dbar (exp(c s) - 1) / c, need(T) = (c + k2) dbar (exp(c T) - 1) / c + dbar (1 + sqrt 2),
    turn(D) = D / v + v / (2 a) (D > v^2 / 2a), the roots by brentq."""
    from planner.nlp.plane_plans import PEAKS

    pb = as_problem(load_scenario(_lab_file(tmp_path, 1.5, 8.0)))
    tb, gap = pb.tight, pb.path_clearance
    E = math.sqrt(2 * pb.V_T)

    def reach(s):
        return (E * (math.exp(-tb.k1 * s) + math.exp(tb.c * s))
                + tb.dbar * math.expm1(tb.c * s) / tb.c)

    def turn(D, v, a):
        return math.sqrt(2 * D / a) if D <= v * v / (2 * a) else D / v + v / (2 * a)

    def t_band(v, a):
        return brentq(lambda s: s - turn(gap, v, a) - turn(max(gap - reach(s), 0.0), v, a),
                      0.0, 10.0)

    def need(T):
        return (tb.c + tb.k2) * tb.dbar * math.expm1(tb.c * T) / tb.c + tb.dbar * (1 + 2 ** .5)

    T_lb, T_allow = t_band(1.5, 8.0), brentq(lambda T: need(T) - 1.5, 0.0, 10.0)
    v_star = brentq(lambda v: need(t_band(v, 8.0)) - v, 1.5, 10.0)
    a_star = brentq(lambda a: need(t_band(1.5, a)) - 1.5, 8.0, 1e3)
    dg = diagnose(pb, pb.bound_model("tight"), *pb.exit_state(), "S", 1.5, 8.0,
                  PEAKS)
    assert dg.definite
    for text in (f"at least {T_lb:.3g} s after leaving", f"pushed out at {need(T_lb):.3g} m/s",
                 f"back within {T_allow:.3g} s of leaving", f"short by {T_lb - T_allow:.3g} s",
                 f"speed limit to at least {v_star:.3g} m/s",
                 f"accel limit to at least {a_star:.3g} m/s^2"):
        assert text in dg.message, text
    # the time budget alone does not prove it here (2.754 s needed of at most 2.803 s)
    assert "max dwell" not in dg.message
    # the limits it names are where this bound stops proving it
    bm = pb.bound_model("tight")
    for v, a in ((v_star * 1.001, 8.0), (1.5, a_star * 1.001)):
        assert not diagnose(pb, bm, *pb.exit_state(), "S", v, a, PEAKS).definite
    for v, a in ((v_star * 0.999, 8.0), (1.5, a_star * 0.999)):
        assert diagnose(pb, bm, *pb.exit_state(), "S", v, a, PEAKS).definite
    # through the command: one line, exit 2, without a solve
    r = optimize(str(_lab_file(tmp_path, 1.5, 8.0)), "--design", "nlp", "--runs", "1",
                 "--duration", "2", "--no-figures", "--out", str(tmp_path / "o"))
    assert r.returncode == 2 and "Traceback" not in r.stderr
    line = r.stderr.strip().splitlines()[-1]
    assert line.startswith("optimize: infeasible scenario: condition 6 against the speed limit")
    assert f"short by {T_lb - T_allow:.3g} s" in line and "not solved" in line


def test_no_proof_claimed_on_a_route_0_6_m_outside_a_4_x_3_rectangle(tmp_path):
    """The issue's second example as a new user writes it: at the like-for-like limits the
    paper design's run gives the NLP (8.471 m/s, 128.3 m/s^2, measured) and at a lab robot's
    (1.5 m/s, 8 m/s^2) no bound proves it infeasible, and optimize certifies both closed loops
    (0 violations, 0 fallbacks; 286 s and 82 s of CPU, not run here)."""
    from planner.nlp.plane_plans import PEAKS

    f = tmp_path / "near-route.toml"
    f.write_text(NEAR_ROUTE)
    pb = as_problem(load_scenario(f))
    assert pb.path_clearance == pytest.approx(0.6, abs=1e-3)
    for v, a in ((8.471, 128.3), (1.5, 8.0)):
        dg = diagnose(pb, pb.bound_model("tight"), *pb.exit_state(), "S", v, a, PEAKS)
        assert not dg.definite and "s to spare" in dg.message


NEAR_ROUTE = """name = "near-route"
[region]
kind = "rectangle"
center = [0.0, 0.0]
size = [4.0, 3.0]
corner_radius = 0.3
[path]
kind = "waypoints"
points = [[-2.6, -2.1], [2.6, -2.1], [2.6, 2.1], [-2.6, 2.1]]
speed = 1.2
closed = true
corner_radius = 0.3
"""
