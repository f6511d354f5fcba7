"""``python -m dwellplan.front``: the tracked shares against the tolerance, as Markdown tables."""

from __future__ import annotations

import argparse

from planner.scenario import DISTURBANCE_KINDS

from .studies import markdown_table, tracking_front

__all__ = ["main"]


def main(argv=None) -> int:
    """Print :func:`dwellplan.studies.tracking_front` for a scenario: per disturbance, the
    closed-loop and the certified tracked share of the smootherstep design and of the NLP with
    each objective, at each tolerance, and the NLP's tracked share over the smootherstep
    design's.

    Examples
    --------
    >>> main(["paper-simulation", "--seeds", "1", "--duration", "4", "--tolerances", "0.2",
    ...       "--disturbances", "uniform"])  # doctest: +ELLIPSIS
    ## paper-simulation, uniform disturbance, 1 seeds
    ...
    0
    """
    ap = argparse.ArgumentParser(prog="python -m dwellplan.front", description=main.__doc__)
    ap.add_argument("scenario", nargs="?", default="paper-simulation")
    ap.add_argument("--seeds", type=int, default=20, help="runs per point (seeds 0..N-1)")
    ap.add_argument("--tolerances", type=float, nargs="+", default=[0.1, 0.2],
                    help="distances to the path (m)")
    ap.add_argument("--disturbances", nargs="+", default=["uniform", "adversarial"],
                    choices=DISTURBANCE_KINDS)
    ap.add_argument("--duration", type=float, default=None, help="mission time (s)")
    args = ap.parse_args(argv)
    front = tracking_front(args.scenario, args.tolerances, disturbances=args.disturbances,
                           seeds=range(args.seeds), duration=args.duration)
    for kind in args.disturbances:
        rows = [r for r in front.rows() if r["disturbance"] == kind]
        for r in rows:
            base = next(b for b in rows if b["design"] == "smootherstep"
                        and b["tolerance (m)"] == r["tolerance (m)"])
            r["tracked / smootherstep"] = (r["tracked share"] / base["tracked share"]
                                           if base["tracked share"] > 0 else float("nan"))
            del r["disturbance"]
        print(f"## {args.scenario}, {kind} disturbance, {args.seeds} seeds\n")
        print(markdown_table(rows))
        print()
    return 0


if __name__ == "__main__":  # pragma: no cover
    raise SystemExit(main())
