"""Closed-loop runs described by data (scenario text, design, seeds), so they can travel to workers.

A :class:`Job` holds no callable: the scenario as its TOML text (about 1 kB, where the pickled
:class:`~planner.scenario.Scenario` with its built shapes is about 250 kB), the design by name
with its options and limits (:class:`Design`), the seeds and the simulation overrides. A worker
rebuilds the runs from that data (:func:`run_job`: :func:`planner.problem.as_problem`, then
:func:`planner.plan.online_policy`) and runs them through the one Monte Carlo engine,
:func:`sim.montecarlo.montecarlo`, in one batch. Each run depends only on its scenario, its
design and its seed (docs/DESIGN.md, section 10), so a job's figures are the same in any
process, in any batch, in any order.
"""

from __future__ import annotations

import functools
import time
import tomllib
from dataclasses import dataclass, field

from planner.nlp import NlpOptions
from planner.plan import DESIGNS, online_policy
from planner.problem import Problem, as_problem
from planner.scenario import scenario_from_dict, scenario_to_toml

from .montecarlo import montecarlo

__all__ = ["Design", "Job", "RunFailure", "JobResult", "run_job", "jobs_for", "MESSAGE_CHARS"]

MESSAGE_CHARS = 400
"""Longest failure message kept per run (characters, one line)."""


@dataclass(frozen=True)
class Design:
    """An online design described by data; calling it makes the policy of one run.

    Attributes
    ----------
    name : {"nlp", "smootherstep"}
    options : NlpOptions or None
        The NLP's options (default ``NlpOptions()``); ``None`` for the paper's design.
    vmax, amax : float or None
        The NLP's speed and acceleration limits (default: the scenario's).

    Examples
    --------
    >>> Design("nlp", vmax=5.54, amax=37.6)("paper-simulation").name
    'nlp'
    >>> Design("smootherstep", NlpOptions())
    Traceback (most recent call last):
    ...
    ValueError: Design('smootherstep'): options and limits apply to the NLP design only
    """

    name: str = "nlp"
    options: NlpOptions | None = None
    vmax: float | None = None
    amax: float | None = None

    def __post_init__(self):
        if self.name not in DESIGNS:
            raise ValueError(f"design = {self.name!r}: allowed: "
                             + ", ".join(repr(d) for d in DESIGNS))
        if self.name != "nlp" and (self.options is not None or self.vmax is not None
                                   or self.amax is not None):
            raise ValueError(f"Design({self.name!r}): options and limits apply to the NLP "
                             f"design only")
        if self.options is not None and not isinstance(self.options, NlpOptions):
            raise ValueError(f"options = {self.options!r}: allowed: an NlpOptions or None")

    def __call__(self, problem):
        """The policy of one run (``make_policy`` of :func:`sim.montecarlo.montecarlo`)."""
        if self.name == "nlp":
            return online_policy("nlp", options=self.options, vmax=self.vmax,
                                 amax=self.amax)(problem)
        return online_policy(self.name)(problem)


@functools.lru_cache(maxsize=64)
def _problem(text: str) -> Problem:
    """The compiled problem of a scenario's TOML text (parsed and compiled once a process)."""
    return as_problem(scenario_from_dict(tomllib.loads(text)))


@dataclass(frozen=True)
class Job:
    """Closed-loop runs of one scenario and design, described by data.

    Attributes
    ----------
    scenario_toml : str
        The scenario, as :func:`planner.scenario.scenario_to_toml` writes it (it reads back to
        an equal scenario).
    design : Design
    seeds : tuple of int
        One run per seed, advanced together in one batch.
    disturbance : str or None
        Override of the scenario's disturbance kind.
    duration, dt : float or None
        Overrides of the scenario's mission time and step (s).
    disturbance_scale, actuator_lag, measurement_noise : float
        Effects beyond the model, as in :func:`sim.simulate`.
    tol : float or None
        Distance to ``g(t)`` that counts as tracking it (m); default: that of
        :func:`sim.montecarlo.montecarlo`.
    tag : object
        The caller's label of these runs (a sweep's row, for example): small, picklable.

    Examples
    --------
    >>> job = Job.of("paper-simulation", Design("smootherstep"), [0, 1], duration=3.0)
    >>> job.problem.scenario.name, job.seeds
    ('paper-simulation', (0, 1))
    """

    scenario_toml: str = field(repr=False)
    design: Design
    seeds: tuple
    disturbance: str | None = None
    duration: float | None = None
    dt: float | None = None
    disturbance_scale: float = 1.0
    actuator_lag: float = 0.0
    measurement_noise: float = 0.0
    tol: float | None = None
    tag: object = None

    def __post_init__(self):
        if not isinstance(self.design, Design):
            raise ValueError(f"design = {self.design!r}: allowed: a Design")
        seeds = tuple(int(s) for s in self.seeds)
        if not seeds:
            raise ValueError("seeds = (): give at least one seed")
        object.__setattr__(self, "seeds", seeds)

    @classmethod
    def of(cls, scenario, design: Design, seeds, **settings) -> Job:
        """A job from a scenario (a :class:`~planner.problem.Problem`, a
        :class:`~planner.scenario.Scenario`, a built-in name or a TOML path)."""
        return cls(scenario_to_toml(as_problem(scenario).scenario), design, tuple(seeds),
                   **settings)

    @property
    def problem(self) -> Problem:
        """The compiled scenario (compiled once per process and scenario)."""
        return _problem(self.scenario_toml)

    @property
    def runs(self) -> int:
        return len(self.seeds)


def jobs_for(scenario, design: Design, seeds, *, batch: int = 1000, **settings) -> list:
    """The runs of one scenario and design as jobs of at most ``batch`` seeds each.

    Examples
    --------
    >>> [j.seeds for j in jobs_for("paper-simulation", Design("smootherstep"), range(5),
    ...                            batch=2)]
    [(0, 1), (2, 3), (4,)]
    """
    if isinstance(batch, bool) or not isinstance(batch, int) or batch < 1:
        raise ValueError(f"batch = {batch!r}: allowed: an integer >= 1")
    seeds = [int(s) for s in seeds]
    text = scenario_to_toml(as_problem(scenario).scenario)
    return [Job(text, design, tuple(seeds[a:a + batch]), **settings)
            for a in range(0, len(seeds), batch)]


@dataclass(frozen=True)
class RunFailure:
    """A run that raised instead of finishing.

    Attributes
    ----------
    seed : int
    error : str
        The exception's class name (``"PlanningError"``, ``"SimulationError"``, ...).
    message : str
        Its message on one line (at most :data:`MESSAGE_CHARS` characters).
    kind : str
        ``PlanningError.kind`` (``"infeasible"`` or ``"solver"``); ``""`` for other errors.
    """

    seed: int
    error: str
    message: str
    kind: str = ""

    def __str__(self) -> str:
        return f"seed {self.seed}: {self.error}: {self.message}"


@dataclass(frozen=True)
class JobResult:
    """What a job sends back: figures, never logs (a few hundred bytes a run, and 8 bytes per
    planning solve: :attr:`~sim.metrics.RunFigures.solve_times_ms`).

    Attributes
    ----------
    tag : object
        The job's tag.
    seeds : tuple of int
    figures : tuple
        Per seed, its :class:`~sim.metrics.RunFigures`, or ``None`` where the run failed.
    failures : tuple of RunFailure
        The failed runs, in seed order of the job.
    wall_s : float
        Wall time of the job where it ran (s).
    """

    tag: object
    seeds: tuple
    figures: tuple
    failures: tuple = ()
    wall_s: float = 0.0

    @property
    def completed(self) -> list:
        """``(seed, figures)`` of the runs that finished."""
        return [(s, f) for s, f in zip(self.seeds, self.figures) if f is not None]


def _failure(seed: int, exc: BaseException) -> RunFailure:
    message = " ".join(str(exc).split()) or type(exc).__name__
    if len(message) > MESSAGE_CHARS:
        message = message[:MESSAGE_CHARS - 3] + "..."
    kind = getattr(exc, "kind", "")
    return RunFailure(int(seed), type(exc).__name__, message, str(getattr(kind, "value", kind)))


def _batch(job: Job, seeds: list) -> list:
    """The figures of ``seeds``, one batch of the Monte Carlo engine."""
    tol = {} if job.tol is None else {"tol": float(job.tol)}
    return montecarlo(job.problem, job.design, seeds, job.disturbance, duration=job.duration,
                      dt=job.dt, disturbance_scale=job.disturbance_scale,
                      actuator_lag=job.actuator_lag, measurement_noise=job.measurement_noise,
                      batch=len(seeds), workers=1, progress=False, **tol).figures


def run_job(job: Job) -> JobResult:
    """Run a job's seeds in one batch; the figures of each run, and the runs that raised.

    A pure function of the job: the worker's unit of work. When the batch raises, each seed
    runs alone to find the runs that fail (a run's figures do not depend on its batch, so the
    others' are the same); their exceptions come back as :class:`RunFailure`.

    Examples
    --------
    >>> r = run_job(Job.of("paper-simulation", Design("smootherstep"), [0, 1], duration=3.0))
    >>> len(r.figures), r.failures, r.figures[0].violations
    (2, (), 0)
    """
    tic = time.perf_counter()
    seeds = list(job.seeds)
    try:
        figs, failures = list(_batch(job, seeds)), []
    except Exception as exc:   # a run raised: find which, run by run
        if len(seeds) == 1:
            figs, failures = [None], [_failure(seeds[0], exc)]
        else:
            figs, failures = [], []
            for s in seeds:
                try:
                    figs.append(_batch(job, [s])[0])
                except Exception as one:
                    figs.append(None)
                    failures.append(_failure(s, one))
    return JobResult(job.tag, tuple(seeds), tuple(figs), tuple(failures),
                     time.perf_counter() - tic)

