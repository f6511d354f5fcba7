"""The comparison that the command, the notebooks and scripts run: plans, closed loops, figures."""

from __future__ import annotations

import csv
import functools
import io
import json
import math
import os
import shutil
import tempfile
import tomllib
import warnings
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from planner.certificate import LIMIT_RTOL, phase_intervals
from planner.nlp import NlpOptions
from planner.plan import DESIGNS, Plan, PlaybackPolicy, plan, playback_duration
from planner.plotting import figure_png, new_figure
from planner.policy import PlanningError, PlanningWarning, UncertifiedPlanWarning
from planner.problem import Problem, as_problem
from planner.reference import PHASES
from planner.routes import warn_route
from planner.scenario import Limits, scenario_to_toml
from sim.closed_loop import simulate
from sim.distributed import montecarlo_figures
from sim.jobs import Design
from sim.metrics import RunFigures, average, cycle_crossings, figures
from sim.montecarlo import montecarlo

LOGGED_RUNS = 20
"""Above this many runs per design, :func:`compare` streams the figures (no logs kept) and
logs only the first ``LOGGED_RUNS`` runs."""

__all__ = ["Comparison", "compare", "fair_limits", "like_for_like_limits", "LIMIT_SEEDS",
           "beyond_limits",
           "write_outputs", "write_files", "reference_csv", "PlanMargins", "plan_margins",
           "thin_margins", "THIN_DEPTH_M", "THIN_VM_SHARE"]

THIN_DEPTH_M = 5e-3
"""A certificate depth margin (inside or cushion) below this many metres is thin: it is the
order of the measurement noise (3 to 10 mm standard deviation) at which the NLP design's
closed loop on ``paper-simulation`` first shows violations (see :mod:`sim.robustness`)."""

THIN_VM_SHARE = 0.05
"""A certificate ``V_M`` margin below this share of ``V_M`` is thin: ``V`` grows about as
``dbar^2`` outside ``F``, so it absorbs a disturbance only about 2.5 % above the bound."""


@dataclass
class Comparison:
    """Everything one comparison run produced.

    Attributes
    ----------
    problem : Problem
        The compiled scenario.
    limits : Limits
        The speed and acceleration limits given to the NLP (:func:`like_for_like_limits`:
        the scenario's, else the smootherstep design's peaks on the seeds
        :data:`LIMIT_SEEDS`).
    logs : dict
        Design name -> list of closed-loop ``SimLog`` (online policies).
    figures : dict
        Design name -> averaged section 8 figures (:class:`~sim.metrics.RunFigures`).
    per_run : dict
        Design name -> list of per-run :class:`~sim.metrics.RunFigures`.
    plans : dict
        Design name -> offline :class:`~planner.plan.Plan`.
    offline_logs : dict
        Design name -> closed-loop runs following the offline plan (adversarial disturbance).
    failures : dict
        Part -> :class:`~planner.policy.PlanningError` of what did not complete, with the NLP's
        ``on_failure="fallback"``: ``"nlp closed loop"`` (a switch where nothing certified
        was left to fly) or ``"nlp offline"`` (neither design certifies an offline plan).
        Everything else that completed is kept.
    nlp_transitions : str or None
        The NLP's family that ran (``options.transitions``, else the geometry's
        :attr:`~planner.problem.Problem.default_transitions`); ``None`` without the NLP.

    Examples
    --------
    >>> cmp = compare("paper-simulation", ["smootherstep"], seeds=[0], duration=2.0,
    ...               offline=False)
    >>> list(cmp.figures), cmp.report()["schema"]
    (['smootherstep'], 'dwellplan.report/1')
    """

    problem: Problem
    limits: Limits
    logs: dict = field(default_factory=dict)
    figures: dict = field(default_factory=dict)
    per_run: dict = field(default_factory=dict)
    plans: dict = field(default_factory=dict)
    offline_logs: dict = field(default_factory=dict)
    seeds: list = field(default_factory=list)
    disturbance: str = "uniform"
    failures: dict = field(default_factory=dict)
    nlp_transitions: str | None = None

    @property
    def scenario(self):
        return self.problem.scenario

    def report(self) -> dict:
        """Content of ``report.json``."""
        pb = self.problem
        out = {
            "schema": "dwellplan.report/1",
            "scenario": tomllib.loads(scenario_to_toml(pb.scenario)),
            "disturbance": self.disturbance,
            "drift_constants": {**pb.scenario.constants.as_dict(),
                                "growth": pb.scenario.bounds.growth},
            "seeds": list(self.seeds),
            "nlp_limits": {"speed": self.limits.speed, "accel": self.limits.accel},
            "nlp_transitions": self.nlp_transitions,
            "designs": {name: f.as_dict() for name, f in self.figures.items()},
            "per_run": {name: [f.as_dict() for f in per] for name, per in self.per_run.items()},
            "cycle_crossings": {name: [cycle_crossings(lg) for lg in logs]
                                for name, logs in self.logs.items()},
            "offline": {},
        }
        for name, logs in self.offline_logs.items():
            p = self.plans[name]
            out["offline"][name] = {
                "certified": p.certificate.passed,
                "certificate": p.certificate.summary(),
                "on_path_share_planned": p.on_path_share,
                "closed_loop_adversarial": figures(logs[0], pb).as_dict(),
            }
            if p.replaces is not None:      # the paper design's plan stands in for the NLP's
                out["offline"][name]["replaced_by"] = p.design
                out["offline"][name]["replaced_because"] = p.replaces
        if self.failures:
            out["failures"] = {part: " ".join(str(exc).split())
                               for part, exc in self.failures.items()}
        if "nlp" in self.figures and "smootherstep" in self.figures:
            a = self.figures["smootherstep"].on_path_share
            out["nlp_over_smootherstep_on_path"] = (self.figures["nlp"].on_path_share / a
                                                   if a > 0 else None)
        return out


LIMIT_SEEDS = tuple(range(20))
"""The seeds whose smootherstep closed loop fixes the NLP's like-for-like limits
(:func:`like_for_like_limits`), whatever seeds a comparison runs."""


def fair_limits(problem, smootherstep_figures: RunFigures | None) -> Limits:
    """Limits for the NLP: the scenario's, else the peaks of the given smootherstep figures.

    Examples
    --------
    >>> fair_limits("paper-simulation", None)
    Limits(speed=None, accel=None)
    """
    lim = as_problem(problem).limits
    speed, accel = lim.speed, lim.accel
    if smootherstep_figures is not None:
        speed = speed if speed is not None else smootherstep_figures.peak_speed
        accel = accel if accel is not None else smootherstep_figures.peak_accel
    return Limits(speed, accel)


def beyond_limits(peak_speed: float, peak_accel: float, limits: Limits,
                  rtol: float = LIMIT_RTOL) -> str | None:
    """Where a closed loop's peaks exceed the scenario's limits, in words; ``None`` where they
    keep to them (or the scenario sets none).

    The paper's design has no limits: on a scenario that sets them it may fly beyond them,
    and its on-path share is then not comparable with the NLP's, which keeps to them. A peak
    above a limit by more than ``rtol`` (relative) counts, as in the certificate's condition 4.

    Examples
    --------
    >>> beyond_limits(6.366, 30.83, Limits(speed=2.0, accel=10.0))
    'peak speed 6.366 m/s > 2 m/s, peak acceleration 30.83 m/s^2 > 10 m/s^2'
    >>> beyond_limits(2.0 + 1e-12, 9.95, Limits(speed=2.0, accel=10.0)) is None
    True
    >>> beyond_limits(6.366, 30.83, Limits()) is None
    True
    """
    words = [f"peak {name} {peak:.4g} {unit} > {limit:g} {unit}"
             for name, peak, limit, unit in (("speed", peak_speed, limits.speed, "m/s"),
                                             ("acceleration", peak_accel, limits.accel,
                                              "m/s^2"))
             if limit is not None and peak > limit * (1.0 + rtol)]
    return ", ".join(words) or None


@functools.lru_cache(maxsize=32)
def _smootherstep_peaks(pb: Problem, kind: str, duration: float | None) -> RunFigures:
    res = montecarlo(pb, Design("smootherstep"), list(LIMIT_SEEDS), disturbance=kind,
                     duration=duration, progress=False)
    return average(res.figures)


def like_for_like_limits(problem, disturbance: str | None = None,
                         duration: float | None = None) -> Limits:
    """The NLP's limits in a comparison: the scenario's, else the smootherstep design's peak
    reference speed and acceleration over its closed loop on the fixed seeds
    :data:`LIMIT_SEEDS` (0 to 19), under the same disturbance and mission time.

    The rule does not depend on the seeds a comparison runs, so a seed gives the same figures
    alone or in any batch (``optimize --runs``).

    Examples
    --------
    >>> lim = like_for_like_limits("paper-simulation", duration=3.0)
    >>> lim == like_for_like_limits("paper-simulation", "uniform", 3.0), round(lim.speed, 2)
    (True, 3.05)
    """
    pb = as_problem(problem)
    lim = pb.limits
    if lim.speed is not None and lim.accel is not None:
        return lim
    kind = disturbance or pb.scenario.disturbance.kind
    span = float(duration) if duration is not None else None
    return fair_limits(pb, _smootherstep_peaks(pb, kind, span))


def compare(problem, designs=DESIGNS, *, seeds=None, disturbance=None,
            duration=None, offline: bool = True, progress=None,
            options: NlpOptions | None = None, client=None) -> Comparison:
    """Run the designs online in closed loop, plan them offline, and gather the figures.

    The NLP's limits are the scenario's, else :func:`like_for_like_limits`: the smootherstep
    design's peaks over its closed loop on the fixed seeds :data:`LIMIT_SEEDS`, so that each
    run depends only on the scenario, the options and its seed. ``options``
    (:class:`~planner.nlp.NlpOptions`; default: the geometry's family,
    :attr:`~planner.problem.Problem.default_transitions`, the others at their defaults)
    go to the NLP's online policy and offline plan alike (for example solver output with
    ``NlpOptions(solver_options={"ipopt.print_level": 5})``). With
    ``options.on_failure = "warn"`` a run whose NLP finds no certified plan goes on with the
    last certified one (:class:`~planner.nlp.NlpOptions`); where there is none to go on with
    (the first switch, or an offline plan whose fallback fails its certificate), the NLP is
    left out of the comparison with a :class:`~planner.policy.PlanningWarning` quoting the
    error, and the other designs run; with ``"error"`` (the default) the error is raised. An
    NLP family that cannot plan the scenario's geometry raises
    :class:`~planner.scenario.ScenarioError` either way. With a ``client``
    (:func:`sim.distributed.connect`), the streamed runs (more than ``LOGGED_RUNS``) go to its
    cluster, with the same figures.

    Examples
    --------
    >>> cmp = compare("paper-simulation", ["smootherstep"], seeds=[0], duration=5.0,
    ...               offline=False)
    >>> sorted(cmp.figures)
    ['smootherstep']
    """
    pb = as_problem(problem)
    sc = pb.scenario
    seeds = list(seeds if seeds is not None else
                 range(sc.simulation.seed, sc.simulation.seed + sc.simulation.runs))
    kind = disturbance or sc.disturbance.kind
    cmp = Comparison(pb, fair_limits(pb, None), seeds=seeds, disturbance=kind)
    if "nlp" in designs:        # the family that runs (NlpPolicy and plan take the same)
        cmp.nlp_transitions = (options.transitions if options is not None
                               else pb.default_transitions)
    warn_route(pb)
    order = [d for d in ("smootherstep", "nlp") if d in designs]
    keep = options is not None and options.on_failure == "fallback"
    for name in order:
        try:
            _compare_design(cmp, name, seeds, kind, duration, offline, progress, options,
                            client, keep)
        except PlanningError as exc:
            if name != "nlp" or options is None or options.on_failure != "warn":
                raise
            for book in (cmp.logs, cmp.per_run, cmp.figures, cmp.plans, cmp.offline_logs):
                book.pop(name, None)
            warnings.warn(f"the NLP design is left out of the comparison (on_failure='warn', "
                          f"and no certified plan to go on with): {exc}", PlanningWarning,
                          stacklevel=2)
    return cmp


def _compare_design(cmp, name, seeds, kind, duration, offline, progress, options, client,
                    keep=False):
    """One design of :func:`compare`: its closed loop, figures and offline plan in ``cmp``.
    With ``keep`` (the NLP's ``on_failure="fallback"``), a part of the NLP that fails goes
    to ``cmp.failures`` and the other part still runs."""
    pb = cmp.problem
    sc = pb.scenario
    if progress:
        progress(f"closed loop: {name}, {len(seeds)} runs")
    if name == "nlp":
        if progress and (sc.limits.speed is None or sc.limits.accel is None):
            progress(f"like-for-like limits: smootherstep, seeds 0-{len(LIMIT_SEEDS) - 1}")
        lim = like_for_like_limits(pb, kind, duration)
        cmp.limits = lim
        factory = Design("nlp", options, lim.speed, lim.accel)
    else:
        factory = Design(name)
    try:
        _closed_loop(cmp, name, factory, seeds, kind, duration, client)
    except PlanningError as exc:
        if not (keep and name == "nlp"):
            raise
        cmp.failures["nlp closed loop"] = exc
        if exc.proven:
            return      # a bound proves that no plan certifies from the exit state: the
            #             offline plan, whose excursions start there too, cannot either
    if offline:
        if progress:
            progress(f"offline plan: {name}")
        kw = {"vmax": cmp.limits.speed, "amax": cmp.limits.accel,
              "options": options} if name == "nlp" else {}
        try:
            with warnings.catch_warnings():   # thin_margins reports it, with the margins
                warnings.simplefilter("ignore", UncertifiedPlanWarning)
                p = plan(pb, name, **kw)
        except PlanningError as exc:
            if not (keep and name == "nlp"):
                raise
            cmp.failures["nlp offline"] = exc
            return
        cmp.plans[name] = p
        cmp.offline_logs[name] = simulate(pb, lambda s, p=p: PlaybackPolicy(s, p),
                                          seeds=[seeds[0]], disturbance="adversarial",
                                          duration=playback_duration(
                                              p, pb.scenario.simulation.dt))


def _closed_loop(cmp, name, factory, seeds, kind, duration, client):
    """The closed-loop runs of one design of :func:`compare`, their figures in ``cmp``."""
    pb = cmp.problem
    if len(seeds) > LOGGED_RUNS:
        # many runs: figures streamed by the batched Monte Carlo (here or on the client's
        # cluster); a log of the first LOGGED_RUNS runs only, for the plots and the
        # per-cycle crossings
        if client is not None:
            per = montecarlo_figures(pb, factory, seeds, client=client, disturbance=kind,
                                     duration=duration)
        else:
            per = montecarlo(pb, factory, seeds, disturbance=kind, duration=duration).figures
        logs = simulate(pb, factory, seeds=seeds[:LOGGED_RUNS], disturbance=kind,
                        duration=duration, progress=None)
    else:
        logs = simulate(pb, factory, seeds=seeds, disturbance=kind, duration=duration,
                        progress=None)
        per = [figures(lg, pb) for lg in logs]
    cmp.logs[name], cmp.per_run[name], cmp.figures[name] = logs, per, average(per)


@dataclass(frozen=True)
class PlanMargins:
    """The margins the thin-margin warning reads (:func:`plan_margins`); ``inf`` where the plan
    has no such phase.

    Attributes
    ----------
    V_M_share : float
        ``(V_M - max Vbar) / V_M`` after the first stable phase.
    inside : float
        Smallest depth of the state's reach in the stable phases that start certainly inside
        (m).
    cushion : float
        Smallest depth of the reach at the end of an excursion (m).
    """

    V_M_share: float
    inside: float
    cushion: float


def plan_margins(p: Plan) -> PlanMargins:
    """The certificate's margins of a plan, as the thin-margin warning reads them.

    ``V_M_share``: ``(V_M - max Vbar) / V_M`` after the first stable phase; ``inside`` (m):
    the smallest depth of the state's reach in the stable phases that start certainly inside
    (a first stable phase that starts uncertain has a margin of 0 by construction, at the
    instant the state becomes certainly inside, and says nothing about robustness);
    ``cushion`` (m): the smallest depth of the reach at the end of an excursion. ``inf``
    where the plan has no such phase.

    Examples
    --------
    >>> from planner import plan
    >>> m = plan_margins(plan("paper-experiment", design="smootherstep", cycles=1))
    >>> m.inside > 0.5, m.cushion > 0
    (True, True)
    """
    cert = p.certificate
    pb = p.problem
    t = cert.t
    x = p.reference(t)[0]
    geo = p.trajectory.geometry
    sd = geo.signed_distance(x[:, list(geo.position)], t)
    depth = -(sd + cert.E1 + cert.E2)
    inside = math.inf
    for kind, a, b in phase_intervals(p.trajectory):
        if kind != "stable":
            continue
        idx = np.flatnonzero((t >= a - 1e-12) & (t <= b + 1e-12))
        if idx.size == 0 or not cert.certain[idx[0]]:
            continue
        low = idx[cert.Vbar[idx] <= pb.V_T * (1 + 1e-9)]
        end = low[0] if low.size else idx[-1]
        inside = min(inside, float(depth[idx[0]:end + 1].min()))
    return PlanMargins(cert.margins.V_M / pb.V_M, inside, cert.margins.cushion)


def thin_margins(p: Plan, *, depth: float | None = None, vm_share: float | None = None):
    """One-line warnings for a plan whose certificate fails or holds with thin margins.

    Thin: a depth margin (``inside``, ``cushion`` of :func:`plan_margins`) below ``depth``
    metres (default :data:`THIN_DEPTH_M`, 5 mm), or a ``V_M`` margin below ``vm_share`` of
    ``V_M`` (default :data:`THIN_VM_SHARE`, 5 %). Such a plan is safe for the model (every
    disturbance within ``dbar``), but unmodelled effects (actuator lag, measurement noise, a
    larger disturbance) eat the margins first; see :mod:`sim.robustness`.

    Examples
    --------
    >>> from planner import plan
    >>> p = plan("paper-experiment", design="nlp", cycles=1)
    >>> thin_margins(p), len(thin_margins(p, depth=1.0))
    ([], 1)
    """
    depth = THIN_DEPTH_M if depth is None else depth
    vm_share = THIN_VM_SHARE if vm_share is None else vm_share
    name = f"{p.design} offline plan"
    cert = p.certificate
    if not cert.passed:
        return [f"{name} is not certified: {cert.failures[0]}"
                + (" (more in its plan file)" if len(cert.failures) > 1 else "")]
    m = plan_margins(p)
    thin = []
    if m.V_M_share < vm_share:
        thin.append(f"V_M margin {m.V_M_share:.1%} of V_M < {vm_share:.0%}")
    for key in ("inside", "cushion"):
        if getattr(m, key) < depth:
            thin.append(f"{key} margin {getattr(m, key) * 1e3:.2f} mm < {depth * 1e3:g} mm")
    if not thin:
        return []
    return [f"{name} has thin certificate margins ({'; '.join(thin)}): safe within the model, "
            f"but unmodelled lag, noise or a larger disturbance may violate the bounds"]


def reference_csv(p: Plan, dt: float) -> str:
    """``reference-<design>.csv``: ``t``, ``x<i>``, ``xdot<i>``, ``phase`` on a uniform grid."""
    n = int(round(p.duration / dt))
    t = np.arange(n + 1) * dt
    x, xd, _, ph = p.reference(t)
    dim = x.shape[1]
    buf = io.StringIO()
    w = csv.writer(buf, lineterminator="\n")
    w.writerow(["t"] + [f"x{i}" for i in range(dim)] + [f"xdot{i}" for i in range(dim)]
               + ["phase"])
    for k in range(t.size):
        w.writerow([f"{t[k]:.6f}"] + [f"{v:.9g}" for v in x[k]] + [f"{v:.9g}" for v in xd[k]]
                   + [PHASES[ph[k]]])
    return buf.getvalue()


def _json_default(o):
    if isinstance(o, (np.floating, np.integer)):
        return o.item()
    if isinstance(o, np.ndarray):
        return o.tolist()
    raise TypeError(f"not JSON serialisable: {type(o)}")


def _clean(o):
    """NaN and infinities become null (JSON has none)."""
    if isinstance(o, dict):
        return {k: _clean(v) for k, v in o.items()}
    if isinstance(o, (list, tuple)):
        return [_clean(v) for v in o]
    if isinstance(o, (float, np.floating)) and not np.isfinite(o):
        return None
    return o


def _figures_png(cmp: Comparison) -> dict:
    """Rendered figures, name -> PNG bytes (made without pyplot: no backend is touched)."""
    from planner import plotting

    out = {}
    names = list(cmp.logs)
    pb = cmp.problem
    drawers = {"trajectory": plotting.plot_trajectory, "z_norm": plotting.plot_z,
               "lyapunov": plotting.plot_lyapunov}
    for key, draw in drawers.items():
        shape = (1, len(names)) if key == "trajectory" else (len(names), 1)
        size = (5 * len(names), 5) if key == "trajectory" else (8, 2.8 * len(names))
        fig, axes = new_figure(*shape, figsize=size)
        for ax, name in zip(axes.ravel(), names):
            draw(cmp.logs[name][0], pb, ax=ax, title=f"{pb.name}: {name} (seed "
                                                    f"{cmp.logs[name][0].seed})")
        out[f"{key}.png"] = figure_png(fig)
    return out


def write_outputs(cmp: Comparison, out_dir: Path | None, report_file: Path | None = None,
                  *, figures_too: bool = True) -> list[Path]:
    """Write plans, references, the report and figures; all or nothing.

    Every file's content is made first (figures included); then every file is written to a
    temporary name in its folder and renamed over its target. When anything fails, the files
    already renamed are restored (or removed, if they did not exist), the temporary files
    removed, and the folders this call created removed: the file system is left as it was
    found, and the exception propagates.
    """
    files: dict[Path, bytes] = {}
    report = json.dumps(_clean(cmp.report()), indent=2, default=_json_default).encode()
    if out_dir is not None:
        out_dir = Path(out_dir)
        for name, p in cmp.plans.items():
            files[out_dir / f"plan-{name}.json"] = json.dumps(
                _clean(p.to_dict()), indent=2, default=_json_default).encode()
            files[out_dir / f"reference-{name}.csv"] = reference_csv(
                p, cmp.problem.scenario.simulation.dt).encode()
        files[out_dir / "report.json"] = report
        if figures_too:
            for name, data in _figures_png(cmp).items():
                files[out_dir / name] = data
    if report_file is not None:
        files[Path(report_file)] = report
    return write_files(files)


def write_files(files: dict) -> list[Path]:
    """Write ``{path: bytes}`` all or nothing (see :func:`write_outputs`); returns the paths.

    Examples
    --------
    >>> import pathlib, tempfile
    >>> d = pathlib.Path(tempfile.mkdtemp())
    >>> [p.name for p in write_files({d / "new" / "a.txt": b"1", d / "b.txt": b"2"})]
    ['a.txt', 'b.txt']
    """
    files = {Path(p): data for p, data in files.items()}
    mask = os.umask(0)
    os.umask(mask)
    created: list[Path] = []       # folders made here, outermost first
    temps: dict[Path, str] = {}    # target -> temporary file
    backups: dict[Path, str] = {}  # target -> link to the content it had
    done: list[Path] = []          # targets renamed into place
    ok = False
    try:
        for path in files:
            missing = [d for d in [path.parent, *path.parent.parents] if not d.exists()]
            for d in reversed(missing):
                d.mkdir()
                created.append(d)
        for path, data in files.items():
            if path.is_dir():
                raise IsADirectoryError(f"{path} is a folder, not a file")
            fd, tmp = tempfile.mkstemp(prefix=f".{path.name}.", suffix=".tmp", dir=path.parent)
            temps[path] = tmp
            with os.fdopen(fd, "wb") as fh:
                fh.write(data)
                fh.flush()
                os.fsync(fh.fileno())
            os.chmod(tmp, 0o666 & ~mask)
        for path in files:
            if path.exists():
                fd, bk = tempfile.mkstemp(prefix=f".{path.name}.", suffix=".bak",
                                          dir=path.parent)
                os.close(fd)
                backups[path] = bk
                shutil.copy2(path, bk)
        for path, tmp in temps.items():
            os.replace(tmp, path)
            done.append(path)
        ok = True
    finally:
        if not ok:
            for path in reversed(done):
                try:
                    if path in backups:
                        os.replace(backups.pop(path), path)
                    else:
                        path.unlink()
                except OSError:
                    pass
        for tmp in list(temps.values()) + list(backups.values()):
            try:
                if os.path.lexists(tmp):
                    os.unlink(tmp)
            except OSError:
                pass
        if not ok:
            for d in reversed(created):
                try:
                    d.rmdir()
                except OSError:
                    pass
    return done
