"""docs/own-lab.md, "your own lab in ten minutes", run as written in its order (shorter
missions): the file, the start, both designs from the command line, the certificate, the
plot and the files from Python (issue 31)."""

import json
import re
import shlex
import tomllib
from pathlib import Path

import numpy as np
import pytest
from command import optimize

ROOT = Path(__file__).resolve().parents[1]
PAGE = ROOT / "docs" / "own-lab.md"


def _blocks(kind: str) -> list[str]:
    return re.findall(rf"```{kind}\n(.*?)```", PAGE.read_text(), flags=re.S)


@pytest.fixture
def lab(tmp_path, monkeypatch):
    toml, = _blocks("toml")
    (tmp_path / "lab.toml").write_text(toml)
    monkeypatch.chdir(tmp_path)
    return tmp_path


def _optimize(line: str, cwd: Path, **shorter):
    args = shlex.split(line)
    assert args[0] == "optimize"
    for flag, value in shorter.items():
        args += [f"--{flag}", str(value)]
    return optimize(*args[1:], cwd=cwd)


def test_the_region_the_route_and_the_start(lab):
    from planner import load_scenario
    from planner.problem import as_problem
    from planner.reference import START_ERROR

    sc = load_scenario(lab / "lab.toml")
    pb = as_problem(sc)
    assert sc.region.kind == "rectangle" and sc.path.corner_radius == 0.5
    assert pb.route_warning is None and sc.path.deviation_from_polygon()[0] < 0.01
    # the page's numbers: the spline without the rounding strays 1.17 m
    spline = sc.replace({"path.corner_radius": 0.0}).path.deviation_from_polygon()[0]
    assert f"{spline:.2f} m outside this polygon" in " ".join(PAGE.read_text().split())
    assert np.allclose(sc.system.x0, pb.reference_start)
    assert np.allclose(np.subtract(sc.system.xhat0, sc.system.x0)[:2], START_ERROR)
    show, = [b for b in _blocks("bash") if "--show-scenario" in b]
    r = _optimize(show.strip(), lab)
    assert r.returncode == 0, r.stderr
    text = PAGE.read_text()
    for key in ("x0", "xhat0"):
        line = next(ln for ln in r.stdout.splitlines() if ln.startswith(f"{key} = "))
        shown = next(ln for ln in _blocks("text")[0].splitlines() if ln.startswith(f"{key} = "))
        assert line.split("#")[1] == shown.split("#")[1]               # the note, as shown
        lead = [float(v.rstrip(".")) for v in re.findall(r"-?\d+\.\d+", shown.split("#")[0])]
        assert np.allclose(tomllib.loads(line.split("#")[0])[key], lead, atol=1e-4)
    far = sc.replace({"system.x0": (0.1, 0.2, 0.0), "system.xhat0": (0.2, 0.3, 0.5236)})
    E1, E2 = as_problem(far).initial_errors(pb.reference_start)
    assert f"||xhat0 - x_d(0)|| = {E1:.4g}, ||e2(0)|| = ||x0 - xhat0|| = {E2:.4g}" in \
        " ".join(text.split())


@pytest.mark.slow      # both designs in closed loop and offline: about 50 s
def test_both_designs_from_the_command_line(lab):
    line, = [b for b in _blocks("bash") if "--design both" in b]
    r = _optimize(line.strip(), lab, duration=2)
    assert r.returncode == 0, r.stderr
    assert "offline nlp plan: certified=True" in r.stdout
    assert "nlp transitions: optimal" in r.stdout       # no flag: the geometry's family
    assert "offline smootherstep plan: certified=False" in r.stdout
    assert "smootherstep offline plan is not certified: condition 2" in r.stderr
    out = lab / "lab-out"
    assert {"plan-nlp.json", "plan-smootherstep.json", "report.json", "trajectory.png",
            "lyapunov.png"} <= {p.name for p in out.iterdir()}
    assert json.loads((out / "plan-nlp.json").read_text())["certificate"]["passed"]


# the page's NLP plan and closed loop on the lab (9 s); quick: the page's region, route and start
@pytest.mark.slow
def test_the_certificate_the_plot_and_the_files_from_python(lab, capsys):
    import planner

    code, = _blocks("python")
    short = code.replace("duration=20.0", "duration=3.0")
    assert short != code
    scope = {}
    with pytest.warns(planner.policy.UncertifiedPlanWarning):
        exec(compile(short, str(PAGE), "exec"), scope)
    nlp, paper = scope["nlp"], scope["paper"]
    assert nlp.certificate.passed and "certified" in repr(nlp)
    assert nlp.certificate.peak_speed <= 4.0 and nlp.certificate.peak_accel <= 20.0
    assert not paper.certificate.passed
    assert "Vbar only falls to" in str(paper.certificate.failures[0])
    assert (lab / "lab-nlp.png").read_bytes()[:4] == b"\x89PNG"
    assert json.loads((lab / "lab-nlp.json").read_text())["design"] == "nlp"
    assert scope["run"].violations == 0
    from planner.nlp.plane_plans import PlanePolicy

    assert isinstance(scope["logs"][0].policy, PlanePolicy)   # no options: the optimal family
    printed = capsys.readouterr().out
    assert "not in the file: the reference's start x_d(0)" in printed
