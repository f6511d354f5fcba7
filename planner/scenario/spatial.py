"""The scenario's sections that place things in the plane: the region, its motion and the path."""

from __future__ import annotations

import math
from dataclasses import dataclass, fields
from typing import Any

from .validation import (
    ScenarioError,
    built,
    check_kind_keys,
    choice,
    did_you_mean,
    fail,
    finite,
    pairs,
    plain,
    type_name,
    vector,
)

__all__ = [
    "REGION_KEYS", "PATH_KEYS", "MOTION_KEYS", "MOTION_REQUIRED", "Motion", "motion_from",
    "Region", "PathSpec",
]


REGION_KEYS = {"disk": ("center", "radius"),
               "ellipse": ("center", "semi_axes", "angle"),
               "rectangle": ("center", "size", "angle", "corner_radius"),
               "polygon": ("vertices", "corner_radius")}
"""The keys of each region kind (besides ``kind``)."""


PATH_KEYS = {"circle": ("center", "radius", "rate", "phase", "others"),
             "lemniscate": ("center", "half_width", "rate", "phase", "angle", "others"),
             "waypoints": ("points", "speed", "closed", "others")}
"""The keys of each path kind (besides ``kind`` and ``frame``, which every kind takes)."""


MOTION_KEYS = {"circle": ("radius", "rate", "phase", "spin"),
               "lemniscate": ("half_width", "rate", "phase", "angle", "spin"),
               "waypoints": ("points", "speed", "closed", "spin"),
               "linear": ("velocity", "spin")}
"""The keys of each motion kind (besides ``kind``), ``[region.motion]``."""


MOTION_REQUIRED = {"circle": ("radius", "rate"), "lemniscate": ("half_width", "rate"),
                   "waypoints": ("points", "speed"), "linear": ("velocity",)}
"""The keys each motion kind needs (the others default: ``phase``, ``angle``, ``spin`` 0,
``closed`` true)."""


@dataclass(frozen=True)
class Motion:
    """A feedback region's known rigid motion (``[region.motion]``, or a ``[[regions]]``
    table's ``motion``): a translation ``c(t)`` of its centre and a turn ``theta(t) = spin t``
    about it, ``F(t) = o + c(t) + R(theta(t)) (F0 - o)`` (:mod:`planner.motion`).

    Attributes
    ----------
    kind : {"circle", "lemniscate", "waypoints", "linear"}
        ``c(t)`` a circle's or a lemniscate's position about the origin (the region orbits
        where it is written), a waypoint route's position minus its first point, or
        ``velocity t``.
    radius : float
        Circle (m, > 0; required).
    rate : float
        Circle: angular rate; lemniscate: rate of its parameter (rad/s, non-zero; required).
    phase : float
        Circle, lemniscate: as the path kind's (rad, default 0).
    half_width : float
        Lemniscate: half its width (m, > 0; required).
    angle : float
        Lemniscate: rotation (rad, default 0).
    points : list of (x, y)
        Waypoints: at least 3 (required).
    speed : float
        Waypoints: constant speed (m/s, > 0; required).
    closed : bool
        Waypoints: lap after lap (default) or once.
    velocity : (vx, vy)
        Linear: the constant velocity (m/s; required).
    spin : float
        Turn rate about the moving centre (rad/s, default 0), every kind.

    A required key left unset, or a key of another kind, is refused; the object keeps its
    kind's keys only (the others at their defaults, unset).

    Examples
    --------
    >>> Motion(kind="circle", radius=1.5, rate=0.2)
    Motion(kind='circle', radius=1.5, rate=0.2, phase=0.0, spin=0.0)
    >>> Motion(kind="linear", velocity=(0.2, 0.0)).build().peak_speed(extent=1.0)
    0.2
    """

    kind: str = "circle"
    radius: float | None = None
    rate: float | None = None
    phase: float = 0.0
    half_width: float | None = None
    angle: float = 0.0
    points: tuple | None = None
    speed: float | None = None
    closed: bool = True
    velocity: tuple | None = None
    spin: float = 0.0

    def __post_init__(self):
        w = "region.motion"
        kind = choice(f"{w}.kind", self.kind, tuple(MOTION_KEYS))
        keys = MOTION_KEYS[kind]
        for f in fields(self):
            if f.name != "kind" and f.name not in keys:
                object.__setattr__(self, f.name, f.default)
        for name in MOTION_REQUIRED[kind]:
            if getattr(self, name) is None:
                fail(f"{w}.{name}", None, f"required for a {kind!r} motion (its keys: "
                                           f"{', '.join(keys)})")
        for name in ("radius", "half_width", "speed"):
            if name in keys:
                object.__setattr__(self, name, finite(f"{w}.{name}", getattr(self, name),
                                                       low=0.0, low_open=True))
        for name in ("phase", "angle", "spin"):
            if name in keys:
                object.__setattr__(self, name, finite(f"{w}.{name}", getattr(self, name)))
        if "rate" in keys:
            object.__setattr__(self, "rate", finite(f"{w}.rate", self.rate))
            if self.rate == 0.0:
                fail(f"{w}.rate", self.rate, "must be non-zero (its sign sets the direction)")
        if kind == "waypoints":
            object.__setattr__(self, "points", pairs(f"{w}.points", self.points, 3))
            if not isinstance(self.closed, bool):
                fail(f"{w}.closed", self.closed, f"must be true or false (got "
                                                  f"{type_name(self.closed)})")
        if kind == "linear":
            object.__setattr__(self, "velocity", vector(f"{w}.velocity", self.velocity, 2))
        self.build()    # a spline that cannot be built: one line naming the field

    def build(self):
        """The :class:`planner.motion.RegionMotion`."""
        from ..motion import RegionMotion

        k, s = self.kind, self.spin
        if k == "circle":
            build = lambda: RegionMotion.circle(self.radius, self.rate, self.phase, s)  # noqa
        elif k == "lemniscate":
            build = lambda: RegionMotion.lemniscate(self.half_width, self.rate,  # noqa: E731
                                                    self.phase, self.angle, s)
        elif k == "waypoints":
            build = lambda: RegionMotion.waypoints(self.points, self.speed,  # noqa: E731
                                                   self.closed, s)
        else:
            build = lambda: RegionMotion.linear(self.velocity, s)  # noqa: E731
        return built("region.motion", build)

    def as_dict(self) -> dict:
        """The keys of its kind, as the TOML writes them."""
        return {"kind": self.kind, **{k: plain(getattr(self, k)) for k in MOTION_KEYS[self.kind]}}

    def __repr__(self) -> str:
        keys = ", ".join(f"{k}={getattr(self, k)!r}" for k in MOTION_KEYS[self.kind])
        return f"Motion(kind={self.kind!r}, {keys})"


def motion_from(value: Any):
    """``Region.motion`` from a TOML table (its keys checked), a :class:`Motion` or ``None``."""
    if value is None or isinstance(value, Motion):
        return value
    if not isinstance(value, dict):
        fail("region.motion", value, "must be a table ([region.motion], or motion = {kind = "
                                      "..., ...}) of a motion kind and its keys")
    names = [f.name for f in fields(Motion)]
    for key in value:
        if key not in names:
            fail(f"region.motion.{key}", value[key], "unknown key" + did_you_mean(key, names)
                  + f" (allowed: {', '.join(names)})")
    kind = value.get("kind", Motion.kind)
    if isinstance(kind, str) and kind in MOTION_KEYS:
        check_kind_keys("region.motion", MOTION_KEYS, kind, value)
    try:
        return Motion(**value)
    except TypeError as exc:  # pragma: no cover - every key is checked above
        raise ScenarioError(f"region.motion: {exc}") from None


@dataclass(frozen=True)
class Region:
    """One feedback region: a disk, an ellipse, a (rounded) rectangle or a convex polygon.

    ``F`` is this region, or the union of the scenario's ``[[regions]]`` (disjoint).

    Attributes
    ----------
    kind : {"disk", "ellipse", "rectangle", "polygon"}
    center : (x, y)
        Disk, ellipse, rectangle.
    radius : float
        Disk.
    semi_axes : (a, b)
        Ellipse.
    size : (width, height)
        Rectangle: of the whole (rounded) shape.
    angle : float
        Ellipse, rectangle: rotation, rad, counter-clockwise.
    vertices : list of (x, y)
        Polygon: convex, either orientation, at least 3.
    corner_radius : float
        Rectangle, polygon: each corner replaced by an arc of this radius tangent to both edges.
    motion : Motion or None
        Every kind: the region's known rigid motion (``[region.motion]``); ``None``: static.

    Keys of another kind are refused when given (:data:`REGION_KEYS`); the object keeps its
    kind's keys only (the others at their defaults).
    """

    kind: str = "disk"
    center: tuple[float, float] = (0.0, 0.0)
    radius: float = 1.0
    semi_axes: tuple[float, float] = (1.0, 1.0)
    size: tuple[float, float] = (2.0, 2.0)
    angle: float = 0.0
    vertices: tuple = ()
    corner_radius: float = 0.0
    motion: Motion | None = None

    def __post_init__(self):
        kind = choice("region.kind", self.kind, tuple(REGION_KEYS))
        keys = REGION_KEYS[kind]
        object.__setattr__(self, "motion", motion_from(self.motion))
        for f in fields(self):          # the other kinds' keys at their defaults
            if f.name not in ("kind", "motion") and f.name not in keys:
                object.__setattr__(self, f.name, f.default)
        if "center" in keys:
            object.__setattr__(self, "center", vector("region.center", self.center, 2))
        if kind == "disk":
            object.__setattr__(self, "radius", finite("region.radius", self.radius, low=0.0,
                                                       low_open=True))
        if kind == "ellipse":
            axes = vector("region.semi_axes", self.semi_axes, 2)
            for i, v in enumerate(axes):
                if v <= 0:
                    fail(f"region.semi_axes[{i}]", v, "must be > 0")
            object.__setattr__(self, "semi_axes", axes)
        if kind == "rectangle":
            size = vector("region.size", self.size, 2)
            for i, v in enumerate(size):
                if v <= 0:
                    fail(f"region.size[{i}]", v, "must be > 0")
            object.__setattr__(self, "size", size)
        if "angle" in keys:
            object.__setattr__(self, "angle", finite("region.angle", self.angle))
        if kind == "polygon":
            object.__setattr__(self, "vertices", pairs("region.vertices", self.vertices, 3))
        if "corner_radius" in keys:
            object.__setattr__(self, "corner_radius", finite("region.corner_radius",
                                                              self.corner_radius, low=0.0))
        self.shape()    # convexity, corner radius, ...: one line naming the field

    def shape(self):
        """The region object (:mod:`planner.regions`)."""
        from .. import regions

        k = self.kind
        if k == "disk":
            build = lambda: regions.Disk(self.center, self.radius)  # noqa: E731
        elif k == "ellipse":
            build = lambda: regions.Ellipse(self.center, self.semi_axes, self.angle)  # noqa
        elif k == "rectangle":
            build = lambda: regions.Rectangle(self.center, self.size, self.angle,  # noqa
                                              self.corner_radius)
        else:
            build = lambda: regions.Polygon(self.vertices, self.corner_radius)  # noqa: E731
        return built("region", build)

    def moving(self):
        """The :class:`planner.motion.MovingRegion` of a region with a motion, else ``None``."""
        from ..motion import MovingRegion

        return None if self.motion is None else MovingRegion(self.shape(), self.motion.build())

    def as_dict(self) -> dict:
        """The keys of its kind, as the TOML writes them (the motion is its own table)."""
        return {"kind": self.kind, **{k: plain(getattr(self, k)) for k in REGION_KEYS[self.kind]}}

    def __repr__(self) -> str:
        """The keys of its kind only (and the motion, when it has one).

        Examples
        --------
        >>> Region(kind="ellipse", semi_axes=(1.2, 0.8), angle=0.5)
        Region(kind='ellipse', center=(0.0, 0.0), semi_axes=(1.2, 0.8), angle=0.5)
        """
        keys = ", ".join(f"{k}={getattr(self, k)!r}" for k in REGION_KEYS[self.kind])
        motion = "" if self.motion is None else f", motion={self.motion!r}"
        return f"Region(kind={self.kind!r}, {keys}{motion})"


@dataclass(frozen=True)
class PathSpec:
    """The desired path ``x_d`` with its timing law ``g(t)``.

    Attributes
    ----------
    kind : {"circle", "lemniscate", "waypoints"}
        A circle at a constant angular rate; a lemniscate of Bernoulli,
        ``s = phase + rate t``, ``g = center + Rot(angle) [a cos s, a sin s cos s]/(1 + sin^2 s)``;
        a C2 cubic spline through waypoints (chord-length parametrised, periodic when closed,
        not-a-knot ends when open) followed at constant speed from the first point.
    center : (x, y)
        Circle, lemniscate.
    radius : float
        Circle (m).
    rate : float
        Circle: angular rate (rad/s); lemniscate: rate of its parameter (rad/s). The sign gives
        the direction.
    phase : float
        Circle: polar angle of ``g(0)``; lemniscate: its parameter at ``t = 0`` (rad).
    half_width : float
        Lemniscate: ``a``, half its width (m).
    angle : float
        Lemniscate: rotation (rad, counter-clockwise).
    points : list of (x, y)
        Waypoints, at least 3, no two consecutive ones equal.
    speed : float
        Waypoints: the constant speed (m/s).
    closed : bool
        Waypoints: a closed route (followed lap after lap) or an open one (followed once: the
        mission may not be longer).
    others : "polar-angle", "heading" or list of float
        The non-position components of ``g(t)``: the polar angle of ``g(t)`` about the circle's
        centre (circle only, one component; the heading of the paper's simulation), the path's
        tangent angle (``heading``, continuous; one component), or constants.
    frame : {"world", "region"}
        The frame the path is written in: the world, or the frame of the one moving region
        (``g_world(t) = o + c(t) + R(theta(t)) (g(t) - o)``, :class:`planner.motion.CarriedPath`).
    """

    kind: str = "circle"
    center: tuple[float, float] = (0.0, 0.0)
    radius: float = 2.0
    rate: float = math.pi / 5
    phase: float = 0.0
    half_width: float = 2.0
    angle: float = 0.0
    points: tuple = ()
    speed: float = 1.0
    closed: bool = True
    others: Any = "polar-angle"
    frame: str = "world"

    def __post_init__(self):
        kind = choice("path.kind", self.kind, tuple(PATH_KEYS))
        keys = PATH_KEYS[kind]
        for f in fields(self):
            if f.name not in ("kind", "frame") and f.name not in keys:
                object.__setattr__(self, f.name, f.default)
        if "center" in keys:
            object.__setattr__(self, "center", vector("path.center", self.center, 2))
        if kind == "circle":
            object.__setattr__(self, "radius", finite("path.radius", self.radius, low=0.0,
                                                       low_open=True))
        if "rate" in keys:
            object.__setattr__(self, "rate", finite("path.rate", self.rate))
            if self.rate == 0.0:
                fail("path.rate", self.rate, "must be non-zero")
            object.__setattr__(self, "phase", finite("path.phase", self.phase))
        if kind == "lemniscate":
            object.__setattr__(self, "half_width", finite("path.half_width", self.half_width,
                                                           low=0.0, low_open=True))
            object.__setattr__(self, "angle", finite("path.angle", self.angle))
        if kind == "waypoints":
            object.__setattr__(self, "points", pairs("path.points", self.points, 3))
            object.__setattr__(self, "speed", finite("path.speed", self.speed, low=0.0,
                                                      low_open=True))
            if not isinstance(self.closed, bool):
                fail("path.closed", self.closed, f"must be true or false (got "
                                                  f"{type_name(self.closed)})")
        if isinstance(self.others, str):
            choice("path.others", self.others, ("polar-angle", "heading"))
            if self.others == "polar-angle" and kind != "circle":
                fail("path.others", self.others, f"'polar-angle' is the polar angle about a "
                                                  f"circle's centre: for a {kind} path use "
                                                  f"'heading' or constants")
        else:
            object.__setattr__(self, "others", vector("path.others", self.others))
        choice("path.frame", self.frame, ("world", "region"))
        if self.frame == "region" and self.others == "polar-angle":
            fail("path.others", self.others, "'polar-angle' is about a circle's centre in the "
                                              "world: with path.frame = 'region' use 'heading' "
                                              "or constants")
        self.shape()

    def shape(self):
        """The path object (:mod:`planner.paths`)."""
        from .. import paths

        k = self.kind
        if k == "circle":
            build = lambda: paths.CirclePath(self.center, self.radius, self.rate,  # noqa: E731
                                             self.phase)
        elif k == "lemniscate":
            build = lambda: paths.Lemniscate(self.center, self.half_width, self.rate,  # noqa
                                             self.phase, self.angle)
        else:
            build = lambda: paths.WaypointRoute(self.points, self.speed, self.closed)  # noqa
        return built("path", build)

    def as_dict(self) -> dict:
        """The keys of its kind and the frame, as the TOML writes them."""
        return {"kind": self.kind, **{k: plain(getattr(self, k)) for k in PATH_KEYS[self.kind]},
                "frame": self.frame}

    def __repr__(self) -> str:
        """The keys of its kind only (and the frame when it is the region's)."""
        keys = ", ".join(f"{k}={getattr(self, k)!r}" for k in PATH_KEYS[self.kind]
                         + (("frame",) if self.frame != "world" else ()))
        return f"PathSpec(kind={self.kind!r}, {keys})"
