"""dwellplan's planner: scenarios, geometry, dwell-time bounds, the two designs and the certificate.

Nothing here imports the simulator (``sim``); the closed loop sits on top of this package.
"""

from .bounds import METHODS, BoundModel
from .certificate import Certificate, certify
from .geometry import CirclePath, Disk
from .policy import PhaseRecord, PlanningError, Policy
from .reference import PATH, Geometry, Reference, Segment, smootherstep
from .scenario import (BUILTIN_SCENARIOS, Scenario, ScenarioError, load_scenario,
                       scenario_from_dict, scenario_to_toml)
from .smootherstep import SmootherstepPolicy
from .nlp import NlpOptions, NlpPolicy
from .plan import DESIGNS, Plan, plan

__all__ = [
    "METHODS", "BoundModel", "Certificate", "certify", "CirclePath", "Disk", "PhaseRecord",
    "PlanningError", "Policy", "PATH", "Geometry", "Reference", "Segment", "smootherstep",
    "BUILTIN_SCENARIOS", "Scenario", "ScenarioError", "load_scenario", "scenario_from_dict",
    "scenario_to_toml", "SmootherstepPolicy", "NlpOptions", "NlpPolicy", "DESIGNS", "Plan",
    "plan",
]
