"""Defaults that fit the user's geometry, errors that say a value is a default, units shown."""

import tomllib

import pytest

from planner.keys import KEYS
from planner.scenario import (SECTIONS, BUILTIN_SCENARIOS, ScenarioError, load_scenario,
                              scenario_to_toml)

ELLIPSE = """
[region]
kind = "ellipse"
center = [0.0, 0.0]
semi_axes = [1.2, 0.7]
angle = 0.5

[path]
kind = "circle"
radius = 2.0
"""


def test_a_minimal_ellipse_gets_a_cushion_inside_it(tmp_path):
    """paper-simulation's cushion (0.9 m) does not fit an ellipse 0.7 m deep: the default is
    0.9 of its depth instead, and the scenario is usable."""
    f = tmp_path / "ellipse.toml"
    f.write_text(ELLIPSE)
    sc = load_scenario(f)
    assert sc.design.cushion == pytest.approx(0.9 * 0.7)
    assert sc.design.partition == BUILTIN_SCENARIOS["paper-simulation"]().design.partition


def test_a_region_away_from_the_origin_moves_the_initial_state_into_it(tmp_path):
    f = tmp_path / "far.toml"
    f.write_text(ELLIPSE.replace("center = [0.0, 0.0]\nsemi", "center = [6.0, 1.0]\nsemi")
                 .replace("radius = 2.0", "center = [6.0, 1.0]\nradius = 2.0"))
    sc = load_scenario(f)
    assert sc.system.x0[:2] == pytest.approx((6.0, 1.0))
    assert sc.system.xhat0[:2] == pytest.approx((6.1, 1.1))   # the default offset kept


def test_an_error_on_a_key_the_file_does_not_set_says_it_is_the_default(tmp_path):
    f = tmp_path / "fast.toml"
    f.write_text("[system]\nA = 4.0\n")
    with pytest.raises(ScenarioError, match=r"^gains\.k2 = 3\.0: must exceed the Lipschitz "
                                            r"constant c = 4 \(gains\.k2 is not in the file: "
                                            r"this is paper-simulation's default; set k2 in "
                                            r"\[gains\]\)$"):
        load_scenario(f)
    f.write_text("[gains]\nk2 = 3.0\n[system]\nA = 4.0\n")
    with pytest.raises(ScenarioError, match=r"^gains\.k2 = 3\.0: must exceed the Lipschitz "
                                            r"constant c = 4$"):
        load_scenario(f)


@pytest.mark.parametrize("name", list(BUILTIN_SCENARIOS))
def test_show_scenario_marks_the_units_and_reads_back(name):
    sc = BUILTIN_SCENARIOS[name]()
    text = scenario_to_toml(sc)
    assert "  # s\n" in text and "  # m\n" in text
    if name == "two-zones":
        assert "angle = 0.3  # rad\n" in text
    assert load_scenario(name) == sc
    from planner.scenario import scenario_from_dict

    assert scenario_from_dict(tomllib.loads(text)) == sc


def test_every_key_of_every_section_has_its_unit_and_meaning():
    from dataclasses import fields

    for sec, cls in SECTIONS.items():
        missing = [f.name for f in fields(cls) if f.name not in KEYS[sec]]
        assert missing == [], f"[{sec}] keys without an entry in planner/keys.py: {missing}"


def test_the_committed_scenario_reference_is_the_generated_one():
    """docs/scenario-reference.md is what ``optimize --scenario-reference`` prints: regenerate
    it with ``optimize --scenario-reference > docs/scenario-reference.md``."""
    import subprocess
    import sys
    from pathlib import Path

    from planner.scenario import scenario_reference

    page = (Path(__file__).resolve().parents[1] / "docs" / "scenario-reference.md").read_text()
    assert page == scenario_reference(), ("docs/scenario-reference.md is stale: run optimize "
                                        "--scenario-reference > docs/scenario-reference.md")
    r = subprocess.run([sys.executable, "-m", "dwellplan", "--scenario-reference"],
                       capture_output=True, text=True)
    assert r.returncode == 0 and r.stdout == page
    from dataclasses import fields

    from planner.scenario import SECTIONS

    for sec, cls in SECTIONS.items():
        for f in fields(cls):
            assert f"| `{f.name}` |" in page, f"{sec}.{f.name}"
