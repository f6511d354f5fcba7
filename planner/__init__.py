"""dwellplan's planner: scenarios, geometry, dwell-time bounds, the designs and the certificate.

A scenario is compiled once into a :class:`Problem` (:func:`as_problem`) that every part takes.
Nothing here imports the simulator (``sim``) or the command (``dwellplan``); they sit on top.
``__all__`` names what a user needs; the modules hold the rest.

Examples
--------
>>> import planner
>>> sc = planner.load_scenario("paper-simulation")
>>> p = planner.plan(sc, design="smootherstep", cycles=1)
>>> p.design, len(planner.DESIGNS)
('smootherstep', 2)
>>> planner.Ellipse((0.0, 0.0), (1.2, 0.8), 0.5).max_depth
0.8
"""

from .bounds import GROWTHS, METHODS, BoundModel
from .certificate import Certificate, Condition, certify
from .drift import Drift, DriftError
from .geometry import Geometry
from .paths import CirclePath, Lemniscate, WaypointRoute
from .policy import PhaseRecord, PlanningError, PlanningWarning, Policy
from .problem import Problem, as_problem, compile_scenario
from .reference import Reference, Segment
from .regions import Disk, Ellipse, Polygon, Rectangle, Union
from .scenario import (BUILTIN_SCENARIOS, Scenario, ScenarioError, System,
                       load_scenario,
                       scenario_from_dict, scenario_to_toml)
from .smootherstep import SmootherstepPolicy
from .nlp import TRANSITIONS, NlpOptions, NlpPolicy
from .plan import DESIGNS, Plan, online_policy, plan

__all__ = [
    # the one-call API and its result
    "plan", "Plan", "DESIGNS", "online_policy",
    # scenarios and the compiled problem
    "load_scenario", "Scenario", "ScenarioError", "BUILTIN_SCENARIOS", "scenario_from_dict",
    "scenario_to_toml", "as_problem", "compile_scenario", "Problem",
    # the system and its drift
    "System", "Drift", "DriftError", "GROWTHS",
    # regions and paths
    "Disk", "Ellipse", "Rectangle", "Polygon", "Union", "CirclePath", "Lemniscate",
    "WaypointRoute", "Geometry",
    # the designs' options and policies
    "NlpOptions", "TRANSITIONS", "NlpPolicy", "SmootherstepPolicy", "Policy", "PhaseRecord",
    "PlanningError", "PlanningWarning",
    # bounds, references and the certificate
    "METHODS", "BoundModel", "Reference", "Segment", "Certificate", "Condition", "certify",
]
