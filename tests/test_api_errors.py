"""The Python API raises, as a typed exception, the one line the command prints (issue 31).

Every malformed file of ``tests/malformed/`` goes through :func:`dwellplan.plan` (and a few
through :func:`dwellplan.compare`): the exception is a :class:`~planner.scenario.ScenarioError`
or a :class:`~planner.policy.PlanningError` whose message is the command's line without the
command's own words (``infeasible scenario: ...; nothing written``). The geometries an NLP
family cannot plan, and a disturbance that needs a bound, raise the same line through
:func:`dwellplan.plan`, :func:`dwellplan.simulate` and :func:`dwellplan.compare` as through
``optimize``."""

import fnmatch
import warnings

import pytest

import dwellplan
from dwellplan.cli import main
from planner.nlp import NlpOptions
from planner.policy import PlanningError, PlanningWarning
from planner.scenario import ScenarioError

from test_malformed import FILES, expectation

WRAPPERS = (("infeasible scenario: ", "; nothing written"),
            ("solver failure: ", "; nothing written"),
            ("--design nlp: ", "; run --design smootherstep"))
"""The command's own words around the API's message."""

SLOW_FILES = {"infeasible_limits"}    # the NLP's programs are built before it finds no plan


def api_message(line: str) -> str:
    """The command's message (after ``optimize: ``) without the command's own words."""
    for pre, post in WRAPPERS:
        if line.startswith(pre) and line.endswith(post):
            return line[len(pre):-len(post)]
    return line


def same(message: str, pattern: str) -> bool:
    return (fnmatch.fnmatchcase(message, pattern) if "*" in pattern else message == pattern)


@pytest.mark.parametrize("path", [pytest.param(f, marks=pytest.mark.slow)
                                  if f.stem in SLOW_FILES else f for f in FILES],
                         ids=[f.stem for f in FILES])
def test_the_api_raises_the_commands_line_for_every_malformed_file(path):
    code, message = expectation(path)
    with pytest.raises((ScenarioError, PlanningError)) as err:
        dwellplan.plan(str(path), design="nlp", cycles=1)
    got = str(err.value)
    assert "\n" not in got
    assert same(got, api_message(message)), f"\n got: {got}\nwant: {api_message(message)}"


@pytest.mark.parametrize("name", ["mocap-rectangle", "two-zones", "carrier"])
def test_a_family_that_cannot_plan_the_geometry_is_one_line_everywhere(name, capsys):
    """The blend families need a disk and a circle: the API says what the command says."""
    options = NlpOptions(transitions="paper-blends")
    assert main([name, "--design", "nlp", "--transitions", "paper-blends"]) == 2
    line, = capsys.readouterr().err.splitlines()
    want = api_message(line.removeprefix("optimize: "))
    assert "the NLP's paper-blends transitions handle a disk region and a circle path" in want
    calls = [lambda: dwellplan.plan(name, design="nlp", cycles=1, options=options),
             lambda: dwellplan.simulate(name, dwellplan.online_policy("nlp", options=options),
                                        duration=0.1),
             lambda: dwellplan.compare(name, ["nlp"], seeds=[0], duration=0.1,
                                       options=options, offline=False)]
    for call in calls:
        with pytest.raises(ScenarioError) as err:
            call()
        assert str(err.value) == want


def test_a_disturbance_that_needs_a_bound_is_one_line_everywhere(tmp_path, capsys):
    path = tmp_path / "calm.toml"
    path.write_text("[disturbance]\nkind = \"uniform\"\nhigh = 0.0\n")
    assert main([str(path), "--disturbance", "adversarial"]) == 2
    line, = capsys.readouterr().err.splitlines()
    assert line.startswith("optimize: --disturbance adversarial: ")
    want = line.removeprefix("optimize: --disturbance adversarial: ")
    for call in (lambda: dwellplan.simulate(str(path), dwellplan.SmootherstepPolicy,
                                            duration=0.1, disturbance="adversarial"),
                 lambda: dwellplan.compare(str(path), ["smootherstep"], seeds=[0],
                                           duration=0.1, disturbance="adversarial",
                                           offline=False)):
        with pytest.raises(ScenarioError) as err:
            call()
        assert str(err.value) == f"disturbance = 'adversarial': {want}"


@pytest.mark.slow
def test_compare_with_on_failure_warn_leaves_the_nlp_out_and_runs_the_rest(tmp_path):
    """No certified plan at t = 0 (a start given far from where the plan starts): with
    ``"warn"`` the comparison goes on without the NLP, the warning quoting the error; with
    ``"error"`` the error is raised."""
    path = tmp_path / "far.toml"
    path.write_text("[system]\nx0 = [0.1, 0.2, 0.0]\nxhat0 = [0.2, 0.3, 0.5]\n"
                    "[region]\nkind = \"rectangle\"\nsize = [4.0, 3.0]\ncorner_radius = 0.25\n"
                    "[path]\nkind = \"circle\"\nradius = 3.5\n")
    with pytest.raises(PlanningError) as err:
        dwellplan.compare(str(path), seeds=[0], duration=0.5, offline=False,
                          options=NlpOptions(transitions="optimal"))
    warn = NlpOptions(transitions="optimal", on_failure="warn")
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        cmp = dwellplan.compare(str(path), seeds=[0], duration=0.5, options=warn,
                                offline=False)
    assert list(cmp.figures) == ["smootherstep"]
    said = [str(w.message) for w in caught if issubclass(w.category, PlanningWarning)]
    assert len(said) == 1 and "the NLP design is left out of the comparison" in said[0]
    assert said[0].endswith(str(err.value))
