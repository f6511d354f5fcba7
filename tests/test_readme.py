"""The README's Python examples run as written (shorter runs: fewer seeds, shorter missions)."""

import os
import re
from pathlib import Path

import pytest

README = Path(__file__).resolve().parents[1] / "README.md"


def _blocks(kind: str) -> list[str]:
    return re.findall(rf"```{kind}\n(.*?)```", README.read_text(), flags=re.S)


def _shortened(code: str, replacements) -> str:
    for old, new in replacements:
        assert old in code, f"the README's example no longer has {old!r}"
        code = code.replace(old, new)
    return code


@pytest.mark.slow
def test_readme_python_example_runs():
    """The API example (the last Python block): one seed of 3 s instead of five of 30 s."""
    code = _blocks("python")[-1]
    short = code.replace("seeds=range(5))", "seeds=range(1), duration=3.0)")
    assert short.count("duration=3.0") == code.count("seeds=range(5))") >= 1
    scope = {}
    exec(compile(short, str(README), "exec"), scope)
    assert scope["p"].certificate.passed
    assert 0 <= scope["f"].certified_tracked_share <= scope["f"].on_path_share


@pytest.mark.slow
def test_readme_sweep_example_runs(tmp_path):
    """The sweep file and the sweep's Python block, with 2 seeds of 2 s and 4 runs on the
    cluster: every grid point has its row, the jobs' summary its runs."""
    sweep_file, = [b for b in _blocks("toml") if "[grid]" in b]
    (tmp_path / "limits.toml").write_text(_shortened(
        sweep_file, [("seeds = 20", "seeds = 2"), ("duration = 10.0", "duration = 2.0")]))
    code, = [b for b in _blocks("python") if "sweep(" in b]
    short = _shortened(code, [("range(500)", "range(4)"), ("batch=125", "batch=2")])
    here = os.getcwd()
    os.chdir(tmp_path)
    try:
        scope = {}
        exec(compile(short, str(README), "exec"), scope)
    finally:
        os.chdir(here)
    res = scope["res"]
    assert len(res.rows) == 2 * 2 * 2 + 2 * 2     # nlp: speed x V_M x transitions; smootherstep
    assert all(r.stats.runs == 2 for r in res.rows)
    assert scope["stats"].runs == 4 and scope["stats"].failures == 0
