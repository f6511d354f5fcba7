"""Outputs all or nothing, and the command's exit statuses: 0 done, 1 bug, 2 input, 3 solver."""

import os
from pathlib import Path

import pytest

import dwellplan.report as report
from dwellplan.cli import main
from dwellplan.report import compare, write_files, write_outputs
from planner import load_scenario
from planner.nlp import NlpOptions
from planner.policy import PlanningError

SMALL = """name = "small"
[limits]
speed = 5.54
accel = 37.6
[design]
cycles = 1
"""
"""paper-simulation with the limits set (no smootherstep run needed) and one cycle: fast."""

RUN = ["--runs", "1", "--duration", "3", "--no-figures"]


def tree(root: Path) -> dict:
    """Every folder and file under ``root`` with its content (``None`` for folders)."""
    return {str(p.relative_to(root)): (None if p.is_dir() else p.read_bytes())
            for p in sorted(root.rglob("*"))}


@pytest.fixture
def small(tmp_path):
    f = tmp_path / "small.toml"
    f.write_text(SMALL)
    return f


@pytest.fixture
def fail_nth(monkeypatch):
    """Make the n-th call of ``os.<name>`` raise ``OSError`` (once)."""
    def arm(name, n):
        real = getattr(os, name)
        calls = {"n": 0}

        def flaky(*a, **k):
            calls["n"] += 1
            if calls["n"] == n:
                raise OSError(28, f"injected failure of os.{name}")
            return real(*a, **k)
        monkeypatch.setattr(os, name, flaky)
        return calls
    return arm


def _files(root: Path) -> dict:
    return {root / "old" / "a.txt": b"new a", root / "old" / "b.txt": b"new b",
            root / "new" / "deep" / "c.txt": b"new c", root / "d.txt": b"new d"}


def _seed(root: Path) -> None:
    (root / "old").mkdir()
    (root / "old" / "a.txt").write_bytes(b"old a")
    (root / "keep.txt").write_bytes(b"untouched")


def test_write_files_writes_everything_and_leaves_no_temporaries(tmp_path):
    _seed(tmp_path)
    written = write_files(_files(tmp_path))
    assert sorted(p.name for p in written) == ["a.txt", "b.txt", "c.txt", "d.txt"]
    after = tree(tmp_path)
    assert after["old/a.txt"] == b"new a" and after["new/deep/c.txt"] == b"new c"
    assert after["keep.txt"] == b"untouched"
    assert not [k for k in after if k.rsplit("/", 1)[-1].startswith(".")]
    mask = os.umask(0)
    os.umask(mask)
    assert (tmp_path / "d.txt").stat().st_mode & 0o777 == 0o666 & ~mask


@pytest.mark.parametrize("n", [1, 2, 4])
def test_failed_rename_leaves_the_tree_as_found(tmp_path, fail_nth, n):
    _seed(tmp_path)
    before = tree(tmp_path)
    calls = fail_nth("replace", n)
    with pytest.raises(OSError, match="injected"):
        write_files(_files(tmp_path))
    assert calls["n"] >= n
    assert tree(tmp_path) == before


def test_failed_temporary_write_leaves_the_tree_as_found(tmp_path, fail_nth):
    _seed(tmp_path)
    before = tree(tmp_path)
    fail_nth("fsync", 3)
    with pytest.raises(OSError, match="injected"):
        write_files(_files(tmp_path))
    assert tree(tmp_path) == before


@pytest.fixture(scope="module")
def comparison():
    sc = load_scenario("paper-simulation").replace(design__cycles=1)
    return compare(sc, ["smootherstep"], seeds=[0], duration=3.0)


def test_figure_failure_writes_nothing(comparison, tmp_path, monkeypatch):
    def broken(cmp):
        raise RuntimeError("the figure cannot be drawn")
    monkeypatch.setattr(report, "_figures_png", broken)
    with pytest.raises(RuntimeError):
        write_outputs(comparison, tmp_path / "out", tmp_path / "r" / "report.json")
    assert tree(tmp_path) == {}


def test_write_outputs_in_an_existing_folder_replaces_only_its_files(comparison, tmp_path):
    out = tmp_path / "out"
    out.mkdir()
    (out / "notes.txt").write_text("mine")
    (out / "report.json").write_text("old")
    written = write_outputs(comparison, out, figures_too=False)
    assert sorted(p.name for p in written) == ["plan-smootherstep.json",
                                               "reference-smootherstep.csv", "report.json"]
    assert (out / "notes.txt").read_text() == "mine"
    assert (out / "report.json").read_text().startswith("{")


def test_cli_rename_failure_exits_2_and_leaves_nothing(small, tmp_path, fail_nth, capsys):
    out = tmp_path / "out"
    fail_nth("replace", 2)          # the design is not the point: the paper's, the cheaper
    assert main([str(small), "--design", "smootherstep", "--out", str(out), *RUN]) == 2
    err = capsys.readouterr().err.splitlines()
    assert len(err) == 1 and err[0].startswith("optimize: cannot write the outputs: ")
    assert err[0].endswith("; nothing written")
    assert not out.exists()


def test_cli_figure_bug_exits_1_in_one_line_and_leaves_nothing(tmp_path, monkeypatch, capsys):
    def broken(cmp):
        raise ZeroDivisionError("division by zero in a figure")
    monkeypatch.setattr(report, "_figures_png", broken)
    f = tmp_path / "s.toml"
    f.write_text(SMALL)
    out = tmp_path / "out"
    args = [str(f), "--design", "smootherstep", "--out", str(out), "--runs", "1",
            "--duration", "3"]
    assert main(args) == 1
    err = capsys.readouterr().err.splitlines()
    assert err == ["optimize: internal error: ZeroDivisionError: division by zero in a figure "
                   "(a bug; rerun with --verbose for the traceback); nothing written"]
    assert not out.exists()
    assert main(args + ["--verbose"]) == 1
    err = capsys.readouterr().err
    assert "Traceback (most recent call last)" in err and "in broken" in err
    assert err.splitlines()[-1].startswith("optimize: internal error: ZeroDivisionError")
    assert not out.exists()


@pytest.mark.slow   # 8 s (starved programs of their own); quick: the exit status of a solver
# PlanningError (test_planning_error_kinds_map_to_exit_statuses) and IPOPT's failure named in
# it (tests/test_nlp.py::test_solver_options_pass_through_and_failure_policy)
def test_cli_solver_failure_exits_3(small, tmp_path, monkeypatch, capsys):
    real = report.compare
    starved = NlpOptions(solver_options={"ipopt.max_iter": 1})
    monkeypatch.setattr(report, "compare", lambda *a, **k: real(*a, **{**k, "options": starved}))
    out = tmp_path / "out"
    assert main([str(small), "--design", "nlp", "--out", str(out), *RUN]) == 3
    err = capsys.readouterr().err.splitlines()
    assert len(err) == 1 and err[0].startswith("optimize: solver failure: ")
    assert "Maximum_Iterations_Exceeded" in err[0] and err[0].endswith("; nothing written")
    assert not out.exists()


@pytest.mark.parametrize("kind, code, head", [("infeasible", 2, "infeasible scenario: "),
                                               ("solver", 3, "solver failure: ")])
def test_planning_error_kinds_map_to_exit_statuses(tmp_path, monkeypatch, capsys, kind, code,
                                                   head):
    def fails(*a, **k):
        raise PlanningError("no phase fits\n(second line)", kind)
    monkeypatch.setattr(report, "compare", fails)
    assert main(["--out", str(tmp_path / "out")]) == code
    err = capsys.readouterr().err.splitlines()
    assert err == [f"optimize: {head}no phase fits (second line); nothing written"]
    assert not (tmp_path / "out").exists()


def test_interrupt_exits_130_and_writes_nothing(tmp_path, monkeypatch, capsys):
    def interrupted(*a, **k):
        raise KeyboardInterrupt
    monkeypatch.setattr(report, "compare", interrupted)
    assert main(["--out", str(tmp_path / "out")]) == 130
    assert capsys.readouterr().err == "optimize: interrupted; nothing written\n"
    assert not (tmp_path / "out").exists()


def test_usage_errors_return_2_in_process(capsys):
    assert main(["--runs", "many"]) == 2
    err = capsys.readouterr().err.splitlines()
    assert len(err) == 1 and "--runs" in err[0] and "see optimize --help" in err[0]
    assert main(["--help"]) == 0
    assert "Exit status: 0 done; 2 bad input" in " ".join(capsys.readouterr().out.split())


@pytest.mark.parametrize("flag, make, needle", [
    ("--out", "file", "exists and is not a folder"),
    ("--out", "file/sub", "is not a folder"),
    ("--report", "dir", "is a folder; give a file name"),
])
def test_unusable_output_paths_are_refused_before_running(tmp_path, monkeypatch, capsys, flag,
                                                          make, needle):
    (tmp_path / "file").write_text("x")
    (tmp_path / "dir").mkdir()
    called = []
    monkeypatch.setattr(report, "compare", lambda *a, **k: called.append(1))
    before = tree(tmp_path)
    assert main([flag, str(tmp_path / make)]) == 2
    err = capsys.readouterr().err.splitlines()
    assert len(err) == 1 and needle in err[0]
    assert called == [] and tree(tmp_path) == before


@pytest.mark.slow     # 3 s: two NLP runs of the command
def test_no_solver_output_without_verbose(small, tmp_path, capfd):
    import json

    assert main([str(small), "--design", "nlp", "--out", str(tmp_path / "a"), *RUN]) == 0
    quiet = capfd.readouterr()
    assert "EXIT:" not in quiet.out + quiet.err and quiet.err == ""
    # the family that ran, named (a disk and a circle: the paper's blends, the default there)
    assert "\nnlp transitions: paper-blends\n" in quiet.out
    rep = json.loads((tmp_path / "a" / "report.json").read_text())
    assert rep["nlp_transitions"] == "paper-blends"


@pytest.mark.slow   # 4-8 s: the verbose solver options are programs of their own
def test_solver_output_with_verbose(small, tmp_path, capfd):
    assert main([str(small), "--design", "nlp", "--out", str(tmp_path / "b"), *RUN,
                 "--verbose"]) == 0
    loud = capfd.readouterr()
    assert "EXIT: Optimal Solution Found" in loud.out
    assert "optimize: offline plan: nlp" in loud.err


def test_thin_margins_warn_on_stderr_and_still_succeed(small, tmp_path, monkeypatch, capsys):
    monkeypatch.setattr(report, "THIN_VM_SHARE", 0.99)
    out = tmp_path / "out"
    assert main([str(small), "--design", "nlp", "--out", str(out), *RUN]) == 0
    err = capsys.readouterr().err.splitlines()
    assert len(err) == 1
    assert err[0].startswith("optimize: warning: nlp offline plan has thin certificate margins "
                             "(V_M margin ")
    assert "< 99%" in err[0]
    assert (out / "plan-nlp.json").exists()


def test_uncertified_plan_warns(tmp_path, capsys):
    f = tmp_path / "s.toml"
    f.write_text('name = "s"\n[design]\ncycles = 2\n')
    assert main([str(f), "--design", "smootherstep", "--out", str(tmp_path / "o"), *RUN]) == 0
    err = capsys.readouterr().err.splitlines()
    assert len(err) == 1
    assert err[0].startswith("optimize: warning: smootherstep offline plan is not certified: "
                             "condition ")


def _starve(monkeypatch):
    real = report.compare
    starved = NlpOptions(solver_options={"ipopt.max_iter": 1}, on_failure="fallback")
    monkeypatch.setattr(report, "compare", lambda *a, **k: real(*a, **{**k, "options": starved}))


@pytest.mark.slow     # 3 s; the quick tier has test_fallbacks'
def test_cli_a_starved_nlp_falls_back_and_its_offline_plan_is_the_paper_designs(
        small, tmp_path, monkeypatch, capsys):
    """One IPOPT iteration with the command's on_failure="fallback": the closed loop flies the
    paper design's phases (counted); the offline plan is the paper design's, certified, with
    the reason: exit 0."""
    import json

    _starve(monkeypatch)
    out = tmp_path / "out"
    assert main([str(small), "--out", str(out), *RUN]) == 0
    cap = capsys.readouterr()
    assert "offline nlp plan (the smootherstep design's plan in place of the NLP's" in cap.out
    assert "returning the paper design's plan from the initial errors after a hold" in cap.err
    rep = json.loads((out / "report.json").read_text())
    off = rep["offline"]["nlp"]
    assert off["replaced_by"] == "smootherstep" and off["certified"]
    assert "Maximum_Iterations_Exceeded" in off["replaced_because"]
    assert rep["designs"]["nlp"]["fallbacks"] == 2 and "failures" not in rep
    plan = json.loads((out / "plan-nlp.json").read_text())
    assert plan["design"] == "smootherstep" and plan["replaces_nlp"]["certified"]


def test_cli_a_starved_nlp_falls_back_and_writes_what_finished(small, tmp_path, monkeypatch,
                                                              capsys):
    """As above, with the paper design's held plan made to fail: no offline plan of either
    design certifies with these limits: exit 3 naming both, after the smootherstep files and
    the report are written."""
    import importlib
    import json

    _starve(monkeypatch)
    monkeypatch.setattr(importlib.import_module("planner.plan"), "held_cycles",
                        lambda *a, **k: None)
    out = tmp_path / "out"
    assert main([str(small), "--out", str(out), *RUN]) == 3
    cap = capsys.readouterr()
    err = cap.err.splitlines()
    assert err[-1].startswith("optimize: solver failure: nlp offline: neither design "
                              "certifies a plan: the NLP: ")
    assert err[-1].endswith("; the rest written")
    assert any("the NLP found no certified plan at 2 switch(es) in 1 of 1 run(s)" in e
               for e in err)
    assert [ln.split()[0] for ln in cap.out.splitlines()].count("fallbacks") == 1
    assert sorted(p.name for p in out.iterdir()) == [
        "plan-smootherstep.json", "reference-smootherstep.csv", "report.json"]
    rep = json.loads((out / "report.json").read_text())
    assert rep["designs"]["nlp"]["fallbacks"] == 2 and rep["designs"]["smootherstep"][
        "fallbacks"] == 0
    assert rep["failures"]["nlp offline"].startswith("neither design certifies")


def test_the_fallback_note_counts_the_warnings_when_the_closed_loop_stopped():
    """A closed loop that stopped (no figures) after flying a fallback: the note counts the
    fallback warnings, not the runs' figures (it said "0 switch(es) in 0 of 0 run(s)")."""
    import warnings
    from types import SimpleNamespace

    from dwellplan.cli import _fallback_notes
    from planner.nlp.fallback import FallbackWarning

    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        warnings.warn("t = 0.000 s: no certified NLP stable plan", FallbackWarning)
    stopped = SimpleNamespace(per_run={}, logs={})
    note, = _fallback_notes(stopped, caught)
    assert note.startswith("the NLP found no certified plan at 1 switch(es) before its closed "
                           "loop stopped and flew a certified fallback there")
    assert note.endswith("first: t = 0.000 s: no certified NLP stable plan")
    assert _fallback_notes(stopped, []) == []
