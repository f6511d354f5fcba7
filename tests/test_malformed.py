"""Malformed scenario files: exact exit status and one-line message, no traceback, no files.

Each file in ``tests/malformed/`` states on its first line what ``optimize FILE`` must do:
``# exit N: message``, where ``{path}`` stands for the file's path as given and ``*`` for any
text (used where the planner's own numbers appear). Every file runs in-process; a few also
run as ``python -m dwellplan FILE --out DIR`` subprocesses, the way users run it.
"""

import fnmatch
import subprocess
import sys
from pathlib import Path

import pytest

from dwellplan.cli import main
from planner.scenario import (
    BUILTIN_SCENARIOS,
    Gains,
    Scenario,
    ScenarioError,
    load_scenario,
    scenario_from_dict,
)

CORPUS = Path(__file__).parent / "malformed"
FILES = sorted(CORPUS.glob("*.toml"))
SUBPROCESS = ["syntax_unclosed_header.toml", "type_table_for_number.toml",
              "cross_uniform_bound.toml",
              # 4 s (the process builds the NLP's programs before it finds no plan): the full
              # tier; its exit status and line are checked in the quick tier in process
              pytest.param("infeasible_limits.toml", marks=pytest.mark.slow)]


def expectation(path: Path) -> tuple[int, str]:
    head = path.read_bytes().split(b"\n", 1)[0].decode("ascii")
    assert head.startswith("# exit "), f"{path.name}: first line must be '# exit N: message'"
    code, message = head[len("# exit "):].split(": ", 1)
    return int(code), message.replace("{path}", str(path))


def matches(line: str, message: str) -> bool:
    expected = f"optimize: {message}"
    if "*" in message:
        return fnmatch.fnmatchcase(line, expected)
    return line == expected


def test_corpus_is_large_and_varied():
    names = [f.name for f in FILES]
    assert len(names) >= 30
    for prefix in ("syntax_", "type_", "unknown_", "dimension_", "cross_", "nan", "inf"):
        assert any(n.startswith(prefix) for n in names), prefix
    assert all(expectation(f)[0] == 2 for f in FILES)


@pytest.mark.parametrize("path", FILES, ids=[f.stem for f in FILES])
def test_malformed_file_in_process(path, tmp_path, capsys):
    code, message = expectation(path)
    out = tmp_path / "out"
    assert main([str(path), "--design", "nlp", "--out", str(out)]) == code
    captured = capsys.readouterr()
    lines = captured.err.splitlines()
    assert len(lines) == 1, captured.err
    assert matches(lines[0], message), f"\n got: {lines[0]}\nwant: optimize: {message}"
    assert captured.out == ""
    assert not out.exists()


@pytest.mark.parametrize("name", SUBPROCESS)
def test_malformed_file_subprocess(name, tmp_path):
    path = CORPUS / name
    code, message = expectation(path)
    out = tmp_path / "out"
    r = subprocess.run([sys.executable, "-m", "dwellplan", str(path), "--design", "nlp",
                        "--out", str(out)], capture_output=True, text=True)
    assert r.returncode == code
    assert "Traceback" not in r.stderr
    lines = r.stderr.splitlines()
    assert len(lines) == 1, r.stderr
    assert matches(lines[0], message), f"\n got: {lines[0]}\nwant: optimize: {message}"
    assert r.stdout == ""
    assert not out.exists()


def test_existing_out_folder_left_as_found(tmp_path, capsys):
    out = tmp_path / "out"
    out.mkdir()
    (out / "report.json").write_text("an earlier run")
    assert main([str(CORPUS / "infeasible_limits.toml"), "--design", "nlp",
                 "--out", str(out), "--report", str(tmp_path / "r.json")]) == 2
    assert sorted(p.name for p in out.iterdir()) == ["report.json"]
    assert (out / "report.json").read_text() == "an earlier run"
    assert not (tmp_path / "r.json").exists()
    assert len(capsys.readouterr().err.splitlines()) == 1


def test_missing_file_and_folder_as_scenario(tmp_path, capsys):
    assert main([str(tmp_path / "nope.toml")]) == 2
    err = capsys.readouterr().err
    assert err.startswith("optimize: scenario = ") and "not a file nor a built-in name" in err
    assert main([str(tmp_path)]) == 2
    assert len(capsys.readouterr().err.splitlines()) == 1


# -- the same checks on dicts and dataclasses (the API the notebooks and scripts use) -----------


@pytest.mark.parametrize("data, message", [
    ({"system": {"drift": "zero", "A": "x"}},
     'system.A = "x": must be a number or a 3x3 matrix (a list of 3 rows of 3 numbers)'),
    ({"system": {"A": [1.0, 2.0, 3.0]}},
     "system.A = [1.0, 2.0, 3.0]: must be a number or a 3x3 matrix"),
    ({"system": {"position": [0, True]}},
     "system.position = [0, true]: must be two distinct integer state indices in 0..2"),
    ({"system": {"dim": 2, "x0": [0.1, 0.2], "xhat0": [0.1, 0.2]}},
     "path.others = \"polar-angle\": 'polar-angle' fills one component, and system.dim = 2 "
     "leaves 0 besides the position: give a list of 0 constants"),
    ({"path": {"others": [1.0, 2.0]}}, "path.others = [1.0, 2.0]: must have 1 entries"),
    ({"path": {"rate": 60.0}}, "path.rate = 60.0: turns 0.06 rad per simulation step"),
    ({"design": {"alpha": 61.0}}, "design.alpha = 61.0: must be <= 60 s"),
    ({"design": {"alpha": 31.0}}, "design.alpha = 31.0: must be < simulation.duration = 30 s"),
    ({"design": {"v_cross": 7.0}, "limits": {"speed": 6.0}},
     "design.v_cross = 7.0: must be < limits.speed = 6"),
    ({"design": {"cycles": True}}, "design.cycles = true: must be an integer from 1 to 200"),
    ({"simulation": {"seed": -1}}, "simulation.seed = -1: must be an integer from 0 to"),
    ({"simulation": {"seed": 2 ** 40}}, "simulation.seed = 1099511627776: must be an integer"),
    ({"simulation": {"dt": 0.01, "duration": 0.05}},
     "simulation.duration = 0.05: must be at least 10 steps of simulation.dt = 0.01 s"),
    ({"gains": {"observer": "high-gain", "eps": 1e-6}, "bounds": {"method": "paper"}},
     "gains.eps = 1e-06: (k2 + dbar^2/eps) x simulation.dt = "),
    ({"disturbance": {"kind": "uniform", "bound": 0.05}},
     "disturbance.bound = 0.05: the uniform process on [0, 0.06] in 3 components reaches"),
    ({"disturbance": {"low": -1e10}}, "disturbance.low = -10000000000.0: must be a finite "
                                      "number of magnitude at most 1e+09"),
    ({"gains": {"k1": 10 ** 400}}, "must be a finite number"),
    ({"bounds": {"z_min": 0.01, "e_min": 0.02}},
     "bounds.e_min = 0.02: give only one of V_T, z_min, e_min (given: z_min, e_min)"),
    ({"bounds": {"z_max": 0.5, "z_min": 0.6}},
     "bounds.V_T = 0.18: must be < bounds.V_M = 0.125 (bounds.V_T is given as bounds.z_min"),
    ({"name": "two\nlines"}, 'name = "two\\nlines": must be a non-empty one-line string'),
    ({"name": "x" * 101}, "must be a non-empty one-line string of at most 100 printable"),
    ({"V_M": 0.1}, "V_M = 0.1: unknown top-level key; 'V_M' is a key of [bounds]"),
    ({"limits": {"V_M": 0.1}}, "limits.V_M = 0.1: unknown key; 'V_M' belongs in [bounds]"),
    ({"bounds": {"Method": "tight"}}, "bounds.Method = \"tight\": unknown key; did you mean "
                                      "'method'?"),
    ({"path": {"kind": "circel"}}, "allowed: 'circle', 'lemniscate', 'waypoints'; did you mean "
                                   "'circle'?"),
    ({"region": {"center": {"x": 0.0}}}, "region.center = {x = 0.0}: must be a list of numbers "
                                         "with 2 entries (got a table)"),
])
def test_dict_validation_messages(data, message):
    with pytest.raises(ScenarioError) as err:
        scenario_from_dict(data)
    assert message in str(err.value), str(err.value)
    assert "\n" not in str(err.value)


def test_scenario_sections_must_be_their_dataclasses():
    with pytest.raises(ScenarioError, match=r"^gains = \{k1 = 2\}: must be a Gains"):
        Scenario(gains={"k1": 2})
    assert Scenario(gains=Gains(k1=2.0)).gains.k1 == 2.0


def test_replace_checks_names_and_applies_a_section_at_once():
    sc = BUILTIN_SCENARIOS["paper-simulation"]()
    with pytest.raises(ScenarioError, match="unknown key of \\[simulation\\]; did you mean "
                                            "'duration'"):
        sc.replace(simulation__durration=3.0)
    with pytest.raises(ScenarioError, match="unknown section; did you mean 'gains'"):
        sc.replace(gainz__k1=3.0)
    # duration and dt together: the duration alone would fail the step-count check
    sc2 = sc.replace(simulation__duration=2e5, simulation__dt=0.01)
    assert (sc2.simulation.duration, sc2.simulation.dt) == (2e5, 0.01)


def test_byte_order_mark_is_accepted(tmp_path):
    f = tmp_path / "bom.toml"
    f.write_bytes(b"\xef\xbb\xbf[gains]\nk1 = 2.0\n")
    assert load_scenario(str(f)).gains.k1 == 2.0
