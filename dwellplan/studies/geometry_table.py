"""The README's geometry table: each built-in scenario through the ``optimize`` command, one row.

Run ``python -m dwellplan.studies.geometry_table [--runs 5] [--duration 30] [NAMES...]``. For
each scenario it runs the user's command ``optimize NAME --runs R --duration D --no-figures
--report FILE`` in a process of its own, so that the CPU time of a row is that command's
(user + system, its child processes included), reads the ``report.json`` it wrote and prints
one Markdown row per scenario, then the total CPU time of the commands.
"""

from __future__ import annotations

import argparse
import json
import math
import resource
import subprocess
import sys
import tempfile
from dataclasses import dataclass
from pathlib import Path

from .tables import format_value, markdown_table

__all__ = ["CommandRow", "optimize_command", "command_row", "command_table", "table_markdown",
           "COLUMNS", "main"]

COLUMNS = ("scenario", "NLP family", "NLP on-path / tracked share",
           "paper design on-path / tracked share", "on-path ratio",
           "violations NLP / paper", "NLP fallbacks", "NLP solve median / p95 (ms)",
           "offline NLP plan certified", "exit", "command CPU (s)")
"""The columns of :func:`table_markdown`, in order."""

EXIT_INPUT = 2


@dataclass(frozen=True)
class CommandRow:
    """One scenario's row: what its ``optimize`` command reported and what it cost.

    The figures are ``report.json``'s ``designs`` (the runs combined as
    :func:`sim.metrics.average`: the solve times pooled); ``nan`` (``None`` for the counts and
    the flags) where the command wrote no report or the design has no figures in it.

    Attributes
    ----------
    scenario : str
    command : str
        The command line that ran (``optimize NAME ...``; run as ``python -m dwellplan``).
    exit_status : int
        Its exit status: 0 done, 2 bad input or infeasible, 3 a solver failure, 1 a bug.
    cpu_s : float
        Its CPU time, user + system, its own child processes included (s).
    nlp_transitions : str or None
        The NLP's family that ran (``report.json``'s ``nlp_transitions``).
    nlp_on_path_share, nlp_tracked_share : float
        The NLP's on-path share and tracked share (the vehicle within ``design.tolerance`` of
        the path).
    paper_on_path_share, paper_tracked_share : float
        The same of the paper's design (``smootherstep``).
    on_path_ratio : float
        NLP on-path share over the paper design's (``nlp_over_smootherstep_on_path``).
    nlp_violations, paper_violations : int or None
        Violations of the guarantees, summed over the runs.
    nlp_fallbacks : int or None
        Switches at which the NLP flew a certified fallback, summed over the runs.
    nlp_solve_ms_median, nlp_solve_ms_p95 : float
        Median and 95th percentile of the NLP's planning solves over all the runs (ms).
    offline_certified : bool or None
        Whether the offline NLP plan in the output passed its certificate (``None``: no
        offline NLP plan in the report).
    offline_replaced : bool
        The NLP's offline plan failed and the paper design's stands in its place
        (``replaced_by``); ``offline_certified`` is then that plan's.
    message : str
        The command's last line on stderr where it did not exit 0 (its error), else ``""``.
    """

    scenario: str
    command: str
    exit_status: int
    cpu_s: float
    nlp_transitions: str | None = None
    nlp_on_path_share: float = math.nan
    nlp_tracked_share: float = math.nan
    paper_on_path_share: float = math.nan
    paper_tracked_share: float = math.nan
    on_path_ratio: float = math.nan
    nlp_violations: int | None = None
    paper_violations: int | None = None
    nlp_fallbacks: int | None = None
    nlp_solve_ms_median: float = math.nan
    nlp_solve_ms_p95: float = math.nan
    offline_certified: bool | None = None
    offline_replaced: bool = False
    message: str = ""

    def cells(self) -> dict:
        """The row as :data:`COLUMNS` -> text: shares to 3 decimals, other numbers to 3
        significant digits (solve times of 1 s and more in whole ms), ``-`` where missing.

        Examples
        --------
        >>> row = CommandRow("convoy", "optimize convoy", 0, 40.46, nlp_solve_ms_median=281.4,
        ...                  nlp_solve_ms_p95=1637.2, nlp_on_path_share=0.39412)
        >>> c = row.cells()
        >>> c["NLP solve median / p95 (ms)"], c["NLP on-path / tracked share"], c["exit"]
        ('281 / 1637', '0.394 / -', '0')
        """
        pair = lambda a, b: f"{format_value(a)} / {format_value(b)}"  # noqa: E731
        share = lambda v: "-" if not math.isfinite(v) else f"{v:.3f}"  # noqa: E731
        ms = lambda v: (format_value(v) if not math.isfinite(v) or v < 1e3  # noqa: E731
                        else f"{v:.0f}")
        if self.offline_certified is None:
            offline = "-"
        elif self.offline_replaced:
            offline = (f"no: the paper design's plan in its place "
                       f"({'certified' if self.offline_certified else 'not certified'})")
        else:
            offline = format_value(self.offline_certified)
        return dict(zip(COLUMNS, (
            self.scenario, self.nlp_transitions or "-",
            f"{share(self.nlp_on_path_share)} / {share(self.nlp_tracked_share)}",
            f"{share(self.paper_on_path_share)} / {share(self.paper_tracked_share)}",
            format_value(self.on_path_ratio),
            pair(self.nlp_violations, self.paper_violations),
            format_value(self.nlp_fallbacks),
            f"{ms(self.nlp_solve_ms_median)} / {ms(self.nlp_solve_ms_p95)}",
            offline,
            str(self.exit_status) if self.exit_status == 0 else f"{self.exit_status} (below)",
            f"{self.cpu_s:.1f}")))


def optimize_command(name: str, runs: int, duration: float | None, report: Path | str) -> list:
    """The arguments of ``optimize`` for one row (after the command's name).

    Examples
    --------
    >>> optimize_command("convoy", 5, 30.0, "r.json")
    ['convoy', '--runs', '5', '--duration', '30', '--no-figures', '--report', 'r.json']
    """
    args = [str(name), "--runs", str(int(runs))]
    if duration is not None:
        args += ["--duration", f"{float(duration):g}"]
    return args + ["--no-figures", "--report", str(report)]


def _cpu_children() -> float:
    use = resource.getrusage(resource.RUSAGE_CHILDREN)
    return use.ru_utime + use.ru_stime


def command_row(name: str, *, runs: int = 5, duration: float | None = 30.0,
                report: Path | str | None = None) -> CommandRow:
    """Run ``optimize NAME --runs R --duration D --no-figures --report FILE`` in a process of
    its own and make its row from the report it wrote.

    The CPU time is the difference of ``resource.getrusage(RUSAGE_CHILDREN)`` (user + system)
    across the command: this process's waited-for children, so the command and the worker
    processes it waited for, not this process. A command that fails (exit 2 or 3) gives a row
    with its exit status and its error line, and whatever figures its report holds.

    Parameters
    ----------
    name : str
        A built-in scenario's name or a scenario file.
    runs : int
        ``--runs``: seeds 0 to ``runs - 1``.
    duration : float or None
        ``--duration`` (s); ``None`` leaves the scenario's own.
    report : path, optional
        Where the command writes its ``report.json`` (default: a temporary file, removed).

    Returns
    -------
    CommandRow
    """
    with tempfile.TemporaryDirectory(prefix="geometry-table-") as tmp:
        report = Path(tmp) / "report.json" if report is None else Path(report)
        report.unlink(missing_ok=True)       # a report left from before is not this command's
        args = optimize_command(name, runs, duration, report)
        shown = " ".join(["optimize"] + optimize_command(name, runs, duration, "r.json"))
        before = _cpu_children()
        done = subprocess.run([sys.executable, "-m", "dwellplan", *args], capture_output=True,
                              text=True, check=False)
        cpu = _cpu_children() - before
        rep = json.loads(report.read_text(encoding="utf-8")) if report.is_file() else None
    said = [line for line in done.stderr.splitlines() if line.strip()]
    message = said[-1] if done.returncode != 0 and said else ""
    if done.returncode != 0 and not said:
        message = f"exit {done.returncode} with nothing on stderr"
    return _row(name, shown, done.returncode, cpu, rep, message)


def _row(name, command, status, cpu, rep, message) -> CommandRow:
    """A :class:`CommandRow` from a command's ``report.json`` (``None``: none written)."""
    if rep is None:
        return CommandRow(name, command, status, cpu, message=message)
    designs = rep.get("designs", {})
    nlp, paper = designs.get("nlp", {}), designs.get("smootherstep", {})
    offline = rep.get("offline", {}).get("nlp")
    ratio = rep.get("nlp_over_smootherstep_on_path")
    nan = math.nan
    return CommandRow(
        name, command, status, cpu, nlp_transitions=rep.get("nlp_transitions"),
        nlp_on_path_share=nlp.get("on_path_share", nan),
        nlp_tracked_share=nlp.get("tracked_share", nan),
        paper_on_path_share=paper.get("on_path_share", nan),
        paper_tracked_share=paper.get("tracked_share", nan),
        on_path_ratio=nan if ratio is None else float(ratio),
        nlp_violations=nlp.get("violations"), paper_violations=paper.get("violations"),
        nlp_fallbacks=nlp.get("fallbacks"),
        nlp_solve_ms_median=nlp.get("solve_ms_median", nan),
        nlp_solve_ms_p95=nlp.get("solve_ms_p95", nan),
        offline_certified=None if offline is None else bool(offline["certified"]),
        offline_replaced=offline is not None and "replaced_by" in offline,
        message=message)


def command_table(names=None, *, runs: int = 5, duration: float | None = 30.0,
                  progress=None) -> list:
    """:func:`command_row` for each scenario, one after the other.

    Parameters
    ----------
    names : sequence of str, optional
        Default: every built-in scenario, in :data:`~planner.scenario.BUILTIN_SCENARIOS`
        order.
    runs, duration
        As :func:`command_row`.
    progress : callable, optional
        Called with each :class:`CommandRow` as it is done.

    Returns
    -------
    list of CommandRow

    Examples
    --------
    One scenario, one run of a 3 s mission (about 10 s of CPU; in 2 s the paper design never
    reaches the path, and the ratio is undefined):

    >>> row, = command_table(["paper-simulation"], runs=1, duration=3.0)
    >>> row.exit_status, row.nlp_transitions, row.cpu_s > 0
    (0, 'paper-blends', True)
    >>> row.nlp_solve_ms_median <= row.nlp_solve_ms_p95
    True
    """
    from planner.scenario import BUILTIN_SCENARIOS

    rows = []
    for name in (list(BUILTIN_SCENARIOS) if names is None else list(names)):
        rows.append(command_row(name, runs=runs, duration=duration))
        if progress is not None:
            progress(rows[-1])
    return rows


def table_markdown(rows) -> str:
    """The rows as a Markdown table (:data:`COLUMNS`), then one line per command that did not
    exit 0 with its error, then the commands' total CPU time.

    Examples
    --------
    >>> rows = [CommandRow("convoy", "optimize convoy", 3, 12.34,
    ...                    message="optimize: solver failure: ...")]
    >>> print("\\n".join(table_markdown(rows).splitlines()[2:]))
    | convoy | - | - / - | - / - | - | - / - | - | - / - | - | 3 (below) | 12.3 |
    <BLANKLINE>
    - convoy: exit 3: optimize: solver failure: ...
    <BLANKLINE>
    Total CPU of the commands: 12.3 s.
    """
    rows = list(rows)
    text = markdown_table([r.cells() for r in rows], list(COLUMNS))
    failed = [f"- {r.scenario}: exit {r.exit_status}: {r.message}" for r in rows
              if r.exit_status != 0]
    if failed:
        text += "\n\n" + "\n".join(failed)
    return text + f"\n\nTotal CPU of the commands: {sum(r.cpu_s for r in rows):.1f} s."


class _Parser(argparse.ArgumentParser):
    def error(self, message):  # one line, exit 2
        self.exit(EXIT_INPUT, f"geometry_table: error: {message} (see --help)\n")


def _positive_int(text: str) -> int:
    try:
        value = int(text)
    except ValueError:
        value = 0
    if value < 1:
        raise argparse.ArgumentTypeError(f"{text!r}: allowed: a whole number of runs, 1 or more")
    return value


def _positive_float(text: str) -> float:
    try:
        value = float(text)
    except ValueError:
        value = math.nan
    if not (math.isfinite(value) and value > 0):
        raise argparse.ArgumentTypeError(f"{text!r}: allowed: a mission time in seconds, > 0")
    return value


def main(argv=None) -> int:
    """``python -m dwellplan.studies.geometry_table``: print the table; returns 0, or 2 for bad
    input (one line). A scenario whose command fails is a row saying so, not an error."""
    from planner.scenario import BUILTIN_SCENARIOS

    p = _Parser(prog="python -m dwellplan.studies.geometry_table",
                description="Every built-in scenario (or NAMES) through `optimize NAME --runs R "
                            "--duration D --no-figures --report FILE`, one Markdown row each, "
                            "with the command's CPU time.")
    p.add_argument("names", nargs="*", metavar="NAME",
                   help="built-in scenarios or scenario files (default: every built-in)")
    p.add_argument("--runs", type=_positive_int, default=5, help="runs per design (default 5)")
    p.add_argument("--duration", type=_positive_float, default=30.0,
                   help="mission time (s, default 30)")
    try:
        args = p.parse_args(argv)
    except SystemExit as exc:
        return exc.code if isinstance(exc.code, int) else EXIT_INPUT
    for name in args.names:
        if name not in BUILTIN_SCENARIOS and not Path(name).is_file():
            print(f"geometry_table: error: NAME {name!r}: allowed: a built-in scenario "
                  f"({', '.join(BUILTIN_SCENARIOS)}) or a scenario file", file=sys.stderr)
            return EXIT_INPUT
    names = args.names or list(BUILTIN_SCENARIOS)
    shown = " ".join(["optimize", "NAME"] + optimize_command("", args.runs, args.duration,
                                                             "r.json")[1:])
    print(f"`{shown}`, for {', '.join(names)}:\n", flush=True)
    note = lambda r: print(f"geometry_table: {r.scenario}: exit {r.exit_status}, "  # noqa: E731
                           f"{r.cpu_s:.1f} s CPU", file=sys.stderr, flush=True)
    rows = command_table(names, runs=args.runs, duration=args.duration, progress=note)
    print(table_markdown(rows))
    return 0


if __name__ == "__main__":  # pragma: no cover
    sys.exit(main())
