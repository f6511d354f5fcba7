"""The README's figure: both designs over ``F`` in closed loop (``python -m dwellplan.figures``).

``python -m dwellplan.figures [FILE]`` writes it (default ``docs/both-designs.png``): one run
of each design on ``paper-simulation`` (seed 0, 10 s, uniform disturbance), the NLP at the
like-for-like limits (:func:`dwellplan.report.like_for_like_limits`), each panel titled with
its on-path and tracked shares.
"""

from __future__ import annotations

import sys
from pathlib import Path

__all__ = ["both_designs", "main"]

DEFAULT_FILE = Path("docs") / "both-designs.png"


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


def main(argv=None) -> int:
    """Write the figure to ``argv[0]`` (default ``docs/both-designs.png``)."""
    from planner.plotting import figure_png

    args = sys.argv[1:] if argv is None else list(argv)
    path = Path(args[0]) if args else DEFAULT_FILE
    fig, _ = both_designs()
    path.write_bytes(figure_png(fig, dpi=110))
    print(f"wrote {path}")
    return 0


if __name__ == "__main__":  # pragma: no cover
    sys.exit(main())
