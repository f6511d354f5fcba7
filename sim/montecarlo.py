"""Batched Monte Carlo of the closed loop: section 8 figures per run, accumulated online."""

from __future__ import annotations

import math
import os
import time
from dataclasses import dataclass, field

import numpy as np

from planner.problem import as_problem

from .closed_loop import Batch, SimulationError, sqrt_threshold
from .metrics import RunFigures, Tally, average, figures_from_tally, reference_peaks
from .progress import progress_bar

__all__ = ["MonteCarloResult", "montecarlo"]

_PEAK_SEGMENTS = 10000
"""Reference segments whose peaks are evaluated in one array pass (memory ~ 20 kB each)."""


@dataclass
class MonteCarloResult:
    """Figures of many closed-loop runs.

    Attributes
    ----------
    seeds : list of int
    figures : list of RunFigures
        Per run, in seed order: the section 8 figures, equal to ``sim.metrics.figures(log)``
        of the same run simulated with a log.
    steps : int
        Samples per run (``duration / dt + 1``).
    dt : float
    wall_s : float
        Wall time of the Monte Carlo (s).
    policies : list or None
        The runs' policies (schedules, references), when kept.
    tallies : list of Tally or None
        What the runs' states gave (crossing times, exit errors, ...), with the policies.

    Examples
    --------
    >>> from planner import SmootherstepPolicy
    >>> res = montecarlo("paper-simulation", SmootherstepPolicy, [0, 1], duration=2.0,
    ...                  progress=False)
    >>> res.seeds, len(res.figures), res.average().violations
    ([0, 1], 2, 0)
    """

    seeds: list
    figures: list
    steps: int
    dt: float
    wall_s: float = 0.0
    policies: list | None = field(default=None, repr=False)
    tallies: list | None = field(default=None, repr=False)

    @property
    def system_steps(self) -> int:
        """Runs times steps: one run advanced by one ``dt`` is one system-step."""
        return len(self.seeds) * (self.steps - 1)

    @property
    def steps_per_s(self) -> float:
        """Throughput in system-steps per second of wall time."""
        return self.system_steps / self.wall_s if self.wall_s > 0 else math.nan

    def average(self) -> RunFigures:
        """Figures averaged over runs, as :func:`sim.metrics.average`."""
        return average(self.figures)


class _FigureSink:
    """Accumulates, per run and step, what the section 8 figures need (no per-step storage)."""

    def __init__(self, problem, tol: float):
        self.q_tol = sqrt_threshold(float(tol))
        # U = 2 V = ||e1||^2 + ||e2||^2; scaling by 2 is exact, so U > 2 V_M decides V > V_M
        self.U_M, self.U_T = 2.0 * problem.V_M, 2.0 * problem.V_T

    def start(self, b: Batch) -> None:
        R, n = b.R, b.n
        self.N, self.dt, self.P = b.N, b.dt, b.P
        self.b = b
        z = lambda dtype=float: np.zeros(R, dtype)  # noqa: E731
        self.after, self.after_f = z(bool), z()
        self.max_all, self.max_after = z(), z()     # of U
        self.hi, self.prev_hi, self.edge = z(bool), z(bool), z(bool)
        self.prev_any = self.any_after = self.all_after = False
        self.vm = z(np.int64)
        self.tracked, self.inside_steps = z(np.int64), z(np.int64)
        self.near = z(bool)
        self.sq, self.e1 = np.empty((n, R)), np.empty((n, R))
        self.buf = [[z(), z(), z()], [z(), z(), z()]]   # (s1, s2, U) of this and the last step
        self.tmp, self.d2 = z(), np.empty((2, R))
        self.cur = 0
        self.crossings = [0] * R
        self.crossing_times = [[] for _ in range(R)]
        self.exits = [[] for _ in range(R)]
        self.exit_e1 = [[] for _ in range(R)]
        self.exit_e2 = [[] for _ in range(R)]
        self.entries = [[] for _ in range(R)]
        self.early = [0] * R
        self.min_in = np.full(R, np.inf)   # least U since the last entry into F
        self.tmp2 = z()

    def cross(self, k: int, runs, inside) -> None:
        s1, s2, U = self.buf[self.cur ^ 1]           # the step before the crossing
        t = float(k * self.dt)
        for r in runs.tolist():
            self.crossings[r] += 1
            self.crossing_times[r].append(t)
            if inside[r]:
                self.entries[r].append(t)
                self.min_in[r] = np.inf
                continue
            self.exits[r].append(t)
            self.exit_e1[r].append(float(np.sqrt(s1[r])))
            self.exit_e2[r].append(float(np.sqrt(s2[r])))
            if self.min_in[r] > self.U_T:    # V never fell to V_T during this stay in F
                self.early[r] += 1
            if not self.after[r]:
                self.after[r] = True
                self.after_f[r] = 1.0
                self.any_after = True
                self.all_after = bool(self.after.all())

    def step(self, k, xh, e2, xr, inside, xpos) -> None:
        s1, s2, U = self.buf[self.cur]
        sq = self.sq
        np.subtract(xh, xr, out=self.e1)
        for e, s in ((self.e1, s1), (e2, s2)):
            np.multiply(e, e, out=sq)
            np.add(sq[0], sq[1], out=s)
            for row in sq[2:]:
                s += row
        np.add(s1, s2, out=U)
        np.minimum(self.min_in, U, out=self.tmp2)
        np.copyto(self.min_in, self.tmp2, where=inside)
        if self.all_after:          # every run has left F once: only the maxima after
            np.maximum(self.max_after, U, out=self.max_after)
            np.greater(U, self.U_M, out=self.hi)
        else:
            np.maximum(self.max_all, U, out=self.max_all)
            if self.any_after:
                np.multiply(U, self.after_f, out=self.tmp)
                np.maximum(self.max_after, self.tmp, out=self.max_after)
                np.greater(U, self.U_M, out=self.hi)
                self.hi &= self.after
        if self.any_after:
            now = bool(self.hi.any())
            if now or self.prev_any:
                np.greater(self.hi, self.prev_hi, out=self.edge)     # rising edges
                self.vm += self.edge
                self.prev_hi[...] = self.hi
                self.prev_any = now
        d2, q = self.d2, self.tmp
        np.subtract(xpos, self.b.path_point(k), out=d2)
        d2 *= d2
        np.add(d2[0], d2[1], out=q)
        np.less_equal(q, self.q_tol, out=self.near)
        self.tracked += self.near
        if k < self.N - 1:
            self.inside_steps += inside
        self.cur ^= 1

    def diverged(self, b: Batch, k: int, bad) -> None:
        raise SimulationError(f"non-finite state by t = {k * b.dt:.4f} s in run seed "
                              f"{b.seeds[int(bad[0])]}: the closed loop diverged")

    def finish(self, b: Batch) -> list:
        tallies = []
        for r in range(b.R):
            ta = Tally(self.N, self.dt, crossings=self.crossings[r], exits=self.exits[r],
                       exit_e1=self.exit_e1[r], exit_e2=self.exit_e2[r],
                       entries=self.entries[r], early_exits=self.early[r],
                       vm_violations=int(self.vm[r]),
                       max_V_after=0.5 * float(self.max_after[r]) if self.after[r]
                       else math.nan,
                       max_V_all=0.5 * float(self.max_all[r]) if not self.after[r]
                       else math.nan, tracked_steps=int(self.tracked[r]),
                       in_steps=int(self.inside_steps[r]),
                       out_steps=int(self.N - 1 - self.inside_steps[r]),
                       crossing_times=self.crossing_times[r])
            tallies.append(ta)
        return tallies


def _figures(problem, tallies, policies, tol) -> list:
    """Figures of a batch from its tallies: the bound and peak evaluations done in arrays
    (elementwise: each run's numbers are its own)."""
    e1 = np.concatenate([np.asarray(t.exit_e1, float) for t in tallies] + [np.zeros(0)])
    e2 = np.concatenate([np.asarray(t.exit_e2, float) for t in tallies] + [np.zeros(0)])
    allowed = problem.tight.max_dwell(e1, e2) if e1.size else np.zeros(0)
    T = (tallies[0].steps - 1) * tallies[0].dt if tallies else 0.0
    vs, va = np.zeros(len(policies)), np.zeros(len(policies))
    a = 0
    while a < len(policies):       # chunks of about _PEAK_SEGMENTS segments (bounded memory)
        b, count = a, 0
        while b < len(policies) and (b == a or count < _PEAK_SEGMENTS):
            count += len(policies[b].reference.segments)
            b += 1
        refs = [p.reference for p in policies[a:b]]
        vs[a:b], va[a:b] = reference_peaks(refs, T)
        a = b
    out, m = [], 0
    for r, (ta, pol) in enumerate(zip(tallies, policies)):
        n_ex = len(ta.exits)
        out.append(figures_from_tally(ta, pol, problem, allowed=allowed[m:m + n_ex],
                                      peaks=(vs[r], va[r]), tol=tol))
        m += n_ex
    return out


def _run(problem, make_policy, seeds, tol, kw, progress=None):
    """One batch: its per-run figures, policies and tallies."""
    b = Batch(problem, make_policy, seeds, **kw)
    tallies = b.run(_FigureSink(problem, tol), progress=progress)
    return _figures(problem, tallies, b.policies, tol), b.policies, tallies


_JOB = None   # (scenario, make_policy, tol, kw) for forked workers


def _worker(seeds):
    problem, make_policy, tol, kw = _JOB
    figs, _, _ = _run(problem, make_policy, seeds, tol, kw)
    return figs


def _progress_bar(total: int, progress):
    """Progress over system-steps (:func:`sim.progress.progress_bar`), or ``None``."""
    return progress_bar(total, "step", "closed loop", progress)


def montecarlo(problem, make_policy, seeds, disturbance: str | None = None, *,
               duration: float | None = None, dt: float | None = None,
               disturbance_scale: float = 1.0, actuator_lag: float = 0.0,
               measurement_noise: float = 0.0, tol: float | None = None, batch: int = 1000,
               workers: int = 1, progress: bool | None = None,
               keep_policies: bool = False) -> MonteCarloResult:
    """Many closed-loop runs advanced together; the section 8 figures of each, kept online.

    The memory does not grow with the number of steps: no sample is stored, the figures are
    accumulated as the runs advance. Each run's figures depend only on its seed and equal
    ``sim.metrics.figures`` of the same run from :func:`sim.simulate`.

    Parameters
    ----------
    problem : Problem
        The compiled scenario (a Scenario, a built-in name or a TOML path is compiled).
    make_policy : callable
        ``make_policy(problem) -> Policy``, called once per run; each policy plans its own
        run at its scheduled switches.
    seeds : sequence of int
        One run per seed.
    disturbance : str, optional
        Override the scenario's disturbance kind.
    duration, dt, disturbance_scale, actuator_lag, measurement_noise
        As in :func:`sim.simulate`.
    tol : float, optional
        Distance to ``g(t)`` that counts as tracking it (m); default ``design.tolerance``.
    batch : int
        Runs advanced together at most (the memory is proportional to it).
    workers : int
        Processes sharing the batches (forked, where the platform can fork; the figures are
        the same for any number).
    progress : bool, optional
        A progress bar on stderr; default: a bar on a terminal, else a line at most every
        :data:`sim.progress.EVERY_S` seconds; ``False``: none.
    keep_policies : bool
        Keep the runs' policies and tallies in the result (one process only).

    Returns
    -------
    MonteCarloResult

    Examples
    --------
    >>> from planner import SmootherstepPolicy
    >>> mc = montecarlo("paper-simulation", SmootherstepPolicy, [0, 1], duration=3.0,
    ...                 progress=False)
    >>> len(mc.figures), mc.figures[0].violations
    (2, 0)
    """
    global _JOB
    pb = as_problem(problem)
    sc = pb.scenario
    tol = pb.design.tolerance if tol is None else float(tol)
    seeds = [int(s) for s in seeds]
    if batch < 1 or workers < 1:
        raise ValueError(f"batch = {batch}, workers = {workers}: must be >= 1")
    kw = dict(disturbance=disturbance, duration=duration, dt=dt,
              disturbance_scale=disturbance_scale, actuator_lag=actuator_lag,
              measurement_noise=measurement_noise)
    dur = sc.simulation.duration if duration is None else float(duration)
    step = sc.simulation.dt if dt is None else float(dt)
    N = int(round(dur / step)) + 1
    tic = time.perf_counter()
    if workers > 1 and keep_policies:
        raise ValueError("keep_policies needs workers = 1 (policies stay in their process)")
    size = max(1, min(batch, math.ceil(len(seeds) / workers)))
    chunks = [seeds[a:a + size] for a in range(0, len(seeds), size)]
    bar = _progress_bar(len(seeds) * (N - 1), progress)
    figs, pols, tallies = [], [], []
    try:
        if workers == 1 or len(chunks) == 1 or "fork" not in _start_methods():
            for ch in chunks:
                f, p, ta = _run(pb, make_policy, ch, tol, kw,
                                progress=(lambda m, n=len(ch): bar.update(m * n)) if bar else None)
                figs += f
                if keep_policies:
                    pols += p
                    tallies += ta
        else:
            import multiprocessing as mp
            from concurrent.futures import ProcessPoolExecutor

            _JOB = (pb, make_policy, tol, kw)
            try:
                ctx = mp.get_context("fork")   # the workers inherit the job (closures too)
                with ProcessPoolExecutor(max_workers=min(workers, len(chunks)),
                                         mp_context=ctx) as ex:
                    for ch, f in zip(chunks, ex.map(_worker, chunks)):
                        figs += f
                        if bar:
                            bar.update(len(ch) * (N - 1))
            finally:
                _JOB = None
    finally:
        if bar:
            bar.close()
    return MonteCarloResult(seeds, figs, N, step, time.perf_counter() - tic,
                            pols if keep_policies else None,
                            tallies if keep_policies else None)


def _start_methods() -> list:
    import multiprocessing as mp

    return mp.get_all_start_methods()


def cpu_count() -> int:
    """Cores this process may use."""
    try:
        return len(os.sched_getaffinity(0))
    except AttributeError:   # pragma: no cover - not Linux
        return os.cpu_count() or 1
