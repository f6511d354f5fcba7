"""Studies behind the notebooks: the paper's tables, speed sweeps, Monte Carlo runs, upper bounds.

Every number a notebook shows is computed here (or in ``planner`` and ``sim``); the notebooks
only call these functions, print their results and draw them with :mod:`planner.plotting`.
"""

from __future__ import annotations

import json
import math
import time
from collections import Counter
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

import planner
from planner.certificate import Cause, certify
from planner.plan import DESIGNS, online_policy, plan
from planner.policy import PlanningError
from planner.problem import as_problem
from planner.records import ItemAccess
from sim.metrics import (average, average_figures, crossings_per_cycle, cycle_crossings,
                         figures, violations, violations_of)
from sim.montecarlo import montecarlo

from .report import like_for_like_limits

__all__ = ["PAPER_RESULTS", "paper_results", "markdown_table", "comparison_rows", "DwellTimes",
           "dwell_times", "stable_end_z", "reproduction_rows", "MinDwellGap", "min_dwell_gap",
           "ChatterSummary", "chatter_summary", "appendix_cap", "experiment_rows",
           "transition_gap", "share_upper_bound", "Sweep", "speed_sweep", "PhaseMargins",
           "switch_margins", "RunRecord", "MonteCarlo", "monte_carlo", "geometry_rows",
           "nlp_geometry_rows",
           "smoothing_peaks", "FrontPoint", "TrackingFront", "tracking_front",
           "online_certificates"]

PAPER_RESULTS = (Path(planner.__file__).resolve().parents[2] / "shared" / "reference"
                 / "paper_results.json")
"""The paper's numbers, beside the repository (``../shared/reference/paper_results.json``)."""

PACKAGED_RESULTS = Path(__file__).resolve().parent / "paper_results.json"
"""A copy of the same file shipped with the package, used when the one beside the repository
is missing (a clone on its own)."""

_MISSING = "paper_results.json not found"


def paper_results(path: Path | str | None = None) -> dict | None:
    """The paper's numbers, or ``None`` when the file is missing.

    Parameters
    ----------
    path : path, optional
        Default :data:`PAPER_RESULTS`, else :data:`PACKAGED_RESULTS`.

    Examples
    --------
    >>> paper_results("/nonexistent/paper_results.json") is None
    True
    """
    if path is None:
        p = PAPER_RESULTS if PAPER_RESULTS.is_file() else PACKAGED_RESULTS
    else:
        p = Path(path)
    if not p.is_file():
        return None
    return json.loads(p.read_text(encoding="utf-8"))


def _fmt(v) -> str:
    if v is None:
        return "-"
    if isinstance(v, bool):
        return "yes" if v else "no"
    if isinstance(v, (int, np.integer)):
        return str(v)
    if isinstance(v, (float, np.floating)):
        if not math.isfinite(v):
            return "-"
        return f"{v:.3g}" if abs(v) < 1e4 else f"{v:.3e}"
    return str(v)


def markdown_table(rows: list[dict], columns: list[str] | None = None) -> str:
    """Rows of dicts as a Markdown table (numbers with 3 significant digits).

    Examples
    --------
    >>> print(markdown_table([{"figure": "max dwell (s)", "paper": 2.16, "ours": 2.1648}]))
    | figure | paper | ours |
    |---|---|---|
    | max dwell (s) | 2.16 | 2.16 |
    """
    columns = columns or list(rows[0])
    lines = ["| " + " | ".join(c.replace("|", "\\|") for c in columns) + " |",
             "|" + "---|" * len(columns)]
    for r in rows:
        lines.append("| " + " | ".join(_fmt(r.get(c)).replace("|", "\\|") for c in columns)
                     + " |")
    return "\n".join(lines)


def comparison_rows(figures_by_design: dict, keys=None) -> list[dict]:
    """Section 8 figures (:class:`~sim.metrics.RunFigures`) as rows, one per figure, one column
    per design.

    Examples
    --------
    >>> from sim.metrics import FIGURES, RunFigures
    >>> a = RunFigures(*range(len(FIGURES)))
    >>> comparison_rows({"a": a, "b": a}, ["max_V"])
    [{'figure': 'max_V', 'a': 9, 'b': 9}]
    """
    names = list(figures_by_design)
    per = {n: figures_by_design[n].as_dict() for n in names}
    keys = keys or list(per[names[0]])
    return [{"figure": k, **{n: per[n].get(k) for n in names}} for k in keys]


# -- Section VII: the reproduction -----------------------------------------------------------------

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
    miss = None if sim else _MISSING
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


# -- Section VIII: the experiment ------------------------------------------------------------------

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
                 "paper max": exp.get("avg_max_dwell_s", _MISSING if paper is None else None),
                 "dwellplan max": mean(ours.max),
                 "paper min": exp.get("avg_min_dwell_s"), "dwellplan min": mean(ours.min)})
    return rows


# -- speed sweep and its upper bound ---------------------------------------------------------------

def transition_gap(problem) -> float:
    """Distance from ``F`` to the path (m): the least distance of each transition.

    Examples
    --------
    >>> transition_gap("paper-simulation")
    1.0
    """
    return as_problem(problem).path_clearance


def share_upper_bound(problem, vmax, *, decay: bool = True):
    """Upper bound on the on-path share of any certified plan under a speed limit.

    Per cycle (an excursion and the stable phase after it), let ``U`` be the time the state
    is not certainly inside ``F``. The tight bound on ``||e2||`` grows over ``U`` at least as
    from zero error, to ``E(U)``; ``Vbar <= V_M`` gives ``U <= T0``, the tight max dwell from
    zero error. Within ``U`` the reference goes from ``F`` to the path and back to a depth of
    at least ``E(U)`` (the cushion condition), so its transitions cover at least
    ``2 gap + E(U)`` (:func:`transition_gap`) and take at least that over ``vmax``. After ``U``,
    the bound must fall to ``sqrt(2 V_T)`` while certainly inside, and a stable phase lasts at
    least ``alpha``: ``T_in(U)``. The share is at most
    ``max_U (U - (2 gap + E(U))/vmax) / (U + T_in(U))``.

    With ``decay=False``, the transit-only bound ``(T0 - 2 gap/vmax) / (T0 + alpha)``: no
    transition is faster than its distance over ``vmax``, nothing else.

    Parameters
    ----------
    problem : Problem
    vmax : float or array
        Speed limit(s) (m/s).
    decay : bool

    Returns
    -------
    float or array

    Examples
    --------
    >>> b = share_upper_bound("paper-simulation", [2.0, 5.5, 1e6])
    >>> bool(b[0] < b[1] < b[2] < 1.0)
    True
    >>> bool(share_upper_bound("paper-simulation", 5.5, decay=False)
    ...      > share_upper_bound("paper-simulation", 5.5))
    True
    """
    pb = as_problem(problem)
    bm = pb.tight
    T0 = float(bm.max_dwell(0.0, 0.0))
    alpha = pb.design.alpha
    gap = pb.path_clearance
    v = np.atleast_1d(np.asarray(vmax, float))[:, None]
    if decay:
        U = np.linspace(T0 * 1e-3, T0, 2000)
        E = np.asarray(bm.grow(0.0, 0.0, U)[1], float)
        T_in = np.maximum(alpha, bm.min_dwell(np.zeros_like(E), E))
        share = (U - (2.0 * gap + E) / v) / (U + T_in)
    else:
        share = (T0 - 2.0 * gap / v) / (T0 + alpha)
    share = np.clip(np.max(share, axis=1), 0.0, 1.0)
    return float(share[0]) if np.ndim(vmax) == 0 else share


@dataclass
class Sweep:
    """Offline plans of the designs over speed limits.

    Attributes
    ----------
    vmax : array
        Speed limits (m/s).
    amax : float
        The acceleration limit of every plan (m/s^2).
    cycles : int
    start : str
        Where the plans start (``"exit"``: steady cycles from ``Vbar = V_T``).
    share : dict
        Design -> on-path share of its plan at each limit (NaN: no certified plan).
    plans : dict
        Design -> list of :class:`~planner.plan.Plan` or ``None``.
    wall_s : dict
        Design -> planning time at each limit (s).
    bound, transit_bound : array
        :func:`share_upper_bound` with and without the decay and cushion terms.
    """

    vmax: np.ndarray
    amax: float
    cycles: int
    start: str = "exit"
    share: dict = field(default_factory=dict)
    plans: dict = field(default_factory=dict)
    wall_s: dict = field(default_factory=dict)
    bound: np.ndarray = None
    transit_bound: np.ndarray = None

    def rows(self) -> list[dict]:
        """One row per speed limit: the shares of the designs and the bounds."""
        out = []
        for k, v in enumerate(self.vmax):
            row = {"vmax (m/s)": float(v)}
            for d in self.share:
                row[f"{d} share"] = float(self.share[d][k])
            row["upper bound"] = float(self.bound[k])
            row["transit-only bound"] = float(self.transit_bound[k])
            out.append(row)
        return out


def speed_sweep(problem, vmaxs, *, amax: float, cycles: int = 3,
                designs=DESIGNS, start: str = "exit", grid: dict | None = None,
                nlp_options: dict | None = None) -> Sweep:
    """Plan each design offline at each speed limit (same acceleration limit).

    The NLP re-solves one cached program (the limits are its parameters) with
    ``planner.plan(..., start=start)``; the smootherstep design is the best certified plan of
    :func:`planner.grid.best_smootherstep` under the limits, which starts from the exit state
    (``start="exit"`` puts the NLP on the same ground). A limit where a design finds no
    certified plan gives a NaN share.

    Parameters
    ----------
    problem : Problem
    vmaxs : sequence of float
    amax : float
    cycles : int
        Excursions per plan, both designs.
    designs : sequence of {"nlp", "smootherstep"}
    start : {"exit", "initial"}
        Start of the NLP's plans.
    grid : dict, optional
        ``p1``, ``p3``, ``cushions`` of :func:`planner.grid.best_smootherstep` (its default
        grid otherwise).
    nlp_options : dict, optional
        Further NLP curves: label -> :class:`~planner.nlp.NlpOptions` (for example
        ``{"nlp free": NlpOptions(transitions="free")}``).

    Examples
    --------
    >>> sw = speed_sweep("paper-simulation", [5.5], amax=40.0, cycles=1, designs=("nlp",))
    >>> bool(0 < sw.share["nlp"][0] < sw.bound[0] < sw.transit_bound[0])
    True
    """
    scenario = as_problem(problem)
    v = np.asarray(list(vmaxs), float)
    sw = Sweep(v, float(amax), int(cycles), start)
    extra = dict(nlp_options or {})
    for d in list(designs) + list(extra):
        shares, plans, wall = [], [], []
        for vk in v:
            tic = time.perf_counter()
            try:
                if d == "nlp" or d in extra:
                    p = plan(scenario, "nlp", cycles=cycles, vmax=float(vk), amax=float(amax),
                             start=start, options=extra.get(d))
                else:
                    from planner.grid import best_smootherstep

                    p = best_smootherstep(scenario, cycles=cycles, vmax=float(vk),
                                          amax=float(amax), **(grid or {}))
            except PlanningError:
                p = None
            wall.append(time.perf_counter() - tic)
            ok = p is not None and p.certificate.passed
            plans.append(p if ok else None)
            shares.append(p.on_path_share if ok else math.nan)
        sw.share[d], sw.plans[d], sw.wall_s[d] = np.array(shares), plans, np.array(wall)
    sw.bound = np.atleast_1d(share_upper_bound(scenario, v))
    sw.transit_bound = np.atleast_1d(share_upper_bound(scenario, v, decay=False))
    return sw


# -- Monte Carlo -----------------------------------------------------------------------------------

@dataclass(frozen=True)
class PhaseMargins:
    """Certificate margins of one phase a run followed, from the errors measured at its start
    (:func:`switch_margins`).

    Attributes
    ----------
    kind : {"excursion", "stable"}
    t0 : float
    passed : bool
    V_M, cushion : float
        Of an excursion: ``V_M - max Vbar``; the depth of the state's reach at its end (m).
        ``nan`` for a stable phase.
    inside : float
        Of a stable phase: the smallest depth of the reach while it must stay inside (m);
        ``nan`` for an excursion.
    reaches_V_T : bool or None
        Of a stable phase: ``Vbar`` falls to ``V_T`` within it while certainly inside.
    """

    kind: str
    t0: float
    passed: bool
    V_M: float = math.nan
    cushion: float = math.nan
    inside: float = math.nan
    reaches_V_T: bool | None = None


def switch_margins(policy, problem, t_end: float, *, dt: float = 2e-3,
                   first: bool = False) -> list[PhaseMargins]:
    """Certificate margins of each phase a run followed, from the errors measured at its switch.

    Each completed phase of the policy's schedule (up to ``t_end``) is checked with
    :func:`planner.certificate.certify` on the reference the run followed, from the
    ``||e1||, ||e2||`` measured when it started (:class:`PhaseMargins`). Negative margins: the
    worst case that ``dbar`` allows breaks the guarantee.

    The first stable phase starts from the scenario's initial errors, where ``V`` may exceed
    ``V_M``; it is left out unless ``first=True``. A stable phase cut by checkpoints
    (``NlpOptions.remeasure``) is checked piece by piece, each from the errors measured at its
    start (``PhaseRecord.checks``); ``reaches_V_T`` is that of its last piece.

    Examples
    --------
    >>> from planner import SmootherstepPolicy
    >>> from sim import simulate
    >>> sc = planner.as_problem("paper-simulation")
    >>> log, = simulate(sc, SmootherstepPolicy, duration=8.0)
    >>> [(m.kind, m.passed) for m in switch_margins(log.policy, sc, log.t[-1])][:2]
    [('excursion', True), ('stable', False)]
    """
    pb = as_problem(problem)
    ref = policy.reference
    T = float(t_end)
    out = []
    for r in policy.schedule:
        t1 = r.t0 + r.duration
        if t1 > T or t1 >= ref.t_end or (r.t0 == 0.0 and not first):
            continue
        if r.kind == "excursion":
            # one grid step into the next stable phase, so that the cushion is checked
            c = certify(ref, pb, r.e1, r.e2, t0=r.t0, t1=min(t1 + dt, ref.t_end), dt=dt,
                        first_stable_relaxed=False)
            vm, cushion = float(c.margins.V_M), float(c.margins.cushion)
            out.append(PhaseMargins("excursion", r.t0, vm >= 0 and cushion >= 0, V_M=vm,
                                    cushion=cushion))
        else:
            # a phase cut by checkpoints: each piece from the errors measured at its start
            starts = [(r.t0, r.e1, r.e2)] + [tuple(c) for c in r.checks]
            ends = [c[0] for c in starts[1:]] + [t1]
            pieces = [_stable_margin(ref, pb, a, b, e1, e2, dt, a == 0.0)
                      for (a, e1, e2), b in zip(starts, ends)]
            inside = min(p[0] for p in pieces)
            reaches, ok = pieces[-1][1], pieces[-1][2] and inside >= 0
            out.append(PhaseMargins("stable", r.t0, bool(ok), inside=float(inside),
                                    reaches_V_T=reaches))
    return out


def _stable_margin(ref, pb, t0, t1, e1, e2, dt, relaxed):
    """``(inside, reaches_V_T, passed)`` of a stable phase (or a piece of one) from the errors
    measured at ``t0``."""
    c = certify(ref, pb, e1, e2, t0=t0, t1=t1, dt=dt, first_stable_relaxed=relaxed)
    reaches = not (c.failed(cause=Cause.V_T_NOT_REACHED) or c.failed(cause=Cause.NEVER_INSIDE))
    inside = c.margins.inside
    if not reaches or not math.isfinite(inside):
        # the whole phase must stay inside: smallest depth of the reach from the first
        # certain instant (or the start) to the end of the phase
        geo = ref.geometry
        x = ref.sample(c.t)[0][:, list(geo.position)]
        depth = -(geo.signed_distance(x, c.t) + c.E1 + c.E2)
        k0 = int(np.argmax(c.certain)) if np.any(c.certain) else 0
        inside = float(depth[k0:].min())
    return float(inside), reaches, c.passed


@dataclass(frozen=True)
class RunRecord:
    """One closed-loop run of :func:`monte_carlo`.

    Attributes
    ----------
    design, disturbance : str
    seed : int
    max_V_over_VM : float
        After the first exit.
    on_path_share : float
    crossings : list of int
        True crossings per completed cycle.
    violations : Violations
    margins : list of PhaseMargins
        Of each phase the run followed (:func:`switch_margins`).
    planner_margins : list of Margins
        The NLP's own certificates of each planned horizon (empty for smootherstep).
    """

    design: str
    disturbance: str
    seed: int
    max_V_over_VM: float
    on_path_share: float
    crossings: list
    violations: object
    margins: list
    planner_margins: list


@dataclass
class MonteCarlo:
    """Closed-loop runs of the designs over seeds and disturbance kinds.

    Attributes
    ----------
    problem : Problem
    limits : Limits
        Speed and acceleration limits given to the NLP.
    designs, disturbances : tuple of str
    runs : list of RunRecord
    """

    problem: object
    limits: object
    designs: tuple
    disturbances: tuple
    runs: list = field(default_factory=list)

    def values(self, key: str, design: str, disturbance: str) -> np.ndarray:
        """Pooled samples of one quantity for a design and a disturbance.

        ``key``: ``max_V_over_VM``, ``on_path_share``, ``crossings``, ``violations`` (total
        per run), a margin name (``V_M``, ``cushion``, ``inside``: one sample per phase) or
        ``planner_`` + a margin name (the NLP's own certificates).
        """
        out = []
        for r in self.runs:
            if r.design != design or r.disturbance != disturbance:
                continue
            if key == "crossings":
                out += r.crossings
            elif key == "violations":
                out.append(r.violations.total)
            elif key in ("max_V_over_VM", "on_path_share"):
                out.append(getattr(r, key))
            else:
                src, name = ((r.planner_margins, key[8:]) if key.startswith("planner_")
                             else (r.margins, key))
                vals = [float(getattr(m, name)) for m in src]
                out += [v for v in vals if math.isfinite(v)]
        return np.array(out, float)

    def rows(self) -> list[dict]:
        """Summary per design and disturbance: shares, ``V / V_M``, crossings, violations by
        kind, the smallest margins and the phases failing the certificate."""
        return [self._row(d, k) for d in self.designs for k in self.disturbances]

    def _row(self, design: str, disturbance: str) -> dict:
        runs = [r for r in self.runs if r.design == design and r.disturbance == disturbance]
        cr = self.values("crossings", design, disturbance)
        peak = self.values("max_V_over_VM", design, disturbance)
        row = {"design": design, "disturbance": disturbance, "runs": len(runs),
               "on-path share": float(np.mean(self.values("on_path_share", design,
                                                          disturbance))),
               "max V/V_M (worst run)": float(np.max(peak)),
               "cycles": int(cr.size),
               "crossings/cycle": float(np.mean(cr)) if cr.size else math.nan}
        for label, kind in (("V > V_M", "V_M"), ("early exits", "early_exit"),
                            ("late entries", "late_entry")):
            row[label] = int(sum(getattr(r.violations, kind) for r in runs))
        for label, name in (("min V_M margin", "V_M"), ("min cushion margin (m)", "cushion"),
                            ("min inside margin (m)", "inside")):
            v = self.values(name, design, disturbance)
            row[label] = float(np.min(v)) if v.size else None
        for label, kind in (("excursions failing", "excursion"),
                            ("stable phases failing", "stable")):
            row[label] = int(sum(not m.passed for r in runs for m in r.margins if m.kind == kind))
        return row


def monte_carlo(problem, designs=DESIGNS, *, seeds=range(6),
                disturbances=("uniform", "adversarial"), duration: float = 15.0,
                dt: float | None = None, limits=None) -> MonteCarlo:
    """Run the online designs in closed loop for every seed and disturbance kind.

    The runs go through :func:`sim.montecarlo.montecarlo` (the one Monte Carlo); the margins
    of each phase come from the policies it keeps.

    Parameters
    ----------
    problem : Problem
    designs : sequence of {"smootherstep", "nlp"}
    seeds : sequence of int
    disturbances : sequence of str
        Disturbance kinds of :class:`sim.Disturbance` (``"uniform"``: the scenario's random
        drift; ``"adversarial"``: ``dbar`` along ``e2``, the worst case of the bounds).
    duration, dt : float, optional
    limits : Limits, optional
        Speed and acceleration limits for the NLP; default
        :func:`dwellplan.report.like_for_like_limits` under the first disturbance (the
        smootherstep design's peaks on the fixed seeds 0 to 19).

    Examples
    --------
    >>> mc = monte_carlo("paper-simulation", ["smootherstep"], seeds=[0],
    ...                  disturbances=["uniform"], duration=3.0)
    >>> mc.rows()[0]["early exits"], mc.rows()[0]["runs"]
    (0, 1)
    """
    pb = as_problem(problem)
    designs, disturbances, seeds = tuple(designs), tuple(disturbances), list(seeds)
    mc = MonteCarlo(pb, limits, designs, disturbances)
    order = [d for d in ("smootherstep", "nlp") if d in designs]
    for name in order:
        for kind in disturbances:
            if name == "nlp":
                if mc.limits is None:
                    mc.limits = like_for_like_limits(pb, disturbances[0], duration)
                factory = online_policy("nlp", vmax=mc.limits.speed, amax=mc.limits.accel)
            else:
                factory = online_policy(name)
            res = montecarlo(pb, factory, seeds, kind, duration=duration, dt=dt,
                             progress=False, keep_policies=True)
            T = (res.steps - 1) * res.dt
            for seed, f, pol, ta in zip(res.seeds, res.figures, res.policies, res.tallies):
                mc.runs.append(RunRecord(
                    name, kind, seed, f.max_V / pb.V_M, f.on_path_share,
                    crossings_per_cycle(pol.schedule, ta.crossing_times, T),
                    violations_of(ta, pb),
                    switch_margins(pol, pb, T),
                    [c.margins for c in getattr(pol, "certificates", [])]))
    return mc


# -- geometries ------------------------------------------------------------------------------------

def nlp_geometry_rows(names, *, seeds=(0,), duration: float | None = None,
                      disturbance: str | None = None, options=None) -> list[dict]:
    """Both designs online on each scenario, the NLP with its ``"optimal"`` transitions (any
    geometry), at the smootherstep design's own peaks (:func:`dwellplan.report.compare`).

    Returns
    -------
    list of dict
        One row per scenario: ``scenario``, both designs' ``on-path share``, ``tracked
        share`` (the vehicle within ``design.tolerance`` of the path) and ``violations``,
        the NLP's ``certified`` (every plan it flew passed the certificate) and ``solve ms``
        (median), and ``infeasible``: the one-line reason when no certified
        plan exists (the typed :class:`~planner.policy.PlanningError`), else ``""``.

    Examples
    --------
    >>> row, = nlp_geometry_rows(["two-zones"], duration=1.0)
    >>> row["infeasible"].startswith("the state cannot be certified inside F")
    True
    """
    from planner.nlp import NlpOptions

    from .report import compare

    options = options or NlpOptions(transitions="optimal")
    rows = []
    for name in names:
        row = {"scenario": name}
        try:
            cmp = compare(name, seeds=list(seeds), duration=duration, disturbance=disturbance,
                          offline=False, options=options)
        except PlanningError as exc:
            if exc.kind != "infeasible":
                raise
            ss = montecarlo(name, online_policy("smootherstep"), list(seeds),
                            duration=duration, disturbance=disturbance, progress=False)
            f = ss.average()
            rows.append({**row, "smootherstep on-path share": f.on_path_share,
                         "smootherstep tracked share": f.tracked_share,
                         "smootherstep violations": f.violations,
                         "nlp on-path share": math.nan, "nlp tracked share": math.nan,
                         "nlp violations": math.nan,
                         "certified": False, "solve ms": math.nan,
                         "infeasible": str(exc).split(" [")[0]})
            continue
        fs, fn = cmp.figures["smootherstep"], cmp.figures["nlp"]
        certified = all(c.passed for log in cmp.logs["nlp"] for c in log.policy.certificates)
        rows.append({**row, "smootherstep on-path share": fs.on_path_share,
                     "smootherstep tracked share": fs.tracked_share,
                     "smootherstep violations": fs.violations,
                     "nlp on-path share": fn.on_path_share,
                     "nlp tracked share": fn.tracked_share, "nlp violations": fn.violations,
                     "certified": certified, "solve ms": fn.solve_ms_median,
                     "infeasible": ""})
    return rows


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


# -- the tracking front ----------------------------------------------------------------------------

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


def growth_dwell(problem) -> dict:
    """The tight method's max dwell from the exit state (``Vbar = V_T``) under both growth
    laws, and the drift's constants.

    Examples
    --------
    >>> d = growth_dwell("rotating-current")
    >>> (d["c"], d["mu"]), round(d["one-sided / lipschitz"], 3)
    ((0.4, 0.0), 2.021)
    """
    pb = as_problem(problem)
    k = pb.scenario.constants
    E = pb.exit_state()
    one = float(pb.tight.with_growth("one-sided").max_dwell(*E))
    lip = float(pb.tight.with_growth("lipschitz").max_dwell(*E))
    return {"scenario": pb.name, "c": k.c, "c from": k.c_source, "mu": k.mu,
            "mu from": k.mu_source, "max dwell lipschitz s": lip, "max dwell one-sided s": one,
            "one-sided / lipschitz": one / lip,
            "max dwell paper s": float(pb.bound_model("paper").max_dwell(*E))}


def own_dynamics_rows(names, *, seeds=range(10), disturbances=("uniform", "adversarial"),
                      duration: float | None = None, options=None) -> list[dict]:
    """Both designs online on scenarios with a drift of their own, for each disturbance
    (:func:`dwellplan.report.compare`, the NLP's default family unless ``options``).

    Returns
    -------
    list of dict
        One row per scenario and disturbance: both designs' ``on-path share`` and
        ``violations``, their ratio ``nlp / paper``, the NLP's ``certified`` (every plan it
        flew passed the certificate and no switch fell back to the paper's design) and
        ``solve ms`` (median).

    Examples
    --------
    >>> row, = own_dynamics_rows(["rotating-current"], seeds=[0], disturbances=["uniform"],
    ...                          duration=8.0)
    >>> row["certified"], row["nlp violations"], row["nlp / paper"] > 1.5
    (True, 0, True)
    """
    from .report import compare

    rows = []
    for name in names:
        for dist in disturbances:
            cmp = compare(name, seeds=list(seeds), duration=duration, disturbance=dist,
                          offline=False, options=options)
            fs, fn = cmp.figures["smootherstep"], cmp.figures["nlp"]
            pols = [log.policy for log in cmp.logs["nlp"]]
            certified = all(c.passed for p in pols for c in p.certificates) and not any(
                getattr(p, "fallbacks", ()) for p in pols)
            rows.append({"scenario": name, "disturbance": dist, "runs": len(cmp.seeds),
                         "paper on-path share": fs.on_path_share,
                         "nlp on-path share": fn.on_path_share,
                         "nlp / paper": fn.on_path_share / fs.on_path_share,
                         "paper violations": fs.violations, "nlp violations": fn.violations,
                         "certified": certified, "plans": sum(len(p.certificates) for p in pols),
                         "solve ms": fn.solve_ms_median})
    return rows


def online_certificates(problem, seeds, disturbance: str | None = None,
                        duration: float | None = None) -> dict:
    """The certificates of every plan the NLP design flew online, over closed-loop runs at the
    like-for-like limits (:func:`dwellplan.report.like_for_like_limits`): how many plans, how
    many certified, the fallbacks, and the least margin of each kind over all of them.

    Examples
    --------
    >>> row = online_certificates("carrier", [0], duration=6.0)
    >>> row["plans"] > 0, row["certified"] == row["plans"], row["fallbacks"]
    (True, True, 0)
    """
    from sim import simulate

    pb = as_problem(problem)
    lim = like_for_like_limits(pb, disturbance, duration)
    logs = simulate(pb, online_policy("nlp", vmax=lim.speed, amax=lim.accel),
                    seeds=list(seeds), disturbance=disturbance, duration=duration)
    certs = [c for lg in logs for c in lg.policy.certificates]
    low = lambda name: min((getattr(c.margins, name) for c in certs), default=math.nan)  # noqa
    return {"scenario": pb.name, "runs": len(logs), "plans": len(certs),
            "certified": sum(c.passed for c in certs),
            "fallbacks": sum(len(lg.policy.fallbacks) for lg in logs),
            "V_M margin / V_M": low("V_M") / pb.V_M, "inside margin (m)": low("inside"),
            "cushion margin (m)": low("cushion"), "outside margin (m)": low("outside"),
            "crossing margin (m/s)": low("crossing")}
