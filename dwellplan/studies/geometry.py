"""Both designs on the geometries: the NLP and paper design rows per scenario, and the smoothing
window's peaks."""

from __future__ import annotations

import math

import numpy as np

from planner.plan import online_policy, plan
from planner.policy import PlanningError
from planner.problem import as_problem
from sim.metrics import (figures)
from sim.montecarlo import montecarlo



__all__ = [
    "nlp_geometry_rows", "geometry_rows", "smoothing_peaks",
]


def nlp_geometry_rows(names, *, seeds=(0,), duration: float | None = None,
                      disturbance: str | None = None, options=None) -> list[dict]:
    """Both designs online on each scenario, the NLP with the geometry's family
    (:attr:`~planner.problem.Problem.default_transitions`, what ``optimize`` runs: the
    ``"optimal"`` one off the disk and circle) and ``on_failure="fallback"`` unless
    ``options``, at the smootherstep design's own peaks (:func:`dwellplan.report.compare`).

    Returns
    -------
    list of dict
        One row per scenario: ``scenario``, the NLP's ``family``, both designs' ``on-path
        share``, ``tracked share`` (the vehicle within ``design.tolerance`` of the path) and
        ``violations``, the NLP's ``fallbacks`` (switches flown by the safety net),
        ``certified`` (every plan it flew passed the certificate) and ``solve ms`` (median),
        and ``infeasible``: the one-line reason when no certified plan exists (the typed
        :class:`~planner.policy.PlanningError`), else ``""``.

    Examples
    --------
    A 1 s mission: the NLP's limits are the paper design's peaks over it, too low for an
    excursion, and the typed reason names the binding limit and the change that would do:

    >>> row, = nlp_geometry_rows(["two-zones"], duration=1.0)
    >>> row["family"], "the speed limit binds, short by" in row["infeasible"]
    ('optimal', True)
    """
    from planner.nlp import NlpOptions

    from ..report import compare

    rows = []
    for name in names:
        pb = as_problem(name)
        opts = options or NlpOptions(transitions=pb.default_transitions, on_failure="fallback")
        row = {"scenario": name, "family": opts.transitions}
        try:
            cmp = compare(pb, seeds=list(seeds), duration=duration, disturbance=disturbance,
                          offline=False, options=opts)
        except PlanningError as exc:
            if exc.kind != "infeasible":
                raise
            ss = montecarlo(pb, online_policy("smootherstep"), list(seeds),
                            duration=duration, disturbance=disturbance, progress=False)
            rows.append(_nlp_row(row, ss.average(), None, exc))
            continue
        failed = cmp.failures.get("nlp closed loop")
        if failed is not None and failed.kind != "infeasible":
            raise failed
        fn = None if failed is not None else cmp.figures["nlp"]
        row = _nlp_row(row, cmp.figures["smootherstep"], fn, failed)
        if fn is not None:
            row["certified"] = all(c.passed for log in cmp.logs["nlp"]
                                   for c in log.policy.certificates)
        rows.append(row)
    return rows


def _nlp_row(row, fs, fn, infeasible) -> dict:
    """A row of :func:`nlp_geometry_rows` from both designs' figures (``fn`` ``None``: the
    NLP found the scenario infeasible, ``infeasible`` its error)."""
    nan = math.nan
    return {**row, "smootherstep on-path share": fs.on_path_share,
            "smootherstep tracked share": fs.tracked_share,
            "smootherstep violations": fs.violations,
            "nlp on-path share": fn.on_path_share if fn else nan,
            "nlp tracked share": fn.tracked_share if fn else nan,
            "nlp violations": fn.violations if fn else nan,
            "fallbacks": fn.fallbacks if fn else nan, "certified": False,
            "solve ms": fn.solve_ms_median if fn else nan,
            "infeasible": str(infeasible).split(" [")[0] if infeasible is not None else ""}


def geometry_rows(names, *, seeds=range(3), duration: float | None = None) -> list[dict]:
    """The paper's design on each scenario: its geometry, closed-loop figures (averaged over
    ``seeds``) and its steady offline plan's certificate.

    Returns
    -------
    list of dict
        One row per scenario: ``scenario``, ``F`` (its regions), ``path``, ``clearance (m)``,
        the closed-loop ``on-path share``, ``tracked share``, ``max dwell (s)``,
        ``min dwell (s)``, ``crossings/cycle``, ``violations``, ``peak speed`` and
        ``peak accel`` of the reference, and whether the steady plan is ``certified``.

    Examples
    --------
    >>> rows = geometry_rows(["two-zones"], seeds=[0], duration=1.0)
    >>> rows[0]["F"], rows[0]["path"]
    ('disk + ellipse', 'lemniscate')
    """
    from planner.smootherstep import SmootherstepPolicy

    rows = []
    for name in names:
        pb = as_problem(name)
        sc = pb.scenario
        res = montecarlo(pb, SmootherstepPolicy, list(seeds), duration=duration, progress=False)
        f = res.average()
        try:
            steady = plan(pb, "smootherstep", start="exit", cycles=3)
            certified = steady.certificate.passed
        except PlanningError:
            certified = False
        rows.append({"scenario": name, "F": " + ".join(r.kind for r in sc.regions),
                     "path": sc.path.kind, "clearance (m)": pb.path_clearance,
                     "on-path share": f.on_path_share, "tracked share": f.tracked_share,
                     "max dwell (s)": f.avg_max_dwell_s, "min dwell (s)": f.avg_min_dwell_s,
                     "crossings/cycle": f.crossings_per_cycle, "violations": f.violations,
                     "peak speed": f.peak_speed, "peak accel": f.peak_accel,
                     "certified": certified})
    return rows


def smoothing_peaks(name: str, windows=(0.0, 0.25, 0.5, 1.0), *, duration: float = 20.0,
                    seed: int = 0, step: float = 1e-4) -> list[dict]:
    """The paper's reference against the anchors' smoothing window (``design.anchor_smoothing``):
    its peak speed and acceleration, and the largest jump of its velocity between samples
    ``step`` apart, closed loop, one run.

    A window of 0 follows the exact closest point, whose velocity jumps where the boundary's
    curvature does: the acceleration within each blend stays finite, but the velocity jumps,
    so the true acceleration is unbounded there (``jump / step`` grows as the step shrinks).
    Smoothed, the velocity is continuous.

    Examples
    --------
    >>> rows = smoothing_peaks("mocap-rectangle", (0.0, 0.5), duration=3.0)
    >>> rows[0]["velocity jump (m/s)"] > 100 * rows[1]["velocity jump (m/s)"]
    True
    """
    from planner.smootherstep import SmootherstepPolicy
    from sim.closed_loop import simulate

    base = as_problem(name).scenario
    out = []
    for w in windows:
        sc = base.replace(design__anchor_smoothing=float(w))
        log, = simulate(sc, SmootherstepPolicy, seeds=[seed], duration=duration)
        f = figures(log, sc)
        t = np.arange(0.0, duration, step)
        _, xd, _, _ = log.policy.reference.sample(t)
        jump = np.linalg.norm(np.diff(xd[:, list(sc.system.position)], axis=0), axis=1)
        out.append({"window (s)": float(w), "peak speed (m/s)": f.peak_speed,
                    "peak accel (m/s^2)": f.peak_accel,
                    "velocity jump (m/s)": float(jump.max()),
                    "jump / step (m/s^2)": float(jump.max() / step),
                    "on-path share": f.on_path_share, "violations": f.violations})
    return out
