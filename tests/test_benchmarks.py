"""The benchmarks' baselines solve the same problems (agreement only, never time)."""

import pytest

from benchmarks import suite


@pytest.mark.slow     # 1.3 s
def test_slsqp_baseline_finds_the_nlp_optimum():
    """SciPy SLSQP on the excursion program written in numpy: the same optimum as IPOPT."""
    res = suite.replan_slsqp(solves=2, cold=1)
    assert res["slsqp_failures"] == 0 and res["nlp_failures"] == 0
    assert res["share_diff_max"] < 1e-6 and res["var_rel_diff_max"] < 1e-5


def test_solve_ivp_baseline_follows_the_same_closed_loop():
    res = suite.ivp_baseline(duration=0.5)
    assert res["max_state_diff"] < 1e-9


@pytest.mark.slow   # 7 s (rockit's own build and solve)
def test_rockit_peer_finds_the_optimal_familys_optimum():
    """One excursion of the optimal family, written again in rockit: the same optimum.

    Both solvers stop at IPOPT's ``tol = 1e-8`` on differently scaled variables: their
    objectives differ by about 1e-7 relative. A program that is not the same shows at 1e-5
    and more (the speed limit sampled off the quarter points, in an early version of the peer,
    moved the optimum by 9e-5), hence the tolerance; and our constraints hold at rockit's
    optimum."""
    res = suite.rockit_peer(solves=1, cold=1)
    assert res["failures"] == {"ours": 0, "rockit": 0} and res["compared"] == 2
    assert res["objective_rel_diff_max"] < 1e-5
    assert res["T_diff_max"] < 1e-4 and res["violation_max"] < 1e-6


@pytest.mark.slow   # 20 s of closed loop and cold solves; benchmarks/suite.py stays in the quick
                    # tier through the SLSQP, solve_ivp and throughput tests here
def test_replan_optimal_solves_warm_at_the_closed_loops_exits():
    res = suite.replan_optimal(solves=3, cold=1, duration=12.0)
    assert res["solves"] >= 1 and res["failures"] == 0 and res["cold_failures"] == 0
    assert res["warm"]["n"] == res["solves"] and res["programs_per_switch"] == 1
    assert res["same_as_closed_loop"] == 1.0      # replayed: the policy's own solves
    assert res["vmax"] == suite.VMAX and res["amax"] == suite.AMAX


@pytest.mark.slow
def test_replan_optimal_reports_an_infeasible_start(tmp_path):
    """two-zones from a start where no certified plan exists (heading 0 against the path's
    pi/2, two-zones' start before it moved to x_d(0)): its typed one-line reason."""
    from planner import load_scenario
    from planner.scenario import scenario_to_toml

    far = tmp_path / "far.toml"
    far.write_text(scenario_to_toml(load_scenario("two-zones").replace(
        {"system.x0": (-2.0, 0.1, 0.0), "system.xhat0": (-1.9, 0.2, 0.3)})))
    res = suite.replan_optimal(scenario=str(far), solves=1, cold=0, duration=4.0)
    assert res["infeasible"].startswith("the state cannot be certified inside F")


def test_expression_throughput_runs_the_same_loop():
    from benchmarks.suite import throughput_expression

    out = throughput_expression(runs=2, duration=0.5, repeats=1)
    assert out["same_violations"] and out["ratio"] > 0


def test_the_moving_region_row_reads_the_commands_timings():
    from benchmarks.__main__ import report, rows

    summary = lambda m: {"median": m, "p95": m, "min": m - 1, "max": m + 1, "iqr": 0.5, "n": 3}  # noqa: E731
    raw = {"moving": {"scenario": "carrier", "baseline": "paper-simulation", "runs": 5,
                      "moving_s": summary(70.0), "baseline_s": summary(20.0), "ratio": 3.5}}
    row, = [r for r in rows(report(raw, True), raw) if "moving region" in r.name]
    assert row.name == "optimize carrier --runs 5 (a moving region)"
    assert row.value == 70.0 and row.ok is False        # 70 s > 60 s
    assert "3.5 x optimize paper-simulation --runs 5 (20 s)" in row.note


def test_the_excursion_switches_are_read_from_the_solve_records():
    """Per excursion switch (records of ``X...`` programs at one ``t0``, between stable
    phases' solves), the first solve of each program, in order; or every solve (the ladder)."""
    from types import SimpleNamespace

    from planner.nlp import SolveRecord

    xs_a, xs_b, sxs = (SimpleNamespace(pattern=p) for p in ("XS", "XS", "SXS"))
    flow = [(sxs, 0.0), (xs_a, 1.0), (xs_a, 1.0), (xs_b, 1.0), (sxs, 2.0), (xs_a, 3.0),
            (sxs, 4.0), (xs_b, 5.0)]
    records = [SolveRecord(prog, (t, 0.0, 0.0, 0.0), {}, i, 0.0, 0.0, "main")
               for i, (prog, t) in enumerate(flow)]
    switches = suite.excursion_switches(records)
    assert [[r.solution for r in s] for s in switches] == [[1, 3], [5], [7]]
    ladders = suite.excursion_switches(records, ladder=True)
    assert [[r.solution for r in s] for s in ladders] == [[1, 2, 3], [5], [7]]
    assert [r.solution for r in suite._firsts(ladders[0])] == [1, 3]


def test_schedule_replay_reads_the_durations_lines_of_a_log():
    from benchmarks.schedule_replay import durations_from_log

    log = ("============ slowest durations ============\n"
           "3.50s setup    tests/test_a.py::test_x[1]\n"
           "1.25s call     tests/test_a.py::test_x[1]\n"
           "0.25s teardown tests/test_a.py::test_x[1]\n"
           "12.00s call     notebooks/n.ipynb::n.ipynb\n"
           "(3 durations < 0.005s hidden.)\n")
    assert durations_from_log(log) == {"tests/test_a.py::test_x[1]": 5.0,
                                       "notebooks/n.ipynb::n.ipynb": 12.0}


@pytest.mark.slow   # 5 s: two pytest-xdist workers started twice
def test_schedule_replay_gives_each_worker_the_work_it_ran(tmp_path):
    """Four items of 1, 1, 1 and 5 s on two workers: all 8 s are run once, and work stealing
    leaves no worker more than the longest item ahead of the other."""
    from benchmarks.schedule_replay import replay

    (tmp_path / "test_four.py").write_text(
        "import pytest\n\n@pytest.mark.parametrize('k', range(4))\ndef test_k(k):\n"
        "    raise AssertionError('a replay runs no test')\n")
    durations = {f"test_four.py::test_k[{k}]": s for k, s in enumerate((1.0, 1.0, 1.0, 5.0))}
    for dist in ("load", "worksteal"):
        res = replay(durations, dist=dist, scale=0.1, root=tmp_path)
        assert sorted(res) == ["gw0", "gw1"]
        work = sorted(r["work"] for r in res.values())
        assert sum(work) == pytest.approx(8.0) and work[1] - work[0] <= 5.0


@pytest.mark.slow   # 6 s: a 4 s mission of the optimal family
def test_mission_solves_counts_the_missions_own_solves(capsys):
    """``benchmarks.mission_solves``: its counts are the recorder's, of the same mission; bad
    seeds and a bad scenario name are one line and exit status 2."""
    from benchmarks.mission_solves import LIMIT_STATUS, main, mission_solves
    from planner.nlp import record_solves

    with record_solves() as rec:
        m = mission_solves("paper-simulation", 0, duration=4.0)
    assert m.solves == len(rec.records) > 0
    assert m.iterations == sum(r.iterations for r in rec.records) > 0
    assert m.at_limit == sum(r.status == LIMIT_STATUS for r in rec.records) == 0
    assert m.fast == sum(r.status == "Active_Set_Newton" for r in rec.records)
    assert 0.0 < m.on_path < 1.0 and m.violations == 0 and m.fallbacks == 0
    assert f"{m.iterations} iterations" in str(m)
    with pytest.raises(SystemExit) as exc:
        main(["paper-simulation", "--seeds", "0,x"])
    assert exc.value.code == 2
    assert "--seeds: comma-separated integers" in capsys.readouterr().err
    with pytest.raises(SystemExit) as exc:        # a bad name: one line, before any mission
        main(["mocap-rectangle,convoy"])
    err = capsys.readouterr().err
    assert exc.value.code == 2 and "scenario = 'mocap-rectangle,convoy'" in err
    assert "Traceback" not in err


@pytest.mark.slow   # a 10 s mission of mocap-rectangle and its warm solve, twice (about 10 s)
def test_warm_box_solves_the_missions_warm_solves_both_ways(capsys):
    """``benchmarks.warm_box``: the warm IPOPT solves of a mission solved again with the box
    and with the program's bounds (the box switched off in the block, and back after it); a
    bad name is one line and exit status 2."""
    from benchmarks.warm_box import _program_bounds, main, warm_box
    from planner.nlp import NlpOptions
    from planner.nlp.plane import PlaneProgram, program
    from planner.problem import as_problem

    w = warm_box("mocap-rectangle", duration=10.0)
    assert w.solves >= 1 and w.iterations[0] > 0 and w.failures == (0, 0)
    assert f"{w.solves} warm IPOPT solves" in str(w)
    prog = program(as_problem("mocap-rectangle"), "XS", NlpOptions(transitions="optimal"))
    box = PlaneProgram.box
    with _program_bounds():
        lo, hi = prog.box(None)
        assert PlaneProgram.box is not box and lo is prog.lbw and hi is prog.ubw
    assert PlaneProgram.box is box
    with pytest.raises(SystemExit) as exc:
        main(["no-such-scenario"])
    assert exc.value.code == 2 and "Traceback" not in capsys.readouterr().err
