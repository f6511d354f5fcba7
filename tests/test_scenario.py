"""Scenarios: built-ins, TOML round trip, unit conversions, validation messages."""

import math
import tomllib

import pytest

from planner.scenario import (BUILTIN_SCENARIOS, ScenarioError, load_scenario,
                              scenario_from_dict, scenario_to_toml)


@pytest.mark.parametrize("name", list(BUILTIN_SCENARIOS))
def test_builtin_round_trips_through_toml(name, tmp_path):
    sc = load_scenario(name)
    f = tmp_path / "s.toml"
    f.write_text(scenario_to_toml(sc))
    assert load_scenario(str(f)) == sc


def test_paper_simulation_reading(paper_sim):
    assert paper_sim.dbar == pytest.approx(0.06 * math.sqrt(3))
    assert paper_sim.lipschitz == pytest.approx(0.5)
    assert paper_sim.bounds.V_M == pytest.approx(0.9 ** 2 / 4)
    assert paper_sim.bounds.V_T == pytest.approx(0.02 ** 2 / 4)


def test_bounds_given_as_norms():
    sc = scenario_from_dict({"bounds": {"e_max": 0.9, "e_min": 0.02}})
    assert (sc.bounds.V_M, sc.bounds.V_T) == pytest.approx((0.2025, 1e-4))
    sc = scenario_from_dict({"bounds": {"z_max": 0.9, "z_min": 0.14}})
    assert (sc.bounds.V_M, sc.bounds.V_T) == pytest.approx((0.405, 0.0098))


def test_matrix_drift_lipschitz_is_spectral_norm():
    sc = scenario_from_dict({"system": {"A": [[0.0, 1.0, 0.0], [0.0, 0.0, 0.0],
                                              [0.0, 0.0, 0.2]]}, "gains": {"k2": 3.0}})
    assert sc.lipschitz == pytest.approx(1.0)


@pytest.mark.parametrize("data, message", [
    ({"gains": {"k2": 0.4}}, "gains.k2 = 0.4: must exceed the Lipschitz constant c = 0.5"),
    ({"bounds": {"V_T": 0.3}}, "bounds.V_T = 0.3: must be < bounds.V_M = 0.2025"),
    ({"path": {"radius": 0.5}}, "path: enters F at t = 0.000 s, at (0.500, 0.000), and goes "
                                "0.5 m deep: the path must lie entirely outside F"),
    ({"design": {"cushion": 1.5}}, "design.cushion = 1.5: the cushion point must lie inside F"),
    ({"design": {"partition": [0.3, 0.3, 0.3]}}, "weights must sum to 1"),
    ({"system": {"x0": [0.1, 0.2]}}, "system.x0 = [0.1, 0.2]: must have 3 entries"),
    ({"gains": {"kk1": 1.0}}, "gains.kk1 = 1.0: unknown key; did you mean 'k1'?"),
    ({"gains": {"k1": float("nan")}}, "gains.k1 = nan: must be a finite number"),
    ({"limits": {"speed": 1.0}}, "limits.speed = 1.0: the path itself moves at"),
    ({"gains": {"observer": "kalman"}}, "allowed: 'sliding-mode', 'high-gain'"),
])
def test_validation_names_field_and_allowed(data, message):
    with pytest.raises(ScenarioError) as err:
        scenario_from_dict(data)
    assert message in str(err.value)
    assert "\n" not in str(err.value)


def test_toml_syntax_error_gives_line(tmp_path):
    f = tmp_path / "bad.toml"
    f.write_text("[gains]\nk1 = = 3\n")
    with pytest.raises(ScenarioError, match=r"line 2"):
        load_scenario(str(f))


def test_show_scenario_toml_is_valid(paper_exp):
    data = tomllib.loads(scenario_to_toml(paper_exp))
    assert data["system"]["drift"] == "zero"
    assert scenario_from_dict(data) == paper_exp


_TRIANGLE = {"name": "t", "region": {"kind": "polygon",
                                     "vertices": [[-1.5, -1.0], [1.8, -0.8], [0.0, 1.7]]},
             "path": {"kind": "circle", "radius": 2.6, "rate": 0.5},
             "design": {"cushion": 0.1817}}


def test_a_sharp_corner_narrower_than_90_degrees_is_named_with_the_radius_that_fits():
    """Along an edge's inward normal at a sharp corner of 64.8 degrees the anchor leaves F at
    any depth: the message names the corner and the corner radius (half the depth) with which
    every anchor is inside, and that radius loads."""
    from planner.scenario.files import fit_defaults

    base = BUILTIN_SCENARIOS["paper-simulation"]()
    with pytest.raises(ScenarioError) as err:
        fit_defaults(_TRIANGLE, base)
    msg = str(err.value)
    assert "F's corner at (0.000, 1.700) is sharp and narrower than 90 degrees (64.8)" in msg
    assert "region.corner_radius >= 0.0909 m" in msg and "\n" not in msg
    rounded = dict(_TRIANGLE, region=dict(_TRIANGLE["region"], corner_radius=0.1817 / 2))
    assert fit_defaults(rounded, base).region.corner_radius == pytest.approx(0.09085)
    # a right angle keeps its anchors on the boundary at worst: no hint, it loads
    square = dict(_TRIANGLE, region={"kind": "rectangle", "center": [0, 0], "size": [2, 2]})
    assert fit_defaults(square, base).region.corner_radius == 0.0
