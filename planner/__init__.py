"""dwellplan's planner: scenarios, geometry, dwell-time bounds, the designs and the certificate.

A scenario is compiled once into a :class:`Problem` (:func:`as_problem`) that every part takes.
Nothing here imports the simulator (``sim``) or the command (``dwellplan``); they sit on top.
"""

from .bounds import GROWTHS, METHODS, BoundModel
from .certificate import Certificate, Condition, certify
from .drift import Drift, DriftError
from .geometry import CirclePath, Disk, Geometry
from . import kinematics
from .policy import PhaseRecord, PlanningError, PlanningWarning, Policy
from .problem import Problem, as_problem, compile_scenario
from .reference import PATH, Reference, Segment
from .scenario import (BUILTIN_SCENARIOS, Scenario, ScenarioError, System, load_scenario,
                       scenario_from_dict, scenario_to_toml)
from .smootherstep import SmootherstepPolicy
from .nlp import NlpOptions, NlpPolicy
from .plan import DESIGNS, Plan, plan

__all__ = [
    "GROWTHS", "METHODS", "BoundModel", "Drift", "DriftError", "System", "Certificate", "Condition", "certify", "CirclePath", "Disk",
    "Geometry", "kinematics", "PhaseRecord", "PlanningError", "PlanningWarning", "Policy",
    "Problem", "as_problem", "compile_scenario", "PATH", "Reference", "Segment",
    "BUILTIN_SCENARIOS", "Scenario", "ScenarioError", "load_scenario", "scenario_from_dict",
    "scenario_to_toml", "SmootherstepPolicy", "NlpOptions", "NlpPolicy", "DESIGNS", "Plan",
    "plan",
]
