"""dwellplan's closed loop: follows the planner's references with intermittent feedback.

``__all__`` names what a user needs: one batch of runs (:func:`simulate`), a streamed Monte
Carlo (:func:`montecarlo`), the figures of a run (:func:`figures`, :func:`average_figures`),
runs described by data (:class:`Design`, :func:`jobs_for`) and the cluster (:func:`connect`,
:func:`summarize`).

Examples
--------
>>> import sim
>>> from planner import SmootherstepPolicy
>>> logs = sim.simulate("paper-simulation", SmootherstepPolicy, seeds=[0], duration=2.0)
>>> f = sim.average_figures(logs, "paper-simulation")
>>> 0.0 <= f.on_path_share <= 1.0
True
"""

from .closed_loop import Disturbance, SimLog, SimulationError, simulate
from .distributed import ClusterError, FigureStats, connect, summarize
from .jobs import Design, jobs_for
from .metrics import RunFigures, Violations, average, average_figures, figures
from .montecarlo import MonteCarloResult, montecarlo

__all__ = ["simulate", "SimLog", "Disturbance", "SimulationError", "montecarlo",
           "MonteCarloResult", "figures", "average", "average_figures", "RunFigures",
           "Violations", "Design", "jobs_for", "connect", "summarize", "FigureStats",
           "ClusterError"]
