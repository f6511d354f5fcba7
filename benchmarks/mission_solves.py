"""Every solve of a closed-loop mission, counted: ``python -m benchmarks.mission_solves NAME``.

One mission of the NLP's online policy (``NlpPolicy`` with the command's safety net,
``on_failure="fallback"``, and the closed loop's limits, :func:`benchmarks.suite
.closed_loop_limits`) per seed, in this process, with every solve of every program recorded
(:func:`planner.nlp.record_solves`): how many, how many IPOPT iterations in all, how many
ended at an iteration limit (issue 29's target: none), how many the warm fast path served,
the CPU time, and the closed loop's on-path and tracked shares, violations and fallbacks.
It is how docs/DESIGN.md's two-zones table of iterations and iteration-limit hits was
measured. Iterations, unlike CPU time, do not depend on what else runs on the machine.

``python -m benchmarks.mission_solves two-zones --seeds 0,1 --duration 30``
"""

from __future__ import annotations

import time
import warnings
from dataclasses import dataclass

from planner.nlp import NlpOptions, NlpPolicy, record_solves
from sim import simulate
from sim.metrics import figures

from .suite import closed_loop_limits

__all__ = ["MissionSolves", "LIMIT_STATUS", "mission_solves", "recorded_mission",
           "mission_command", "main"]

LIMIT_STATUS = "Maximum_Iterations_Exceeded"
"""IPOPT's status of a solve that ran to its iteration limit (or the warm solver's cap)."""


@dataclass(frozen=True)
class MissionSolves:
    """The solves of one mission.

    Attributes
    ----------
    scenario : str
    seed : int
    duration : float
        The mission's length (s).
    solves : int
        Every solve of every program (a fast path not taken counts once, its IPOPT solve
        after it once more).
    iterations : int
        IPOPT's iterations over them (0 for the fast path's).
    at_limit : int
        Solves that ended at an iteration limit.
    fast : int
        Solves the warm fast path served.
    cpu_s : float
        CPU time of the mission, this process (s).
    on_path, tracked : float
        The closed loop's on-path share (the reference on the path) and tracked share (the
        vehicle within 0.1 m of it).
    violations, fallbacks : int
    """

    scenario: str
    seed: int
    duration: float
    solves: int
    iterations: int
    at_limit: int
    fast: int
    cpu_s: float
    on_path: float
    tracked: float
    violations: int
    fallbacks: int

    def __str__(self) -> str:
        return (f"{self.scenario} seed {self.seed} ({self.duration:g} s): {self.solves} solves, "
                f"{self.iterations} iterations, {self.at_limit} at an iteration limit, "
                f"{self.fast} by the fast path; on-path {self.on_path:.4f}, tracked "
                f"{self.tracked:.4f}, {self.violations} violations, {self.fallbacks} "
                f"fallbacks; {self.cpu_s:.1f} s of CPU")


def recorded_mission(scenario: str, seed: int = 0, *, duration: float = 30.0,
                     transitions: str = "optimal") -> tuple:
    """``(log, records, cpu_s)``: one mission of the NLP's online policy with the command's
    safety net and the closed loop's limits, every solve recorded, and its CPU time."""
    vmax, amax = closed_loop_limits(scenario)
    options = NlpOptions(on_failure="fallback", transitions=transitions)
    tic = time.process_time()
    with record_solves() as rec, warnings.catch_warnings():
        warnings.simplefilter("ignore")
        log, = simulate(scenario, lambda s: NlpPolicy(s, options, vmax=vmax, amax=amax),
                        seeds=[seed], duration=duration)
    return log, rec.records, time.process_time() - tic


def mission_solves(scenario: str, seed: int = 0, *, duration: float = 30.0,
                   transitions: str = "optimal") -> MissionSolves:
    """One mission of ``scenario`` from ``seed``, its solves counted.

    Examples
    --------
    >>> m = mission_solves("paper-simulation", duration=1.0)
    >>> m.solves >= 1 and m.at_limit == 0 and m.violations == 0
    True
    """
    log, records, cpu = recorded_mission(scenario, seed, duration=duration,
                                         transitions=transitions)
    fig = figures(log, scenario)
    return MissionSolves(scenario, seed, duration, len(records),
                         sum(r.iterations for r in records),
                         sum(r.status == LIMIT_STATUS for r in records),
                         sum(r.method == "newton" for r in records), cpu,
                         fig.on_path_share, fig.tracked_share, fig.violations, fig.fallbacks)


def mission_command(argv, prog: str, doc: str, run, transitions: bool = True) -> int:
    """A mission benchmark's command line: ``NAME [--seeds S] [--duration D]
    [--transitions T]``, a bad seed list or scenario one line and exit status 2 before any
    mission runs; then ``print(run(scenario, seed, duration=..., [transitions=...]))`` per
    seed."""
    import argparse

    from planner.problem import as_problem
    from planner.scenario import ScenarioError

    ap = argparse.ArgumentParser(prog=prog, description=doc.splitlines()[0])
    ap.add_argument("scenario", help="a built-in scenario's name or a scenario file")
    ap.add_argument("--seeds", default="0", help="comma-separated seeds (default 0)")
    ap.add_argument("--duration", type=float, default=30.0, help="mission length, s")
    if transitions:
        ap.add_argument("--transitions", default="optimal",
                        help="the NLP's family (default optimal)")
    args = ap.parse_args(argv)
    try:
        seeds = [int(s) for s in args.seeds.split(",")]
    except ValueError:
        ap.error(f"--seeds: comma-separated integers, not {args.seeds!r}")
    try:        # a bad scenario: one line before any mission runs
        as_problem(args.scenario)
    except ScenarioError as exc:
        ap.error(str(exc))
    extra = {"transitions": args.transitions} if transitions else {}
    for seed in seeds:
        print(run(args.scenario, seed, duration=args.duration, **extra), flush=True)
    return 0


def main(argv=None) -> int:
    """The command line: one line per seed."""
    return mission_command(argv, "python -m benchmarks.mission_solves", __doc__,
                           mission_solves)


if __name__ == "__main__":
    raise SystemExit(main())
