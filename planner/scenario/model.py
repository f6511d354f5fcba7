"""The scenario: its sections together, and the checks across them."""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass, field, fields

import numpy as np

from ..polygons import corner_tangents
from ..reachable import DriftConstants, drift_constants
from ..shapes import Shapes, anchors, build_shapes, extent, member_accel, member_speed, still
from .sections import Bounds, DesignSettings, Disturbance, Gains, Limits, Simulation, System
from .spatial import Motion, PathSpec, Region, motion_from
from .validation import MAX_GAIN_STEP, MAX_PATH_STEP, ScenarioError, did_you_mean, fail

__all__ = [
    "SECTIONS", "Scenario",
]


SECTIONS = {
    "system": System,
    "disturbance": Disturbance,
    "gains": Gains,
    "bounds": Bounds,
    "region": Region,
    "path": PathSpec,
    "limits": Limits,
    "design": DesignSettings,
    "simulation": Simulation,
}


@dataclass(frozen=True)
class Scenario:
    """One planning problem: the system, its feedback region, the path and the settings.

    Every field is checked when built (type, range, finiteness, magnitude at most
    ``MAX_MAGNITUDE``), then the conditions across sections: ``k2 > c``; the path entirely
    outside ``F``; the initial state inside ``F``; the cushion and the exit depth inside ``F``;
    limits above what the path itself needs, ``v_cross`` below the speed limit; ``others``
    filling ``dim - 2`` components; a uniform disturbance within an explicit ``bound``; the
    Appendix bound only for zero drift; the high-gain floor below ``V_T`` (tight bounds);
    ``gain x dt <= MAX_GAIN_STEP``, ``|rate| x dt <= MAX_PATH_STEP``, ``alpha`` shorter than the
    mission. With a moving region (``[region.motion]``) these are checked against ``F(t)``
    over the whole mission, with a margin that no crossing between samples escapes, and so is
    the union's disjointness; limits that are set must exceed the region's own speed and
    acceleration. Failures raise :class:`ScenarioError` with one line: the field, its value,
    what is allowed.

    Its fields are the TOML's sections. ``region`` is a :class:`Region` for a ``[region]``
    table and a tuple of them for ``[[regions]]`` tables, as the file has it; :attr:`regions`
    is always a tuple, and ``shapes.region`` the region object of ``F`` either way.

    Examples
    --------
    >>> from planner.scenario import BUILTIN_SCENARIOS
    >>> sc = BUILTIN_SCENARIOS["paper-simulation"]()
    >>> round(sc.dbar, 4), sc.lipschitz
    (0.1039, 0.5)
    """

    name: str = "custom"
    system: System = field(default_factory=System)
    disturbance: Disturbance = field(default_factory=Disturbance)
    gains: Gains = field(default_factory=Gains)
    bounds: Bounds = field(default_factory=Bounds)
    region: Region | tuple = field(default_factory=Region)
    path: PathSpec = field(default_factory=PathSpec)
    limits: Limits = field(default_factory=Limits)
    design: DesignSettings = field(default_factory=DesignSettings)
    simulation: Simulation = field(default_factory=Simulation)

    def __post_init__(self):
        if (not isinstance(self.name, str) or not self.name or len(self.name) > 100
                or not self.name.isprintable()):
            fail("name", self.name, "must be a non-empty one-line string of at most 100 "
                                     "printable characters")
        for name, cls in SECTIONS.items():
            value = getattr(self, name)
            if name == "region" and isinstance(value, tuple) and value and all(
                    isinstance(r, Region) for r in value):
                continue   # [[regions]]: F is their union
            if not isinstance(value, cls):
                fail(name, value, f"must be a {cls.__name__} (build scenarios from dicts with "
                                   f"scenario_from_dict)")
        object.__setattr__(self, "_shapes", build_shapes(self))
        object.__setattr__(self, "_constants", drift_constants(self))
        self._check_cross_fields()

    def __repr__(self) -> str:
        """One line: the name, ``F``, the path and the bounds (``scenario_to_toml`` has all).

        Examples
        --------
        >>> from planner.scenario import BUILTIN_SCENARIOS
        >>> BUILTIN_SCENARIOS["two-zones"]()
        Scenario('two-zones': F = disk + ellipse, lemniscate path, V_M = 0.045, 30 s)
        """
        regions = " + ".join(r.kind + ("" if r.motion is None else f" on a {r.motion.kind}")
                             for r in self.regions)
        return (f"Scenario({self.name!r}: F = {regions}, {self.path.kind} path, V_M = "
                f"{self.bounds.V_M:g}, {self.simulation.duration:g} s)")

    @property
    def regions(self) -> tuple:
        """The regions whose union is ``F``, always a tuple (one for a ``[region]`` section;
        :attr:`region` mirrors the TOML: a :class:`Region`, or a tuple for
        ``[[regions]]``)."""
        return self.region if isinstance(self.region, tuple) else (self.region,)

    @property
    def shapes(self) -> Shapes:
        """The region and path objects, built once when the scenario was checked."""
        return self._shapes

    @property
    def dbar(self) -> float:
        """Euclidean disturbance bound."""
        return self.disturbance.dbar(self.system.dim)

    @property
    def lipschitz(self) -> float:
        """Lipschitz constant ``c`` of the drift (declared, closed form or estimated)."""
        return self._constants.c

    @property
    def one_sided(self) -> float:
        """One-sided Lipschitz constant ``mu`` of the drift (declared, closed form or
        estimated)."""
        return self._constants.mu

    @property
    def constants(self) -> DriftConstants:
        """``c`` and ``mu`` with where each comes from."""
        return self._constants

    def replace(self, changes: dict | None = None, /, **sections) -> Scenario:
        """A copy with whole sections, or single keys, replaced.

        A key is spelled ``"section.field"`` as in sweep files and in the errors (a mapping
        given first); as a keyword argument the dot is written ``__`` (``design__cushion``).
        Whole sections are keywords (``limits=Limits(3.0, None)``).

        Examples
        --------
        >>> from planner.scenario import BUILTIN_SCENARIOS
        >>> sc = BUILTIN_SCENARIOS["paper-simulation"]()
        >>> sc.replace({"design.cushion": 0.5}).design.cushion
        0.5
        >>> sc.replace(limits__speed=3.0).limits.speed
        3.0
        >>> BUILTIN_SCENARIOS["carrier"]().replace({"region.motion.rate": 0.1}).region.motion.rate
        0.1
        >>> try:
        ...     sc.replace({"design.cushon": 0.5})
        ... except ScenarioError as exc:
        ...     print(exc)
        design.cushon = 0.5: unknown key of [design]; did you mean 'cushion'?
        """
        given = {}
        for key, value in {**(changes or {}), **sections}.items():
            dotted = str(key).replace("__", ".", 1) if "." not in str(key) else str(key)
            if dotted in given:
                fail(dotted, value, "given twice (as section.field and section__field)")
            given[dotted] = value
        for key, value in given.items():
            sec, _, name = key.partition(".")
            if sec not in SECTIONS:
                fail(key, value, "unknown section" + did_you_mean(sec, list(SECTIONS)))
            names = [f.name for f in fields(SECTIONS[sec])]
            if sec == "region" and name.startswith("motion."):
                sub, motion_names = name[len("motion."):], [f.name for f in fields(Motion)]
                if sub not in motion_names:
                    fail(key, value,
                         "unknown key of [region.motion]" + did_you_mean(sub, motion_names))
                if isinstance(self.region, tuple):
                    fail(key, value, "the scenario has several [[regions]]: replace the "
                                      "region section whole (region = (Region(...), ...))")
                continue
            if name and name not in names:
                fail(key, value, f"unknown key of [{sec}]" + did_you_mean(name, names))
        direct = {k: v for k, v in given.items() if "." not in k}
        changes_by: dict = {}  # every field of a section at once: the checks see them together
        for key, value in given.items():
            if "." in key:
                sec, name = key.split(".", 1)
                changes_by.setdefault(sec, {})[name] = value
        for sec, kw in changes_by.items():
            current = direct.get(sec, getattr(self, sec))
            sub = {k[len("motion."):]: kw.pop(k) for k in list(kw) if k.startswith("motion.")}
            if sub:   # region.motion.rate: the motion's other keys kept
                was = motion_from(kw.get("motion", current.motion))
                kw["motion"] = Motion(**sub) if was is None else dataclasses.replace(was, **sub)
            direct[sec] = dataclasses.replace(current, **kw)
        out = dataclasses.replace(self, **direct)
        kept = {k: v for k, v in self.derived.items()
                if k not in given and k.split(".")[0] not in given}
        return out.with_derived(kept) if kept else out

    @property
    def derived(self) -> dict:
        """The keys that the file did not set and whose values were derived from its
        geometry instead of taken from ``paper-simulation`` (``{"section.key": how}``;
        :func:`~planner.scenario.load_scenario`); ``scenario_to_toml`` writes ``how`` as a
        comment. Not part of the scenario's value: equal scenarios may differ here."""
        return dict(getattr(self, "_derived", {}))

    def with_derived(self, notes: dict) -> Scenario:
        """This scenario with the notes of :attr:`derived` set to ``notes``."""
        object.__setattr__(self, "_derived", dict(notes))
        return self

    def _check_region_speed(self):
        """The reference rides in a moving ``F`` in its stable phases: limits set must exceed
        the speed and acceleration bounds of the region's points (``max |c'| + |spin| r``,
        ``max |c''| + spin^2 r``, ``r`` the farthest corner of the member's bounding box)."""
        members = [m for m in self._shapes.region.members if m.motion.carrier is not None
                   or any(m.motion.velocity) or m.motion.spin]
        for name, limit, bound, unit in (("speed", self.limits.speed, member_speed, "m/s"),
                                         ("accel", self.limits.accel, member_accel,
                                          "m/s^2")):
            if limit is None or not members:
                continue
            top, m = max((bound(m), m) for m in members)
            if limit <= top:
                what, rule = (("move", "|c'| + |spin| r") if name == "speed"
                              else ("accelerate", "|c''| + spin^2 r"))
                fail(f"limits.{name}", limit,
                      f"the moving region's points {what} at up to {top:.4g} {unit} ({rule}, "
                      f"r = {extent(m):.4g} m its extent) and the reference rides in it in "
                      f"its stable phases: the limit must exceed that")

    def _check_cross_fields(self):
        sy, g, b, p, d = self.system, self.gains, self.bounds, self.path, self.design
        c = self.lipschitz
        if g.k2 <= c:
            fail("gains.k2", g.k2, f"must exceed the Lipschitz constant c = {c:g}")
        self.disturbance._check_dim(sy.dim)
        h = self.simulation.dt
        rates = [("gains.k1", g.k1, "k1"), ("gains.k2", g.k2, "k2")]
        if g.observer == "high-gain":
            rates.append(("gains.eps", g.k2 + self.dbar ** 2 / g.eps, "(k2 + dbar^2/eps)"))
        for name, rate, what in rates:
            if rate * h > MAX_GAIN_STEP:
                fail(name, getattr(g, name[6:]),
                      f"{what} x simulation.dt = {rate:g} x {h:g} s = {rate * h:.3g}; at most "
                      f"{MAX_GAIN_STEP:g} is allowed (the fixed-step loop diverges from 2): "
                      f"lower the gain or simulation.dt")
        turn = self._shapes.max_turn_rate * h
        if turn > MAX_PATH_STEP:
            if p.kind == "circle":
                fail("path.rate", p.rate, f"turns {turn:.3g} rad per simulation step (dt = "
                                           f"{h:g} s); at most {MAX_PATH_STEP:g} rad is allowed")
            raise ScenarioError(f"path: turns up to {turn:.3g} rad per simulation step (dt = "
                                f"{h:g} s); at most {MAX_PATH_STEP:g} rad is allowed: a slower "
                                f"path or a smaller simulation.dt")
        own = getattr(self._shapes.path, "path", self._shapes.path)   # a carried path's own
        if not own.closed and self.simulation.duration > own.duration:
            fail("simulation.duration", self.simulation.duration,
                  f"the open route is followed once and takes {own.duration:.6g} "
                  f"s: at most that (or close the route: path.closed = true)")
        if d.alpha >= self.simulation.duration:
            fail("design.alpha", d.alpha, f"must be < simulation.duration = "
                                           f"{self.simulation.duration:g} s")
        if b.method == "single-integrator" and sy.drift != "zero":
            fail("bounds.method", b.method, "the Appendix bound needs system.drift = 'zero'")
        n_other = sy.dim - 2
        if isinstance(p.others, str):
            if n_other != 1:
                fail("path.others", p.others,
                      f"{p.others!r} fills one component, and system.dim = {sy.dim} leaves "
                      f"{n_other} besides the position: give a list of {n_other} constants")
        elif len(p.others) != n_other:
            fail("path.others", list(p.others), f"must have {n_other} entries (dim - 2)")
        clear = self._shapes.clearance
        moving = self._shapes.moving
        if clear <= 0:
            k = int(np.argmax(self._shapes.distances <= 0))
            tk, gk = self._shapes.samples[0][k], self._shapes.samples[1][k]
            raise ScenarioError(f"path: enters F at t = {tk:.3f} s, at ({gk[0]:.3f}, "
                                f"{gk[1]:.3f}), and goes {-clear:.3g} m deep: the path must lie "
                                f"entirely outside F" + (" at every time" if moving else ""))
        if moving and self._shapes.clearance_bound <= 0:
            k = int(np.argmin(self._shapes.distances))
            tk, gk = self._shapes.samples[0][k], self._shapes.samples[1][k]
            raise ScenarioError(f"path: comes within {clear:.3g} m of the moving F at t = "
                                f"{tk:.3f} s, at ({gk[0]:.3f}, {gk[1]:.3f}): it may enter F "
                                f"between the samples; keep it farther from F")
        region, path = self._shapes.region, self._shapes.path
        reach = min(still(m).max_depth for m in region.members)
        if d.cushion > reach:
            fail("design.cushion", d.cushion,
                  f"the cushion point must lie inside F: at most {reach:g} m, the depth of "
                  f"{'the shallowest region' if len(region.members) > 1 else 'F'}'s deepest "
                  f"point")
        if d.exit_depth >= reach:
            fail("design.exit_depth", d.exit_depth, f"must be < {reach:g} m, the depth of "
                                                     f"F's deepest point")
        ts, gp, gv, ga = self._shapes.samples
        foot, normal = anchors(region, gp, gv, ga, ts if moving else None)
        for name, depth in (("design.cushion", d.cushion), ("design.exit_depth", d.exit_depth)):
            pts = foot + depth * normal
            out = (region.signed_distance(pts, ts) if moving
                   else region.signed_distance(pts)) > 1e-9
            if np.any(out):
                k = int(np.argmax(out))
                corner = None if moving else _acute_corner(region, foot[k], depth)
                fix = "lower it" if corner is None else (
                    f"F's corner at ({corner[0]:.3f}, {corner[1]:.3f}) is sharp and narrower "
                    f"than 90 degrees ({corner[2]:.1f}), where the inward normal leaves F at "
                    f"any depth: round its corners, region.corner_radius >= {depth / 2:.3g} m "
                    f"(half the depth)")
                fail(name, depth, f"the point {depth:g} m deep along the inward normal leaves "
                                   f"F at t = {ts[k]:.3f} s (at ({pts[k, 0]:.3f}, "
                                   f"{pts[k, 1]:.3f})): {fix}")
        if self.limits.speed is not None and self.limits.speed <= path.peak_speed:
            fail("limits.speed", self.limits.speed,
                  f"the path itself moves at {path.peak_speed:g} m/s: the limit must exceed it")
        if (d.v_cross is not None and self.limits.speed is not None
                and d.v_cross >= self.limits.speed):
            fail("design.v_cross", d.v_cross,
                  f"must be < limits.speed = {self.limits.speed:g} (a normal speed within it)")
        if self.limits.accel is not None and self.limits.accel <= path.peak_accel:
            fail("limits.accel", self.limits.accel,
                  f"the path itself accelerates at {path.peak_accel:g} m/s^2: the limit must "
                  f"exceed it")
        pos0 = np.array([sy.x0[i] for i in sy.position])
        if float(region.signed_distance(pos0, 0.0) if moving
                 else region.signed_distance(pos0)) >= 0:
            fail("system.x0", list(sy.x0), "the initial state must lie inside F (Assumption 1)"
                  + (" at t = 0" if moving else ""))
        if moving:
            self._check_region_speed()
        if g.observer == "high-gain" and b.method == "tight":
            rate = self.one_sided if b.growth == "one-sided" else c   # BoundModel.inside_mu
            lam = g.k2 - rate + self.dbar ** 2 / g.eps
            floor = self.dbar / lam
            if floor ** 2 / 2 >= b.V_T:
                fail("bounds.V_T", b.V_T,
                      f"the high-gain observer only guarantees ||e2|| -> {floor:.4g}: "
                      f"V_T must exceed {floor ** 2 / 2:.4g}")


def _acute_corner(region, foot, depth):
    """``(x, y, interior angle in degrees)`` of a sharp polygon corner narrower than 90
    degrees whose anchors leave ``F`` at ``depth`` from the boundary point ``foot``, else
    ``None``: along an edge's inward normal from ``u`` before the corner (interior angle
    ``theta``), the other edge is crossed beyond ``u tan(theta)`` deep, so within ``depth /
    tan(theta)`` of it (and at it, at any depth). With the corners rounded by ``r >= depth /
    2`` every anchor stays inside: from the arc, ``r`` to its centre (inside) and at most
    ``r`` on; from an edge at the arc's tangent point, ``r cot(theta / 2) tan(theta) >= 2 r``.
    """
    for m in getattr(region, "members", (region,)):
        V = getattr(m, "_V", None)
        if V is None or m.corner_radius > 0:
            continue
        V = np.asarray(V, float)
        theta = np.pi - 2.0 * np.arctan(corner_tangents(V))
        u = np.hypot(*(V - np.asarray(foot, float)).T)
        for i in np.flatnonzero((theta < 0.5 * np.pi) & (u <= depth / np.tan(theta) + 1e-9)):
            return float(V[i][0]), float(V[i][1]), float(np.degrees(theta[i]))
    return None
