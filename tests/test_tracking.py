"""What the vehicle does: the tolerance, the tracked shares, the tracked objective, the front."""

import json
import math

import numpy as np
import pytest
from command import optimize

from dwellplan.cli import main
from planner import load_scenario
from planner.bounds import METHODS
from planner.plan import plan
from planner.problem import as_problem
from planner.policy import PhaseRecord
from sim.metrics import certified_tracked_time

LIMITS = {"vmax": 5.5, "amax": 38.0}


@pytest.mark.parametrize("method", METHODS)
@pytest.mark.parametrize("E1, E2, level", [(0.0, 0.01, 0.1), (0.0, 0.05, 0.3), (0.02, 0.01, 0.1),
                                           (0.0, 0.2, 0.1)])
def test_reach_time_against_bisection(method, E1, E2, level):
    """The closed form against a bisection on reach(grow(E, s)) = level; exact for the paper's
    and the Appendix's methods and for the tight one from E1 = 0, a lower bound otherwise."""
    bm = as_problem("paper-simulation").bound_model(method)
    s = float(bm.reach_time(E1, E2, level))

    def reach(t):
        return float(bm.reach(*bm.grow(E1, E2, t)))

    if reach(0.0) > level:          # already beyond: the time is negative
        assert s < 0
        return
    lo, hi = 0.0, 1.0
    while reach(hi) <= level:
        hi *= 2
    for _ in range(80):
        mid = 0.5 * (lo + hi)
        lo, hi = (mid, hi) if reach(mid) <= level else (lo, mid)
    if method == "tight" and E1 > 0:
        assert 0 <= s <= lo + 1e-12 and reach(s) <= level + 1e-12
    else:
        assert s == pytest.approx(lo, abs=1e-9)


def test_reach_time_symbolic_equals_numeric():
    import casadi as ca

    bm = as_problem("paper-simulation").tight
    e1, e2 = ca.SX.sym("e1"), ca.SX.sym("e2")
    f = ca.Function("f", [e1, e2], [bm.reach_time(e1, e2, 0.1)])
    assert float(f(0.01, 0.02)) == pytest.approx(float(bm.reach_time(0.01, 0.02, 0.1)), rel=1e-12)


class _Segment:
    def __init__(self, t0, t1, phase):
        self.t0, self.t1, self.phase = t0, t1, phase


class _Policy:
    """A schedule and reference stand-in: one excursion with two on-path pieces."""

    def __init__(self, e2):
        self.schedule = [PhaseRecord("stable", 0.0, 1.0, 0.0, 0.0, 1.0),
                         PhaseRecord("excursion", 1.0, 3.0, 0.0, e2, 3.0)]
        segs = [_Segment(0.0, 1.0, "stable"), _Segment(1.0, 1.4, "exit"),
                _Segment(1.4, 2.0, "path"), _Segment(2.0, 2.2, "exit"),
                _Segment(2.2, 3.5, "path"), _Segment(3.5, 4.0, "return")]

        class _Ref:
            segments = segs
        self.reference = _Ref()


@pytest.mark.parametrize("e2, tol", [(0.01, 0.1), (0.01, 0.3), (0.05, 0.2), (0.2, 0.1)])
def test_certified_tracked_time_against_the_closed_form(e2, tol):
    """From E1 = 0 the tight reach is within tol until reach_time: the certified time is the
    on-path time in [t0, t0 + reach_time]."""
    pb = as_problem("paper-simulation")
    s = float(pb.tight.reach_time(0.0, e2, tol))
    end = 1.0 + max(s, 0.0)
    expect = sum(max(0.0, min(b, end) - a) for a, b in ((1.4, 2.0), (2.2, 3.5)))
    got = certified_tracked_time(_Policy(e2), pb, 10.0, tol, step=1e-5)
    assert got == pytest.approx(expect, abs=2e-5)
    assert certified_tracked_time(_Policy(e2), pb, 10.0, 10.0) == pytest.approx(1.9)


def test_plan_certified_tracked_share_grows_with_the_tolerance_up_to_the_on_path_share():
    p = plan("paper-simulation", design="nlp", cycles=2, **LIMITS)
    shares = [p.certified_tracked_share(t) for t in (0.02, 0.1, 0.2, 0.5, 5.0)]
    assert shares[0] == 0.0
    assert all(a <= b for a, b in zip(shares, shares[1:]))
    assert shares[-1] == pytest.approx(p.on_path_share, abs=2e-3)
    assert p.to_dict()["certified_tracked_share"] == pytest.approx(p.certified_tracked_share(0.1))


@pytest.mark.parametrize("transitions, tol", [
    pytest.param("paper-blends", 0.1, marks=pytest.mark.slow),       # 2.5 s each
    pytest.param("paper-blends", 0.2, marks=pytest.mark.slow),
    pytest.param("quintic", 0.1, marks=pytest.mark.slow),
    pytest.param("free", 0.1, marks=pytest.mark.slow)])
def test_tracked_objective_raises_the_certified_tracked_share(transitions, tol):
    """Every family: the tracked objective's plan is certified and has more certified tracked
    time than the on-path objective's, all of its time on the path certified."""
    from planner.nlp import NlpOptions

    opts = NlpOptions(transitions=transitions)
    sc = load_scenario("paper-simulation").replace(design__tolerance=tol)
    on_path = plan(sc, design="nlp", cycles=3, options=opts, **LIMITS)
    tracked = plan(sc.replace(design__objective="tracked"), design="nlp", cycles=3,
                   options=opts, **LIMITS)
    assert on_path.certificate.passed and tracked.certificate.passed
    assert tracked.certified_tracked_share() > 1.2 * on_path.certified_tracked_share()
    assert tracked.on_path_share < on_path.on_path_share
    assert tracked.certified_tracked_share() == pytest.approx(tracked.on_path_share, abs=0.01)


def test_tracked_objective_with_a_tolerance_nothing_certifies_keeps_the_path_time():
    sc = load_scenario("paper-simulation").replace(design__tolerance=0.005,
                                                   design__objective="tracked")
    p = plan(sc, design="nlp", cycles=2, **LIMITS)
    ref = plan(sc.replace(design__objective="on-path"), design="nlp", cycles=2, **LIMITS)
    assert p.certificate.passed and p.certified_tracked_share() == 0.0
    # the tie-break: the time on the path, as the on-path objective (to the solver's tolerance)
    assert p.on_path_share == pytest.approx(ref.on_path_share, rel=1e-3)


@pytest.mark.slow
def test_cli_tolerance_and_objective_reach_the_table_and_the_report(tmp_path, capsys):
    rep = tmp_path / "report.json"
    assert main(["--runs", "1", "--duration", "6", "--no-figures", "--tolerance", "0.2",
                 "--objective", "tracked", "--report", str(rep)]) == 0
    out = capsys.readouterr().out
    assert "tolerance 0.2 m, objective tracked" in out and "certified_tracked_share" in out
    r = json.loads(rep.read_text())
    assert r["scenario"]["design"]["tolerance"] == 0.2
    assert r["scenario"]["design"]["objective"] == "tracked"
    for d in ("nlp", "smootherstep"):
        f = r["designs"][d]
        assert 0 <= f["certified_tracked_share"] <= f["on_path_share"] + 1e-12
        assert 0 <= f["tracked_share"] <= 1


@pytest.mark.parametrize("args, needle", [
    (["--tolerance", "-1"], "design.tolerance = -1.0: must be > 0"),
    (["--tolerance", "nan"], "design.tolerance = nan: must be a finite number"),
    (["--objective", "time"], "--objective: invalid choice: 'time'"),
])
def test_cli_bad_tolerance_or_objective_exits_2(tmp_path, args, needle):
    r = optimize(*args, "--out", str(tmp_path / "o"))
    err = r.stderr.strip().splitlines()
    assert r.returncode == 2 and len(err) == 1 and needle in err[0], r.stderr
    assert not (tmp_path / "o").exists()


@pytest.mark.slow
def test_front_is_monotone_in_the_tolerance_and_certified_below_on_path():
    from dwellplan.studies import tracking_front

    front = tracking_front("paper-simulation", (0.05, 0.2, 0.5),
                           designs=[("smootherstep", "on-path"), ("nlp", "tracked")],
                           disturbances=["uniform"], seeds=[0], duration=8.0)
    assert len(front.points) == 6
    for design, objective in (("smootherstep", "on-path"), ("nlp", "tracked")):
        tol, closed = front.curve(design, objective, "uniform")
        _, cert = front.curve(design, objective, "uniform", "certified_tracked_share")
        _, on = front.curve(design, objective, "uniform", "on_path_share")
        assert tol.tolist() == [0.05, 0.2, 0.5]
        assert np.all(cert <= on + 1e-12) and np.all(np.isfinite(closed))
        if design == "smootherstep":        # one set of runs: monotone in the tolerance
            assert np.all(np.diff(closed) >= 0) and np.all(np.diff(cert) >= 0)
    assert all(p.violations == 0 for p in front.points)
    assert not math.isnan(front.rows()[0]["tracked share"])


def test_front_command_prints_one_table_per_disturbance(monkeypatch, capsys):
    """``python -m dwellplan.front`` on a front of two designs at given limits (its doctest,
    with each of :data:`~dwellplan.studies.FRONT_DESIGNS` and the like-for-like limits, runs
    in the full tier: 13 s)."""
    import dwellplan.front as front
    from planner.scenario import Limits

    real = front.tracking_front
    monkeypatch.setattr(front, "tracking_front", lambda *a, **k: real(
        *a, designs=[("smootherstep", "on-path"), ("nlp", "on-path")],
        limits=Limits(5.54, 39.3), **k))
    assert front.main(["paper-simulation", "--seeds", "1", "--duration", "4",
                       "--tolerances", "0.2", "--disturbances", "uniform"]) == 0
    out = capsys.readouterr().out
    assert out.startswith("## paper-simulation, uniform disturbance, 1 seeds\n")
    header, _, smooth, nlp = [ln for ln in out.splitlines() if ln.startswith("|")]
    assert header.split("|")[-2].strip() == "tracked / smootherstep"
    assert smooth.split("|")[1:3] == [" smootherstep ", " on-path "]
    assert smooth.split("|")[-2].strip() == "1"         # its own tracked share over itself
    assert nlp.split("|")[1].strip() == "nlp" and float(nlp.split("|")[-2]) > 0
