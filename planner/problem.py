"""A scenario compiled once into the problem every part takes: geometry, bounds, limits, design.

A :class:`~planner.scenario.Scenario` is settings, validated. :func:`compile_scenario` turns it
into a :class:`Problem` once: the region and path objects, the layout of the state, the bound
models of each method, the initial errors. The designs, the certificate, the simulator, the
metrics and the reports take the problem and never rebuild any of it. Entry points that accept
a scenario (or a built-in name, or a TOML path) compile it with :func:`as_problem`, which
returns the same problem for equal scenarios.
"""

from __future__ import annotations

import functools
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from .bounds import METHODS, BoundModel
from .geometry import Geometry
from .reference import START_ERROR, anchor_state
from .scenario import DesignSettings, Limits, Scenario, load_scenario

__all__ = ["Problem", "compile_scenario", "as_problem"]


@dataclass(frozen=True, eq=False)
class Problem:
    """One planning problem, compiled from a scenario.

    Two problems are equal when their scenarios are (the rest derives from it), so problems
    key caches of built programs.

    Attributes
    ----------
    scenario : Scenario
    geometry : Geometry
        Region, path and the layout of the state.
    bounds : BoundModel
        The scenario's own bound method (the paper's design's dwell times).
    tight : BoundModel
        The tight bounds (the certificate, the NLP's default).

    Examples
    --------
    >>> pb = as_problem("paper-simulation")
    >>> pb.bounds.method, pb.tight.method, pb.geometry.concentric
    ('paper', 'tight', True)
    >>> pb is as_problem("paper-simulation")
    True
    """

    scenario: Scenario
    geometry: Geometry = field(repr=False)
    bounds: BoundModel = field(repr=False)
    tight: BoundModel = field(repr=False)
    _models: dict = field(default_factory=dict, repr=False)

    def __eq__(self, other):
        return isinstance(other, Problem) and other.scenario == self.scenario

    def __hash__(self):
        return hash(self.scenario)

    @classmethod
    def from_scenario(cls, sc: Scenario) -> "Problem":
        """Compile a scenario (prefer :func:`compile_scenario`, which caches)."""
        if not isinstance(sc, Scenario):
            raise TypeError(f"expected a Scenario, got {type(sc).__name__}")
        geo = Geometry.of_scenario(sc)    # its shapes built once, when it was checked
        g = sc.gains
        models = {m: BoundModel(g.k1, g.k2, sc.lipschitz, sc.dbar, sc.bounds.V_M, sc.bounds.V_T,
                                m, g.observer, g.eps, sc.one_sided, sc.bounds.growth)
                  for m in METHODS}
        return cls(sc, geo, models[sc.bounds.method], models["tight"], models)

    # -- the parts ---------------------------------------------------------------------------
    def bound_model(self, method: str | None = None) -> BoundModel:
        """The bound model of ``method`` (default: the scenario's)."""
        if method is None:
            return self.bounds
        if method not in self._models:
            raise ValueError(f"method = {method!r}: allowed: {', '.join(METHODS)}")
        return self._models[method]

    @property
    def drift(self):
        """The drift as a :class:`planner.drift.Drift` when it is not linear, else ``None``
        (the closed loop integrates ``A x`` exactly)."""
        return self.scenario.system.drift_function

    @property
    def name(self) -> str:
        return self.scenario.name

    @property
    def design(self) -> DesignSettings:
        return self.scenario.design

    @property
    def limits(self) -> Limits:
        return self.scenario.limits

    @property
    def V_M(self) -> float:
        return self.scenario.bounds.V_M

    @property
    def V_T(self) -> float:
        return self.scenario.bounds.V_T

    @property
    def max_depth(self) -> float:
        """Depth of the deepest point of ``F`` (m)."""
        return float(self.geometry.region.max_depth)

    @property
    def path_clearance(self) -> float:
        """Least distance from the path to ``F`` (m): the least length of each transition.

        Examples
        --------
        >>> as_problem("paper-simulation").path_clearance
        1.0
        """
        return self.scenario.shapes.clearance

    @property
    def nlp_geometry(self) -> bool:
        """The NLP's blend families apply: a disk and a circle (concentric: the polar program),
        standing still (a moving region is the ``"optimal"`` family's)."""
        return self.scenario.path.kind == "circle" and not isinstance(self.scenario.region,
                                                                       tuple) and \
            self.scenario.region.kind == "disk" and not self.geometry.moving

    @property
    def default_transitions(self) -> str:
        """The NLP's family when none is named (``options=None``, no ``--transitions``):
        ``"paper-blends"`` where the blend families apply (:attr:`nlp_geometry`), else
        ``"optimal"``, which takes any static or moving region and any path.

        Examples
        --------
        >>> as_problem("paper-simulation").default_transitions
        'paper-blends'
        >>> as_problem("mocap-rectangle").default_transitions
        'optimal'
        """
        return "paper-blends" if self.nlp_geometry else "optimal"

    @property
    def geometry_words(self) -> str:
        """``"a rectangle region and a waypoints path"``, ``"2 regions and ..."`` (messages).

        Examples
        --------
        >>> as_problem("mocap-rectangle").geometry_words
        'a rectangle region and a waypoints path'
        """
        regs = self.scenario.regions
        region = f"{len(regs)} regions" if len(regs) > 1 else f"a {regs[0].kind} region"
        return f"{region} and a {self.scenario.path.kind} path"

    def family_error(self, transitions: str) -> str | None:
        """Why the NLP's family ``transitions`` cannot plan this scenario (``None``: it can),
        one line: the blend families need :attr:`nlp_geometry`.

        Examples
        --------
        >>> as_problem("mocap-rectangle").family_error("paper-blends")[:58]
        "the NLP's paper-blends transitions handle a disk region an"
        >>> as_problem("mocap-rectangle").family_error("optimal") is None
        True
        """
        if transitions == "optimal" or self.nlp_geometry:
            return None
        return (f"the NLP's {transitions} transitions handle a disk region and a circle path; "
                f"this scenario has {self.geometry_words} (the optimal transitions handle any: "
                f"--transitions optimal, NlpOptions(transitions='optimal'))")

    def disturbance_error(self, kind: str) -> str | None:
        """Why the closed loop cannot draw the disturbance ``kind`` here (``None``: it can):
        the bounded and adversarial kinds need a bound ``dbar > 0``.

        Examples
        --------
        >>> as_problem("paper-simulation").disturbance_error("adversarial") is None
        True
        """
        if kind in ("bounded", "adversarial") and self.scenario.dbar <= 0:
            return (f"the {kind} disturbance needs a bound: the scenario's disturbance bound "
                    f"is 0; set disturbance.bound")
        return None

    # -- states the designs start from -------------------------------------------------------
    def point_at_depth(self, depth: float, t0: float = 0.0, member: int | None = None
                       ) -> np.ndarray:
        """Full state of the anchor at ``depth`` inside region ``member`` of ``F`` at time
        ``t0`` (default :attr:`start_member`; the reference's start point for ``depth =
        design.cushion``)."""
        member = self.start_member if member is None else member
        return anchor_state(self.geometry, depth, member, t0)

    @property
    def start_member(self) -> int:
        """The region of ``F`` the initial state is in (Assumption 1: it is in ``F``)."""
        x0 = np.asarray(self.scenario.system.x0, float)[list(self.geometry.position)]
        return int(self.geometry.nearest_member(x0, 0.0))

    def initial_errors(self, start: np.ndarray) -> tuple[float, float]:
        """``(||e1(0)||, ||e2(0)||)`` for a reference starting at ``start``."""
        x0 = np.asarray(self.scenario.system.x0, float)
        xh = np.asarray(self.scenario.system.xhat0, float)
        return float(np.linalg.norm(xh - start)), float(np.linalg.norm(x0 - xh))

    @property
    def reference_start(self) -> np.ndarray:
        """``x_d(0)``: the full state where an initial plan starts its reference, the anchor at
        the cushion depth (:meth:`point_at_depth`); with ``x0`` there and ``xhat0`` close to it
        the initial errors are small."""
        return self.point_at_depth(self.design.cushion)

    def start_advice(self) -> str:
        """The start the plan expects and the keys to set, for the messages about the start.

        Examples
        --------
        >>> print(as_problem("paper-simulation").start_advice())  # doctest: +NORMALIZE_WHITESPACE
        the plan starts its reference at x_d(0) = [0.1, 0, 0] (the cushion depth 0.9 m inside
        F): set system.x0 near it and system.xhat0 near x0, or leave both out of the file to
        start there with a 0.1 m estimate error
        """
        xd = ", ".join(f"{v:.4g}" for v in self.reference_start)
        where = (f"the plan starts its reference at x_d(0) = [{xd}] (the cushion depth "
                 f"{self.design.cushion:g} m inside F)")
        if "system.x0" in self.scenario.derived:
            return (f"{where}, and the state there (system.x0 and xhat0 are not in the file: "
                    f"x0 = x_d(0), xhat0 with a {START_ERROR:g} m estimate error; set them to "
                    f"start elsewhere)")
        return (f"{where}: set system.x0 near it and system.xhat0 near x0, or leave both out "
                f"of the file to start there with a {START_ERROR:g} m estimate error")

    def start_failure(self, E1: float, E2: float, depth: float) -> str:
        """The message when the initial state cannot be certified inside ``F``: the errors it
        was computed from, the start the plan expects and the keys to set."""
        return (f"the initial state cannot be certified inside F from "
                f"{self.describe_errors(E1, E2, 'initial')}"
                f"{'' if depth == self.design.cushion else f' at depth {depth:g} m'}; "
                f"{self.start_advice()}")

    def uncertifiable(self, E1: float, E2: float, t: float, where: str) -> str:
        """The message when the state cannot be certified inside ``F`` ``where`` (a depth, a
        point) from the errors at ``t``: at the start (``t = 0``) the initial errors and
        :meth:`start_advice`, later the measured errors."""
        if t <= 1e-9:
            return (f"the state cannot be certified inside F from "
                    f"{self.describe_errors(E1, E2, 'initial')}, {where}; "
                    f"{self.start_advice()}")
        return (f"the state cannot be certified inside F from "
                f"{self.describe_errors(E1, E2, 'measured', t)}, {where}")

    def describe_errors(self, E1: float, E2: float, source: str, t: float | None = None
                        ) -> str:
        """The errors a message quotes, with where they come from: ``"initial"`` (the
        scenario's ``x0``, ``xhat0`` against :attr:`reference_start`), ``"exit"`` (the bound
        state at the end of a stable phase, :meth:`exit_state`) or ``"measured"`` (in flight,
        at ``t``).

        Examples
        --------
        >>> print(as_problem("paper-simulation").describe_errors(0.0, 0.01414, "exit"))
        ... # doctest: +NORMALIZE_WHITESPACE
        the exit state of a stable phase, ||e1|| = 0, ||e2|| = sqrt(2 V_T) = 0.01414 (not the
        initial errors)
        """
        if source == "initial":
            return (f"the initial errors ||e1(0)|| = ||xhat0 - x_d(0)|| = {E1:.4g}, "
                    f"||e2(0)|| = ||x0 - xhat0|| = {E2:.4g}")
        if source == "exit":
            return (f"the exit state of a stable phase, ||e1|| = {E1:.4g}, ||e2|| = "
                    f"sqrt(2 V_T) = {E2:.4g} (not the initial errors)")
        if source == "measured":
            at = f" at t = {t:.3f} s" if t is not None else ""
            return f"the errors measured{at}, ||e1|| = {E1:.4g}, ||e2|| = {E2:.4g}"
        raise ValueError(f"source = {source!r}: allowed: 'initial', 'exit', 'measured'")

    @functools.cached_property
    def route_warning(self) -> str | None:
        """The warning of a waypoint route that strays from its polygon by more than
        ``path.deviation``, with the distance and the point; ``None`` when it keeps within it
        (or the path is not a waypoint route)."""
        spec = self.scenario.path
        if spec.kind != "waypoints":
            return None
        d, at = spec.deviation_from_polygon()
        if d <= spec.deviation:
            return None
        how = ("the rounded polygon" if spec.corner_radius else
               "the polygon of its points (a spline through sparse corners swings wide)")
        fix = ("" if spec.corner_radius else
               "; path.corner_radius > 0 keeps the route to the legs, with rounded corners")
        return (f"the waypoint route strays {d:.3g} m from {how} at ({at[0]:.3g}, "
                f"{at[1]:.3g}), more than path.deviation = {spec.deviation:g} m{fix}")

    def exit_state(self) -> tuple[float, float]:
        """The bound state at the end of a completed stable phase: ``Vbar = V_T``, all in
        ``e2``."""
        return 0.0, float(np.sqrt(2.0 * self.V_T))

    def exit_depth(self, margin: float = 1e-2, method: str = "tight") -> float:
        """The depth steady cycles leave from: the design's exit depth, but at least ``margin``
        deeper than the reach of the exit state, so that the state is certainly inside when the
        exit starts and the exit has room to gain speed before the state may touch the
        boundary (certificate condition 6; the NLP's stable phases end as deep). The reach is
        that of the bound ``method``.

        Examples
        --------
        >>> round(as_problem("paper-simulation").exit_depth(), 4)
        0.0241
        """
        reach = float(self.bound_model(method).reach(*self.exit_state()))
        return max(self.design.exit_depth, reach + margin)


@functools.lru_cache(maxsize=64)
def compile_scenario(sc: Scenario) -> Problem:
    """The problem of a scenario, compiled once per distinct scenario."""
    return Problem.from_scenario(sc)


def as_problem(source) -> Problem:
    """A :class:`Problem` from a problem, a scenario, a built-in name or a TOML path.

    A scenario is compiled once (geometry, bounds, limits, the exit state) and cached, so
    every part given the same scenario shares one problem.

    Examples
    --------
    >>> pb = as_problem("paper-simulation")
    >>> as_problem(pb) is pb, as_problem(pb.scenario) is pb
    (True, True)
    >>> pb.V_M, pb.nlp_geometry
    (0.2025, True)
    """
    if isinstance(source, Problem):
        return source
    if isinstance(source, (str, Path)):
        source = load_scenario(source)
    if isinstance(source, Scenario):
        return compile_scenario(source)
    raise TypeError(f"expected a Problem, a Scenario, a built-in name or a TOML path; got "
                    f"{type(source).__name__}")
