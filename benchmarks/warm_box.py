"""The warm solves' box, measured: ``python -m benchmarks.warm_box NAME --seeds 0 --duration 30``.

One mission of the NLP's online policy (as :mod:`benchmarks.mission_solves` flies it) per seed,
every solve recorded; then each warm IPOPT solve (from a last solution and its multipliers,
the fast path not taken) is solved again from its recorded start twice, side by side in this
process: with the box of :meth:`planner.nlp.plane.PlaneProgram.box` (each knot's velocity and
acceleration components within the limits, what the policy solves) and with the program's own
bounds. Iterations and solves at the iteration cap are counted; the planned shares are
compared. Iterations do not depend on what else runs on the machine.
"""

from __future__ import annotations

import warnings
from contextlib import contextmanager
from dataclasses import dataclass

from planner.nlp import NlpOptions, NlpPolicy, record_solves
from planner.nlp.plane import PlaneProgram
from sim import simulate

from .mission_solves import LIMIT_STATUS
from .suite import closed_loop_limits

__all__ = ["WarmBox", "warm_box", "main"]


@dataclass(frozen=True)
class WarmBox:
    """The warm IPOPT solves of one mission, solved again with the box and without it.

    Attributes
    ----------
    scenario : str
    seed : int
    duration : float
    solves : int
        Warm IPOPT solves replayed.
    iterations, at_limit, failures : (int, int)
        With the box and with the program's bounds.
    share_change : (float, float)
        The least and the largest change of a planned share, the box's less the bounds', over
        the solves both ended in success (0 where none).
    """

    scenario: str
    seed: int
    duration: float
    solves: int
    iterations: tuple
    at_limit: tuple
    failures: tuple
    share_change: tuple

    def __str__(self) -> str:
        (i1, i0), (l1, l0), (f1, f0) = self.iterations, self.at_limit, self.failures
        lo, hi = self.share_change
        return (f"{self.scenario} seed {self.seed} ({self.duration:g} s): {self.solves} warm IPOPT "
                f"solves; with the box {i1} iterations, {l1} at the cap, {f1} failed; with the "
                f"program's bounds {i0}, {l0}, {f0}; planned shares {lo:+.4f} to {hi:+.4f}")


@contextmanager
def _program_bounds():
    """Warm solves with the program's own bounds (the box switched off, in this process)."""
    box = PlaneProgram.box
    PlaneProgram.box = lambda self, p: (self.lbw, self.ubw)
    try:
        yield
    finally:
        PlaneProgram.box = box


def warm_box(scenario: str, seed: int = 0, *, duration: float = 30.0) -> WarmBox:
    """One mission's warm IPOPT solves, with the box and with the program's bounds.

    Examples
    --------
    >>> w = warm_box("mocap-rectangle", duration=10.0)
    >>> w.solves >= 1 and w.failures == (0, 0)
    True
    """
    vmax, amax = closed_loop_limits(scenario)
    options = NlpOptions(on_failure="fallback", transitions="optimal")
    with record_solves() as rec, warnings.catch_warnings():
        warnings.simplefilter("ignore")
        simulate(scenario, lambda s: NlpPolicy(s, options, vmax=vmax, amax=amax), seeds=[seed],
                 duration=duration)
    warm = [r for r in rec.records if isinstance(r.program, PlaneProgram) and r.start == "warm"
            and not r.kwargs.get("fast_only") and r.method == "ipopt"]
    boxed = [r.solve_again(fast_path=False) for r in warm]
    with _program_bounds():
        plain = [r.solve_again(fast_path=False) for r in warm]
    count = lambda sols: (sum(s.iterations for s in sols),  # noqa: E731
                          sum(s.status == LIMIT_STATUS for s in sols),
                          sum(not s.success for s in sols))
    (i1, l1, f1), (i0, l0, f0) = count(boxed), count(plain)
    moved = [a.share - b.share for a, b in zip(boxed, plain) if a.success and b.success]
    return WarmBox(scenario, seed, duration, len(warm), (i1, i0), (l1, l0), (f1, f0),
                   (min(moved, default=0.0), max(moved, default=0.0)))


def main(argv=None) -> int:
    """The command line: one line per seed."""
    import argparse

    from planner.problem import as_problem
    from planner.scenario import ScenarioError

    ap = argparse.ArgumentParser(prog="python -m benchmarks.warm_box",
                                 description=__doc__.splitlines()[0])
    ap.add_argument("scenario", help="a built-in scenario's name or a scenario file")
    ap.add_argument("--seeds", default="0", help="comma-separated seeds (default 0)")
    ap.add_argument("--duration", type=float, default=30.0, help="mission length, s")
    args = ap.parse_args(argv)
    try:
        seeds = [int(s) for s in args.seeds.split(",")]
    except ValueError:
        ap.error(f"--seeds: comma-separated integers, not {args.seeds!r}")
    try:        # a bad scenario: one line before any mission runs
        as_problem(args.scenario)
    except ScenarioError as exc:
        ap.error(str(exc))
    for seed in seeds:
        print(warm_box(args.scenario, seed, duration=args.duration), flush=True)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
