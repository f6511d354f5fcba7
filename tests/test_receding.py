"""The receding-horizon point of a long "optimal" program and its rung in the offline plan."""

import numpy as np
import pytest

from planner.nlp import NlpOptions
from planner.nlp.plane import program
from planner.nlp.program import ProgramSolution
from planner.nlp.plane_plans import plan_offline_plane, rest_start
from planner.nlp.plane_receding import (RECEDING_STATUS, chunks, receding_point,
                                        receding_solution)
from planner.policy import PlanningError
from planner.problem import as_problem

OPTIMAL = NlpOptions(transitions="optimal")
VMAX, AMAX = 5.54, 39.3     # the smootherstep design's peaks on paper-simulation


def test_chunks_cover_the_pattern_once_each_ending_after_an_excursion():
    for pattern in ("RXS", "RXSXSXS", "XS", "XSXSXS", "SXSXS"):
        parts = chunks(pattern)
        assert [k for ch in parts for k in ch] == list(range(len(pattern)))
        assert all(pattern[ch[-1]] == "X" for ch in parts[:-1])
        assert pattern[parts[-1][-1]] == "S" and pattern[parts[-1][-2]] == "X"
    for bad in ("RS", "RXSX", ""):
        with pytest.raises(ValueError, match="pattern"):
            chunks(bad)


@pytest.fixture(scope="module")
def exit_start():
    pb = as_problem("paper-simulation")
    first = rest_start(pb.geometry, pb.point_at_depth(pb.exit_depth(), 0.0, 0)[:2], 0.0, 0)
    return pb, first, pb.exit_state()


@pytest.mark.slow   # 6 s (the quick tier: receding_point's example, and the rung below)
def test_the_laid_point_is_each_short_solve_end_to_end_and_a_point_of_the_long_program(
        exit_start):
    pb, first, (E1, E2) = exit_start
    long = program(pb, "XSXS", OPTIMAL)
    pt = receding_point(long, 0.0, E1, E2, first, vmax=VMAX, amax=AMAX)
    assert pt is not None and pt.violation <= 1e-6
    # independently: the first short program alone, from the same start
    short = program(pb, "XSXS"[:1] + "S", OPTIMAL)
    sol = short.solve(0.0, E1, E2, first, vmax=VMAX, amax=AMAX)
    assert sol.success
    (wa, _), (wb, _) = long.slices[0], short.slices[0]
    assert np.allclose(pt.x[wa], sol.warm_start.x[wb], atol=1e-9)
    # the long program's own rows, evaluated here, hold at the laid point (bounds too)
    p = long.parameters(0.0, E1, E2, first, VMAX, AMAX)
    g = long.constraints(pt.x, long.with_features(p, long.crossing_choice(pt.x, p)[0]))
    assert np.all(g >= long.lbg - 1e-6) and np.all(g <= long.ubg + 1e-6)
    assert np.all(pt.x >= long.lbw - 1e-9) and np.all(pt.x <= long.ubw + 1e-9)
    # the share is the long program's: on-path time over the horizon, from its own sums
    res = receding_solution(long, pt)
    on_path = sum(pt.x[i] for i, nm in enumerate(long.names) if nm.startswith("T2 "))
    assert res.status == RECEDING_STATUS and res.success
    t_end = long.phase_end(pt.x, len(long.pattern) - 1)[0]
    assert res.share == pytest.approx(on_path / (t_end - 0.0), rel=1e-9)


def _fail_the_long_program(monkeypatch, long):
    """Every solve of ``long`` fails at once (no solve run); other programs solve as usual."""
    real = type(long).solve

    def failing(self, *a, **kw):
        if self is long:
            return ProgramSolution((), 0.0, "Maximum_Iterations_Exceeded", False, 0, 0.0)
        return real(self, *a, **kw)

    monkeypatch.setattr(type(long), "solve", failing)


@pytest.mark.slow   # 4-8 s (the quick tier: the rung's failure below, receding_point's example)
def test_an_offline_plan_whose_solves_fail_is_laid_cycle_by_cycle_and_certified(monkeypatch):
    """The cold rung of the long program fails (forced): the receding-horizon plan is the
    offline plan, certified by the same certificate, and the attempts say so."""
    pb = as_problem("paper-simulation")
    _fail_the_long_program(monkeypatch, program(pb, "R" + "XS" * 2, OPTIMAL))
    off = plan_offline_plane(pb, cycles=2, vmax=VMAX, amax=AMAX, options=OPTIMAL)
    assert off.certificate.passed and off.solution.status == RECEDING_STATUS
    names = [a.name for a in off.attempts]
    assert names[0] == "cold" and names[-1] == "receding horizon"
    assert str(off.attempts[-1]) == "receding horizon: certified"
    assert 0.0 < off.solution.share < 1.0


def test_where_a_short_solve_fails_too_the_ladder_goes_on_and_says_what_failed(monkeypatch):
    pb = as_problem("paper-simulation")
    monkeypatch.setattr(type(program(pb, "RXS", OPTIMAL)), "solve", lambda self, *a, **kw:
                        ProgramSolution((), 0.0, "Maximum_Iterations_Exceeded", False, 0, 0.0))
    with pytest.raises(PlanningError) as err:
        plan_offline_plane(pb, cycles=2, vmax=VMAX, amax=AMAX, options=OPTIMAL)
    msg = str(err.value)
    assert "receding horizon: IPOPT Maximum_Iterations_Exceeded (the RXS from t = " in msg
    assert msg.index("cold") < msg.index("receding horizon") < msg.index("continuous")


def _pentagon(tmp_path):
    """docs/DESIGN.md's rounded pentagon (the file its offline-plan note and the README run)."""
    import re
    from pathlib import Path

    from planner import load_scenario

    design = (Path(__file__).resolve().parents[1] / "docs" / "DESIGN.md").read_text()
    text, = [b for b in re.findall(r"```toml\n(.*?)```", design, flags=re.S)
             if 'name = "my-pentagon"' in b]
    (tmp_path / "pent.toml").write_text(text)
    return load_scenario(tmp_path / "pent.toml")


def test_the_documented_pentagon_loads_as_a_rounded_polygon_inside_its_path(tmp_path):
    sc = _pentagon(tmp_path)
    pb = as_problem(sc)
    assert sc.region.kind == "polygon" and len(sc.region.vertices) == 5
    assert sc.region.corner_radius == 0.2 and sc.design.cycles == 10
    # the path (a 2.3 m circle) lies outside F everywhere: every excursion leaves it
    t = np.linspace(0.0, pb.geometry.path.period, 200)
    pts = pb.geometry.path_state(t)[0][:, :2]
    assert np.all(np.asarray(pb.geometry.signed_distance(pts, 0.0)) > 0.9)


@pytest.mark.slow   # the short solves and the certificate on the documented polygon
def test_the_documented_pentagon_is_laid_cycle_by_cycle_into_a_certified_plan(tmp_path,
                                                                            monkeypatch):
    """Its 2-cycle plan, the long program made to fail, at the smootherstep design's limits
    there (6.51 m/s, 30.9 m/s^2)."""
    pb = as_problem(_pentagon(tmp_path))
    _fail_the_long_program(monkeypatch, program(pb, "R" + "XS" * 2, OPTIMAL))
    off = plan_offline_plane(pb, cycles=2, vmax=6.51, amax=30.9, options=OPTIMAL)
    assert off.certificate.passed and off.solution.status == RECEDING_STATUS
    assert str(off.attempts[-1]) == "receding horizon: certified"
    assert 0.0 < off.solution.share < 1.0
