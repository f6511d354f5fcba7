"""The docs' figures: both designs over ``F`` in closed loop (``python -m dwellplan.figures``).

``python -m dwellplan.figures [FILE]`` writes the README's (default ``docs/both-designs.png``):
one run of each design on ``paper-simulation`` (seed 0, 10 s, uniform disturbance), the NLP at
the like-for-like limits (:func:`dwellplan.report.like_for_like_limits`), each panel titled
with its on-path and tracked shares. ``python -m dwellplan.figures --moving [FILE]`` writes
docs/moving-region.md's (default ``docs/moving-region.png``): one run of each design on
``carrier`` (seed 0, the whole mission), ``F`` at five times with the reference and the
vehicle at those times, in the world and in ``F``'s own frame.
"""

from __future__ import annotations

import sys
from pathlib import Path

__all__ = ["both_designs", "moving_region", "main"]

DEFAULT_FILE = Path("docs") / "both-designs.png"
MOVING_FILE = Path("docs") / "moving-region.png"


def both_designs(scenario="paper-simulation", *, seed: int = 0, duration: float = 10.0):
    """The figure: a closed-loop run of each design over ``F`` side by side.

    Returns ``(figure, comparison)``.

    Examples
    --------
    >>> fig, cmp = both_designs(duration=2.0)
    >>> [ax.get_title().split(":")[0] for ax in fig.axes]
    ['smootherstep', 'nlp']
    """
    from planner.plotting import new_figure, plot_trajectory

    from .report import compare

    cmp = compare(scenario, seeds=[seed], duration=duration, offline=False)
    fig, axes = new_figure(1, 2, figsize=(9.5, 4.8))
    for ax, name in zip(axes[0], ("smootherstep", "nlp")):
        f = cmp.figures[name]
        plot_trajectory(cmp.logs[name][0], cmp.problem, ax=ax,
                        title=f"{name}: reference on the path {f.on_path_share:.0%}, vehicle "
                              f"within {cmp.scenario.design.tolerance:g} m {f.tracked_share:.0%}")
        ax.title.set_fontsize(8)
    fig.suptitle(f"{cmp.scenario.name}, seed {seed}, {duration:g} s: the reference leaves F "
                 f"(grey) for the path (dashed) and comes back before V reaches V_M",
                 fontsize=8)
    fig.tight_layout()
    return fig, cmp


def moving_region(scenario="carrier", *, seed: int = 0, duration: float | None = None):
    """The figure of a moving ``F``: a closed-loop run of each design (columns), in the world
    (top: ``F`` at five times, the reference and the vehicle marked at them) and in ``F``'s
    own frame (bottom), each titled with its on-path share and violations.

    Returns ``(figure, comparison)``.

    Examples
    --------
    >>> fig, cmp = moving_region(duration=2.0)
    >>> [ax.get_title().split(":")[0] for ax in fig.axes]  # doctest: +NORMALIZE_WHITESPACE
    ['smootherstep', 'nlp', "smootherstep in F's frame (F stands still)",
     "nlp in F's frame (F stands still)"]
    """
    from planner.plotting import new_figure, plot_moving_region

    from .report import compare

    cmp = compare(scenario, seeds=[seed], duration=duration, offline=False)
    fig, axes = new_figure(2, 2, figsize=(10, 10))
    for col, name in enumerate(("smootherstep", "nlp")):
        f = cmp.figures[name]
        head = f"reference on the path {f.on_path_share:.0%}, {f.violations} violations"
        log = cmp.logs[name][0]
        plot_moving_region(log, cmp.problem, ax=axes[0, col], title=f"{name}: {head}")
        plot_moving_region(log, cmp.problem, ax=axes[1, col], frame="region",
                           title=f"{name} in F's frame (F stands still)")
        for ax in axes[:, col]:
            ax.title.set_fontsize(8)
    span = cmp.logs["nlp"][0].t[-1]
    fig.suptitle(f"{cmp.scenario.name}, seed {seed}, {span:g} s: F (a disk) orbits; the "
                 f"reference leaves F(t) for the path (dashed) and comes back into it",
                 fontsize=8)
    fig.tight_layout()
    return fig, cmp


def main(argv=None) -> int:
    """Write the figure to ``argv[0]`` (default ``docs/both-designs.png``); with
    ``--moving`` first, the moving region's figure (default ``docs/moving-region.png``)."""
    from planner.plotting import figure_png

    args = sys.argv[1:] if argv is None else list(argv)
    moving = bool(args) and args[0] == "--moving"
    args = args[1:] if moving else args
    path = Path(args[0]) if args else (MOVING_FILE if moving else DEFAULT_FILE)
    fig, _ = moving_region() if moving else both_designs()
    path.write_bytes(figure_png(fig, dpi=110))
    print(f"wrote {path}")
    return 0


if __name__ == "__main__":  # pragma: no cover
    sys.exit(main())
