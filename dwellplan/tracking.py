"""``python -m dwellplan.tracking``: the tracked objective's targets, the error models side by side.

Per scenario and disturbance: the smootherstep design, the NLP with the on-path objective and
the NLP with the tracked objective under each error model (``worst-case``, ``learned``), over
the same seeds at one tolerance. Per design: the tracked share and its ratio to the
smootherstep design's, the on-path and certified tracked shares, violations and fallbacks,
where the mission's time and tracked time go per cycle (exit, path, return, stable phase), and
for the tracked objective the drift rate it planned with against the one the runs met.
"""

from __future__ import annotations

import argparse
import math
from dataclasses import dataclass, field

import numpy as np

from planner.learning import RateEstimator
from planner.nlp import TRANSITIONS, NlpOptions, NlpPolicy
from planner.problem import as_problem
from planner.scenario import DISTURBANCE_KINDS
from planner.smootherstep import SmootherstepPolicy
from sim.closed_loop import disturbance_met, simulate
from sim.metrics import average, figures

from .report import fair_limits
from .studies import markdown_table

__all__ = ["PHASES", "phase_budget", "met_rates", "TargetRow", "tracking_targets",
           "DESIGNS", "main"]

PHASES = ("exit", "path", "return", "stable")
"""Where a cycle's time goes (a ``"hold"`` segment counts as stable)."""

DESIGNS = (("smootherstep", "on-path", None), ("nlp", "on-path", None),
           ("nlp", "tracked", "worst-case"), ("nlp", "tracked", "learned"))
"""``(design, objective, error model)`` of :func:`tracking_targets`."""


def phase_budget(log, problem, tol: float | None = None) -> dict:
    """Seconds of the run in each phase of the reference, and seconds of those with the
    vehicle within ``tol`` of ``g(t)``: ``{phase: (time, tracked time)}`` (:data:`PHASES`).

    Examples
    --------
    >>> from sim import simulate
    >>> log, = simulate("paper-simulation", SmootherstepPolicy, duration=6.0)
    >>> b = phase_budget(log, "paper-simulation")
    >>> round(sum(t for t, _ in b.values()), 3), b["stable"][1]
    (6.0, 0.0)
    """
    pb = as_problem(problem)
    tol = pb.design.tolerance if tol is None else float(tol)
    t = log.t
    dt = float(t[1] - t[0])
    P = list(pb.geometry.position)
    d = log.x[:, P] - pb.geometry.path_state(t)[0]
    tracked = np.sqrt(d[:, 0] * d[:, 0] + d[:, 1] * d[:, 1]) <= tol
    out = {k: [0.0, 0.0] for k in PHASES}
    T, last = float(t[-1]), len(t) - 1
    for s in log.policy.reference.segments:
        if s.t0 >= T:
            break
        k0, k1 = int(round(s.t0 / dt)), min(last, int(round(min(s.t1, T) / dt)))
        acc = out["stable" if s.phase in ("stable", "hold") else s.phase]
        acc[0] += (k1 - k0) * dt
        acc[1] += float(np.sum(tracked[k0:k1])) * dt
    return {k: (v[0], v[1]) for k, v in out.items()}


def met_rates(log, problem) -> tuple[float, float]:
    """The drift rate a run met: ``(mean fitted rate, drift)``. The first is the mean of the
    rates fitted at the run's re-entries exactly as the learned model fits them
    (:class:`planner.learning.RateEstimator`, from ``||P e2||`` at its crossings), whatever the
    design; the second ``||P mean(d)||`` over its steps outside ``F``, the disturbance
    recovered from the log (:func:`sim.closed_loop.disturbance_met`). ``nan`` without a
    re-entry."""
    pb = as_problem(problem)
    bm = pb.tight
    est = RateEstimator(bm.dbar, bm.c, math.sqrt(2.0 * pb.V_T))
    dt = float(log.t[1] - log.t[0])
    P = list(pb.geometry.position)
    e2 = (log.x - log.xhat)[:, P]
    for tc, kind in log.crossings:
        k = min(len(log.t) - 1, int(round(tc / dt)))
        est.crossing(tc, kind == "in", float(np.hypot(*e2[k])))
    fitted = float(np.mean([s.rate for s in est.samples])) if est.samples else math.nan
    _, d = disturbance_met(log, pb)
    drift = float(np.linalg.norm(d[:, P].mean(0))) if len(d) else math.nan
    return fitted, drift


@dataclass(frozen=True)
class TargetRow:
    """One design under one disturbance, over the seeds of :func:`tracking_targets`.

    Attributes
    ----------
    design, objective : str
    error_model : str or None
        The tracked objective's (``None`` otherwise).
    tracked_share, on_path_share, certified_tracked_share : float
    ratio : float
        ``tracked_share`` over the smootherstep design's.
    violations, fallbacks : int
        Totals over the runs (fallbacks: phases flown by the paper's design, certified).
    budget : dict
        Per cycle (mean over the runs): ``{phase: (seconds, tracked seconds)}``.
    cycles : float
        Excursions per run.
    planned_rate, fitted_rate, drift : float
        The rate the last plan of each run used (the learned model's; ``dbar`` for the
        worst case; ``nan`` for the others), the rate the runs met (:func:`met_rates`), means
        over the runs.
    runs : tuple of (seed, planned, fitted, drift, first stable, paths)
        The same per run, with the duration of its first stable phase and of its first four
        path phases (s).
    failed : tuple of (seed, message)
        Runs stopped by a :class:`~planner.policy.PlanningError` (no certified plan and no
        certified rest to fly): left out of the figures.
    """

    design: str
    objective: str
    error_model: str | None
    tracked_share: float
    on_path_share: float
    certified_tracked_share: float
    ratio: float
    violations: int
    fallbacks: int
    budget: dict = field(default_factory=dict)
    cycles: float = math.nan
    planned_rate: float = math.nan
    fitted_rate: float = math.nan
    drift: float = math.nan
    runs: tuple = ()
    failed: tuple = ()

    @property
    def label(self) -> str:
        if self.design == "smootherstep":
            return "smootherstep"
        if self.objective == "on-path":
            return "nlp, on-path objective"
        return f"nlp, tracked objective, {self.error_model}"

    def as_row(self) -> dict:
        """The row of the Markdown table."""
        row = {"design": self.label, "tracked": self.tracked_share, "ratio": self.ratio,
               "on-path": self.on_path_share, "certified": self.certified_tracked_share,
               "violations": self.violations, "fallbacks": self.fallbacks,
               "failed runs": len(self.failed)}
        for k in PHASES:
            sec, tr = self.budget.get(k, (math.nan, math.nan))
            row[f"{k} s (tracked)"] = f"{sec:.2f} ({tr:.2f})"
        row["rate planned / met"] = ("" if math.isnan(self.planned_rate) else
                                     f"{self.planned_rate:.4f} / {self.fitted_rate:.4f}")
        row["drift met"] = self.drift
        return row


def _policy(design, objective, model, options, limits):
    if design == "smootherstep":
        return SmootherstepPolicy
    return lambda p: NlpPolicy(p, options, vmax=limits.speed, amax=limits.accel)


def tracking_targets(problem, disturbance: str = "uniform", *, seeds=range(20),
                     designs=DESIGNS, tol: float | None = None, duration: float | None = None,
                     options: NlpOptions | None = None, chunk: int = 5):
    """The tracked share of each design of :data:`DESIGNS` at the tolerance ``tol`` (default
    the scenario's), over ``seeds``, in closed loop under ``disturbance``.

    The NLP's limits are the smootherstep design's peaks under the uniform disturbance (as in
    :func:`dwellplan.studies.tracking_front`); ``options``: the NLP's (its family). Runs go in
    batches of ``chunk`` seeds (their logs are freed after each).

    Returns
    -------
    (list of TargetRow, dict)
        The rows, and per design label the learned model's samples of the first seed's run
        (:class:`planner.learning.RateSample`; empty without learning).

    Examples
    --------
    >>> rows, learned = tracking_targets("paper-simulation", seeds=[0], duration=8.0,
    ...                                  designs=DESIGNS[:1])
    >>> rows[0].label, rows[0].ratio
    ('smootherstep', 1.0)
    """
    pb = as_problem(problem)
    tol = pb.design.tolerance if tol is None else float(tol)
    seeds = list(seeds)
    options = options or NlpOptions(transitions=pb.default_transitions)
    first = seeds[:chunk]
    base = simulate(pb, SmootherstepPolicy, seeds=first, disturbance="uniform",
                    duration=duration)
    limits = fair_limits(pb, average([figures(log, pb) for log in base]))
    rows, learned, ref = [], {}, None
    for design, objective, model in designs:
        at = pb
        if design == "nlp":
            at = as_problem(pb.scenario.replace(design__objective=objective,
                                                design__tolerance=tol,
                                                **({"design__error_model": model}
                                                   if model else {})))
        make = _policy(design, objective, model, options, limits)
        figs, budgets, fall, planned, fitted, drift, cycles = [], [], 0, [], [], [], []
        per_run, failed = [], []
        for i in range(0, len(seeds), chunk):
            logs = []
            for part in _runs(at, make, seeds[i:i + chunk], disturbance, duration, failed):
                logs += part
            for log in logs:
                figs.append(figures(log, at, tol=tol))
                n = max(1, sum(1 for r in log.policy.schedule if r.kind == "excursion"))
                cycles.append(n)
                budgets.append({k: (v[0] / n, v[1] / n)
                                for k, v in phase_budget(log, at, tol).items()})
                fall += len(getattr(log.policy, "fallbacks", ()))
                f, d = met_rates(log, at)
                fitted.append(f)
                drift.append(d)
                rate = log.policy.error_rate() if objective == "tracked" else None
                if objective == "tracked":
                    planned.append(at.tight.dbar if rate is None else rate[0])
                sched = log.policy.schedule
                paths = [s.duration for s in log.policy.reference.segments
                         if s.phase == "path"][:4]
                per_run.append((log.seed, planned[-1] if objective == "tracked" else math.nan,
                                f, d, sched[0].duration if sched else math.nan, tuple(paths)))
                if not learned.get((design, objective, model)) and log is logs[0]:
                    lrn = getattr(log.policy, "learner", None)
                    learned[(design, objective, model)] = list(lrn.samples) if lrn else []
            del logs
        f = average(figs)
        if ref is None:
            ref = f.tracked_share if design == "smootherstep" else math.nan
        budget = {k: tuple(float(np.mean([b[k][j] for b in budgets])) for j in (0, 1))
                  for k in PHASES}
        rows.append(TargetRow(design, objective, model, f.tracked_share, f.on_path_share,
                              f.certified_tracked_share,
                              f.tracked_share / ref if ref and ref > 0 else math.nan,
                              int(f.violations), fall, budget, float(np.mean(cycles)),
                              float(np.mean(planned)) if planned else math.nan,
                              float(np.nanmean(fitted)) if np.any(np.isfinite(fitted))
                              else math.nan,
                              float(np.nanmean(drift)) if np.any(np.isfinite(drift))
                              else math.nan, tuple(per_run), tuple(failed)))
    return rows, learned


def _runs(problem, make, seeds, disturbance, duration, failed):
    """The logs of ``seeds`` in one batch; when a run raises a PlanningError, the seeds one by
    one, the failing ones recorded in ``failed`` as ``(seed, message)``."""
    from planner.policy import PlanningError

    try:
        yield simulate(problem, make, seeds=seeds, disturbance=disturbance, duration=duration)
        return
    except PlanningError:
        pass
    for seed in seeds:
        try:
            yield simulate(problem, make, seeds=[seed], disturbance=disturbance,
                           duration=duration)
        except PlanningError as exc:
            failed.append((seed, str(exc).splitlines()[0]))


def main(argv=None) -> int:
    """Print :func:`tracking_targets` for a scenario and a disturbance as a Markdown table.

    Examples
    --------
    >>> main(["paper-simulation", "--seeds", "1", "--duration", "6", "--designs",
    ...       "smootherstep"])  # doctest: +ELLIPSIS
    ## paper-simulation, uniform disturbance, 1 seeds, tolerance 0.1 m, paper-blends family
    ...
    0
    """
    ap = argparse.ArgumentParser(prog="python -m dwellplan.tracking", description=main.__doc__)
    ap.add_argument("scenario", nargs="?", default="paper-simulation")
    ap.add_argument("--disturbance", default="uniform", choices=DISTURBANCE_KINDS)
    ap.add_argument("--seeds", type=int, default=20, help="runs per design (seeds 0..N-1)")
    ap.add_argument("--tolerance", type=float, default=None, help="metres (default: the "
                                                                  "scenario's)")
    ap.add_argument("--duration", type=float, default=None, help="mission time (s)")
    ap.add_argument("--transitions", default=None, choices=TRANSITIONS,
                    help="the NLP's family (default: the geometry's, paper-blends on a static "
                         "disk and a circle, else optimal)")
    ap.add_argument("--remeasure", type=float, default=None)
    ap.add_argument("--on-failure", default="error", choices=("error", "warn", "fallback"),
                    help="the NLP's on_failure (warn: fly the rest of the plan certified at "
                         "the previous switch; fallback: the safety net of "
                         "planner.nlp.fallback, the rest of the last plan, the paper design's "
                         "phase or a hold; both counted in the fallbacks column)")
    ap.add_argument("--per-run", action="store_true",
                    help="also the rate planned and met in each run of the tracked objective")
    ap.add_argument("--figure", default=None, metavar="PNG",
                    help="write the learned model's estimate over the first seed's run here")
    ap.add_argument("--designs", nargs="+", default=None,
                    choices=("smootherstep", "on-path", "worst-case", "learned"),
                    help="a subset (the smootherstep design first: the ratios need it)")
    args = ap.parse_args(argv)
    names = {"smootherstep": DESIGNS[0], "on-path": DESIGNS[1], "worst-case": DESIGNS[2],
             "learned": DESIGNS[3]}
    designs = DESIGNS if args.designs is None else [names[d] for d in args.designs]
    if args.transitions is None:
        args.transitions = as_problem(args.scenario).default_transitions
    options = NlpOptions(transitions=args.transitions, remeasure=args.remeasure,
                         on_failure=args.on_failure)
    rows, learned = tracking_targets(args.scenario, args.disturbance, seeds=range(args.seeds),
                               designs=designs, tol=args.tolerance, duration=args.duration,
                               options=options)
    pb = as_problem(args.scenario)
    tol = pb.design.tolerance if args.tolerance is None else args.tolerance
    print(f"## {args.scenario}, {args.disturbance} disturbance, {args.seeds} seeds, tolerance "
          f"{tol:g} m, {args.transitions} family\n")
    print(markdown_table([r.as_row() for r in rows]))
    print()
    for r in rows:
        for seed, msg in r.failed:
            print(f"{r.label}: seed {seed} failed: {msg}")
    print("(per cycle: seconds in each phase, tracked seconds in parentheses; rates in m/s: "
          "planned at the last switch / fitted at the re-entries; drift met: ||P mean d|| "
          "outside F)")
    if args.per_run:
        for r in rows:
            print(f"\n{r.label}, per run (rates in m/s, durations in s):\n")
            print(markdown_table([{"seed": s, "rate planned": p, "fitted (met)": f,
                                   "drift met": d, "first stable": st,
                                   "first paths": ", ".join(f"{x:.2f}" for x in ps)}
                                  for s, p, f, d, st, ps in r.runs]))
    if args.figure:
        from pathlib import Path

        from planner.plotting import figure_png, new_figure, plot_learning

        samples = learned.get(DESIGNS[3], [])
        fig, axes = new_figure(figsize=(7, 3.5))
        drift = next((r.runs[0][3] for r in rows if r.error_model == "learned"), None)
        # a step's drift changes: its fitted rates (the dots) show what each excursion met
        plot_learning(samples, pb.tight.dbar, axes[0, 0],
                      met=None if args.disturbance == "step" else drift,
                      title=f"{args.scenario}, {args.disturbance}: the learned drift rate "
                            f"(seed 0)")
        Path(args.figure).write_bytes(figure_png(fig))
        print(f"\nwrote {args.figure}")
    return 0


if __name__ == "__main__":  # pragma: no cover
    raise SystemExit(main())
