"""The one-call planner API: ``plan(scenario, design)`` returns a certified :class:`Plan`."""

from __future__ import annotations

import math
import warnings
from dataclasses import dataclass, field

from .certificate import Certificate, certify, phase_intervals
from .nlp import NlpOptions, NlpPolicy, plan_offline
from .policy import PhaseRecord, PlanningError, Policy, initial_errors
from .reference import Reference, Segment
from .scenario import Scenario, load_scenario
from .smootherstep import SmootherstepPolicy

__all__ = ["Plan", "plan", "DESIGNS", "PlaybackPolicy", "online_policy", "initial_errors"]

DESIGNS = ("nlp", "smootherstep")
"""Design names, in the order the comparison reports them."""


@dataclass(frozen=True)
class Plan:
    """A planned switching trajectory over several cycles, with its certificate.

    Attributes
    ----------
    scenario : Scenario
    design : {"nlp", "smootherstep"}
    method : str
        Bound method that planned it.
    trajectory : Reference
        The reference's segments; :meth:`reference` evaluates it.
    cycles : list of dict
        Per cycle: the stable phase and the excursion, with switching times, durations,
        partition weights and cushion depth.
    certificate : Certificate
        DESIGN section 4, from the initial errors, tight bounds.
    solver : dict
        ``status``, ``success``, ``iterations``, ``solve_ms`` (empty for smootherstep).
    initial_errors : tuple of float
        ``(||e1(0)||, ||e2(0)||)``.
    """

    scenario: Scenario
    design: str
    method: str
    trajectory: Reference = field(repr=False)
    cycles: list = field(repr=False)
    certificate: Certificate = field(repr=False)
    solver: dict
    initial_errors: tuple

    @property
    def duration(self) -> float:
        """End time of the plan (s)."""
        return self.trajectory.t_end

    @property
    def on_path_share(self) -> float:
        """Time on the path over the plan's duration."""
        return self.trajectory.on_path_time() / self.duration

    def reference(self, t):
        """Full-state reference at ``t``: ``(x, xdot, xddot, phase_index)``.

        Examples
        --------
        >>> p = plan("paper-simulation", design="smootherstep", cycles=1)
        >>> x, xd, _, _ = p.reference([0.0])
        >>> x.shape
        (1, 3)
        """
        return self.trajectory.sample(t)

    def to_dict(self) -> dict:
        """JSON-ready content of ``plan-<design>.json`` (schema ``dwellplan.plan/1``)."""
        from .scenario import scenario_to_toml
        import tomllib

        return {
            "schema": "dwellplan.plan/1",
            "scenario": tomllib.loads(scenario_to_toml(self.scenario)),
            "design": self.design,
            "bound_method": self.method,
            "duration_s": self.duration,
            "on_path_share": self.on_path_share,
            "initial_errors": {"e1": self.initial_errors[0], "e2": self.initial_errors[1]},
            "cycles": self.cycles,
            "certificate": self.certificate.summary(),
            "solver": self.solver,
        }

    def plot(self, ax=None):
        """Plan view: ``F`` shaded, the path, the reference. Returns the axes."""
        from .plotting import plot_plan

        return plot_plan(self, ax=ax)


def _cycles(reference: Reference) -> list:
    """Per-cycle switching times, durations, weights and cushion depth of a reference."""
    out = []
    stable = None
    for kind, a, b in phase_intervals(reference):
        if kind == "stable":
            stable = {"t0": a, "duration": b - a}
            segs = [s for s in reference.segments if a - 1e-12 <= s.t0 < b - 1e-12]
            stable["exit_depth"] = segs[-1].end
            continue
        segs = [s for s in reference.segments if a - 1e-12 <= s.t0 < b - 1e-12]
        dur = {}
        for s in segs:          # a transition may be made of several blends
            dur[s.phase] = dur.get(s.phase, 0.0) + s.duration
        T = b - a
        w = [dur.get("exit", 0.0) / T, dur.get("path", 0.0) / T, dur.get("return", 0.0) / T]
        times = [a, a + dur.get("exit", 0.0), a + dur.get("exit", 0.0) + dur.get("path", 0.0), b]
        out.append({"stable": stable,
                    "excursion": {"t0": a, "duration": T, "weights": w,
                                  "switching_times": times, "cushion": segs[-1].end}})
        stable = None
    if stable is not None:
        out.append({"stable": stable, "excursion": None})
    return out


def _smootherstep_offline(scenario: Scenario, cycles: int) -> tuple[Reference, tuple]:
    """The paper's design with the errors replaced by their worst-case bounds, chained."""
    pol = SmootherstepPolicy(scenario)
    E = initial_errors(scenario, pol.start_point(0.0))
    bm = pol.bounds
    e1, e2 = E
    t = pol.begin(0.0, e1, e2)
    e1, e2 = (float(v) for v in bm.decay(e1, e2, t))
    for _ in range(cycles):
        t_next = pol.switch(t, e1, e2)
        e1, e2 = (float(v) for v in bm.grow(e1, e2, t_next - t))
        t, t_next = t_next, pol.switch(t_next, e1, e2)
        e1, e2 = (float(v) for v in bm.decay(e1, e2, t_next - t))
        t = t_next
    return pol.reference, E


def plan(scenario: Scenario | str, design: str = "nlp", *, cycles: int | None = None,
         options: NlpOptions | None = None, vmax: float | None = None,
         amax: float | None = None, on_failure: str = "error", start: str = "initial") -> Plan:
    """Plan ``cycles`` excursions from the scenario's initial errors and certify the plan.

    Parameters
    ----------
    scenario : Scenario or str
        A scenario, a built-in name or a TOML path.
    design : {"nlp", "smootherstep"}
    cycles : int, optional
        Number of excursions (default ``scenario.design.cycles``).
    options : NlpOptions, optional
        Bound method, sampling, solver options of the NLP.
    vmax, amax : float, optional
        Speed and acceleration limits (default: the scenario's).
    on_failure : {"error", "warn"}
        ``"error"`` raises :class:`PlanningError` when the NLP finds no certified plan;
        ``"warn"`` warns and returns the smootherstep plan instead, when that one passes the
        certificate (else it raises too).
    start : {"initial", "exit"}
        Plan from the scenario's initial errors, or steady cycles from the exit state
        (``Vbar = V_T`` at the exit depth), the fair ground for comparing designs.

    Examples
    --------
    >>> p = plan("paper-simulation", design="nlp", cycles=2, vmax=5.5, amax=38.0)
    >>> p.certificate.passed, p.solver["success"]
    (True, True)
    """
    sc = load_scenario(scenario) if isinstance(scenario, str) else scenario
    if design not in DESIGNS:
        raise ValueError(f"design = {design!r}: allowed: {', '.join(DESIGNS)}")
    if on_failure not in ("error", "warn"):
        raise ValueError(f"on_failure = {on_failure!r}: allowed: 'error', 'warn'")
    N = cycles or sc.design.cycles
    if design == "smootherstep":
        lim = sc.limits.__class__(vmax if vmax is not None else sc.limits.speed,
                                  amax if amax is not None else sc.limits.accel)
        if start == "exit":
            from .grid import exit_state, smootherstep_cycles

            out = smootherstep_cycles(sc, sc.design.partition, sc.design.cushion, cycles=N,
                                      method=sc.bounds.method, limits=lim, stable_factors=(1.0,))
            if out is None:
                raise PlanningError("the smootherstep design fails the certificate from the "
                                    "exit state with these limits")
            return Plan(sc, design, sc.bounds.method, out[0], _cycles(out[0]), out[1], {},
                        exit_state(sc))
        ref, E = _smootherstep_offline(sc, N)
        cert = certify(ref, sc, *E, limits=lim)
        return Plan(sc, design, sc.bounds.method, ref, _cycles(ref), cert, {}, E)
    options = options or NlpOptions()
    try:
        ref, sol, cert, E, _ = plan_offline(sc, cycles=N, options=options, vmax=vmax,
                                            amax=amax, start=start)
    except PlanningError as exc:
        if on_failure == "error":
            raise
        fallback = plan(sc, "smootherstep", cycles=N, vmax=vmax, amax=amax, start=start)
        if not fallback.certificate.passed:
            raise PlanningError(f"{exc}; the smootherstep fallback fails the certificate too: "
                                f"{fallback.certificate.failures[0]}", exc.kind) from None
        warnings.warn(f"NLP failed ({exc}); returning the smootherstep plan", stacklevel=2)
        return fallback
    solver = {"status": sol.status, "success": sol.success, "iterations": sol.iterations,
              "solve_ms": sol.solve_ms}
    return Plan(sc, design, options.method, ref, _cycles(ref), cert, solver, E)


class PlaybackPolicy(Policy):
    """Follows a fixed plan: each scheduled switch hands over the plan's next phase."""

    def __init__(self, scenario: Scenario, fixed: Plan):
        super().__init__(scenario)
        self.fixed = fixed
        self.name = fixed.design + "-offline"
        self.depth = fixed.trajectory.segments[0].start
        self._phases = phase_intervals(fixed.trajectory)
        self._k = 0

    def _next(self, kind, t, e1, e2):
        if self._k >= len(self._phases):
            # the plan is over: hold the last point
            last = self.reference.segments[-1] if self.reference.segments else None
            depth = last.end if last else self.depth
            seg = Segment(t, t + 1e3, depth, depth, "hold")
            return [seg], PhaseRecord("stable", t, 1e3, e1, e2, math.nan)
        k_kind, a, b = self._phases[self._k]
        self._k += 1
        segs = [s for s in self.fixed.trajectory.segments if a - 1e-12 <= s.t0 < b - 1e-12]
        return segs, PhaseRecord(k_kind, a, b - a, e1, e2, math.nan)

    def plan_stable(self, t, e1, e2):
        return self._next("stable", t, e1, e2)

    def plan_excursion(self, t, e1, e2):
        return self._next("excursion", t, e1, e2)


def online_policy(design: str, **kw):
    """A factory ``scenario -> Policy`` for the simulator, by design name."""
    if design == "smootherstep":
        return SmootherstepPolicy
    if design == "nlp":
        return lambda sc: NlpPolicy(sc, **kw)
    raise ValueError(f"design = {design!r}: allowed: {', '.join(DESIGNS)}")
