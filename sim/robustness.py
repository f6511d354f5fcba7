"""Robustness beyond the model: both designs under lag, noise and a larger disturbance.

The certificate holds for the model: the plant ``x' = f(x) + v + d`` with ``||d|| <= dbar``,
the commanded ``v`` applied at once, exact measurements inside ``F``. This module runs the
paper's design (:class:`~planner.smootherstep.SmootherstepPolicy`) and the NLP design
(:class:`~planner.nlp.NlpPolicy`, limited to the smootherstep design's own peak reference speed
and acceleration, the rule of ``dwellplan.report.fair_limits``) in closed loop under effects
the model leaves out, one effect at a time, and reports how far the margins carry them:
violations of the guarantees and the largest ``V / V_M`` after the first exit, per design,
effect and level.
"""

from __future__ import annotations

import math
from dataclasses import asdict, dataclass

import numpy as np

from planner.nlp import NlpOptions, NlpPolicy
from planner.policy import PlanningError
from planner.problem import as_problem
from planner.smootherstep import SmootherstepPolicy

from .closed_loop import simulate
from .metrics import figures, violations

__all__ = ["EFFECTS", "RobustnessRow", "robustness", "carry", "format_table", "as_dicts"]

EFFECTS = {
    "actuator_lag": (0.0, 0.005, 0.01, 0.02, 0.05),
    "measurement_noise": (0.0, 0.001, 0.003, 0.01, 0.03),
    "disturbance_scale": (1.0, 1.1, 1.2, 1.5),
}
"""Default levels per effect: the lag's time constant (s), the noise's standard deviation per
component (m) on the measurement the observer uses inside ``F``, the disturbance as a multiple
of the bound ``dbar`` the design assumes. The first level of each is the model itself."""

_NOMINAL = {"actuator_lag": 0.0, "measurement_noise": 0.0, "disturbance_scale": 1.0}


@dataclass(frozen=True)
class RobustnessRow:
    """The closed-loop outcome of one design under one effect at one level.

    Attributes
    ----------
    design : {"smootherstep", "nlp"}
    effect : {"actuator_lag", "measurement_noise", "disturbance_scale"}
    level : float
    runs : int
        Closed-loop runs (seeds).
    refused : int
        Runs in which the design found no certified phase from the measured errors and
        stopped (:class:`~planner.policy.PlanningError`); their figures are left out.
    violations : int
        Violations of the guarantees over the runs that finished (``V_M``, early exits,
        late entries: :func:`sim.metrics.violations`).
    V_M_violations, early_exits, late_entries : int
        The same by kind.
    max_V_over_V_M : float
        Largest ``V / V_M`` after the first exit over the finished runs (``nan`` if none).
    on_path_share : float
        Mean on-path share of the finished runs.
    reason : str
        The first refusal's message, else ``""``.
    """

    design: str
    effect: str
    level: float
    runs: int
    refused: int
    violations: int
    V_M_violations: int
    early_exits: int
    late_entries: int
    max_V_over_V_M: float
    on_path_share: float
    reason: str = ""

    @property
    def holds(self) -> bool:
        """No violation and no refusal."""
        return self.violations == 0 and self.refused == 0


def _factory(design: str, limits: dict, options):
    if design == "smootherstep":
        return SmootherstepPolicy
    return lambda pb: NlpPolicy(pb, options, vmax=limits["speed"], amax=limits["accel"])


def _run(sc, design, limits, options, seeds, kw):
    """Logs of the finished runs and the refusals' messages."""
    make = _factory(design, limits, options)
    try:
        return simulate(sc, make, seeds=seeds, **kw), []
    except PlanningError:
        pass
    logs, refused = [], []
    for s in seeds:  # isolate the runs the design gave up on
        try:
            logs += simulate(sc, make, seeds=[s], **kw)
        except PlanningError as exc:
            refused.append(" ".join(str(exc).split()))
    return logs, refused


def robustness(problem, *, effects: dict | None = None, designs=("smootherstep", "nlp"),
               seeds=(0, 1, 2), disturbance: str | None = "adversarial",
               duration: float | None = None, limits: dict | None = None,
               options: NlpOptions | None = None) -> list[RobustnessRow]:
    """Run the designs under each effect and level, the others at their nominal values.

    Parameters
    ----------
    problem : Problem
        The compiled scenario (a Scenario or a built-in name is compiled).
    effects : dict, optional
        Effect name -> levels (default :data:`EFFECTS`).
    designs : sequence of {"smootherstep", "nlp"}
    seeds : sequence of int
        One closed-loop run per seed and level.
    disturbance : str or None
        The disturbance process; default ``"adversarial"`` (the worst case within the bound,
        so that what breaks is the effect, not luck); ``None`` takes the scenario's.
    duration : float, optional
        Mission time (default: the scenario's).
    limits : dict, optional
        ``{"speed", "accel"}`` of the NLP; default: the scenario's limits, else the peaks of
        the smootherstep design's nominal closed loop.
    options : NlpOptions, optional

    Returns
    -------
    list of RobustnessRow
        In the order design, effect, level.

    Examples
    --------
    >>> rows = robustness("paper-simulation", designs=["smootherstep"],
    ...                   effects={"actuator_lag": [0.0]}, seeds=[0], duration=4.0)
    >>> rows[0].violations, rows[0].refused
    (0, 0)
    """
    effects = EFFECTS if effects is None else effects
    for name in effects:
        if name not in _NOMINAL:
            raise ValueError(f"effect = {name!r}: allowed: {', '.join(_NOMINAL)}")
    for d in designs:
        if d not in ("smootherstep", "nlp"):
            raise ValueError(f"design = {d!r}: allowed: 'smootherstep', 'nlp'")
    seeds = list(seeds)
    sc = as_problem(problem)
    base = {"disturbance": disturbance, "duration": duration}
    if "nlp" in designs and limits is None:
        lim = sc.limits
        if lim.speed is None or lim.accel is None:
            nominal = simulate(sc, SmootherstepPolicy, seeds=seeds[:1], **base)[0]
            f = figures(nominal, sc)
            limits = {"speed": lim.speed if lim.speed is not None else f.peak_speed,
                      "accel": lim.accel if lim.accel is not None else f.peak_accel}
        else:
            limits = {"speed": lim.speed, "accel": lim.accel}
    rows = []
    for design in designs:
        for effect, levels in effects.items():
            for level in levels:
                kw = {**base, **_NOMINAL, effect: float(level)}
                logs, refused = _run(sc, design, limits, options, seeds, kw)
                viol = [violations(lg, sc) for lg in logs]
                figs = [figures(lg, sc) for lg in logs]
                rows.append(RobustnessRow(
                    design, effect, float(level), len(seeds), len(refused),
                    int(sum(v.total for v in viol)),
                    int(sum(v.V_M for v in viol)),
                    int(sum(v.early_exit for v in viol)),
                    int(sum(v.late_entry for v in viol)),
                    max((f.max_V / sc.V_M for f in figs), default=math.nan),
                    float(np.mean([f.on_path_share for f in figs])) if figs else math.nan,
                    refused[0] if refused else ""))
    return rows


def carry(rows) -> dict:
    """Per ``(design, effect)``: the largest level up to which every tested level holds
    (no violation, no refusal), or ``None`` when even the first fails.

    Examples
    --------
    >>> r = [RobustnessRow("nlp", "actuator_lag", a, 1, 0, v, v, 0, 0, 0.5, 0.4)
    ...      for a, v in ((0.0, 0), (0.01, 0), (0.02, 1), (0.05, 0))]
    >>> carry(r)
    {('nlp', 'actuator_lag'): 0.01}
    """
    out: dict = {}
    for key in dict.fromkeys((r.design, r.effect) for r in rows):
        ok = None
        for r in sorted((r for r in rows if (r.design, r.effect) == key), key=lambda r: r.level):
            if not r.holds:
                break
            ok = r.level
        out[key] = ok
    return out


def format_table(rows) -> str:
    """The rows as a Markdown table."""
    lines = ["| design | effect | level | violations (V_M/early/late) | refused | max V / V_M "
             "| on-path share |", "|---|---|---|---|---|---|---|"]
    for r in rows:
        lines.append(f"| {r.design} | {r.effect} | {r.level:g} | {r.violations} "
                     f"({r.V_M_violations}/{r.early_exits}/{r.late_entries}) | {r.refused}/"
                     f"{r.runs} | {r.max_V_over_V_M:.3f} | {r.on_path_share:.3f} |")
    return "\n".join(lines)


def as_dicts(rows) -> list[dict]:
    """The rows as JSON-ready dicts."""
    return [asdict(r) for r in rows]


def main(argv=None) -> int:
    """``python -m sim.robustness``: the table of effects beyond the model (docs/usage.md,
    "Reliability").

    Runs :func:`robustness` on ``paper-simulation`` (3 seeds, the scenario's 30 s) for the NLP
    under the adversarial and the uniform disturbance and the paper's design under the uniform
    one, and prints each as a Markdown table with the level each effect carries to.
    """
    import argparse

    from planner.problem import as_problem

    ap = argparse.ArgumentParser(prog="python -m sim.robustness", description=main.__doc__)
    ap.add_argument("scenario", nargs="?", default="paper-simulation")
    ap.add_argument("--seeds", type=int, default=3, help="runs per level (seeds 0..N-1)")
    args = ap.parse_args(argv)
    pb = as_problem(args.scenario)
    for designs, kind in ((["nlp"], "adversarial"), (["nlp", "smootherstep"], "uniform")):
        rows = robustness(pb, designs=designs, disturbance=kind, seeds=range(args.seeds))
        print(f"## {', '.join(designs)}, {kind} disturbance\n")
        print(format_table(rows))
        print("\ncarries to:", {f"{d}/{e}": v for (d, e), v in carry(rows).items()}, "\n")
    return 0


if __name__ == "__main__":  # pragma: no cover
    raise SystemExit(main())
