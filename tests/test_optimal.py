"""The "optimal" family: curve segments, symbolic signed distances, the program, its plans."""

import casadi as ca
import numpy as np
import pytest

import planner
from dwellplan.cli import main
from planner.certificate import certify
from planner.kinematics import curve_state, jerk_piece
from planner.nlp import NlpOptions, NlpPolicy, plan_offline
from planner.nlp.plane import PlaneStart, program, quintic_guess
from planner.nlp.plane_plans import PlanePolicy, end_state, move_segment
from planner.problem import as_problem
from planner.reference import Reference, Segment
from planner.regions import Disk, Ellipse, Polygon, Rectangle, Union
from sim import simulate
from sim.metrics import reference_peaks, violations

OPTIMAL = NlpOptions(transitions="optimal")


def test_curve_state_is_the_polynomial_and_its_derivatives():
    rng = np.random.default_rng(1)
    c = rng.normal(size=6)
    tau = np.linspace(-1.0, 2.0, 7)
    p, v, a = curve_state(tuple(c), tau)
    poly = np.polynomial.Polynomial(c)
    assert np.allclose(p, poly(tau)) and np.allclose(v, poly.deriv()(tau))
    assert np.allclose(a, poly.deriv(2)(tau))


def test_a_jerk_piece_ends_where_its_constant_jerk_takes_it():
    coeffs, (p, v, a) = jerk_piece(1.0, -2.0, 3.0, 12.0, 0.5)
    # closed forms of constant jerk
    assert p == pytest.approx(1.0 - 2.0 * 0.5 + 1.5 * 0.25 + 2.0 * 0.125)
    assert v == pytest.approx(-2.0 + 3.0 * 0.5 + 6.0 * 0.25)
    assert a == pytest.approx(3.0 + 6.0)


def test_the_reference_samples_curve_segments_exactly_and_holds_their_end():
    geo = as_problem("paper-simulation").geometry
    seg = Segment(1.0, 2.0, 0.5, 0.2, "exit", curve=((0.5, 0.0), (0.1, 0.2), (0.0, -0.3)))
    ref = Reference(geo, [seg])
    x, xd, xdd, _ = ref.sample([1.5, 3.0])
    assert x[0, :2] == pytest.approx([0.55, 0.1 - 0.075])
    assert xd[0, :2] == pytest.approx([0.1, 0.2 - 0.3]) and xdd[0, :2] == pytest.approx([0, -0.6])
    assert x[1, :2] == pytest.approx([0.6, 0.2 - 0.3]) and not np.any(xd[1, :2])


def test_reference_peaks_of_curves_match_dense_sampling():
    geo = as_problem("paper-simulation").geometry
    ref = Reference(geo, [Segment(0.0, 1.0, 0.5, 0.5, "stable",
                                  curve=((0.0, 0.0), (1.0, 0.0), (0.0, 2.0), (-1.0, 0.0)))])
    t = np.linspace(0.0, 1.0, 20001)
    _, xd, xdd, _ = ref.sample(t)
    speed, accel = reference_peaks(ref, 1.0)
    assert speed == pytest.approx(np.linalg.norm(xd[:, :2], axis=1).max(), rel=1e-6)
    assert accel == pytest.approx(np.linalg.norm(xdd[:, :2], axis=1).max(), rel=1e-6)


@pytest.mark.parametrize("region", [
    Rectangle((0.0, 0.0), (3.0, 2.0), corner_radius=0.3),
    Polygon([(0, 0), (3, 0), (4, 2), (1, 3)], corner_radius=0.2),
    Polygon([(0, 0), (2, 0), (1, 2)]),
    Ellipse((2.1, 0.0), (0.6, 0.45), angle=0.3),
    Ellipse((0.0, 0.0), (2.0, 0.5), angle=1.0),
    Union((Disk((-2.0, 0.0), 0.5), Rectangle((2.0, 0.0), (1.0, 1.0)))),
])
def test_the_symbolic_signed_distance_is_the_exact_one(region):
    rng = np.random.default_rng(0)
    lo, hi = np.array(region.bounding_box()).reshape(2, 2)
    P = rng.uniform(lo - 1.0, hi + 1.0, (400, 2))
    x = ca.SX.sym("x", 2)
    f = ca.Function("f", [x], [region.signed_distance(x)])
    sym = np.array(f(P.T)).ravel()
    assert np.abs(sym - region.signed_distance(P)).max() < 1e-9


def test_quintic_guess_matches_both_end_states():
    z0 = np.array([0.0, 1.0, 2.0, 0.0, 0.0, 1.0])
    z1 = np.array([1.0, 0.0, 0.0, -1.0, 3.0, 0.0])
    Z, U = quintic_guess(z0, z1, 0.7, 5)
    assert np.allclose(Z[0], z0) and np.allclose(Z[-1], z1) and U.shape == (5, 2)


def test_a_move_is_at_rest_at_both_ends_and_within_the_limits():
    seg = move_segment(0.0, (0.0, 0.0), (1.0, 1.0), 0, vmax=2.0, amax=5.0)
    ref = Reference(as_problem("paper-simulation").geometry, [seg])
    speed, accel = reference_peaks(ref, seg.t1)
    assert speed <= 2.0 * (1 + 1e-6) and accel <= 5.0 * (1 + 1e-6)
    end = end_state(seg)
    assert end.p == pytest.approx((1.0, 1.0))
    assert max(map(abs, end.v + end.a)) < 1e-9


@pytest.mark.slow
def test_an_excursion_program_gives_a_certified_phase_on_paper_simulation():
    pb = as_problem("paper-simulation")
    prog = program(pb, "XS", OPTIMAL)
    start = PlaneStart((0.976, 0.0), (0.5, 0.0))
    sol = prog.solve(0.0, 0.0, 0.0139, start, vmax=5.54, amax=37.6)
    assert sol.success and 0.4 < sol.share < 0.6
    from planner.nlp.unpack import phases_to_segments

    segs = phases_to_segments(0.0, 0.0, sol.phases)
    cert = certify(Reference(pb.geometry, segs), pb, 0.0, 0.0139,
                   limits=type(pb.limits)(5.54, 37.6), first_stable_relaxed=False)
    # the program's samples: at most a peak between them (the ladder's tightened rung)
    assert all(f.condition == 4 for f in cert.failures), cert.failures
    # the exit ends on the path, moving with it
    exit_end = [s for s in segs if s.phase == "exit"][-1]
    g = pb.geometry.path_state(np.array([exit_end.t1]))
    end = end_state(exit_end)
    assert np.allclose(end.p, g[0][0], atol=1e-6) and np.allclose(end.v, g[1][0], atol=1e-5)
    # each piece's depths (found in one call per member) are its end points', one by one
    T = 0.0
    for ph in sol.phases:
        for pc in ph.pieces:
            if pc.curve is not None:
                ends = (np.asarray(pc.curve[0]), curve_state(np.asarray(pc.curve), pc.duration)[0])
                for d, q in zip((pc.start, pc.end), ends):
                    assert d is None or d == -float(pb.geometry.signed_distance(q, T, pc.member))
            T += pc.duration


def test_a_warm_solve_keeps_to_the_limits_box_which_no_solution_touches():
    """The warm solve's bounds (``PlaneProgram.box``): each knot's velocity and acceleration
    components within ``vmax`` and ``amax``, the other variables' bounds the program's; the
    knots' rows hold them within ``(1 - backoff)`` of the limits, so a solution is strictly
    inside the box and a warm IPOPT solve from a solution ends where it started."""
    pb = as_problem("paper-simulation")
    prog = program(pb, "XS", OPTIMAL)
    start = PlaneStart((0.976, 0.0), (0.5, 0.0))
    sol = prog.solve(0.0, 0.0, 0.0139, start, vmax=5.54, amax=37.6)
    p = prog.parameters(0.0, 0.0, 0.0139, start, 5.54, 37.6)
    lo, hi = prog.box(p)
    k = np.asarray(prog._knots)
    for j, lim in ((2, 5.54), (3, 5.54), (4, 37.6 / 10), (5, 37.6 / 10)):   # a in 10 m/s^2
        assert np.all(lo[k + j] == -lim) and np.all(hi[k + j] == lim)
    rest = np.ones(lo.size, bool)
    for j in (2, 3, 4, 5):
        rest[k + j] = False
    assert np.array_equal(lo[rest], prog.lbw[rest]) and np.array_equal(hi[rest], prog.ubw[rest])
    x = sol.warm_start.x
    assert np.all(lo < x) and np.all(x < hi)
    back = 1.0 - OPTIMAL.backoff
    assert np.max(np.abs(x[k + 2])) <= back * 5.54 + 1e-7
    again = prog.solve(0.0, 0.0, 0.0139, start, vmax=5.54, amax=37.6, warm=sol.warm_start,
                       fast_path=False)
    assert again.success and again.share == pytest.approx(sol.share, abs=1e-7)


@pytest.mark.slow
def test_optimal_is_at_least_free_in_steady_cycles_at_equal_limits():
    pb = as_problem("paper-simulation")
    free = plan_offline(pb, cycles=2, options=NlpOptions(transitions="free"), vmax=5.54,
                        amax=37.6, start="exit")
    best = plan_offline(pb, cycles=2, options=OPTIMAL, vmax=5.54, amax=37.6, start="exit")
    assert best.certificate.passed and free.certificate.passed
    share = lambda off: off.reference.on_path_time() / off.reference.t_end  # noqa: E731
    assert share(best) >= share(free)


@pytest.mark.slow
def test_the_online_policy_flies_certified_plans_without_violations():
    pb = as_problem("paper-simulation")
    sc = pb.scenario.replace(simulation__duration=10.0)
    logs = simulate(sc, lambda s: NlpPolicy(s, OPTIMAL, vmax=5.68, amax=28.4), seeds=[0],
                    disturbance="adversarial")
    pol = logs[0].policy
    assert isinstance(pol, PlanePolicy) and pol.certificates
    assert all(c.passed for c in pol.certificates) and not pol.fallbacks
    assert violations(logs[0], sc).total == 0
    assert any(s.curve is not None for s in pol.reference.segments)


def _far_two_zones(tmp_path):
    """two-zones from its start before it moved to x_d(0): heading 0 against the path's pi/2,
    ||e1(0)|| = 1.288 (no design certifies a plan from there)."""
    from planner.scenario import scenario_to_toml

    far = tmp_path / "far.toml"
    far.write_text(scenario_to_toml(planner.load_scenario("two-zones").replace(
        {"system.x0": (-2.0, 0.1, 0.0), "system.xhat0": (-1.9, 0.2, 0.3)})))
    return far


@pytest.mark.slow
def test_a_region_too_small_for_the_initial_errors_is_infeasible_with_its_numbers(tmp_path,
                                                                                  capsys):
    """two-zones from a far start, the NLP alone with its default family (the optimal one,
    no flag)."""
    out = tmp_path / "o"
    assert main([str(_far_two_zones(tmp_path)), "--design", "nlp", "--runs", "1",
                 "--no-figures", "--out", str(out)]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and ("cannot be certified inside F from the initial errors "
                              "||e1(0)|| = ||xhat0 - x_d(0)|| = 1.288") in err[0]
    assert "deepest point (depth 0.55 m)" in err[0] and not out.exists()
    assert "the plan starts its reference at x_d(0) = [" in err[0] and "system.x0" in err[0]


@pytest.mark.slow
def test_a_start_that_no_design_certifies_is_bad_input_and_the_paper_run_is_kept(tmp_path,
                                                                                 capsys):
    """two-zones from a far start with both designs, the command's default: the NLP runs the
    optimal family
    (no flag), and a bound proves that no plan certifies from the initial errors, even held
    at the deepest point. The paper design's plan from the same errors fails its certificate
    too (condition 2), so no design certifies this start: it is the input's (exit 2, the
    paper design's run written, the NLP's reason naming the keys to set), not a solver
    failure (exit 3) and not a fallback (there is nothing certified to fall back to; where
    the paper design certifies, the NLP falls back: tests/test_fallbacks.py)."""
    import json

    from planner.certificate import Condition
    from planner.plan import plan
    from planner.policy import UncertifiedPlanWarning

    far = _far_two_zones(tmp_path)
    with pytest.warns(UncertifiedPlanWarning):
        paper = plan(planner.load_scenario(far), "smootherstep")
    assert paper.certificate.failures[0].condition == Condition.STABLE_INSIDE
    rep = tmp_path / "r.json"
    assert main([str(far), "--runs", "1", "--duration", "2", "--no-figures",
                 "--report", str(rep)]) == 2
    cap = capsys.readouterr()
    last = cap.err.strip().splitlines()[-1]
    assert last.startswith("optimize: infeasible scenario: nlp closed loop: the state cannot "
                           "be certified inside F from the initial errors ||e1(0)|| = ")
    assert "even at the deepest point (depth 0.55 m)" in last and "system.x0" in last
    assert last.endswith("; the rest written")
    assert "nlp transitions: optimal" in cap.out
    r = json.loads(rep.read_text())
    assert r["nlp_transitions"] == "optimal" and list(r["designs"]) == ["smootherstep"]
    assert r["designs"]["smootherstep"]["violations"] == 0
    assert list(r["failures"]) == ["nlp closed loop"]


@pytest.mark.slow   # 1 s: every built-in compiled (the quick tier: Problem's doctest)
def test_without_options_the_nlp_takes_the_geometrys_family():
    """The blend families on a static disk and a circle, the optimal family on every other
    built-in (a rectangle, two regions, a moving region): what plan, compare, online_policy
    and optimize run when no family is named."""
    from planner.plan import online_policy
    from planner.scenario import BUILTIN_SCENARIOS

    family = {n: as_problem(n).default_transitions for n in BUILTIN_SCENARIOS}
    assert family == {"paper-simulation": "paper-blends", "paper-experiment": "paper-blends",
                      "mocap-rectangle": "optimal", "two-zones": "optimal",
                      "rotating-current": "paper-blends", "double-gyre": "paper-blends",
                      "carrier": "optimal", "convoy": "optimal"}
    for name in ("mocap-rectangle", "carrier"):
        pol = online_policy("nlp", vmax=5.0, amax=30.0)(name)
        assert isinstance(pol, PlanePolicy) and pol.options.transitions == "optimal"
    assert as_problem("mocap-rectangle").family_error(family["mocap-rectangle"]) is None


def test_remeasure_takes_the_optimal_family():
    assert NlpOptions(transitions="optimal", remeasure=0.1).remeasure == 0.1
    with pytest.raises(ValueError, match="free' or 'optimal"):
        NlpOptions(transitions="quintic", remeasure=0.1)


def test_the_optimal_family_plans_the_tracked_objective():
    """The tracked objective in the optimal family: with the learned error model's rate it
    plans longer on the path than with the worst case (the certificate takes neither)."""
    from planner.nlp.plane import PlaneProgram, PlaneStart
    from planner.scenario import load_scenario

    sc = load_scenario("paper-simulation").replace(design__objective="tracked")
    prog = PlaneProgram(sc, "XS", NlpOptions(transitions="optimal"))
    start = PlaneStart((0.976, 0.0), (0.5, 0.0))
    worst = prog.solve(0.0, 0.0, 0.0139, start, vmax=5.54, amax=37.6)
    learned = prog.solve(0.0, 0.0, 0.0139, start, vmax=5.54, amax=37.6, rate=(0.03, 1e-3, 0.3),
                         warm=worst.warm_start)
    assert worst.success and learned.success
    assert learned.phases[0].T2 > worst.phases[0].T2 + 0.2
    assert learned.share > worst.share


def test_the_policy_without_options_takes_the_geometrys_family():
    """``NlpPolicy(problem)`` with no options: the optimal family's policy wherever the blend
    families do not apply, as ``optimize`` and ``plan`` (``Problem.default_transitions``)."""
    assert isinstance(NlpPolicy("mocap-rectangle"), PlanePolicy)
    pol = NlpPolicy("paper-simulation")
    assert not isinstance(pol, PlanePolicy) and pol.options.transitions == "paper-blends"


def _fake_ladder(monkeypatch, certifies):
    """The policy's ladder on two-zones without solving: ``certifies[members]`` names the rung
    that certifies that choice of regions (``None``: none does); the climbs are recorded."""
    from types import SimpleNamespace

    from planner.nlp import plane_plans
    from planner.nlp.ladder import Attempt, LadderResult, Outcome

    calls = []

    def climb(prog, rungs, **kw):
        calls.append((prog.members, list(rungs)))
        tried = []
        for r in rungs:
            if certifies[prog.members] == r:
                sol = SimpleNamespace(share=0.1 * (1 + prog.members[-1]), warm_start=None,
                                      members=prog.members)
                return LadderResult(sol, [], "certificate",
                                    tuple(tried + [Attempt(r, "", Outcome.CERTIFIED)]), None)
            tried.append(Attempt(r, "Maximum_Iterations_Exceeded", Outcome.SOLVER_FAILED))
        return LadderResult(None, [], None, tuple(tried), None)

    monkeypatch.setattr(plane_plans, "climb", climb)
    monkeypatch.setattr(plane_plans, "best_alternative", lambda prog, res, **kw: res)
    # a fake program: the latest plan's phases splice onto the choice that returns to the
    # start region (members[-1] == 0), and onto no other
    monkeypatch.setattr(plane_plans, "program", lambda pb, pattern, opt, members, start:
                        SimpleNamespace(members=members, n_var=4, lbg=np.zeros(3),
                                        spliced=lambda *a: "a warm start",
                                        splice_length=lambda last: int(members[-1] == 0)))
    pol = PlanePolicy("two-zones", NlpOptions(transitions="optimal"))
    return pol, calls


DEEP = ["continuous", "perturbed", "neighbour"]


@pytest.mark.parametrize("certifies, climbs, chosen", [
    # the choice that goes on to the other zone certifies cold: the first one's continuous
    # and perturbed guesses are not tried
    ({(0, 0, 0): "perturbed", (0, 1, 1): "cold"},
     [((0, 0, 0), ["cold"]), ((0, 1, 1), ["cold"])], (0, 1, 1)),
    # neither certifies cold: each climbs its deep rungs, and the larger share is kept
    ({(0, 0, 0): "perturbed", (0, 1, 1): "continuous"},
     [((0, 0, 0), ["cold"]), ((0, 1, 1), ["cold"]),
      ((0, 0, 0), DEEP), ((0, 1, 1), DEEP)],
     (0, 1, 1)),
    ({(0, 0, 0): "perturbed", (0, 1, 1): None},
     [((0, 0, 0), ["cold"]), ((0, 1, 1), ["cold"]),
      ((0, 0, 0), DEEP), ((0, 1, 1), DEEP)],
     (0, 0, 0))])
def test_a_union_climbs_the_deep_rungs_only_where_no_choice_of_regions_certified(
        monkeypatch, certifies, climbs, chosen):
    pol, calls = _fake_ladder(monkeypatch, certifies)
    E1, E2 = pol.problem.exit_state()
    sol, _, _ = pol._plan("S", 0.0, E1, E2)
    assert calls == climbs and sol.members == chosen


def test_a_union_with_no_certified_choice_says_what_each_tried(monkeypatch):
    pol, calls = _fake_ladder(monkeypatch, {(0, 0, 0): None, (0, 1, 1): None})
    E1, E2 = pol.problem.exit_state()
    with pytest.raises(planner.PlanningError, match="perturbed"):
        pol._plan("S", 0.0, E1, E2)
    assert len(calls) == 4


def test_a_choice_whose_warm_start_took_no_phase_of_the_latest_plan_climbs_cold_first(
        monkeypatch):
    """On a union, at an excursion switch, the choice whose first excursion returns
    elsewhere than the latest plan's has a warm start that is its own solution of an earlier
    switch, moved: after the fast path, its cold rung comes first. The choice the latest plan
    splices onto keeps its order, and so does every choice at a start at rest (``RXS``),
    which splices nothing by design."""
    from types import SimpleNamespace

    pol, calls = _fake_ladder(monkeypatch, {(0, 0): "warm", (1, 1): "cold",
                                            (0, 0, 0): "warm", (0, 1, 1): "warm"})
    for key in (("XS", (0, 0)), ("XS", (1, 1)), ("RXS", (0, 0, 0)), ("RXS", (0, 1, 1))):
        pol.warm[key] = SimpleNamespace(x=np.zeros(4), lam_g=np.zeros(3))
    pol._last = (SimpleNamespace(members=(0, 0, 0)), None)
    E1, E2 = pol.problem.exit_state()
    pol._plan("X", 0.0, E1, E2)
    assert calls == [((0, 0), ["warm", "last point", "cold"]),
                     ((1, 1), ["fast", "cold", "warm", "last point"])]
    calls.clear()
    pol._plan("S", 0.0, E1, E2)
    assert calls == [((0, 0, 0), ["warm", "last point", "cold"]),
                     ((0, 1, 1), ["warm", "last point", "cold"])]


def test_the_deep_rungs_start_from_the_first_passs_last_point_else_the_warm_start(
        monkeypatch):
    """Where no choice of regions certified in the first pass, each choice's deep rungs
    climb from that pass's last point (the ladder result's ``warm_start``), else from the
    choice's own warm start: the ``"neighbour"`` rung reads its features there."""
    from types import SimpleNamespace

    from planner.nlp import plane_plans

    pol, calls = _fake_ladder(monkeypatch, {(0, 0): None, (1, 1): "neighbour"})
    fake, starts = plane_plans.climb, []

    def climb(prog, rungs, warm=None, **kw):
        starts.append((prog.members, warm))
        return fake(prog, rungs, **kw)

    monkeypatch.setattr(plane_plans, "climb", climb)
    for members in ((0, 0), (1, 1)):
        pol.warm[("XS", members)] = SimpleNamespace(x=np.zeros(4), lam_g=np.zeros(3))
    pol._last = (SimpleNamespace(members=(0, 0, 0)), None)
    E1, E2 = pol.problem.exit_state()
    sol, _, _ = pol._plan("X", 0.0, E1, E2)
    assert sol.members == (1, 1)
    assert [c[1] for c in calls[2:]] == [DEEP, DEEP]
    assert starts[2:] == [((0, 0), "a warm start"), ((1, 1), "a warm start")]


@pytest.mark.slow   # 2 s: four programs built
def test_the_latest_plan_splices_onto_the_choice_that_returns_where_it_does():
    """:meth:`PlaneProgram.splice_length` on two-zones: from the latest plan ``SXS`` in zone 0,
    its excursion and stable phase go onto the ``XS`` that returns to zone 0, none onto the
    one that returns to zone 1, and none without a latest plan or onto a program that
    starts at rest."""
    pb = as_problem("two-zones")
    opt = NlpOptions(transitions="optimal")
    last = (program(pb, "SXS", opt, (0, 0, 0), 0), None)
    back, across = (program(pb, "XS", opt, members, 0) for members in ((0, 0), (1, 1)))
    assert back.splice_length(last) == 2 and across.splice_length(last) == 0
    assert back.splice_length(None) == 0
    assert program(pb, "RXS", opt, (0, 0, 0), 0).splice_length(last) == 0


@pytest.mark.slow   # 2 s: two programs built
def test_a_warm_start_of_the_other_start_regions_program_is_not_taken_where_its_rows_differ(
        tmp_path):
    """On docs/DESIGN.md's union of a rounded pentagon and a disk (the file the README runs
    through ``optimize``) the programs of one pattern and regions from either start region
    differ in rows; the policy's one warm start per pattern and regions serves only the
    program of its sizes (before, the fast path failed on the arrays' shapes: an internal
    error of ``optimize`` on this geometry)."""
    import re
    from pathlib import Path

    from planner.nlp.plane_plans import _fitting

    design = (Path(__file__).resolve().parents[1] / "docs" / "DESIGN.md").read_text()
    block, = [b for b in re.findall(r"```toml\n(.*?)```", design, flags=re.S)
              if 'name = "my-lab"' in b]
    f = tmp_path / "lab.toml"
    f.write_text(block)
    pb = as_problem(planner.load_scenario(f))
    opt = NlpOptions(transitions="optimal")
    from_pentagon, from_disk = (program(pb, "XS", opt, (1, 1), m) for m in (0, 1))
    assert from_pentagon.lbg.size != from_disk.lbg.size
    E1, E2 = pb.exit_state()
    warm = from_pentagon.spliced(0.0, E1, E2, PlaneStart.rest((4.5, 0.3)), vmax=5.5, amax=38.0)
    assert _fitting(warm, from_pentagon) is warm and _fitting(warm, from_disk) is None


def test_a_warm_start_of_other_sizes_is_left_out_of_the_ladder(monkeypatch):
    """A warm start kept for the pattern and regions whose sizes are not the program's (the
    other start region's program on members of other sizes) is not spliced: the ladder
    starts cold, where splicing it failed on the arrays' shapes."""
    from types import SimpleNamespace

    pol, calls = _fake_ladder(monkeypatch, {(0, 0, 0): "cold", (0, 1, 1): "cold"})
    pol.warm[("RXS", (0, 0, 0))] = SimpleNamespace(x=np.zeros(5), lam_g=np.zeros(3))
    E1, E2 = pol.problem.exit_state()
    pol._plan("S", 0.0, E1, E2)
    assert calls == [((0, 0, 0), ["cold"]), ((0, 1, 1), ["cold"])]
