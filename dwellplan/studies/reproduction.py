"""The paper's Sections VII and VIII reproduced: dwell times, the reproduction table, the minimum
dwell, chatter and the experiment."""

from __future__ import annotations

import math
from collections import Counter
from dataclasses import dataclass

import numpy as np

from planner.problem import as_problem
from planner.records import ItemAccess
from sim.metrics import (average_figures, cycle_crossings,
                         violations)

from .tables import MISSING

__all__ = [
    "DwellTimes", "dwell_times", "stable_end_z", "reproduction_rows", "MinDwellGap",
    "min_dwell_gap", "ChatterSummary", "chatter_summary", "appendix_cap", "experiment_rows",
]


@dataclass(frozen=True)
class DwellTimes(ItemAccess):
    """Dwell times per cycle (s): ``max``, the excursions; ``min``, the stable phases."""

    max: list
    min: list


def dwell_times(log) -> DwellTimes:
    """Scheduled dwell times of the phases completed within a run: excursion durations (the
    max dwells) and stable durations (the min dwells, the first one included), in order (s).

    Examples
    --------
    >>> from planner import SmootherstepPolicy
    >>> from sim import simulate
    >>> log, = simulate("paper-simulation", SmootherstepPolicy, duration=5.0)
    >>> dw = dwell_times(log)
    >>> len(dw.max), len(dw.min), round(dw.max[0], 1)
    (1, 2, 2.2)
    """
    T = log.t[-1] + 1e-9
    sched = log.policy.schedule
    done = [r for r in sched if r.t0 + r.duration <= T]
    return DwellTimes([r.duration for r in done if r.kind == "excursion"],
                      [r.duration for r in done if r.kind == "stable"])


def stable_end_z(log) -> np.ndarray:
    """``||z||`` at the scheduled end of each stable phase completed within the run.

    Examples
    --------
    >>> from planner import SmootherstepPolicy
    >>> from sim import simulate
    >>> log, = simulate("paper-simulation", SmootherstepPolicy, duration=5.0)
    >>> bool(stable_end_z(log).max() <= 0.02)   # the paper's sqrt(2 V_T)
    True
    """
    dt = log.t[1] - log.t[0]
    ends = [r.t0 + r.duration for r in log.policy.schedule
            if r.kind == "stable" and r.t0 + r.duration < log.t[-1]]
    return np.array([log.z[round(te / dt)] for te in ends])


def _agree(ours: float, paper, rel: float) -> bool | None:
    if paper is None:
        return None
    return bool(abs(ours - paper) <= rel * abs(paper))


def reproduction_rows(logs, problem, paper: dict | None = None, *,
                      rel: float = 0.05) -> list[dict]:
    """The Section VII figures of closed-loop runs next to the paper's.

    Parameters
    ----------
    logs : list of SimLog
        Runs of the smootherstep design on ``paper-simulation``.
    problem : Problem
    paper : dict, optional
        Content of ``paper_results.json`` (``None``: the paper column says it is missing).
    rel : float
        Relative tolerance under which a value figure agrees.

    Returns
    -------
    list of dict
        ``figure``, ``paper``, ``dwellplan``, ``agrees`` (``None`` where the paper gives no
        number).

    Examples
    --------
    >>> import planner
    >>> from planner import SmootherstepPolicy
    >>> from sim import simulate
    >>> sc = planner.as_problem("paper-simulation")
    >>> logs = simulate(sc, SmootherstepPolicy, duration=8.0)
    >>> row = reproduction_rows(logs, sc, {"simulation": {"avg_max_dwell_s": 2.16}})[0]
    >>> row["figure"], row["paper"], row["agrees"]
    ('average max dwell (s)', 2.16, True)
    >>> reproduction_rows(logs, sc, None)[0]["paper"]
    'paper_results.json not found'
    """
    sim = (paper or {}).get("simulation")

    def get(key):
        return sim.get(key) if sim else None

    pb = as_problem(problem)
    f = average_figures(logs, pb)
    miss = None if sim else MISSING
    p2 = float(np.mean([r.weights[1] for lg in logs for r in lg.policy.schedule
                        if r.kind == "excursion"]))
    mx, mn = f.avg_max_dwell_s, f.avg_min_dwell_s
    cycle_share = p2 * mx / (mx + mn)
    z_end = max(float(stable_end_z(lg).max()) for lg in logs)
    viol = sum(violations(lg, pb).total for lg in logs)
    rows = []

    def value(name, key, ours):
        pv = get(key)
        rows.append({"figure": name, "paper": pv if sim else miss, "dwellplan": ours,
                     "agrees": _agree(ours, pv, rel)})

    def below(name, key, ours, inclusive):
        pv = get(key)
        ok = None if pv is None else bool(ours <= pv if inclusive else ours < pv)
        label = None if pv is None else f"{'at most' if inclusive else 'below'} {pv:g}"
        rows.append({"figure": name, "paper": label if sim else miss, "dwellplan": ours,
                     "agrees": ok})

    value("average max dwell (s)", "avg_max_dwell_s", mx)
    value("average min dwell (s)", "avg_min_dwell_s", mn)
    value("out/in ratio (max dwell / min dwell)", "out_in_ratio", f.out_in_ratio)
    value("on-path share of the max dwell (p2)", "on_path_share_of_max_dwell", p2)
    value("on-path share of a cycle, p2 max/(max+min)", "on_path_share_of_cycle", cycle_share)
    below("max ||z|| after the first exit (m)", "max_z_norm_below", f.max_z_norm, False)
    below("max ||z|| at the end of a stable phase (m)",
          "z_norm_at_end_of_stable_phase_at_most", z_end, True)
    rows.append({"figure": "true crossings per cycle", "paper": "not reported (2 intended)",
                 "dwellplan": f.crossings_per_cycle, "agrees": None})
    rows.append({"figure": "violations (V > V_M, early exit, late entry)",
                 "paper": "none" if sim else miss, "dwellplan": int(viol),
                 "agrees": (viol == 0) if sim else None})
    return rows


@dataclass(frozen=True)
class MinDwellGap(ItemAccess):
    """Why the min dwell differs from the paper's (:func:`min_dwell_gap`).

    Attributes
    ----------
    disturbance_mean : float
        Mean of the disturbance per component (m/s).
    lam_s : float
        The decay rate of eq. (21).
    V_entry : float
        Geometric mean of ``V(t_a)`` over the re-entries.
    e2_entry : float
        Mean ``||e2||`` there (m).
    min_dwell_eq21 : float
        Eq. (21) from ``V_entry`` (s).
    min_dwell_reentries : float
        Mean scheduled min dwell of the re-entries (s).
    min_dwell_first : float
        Mean first stable phase (s).
    V_needed : float
        The ``V(t_a)`` that gives ``paper_min_dwell``.
    paper_min_dwell : float
    """

    disturbance_mean: float
    lam_s: float
    V_entry: float
    e2_entry: float
    min_dwell_eq21: float
    min_dwell_reentries: float
    min_dwell_first: float
    V_needed: float
    paper_min_dwell: float


def min_dwell_gap(logs, problem, paper_min_dwell: float = 0.26) -> MinDwellGap:
    """Why the min dwell differs from the paper's: ``V`` at the scheduled re-entries.

    Eq. (21) gives ``dt_a = ln(V(t_a)/V_T)/lam_s``, linear in ``ln V(t_a)``: the geometric mean
    of the measured ``V(t_a)`` gives the mean min dwell of the re-entries. The first stable
    phase (from the initial errors) is left out.

    Examples
    --------
    >>> import planner
    >>> from planner import SmootherstepPolicy
    >>> from sim import simulate
    >>> sc = planner.as_problem("paper-simulation")
    >>> g = min_dwell_gap(simulate(sc, SmootherstepPolicy, duration=8.0), sc)
    >>> g.disturbance_mean, bool(g.V_entry > g.V_needed)
    (0.03, True)
    """
    pb = as_problem(problem)
    bm = pb.bound_model("paper")
    recs = [r for lg in logs for r in lg.policy.schedule if r.kind == "stable" and r.t0 > 0
            and r.t0 + r.duration <= lg.t[-1] + 1e-9]
    first = [r.duration for lg in logs for r in lg.policy.schedule
             if r.kind == "stable" and r.t0 == 0]
    V = np.array([0.5 * (r.e1 ** 2 + r.e2 ** 2) for r in recs])
    Vg = float(np.exp(np.mean(np.log(V))))
    d = pb.scenario.disturbance
    return MinDwellGap(0.5 * (d.low + d.high), bm.lam_s, Vg, float(np.mean([r.e2 for r in recs])),
                       float(bm.min_dwell(0.0, math.sqrt(2 * Vg))),
                       float(np.mean([r.duration for r in recs])),
                       float(np.mean(first)) if first else math.nan,
                       pb.V_T * math.exp(bm.lam_s * paper_min_dwell), paper_min_dwell)


@dataclass(frozen=True)
class ChatterSummary(ItemAccess):
    """True-state crossings per completed cycle (:func:`chatter_summary`): their ``mean``, the
    ``counts`` (crossings per cycle -> number of cycles) and the depth the stable phases end at
    (``exit_depth``, m)."""

    mean: float
    counts: dict
    exit_depth: float


def chatter_summary(logs, problem) -> ChatterSummary:
    """True-state boundary crossings per completed cycle, and where stable phases end.

    Examples
    --------
    >>> import planner
    >>> from planner import SmootherstepPolicy
    >>> from sim import simulate
    >>> sc = planner.as_problem("paper-simulation")
    >>> ch = chatter_summary(simulate(sc, SmootherstepPolicy, duration=8.0), sc)
    >>> ch.exit_depth, bool(ch.mean >= 2)
    (0.0, True)
    """
    per = [c for lg in logs for c in cycle_crossings(lg)]
    return ChatterSummary(float(np.mean(per)) if per else math.nan,
                          dict(sorted(Counter(per).items())), as_problem(problem).design.exit_depth)


def appendix_cap(problem) -> float:
    """Largest max dwell the Appendix bound allows: ``sqrt(2 V_M)/dbar`` (from zero error).

    Examples
    --------
    >>> round(appendix_cap("paper-experiment"), 2)
    18.18
    """
    return float(as_problem(problem).bound_model("single-integrator").max_dwell(0.0, 0.0))


def experiment_rows(log, paper: dict | None = None) -> list[dict]:
    """Per-cycle dwell times of one run next to the paper's Table (Section VIII).

    Returns
    -------
    list of dict
        ``cycle``, ``paper max``, ``dwellplan max``, ``paper min``, ``dwellplan min`` (s),
        then a row of averages.

    Examples
    --------
    >>> from planner import SmootherstepPolicy
    >>> from sim import simulate
    >>> log, = simulate("paper-experiment", SmootherstepPolicy, duration=40.0, dt=5e-3)
    >>> rows = experiment_rows(log, {"experiment": {"max_dwell_s": [19.12],
    ...                                             "avg_max_dwell_s": 19.12}})
    >>> rows[0]["paper max"], rows[-1]["cycle"], bool(rows[-1]["dwellplan max"] < 18.2)
    (19.12, 'average', True)
    """
    def at(seq, k):
        return seq[k] if k < len(seq) else None

    def mean(seq):
        return float(np.mean(seq)) if len(seq) else None

    ours = dwell_times(log)
    exp = (paper or {}).get("experiment") or {}
    pmax, pmin = exp.get("max_dwell_s", []), exp.get("min_dwell_s", [])
    n = max(len(ours.max), len(ours.min), len(pmax), len(pmin))
    rows = [{"cycle": k + 1, "paper max": at(pmax, k), "dwellplan max": at(ours.max, k),
             "paper min": at(pmin, k), "dwellplan min": at(ours.min, k)} for k in range(n)]
    rows.append({"cycle": "average",
                 "paper max": exp.get("avg_max_dwell_s", MISSING if paper is None else None),
                 "dwellplan max": mean(ours.max),
                 "paper min": exp.get("avg_min_dwell_s"), "dwellplan min": mean(ours.min)})
    return rows
