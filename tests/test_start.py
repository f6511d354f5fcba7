"""The start (issue 31, item 2): a file with its own geometry and no ``x0`` starts at the
reference's own start with a small estimate error, ``--show-scenario`` says so, and every
message about the start names the start the plan expects, the key to set and the errors it
was computed from."""

import tomllib

import numpy as np
import pytest
from command import optimize

import planner
from planner.nlp import NlpOptions
from planner.nlp.diagnose import diagnose
from planner.policy import PlanningError
from planner.problem import as_problem
from planner.reference import START_ERROR

LAB = """name = "lab"
[region]
kind = "rectangle"
center = [2.0, 1.5]
size = [4.0, 3.0]
corner_radius = 0.25
[path]
kind = "waypoints"
points = [[-1.0, -1.0], [5.0, -1.0], [5.0, 4.0], [-1.0, 4.0]]
corner_radius = 0.5
speed = 1.0
others = "heading"
"""
PAPER_START = {"system.x0": (0.1, 0.2, 0.0), "system.xhat0": (0.2, 0.3, 0.5236)}


@pytest.fixture(scope="module")
def lab(tmp_path_factory):
    path = tmp_path_factory.mktemp("lab") / "lab.toml"
    path.write_text(LAB)
    return path


def test_a_file_with_its_own_geometry_starts_at_the_references_start(lab):
    sc = planner.load_scenario(lab)
    pb = as_problem(sc)
    xd0 = pb.reference_start
    assert np.allclose(sc.system.x0, xd0, atol=1e-12)
    assert np.allclose(np.subtract(sc.system.xhat0, sc.system.x0), [START_ERROR] * 2 + [0.0])
    E1, E2 = pb.initial_errors(xd0)
    assert E1 == pytest.approx(START_ERROR * np.sqrt(2)) and E2 == pytest.approx(E1)
    # the reference's start: 0.9 m (the cushion) inside F along the normal through the
    # boundary point nearest the route's start g(0), so g(0), that point and x_d(0) lie on
    # one line: |g(0) - x_d(0)| = dist(g(0), F) + 0.9 (to the 1 mm that the frame's smoothing
    # in time moves it)
    g0 = pb.geometry.path_state(0.0)[0].ravel()[:2]
    gap = float(pb.geometry.signed_distance(g0, 0.0))
    assert gap > 0 and np.linalg.norm(g0 - xd0[:2]) == pytest.approx(gap + 0.9, abs=1e-3)
    assert -float(pb.geometry.signed_distance(xd0[:2], 0.0)) <= 0.9 + 1e-9
    assert set(sc.derived) == {"system.x0", "system.xhat0"}


def test_show_scenario_says_where_the_start_comes_from_and_reads_back_equal(lab, tmp_path):
    r = optimize(str(lab), "--show-scenario")
    assert r.returncode == 0, r.stderr
    x0_line = next(ln for ln in r.stdout.splitlines() if ln.startswith("x0 = "))
    xhat0_line = next(ln for ln in r.stdout.splitlines() if ln.startswith("xhat0 = "))
    assert "not in the file: the reference's start x_d(0)" in x0_line
    assert f"x0 + {START_ERROR:g} m on each position component" in xhat0_line
    f = tmp_path / "shown.toml"
    f.write_text(r.stdout)
    assert planner.load_scenario(f) == planner.load_scenario(lab)
    assert tomllib.loads(r.stdout)["system"]["x0"] == list(planner.load_scenario(lab).system.x0)


def test_a_file_without_its_own_geometry_keeps_the_papers_start(tmp_path):
    f = tmp_path / "gains.toml"
    f.write_text("[gains]\nk1 = 2.5\n")
    sc = planner.load_scenario(f)
    assert sc.system.x0 == planner.load_scenario("paper-simulation").system.x0
    assert sc.derived == {}


def test_a_start_given_in_the_file_is_kept(lab, tmp_path):
    f = tmp_path / "given.toml"
    f.write_text(LAB.replace("[region]", "[system]\nx0 = [0.5, 0.5, 0.0]\n[region]"))
    sc = planner.load_scenario(f)
    assert sc.system.x0 == (0.5, 0.5, 0.0) and "system.x0" not in sc.derived


def test_the_nlp_plans_from_the_default_start(lab):
    sc = planner.load_scenario(lab)
    opt = NlpOptions(transitions="optimal")
    assert planner.plan(sc, "nlp", cycles=1, options=opt).certificate.passed


@pytest.mark.slow     # 3 s: the move to the deepest point and a solve first; quick sibling:
#                       test_the_offline_nlp_names_the_start_on_the_papers_disk
def test_the_nlp_certifies_a_far_start_by_the_deepest_point_and_names_one_it_cannot(lab):
    """The paper's start in the lab (``||e1(0)|| = 1.612`` at depth 0.708 m): the plan moves
    to the deepest point, holds and is certified (it failed condition 2 by ``Vbar = 1.095e-4
    > V_T`` while the brake's samples had no room between them); an estimate 2 m off the
    state cannot be certified anywhere in ``F``, and the error names the start."""
    sc = planner.load_scenario(lab)
    opt = NlpOptions(transitions="optimal")
    far = sc.replace(PAPER_START)
    assert far.derived == {}                       # the replaced keys are no longer derived
    assert planner.plan(far, "nlp", cycles=1, options=opt).certificate.passed
    _names_the_start(sc.replace({"system.x0": (0.1, 0.2, 0.0),
                                 "system.xhat0": (1.7, 1.4, 0.5236)}), opt)


def _names_the_start(sc, options):
    pb = as_problem(sc)
    xd = ", ".join(f"{v:.4g}" for v in pb.reference_start)
    E1, E2 = pb.initial_errors(pb.reference_start)
    with pytest.raises(PlanningError) as exc:
        planner.plan(sc, "nlp", cycles=1, options=options)
    msg = str(exc.value)
    assert f"||e1(0)|| = ||xhat0 - x_d(0)|| = {E1:.4g}" in msg
    assert f"||e2(0)|| = ||x0 - xhat0|| = {E2:.4g}" in msg
    assert f"x_d(0) = [{xd}]" in msg and "set system.x0" in msg


def test_the_offline_nlp_names_the_start_on_the_papers_disk():
    far = planner.load_scenario("paper-simulation").replace(
        {"system.x0": (0.0, 0.9, 0.0), "system.xhat0": (0.0, -0.9, 3.0)})
    _names_the_start(far, NlpOptions(transitions="paper-blends"))


def test_the_certificate_of_the_first_stable_phase_names_the_start(lab):
    far = planner.load_scenario(lab).replace(PAPER_START)
    with pytest.warns(planner.policy.UncertifiedPlanWarning):
        p = planner.plan(far, "smootherstep", cycles=1)
    first = p.certificate.failures[0]
    assert first.t == 0.0 and "never certainly inside" in first.message
    assert "from the initial errors ||e1(0)||" in str(first) and "system.x0" in first.hint
    assert str(first) in p.certificate.summary()["failures"][0]     # the plan file has it too
    assert "system.x0" not in repr(p)                  # the plan's repr stays one short line
    later = [str(f) for f in p.certificate.failures[1:]]
    assert later and not any("system.x0" in m for m in later)


# the optimal family in a subprocess (6 s); quick: the same message through the API
# (test_the_nlp_plans_from_the_default_start_and_names_the_start_when_it_cannot)
@pytest.mark.slow
def test_the_command_line_names_the_start_in_its_one_line(lab, tmp_path):
    f = tmp_path / "far.toml"
    f.write_text(LAB.replace("[region]", "[system]\nx0 = [0.1, 0.2, 0.0]\n"
                                         "xhat0 = [0.2, 0.3, 0.5236]\n[region]"))
    r = optimize(str(f), "--design", "nlp", "--transitions", "optimal", "--runs", "1",
                 "--duration", "2", "--no-figures", "--out", str(tmp_path / "o"))
    assert r.returncode == 2
    lines = r.stderr.strip().splitlines()
    assert len(lines) == 1 and "x_d(0) = [" in lines[0] and "set system.x0" in lines[0]
    assert "||e1(0)|| = ||xhat0 - x_d(0)||" in lines[0] and "Traceback" not in r.stderr


def test_a_diagnosis_from_the_exit_state_says_so():
    pb = as_problem("paper-simulation")
    msg = diagnose(pb, pb.tight, 0.3, 0.2, "S", vmax=50.0, amax=500.0).message
    assert "from the exit state of a stable phase" in msg and "(not the initial errors)" in msg
    assert f"sqrt(2 V_T) = {np.sqrt(2 * pb.V_T):.4g}" in msg
