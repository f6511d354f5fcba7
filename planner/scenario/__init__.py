"""Scenarios: typed, validated settings of one planning problem, read from and written to TOML.

One module a job: :mod:`.validation` (the one-line errors), :mod:`.sections` and
:mod:`.spatial` (the typed sections), :mod:`.model` (the :class:`Scenario` and its checks
across sections), :mod:`.files` (TOML in and out), :mod:`.builtin` (the built-in scenarios) and
:mod:`.manual` (the scenario reference). What a scenario builds, its shapes and its drift's
constants, lives beside the geometry: :mod:`planner.shapes` and :mod:`planner.reachable`.

Every key, with its type, unit, default, allowed values and the designs that read it, is in
docs/scenario-reference.md (generated from these dataclasses and :mod:`planner.keys` by
:func:`scenario_reference`, ``optimize --scenario-reference``).

Examples
--------
>>> from planner.scenario import load_scenario
>>> sc = load_scenario("paper-simulation")
>>> sc.region.kind, sc.path.kind
('disk', 'circle')
"""

from ..reachable import DRIFT_SAMPLES, DriftConstants, reachable_samples
from ..shapes import (
                      MAX_MOVING_SAMPLES,
                      MOVING_RESOLUTION,
                      PATH_SAMPLES,
                      UNION_RESOLUTION,
                      Shapes,
                      sampled_lower_bound,
)
from .builtin import (
                      BUILTIN_SCENARIOS,
                      carrier,
                      convoy,
                      double_gyre,
                      double_gyre_drift,
                      mocap_rectangle,
                      paper_experiment,
                      paper_simulation,
                      rotating_current,
                      two_zones,
)
from .files import load_scenario, scenario_from_dict, scenario_to_toml
from .manual import scenario_reference
from .model import SECTIONS, Scenario
from .sections import (
                      DISTURBANCE_KEYS,
                      DISTURBANCE_KINDS,
                      DRIFTS,
                      Bounds,
                      DesignSettings,
                      Disturbance,
                      Gains,
                      Limits,
                      Simulation,
                      System,
)
from .spatial import MOTION_KEYS, MOTION_REQUIRED, PATH_KEYS, REGION_KEYS, Motion, PathSpec, Region
from .validation import (
                      MAX_GAIN_STEP,
                      MAX_MAGNITUDE,
                      MAX_PATH_STEP,
                      MAX_STABLE_S,
                      MAX_STEPS,
                      ScenarioError,
)

__all__ = [
    "ScenarioError",
    "DRIFTS",
    "DriftConstants",
    "System",
    "Disturbance",
    "DISTURBANCE_KINDS",
    "Gains",
    "Bounds",
    "Region",
    "Motion",
    "MOTION_KEYS",
    "PathSpec",
    "Limits",
    "DesignSettings",
    "Simulation",
    "Scenario",
    "BUILTIN_SCENARIOS",
    "load_scenario",
    "scenario_from_dict",
    "scenario_to_toml",
    "scenario_reference",
    # the rest of the old module's public names, still importable from here
    "MAX_MAGNITUDE", "MAX_STEPS", "MAX_GAIN_STEP", "MAX_PATH_STEP", "MAX_STABLE_S",
    "DISTURBANCE_KEYS", "REGION_KEYS", "PATH_KEYS", "MOTION_REQUIRED", "SECTIONS",
    "Shapes", "PATH_SAMPLES", "MOVING_RESOLUTION", "UNION_RESOLUTION", "MAX_MOVING_SAMPLES",
    "sampled_lower_bound", "DRIFT_SAMPLES", "reachable_samples",
    "paper_simulation", "paper_experiment", "mocap_rectangle", "two_zones", "carrier", "convoy",
    "double_gyre_drift", "rotating_current", "double_gyre",
]
