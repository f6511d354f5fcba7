"""Closed-loop runs on a dask.distributed cluster: jobs out, figures back, reduced as they arrive.

The unit of work is :func:`sim.jobs.run_job`, a pure function of a :class:`~sim.jobs.Job`
(data: scenario text, design, seeds). :func:`run_jobs` runs jobs in this process (no client)
or submits them to a cluster (a :class:`distributed.Client`, or a scheduler's address), a
bounded number at a time, with ``retries``: a job whose worker dies is run again elsewhere
(the scheduler reschedules it), a job that raised is retried. Results come back as figures
(:class:`~sim.metrics.RunFigures`, never logs) in the order they complete
(:func:`distributed.as_completed`). :func:`summarize` reduces them as they arrive into
per-group means and spreads, exactly (the sums are exact, so the numbers do not depend on the
order of arrival), so memory stays flat however many runs. A progress bar shows on stderr when
it is a terminal.

Start a cluster with :func:`connect`: ``connect(workers=4)`` starts a local cluster of 4 worker
processes on 127.0.0.1; ``connect("tcp://host:8786")`` joins a running scheduler
(``dask scheduler``, with ``dask worker tcp://host:8786`` on each machine; every worker needs
dwellplan installed).
"""

from __future__ import annotations

import contextlib
import math
import sys
import time
from dataclasses import dataclass, replace
from fractions import Fraction
from itertools import islice

from planner.policy import PlanningError

from .closed_loop import SimulationError
from .jobs import Design, JobResult, RunFailure, jobs_for, run_job
from .metrics import FIGURES, RunFigures
from .progress import progress_bar

__all__ = ["ClusterError", "connect", "spawn_cluster", "run_jobs", "summarize", "FigureStats",
           "batch_size", "montecarlo_figures", "CONNECT_TIMEOUT_S", "RETRIES", "KEPT_FAILURES"]

CONNECT_TIMEOUT_S = 5.0
"""How long :func:`connect` tries to reach a scheduler (s)."""

RETRIES = 3
"""Retries of a job that raised on a worker (a worker that dies is handled by the scheduler,
which runs its jobs again elsewhere)."""

KEPT_FAILURES = 5
"""Failed runs kept per group by :func:`summarize` (those of the smallest seeds); the rest are
counted."""


class ClusterError(RuntimeError):
    """The cluster cannot be reached or was lost; the message is one line.

    Examples
    --------
    >>> issubclass(ClusterError, RuntimeError)
    True
    """


def _one_line(exc) -> str:
    return " ".join(str(exc).split()) or type(exc).__name__


@contextlib.contextmanager
def connect(scheduler: str | None = None, *, workers: int | None = None,
            timeout: float | None = None):
    """A client of a running scheduler, or of a local cluster of worker processes.

    Parameters
    ----------
    scheduler : str, optional
        Address of a running scheduler (``tcp://host:port``).
    workers : int, optional
        Start a local cluster of this many worker processes (one thread each) on 127.0.0.1;
        it stops when the block ends.
    timeout : float, optional
        How long to try to reach the scheduler (s, default :data:`CONNECT_TIMEOUT_S`).

    Yields
    ------
    distributed.Client or None
        ``None`` when neither is given: the runs stay in this process.

    Raises
    ------
    ClusterError
        The scheduler cannot be reached (one line).

    Examples
    --------
    >>> with connect() as client:
    ...     print(client)
    None
    """
    if scheduler is not None and workers is not None:
        raise ValueError("give a scheduler address or a number of workers, not both")
    if scheduler is None and workers is None:
        yield None
        return
    import logging

    from distributed import Client, LocalCluster

    if scheduler is not None:
        timeout = CONNECT_TIMEOUT_S if timeout is None else float(timeout)
        try:
            client = Client(str(scheduler), timeout=timeout, set_as_default=False)
        except (OSError, ValueError, TypeError) as exc:
            raise ClusterError(f"cannot reach the scheduler: {_one_line(exc)}") from None
        try:
            yield client
        finally:
            client.close()
        return
    if isinstance(workers, bool) or not isinstance(workers, int) or workers < 1:
        raise ValueError(f"workers = {workers!r}: allowed: an integer >= 1")
    with LocalCluster(n_workers=workers, threads_per_worker=1, processes=True,
                      host="127.0.0.1", dashboard_address=None,   # no dashboard, and the
                      scheduler_kwargs={"dashboard_address": "127.0.0.1:0"},   # HTTP on any port
                      silence_logs=logging.ERROR) as cluster, \
            Client(cluster, set_as_default=False) as client:
        yield client


@contextlib.contextmanager
def spawn_cluster(workers: int = 2, *, folder=None, timeout: float = 60.0):
    """A scheduler and workers started as their own processes on 127.0.0.1, with the
    commands one runs on separate machines (``dask scheduler``; ``dask worker ADDRESS
    --nworkers N --nthreads 1``); both are stopped when the block ends, also on failure.

    Yields ``(address, pid)``: the scheduler's address and the process id of the ``dask
    worker`` command (its process group holds the workers). Their output goes to
    ``cluster.log`` in ``folder`` (default: a temporary folder).
    """
    import json
    import os
    import signal
    import subprocess
    import tempfile

    from distributed import Client

    own = tempfile.TemporaryDirectory() if folder is None else None
    where = own.name if own is not None else str(folder)
    info = os.path.join(where, "scheduler.json")
    dask = [sys.executable, "-m", "dask"]
    procs = []
    with open(os.path.join(where, "cluster.log"), "wb") as log:
        try:
            procs.append(subprocess.Popen(
                dask + ["scheduler", "--host", "127.0.0.1", "--port", "0", "--no-dashboard",
                        "--dashboard-address", "127.0.0.1:0", "--scheduler-file", info],
                stdout=log, stderr=log, start_new_session=True))
            deadline = time.monotonic() + timeout
            while not (os.path.exists(info) and os.path.getsize(info)):
                if time.monotonic() > deadline or procs[0].poll() is not None:
                    raise ClusterError(f"the scheduler did not start (see {log.name})")
                time.sleep(0.1)
            with open(info, encoding="utf-8") as fh:
                address = json.load(fh)["address"]
            procs.append(subprocess.Popen(
                dask + ["worker", address, "--nworkers", str(int(workers)), "--nthreads", "1",
                        "--no-dashboard", "--death-timeout", str(int(timeout)),
                        "--local-directory", where],
                stdout=log, stderr=log, start_new_session=True))
            with Client(address, timeout=timeout, set_as_default=False) as client:
                client.wait_for_workers(int(workers), timeout=timeout)
            yield address, procs[1].pid
        finally:
            for p in reversed(procs):      # the workers first, then the scheduler
                if p.poll() is None:
                    os.killpg(p.pid, signal.SIGTERM)
            for p in reversed(procs):
                try:
                    p.wait(15)
                except subprocess.TimeoutExpired:
                    os.killpg(p.pid, signal.SIGKILL)
                    p.wait(5)
            if own is not None:
                own.cleanup()


def _threads(client) -> int:
    """Worker threads of the cluster now."""
    return int(sum(client.nthreads().values()))


def batch_size(runs: int, client=None, batch: int = 1000) -> int:
    """Runs per job: ``batch`` in this process (large batches are fastest); on a cluster, small
    enough for two jobs per worker thread (a lost worker costs little), at most ``batch``.

    Examples
    --------
    >>> batch_size(1000), batch_size(10, None, 4)
    (1000, 4)
    """
    if client is None:
        return batch
    return max(1, min(batch, math.ceil(runs / (2 * max(1, _threads(client))))))


def _bar(total: int, progress):
    """Progress over runs (:func:`sim.progress.progress_bar`), or ``None``."""
    return progress_bar(total, "run", "closed-loop runs", progress)


def run_jobs(jobs, *, client=None, retries: int = RETRIES, window: int | None = None,
             progress: bool | None = None):
    """Run jobs here or on a cluster; yields each :class:`~sim.jobs.JobResult` as it completes.

    Parameters
    ----------
    jobs : iterable of Job
    client : distributed.Client or str, optional
        The cluster (a client, or a scheduler's address); ``None``: in this process, in order.
    retries : int
        Retries of a job that raised on a worker (:data:`RETRIES`).
    window : int, optional
        Jobs submitted at a time (default four per worker thread, at least 8): the scheduler
        and this process hold only these, however many jobs there are.
    progress : bool, optional
        A bar over runs on stderr; default: a bar on a terminal, else a line at most every
        :data:`sim.progress.EVERY_S` seconds; ``False``: none.

    Raises
    ------
    ClusterError
        The cluster was lost, or a job killed its workers too often.

    Examples
    --------
    >>> from sim.jobs import Job
    >>> job = Job.of("paper-simulation", Design("smootherstep"), [0], duration=3.0, tag="a")
    >>> [r.tag for r in run_jobs([job, job], progress=False)]
    ['a', 'a']
    """
    jobs = list(jobs)
    bar = _bar(sum(j.runs for j in jobs), progress)
    try:
        if client is None:
            for job in jobs:
                res = run_job(job)
                if bar is not None:
                    bar.update(len(res.seeds))
                yield res
        elif isinstance(client, str):
            with connect(client) as c:
                yield from _on_cluster(c, jobs, retries, window, bar)
        else:
            yield from _on_cluster(client, jobs, retries, window, bar)
    finally:
        if bar is not None:
            bar.close()


def _on_cluster(client, jobs, retries, window, bar):
    from distributed import as_completed
    from distributed.scheduler import KilledWorker

    todo = iter(jobs)
    pending = set()
    fixed = window is not None
    limit, checked = (int(window) if fixed else max(8, 4 * _threads(client))), time.monotonic()

    def submit(job):
        fut = client.submit(run_job, job, retries=retries, pure=False)
        pending.add(fut)
        return fut

    ac = as_completed([submit(j) for j in islice(todo, limit)], loop=client.loop)
    try:
        for fut in ac:
            pending.discard(fut)
            try:
                res = fut.result()
            except KilledWorker as exc:
                raise ClusterError(f"a job killed its workers too often: {_one_line(exc)}") \
                    from None
            except (OSError, _cancelled()) as exc:
                raise ClusterError(f"the cluster was lost: {_one_line(exc)}") from None
            fut.release()
            if not fixed and time.monotonic() - checked > 1.0:   # workers may join later
                limit, checked = max(limit, 4 * _threads(client)), time.monotonic()
            for job in islice(todo, max(1, limit - len(pending))):
                ac.add(submit(job))
            if bar is not None:
                bar.update(len(res.seeds))
            yield res
    finally:
        if pending:
            client.cancel(list(pending))


def _cancelled():
    from distributed.client import FutureCancelledError

    import concurrent.futures

    return (FutureCancelledError, concurrent.futures.CancelledError)


# -- exact reduction ------------------------------------------------------------------------------

_SHIFT = 1074   # every finite double is an integer multiple of 2^-1074


def _fixed(x: float) -> int:
    """``x`` as the exact integer ``x * 2^1074``."""
    n, d = float(x).as_integer_ratio()
    return n << (_SHIFT - (d.bit_length() - 1))


class _Moments:
    """Count, exact sum and exact sum of squares of one figure (nan skipped, infinities
    counted), so that the mean and spread do not depend on the order of the values."""

    __slots__ = ("n", "s1", "s2", "pos_inf", "neg_inf")

    def __init__(self):
        self.n = self.s1 = self.s2 = self.pos_inf = self.neg_inf = 0

    def add(self, x: float) -> None:
        x = float(x)
        if math.isnan(x):
            return
        if math.isinf(x):
            if x > 0:
                self.pos_inf += 1
            else:
                self.neg_inf += 1
            return
        q = _fixed(x)
        self.n += 1
        self.s1 += q
        self.s2 += q * q

    def mean(self) -> float:
        if self.pos_inf or self.neg_inf:
            return math.nan if (self.pos_inf and self.neg_inf) else math.copysign(
                math.inf, self.pos_inf - self.neg_inf)
        return float(Fraction(self.s1, self.n << _SHIFT)) if self.n else math.nan

    def std(self) -> float:
        """Sample standard deviation (``n - 1``), the variance exact before its rounding."""
        if self.pos_inf or self.neg_inf or self.n < 2:
            return math.nan
        n = self.n
        var = Fraction(n * self.s2 - self.s1 * self.s1, (n * (n - 1)) << (2 * _SHIFT))
        return math.sqrt(float(var))


@dataclass(frozen=True)
class FigureStats:
    """The figures of a group of runs, reduced over their seeds.

    Attributes
    ----------
    runs : int
        Runs that finished.
    failures : int
        Runs that raised.
    failed : tuple of RunFailure
        The failed runs of the smallest seeds (at most :data:`KEPT_FAILURES`), by seed.
    mean : RunFigures
        Each figure's mean over the finished runs where it is defined (``nan`` skipped).
    std : RunFigures
        Each figure's sample standard deviation over the same runs (``nan`` below two).
    violations : int
        Violations summed over the runs.

    Examples
    --------
    >>> from sim.jobs import Job
    >>> jobs = [Job.of("paper-simulation", Design("smootherstep"), [0, 1], duration=2.0, tag="a")]
    >>> st = summarize(jobs, progress=False)["a"]
    >>> st.runs, st.failures, 0 <= st.mean.on_path_share <= 1
    (2, 0, True)
    """

    runs: int
    failures: int
    failed: tuple
    mean: RunFigures
    std: RunFigures
    violations: int


class _Group:
    """What :class:`FigureStats` needs of one group, accumulated run by run."""

    def __init__(self):
        self.moments = {k: _Moments() for k in FIGURES}
        self.runs = self.failures = self.violations = 0
        self.failed: list = []

    def add(self, res: JobResult) -> None:
        for _, f in res.completed:
            self.runs += 1
            self.violations += int(f.violations)
            for k in FIGURES:
                self.moments[k].add(getattr(f, k))
        if res.failures:
            self.failures += len(res.failures)
            self.failed = sorted(self.failed + list(res.failures),
                                 key=lambda r: r.seed)[:KEPT_FAILURES]

    def stats(self) -> FigureStats:
        mean = RunFigures(**{k: m.mean() for k, m in self.moments.items()})
        std = RunFigures(**{k: m.std() for k, m in self.moments.items()})
        return FigureStats(self.runs, self.failures, tuple(self.failed), mean, std,
                           self.violations)


def summarize(jobs, *, client=None, retries: int = RETRIES, progress: bool | None = None,
              on_result=None) -> dict:
    """Run jobs (:func:`run_jobs`) and reduce their figures by tag as they arrive.

    Parameters
    ----------
    jobs : iterable of Job
    client : distributed.Client or str, optional
        As in :func:`run_jobs`.
    retries, progress
        As in :func:`run_jobs`.
    on_result : callable, optional
        Called with each :class:`~sim.jobs.JobResult` as it arrives (before it is dropped).

    Returns
    -------
    dict
        Tag -> :class:`FigureStats`, in the order the tags first appear in ``jobs``. The
        numbers are the same for any order of arrival (exact sums).

    Examples
    --------
    >>> from sim.jobs import Job
    >>> jobs = [Job.of("paper-simulation", Design("smootherstep"), [s], duration=3.0, tag="ss")
    ...         for s in (0, 1)]
    >>> st = summarize(jobs, progress=False)["ss"]
    >>> st.runs, st.failures, st.violations, st.std.on_path_share >= 0
    (2, 0, 0, True)
    """
    jobs = list(jobs)
    groups = {}
    for job in jobs:
        groups.setdefault(job.tag, _Group())
    for res in run_jobs(jobs, client=client, retries=retries, progress=progress):
        groups[res.tag].add(res)
        if on_result is not None:
            on_result(res)
    return {tag: g.stats() for tag, g in groups.items()}


def montecarlo_figures(problem, design: Design, seeds, *, client, batch: int = 1000,
                       progress: bool | None = None, **settings) -> list:
    """``sim.montecarlo.montecarlo(problem, design, seeds, ...).figures`` on a cluster: the
    same figures per run, in seed order.

    A failed run raises as it would in this process (:class:`~planner.policy.PlanningError`
    with its kind, :class:`~sim.closed_loop.SimulationError`; another error as a
    ``RuntimeError`` naming it), the run of the smallest seed first. ``settings`` are the
    simulation overrides of :class:`~sim.jobs.Job`.
    """
    seeds = [int(s) for s in seeds]
    jobs = [replace(j, tag=i) for i, j in enumerate(
        jobs_for(problem, design, seeds, batch=batch_size(len(seeds), client, batch),
                 **settings))]
    parts, failures = {}, []
    for res in run_jobs(jobs, client=client, progress=progress):
        parts[res.tag] = res.figures
        failures += res.failures
    if failures:
        first = min(failures, key=lambda r: r.seed)
        raise _reraise(first)
    return [f for i in range(len(jobs)) for f in parts[i]]


def _reraise(failure: RunFailure) -> Exception:
    """The exception a failed run raised, made again from its data."""
    if failure.error == "PlanningError":
        return PlanningError(failure.message, failure.kind or "infeasible")
    if failure.error == "SimulationError":
        return SimulationError(failure.message)
    return RuntimeError(f"seed {failure.seed}: {failure.error}: {failure.message}")
