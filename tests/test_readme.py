"""The README's and the docs pages' examples run as written (shorter runs where they are long:
fewer seeds, shorter missions), and their links lead somewhere."""

import os
import re
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
README = ROOT / "README.md"
USAGE = ROOT / "docs" / "usage.md"


TESTED = {
    README: ("my-ellipse", "my-triangle", "my-sharp-rectangle"),
    USAGE: ("dwellplan.plan(", "planner.plan(", "record_solves", "sweep(", "[grid]"),
    ROOT / "docs" / "own_dynamics.md": ('drift = "expression"', "System("),
    ROOT / "docs" / "own-lab.md": ("[region]", "dwellplan.load_scenario("),
    ROOT / "docs" / "DESIGN.md": ('name = "my-pentagon"', 'name = "my-lab"'),
}
"""Per page, a string of each Python and TOML block a test runs (the tests here find their
block by it; tests/test_drift.py runs own_dynamics.md's, tests/test_own_lab.py own-lab.md's,
tests/test_receding.py and tests/test_optimal.py DESIGN.md's)."""


def _blocks(kind: str, page: Path = README) -> list[str]:
    return re.findall(rf"```{kind}\n(.*?)```", page.read_text(), flags=re.S)


def _shortened(code: str, replacements) -> str:
    for old, new in replacements:
        assert old in code, f"the example no longer has {old!r}"
        code = code.replace(old, new)
    return code


def test_usage_first_python_example_runs_as_written():
    """docs/usage.md's first API example (the README's until it became one screen), whole: a
    certified plan, its plot, two short runs."""
    code, = [b for b in _blocks("python", USAGE) if "dwellplan.plan(" in b]
    scope = {}
    exec(compile(code, str(USAGE), "exec"), scope)
    assert scope["p"].certificate.passed and "certified" in repr(scope["p"])
    assert scope["ax"].get_xlabel() == "t (s)"
    assert scope["f"].violations == 0 and 0 < scope["f"].on_path_share < 1


def test_readme_geometry_file_loads_with_a_cushion_fitted_to_it(tmp_path):
    """The "bring your own geometry" file: a rotated ellipse 0.7 m deep gets the cushion 0.63 m
    (paper-simulation's 0.9 m does not fit), and its command names the file."""
    from planner import load_scenario

    text, = [b for b in _blocks("toml") if "my-ellipse" in b]
    (tmp_path / "my-ellipse.toml").write_text(text)
    sc = load_scenario(tmp_path / "my-ellipse.toml")
    assert sc.name == "my-ellipse" and sc.region.kind == "ellipse"
    assert sc.design.cushion == pytest.approx(0.63)
    command = [b for b in _blocks("bash") if "my-ellipse.toml" in b]
    assert command and command[0].startswith("optimize my-ellipse.toml")
    # both designs, no family named: the NLP takes the optimal family, the default off a disk
    # and a circle (the README's numbers: that command's run)
    assert "--transitions" not in command[0] and "--design" not in command[0]
    from planner.problem import as_problem

    assert as_problem(sc).default_transitions == "optimal"
    assert "the flag is still needed" not in README.read_text()


@pytest.mark.slow   # the command on the README's file (3.5 s); tests/test_cli.py's check is quick
def test_readme_triangle_file_with_limits_names_the_paper_design_beyond_them(tmp_path):
    """The "limits change the comparison" file: its command names the file, and the paper's
    design (no limits) flies beyond them, which the table says (a shorter run, one design)."""
    from command import optimize

    text, = [b for b in _blocks("toml") if "my-triangle" in b]
    (tmp_path / "tri.toml").write_text(text)
    assert "`optimize tri.toml --runs 1 --duration 15 --no-figures` exits 0" in README.read_text()
    r = optimize(tmp_path / "tri.toml", "--design", "smootherstep", "--runs", "1",
                 "--duration", "6", "--no-figures")
    assert r.returncode == 0, r.stderr
    line, = [ln for ln in r.stdout.splitlines() if "beyond" in ln]
    assert line.startswith("smootherstep flew beyond the scenario's limits in closed loop "
                           "(peak speed ") and "> 2 m/s, peak acceleration " in line


@pytest.mark.slow   # one NLP cycle planned on the README's file (1 s: the quick tier is full)
def test_readme_sharp_rectangle_file_plans_a_certified_nlp_cycle(tmp_path):
    """The sharp rectangle's file: its command names it, its corners are sharp, and the NLP
    plans it (its program sees the corners rounded; the certificate does not)."""
    from planner import load_scenario, plan
    from planner.nlp.plane_models import seen_region
    from planner.problem import as_problem

    text, = [b for b in _blocks("toml") if "my-sharp-rectangle" in b]
    (tmp_path / "sharp.toml").write_text(text)
    assert ("`optimize sharp.toml --runs 1 --duration 15 --no-figures` exits 0"
            in README.read_text())
    pb = as_problem(load_scenario(tmp_path / "sharp.toml"))
    region = pb.geometry.region
    assert region.corner_radius == 0.0 and seen_region(region).corner_radius == 0.25
    p = plan(pb, design="nlp", cycles=1)
    assert p.certificate.passed and p.solver.success and p.on_path_share > 0.3


def test_every_python_and_toml_block_of_the_docs_is_run_by_a_test():
    """A block no test runs fails here: each block has one string of :data:`TESTED`, and each
    string is in one block."""
    for page in (README, *sorted((ROOT / "docs").glob("*.md"))):
        blocks = _blocks("python", page) + _blocks("toml", page)
        marks = TESTED.get(page, ())
        for block in blocks:
            assert sum(m in block for m in marks) == 1, f"{page.name}: untested {block[:60]!r}"
        for m in marks:
            assert sum(m in block for block in blocks) == 1, f"{page.name}: {m!r}"


def test_readme_links_lead_to_files():
    for page in (README, *sorted((ROOT / "docs").glob("*.md"))):
        for target in re.findall(r"\]\(([^)#]+)(?:#[^)]*)?\)", page.read_text()):
            if not target.startswith("http"):
                assert (page.parent / target).exists(), f"{page.name}: {target}"


@pytest.mark.slow
def test_usage_python_example_runs():
    """docs/usage.md's API example: one seed of 3 s instead of five of 30 s."""
    code, = [b for b in _blocks("python", USAGE) if "planner.plan(" in b]
    short = code.replace("seeds=range(5))", "seeds=range(1), duration=3.0)")
    assert short.count("duration=3.0") == code.count("seeds=range(5))") >= 1
    scope = {}
    exec(compile(short, str(USAGE), "exec"), scope)
    assert scope["p"].certificate.passed
    assert 0 <= scope["f"].certified_tracked_share <= scope["f"].on_path_share


@pytest.mark.slow
def test_usage_sweep_example_runs(tmp_path):
    """docs/usage.md's sweep file and the sweep's Python block, with 2 seeds of 2 s and 4 runs
    on the cluster: every grid point has its row, the jobs' summary its runs."""
    sweep_file, = [b for b in _blocks("toml", USAGE) if "[grid]" in b]
    (tmp_path / "limits.toml").write_text(_shortened(
        sweep_file, [("seeds = 20", "seeds = 2"), ("duration = 10.0", "duration = 2.0")]))
    code, = [b for b in _blocks("python", USAGE) if "sweep(" in b]
    short = _shortened(code, [("range(500)", "range(4)"), ("batch=125", "batch=2")])
    here = os.getcwd()
    os.chdir(tmp_path)
    try:
        scope = {}
        exec(compile(short, str(USAGE), "exec"), scope)
    finally:
        os.chdir(here)
    res = scope["res"]
    assert len(res.rows) == 2 * 2 * 2 + 2 * 2     # nlp: speed x V_M x transitions; smootherstep
    assert all(r.stats.runs == 2 for r in res.rows)
    assert scope["stats"].runs == 4 and scope["stats"].failures == 0


@pytest.mark.slow   # a 3 s closed loop of the NLP
def test_usage_recorder_example_runs():
    """docs/usage.md's solve recorder: every solve of the short closed loop, each typed."""
    code, = [b for b in _blocks("python", USAGE) if "record_solves" in b]
    scope = {}
    exec(compile(code, str(USAGE), "exec"), scope)
    rec = scope["rec"]
    assert len(rec) >= 2 and not rec.open
    assert {r.program.pattern for r in rec} >= {"XS", "SXS"}
    assert all(r.success and r.cpu_ms > 0 for r in rec)
