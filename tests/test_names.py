"""One name for each design and family, one spelling for overrides, plans that say when they
are not certified, margins read where their condition first fails."""

import math
import subprocess
import sys
import warnings

import pytest
from command import optimize

import planner
from planner.nlp import NlpOptions
from planner.policy import UncertifiedPlanWarning
from planner.scenario import BUILTIN_SCENARIOS, ScenarioError, load_scenario
from sim.metrics import TIMED


def test_the_nlp_family_smootherstep_is_a_deprecated_alias_of_paper_blends():
    with pytest.warns(DeprecationWarning, match="use 'paper-blends'"):
        opts = NlpOptions(transitions="smootherstep")
    assert opts == NlpOptions() and opts.transitions == "paper-blends"
    assert "smootherstep" not in planner.TRANSITIONS
    assert "smootherstep" in planner.DESIGNS      # the paper's design keeps its name


def test_the_command_knows_the_same_families_and_warns_on_the_old_spelling():
    from dwellplan import cli

    assert cli.TRANSITIONS == planner.TRANSITIONS
    r = subprocess.run([sys.executable, "-m", "dwellplan", "--transitions", "smootherstep",
                        "--show-scenario"], capture_output=True, text=True)
    assert r.returncode == 0
    assert r.stderr.startswith("optimize: warning: --transitions smootherstep is deprecated: "
                               "use --transitions paper-blends")


def test_overrides_are_spelled_section_dot_field_everywhere():
    sc = load_scenario("paper-simulation")
    assert sc.replace({"design.cushion": 0.5}) == sc.replace(design__cushion=0.5)
    assert sc.replace({"design.cushion": 0.5}).design.cushion == 0.5
    with pytest.raises(ScenarioError, match=r"^desgn\.cushion = 0\.5: unknown section; did you "
                                            r"mean 'design'\?$"):
        sc.replace({"desgn.cushion": 0.5})
    with pytest.raises(ScenarioError, match="given twice"):
        sc.replace({"design.cushion": 0.5}, design__cushion=0.6)


def test_an_uncertified_plan_warns_and_says_so_in_its_repr_with_readable_margins():
    with pytest.warns(UncertifiedPlanWarning, match="not certified: condition 2"):
        p = planner.plan("paper-simulation", design="smootherstep")
    assert "NOT certified: condition 2" in repr(p) and len(repr(p)) < 300
    cert = p.certificate
    # the first stable phase is never certainly inside: margins are read up to its end, in
    # their units, not after the bound has diverged (it reached 1e16 there before)
    first_end = p.cycles[0].stable.t0 + p.cycles[0].stable.duration
    assert cert.margins_until == pytest.approx(first_end)
    m = cert.margins
    assert -1.0 < m.inside < 0 and -p.problem.V_M * 10 < m.V_M < 0
    assert all(math.isinf(v) or abs(v) < 10 for v in vars(m).values())
    assert cert.summary()["margins_until_s"] == pytest.approx(first_end)


def test_a_certified_plan_reads_its_margins_to_its_end_and_does_not_warn():
    with warnings.catch_warnings():
        warnings.simplefilter("error", UncertifiedPlanWarning)
        p = planner.plan("paper-simulation", design="nlp", cycles=2, vmax=5.5, amax=38.0)
    assert p.certificate.margins_until == pytest.approx(p.duration)
    assert p.excursions == 2 and len(p.cycles) == 3 and p.cycles[-1].excursion is None
    assert "certified" in repr(p) and "NOT" not in repr(p)


@pytest.mark.slow
def test_the_same_seed_gives_the_same_figures_under_any_runs(tmp_path):
    """The NLP's like-for-like limits follow a fixed rule (the smootherstep design's peaks on
    seeds 0 to 19), not the batch: seed 3 alone and fourth of four give the same figures."""
    import json

    from dwellplan.cli import main

    def report(name, *args):
        path = tmp_path / f"{name}.json"
        assert main(["--design", "nlp", "--duration", "4", "--no-figures", "--report",
                     str(path), *args]) == 0
        return json.loads(path.read_text())

    alone = report("alone", "--runs", "1", "--seed", "3")
    batch = report("batch", "--runs", "4", "--seed", "0")
    assert alone["nlp_limits"] == batch["nlp_limits"]
    assert alone["seeds"] == [3] and batch["seeds"] == [0, 1, 2, 3]
    a, b = alone["per_run"]["nlp"][0], batch["per_run"]["nlp"][3]
    timed = set(TIMED)
    assert {k: v for k, v in a.items() if k not in timed} == \
        {k: v for k, v in b.items() if k not in timed}


@pytest.mark.slow     # 1.8 s: a run of the command
def test_a_run_on_a_pipe_prints_progress_lines(monkeypatch, capsys, tmp_path):
    """stderr is not a terminal under pytest: progress comes as lines (here one per update;
    :data:`sim.progress.EVERY_S` apart otherwise), and nothing is written without --out."""
    import sim.progress
    from dwellplan.cli import main

    monkeypatch.setattr(sim.progress, "EVERY_S", 0.0)
    monkeypatch.chdir(tmp_path)
    assert main(["--design", "smootherstep", "--runs", "1", "--duration", "2"]) == 0
    err = capsys.readouterr().err.splitlines()
    lines = [e for e in err if e.startswith("closed loop: ")]
    assert lines and lines[-1].startswith("closed loop: 100% (2000 of 2000 steps, ")
    assert list(tmp_path.iterdir()) == []


def test_help_gives_the_defaults_and_list_scenarios_whole_sentences():
    r = optimize("--help")
    text = " ".join(r.stdout.split())
    assert "nothing is written without --out or --report" in text
    for flag in ("--design", "--duration", "--runs", "--seed", "--disturbance"):
        after = text[text.index(flag + " ", text.index("options:")):]
        assert "default" in after[:260], flag
    r = optimize("--list-scenarios")
    lines = r.stdout.splitlines()
    assert len(lines) == len(BUILTIN_SCENARIOS) and all(line.endswith(".") for line in lines)
    assert "lemniscate of Bernoulli that passes around both." in lines[3]
