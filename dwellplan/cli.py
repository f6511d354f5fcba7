"""The ``optimize`` command: a thin layer over :func:`dwellplan.report.compare`."""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

__all__ = ["main"]

EXIT_OK, EXIT_BUG, EXIT_INPUT, EXIT_SOLVER = 0, 1, 2, 3


class _Parser(argparse.ArgumentParser):
    def error(self, message):  # one line, exit 2
        self.exit(EXIT_INPUT, f"optimize: error: {message} (see optimize --help)\n")


def _parser() -> argparse.ArgumentParser:
    p = _Parser(prog="optimize", description=(
        "Plan switching trajectories for path following with intermittent state feedback, "
        "certify them, and compare the NLP design with the paper's smootherstep design in "
        "closed loop."))
    p.add_argument("scenario", nargs="?", default="paper-simulation",
                   help="a TOML file or a built-in name (default: paper-simulation)")
    p.add_argument("--list-scenarios", action="store_true", help="list the built-in scenarios")
    p.add_argument("--show-scenario", action="store_true",
                   help="print the resolved scenario as TOML and exit")
    p.add_argument("--design", choices=("nlp", "smootherstep", "both"), default="both")
    p.add_argument("--out", type=Path, default=None,
                   help="folder for plan-*.json, reference-*.csv, report.json and figures")
    p.add_argument("--report", type=Path, default=None, help="write report.json here too")
    p.add_argument("--duration", type=float, default=None, help="mission time (s)")
    p.add_argument("--seed", type=int, default=None, help="first seed")
    p.add_argument("--runs", type=int, default=None, help="closed-loop runs per design")
    p.add_argument("--disturbance", choices=("uniform", "bounded", "adversarial", "none"),
                   default=None, help="override the scenario's disturbance process")
    p.add_argument("--no-figures", action="store_true", help="skip the PNG figures")
    p.add_argument("--verbose", action="store_true", help="progress and solver output")
    return p


def _fail(code: int, message: str) -> int:
    print(f"optimize: {message}", file=sys.stderr)
    return code


def main(argv=None) -> int:
    """Run the command; returns the exit status."""
    args = _parser().parse_args(argv)
    from planner.policy import PlanningError
    from planner.scenario import BUILTIN_SCENARIOS, ScenarioError, load_scenario, \
        scenario_to_toml

    if args.list_scenarios:
        for name, make in BUILTIN_SCENARIOS.items():
            doc = (make.__doc__ or "").strip().splitlines()[0]
            print(f"{name:20s} {doc}")
        return EXIT_OK
    try:
        sc = load_scenario(args.scenario)
        sim = {}
        if args.duration is not None:
            sim["duration"] = args.duration
        if args.seed is not None:
            sim["seed"] = args.seed
        if args.runs is not None:
            sim["runs"] = args.runs
        if sim:
            sc = sc.replace(**{f"simulation__{k}": v for k, v in sim.items()})
    except ScenarioError as exc:
        return _fail(EXIT_INPUT, str(exc))
    if args.show_scenario:
        sys.stdout.write(scenario_to_toml(sc))
        return EXIT_OK
    from sim.closed_loop import SimulationError
    from .report import compare, write_outputs

    designs = ("nlp", "smootherstep") if args.design == "both" else (args.design,)
    progress = (lambda m: print(f"optimize: {m}", file=sys.stderr)) if args.verbose else None
    try:
        cmp = compare(sc, designs, disturbance=args.disturbance, progress=progress)
    except PlanningError as exc:
        if exc.kind == "infeasible":
            return _fail(EXIT_INPUT, f"infeasible scenario: {exc}")
        return _fail(EXIT_SOLVER, f"solver failure: {exc}")
    except SimulationError as exc:
        return _fail(EXIT_INPUT, str(exc))
    out = write_outputs(cmp, args.out, args.report, figures_too=not args.no_figures)
    rep = cmp.report()
    names = list(rep["designs"])
    rows = ["on_path_share", "tracked_share", "avg_max_dwell_s", "avg_min_dwell_s",
            "out_in_ratio", "crossings_per_cycle", "max_V", "violations", "solve_ms_median"]
    print(f"{sc.name}: {len(cmp.seeds)} runs, disturbance {cmp.disturbance}")
    print(f"{'figure':24s}" + "".join(f"{n:>14s}" for n in names))
    for r in rows:
        print(f"{r:24s}" + "".join(f"{rep['designs'][n][r]:14.4g}" for n in names))
    if rep.get("nlp_over_smootherstep_on_path"):
        print(f"nlp / smootherstep on-path share: {rep['nlp_over_smootherstep_on_path']:.3f}")
    for name, off in rep["offline"].items():
        print(f"offline {name} plan: certified={off['certified']}, planned on-path share "
              f"{off['on_path_share_planned']:.3f}, adversarial closed-loop violations "
              f"{off['closed_loop_adversarial']['violations']}")
    for path in out:
        print(f"wrote {path}")
    return EXIT_OK


if __name__ == "__main__":  # pragma: no cover
    sys.exit(main())
