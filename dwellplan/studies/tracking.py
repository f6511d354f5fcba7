"""The tracking front: the tracked share against the tolerance, for each design and objective."""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from planner.plan import online_policy
from planner.problem import as_problem
from sim.metrics import (average, figures)

from ..report import like_for_like_limits


__all__ = [
    "FrontPoint", "TrackingFront", "FRONT_DESIGNS", "tracking_front",
]


@dataclass(frozen=True)
class FrontPoint:
    """One design at one tolerance, averaged over the seeds of :func:`tracking_front`.

    Attributes
    ----------
    design : {"smootherstep", "nlp"}
    objective : {"on-path", "tracked"}
        The NLP's objective (``"on-path"`` for the smootherstep design, which has none).
    disturbance : str
    tolerance : float
        Distance to the path that counts as tracking it (m).
    tracked_share, certified_tracked_share, on_path_share : float
        The closed-loop figures of :class:`sim.metrics.RunFigures` at this tolerance.
    violations : int
        Total over the runs.
    """

    design: str
    objective: str
    disturbance: str
    tolerance: float
    tracked_share: float
    certified_tracked_share: float
    on_path_share: float
    violations: int
    error_model: str | None = None


@dataclass
class TrackingFront:
    """Tracked shares against the tolerance: what :func:`tracking_front` measured.

    Attributes
    ----------
    problem : Problem
    limits : Limits
        The NLP's speed and acceleration limits (the smootherstep design's peaks, as in
        :func:`dwellplan.report.compare`).
    tolerances : tuple of float
    points : list of FrontPoint
    """

    problem: object
    limits: object
    tolerances: tuple
    points: list = field(default_factory=list)

    def curve(self, design: str, objective: str, disturbance: str,
              figure: str = "tracked_share", error_model: str = "worst-case"
              ) -> tuple[np.ndarray, np.ndarray]:
        """``(tolerances, values)`` of one figure for one design, objective and disturbance
        (the tracked objective's: with ``error_model``)."""
        pts = sorted((p for p in self.points if (p.design, p.objective, p.disturbance)
                      == (design, objective, disturbance)
                      and (objective != "tracked" or p.error_model == error_model)),
                     key=lambda p: p.tolerance)
        return (np.array([p.tolerance for p in pts]),
                np.array([getattr(p, figure) for p in pts], float))

    def rows(self) -> list[dict]:
        """One row per point, for :func:`markdown_table`."""
        return [{"design": p.design, "objective": p.objective
                 + (f", {p.error_model}" if p.error_model else ""),
                 "disturbance": p.disturbance, "tolerance (m)": p.tolerance,
                 "tracked share": p.tracked_share,
                 "certified tracked share": p.certified_tracked_share,
                 "on-path share": p.on_path_share, "violations": p.violations}
                for p in self.points]


FRONT_DESIGNS = (("smootherstep", "on-path"), ("nlp", "on-path"), ("nlp", "tracked", "worst-case"),
                 ("nlp", "tracked", "learned"))
"""The front's designs: ``(design, objective)``, and the tracked objective's error model
(``(design, "tracked")`` alone: the worst case)."""


def tracking_front(problem, tolerances=(0.02, 0.05, 0.1, 0.2, 0.3, 0.5), *,
                   designs=FRONT_DESIGNS, disturbances=("uniform", "adversarial"),
                   seeds=range(2), duration: float | None = None,
                   limits=None) -> TrackingFront:
    """The closed-loop and the certified tracked share against the tolerance.

    The smootherstep design and the on-path NLP do not depend on the tolerance: one set of
    closed-loop runs per disturbance gives their figures at every tolerance. The tracked
    objective does (it maximises the certified tracked time at the tolerance): it is planned
    and run once per tolerance.

    Parameters
    ----------
    problem : Problem
    tolerances : sequence of float
        Distances to the path (m).
    designs : sequence of (design, objective) or (design, "tracked", error model)
        Default: the smootherstep design, the NLP with each objective and the tracked one with
        each error model (:data:`FRONT_DESIGNS`).
    disturbances : sequence of str
    seeds : sequence of int
    duration : float, optional
    limits : Limits, optional
        For the NLP; default the smootherstep design's peaks under the first disturbance.

    Examples
    --------
    >>> front = tracking_front("paper-simulation", (0.1, 0.3), designs=[("smootherstep",
    ...                        "on-path")], disturbances=["uniform"], seeds=[0], duration=6.0)
    >>> tol, share = front.curve("smootherstep", "on-path", "uniform")
    >>> tol.tolist(), bool(share[0] < share[1])
    ([0.1, 0.3], True)
    """
    from planner.smootherstep import SmootherstepPolicy
    from sim.closed_loop import simulate

    pb = as_problem(problem)
    tolerances, seeds = tuple(float(t) for t in tolerances), list(seeds)
    front = TrackingFront(pb, limits, tolerances)

    def add(design, objective, kind, logs, tols, problem_at, model=None):
        for tol in tols:
            fs = [figures(log, problem_at(tol), tol=tol) for log in logs]
            f = average(fs)
            front.points.append(FrontPoint(design, objective, kind, tol, f.tracked_share,
                                           f.certified_tracked_share, f.on_path_share,
                                           int(sum(x.violations for x in fs)), model))

    for kind in disturbances:
        base = simulate(pb, SmootherstepPolicy, seeds=seeds, disturbance=kind,
                        duration=duration)
        if front.limits is None:
            front.limits = like_for_like_limits(pb, disturbances[0], duration)
        nlp = online_policy("nlp", vmax=front.limits.speed, amax=front.limits.accel)
        for design, objective, *model in designs:
            model = (model[0] if model else "worst-case") if objective == "tracked" else None
            if design == "smootherstep":
                add(design, objective, kind, base, tolerances, lambda tol: pb)
            elif objective == "on-path":
                logs = simulate(pb, nlp, seeds=seeds, disturbance=kind, duration=duration)
                add(design, objective, kind, logs, tolerances, lambda tol: pb)
            else:
                for tol in tolerances:
                    at = as_problem(pb.scenario.replace(design__objective="tracked",
                                                        design__tolerance=tol,
                                                        design__error_model=model))
                    logs = simulate(at, nlp, seeds=seeds, disturbance=kind, duration=duration)
                    add(design, objective, kind, logs, (tol,), lambda _t, at=at: at, model)
    return front
