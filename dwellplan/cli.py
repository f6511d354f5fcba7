"""The ``optimize`` command: a thin layer over :func:`dwellplan.report.compare`."""

from __future__ import annotations

import argparse
import contextlib
import io
import math
import os
import sys
import traceback
import warnings
from pathlib import Path

__all__ = ["main"]

EXIT_OK, EXIT_BUG, EXIT_INPUT, EXIT_SOLVER = 0, 1, 2, 3

TRANSITIONS = ("paper-blends", "quintic", "free", "optimal")
"""The NLP's families (``planner.nlp.TRANSITIONS``, written here so that ``--help`` and
``--version`` import nothing heavy; a test checks they agree)."""

DEPRECATED_TRANSITIONS = {"smootherstep": "paper-blends"}
"""Old spellings of ``--transitions`` (``planner.nlp.options.DEPRECATED_TRANSITIONS``)."""


class _Parser(argparse.ArgumentParser):
    def error(self, message):  # one line, exit 2
        self.exit(EXIT_INPUT, f"optimize: error: {message} (see optimize --help)\n")


def _parser() -> argparse.ArgumentParser:
    from planner.scenario import DISTURBANCE_KINDS

    p = _Parser(prog="optimize", description=(
        "Plan switching trajectories for path following with intermittent state feedback, "
        "certify them, and compare the NLP design with the paper's smootherstep design in "
        "closed loop. It prints a table of both designs' figures; it writes files only with "
        "--out (or --report): without them nothing is written."), epilog=(
        "Exit status: 0 done; 2 bad input or an infeasible scenario; 3 solver failure (a "
        "part that neither design certifies; what finished is written); 1 internal error. "
        "Errors are one line on stderr. Where the NLP finds no certified plan at a switch it "
        "flies a certified fallback, warns and counts it (the fallbacks row)."))
    p.add_argument("scenario", nargs="?", default="paper-simulation",
                   help="a TOML file or a built-in name (default: paper-simulation)")
    p.add_argument("--version", action="version", version=f"optimize (dwellplan) {_version()}")
    p.add_argument("--list-scenarios", action="store_true", help="list the built-in scenarios")
    p.add_argument("--show-scenario", action="store_true",
                   help="print the resolved scenario as TOML (units in comments) and exit")
    p.add_argument("--scenario-reference", action="store_true",
                   help="print the reference of every scenario key (docs/scenario-reference.md: "
                        "type, unit, default, allowed values, readers, meaning) and exit")
    p.add_argument("--design", choices=("nlp", "smootherstep", "both"), default="both",
                   help="the NLP design, the paper's smootherstep design, or both (default)")
    p.add_argument("--out", type=Path, default=None, metavar="DIR",
                   help="folder for plan-*.json, reference-*.csv, report.json and figures "
                        "(default: none; nothing is written without --out or --report)")
    p.add_argument("--report", type=Path, default=None, metavar="FILE",
                   help="write report.json here too (default: none)")
    p.add_argument("--duration", type=float, default=None, metavar="SECONDS",
                   help="mission time (s) of each run (default: the scenario's "
                        "simulation.duration, 30 s for paper-simulation)")
    p.add_argument("--seed", type=int, default=None,
                   help="first seed (default: the scenario's simulation.seed, 0)")
    p.add_argument("--runs", type=int, default=None,
                   help="closed-loop runs per design, seeds SEED to SEED + RUNS - 1 (default: "
                        "the scenario's simulation.runs, 5 for paper-simulation)")
    p.add_argument("--disturbance", choices=DISTURBANCE_KINDS,
                   default=None, help="override the scenario's disturbance process (default: "
                                      "the scenario's disturbance.kind, uniform)")
    p.add_argument("--transitions", choices=TRANSITIONS + tuple(DEPRECATED_TRANSITIONS),
                   default=None, metavar="{" + ",".join(TRANSITIONS) + "}",
                   help="the NLP's family (default: paper-blends on a static disk and a "
                        "circle path, optimal on any other region or path, moving ones too): "
                        "paper-blends, the paper's smootherstep blends (like for like; the old "
                        "spelling 'smootherstep' is deprecated); "
                        "quintic blends with free end slopes (keep their speed through the "
                        "exit switch); free: the return in two blends through a via point, "
                        "entering F at speed and braking inside; or optimal: the exit, the "
                        "return and the motion inside F optimised as trajectories in the plane "
                        "(any region and path)")
    p.add_argument("--remeasure", type=_seconds, default=None, metavar="SECONDS",
                   help="with --transitions free or optimal: while the reference holds inside "
                        "F, measure "
                        "the errors again every SECONDS (0.01 to 10) and replan the rest of the "
                        "stable phase")
    p.add_argument("--tolerance", type=float, default=None, metavar="METRES",
                   help="distance to the path that counts as tracking it, for the tracked "
                        "shares and the tracked objective (design.tolerance, default 0.1)")
    p.add_argument("--objective", choices=("on-path", "tracked"), default=None,
                   help="what the NLP maximises: the reference's time on the path (on-path, "
                        "default) or the tracked time, on the path with the position error "
                        "within the tolerance by the error model (tracked)")
    p.add_argument("--error-model", choices=("learned", "worst-case"), default=None,
                   help="the tracked objective's model of the position error outside F: a "
                        "drift rate learned at each re-entry into F (learned, default), or the "
                        "worst-case bound (design.error_model); the certificate always uses the "
                        "worst case")
    p.add_argument("--codegen", type=Path, default=None, metavar="DIR",
                   help="write the C of the NLP's online fast path for the scenario (the KKT "
                        "system of each replanning program, with --transitions) and build it "
                        "into DIR, then exit")
    p.add_argument("--no-figures", action="store_true", help="skip the PNG figures")
    p.add_argument("--verbose", action="store_true",
                   help="progress, IPOPT's output, and the traceback of an internal error")
    # -- distributed runs and sweeps (sim.distributed, dwellplan.sweep; see _distributed) --
    p.add_argument("--sweep", type=Path, default=None, metavar="FILE",
                   help="run the grid of a sweep file (TOML: scenario fields and NLP options, "
                        "times seeds); writes <FILE stem>.csv and .png to --out (default: the "
                        "current folder)")
    p.add_argument("--workers", type=_worker_count, default=None, metavar="N",
                   help="run the closed loops on a local cluster of N worker processes "
                        "(default: in this process)")
    p.add_argument("--scheduler", default=None, metavar="ADDRESS",
                   help="run the closed loops on a running dask scheduler (tcp://host:port; "
                        "start one with 'dask scheduler' and workers with 'dask worker "
                        "ADDRESS')")
    return p


def _version() -> str:
    from dwellplan import __version__

    return __version__


def _first_sentence(doc) -> str:
    r"""The first sentence of a docstring, on one line (up to its first ". " or "; ", or its
    first paragraph), without reStructuredText's double backquotes.

    Examples
    --------
    >>> _first_sentence("A rounded box (3 x 2 m)\n    and a route; more.\n\n    Details.")
    'A rounded box (3 x 2 m) and a route.'
    >>> _first_sentence("A drift ``f = omega x``: ``c = omega``.")
    'A drift f = omega x: c = omega.'
    """
    para = " ".join((doc or "").strip().split("\n\n")[0].split()).replace("``", "")
    for stop in (". ", "; "):
        if stop in para:
            para = para[:para.index(stop)]
    return para.rstrip(".;") + "."


def _seconds(text: str) -> float:
    """``--remeasure``: a time from 0.01 to 10 s."""
    try:
        value = float(text)
    except ValueError:
        value = math.nan
    if not 0.01 <= value <= 10:
        raise argparse.ArgumentTypeError(f"{text!r}: allowed: a time from 0.01 to 10 s (omit "
                                         f"--remeasure for no checkpoints)")
    return value


def _one_line(text) -> str:
    return " ".join(str(text).split())


def _fail(code: int, message: str) -> int:
    print(f"optimize: {_one_line(message)}", file=sys.stderr)
    return code


class _InputError(Exception):
    """Bad input found by the command itself (exit 2)."""


def _writable_target(path: Path, what: str, *, folder: bool) -> None:
    """Refuse an output path that cannot be written, before anything runs."""
    if path.exists():
        if folder and not path.is_dir():
            raise _InputError(f"{what} {str(path)!r}: exists and is not a folder")
        if not folder and path.is_dir():
            raise _InputError(f"{what} {str(path)!r}: is a folder; give a file name")
        where = path if folder else path.parent
    else:
        where = next((d for d in path.parents if d.exists()), Path("."))
        if not where.is_dir():
            raise _InputError(f"{what} {str(path)!r}: {str(where)!r} is not a folder")
    if not os.access(where, os.W_OK | os.X_OK):
        raise _InputError(f"{what} {str(path)!r}: {str(where)!r} is not writable")


@contextlib.contextmanager
def _both(a, b):
    with a, b:
        yield


def main(argv=None) -> int:
    """Run the command; returns the exit status.

    0 done; 1 a bug (one line, the traceback with ``--verbose``); 2 bad input or an
    infeasible scenario; 3 a solver failure. Errors are one line on stderr. The NLP runs
    with ``on_failure="fallback"`` (:mod:`planner.nlp.fallback`): a part of it that neither
    design certifies (a closed loop with nothing certified to fly at a switch, an offline
    plan) exits 2 (infeasible) or 3 (solver) after the parts that finished are written;
    any other error writes nothing.
    """
    from .threads import one_blas_thread

    one_blas_thread()       # before numpy and CasADi load: their arrays here are small
    try:
        args = _parser().parse_args(argv)
    except SystemExit as exc:  # --help (0) or a usage error (2, one line already printed)
        return exc.code if isinstance(exc.code, int) else EXIT_INPUT
    try:
        return _run(args)
    except KeyboardInterrupt:
        return _fail(130, "interrupted; nothing written")
    except Exception as exc:  # a bug: say so in one line
        if args.verbose:
            traceback.print_exc()
        where = ("see the traceback above" if args.verbose
                 else "rerun with --verbose for the traceback")
        return _fail(EXIT_BUG, f"internal error: {type(exc).__name__}: {_one_line(exc)} "
                               f"(a bug; {where}); nothing written")


def _run(args, client=None) -> int:
    from planner.policy import PlanningError
    from planner.problem import as_problem
    from planner.scenario import BUILTIN_SCENARIOS, ScenarioError, load_scenario, scenario_to_toml

    if args.transitions in DEPRECATED_TRANSITIONS:
        new = DEPRECATED_TRANSITIONS[args.transitions]
        print(f"optimize: warning: --transitions {args.transitions} is deprecated: use "
              f"--transitions {new} (the same family; 'smootherstep' names the paper's "
              f"design, --design smootherstep)", file=sys.stderr)
        args.transitions = new
    if args.scenario_reference:
        from planner.scenario import scenario_reference

        sys.stdout.write(scenario_reference())
        return EXIT_OK
    if args.list_scenarios:
        for name, make in BUILTIN_SCENARIOS.items():
            print(f"{name:20s} {_first_sentence(make.__doc__)}")
        return EXIT_OK
    if client is None and (args.sweep is not None or args.workers is not None
                           or args.scheduler is not None):
        return _distributed(args)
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
            sc = sc.replace({f"simulation.{k}": v for k, v in sim.items()})
        if args.tolerance is not None:
            sc = sc.replace({"design.tolerance": args.tolerance})
        if args.objective is not None:
            sc = sc.replace({"design.objective": args.objective})
        if args.error_model is not None:
            sc = sc.replace({"design.error_model": args.error_model})
        refusal = args.disturbance and as_problem(sc).disturbance_error(args.disturbance)
        if refusal:
            raise ScenarioError(f"--disturbance {args.disturbance}: {refusal}")
    except ScenarioError as exc:
        return _fail(EXIT_INPUT, str(exc))
    if args.show_scenario:
        sys.stdout.write(scenario_to_toml(sc))
        return EXIT_OK
    from planner.nlp import NlpOptions

    if args.transitions is None:      # the geometry's family: optimal off the disk and circle
        args.transitions = as_problem(sc).default_transitions
    try:
        if args.out is not None:
            _writable_target(args.out, "--out", folder=True)
        if args.report is not None:
            _writable_target(args.report, "--report", folder=False)
        if args.remeasure is not None and args.transitions not in ("free", "optimal"):
            raise _InputError("--remeasure needs --transitions free or optimal (checkpoints cut "
                              "a stable phase where the reference holds at rest)")
        options = NlpOptions(transitions=args.transitions, remeasure=args.remeasure,
                             on_failure="fallback",
                             solver_options=({"ipopt.print_level": 5, "print_time": True}
                                             if args.verbose else {}))
        if args.codegen is not None:
            _writable_target(args.codegen, "--codegen", folder=True)
    except _InputError as exc:
        return _fail(EXIT_INPUT, str(exc))
    if args.codegen is not None:
        return _codegen(sc, options, args.codegen)

    import matplotlib

    matplotlib.use("Agg")    # the command draws only into files
    from planner.nlp.fallback import FallbackWarning
    from sim.closed_loop import SimulationError

    from .report import compare, thin_margins, write_outputs

    designs = ("nlp", "smootherstep") if args.design == "both" else (args.design,)
    skipped = []
    pb = as_problem(sc)
    why = pb.family_error(args.transitions)
    if "nlp" in designs and why is not None:
        if designs == ("nlp",):
            return _fail(EXIT_INPUT, f"--design nlp: {why}; run --design smootherstep")
        designs = tuple(d for d in designs if d != "nlp")
        skipped.append(f"skipped the NLP design: {why}")
    progress = (lambda m: print(f"optimize: {m}", file=sys.stderr)) if args.verbose else None
    # the solver's own messages (CasADi warnings, IPOPT) only with --verbose
    chatter = io.StringIO()
    quiet = (contextlib.nullcontext() if args.verbose else
             _both(contextlib.redirect_stdout(chatter), contextlib.redirect_stderr(chatter)))
    from sim.progress import progress_to

    with warnings.catch_warnings(record=True) as caught, progress_to(sys.stderr):
        warnings.simplefilter("default")
        try:
            with quiet:
                cmp = compare(sc, designs, disturbance=args.disturbance, progress=progress,
                              options=options, client=client)
        except PlanningError as exc:
            if exc.kind == "infeasible":
                return _fail(EXIT_INPUT, f"infeasible scenario: {exc}; nothing written")
            return _fail(EXIT_SOLVER, f"solver failure: {exc}; nothing written")
        except SimulationError as exc:
            return _fail(EXIT_INPUT, f"{exc}; nothing written")
        except ScenarioError as exc:
            return _fail(EXIT_INPUT, f"{exc}; nothing written")
        # everything printed after the writing is made before it: a bug here writes nothing
        notes = skipped + _fallback_notes(cmp, caught) + [
            f"{w.category.__name__}: {w.message}" for w in caught
            if not issubclass(w.category, FallbackWarning)]
        said = chatter.getvalue().splitlines()
        if said:
            notes.append(f"the solver printed {len(said)} line(s) of messages (for example "
                         f"{said[0][:120]!r}); --verbose shows them")
        for p in cmp.plans.values():
            notes += thin_margins(p)
        if cmp.failures and not cmp.figures and not cmp.plans:     # nothing finished
            part, exc = next(iter(cmp.failures.items()))
            if exc.kind == "infeasible":
                return _fail(EXIT_INPUT, f"infeasible scenario: {exc}; nothing written")
            return _fail(EXIT_SOLVER, f"solver failure: {exc}; nothing written")
        table = _table(sc, cmp)
        try:
            out = write_outputs(cmp, args.out, args.report, figures_too=not args.no_figures)
        except OSError as exc:
            return _fail(EXIT_INPUT, f"cannot write the outputs: {exc}; nothing written")
    for note in dict.fromkeys(notes):  # unique, in order
        print(f"optimize: warning: {_one_line(note)}", file=sys.stderr)
    print(table)
    for path in out:
        print(f"wrote {path}")
    if cmp.failures:      # what finished is written; the part that did not is the error
        part, exc = next(iter(cmp.failures.items()))
        what = "infeasible scenario" if exc.kind == "infeasible" else "solver failure"
        kept = "the rest written" if out else "nothing else to write without --out or --report"
        return _fail(EXIT_INPUT if exc.kind == "infeasible" else EXIT_SOLVER,
                     f"{what}: {part}: {exc}; {kept}")
    return EXIT_OK


def _fallback_notes(cmp, caught) -> list:
    """One line for the NLP's fallbacks (:mod:`planner.nlp.fallback`): how many switches, in
    how many runs, by which fallback, and the first one's warning."""
    from planner.nlp.fallback import FallbackWarning

    said = [w for w in caught if issubclass(w.category, FallbackWarning)]
    per = cmp.per_run.get("nlp", [])
    total = sum(f.fallbacks for f in per)
    if not said and not total:
        return []
    rungs = {}
    for lg in cmp.logs.get("nlp", []):
        for fb in lg.policy.fallbacks:
            rung = getattr(fb, "rung", "paper")
            rungs[rung] = rungs.get(rung, 0) + 1
    how = ", ".join(f"{k} {v}" for k, v in rungs.items())
    first = f"; first: {said[0].message}" if said else ""
    where = (f"in {sum(1 for f in per if f.fallbacks)} of {len(per)} run(s)" if per else
             "before its closed loop stopped")     # no figures: the warnings count them
    total = total if per else len(said)
    how = f"{how}; the 'fallbacks' row" if per else "no figures"
    return [f"the NLP found no certified plan at {total} switch(es) {where} and flew a "
            f"certified fallback there ({how}; a safety net, not a result){first}"]


# -- distributed runs and sweeps -------------------------------------------------------------

SWEEP_FLAGS = ("sweep", "workers", "scheduler", "out", "no_figures", "verbose", "scenario")
"""The options that go with ``--sweep`` (the sweep file sets the rest)."""


def _worker_count(text: str) -> int:
    """``--workers``: an integer from 1 to 1024."""
    try:
        value = int(text)
    except ValueError:
        value = 0
    if not 1 <= value <= 1024:
        raise argparse.ArgumentTypeError(f"{text!r}: allowed: a number of worker processes "
                                         f"from 1 to 1024")
    return value


def _distributed(args) -> int:
    """``--sweep``, ``--workers``, ``--scheduler``: check the input, reach the cluster, then
    run the sweep or the comparison on it. Bad input and an unreachable scheduler exit 2, a
    cluster lost on the way 3; nothing is written unless everything succeeds."""
    from planner.scenario import ScenarioError
    from sim.distributed import ClusterError, connect

    where = (f"--scheduler {args.scheduler}" if args.scheduler is not None
             else f"--workers {args.workers}")
    try:
        if args.workers is not None and args.scheduler is not None:
            raise _InputError("--workers and --scheduler: give one (a local cluster of N "
                              "worker processes, or the address of a running scheduler)")
        spec = _sweep_spec(args) if args.sweep is not None else None
        if spec is not None:
            _writable_target(args.out or Path("."), "--out", folder=True)
    except (_InputError, ScenarioError) as exc:
        return _fail(EXIT_INPUT, str(exc))
    with contextlib.ExitStack() as stack:
        try:
            client = stack.enter_context(connect(args.scheduler, workers=args.workers))
        except ClusterError as exc:
            return _fail(EXIT_INPUT, f"{where}: {exc}; nothing written")
        try:
            if spec is None:
                return _run(args, client=client)
            return _write_sweep(args, spec, client)
        except ClusterError as exc:
            return _fail(EXIT_SOLVER, f"{where}: {exc}; nothing written")


def _sweep_spec(args):
    """The sweep file, checked; the command's options that the file sets are refused."""
    from dwellplan.sweep import load_sweep

    defaults = vars(_parser().parse_args([]))
    for key, value in vars(args).items():
        if key not in SWEEP_FLAGS and value != defaults.get(key):
            flag = "--" + key.replace("_", "-")
            raise _InputError(f"{flag}: not with --sweep (the sweep file sets the designs, "
                              f"seeds, duration, disturbance and NLP options)")
    given = args.scenario if args.scenario != defaults["scenario"] else None
    return load_sweep(args.sweep, scenario=given)


def _write_sweep(args, spec, client) -> int:
    """Run the sweep; print its rows; write ``<name>.csv`` (and ``.png``), all or nothing."""
    from .report import write_files
    from .sweep import sweep

    out = args.out or Path(".")
    if args.verbose:
        where = (f"{sum(client.nthreads().values())} worker threads" if client is not None
                 else "this process")
        print(f"optimize: sweep {spec.name}: {len(spec.points)} rows x {len(spec.seeds)} seeds "
              f"= {spec.runs} runs on {where}", file=sys.stderr)
    res = sweep(spec, client=client)
    files = {out / f"{spec.name}.csv": res.csv().encode()}
    if not args.no_figures:
        files[out / f"{spec.name}.png"] = res.figure_png()
    try:
        written = write_files(files)
    except OSError as exc:
        return _fail(EXIT_INPUT, f"cannot write the outputs: {exc}; nothing written")
    if res.failures:
        first = next(r for r in res.rows if r.stats.failures)
        print(f"optimize: warning: {res.failures} of {spec.runs} runs failed (first: "
              f"{first.point.label()}: {_one_line(first.stats.failed[0])}); see the failed "
              f"column of {out / (spec.name + '.csv')}", file=sys.stderr)
    print(res.summary())
    for path in written:
        print(f"wrote {path}")
    return EXIT_OK


def _codegen(sc, options, directory: Path) -> int:
    """``--codegen DIR``: the C of the online programs' fast path, written and built."""
    from planner.ccode import CompilerError
    from planner.nlp import ExcursionProgram
    from planner.problem import as_problem

    pb = as_problem(sc)
    if not pb.nlp_geometry:
        return _fail(EXIT_INPUT, f"--codegen: the NLP design handles a disk region and a "
                                 f"circle path for now; this scenario has {pb.geometry_words}")
    H = pb.design.horizon
    patterns = ["S" + "XS" * H, "XS" * H] + (["R" + "XS" * H] if options.transitions == "free"
                                             else [])
    written = []
    try:
        for pattern in patterns:
            written += ExcursionProgram(pb, pattern, options).export_c(directory)
    except CompilerError as exc:
        for path in written:          # nothing half-written
            path.unlink(missing_ok=True)
        return _fail(EXIT_INPUT, f"--codegen: {exc}; nothing written")
    for path in written:
        print(f"wrote {path}")
    return EXIT_OK


def _table(sc, cmp) -> str:
    """The summary printed on stdout."""
    from .report import beyond_limits

    rep = cmp.report()
    names = list(rep["designs"])
    rows = ["on_path_share", "tracked_share", "certified_tracked_share", "avg_max_dwell_s",
            "avg_min_dwell_s", "out_in_ratio", "crossings_per_cycle", "max_V", "violations",
            "fallbacks", "peak_speed", "peak_accel", "solve_ms_median", "solve_ms_p95"]
    lines = [f"{sc.name}: {len(cmp.seeds)} runs, disturbance {cmp.disturbance}, tolerance "
             f"{sc.design.tolerance:g} m, objective {sc.design.objective}"
             + (f" ({sc.design.error_model} error model)" if sc.design.objective == "tracked"
                else ""),
             f"{'figure':24s}" + "".join(f"{n:>14s}" for n in names)
             if names else "no closed-loop figures"]
    k = sc.constants
    if not sc.system.linear or "exact" not in (k.c_source, k.mu_source):
        lines.insert(1, f"drift {sc.system.drift if isinstance(sc.system.drift, str) else 'python'}"
                        f": c = {k.c:.4g} ({k.c_source}), mu = {k.mu:.4g} ({k.mu_source}), "
                        f"tight growth {sc.bounds.growth}")
    for r in rows if names else []:      # (no closed loop finished: no figures)
        lines.append(f"{r:24s}" + "".join(f"{rep['designs'][n][r]:14.4g}" for n in names))
    if rep["nlp_transitions"] is not None:
        lines.append(f"nlp transitions: {rep['nlp_transitions']}")
    if rep.get("nlp_over_smootherstep_on_path"):
        lines.append(f"nlp / smootherstep on-path share: "
                     f"{rep['nlp_over_smootherstep_on_path']:.3f}")
    for n in names:     # a design beyond the scenario's limits: its shares are not comparable
        beyond = beyond_limits(rep["designs"][n]["peak_speed"], rep["designs"][n]["peak_accel"],
                               sc.limits)
        if beyond:
            lines.append(f"{n} flew beyond the scenario's limits in closed loop ({beyond}): "
                         f"its shares are not comparable with a design's within them")
    for name, off in rep["offline"].items():
        instead = (f" (the {off['replaced_by']} design's plan in place of the NLP's, which "
                   f"failed: see report.json)" if "replaced_by" in off else "")
        lines.append(f"offline {name} plan{instead}: certified={off['certified']}, planned "
                     f"on-path share {off['on_path_share_planned']:.3f}, adversarial "
                     f"closed-loop violations {off['closed_loop_adversarial']['violations']}")
    for part in rep.get("failures", {}):
        lines.append(f"{part}: did not complete (the error below)")
    return "\n".join(lines)


if __name__ == "__main__":  # pragma: no cover
    sys.exit(main())
