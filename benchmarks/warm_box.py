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

from contextlib import contextmanager
from dataclasses import dataclass

from planner.nlp.plane import PlaneProgram

from .mission_solves import LIMIT_STATUS, mission_command, recorded_mission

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
    _, records, _ = recorded_mission(scenario, seed, duration=duration)
    warm = [r for r in records if isinstance(r.program, PlaneProgram) and r.start == "warm"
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
    return mission_command(argv, "python -m benchmarks.warm_box", __doc__, warm_box,
                           transitions=False)


if __name__ == "__main__":
    raise SystemExit(main())
