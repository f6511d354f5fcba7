"""The optimize command: files and report shape, listing, round trip, bad input."""

import json
import subprocess
import sys
import tomllib

import pytest

from command import optimize

from dwellplan.cli import main
from sim.metrics import FIGURES


def run(*args, cwd=None):
    """The command in this process (tests/command.py); ``python -m`` itself is tested below."""
    return optimize(*args, cwd=cwd)


def test_smootherstep_end_to_end(tmp_path, capsys):
    out = tmp_path / "out"
    assert main(["--design", "smootherstep", "--out", str(out), "--runs", "1",
                 "--duration", "2"]) == 0
    table = capsys.readouterr().out
    # its peaks are printed; the scenario sets no limits, so none is named as broken
    assert "peak_speed" in table and "peak_accel" in table and "beyond" not in table
    names = sorted(p.name for p in out.iterdir())
    assert names == ["lyapunov.png", "plan-smootherstep.json", "reference-smootherstep.csv",
                     "report.json", "trajectory.png", "z_norm.png"]
    rep = json.loads((out / "report.json").read_text())
    assert rep["scenario"]["name"] == "paper-simulation"
    assert list(rep["designs"]["smootherstep"]) == list(FIGURES)
    plan = json.loads((out / "plan-smootherstep.json").read_text())
    assert plan["schema"] == "dwellplan.plan/1" and plan["design"] == "smootherstep"
    assert plan["bound_method"] == "paper"
    assert {"passed", "margins", "failures"} <= set(plan["certificate"])
    header = (out / "reference-smootherstep.csv").read_text().splitlines()[0]
    assert header == "t,x0,x1,x2,xdot0,xdot1,xdot2,phase"
    rows = (out / "reference-smootherstep.csv").read_text().splitlines()[1:4]
    ts = [float(r.split(",")[0]) for r in rows]
    assert ts[1] - ts[0] == pytest.approx(ts[2] - ts[1])


def test_list_and_show_scenario(tmp_path):
    r = run("--list-scenarios")
    assert r.returncode == 0 and "paper-simulation" in r.stdout and "paper-experiment" in r.stdout
    r = run("paper-experiment", "--show-scenario")
    assert r.returncode == 0
    f = tmp_path / "s.toml"
    f.write_text(r.stdout)
    assert tomllib.loads(r.stdout)["name"] == "paper-experiment"
    r2 = run(str(f), "--show-scenario")
    assert r2.stdout == r.stdout


@pytest.mark.parametrize("content, needle", [
    ("[gains]\nk2 = 0.2\n", "gains.k2 = 0.2: must exceed the Lipschitz constant"),
    ("[gains\n", "TOML syntax error"),
    ("[gainz]\nk1 = 1\n", "did you mean 'gains'?"),
])
def test_bad_input_exits_2_with_one_line_and_writes_nothing(tmp_path, content, needle):
    f = tmp_path / "bad.toml"
    f.write_text(content)
    out = tmp_path / "out"
    r = run(str(f), "--out", str(out))
    assert r.returncode == 2
    assert needle in r.stderr
    assert len(r.stderr.strip().splitlines()) == 1
    assert "Traceback" not in r.stderr
    assert not out.exists()


def test_unknown_scenario_name_and_bad_flag():
    r = run("paper-simulaton")
    assert r.returncode == 2 and "did you mean 'paper-simulation'" in r.stderr
    r = run("--design", "magic")
    assert r.returncode == 2 and len(r.stderr.strip().splitlines()) == 1
    r = run("--duration", "-3")
    assert r.returncode == 2 and "simulation.duration" in r.stderr


@pytest.mark.parametrize("args, needle", [
    (["--remeasure", "0"], "'0': allowed: a time from 0.01 to 10 s"),
    (["--remeasure", "abc", "--transitions", "free"], "'abc': allowed: a time from 0.01"),
    (["--remeasure", "0.1"], "--remeasure needs --transitions free"),
])
def test_bad_remeasure_exits_2_with_one_line(tmp_path, args, needle):
    out = tmp_path / "out"
    r = run(*args, "--out", str(out))
    assert r.returncode == 2 and needle in r.stderr
    assert len(r.stderr.strip().splitlines()) == 1 and "Traceback" not in r.stderr
    assert not out.exists()


def test_codegen_into_a_file_or_without_a_compiler_exits_2_and_writes_nothing(tmp_path,
                                                                           monkeypatch, capsys):
    target = tmp_path / "afile"
    target.write_text("")
    assert main(["--codegen", str(target)]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert err == [f"optimize: --codegen {str(target)!r}: exists and is not a folder"]
    from planner import ccode

    monkeypatch.setattr(ccode, "compiler", lambda: None)
    out = tmp_path / "c"
    assert main(["--codegen", str(out)]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "no C compiler" in err[0] and not out.exists()


def test_python_m_planner_still_runs_the_command_with_a_deprecation_notice():
    r = subprocess.run([sys.executable, "-m", "planner", "--list-scenarios"],
                       capture_output=True, text=True)
    assert r.returncode == 0 and "paper-simulation" in r.stdout
    assert r.stderr.splitlines() == ["optimize: warning: 'python -m planner' is deprecated and "
                                     "goes in the next release: use 'python -m dwellplan' or "
                                     "the 'optimize' command"]


def test_the_command_runs_one_blas_thread_unless_the_user_chose(monkeypatch, capsys):
    import os

    from dwellplan.threads import BLAS_THREAD_VARIABLES

    for name in BLAS_THREAD_VARIABLES:
        monkeypatch.delenv(name, raising=False)
    monkeypatch.setenv("OMP_NUM_THREADS", "3")
    assert main(["--version"]) == 0
    assert os.environ["OPENBLAS_NUM_THREADS"] == "1" and os.environ["MKL_NUM_THREADS"] == "1"
    assert os.environ["OMP_NUM_THREADS"] == "3"


def test_a_design_beyond_the_scenarios_limits_is_named_in_the_table(tmp_path):
    # the paper's design has no limits: on paper-simulation it peaks at about 3 m/s and
    # 30 m/s^2 (its like-for-like limits), beyond these (without limits no line: above)
    (tmp_path / "slow.toml").write_text("[limits]\nspeed = 2.0\naccel = 10.0\n")
    r = run(tmp_path / "slow.toml", "--design", "smootherstep", "--runs", "1", "--duration",
            "2", "--no-figures")
    assert r.returncode == 0, r.stderr
    rows = {ln.split()[0]: ln.split()[1:] for ln in r.stdout.splitlines() if ln.strip()}
    speed, accel = float(rows["peak_speed"][0]), float(rows["peak_accel"][0])
    assert speed > 2.0 and accel > 10.0
    line, = [ln for ln in r.stdout.splitlines() if "beyond" in ln]
    assert line == (f"smootherstep flew beyond the scenario's limits in closed loop (peak speed "
                    f"{speed:.4g} m/s > 2 m/s, peak acceleration {accel:.4g} m/s^2 > 10 m/s^2): "
                    f"its shares are not comparable with a design's within them")
