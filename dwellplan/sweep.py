"""Sweeps: a grid of scenario fields and NLP options, times seeds, with one table and one figure.

A sweep file (TOML) names a scenario, the designs, the seeds and a ``[grid]`` of values::

    scenario = "paper-simulation"   # a built-in name or a scenario file (relative to this one)
    designs = ["nlp", "smootherstep"]
    seeds = 20                      # seeds 0 to 19, or a list: [3, 7, 11]
    duration = 10.0                 # optional: mission time of each run (s)
    disturbance = "uniform"         # optional: uniform, bounded, adversarial, none
    batch = 1000                    # optional: runs advanced together at most

    [nlp]                           # optional: the NLP's options and limits
    vmax = 5.54                     # used when the scenario sets no limits.speed
    amax = 37.6

    [grid]                          # every combination, for every design it applies to
    "limits.speed" = [4.5, 5.54]    # a scenario field: "section.field"
    "bounds.V_M" = [0.15, 0.2025]
    transitions = ["paper-blends", "quintic"]   # an NLP option (NlpOptions), or vmax, amax

Scenario fields apply to every design, NLP options to the NLP only (the paper's design runs
once per combination of scenario fields). Every combination is checked before anything runs
(``Scenario.replace``: one line naming the field). :func:`sweep` runs the grid here or on a
cluster (:mod:`sim.distributed`); :class:`SweepResult` gives the table (one row per grid point
and design: the figures' means and spreads over the seeds, and the failed runs) and the figure
(on-path share against the first swept field).
"""

from __future__ import annotations

import csv
import difflib
import io
import itertools
import math
import time
import tomllib
from dataclasses import dataclass, field, fields
from numbers import Real
from pathlib import Path

from planner.nlp import NlpOptions
from planner.plan import DESIGNS
from planner.plotting import COLORS, figure_png, new_figure
from planner.problem import as_problem
from planner.scenario import (
    DISTURBANCE_KINDS,
    MOTION_KEYS,
    Scenario,
    ScenarioError,
    load_scenario,
)
from sim.distributed import FigureStats, batch_size, connect, summarize
from sim.jobs import Design, jobs_for
from sim.metrics import FIGURES

__all__ = ["SweepError", "SweepSpec", "SweepPoint", "SweepRow", "SweepResult", "load_sweep",
           "sweep_from_dict", "sweep", "OPTION_KEYS", "TOP_KEYS", "MAX_POINTS"]

OPTION_KEYS = tuple(f.name for f in fields(NlpOptions) if f.name != "solver_options") + (
    "vmax", "amax")
"""Keys of ``[nlp]`` and the option keys of ``[grid]``: :class:`~planner.nlp.NlpOptions`
fields (``solver_options`` aside) and the NLP's limits."""

TOP_KEYS = ("scenario", "designs", "seeds", "duration", "disturbance", "batch", "nlp", "grid")
"""Keys of a sweep file."""

DISTURBANCES = DISTURBANCE_KINDS

MAX_POINTS = 10000
"""Most rows (grid points times designs) a sweep may have."""

_SECTIONS = tuple(f.name for f in fields(Scenario) if f.name != "name")


class SweepError(ScenarioError):
    """A sweep that cannot be run; the message is one line naming the key."""


def _show(v) -> str:
    if isinstance(v, bool):
        return "true" if v else "false"
    if isinstance(v, str):
        return f'"{v}"'
    if isinstance(v, (list, tuple)):
        return "[" + ", ".join(_show(x) for x in v) + "]"
    return repr(v) if isinstance(v, float) else str(v)


def _hint(key: str, names) -> str:
    close = difflib.get_close_matches(str(key), list(names), n=1)
    return f"; did you mean {close[0]!r}?" if close else ""


def _tuples(v):
    """TOML lists as tuples (scenario fields are hashable)."""
    return tuple(_tuples(x) for x in v) if isinstance(v, list) else v


def _is_number(v) -> bool:
    return isinstance(v, Real) and not isinstance(v, bool)


_OPTION_DEFAULTS = {f.name: f.default for f in fields(NlpOptions) if f.name != "solver_options"}


def _check_option(where: str, key: str, value) -> None:
    """The type of one NLP option value (the ranges are NlpOptions')."""
    if key in ("vmax", "amax"):
        if not _is_number(value) or not math.isfinite(value) or value <= 0:
            raise SweepError(f"{where}{key} = {_show(value)}: must be a number > 0 (m/s, m/s^2)")
        return
    default = _OPTION_DEFAULTS[key]
    if key == "remeasure":
        ok, what = value is None or _is_number(value), "a time in s"
    elif isinstance(default, bool):
        ok, what = isinstance(value, bool), "true or false"
    elif isinstance(default, int):
        ok, what = isinstance(value, int) and not isinstance(value, bool) and value >= 1, \
            "an integer >= 1"
    elif isinstance(default, float):
        ok, what = _is_number(value) and math.isfinite(value) and value >= 0, "a number >= 0"
    else:
        ok, what = isinstance(value, str), "a string"
    if not ok:
        raise SweepError(f"{where}{key} = {_show(value)}: must be {what}")


@dataclass(frozen=True)
class SweepPoint:
    """One row of a sweep: a design at one grid point.

    Attributes
    ----------
    design : str
    values : tuple
        ``(key, value)`` of the grid keys that apply to the design, in grid order.
    scenario : Scenario
        The base scenario with the point's scenario fields.
    policy : Design
        The design with the point's options and limits, as the runs get it.
    """

    design: str
    values: tuple
    scenario: Scenario = field(repr=False)
    policy: Design = field(repr=False)

    def label(self) -> str:
        """``"nlp, limits.speed = 4.5, transitions = quintic"``."""
        return ", ".join([self.design] + [f"{k} = {_plain(v)}" for k, v in self.values])


def _plain(v) -> str:
    return v if isinstance(v, str) else _show(v)


@dataclass(frozen=True)
class SweepSpec:
    """A grid of scenario fields and NLP options, times seeds; checked when built.

    Attributes
    ----------
    scenario : Scenario
        The base scenario (``duration``, when given, is its ``simulation.duration``).
    grid : tuple
        ``(key, values)`` pairs in order: ``"section.field"`` keys of the scenario, and NLP
        option keys (:data:`OPTION_KEYS`). A dict is taken too.
    designs : tuple of str
    seeds : tuple of int
        An integer ``n`` is taken as seeds ``0 .. n-1``.
    options : NlpOptions
        The NLP's options at every point, before the grid's.
    vmax, amax : float or None
        The NLP's limits where the scenario sets none.
    disturbance : str or None
        Override of the scenario's disturbance kind.
    duration : float or None
        Mission time of each run (s).
    batch : int
        Runs advanced together at most.
    name : str
        Stem of the output files (``<name>.csv``, ``<name>.png``).
    points : tuple of SweepPoint
        The rows, built and checked from the rest.

    Examples
    --------
    >>> spec = SweepSpec(load_scenario("paper-simulation"), {"limits.speed": [5.0, 6.0]},
    ...                  designs=("smootherstep",), seeds=2)
    >>> [p.label() for p in spec.points]
    ['smootherstep, limits.speed = 5.0', 'smootherstep, limits.speed = 6.0']
    >>> SweepSpec(load_scenario("paper-simulation"), {"limits.sped": [5.0]})
    ... # doctest: +ELLIPSIS
    Traceback (most recent call last):
    ...
    dwellplan.sweep.SweepError: [grid] "limits.sped" = [5.0]: unknown key of [limits]; ...
    """

    scenario: Scenario
    grid: tuple
    designs: tuple = DESIGNS
    seeds: tuple = tuple(range(5))
    options: NlpOptions = field(default_factory=NlpOptions)
    vmax: float | None = None
    amax: float | None = None
    disturbance: str | None = None
    duration: float | None = None
    batch: int = 1000
    name: str = "sweep"
    points: tuple = field(init=False, repr=False)

    def __post_init__(self):
        grid = self.grid.items() if isinstance(self.grid, dict) else self.grid
        object.__setattr__(self, "grid", tuple((str(k), tuple(_tuples(list(v)))
                                                if isinstance(v, (list, tuple)) else v)
                                               for k, v in grid))
        object.__setattr__(self, "seeds", _seeds(self.seeds))
        object.__setattr__(self, "designs", _designs(self.designs))
        if isinstance(self.batch, bool) or not isinstance(self.batch, int) or \
                not 1 <= self.batch <= 100000:
            raise SweepError(f"batch = {_show(self.batch)}: must be an integer from 1 to 100000")
        if not isinstance(self.options, NlpOptions):
            raise SweepError(f"options = {self.options!r}: must be an NlpOptions")
        for key in ("vmax", "amax"):
            if getattr(self, key) is not None:
                _check_option("[nlp] ", key, getattr(self, key))
        base = self.scenario
        if self.duration is not None:
            if not _is_number(self.duration):
                raise SweepError(f"duration = {_show(self.duration)}: must be a number (s)")
            base = base.replace(simulation__duration=float(self.duration))
        if self.disturbance is not None:
            if self.disturbance not in DISTURBANCES:
                raise SweepError(f"disturbance = {_show(self.disturbance)}: allowed: "
                                 + ", ".join(repr(d) for d in DISTURBANCES)
                                 + _hint(self.disturbance, DISTURBANCES))
        object.__setattr__(self, "scenario", base)
        object.__setattr__(self, "points", tuple(self._points()))

    # -- the grid ---------------------------------------------------------------------------
    def _axes(self):
        if not self.grid:
            raise SweepError("[grid]: give at least one key = [values]: a scenario field as "
                             "\"section.field\" or an NLP option (" + ", ".join(OPTION_KEYS)
                             + ")")
        axes = []
        for key, values in self.grid:
            where = f'[grid] "{key}"' if "." in key else f"[grid] {key}"
            if not isinstance(values, tuple) or not values:
                raise SweepError(f"{where} = {_show(values)}: must be a non-empty list of values")
            if len(set(map(repr, values))) != len(values):
                raise SweepError(f"{where} = {_show(values)}: the values must differ")
            if "." in key:
                sec, _, name = key.partition(".")
                if sec not in _SECTIONS:
                    raise SweepError(f"{where} = {_show(values)}: unknown section {sec!r}"
                                     f"{_hint(sec, _SECTIONS)} (allowed: "
                                     f"{', '.join(_SECTIONS)})")
                section = getattr(self.scenario, sec)
                if isinstance(section, tuple):
                    raise SweepError(f"{where}: the scenario has several [[regions]]; a sweep "
                                     f"changes one [region] only")
                names = [f.name for f in fields(section)]
                if sec == "system" and name.startswith("parameters."):
                    par = name.split(".", 1)[1]
                    known = list(section.parameters)
                    if par not in known:
                        raise SweepError(f"{where} = {_show(values)}: unknown drift parameter "
                                         f"{par!r}{_hint(par, known)} (the scenario's "
                                         f"system.parameters: {', '.join(known) or 'none'})")
                    axes.append((key, values, "scenario"))
                    continue
                if sec == "region" and name.startswith("motion."):
                    if section.motion is None:
                        raise SweepError(f"{where}: the scenario's region has no motion "
                                         f"([region.motion]) to vary")
                    known = list(MOTION_KEYS[section.motion.kind])
                    sub = name.split(".", 1)[1]
                    if sub not in known:
                        raise SweepError(f"{where} = {_show(values)}: not a key of the "
                                         f"region's {section.motion.kind!r} motion"
                                         f"{_hint(sub, known)} (its keys: {', '.join(known)})")
                    axes.append((key, values, "scenario"))
                    continue
                if name not in names:
                    raise SweepError(f"{where} = {_show(values)}: unknown key of [{sec}]"
                                     f"{_hint(name, names)} (allowed: {', '.join(names)})")
                axes.append((key, values, "scenario"))
            else:
                if key not in OPTION_KEYS:
                    raise SweepError(f"{where} = {_show(values)}: unknown key"
                                     f"{_hint(key, OPTION_KEYS)} (allowed: a scenario field "
                                     f"as \"section.field\", or an NLP option: "
                                     f"{', '.join(OPTION_KEYS)})")
                if "nlp" not in self.designs:
                    raise SweepError(f"{where}: an option of the NLP design, but designs = "
                                     f"{_show(list(self.designs))}")
                for v in values:
                    _check_option("[grid] ", key, v)
                axes.append((key, values, "option"))
        return axes

    def _points(self):
        axes = self._axes()
        scenarios = {}
        for combo in itertools.product(*[[(k, v) for v in vals] for k, vals, _ in axes]):
            scen = tuple((k, v) for (k, v), (_, _, kind) in zip(combo, axes)
                         if kind == "scenario")
            if scen not in scenarios:
                scenarios[scen] = self._scenario(scen)
        points = []
        for design in self.designs:
            use = [a for a in axes if design == "nlp" or a[2] == "scenario"]
            for combo in itertools.product(*[[(k, v) for v in vals] for k, vals, _ in use]):
                scen = tuple((k, v) for (k, v), (_, _, kind) in zip(combo, use)
                             if kind == "scenario")
                opts = {k: v for (k, v), (_, _, kind) in zip(combo, use) if kind == "option"}
                sc = scenarios[scen]
                points.append(SweepPoint(design, combo, sc, self._design(design, sc, opts,
                                                                          combo)))
                if len(points) > MAX_POINTS:
                    raise SweepError(f"[grid]: more than {MAX_POINTS} rows (grid points times "
                                     f"designs): split the sweep")
        return points

    def _scenario(self, values) -> Scenario:
        """The base scenario with the point's scenario fields, checked (one line)."""
        sc = self.scenario
        try:
            if values:
                fields_ = {k: v for k, v in values if not k.startswith("system.parameters.")}
                params = {k.split(".", 2)[2]: v for k, v in values
                          if k.startswith("system.parameters.")}
                if params:   # a drift parameter: the expressions' names (system.parameters)
                    fields_["system.parameters"] = {**sc.system.parameters, **params}
                sc = sc.replace(fields_)
        except ScenarioError as exc:
            raise SweepError(f"[grid] {exc}{_at(values)}") from None
        if self.disturbance in ("bounded", "adversarial") and sc.dbar <= 0:
            raise SweepError(f"disturbance = {_show(self.disturbance)}: the scenario's "
                             f"disturbance bound is 0{_at(values)}; set disturbance.bound")
        return sc

    def _design(self, design: str, sc: Scenario, opts: dict, combo) -> Design:
        """The design of one point: options from ``[nlp]`` and the grid, the limits."""
        if design != "nlp":
            return Design(design)
        if not as_problem(sc).nlp_geometry:
            raise SweepError(f"designs = {_show(list(self.designs))}: the NLP design handles a "
                             f"disk region and a circle path for now; this scenario has "
                             f"{len(sc.regions)} region(s) of kind "
                             f"{', '.join(r.kind for r in sc.regions)} and a {sc.path.kind} path")
        limits = {k: opts.pop(k, getattr(self, k)) for k in ("vmax", "amax")}
        own = {"vmax": sc.limits.speed, "amax": sc.limits.accel}
        for key, field_name in (("vmax", "limits.speed"), ("amax", "limits.accel")):
            if own[key] is not None and limits[key] is not None:
                raise SweepError(f"{key} = {_show(limits[key])}: the scenario sets "
                                 f"{field_name} = {_show(own[key])}, which the NLP takes; give "
                                 f"one of them{_at(combo)}")
            if own[key] is not None:
                limits[key] = own[key]
        base = {f.name: getattr(self.options, f.name) for f in fields(NlpOptions)}
        try:
            options = NlpOptions(**{**base, **opts})
        except ValueError as exc:
            raise SweepError(f"[grid] {' '.join(str(exc).split())}{_at(combo)}") from None
        return Design("nlp", options, limits["vmax"], limits["amax"])

    @property
    def runs(self) -> int:
        """Closed-loop runs of the whole sweep."""
        return len(self.points) * len(self.seeds)


def _at(values) -> str:
    return (" (at " + ", ".join(f"{k} = {_show(v)}" for k, v in values) + ")") if len(
        values) > 1 else ""


def _seeds(seeds) -> tuple:
    if isinstance(seeds, int) and not isinstance(seeds, bool):
        if not 1 <= seeds <= 10 ** 7:
            raise SweepError(f"seeds = {seeds}: must be a count from 1 to 10000000, or a list "
                             f"of seeds")
        return tuple(range(seeds))
    if isinstance(seeds, range):
        seeds = list(seeds)
    if not isinstance(seeds, (list, tuple)) or not seeds or not all(
            isinstance(s, int) and not isinstance(s, bool) and 0 <= s < 2 ** 32 for s in seeds):
        raise SweepError(f"seeds = {_show(seeds)}: must be a count (seeds 0 to n-1) or a "
                         f"non-empty list of integers from 0 to 2^32 - 1")
    if len(set(seeds)) != len(seeds):
        raise SweepError(f"seeds = {_show(list(seeds))}: each seed once")
    return tuple(seeds)


def _designs(designs) -> tuple:
    if isinstance(designs, str):
        designs = [designs]
    if not isinstance(designs, (list, tuple)) or not designs or any(
            d not in DESIGNS for d in designs) or len(set(designs)) != len(designs):
        bad = next((d for d in designs if d not in DESIGNS), None) if isinstance(
            designs, (list, tuple)) else None
        raise SweepError(f"designs = {_show(designs)}: a non-empty list of different names "
                         f"from {', '.join(repr(d) for d in DESIGNS)}"
                         + (_hint(bad, DESIGNS) if isinstance(bad, str) else ""))
    return tuple(designs)


def sweep_from_dict(data: dict, *, name: str = "sweep", folder: Path | None = None,
                    scenario=None) -> SweepSpec:
    """A sweep from the content of a sweep file.

    ``folder``: where a relative ``scenario`` path is looked up; ``scenario``: the scenario
    when the file names none (default ``paper-simulation``; naming one in both places is an
    error).

    Examples
    --------
    >>> spec = sweep_from_dict({"designs": ["nlp"], "seeds": [1, 2],
    ...                         "nlp": {"vmax": 5.54, "amax": 37.6},
    ...                         "grid": {"transitions": ["paper-blends", "quintic"]}})
    >>> [p.policy.options.transitions for p in spec.points], spec.seeds
    (['paper-blends', 'quintic'], (1, 2))
    >>> sweep_from_dict({"grid": {"transition": ["free"]}})  # doctest: +ELLIPSIS
    Traceback (most recent call last):
    ...
    dwellplan.sweep.SweepError: [grid] transition = ["free"]: unknown key; did you mean ...
    """
    if not isinstance(data, dict):
        raise SweepError("sweep: must be a table of keys")
    for key in data:
        if key not in TOP_KEYS:
            raise SweepError(f"{key} = {_show(data[key])}: unknown key{_hint(key, TOP_KEYS)} "
                             f"(allowed: {', '.join(TOP_KEYS)})")
    for key in ("nlp", "grid"):
        if key in data and not isinstance(data[key], dict):
            raise SweepError(f"{key} = {_show(data[key])}: must be a table ([{key}])")
    if "scenario" in data and scenario is not None:
        raise SweepError(f"scenario = {_show(data['scenario'])}: the command names a scenario "
                         f"too ({_show(getattr(scenario, 'name', scenario))}); give it in one "
                         f"place")
    source = data.get("scenario", scenario if scenario is not None else "paper-simulation")
    if isinstance(source, Scenario):
        sc = source
    else:
        if not isinstance(source, str):
            raise SweepError(f"scenario = {_show(source)}: must be a built-in name or a file")
        path = Path(source)
        if folder is not None and "scenario" in data and not path.is_absolute() and \
                (Path(folder) / path).is_file():
            source = str(Path(folder) / path)
        sc = load_scenario(source)
    nlp = dict(data.get("nlp", {}))
    for key, value in nlp.items():
        if key not in OPTION_KEYS:
            raise SweepError(f"[nlp] {key} = {_show(value)}: unknown key{_hint(key, OPTION_KEYS)}"
                             f" (allowed: {', '.join(OPTION_KEYS)})")
        _check_option("[nlp] ", key, value)
    grid = data.get("grid", {})
    for key in grid:
        if key in nlp:
            raise SweepError(f"{key}: given in [nlp] and in [grid]; give it once")
    vmax, amax = nlp.pop("vmax", None), nlp.pop("amax", None)
    try:
        options = NlpOptions(**nlp)
    except ValueError as exc:
        raise SweepError(f"[nlp] {' '.join(str(exc).split())}") from None
    kw = {k: data[k] for k in ("designs", "seeds", "duration", "disturbance", "batch")
          if k in data}
    return SweepSpec(sc, tuple(grid.items()), options=options, vmax=vmax, amax=amax, name=name,
                     **kw)


def load_sweep(path, *, scenario=None) -> SweepSpec:
    """A sweep file (TOML; the format is in the module's notes).

    ``scenario``: the scenario when the file names none. Errors are one line
    (:class:`SweepError`), the file's name first.
    """
    path = Path(path)
    try:
        text = path.read_bytes().decode("utf-8-sig")
    except OSError as exc:
        raise SweepError(f"{path}: cannot be read: {' '.join(str(exc).split())}") from None
    except UnicodeDecodeError:
        raise SweepError(f"{path}: not UTF-8 text (TOML files are UTF-8)") from None
    try:
        data = tomllib.loads(text)
    except tomllib.TOMLDecodeError as exc:
        raise SweepError(f"{path}: TOML syntax error: {' '.join(str(exc).split())}") from None
    stem = "".join(ch if ch.isalnum() or ch in "-_." else "_" for ch in path.stem) or "sweep"
    try:
        return sweep_from_dict(data, name=stem, folder=path.parent, scenario=scenario)
    except ScenarioError as exc:
        raise SweepError(f"{path}: {exc}") from None


# -- running it ------------------------------------------------------------------------------

@dataclass(frozen=True)
class SweepRow:
    """One design at one grid point, reduced over the seeds.

    Attributes
    ----------
    point : SweepPoint
    stats : FigureStats
        Means and spreads of the figures over the seeds, and the failed runs.
    """

    point: SweepPoint
    stats: FigureStats


@dataclass(frozen=True)
class SweepResult:
    """What a sweep gives: one row per grid point and design.

    Attributes
    ----------
    spec : SweepSpec
    rows : tuple of SweepRow
        In the order of ``spec.points``.
    wall_s : float
        Wall time of the runs (s).
    workers : int
        Worker threads of the cluster (0: in this process).
    """

    spec: SweepSpec
    rows: tuple
    wall_s: float = 0.0
    workers: int = 0

    @property
    def failures(self) -> int:
        return sum(r.stats.failures for r in self.rows)

    def csv(self) -> str:
        """The table: ``design``, the grid keys, ``runs``, ``failures``, ``violations``, then
        ``<figure>_mean`` and ``<figure>_std`` of every figure, and ``failed`` (the kept failed
        runs: seed, error, message)."""
        keys = [k for k, _ in self.spec.grid]
        buf = io.StringIO()
        w = csv.writer(buf, lineterminator="\n")
        w.writerow(["design", *keys, "runs", "failures", "violations"]
                   + [f"{f}_{s}" for f in FIGURES for s in ("mean", "std")] + ["failed"])
        for row in self.rows:
            have = dict(row.point.values)
            st = row.stats
            w.writerow([row.point.design, *[_cell(have[k]) if k in have else "" for k in keys],
                        st.runs, st.failures, st.violations]
                       + [_cell(getattr(getattr(st, s), f)) for f in FIGURES
                          for s in ("mean", "std")]
                       + [" | ".join(str(r) for r in st.failed)
                          + (f" | ... ({st.failures - len(st.failed)} more)"
                             if st.failures > len(st.failed) else "")])
        return buf.getvalue()

    def figure_png(self) -> bytes:
        """On-path share (mean, bars one standard deviation) against the first swept field,
        one line per design and combination of the other keys (PNG, made without pyplot)."""
        key, values = self.spec.grid[0]
        numeric = all(_is_number(v) for v in values)
        xs = [float(v) for v in values] if numeric else list(range(len(values)))
        where = dict(zip(map(repr, values), xs))
        lines: dict = {}
        for row in self.rows:
            have = dict(row.point.values)
            rest = ", ".join(f"{k} = {_plain(v)}" for k, v in row.point.values if k != key)
            label = row.point.design + (f", {rest}" if rest else "")
            x = where[repr(have[key])] if key in have else None
            lines.setdefault(label, []).append(
                (x, row.stats.mean.on_path_share, row.stats.std.on_path_share, row.point.design))
        fig, axes = new_figure(figsize=(7, 4.5))
        ax = axes[0, 0]
        for label, pts in lines.items():
            design = pts[0][3]
            color = COLORS.get(design) if len(lines) <= 2 else None
            if pts[0][0] is None:   # the key does not apply to this design: a level line
                y = pts[0][1]
                ax.plot([min(xs), max(xs)], [y, y], "--", color=color, label=label)
                continue
            pts.sort(key=lambda p: p[0])
            ax.errorbar([p[0] for p in pts], [p[1] for p in pts],
                        yerr=[0.0 if math.isnan(p[2]) else p[2] for p in pts], fmt="o-",
                        capsize=3, color=color, label=label)
        if not numeric:
            ax.set_xticks(xs)
            ax.set_xticklabels([_plain(v) for v in values])
        ax.set_xlabel(key)
        ax.set_ylabel("on-path share (mean, bars: 1 std over seeds)")
        ax.set_title(f"{self.spec.name}: {self.spec.scenario.name}, {len(self.spec.seeds)} "
                     f"seeds per point", fontsize=10)
        ax.legend(fontsize=7, loc="best")
        return figure_png(fig)

    def summary(self) -> str:
        """The lines printed by ``optimize --sweep``: one per row."""
        sp = self.spec
        where = f"{self.workers} worker threads" if self.workers else "in this process"
        lines = [f"{sp.name}: {sp.scenario.name}, {len(sp.points)} rows x {len(sp.seeds)} seeds"
                 f" = {sp.runs} runs, {where}, {self.wall_s:.1f} s"]
        labels = [r.point.label() for r in self.rows]
        width = max(len(s) for s in labels)
        lines.append(f"{'row':{width}s}  {'runs':>6s} {'failed':>6s} {'on-path share':>22s} "
                     f"{'violations':>10s}")
        for label, r in zip(labels, self.rows):
            m, s = r.stats.mean.on_path_share, r.stats.std.on_path_share
            lines.append(f"{label:{width}s}  {r.stats.runs:6d} {r.stats.failures:6d} "
                         f"{m:12.4f} +- {s:<7.2g} {r.stats.violations:10d}")
        return "\n".join(lines)


def _cell(v) -> str:
    if isinstance(v, bool):
        return "true" if v else "false"
    if isinstance(v, float):
        return repr(v)
    if isinstance(v, tuple):
        return _show(v)
    return str(v)


def sweep(spec, *, client=None, workers: int | None = None,
          progress: bool | None = None) -> SweepResult:
    """Run a sweep: every grid point and design, every seed; the figures reduced per row.

    Parameters
    ----------
    spec : SweepSpec or path
        The sweep, or a sweep file (:func:`load_sweep`).
    client : distributed.Client or str, optional
        Run on this cluster (a client, or a scheduler's address); default: in this process.
    workers : int, optional
        Start a local cluster of this many worker processes for the sweep.
    progress : bool, optional
        A bar over runs on stderr; default: only when stderr is a terminal.

    Returns
    -------
    SweepResult
        The same numbers in this process and on any cluster (timing figures aside); a run that
        raises is counted in its row's ``failures`` with its seed and message, and the sweep
        goes on.

    Examples
    --------
    >>> spec = SweepSpec(load_scenario("paper-simulation"), {"design.tolerance": [0.05, 0.2]},
    ...                  designs=("smootherstep",), seeds=2, duration=2.0)
    >>> res = sweep(spec, progress=False)
    >>> [r.stats.runs for r in res.rows], res.csv().splitlines()[0][:37]
    ([2, 2], 'design,design.tolerance,runs,failures')
    """
    if not isinstance(spec, SweepSpec):
        spec = load_sweep(spec)
    if workers is not None:
        if client is not None:
            raise ValueError("give a client or a number of workers, not both")
        with connect(workers=workers) as c:
            return sweep(spec, client=c, progress=progress)
    if isinstance(client, str):
        with connect(client) as c:
            return sweep(spec, client=c, progress=progress)
    tic = time.perf_counter()
    size = batch_size(spec.runs, client, spec.batch)
    jobs = [job for i, p in enumerate(spec.points)
            for job in jobs_for(p.scenario, p.policy, spec.seeds, batch=size,
                                disturbance=spec.disturbance, tag=i)]
    stats = summarize(jobs, client=client, progress=progress)
    threads = int(sum(client.nthreads().values())) if client is not None else 0
    rows = tuple(SweepRow(p, stats[i]) for i, p in enumerate(spec.points))
    return SweepResult(spec, rows, time.perf_counter() - tic, threads)
