"""dwellplan's closed loop: follows the planner's references with intermittent feedback."""

from .closed_loop import Disturbance, SimLog, SimulationError, simulate

__all__ = ["Disturbance", "SimLog", "SimulationError", "simulate"]
