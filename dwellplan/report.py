"""The comparison the command, the notebooks and users' scripts run: plans, closed loops, figures."""

from __future__ import annotations

import csv
import io
import json
import os
import tempfile
import tomllib
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from planner.plan import DESIGNS, Plan, PlaybackPolicy, online_policy, plan
from planner.reference import PHASES
from planner.scenario import Scenario, scenario_to_toml
from sim.closed_loop import simulate
from sim.metrics import average_figures, cycle_crossings, figures

__all__ = ["Comparison", "compare", "fair_limits", "write_outputs", "reference_csv"]


@dataclass
class Comparison:
    """Everything one comparison run produced.

    Attributes
    ----------
    scenario : Scenario
        The scenario as given.
    limits : dict
        ``{"speed": ..., "accel": ...}`` given to the NLP (the smootherstep design's own peaks
        unless the scenario sets limits).
    logs : dict
        Design name -> list of closed-loop ``SimLog`` (online policies).
    figures : dict
        Design name -> averaged section 8 figures.
    per_run : dict
        Design name -> list of per-run figures.
    plans : dict
        Design name -> offline :class:`~planner.plan.Plan`.
    offline_logs : dict
        Design name -> closed-loop runs following the offline plan (adversarial disturbance).
    """

    scenario: Scenario
    limits: dict
    logs: dict = field(default_factory=dict)
    figures: dict = field(default_factory=dict)
    per_run: dict = field(default_factory=dict)
    plans: dict = field(default_factory=dict)
    offline_logs: dict = field(default_factory=dict)
    seeds: list = field(default_factory=list)
    disturbance: str = "uniform"

    def report(self) -> dict:
        """Content of ``report.json``."""
        sc = self.scenario
        out = {
            "schema": "dwellplan.report/1",
            "scenario": tomllib.loads(scenario_to_toml(sc)),
            "disturbance": self.disturbance,
            "seeds": list(self.seeds),
            "nlp_limits": self.limits,
            "designs": {name: self.figures[name] for name in self.figures},
            "per_run": self.per_run,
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
                "closed_loop_adversarial": figures(logs[0], sc),
            }
        if "nlp" in self.figures and "smootherstep" in self.figures:
            a = self.figures["smootherstep"]["on_path_share"]
            out["nlp_over_smootherstep_on_path"] = (self.figures["nlp"]["on_path_share"] / a
                                                   if a > 0 else None)
        return out


def fair_limits(scenario: Scenario, smootherstep_figures: dict | None) -> dict:
    """Limits for the NLP: the scenario's, else the smootherstep design's own peaks."""
    lim = scenario.limits
    speed = lim.speed
    accel = lim.accel
    if smootherstep_figures is not None:
        speed = speed if speed is not None else smootherstep_figures["peak_speed"]
        accel = accel if accel is not None else smootherstep_figures["peak_accel"]
    return {"speed": speed, "accel": accel}


def compare(scenario: Scenario, designs=DESIGNS, *, seeds=None, disturbance=None,
            duration=None, offline: bool = True, progress=None) -> Comparison:
    """Run the designs online in closed loop, plan them offline, and gather the figures.

    The smootherstep design runs first; its peak reference speed and acceleration become the
    NLP's limits unless the scenario sets limits.

    Examples
    --------
    >>> from planner import load_scenario
    >>> cmp = compare(load_scenario("paper-simulation"), ["smootherstep"], seeds=[0],
    ...               duration=5.0, offline=False)
    >>> sorted(cmp.figures)
    ['smootherstep']
    """
    sc = scenario
    seeds = list(seeds if seeds is not None else
                 range(sc.simulation.seed, sc.simulation.seed + sc.simulation.runs))
    kind = disturbance or sc.disturbance.kind
    cmp = Comparison(sc, {}, seeds=seeds, disturbance=kind)
    order = [d for d in ("smootherstep", "nlp") if d in designs]
    ss_fig = None
    if "nlp" in order and (sc.limits.speed is None or sc.limits.accel is None):
        # the fair limits come from the smootherstep design's own closed loop
        if "smootherstep" not in order:
            order = ["smootherstep"] + order
    for name in order:
        if progress:
            progress(f"closed loop: {name}, {len(seeds)} runs")
        if name == "nlp":
            lim = fair_limits(sc, ss_fig)
            cmp.limits = lim
            factory = online_policy("nlp", vmax=lim["speed"], amax=lim["accel"])
        else:
            factory = online_policy(name)
        logs = simulate(sc, factory, seeds=seeds, disturbance=kind, duration=duration)
        per = [figures(lg, sc) for lg in logs]
        fig = average_figures(logs, sc)
        if name == "smootherstep":
            ss_fig = fig
        if name in designs:
            cmp.logs[name], cmp.per_run[name], cmp.figures[name] = logs, per, fig
        if offline and name in designs:
            if progress:
                progress(f"offline plan: {name}")
            kw = {"vmax": cmp.limits.get("speed"), "amax": cmp.limits.get("accel")} \
                if name == "nlp" else {}
            p = plan(sc, name, **kw)
            cmp.plans[name] = p
            cmp.offline_logs[name] = simulate(sc, lambda s, p=p: PlaybackPolicy(s, p),
                                              seeds=[seeds[0]], disturbance="adversarial",
                                              duration=p.duration)
    return cmp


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
    """Rendered figures, name -> PNG bytes."""
    from planner import plotting

    plt = plotting._plt()
    out = {}
    names = list(cmp.logs)
    sc = cmp.scenario
    drawers = {"trajectory": plotting.plot_trajectory, "z_norm": plotting.plot_z,
               "lyapunov": plotting.plot_lyapunov}
    for key, draw in drawers.items():
        shape = (1, len(names)) if key == "trajectory" else (len(names), 1)
        size = (5 * len(names), 5) if key == "trajectory" else (8, 2.8 * len(names))
        fig, axes = plt.subplots(*shape, figsize=size, squeeze=False)
        for ax, name in zip(axes.ravel(), names):
            draw(cmp.logs[name][0], sc, ax=ax, title=f"{sc.name}: {name} (seed "
                                                     f"{cmp.logs[name][0].seed})")
        fig.tight_layout()
        buf = io.BytesIO()
        fig.savefig(buf, format="png", dpi=120)
        plt.close(fig)
        out[f"{key}.png"] = buf.getvalue()
    return out


def write_outputs(cmp: Comparison, out_dir: Path | None, report_file: Path | None = None,
                  *, figures_too: bool = True) -> list[Path]:
    """Write plans, references, the report and figures; all or nothing.

    Every file is first written to a temporary name in its folder, then renamed.
    """
    files: dict[Path, bytes] = {}
    report = json.dumps(_clean(cmp.report()), indent=2, default=_json_default).encode()
    if out_dir is not None:
        for name, p in cmp.plans.items():
            files[out_dir / f"plan-{name}.json"] = json.dumps(
                _clean(p.to_dict()), indent=2, default=_json_default).encode()
            files[out_dir / f"reference-{name}.csv"] = reference_csv(
                p, cmp.scenario.simulation.dt).encode()
        files[out_dir / "report.json"] = report
        if figures_too:
            for name, data in _figures_png(cmp).items():
                files[out_dir / name] = data
    if report_file is not None:
        files[report_file] = report
    written, temps = [], []
    try:
        for path, data in files.items():
            path.parent.mkdir(parents=True, exist_ok=True)
            fd, tmp = tempfile.mkstemp(prefix=f".{path.name}.", suffix=".tmp", dir=path.parent)
            temps.append(tmp)
            with os.fdopen(fd, "wb") as fh:
                fh.write(data)
        for (path, _), tmp in zip(files.items(), temps):
            os.replace(tmp, path)
            written.append(path)
    finally:
        for tmp in temps:
            if os.path.exists(tmp):
                os.unlink(tmp)
    return written

