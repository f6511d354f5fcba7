"""dwellplan: certified switching trajectories for path following with intermittent feedback.

One namespace for the public API of the three packages (:mod:`planner` plans and certifies,
:mod:`sim` flies the closed loop, :mod:`dwellplan` compares and reports). The names load on
first use, so ``import dwellplan`` (and ``optimize --version``) stays fast.

- planning: :func:`plan` -> :class:`Plan` (with its :class:`Certificate`), options
  :class:`NlpOptions`; the design names :data:`DESIGNS` (``"nlp"``, ``"smootherstep"``), the
  NLP's families :data:`TRANSITIONS`, the bound methods :data:`METHODS`;
- scenarios: :func:`load_scenario` (a built-in name of :data:`BUILTIN_SCENARIOS` or a TOML
  file) -> :class:`Scenario`, compiled by :func:`as_problem`; regions :class:`Disk`,
  :class:`Ellipse`, :class:`Rectangle`, :class:`Polygon`, :class:`Union`; paths
  :class:`CirclePath`, :class:`Lemniscate`, :class:`WaypointRoute`;
- closed loop: :func:`simulate` -> :class:`SimLog`, :func:`montecarlo` ->
  :class:`MonteCarloResult`, :func:`average_figures` -> :class:`RunFigures`;
- comparison: :func:`compare` -> :class:`Comparison` (what ``optimize`` runs).

Examples
--------
>>> import dwellplan
>>> dwellplan.__version__ == __import__("importlib.metadata").metadata.version("dwellplan")
True
>>> dwellplan.DESIGNS, sorted(dwellplan.METHODS)
(('nlp', 'smootherstep'), ['paper', 'single-integrator', 'tight'])
>>> list(dwellplan.BUILTIN_SCENARIOS)  # doctest: +NORMALIZE_WHITESPACE
['paper-simulation', 'paper-experiment', 'mocap-rectangle', 'two-zones',
 'rotating-current', 'double-gyre', 'carrier', 'convoy']
>>> p = dwellplan.plan("paper-simulation", design="nlp", cycles=2, vmax=5.5, amax=38.0)
>>> p.certificate.passed
True
>>> logs = dwellplan.simulate("paper-simulation", dwellplan.SmootherstepPolicy, seeds=[0],
...                           duration=2.0)
>>> dwellplan.average_figures(logs, "paper-simulation").violations
0
"""

from __future__ import annotations

import importlib
from importlib import metadata

try:
    __version__ = metadata.version("dwellplan")
except metadata.PackageNotFoundError:  # pragma: no cover - run from a source tree
    __version__ = "0+unknown"

_EXPORTS = {
    "planner": ("plan", "Plan", "DESIGNS", "NlpOptions", "TRANSITIONS", "METHODS",
                "Certificate", "Condition", "certify", "PlanningError", "PlanningWarning",
                "load_scenario", "Scenario", "ScenarioError", "BUILTIN_SCENARIOS",
                "scenario_from_dict", "scenario_to_toml", "as_problem", "Problem",
                "Disk", "Ellipse", "Rectangle", "Polygon", "Union",
                "CirclePath", "Lemniscate", "WaypointRoute",
                "NlpPolicy", "SmootherstepPolicy", "online_policy"),
    "sim": ("simulate", "SimLog", "SimulationError", "montecarlo", "MonteCarloResult",
            "average_figures", "figures", "RunFigures"),
    "dwellplan.report": ("compare", "Comparison"),
}
_HOME = {name: module for module, names in _EXPORTS.items() for name in names}

__all__ = ["__version__", *_HOME]


def __getattr__(name: str):
    """Load a public name from its package on first use (PEP 562)."""
    if name not in _HOME:
        raise AttributeError(f"module 'dwellplan' has no attribute {name!r}")
    value = getattr(importlib.import_module(_HOME[name]), name)
    globals()[name] = value
    return value


def __dir__():
    return sorted(set(globals()) | set(_HOME))
