"""The geometry table's command: each row is what ``optimize`` reported and the CPU it took."""

import json
import math
import resource

import pytest

from dwellplan.studies.geometry_table import (COLUMNS, CommandRow, _row, command_row, main,
                                              table_markdown)
from dwellplan.studies.tables import format_value


def _children_cpu() -> float:
    use = resource.getrusage(resource.RUSAGE_CHILDREN)
    return use.ru_utime + use.ru_stime


@pytest.mark.slow   # 13 s: a whole optimize command; quick siblings: the failing command's row
#                    and the partial report below, which run the same code paths
def test_a_row_is_the_commands_report_and_its_cpu(tmp_path):
    """One scenario, one run of a 3 s mission (in 2 s the paper design never reaches the path):
    the row's figures are the report's, its ratio the two shares' quotient, its CPU the
    command's (most of what this test's children used, never more)."""
    before = _children_cpu()
    row = command_row("paper-simulation", runs=1, duration=3.0, report=tmp_path / "r.json")
    outer = _children_cpu() - before
    rep = json.loads((tmp_path / "r.json").read_text())
    nlp, ss = rep["designs"]["nlp"], rep["designs"]["smootherstep"]
    assert row.exit_status == 0 and row.message == ""
    assert row.command == ("optimize paper-simulation --runs 1 --duration 3 --no-figures "
                           "--report r.json")
    assert row.nlp_transitions == rep["nlp_transitions"] == "paper-blends"
    assert (row.nlp_on_path_share, row.nlp_tracked_share) == (nlp["on_path_share"],
                                                              nlp["tracked_share"])
    assert (row.paper_on_path_share, row.paper_tracked_share) == (ss["on_path_share"],
                                                                  ss["tracked_share"])
    assert row.on_path_ratio == pytest.approx(nlp["on_path_share"] / ss["on_path_share"],
                                              rel=1e-12)
    assert (row.nlp_violations, row.paper_violations, row.nlp_fallbacks) == (
        nlp["violations"], ss["violations"], nlp["fallbacks"])
    # one run: the pooled figures are that run's
    one, = rep["per_run"]["nlp"]
    assert (row.nlp_solve_ms_median, row.nlp_solve_ms_p95) == (one["solve_ms_median"],
                                                               one["solve_ms_p95"])
    assert 0 < row.nlp_solve_ms_median <= row.nlp_solve_ms_p95
    assert row.offline_certified is rep["offline"]["nlp"]["certified"]
    assert 0.5 * outer < row.cpu_s <= outer + 1e-9
    cells = row.cells()
    assert list(cells) == list(COLUMNS)
    assert cells["NLP solve median / p95 (ms)"] == (f"{format_value(one['solve_ms_median'])} / "
                                                    f"{format_value(one['solve_ms_p95'])}")
    assert cells["exit"] == "0" and cells["command CPU (s)"] == f"{row.cpu_s:.1f}"


def test_a_failing_command_is_a_row_saying_so(tmp_path, capsys):
    """A scenario whose command exits 2 (a speed limit below the path's own speed): a row with
    its exit status and error line, no figures, and the table goes on."""
    bad = tmp_path / "slow.toml"
    bad.write_text("[limits]\nspeed = 0.3\naccel = 1.0\n")
    assert main([str(bad), "--runs", "1", "--duration", "1"]) == 0
    out = capsys.readouterr().out
    assert "`optimize NAME --runs 1 --duration 1 --no-figures --report r.json`" in out
    line, = [ln for ln in out.splitlines() if ln.startswith(f"| {bad} |")]
    cells = [c.strip() for c in line.strip("|").split("|")]
    assert cells[COLUMNS.index("exit")] == "2 (below)"
    assert cells[COLUMNS.index("NLP on-path / tracked share")] == "- / -"
    assert f"- {bad}: exit 2: optimize: limits.speed = 0.3" in out
    assert "Total CPU of the commands: " in out


def test_a_partial_report_fills_what_finished():
    """The NLP's closed loop failed (exit 3) but the paper design's runs and a replaced offline
    plan were written: the row holds them, and says the offline plan is the paper's."""
    rep = {"nlp_transitions": "optimal",
           "designs": {"smootherstep": {"on_path_share": 0.25, "tracked_share": 0.3,
                                        "violations": 0}},
           "offline": {"nlp": {"certified": True, "replaced_by": "smootherstep"}}}
    row = _row("convoy", "optimize convoy", 3, 4.0, rep, "optimize: solver failure: x")
    assert (row.paper_on_path_share, row.paper_violations) == (0.25, 0)
    assert math.isnan(row.nlp_on_path_share) and row.nlp_violations is None
    assert math.isnan(row.on_path_ratio)
    assert row.offline_certified is True and row.offline_replaced
    cells = row.cells()
    assert cells["offline NLP plan certified"] == ("no: the paper design's plan in its place "
                                                   "(certified)")
    assert cells["violations NLP / paper"] == "- / 0"
    text = table_markdown([row, CommandRow("carrier", "optimize carrier", 0, 1.25)])
    assert text.endswith("- convoy: exit 3: optimize: solver failure: x\n\n"
                         "Total CPU of the commands: 5.2 s.")


@pytest.mark.parametrize("argv, needle", [
    (["no-such-scenario"], "NAME 'no-such-scenario': allowed: a built-in scenario"),
    (["--runs", "0"], "--runs: '0': allowed: a whole number of runs, 1 or more"),
    (["--duration", "nan"], "--duration: 'nan': allowed: a mission time in seconds, > 0")])
def test_bad_input_is_one_line_and_exit_2(capsys, argv, needle):
    assert main(argv) == 2
    err = capsys.readouterr().err
    assert needle in err and len(err.strip().splitlines()) == 1
