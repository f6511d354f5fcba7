"""What each scenario key means: its unit, allowed values, the designs that read it, one line.

The types and defaults come from the settings' dataclasses (:mod:`planner.scenario`); this
table adds what a dataclass cannot say. ``optimize --show-scenario`` writes the units as
comments from it, and ``optimize --scenario-reference`` renders docs/scenario-reference.md
from it and the dataclasses (:func:`planner.scenario.scenario_reference`; a test checks the
committed page is the generated one, and that every key of every section is here).
"""

from __future__ import annotations

from dataclasses import dataclass

__all__ = ["KeyInfo", "KEYS", "SECTION_INFO", "UNDOCUMENTED", "unit_of"]

BOTH, NLP, PAPER, LOOP, ALL = ("both designs", "nlp", "smootherstep", "closed loop",
                               "everything")


@dataclass(frozen=True)
class KeyInfo:
    """One key of a section.

    Attributes
    ----------
    unit : str
        ``"m"``, ``"s"``, ``"rad"``, ``"m/s"``, ... or ``""`` for a pure number or a word.
    allowed : str
        The values accepted, in words (the checks of :mod:`planner.scenario` enforce them).
    read_by : str
        Who reads it: both designs, ``nlp``, ``smootherstep``, the closed loop, everything.
    meaning : str
        One line.
    """

    unit: str
    allowed: str
    read_by: str
    meaning: str


SECTION_INFO = {
    "name": "The scenario's name (top-level key; default: the file's stem).",
    "system": "The agent `x' = f(x, t) + v + d` and its initial state.",
    "disturbance": "The disturbance `d` and its Euclidean bound `dbar`.",
    "gains": "Controller and observer gains.",
    "bounds": "The bounds `V <= V_M`, the threshold `V_T` and the dwell-time method; `V_M` "
              "and `V_T` may instead be given as bounds on `||z||` (`z_max`, `z_min`; "
              "`V = ||z||^2 / 2`) or on `||e||` (`e_max`, `e_min`; `V = ||e||^2 / 4`).",
    "region": "The feedback region `F` (one `[region]` table), or several disjoint ones as "
              "`[[regions]]` tables with the same keys. Each kind takes its own keys only.",
    "region.motion": "A region's known rigid motion (a `[region.motion]` table, or a "
                     "`[regions.motion]` table after its `[[regions]]` table): the translation "
                     "`c(t)` of its centre `o` (a polygon's: the vertex mean) and the turn "
                     "`theta(t) = spin t` about it, `F(t) = o + c(t) + R(theta(t)) (F0 - o)`. "
                     "Without it the region is static. Each kind takes its own keys only; "
                     "the checks against it sample the whole mission.",
    "path": "The desired path `x_d = g(t)` and its timing law. Each kind takes its own keys "
            "only. A waypoint route is a C2 spline (continuous acceleration, the smoothness "
            "the reference needs) followed at constant `speed`. Through sparse corners that "
            "spline swings wide: around a 6 m x 5 m loop of six points it strays 0.89 m "
            "outside the polygon. With `corner_radius = r > 0` the route keeps to the "
            "polygon instead: each leg straight, each corner (turn `phi`) an arc of radius `r` "
            "tangent to both legs, `r tan(phi / 2)` from the corner, passing `r (1 / cos(phi "
            "/ 2) - 1)` inside it; the spline runs through knots on the legs (at most `r` "
            "apart) and the arcs (every 15 degrees) and keeps within 2 % of `r` of them, its "
            "peak acceleration up to 1.25 `speed^2 / r` where the curvature steps from 0 to "
            "`1 / r`. Either way the route's largest distance from its polygon (legs and "
            "arcs) is checked against `deviation`: beyond it `plan`, `compare` and `optimize` "
            "warn with the distance and the point.",
    "limits": "Limits on the reference's speed and acceleration (position components); "
              "unset: the NLP in a comparison takes the smootherstep design's peaks "
              "(`dwellplan.report.like_for_like_limits`).",
    "design": "Settings of the switching-trajectory designs.",
    "simulation": "Closed-loop simulation settings.",
}
"""One line per section (and the top-level ``name``)."""

KEYS = {
    "name": {"name": KeyInfo("", "a one-line string of 1 to 100 printable characters", ALL,
                             "The scenario's name, in reports and figures.")},
    "system": {
        "dim": KeyInfo("", "an integer from 2 to 12", ALL, "State dimension `n`."),
        "drift": KeyInfo("", "`linear`, `zero`, `expression` or `python`", ALL,
                         "`f(x) = A x`, `f = 0` (a single integrator), expressions in "
                         "`x1 .. xn`, `t` (`system.f`), or an importable Python function "
                         "(`system.function`)."),
        "A": KeyInfo("1/s", "a number (meaning `A I`) or an `n x n` matrix", ALL,
                     "The drift matrix (ignored for zero drift); its spectral norm is the "
                     "Lipschitz constant `c`."),
        "f": KeyInfo("", "`n` expressions in `x1 .. xn`, `t`, `pi` and the parameters' names",
                     ALL, "The components of `f(x, t)` for `drift = \"expression\"` (parsed "
                          "without `eval`)."),
        "parameters": KeyInfo("", "a table of named numbers", ALL,
                              "Numbers the expressions may use (a sweep varies "
                              "`system.parameters.NAME`)."),
        "function": KeyInfo("", "`\"module:function\"`, or unset", ALL,
                            "The drift of `drift = \"python\"`."),
        "lipschitz": KeyInfo("1/s", "> 0, or unset (then closed form or estimated)", ALL,
                             "The Lipschitz constant `c` of `f` in `x`, checked by sampling."),
        "mu": KeyInfo("1/s", "a number, or unset (then closed form or estimated)", ALL,
                      "The one-sided Lipschitz constant, used with `bounds.growth = "
                      "\"one-sided\"`."),
        "position": KeyInfo("", "two distinct state indices in `0..n-1`", ALL,
                            "The state components that `F` and the path constrain."),
        "x0": KeyInfo("m (position)", "`n` numbers; the position inside `F` (default: "
                      "paper-simulation's; in a file with its own `[region]`, `[[regions]]` "
                      "or `[path]` and neither `x0` nor `xhat0`, the reference's start "
                      "`x_d(0)`, the anchor at the cushion depth, which `--show-scenario` "
                      "notes)",
                      ALL,
                      "Initial true state (Assumption 1: inside `F`); an initial plan's "
                      "reference starts at `x_d(0)`, and the initial errors are "
                      "`||xhat0 - x_d(0)||` and `||x0 - xhat0||`."),
        "xhat0": KeyInfo("m (position)", "`n` numbers (default: paper-simulation's, moved "
                         "with `x0`; with `x0` at `x_d(0)`, `x0` plus 0.1 m on each position "
                         "component)", ALL, "Initial state estimate."),
    },
    "disturbance": {
        "kind": KeyInfo("", "`uniform`, `bounded`, `adversarial`, `gust`, `step` or `none`",
                        LOOP,
                        "`uniform`: each component uniform on `[low, high]` every step (the "
                        "paper); `bounded`: uniform in the ball of radius `bound`; "
                        "`adversarial`: `dbar e2 / ||e2||`; `gust`: `mean` plus an "
                        "Ornstein-Uhlenbeck process, clipped to `dbar`; `step`: uniform whose "
                        "mean is `before` until `step_time`; `none`: `d = 0`."),
        "low": KeyInfo("m/s", "a number <= `high`", ALL,
                       "Lower end of each component (uniform kind)."),
        "high": KeyInfo("m/s", "a number >= `low`", ALL,
                        "Upper end of each component (uniform kind)."),
        "mean": KeyInfo("m/s", "one number, or `n` numbers; its norm <= `dbar`", LOOP,
                        "Gust: the mean about which the process varies."),
        "sigma": KeyInfo("m/s", ">= 0", LOOP,
                         "Gust: stationary standard deviation of each component about the "
                         "mean."),
        "tau": KeyInfo("s", "> 0", LOOP,
                       "Gust: correlation time, `E[y(t) y(t+s)] = sigma^2 exp(-s/tau)`."),
        "before": KeyInfo("m/s", "a number", LOOP,
                          "Step: each component's mean before `step_time` (after it: "
                          "`(low + high)/2`)."),
        "step_time": KeyInfo("s", ">= 0", LOOP, "Step: when the mean changes."),
        "bound": KeyInfo("m/s", ">= 0, or unset; required for `bounded` and `adversarial`",
                         ALL, "The Euclidean bound `dbar`; unset for the uniform kind: "
                              "`sqrt(n) max(|low|, |high|)`."),
    },
    "gains": {
        "k1": KeyInfo("1/s", "> 0; `k1 x simulation.dt <= 0.2`", ALL,
                      "Control gain (smallest eigenvalue)."),
        "k2": KeyInfo("1/s", "> `c` (the drift's Lipschitz constant); `k2 x dt <= 0.2`", ALL,
                      "Observer gain (smallest eigenvalue)."),
        "observer": KeyInfo("", "`sliding-mode` or `high-gain`", ALL,
                            "`v_r = k2 e2 + dbar sgn(e2)` or `k2 e2 + (dbar^2 / eps) e2`."),
        "eps": KeyInfo("m^2/s", "> 0", ALL, "The high-gain observer's parameter (that observer "
                                          "only)."),
    },
    "bounds": {
        "V_M": KeyInfo("m^2", "> 0 (or `z_max`, `e_max`)", ALL,
                       "Largest `V` allowed after the first stable phase."),
        "V_T": KeyInfo("m^2", "> 0 and < `V_M` (or `z_min`, `e_min`)", ALL,
                       "The threshold `V` must reach before each exit."),
        "growth": KeyInfo("", "`lipschitz` or `one-sided`", BOTH,
                          "How the tight bounds grow outside `F`: at the Lipschitz constant "
                          "`c`, or at the one-sided `mu <= c`."),
        "method": KeyInfo("", "`paper`, `single-integrator` (zero drift only) or `tight`",
                          PAPER, "Dwell-time bounds of the paper's design: Theorem 1, the "
                                 "Appendix, or this project's tight ones (the NLP's are "
                                 "`NlpOptions.method`; the certificate always uses the tight "
                                 "ones)."),
    },
    "region": {
        "kind": KeyInfo("", "`disk`, `ellipse`, `rectangle` or `polygon`", ALL,
                        "The shape of `F` (or of this member of `[[regions]]`)."),
        "center": KeyInfo("m", "`[x, y]`", ALL, "Disk, ellipse, rectangle: the centre."),
        "radius": KeyInfo("m", "> 0", ALL, "Disk: the radius."),
        "semi_axes": KeyInfo("m", "`[a, b]`, both > 0", ALL, "Ellipse: the semi-axes."),
        "size": KeyInfo("m", "`[width, height]`, both > 0", ALL,
                        "Rectangle: the whole (rounded) shape's size."),
        "angle": KeyInfo("rad", "a number", ALL,
                         "Ellipse, rectangle: rotation, counter-clockwise."),
        "vertices": KeyInfo("m", "at least 3 `[x, y]` pairs, convex, either orientation", ALL,
                            "Polygon: the vertices."),
        "corner_radius": KeyInfo("m", ">= 0, fitting every corner", ALL,
                                 "Rectangle, polygon: each corner rounded by an arc of this "
                                 "radius. The NLP's program (the `optimal` family) sees "
                                 "corners below 0.2 of the largest radius the edges hold "
                                 "rounded to that, inside the region; the certificate keeps "
                                 "the region's own corners."),
        "motion": KeyInfo("", "a `[region.motion]` table, or unset", ALL,
                          "The region's rigid motion (see `region.motion`); unset: static."),
    },
    "region.motion": {
        "kind": KeyInfo("", "`circle`, `lemniscate`, `waypoints` or `linear`", ALL,
                        "`c(t)`: a circle's or a lemniscate's position about the origin (the "
                        "region orbits where it is written), a waypoint route's position minus "
                        "its first point, or `velocity t`."),
        "radius": KeyInfo("m", "> 0; required", ALL, "Circle: the orbit's radius."),
        "rate": KeyInfo("rad/s", "non-zero; required", ALL,
                        "Circle: angular rate; lemniscate: rate of its parameter; the sign "
                        "gives the direction."),
        "phase": KeyInfo("rad", "a number", ALL,
                         "Circle: polar angle of `c(0)`; lemniscate: its parameter at 0."),
        "half_width": KeyInfo("m", "> 0; required", ALL, "Lemniscate: half its width."),
        "angle": KeyInfo("rad", "a number", ALL, "Lemniscate: rotation, counter-clockwise."),
        "points": KeyInfo("m", "at least 3 `[x, y]` pairs, no two consecutive equal; required",
                          ALL, "Waypoints: a C2 spline through them, followed at constant "
                               "speed from the first (`c(0) = 0`)."),
        "speed": KeyInfo("m/s", "> 0; required", ALL, "Waypoints: the constant speed."),
        "closed": KeyInfo("", "`true` or `false`", ALL,
                          "Waypoints: lap after lap, or once (then the region stops)."),
        "velocity": KeyInfo("m/s", "`[vx, vy]`; required", ALL,
                            "Linear: the constant velocity."),
        "spin": KeyInfo("rad/s", "a number", ALL,
                        "Every kind: the turn rate about the moving centre."),
    },
    "path": {
        "kind": KeyInfo("", "`circle`, `lemniscate` or `waypoints`", ALL,
                        "The desired path (entirely outside `F`)."),
        "center": KeyInfo("m", "`[x, y]`", ALL, "Circle, lemniscate: the centre."),
        "radius": KeyInfo("m", "> 0", ALL, "Circle: the radius."),
        "rate": KeyInfo("rad/s", "non-zero; at most 0.05 rad per simulation step", ALL,
                        "Circle: angular rate; lemniscate: rate of its parameter; the sign "
                        "gives the direction."),
        "phase": KeyInfo("rad", "a number", ALL,
                         "Circle: polar angle of `g(0)`; lemniscate: its parameter at 0."),
        "half_width": KeyInfo("m", "> 0", ALL, "Lemniscate: half its width `a`."),
        "angle": KeyInfo("rad", "a number", ALL, "Lemniscate: rotation, counter-clockwise."),
        "points": KeyInfo("m", "at least 3 `[x, y]` pairs, no two consecutive equal", ALL,
                          "Waypoints: the corners of the route, followed at constant speed: a "
                          "C2 spline through them, or their polygon with rounded corners "
                          "(`corner_radius`)."),
        "speed": KeyInfo("m/s", "> 0", ALL, "Waypoints: the constant speed."),
        "closed": KeyInfo("", "`true` or `false`", ALL,
                          "Waypoints: a closed route (lap after lap) or an open one (once; "
                          "the mission may not be longer)."),
        "corner_radius": KeyInfo("m", ">= 0; each leg at least as long as its two corners' "
                                 "arcs need, `r tan(turn / 2)` each", ALL,
                                 "Waypoints: 0, a spline through the points (it may swing "
                                 "wide of the polygon between sparse corners); > 0, the "
                                 "polygon's straight legs joined by arcs of this radius (see "
                                 "below)."),
        "deviation": KeyInfo("m", "> 0", ALL,
                             "Waypoints: a warning when the route strays farther than this "
                             "from its polygon (the legs, and the arcs when rounded), with the "
                             "distance and where."),
        "others": KeyInfo("rad or state units", "`polar-angle` (circle only), `heading`, or "
                          "`n - 2` numbers", ALL,
                          "The non-position components of `g(t)`."),
        "frame": KeyInfo("", "`world`, or `region` (exactly one region has a motion)", ALL,
                         "The frame the path is written in: `region` carries it with the "
                         "moving region, `o + c(t) + R(theta(t)) (g(t) - o)`."),
    },
    "limits": {
        "speed": KeyInfo("m/s", "> the path's own peak speed, or unset", BOTH,
                         "Limit on the reference's speed (certificate condition 4): the NLP "
                         "plans within it; the smootherstep design has no limits (its "
                         "certificate checks them, and `optimize` says when its closed loop "
                         "flew beyond them)."),
        "accel": KeyInfo("m/s^2", "> the path's own peak acceleration, or unset", BOTH,
                         "Limit on the reference's acceleration (condition 4), as `speed`."),
    },
    "design": {
        "partition": KeyInfo("", "3 weights summing to 1; `p1, p3 > 0`, `p2 >= 0`", PAPER,
                             "The excursion's split: exit, on the path, return (the NLP "
                             "chooses its own)."),
        "cushion": KeyInfo("m", "> 0, inside `F` along every inward normal (default: 0.9, "
                                "or 0.9 of the shallowest region's depth when that does "
                                "not fit)", BOTH,
                           "Depth of the cushion point `x_b + Phi` where excursions end "
                           "(smootherstep); where the NLP's first stable phase starts (it "
                           "chooses its later cushions)."),
        "alpha": KeyInfo("s", "> 0, <= 60 and < `simulation.duration`", BOTH,
                         "Minimum stable duration (Remark 2)."),
        "exit_depth": KeyInfo("m", ">= 0 and < `F`'s depth", BOTH,
                              "Depth of the exit point (0: the paper's `x_b`); the NLP exits "
                              "from at least the depth the bounds need."),
        "v_cross": KeyInfo("m/s", ">= 0 and < `limits.speed`, or unset", NLP,
                           "Least normal speed of the reference where it crosses the "
                           "boundary."),
        "cycles": KeyInfo("", "an integer from 1 to 200", BOTH,
                          "Excursions of the offline plan (`plan-<design>.json`)."),
        "horizon": KeyInfo("", "an integer from 1 to 5", NLP,
                           "Cycles the online NLP plans ahead at each switch."),
        "tolerance": KeyInfo("m", "> 0 and <= 100", BOTH,
                             "Distance to `x_d(t)` that counts as tracking (the tracked "
                             "shares; the tracked objective)."),
        "objective": KeyInfo("", "`on-path` or `tracked`", NLP,
                             "What the NLP maximises: time on the path, or tracked time "
                             "within `tolerance` (predicted by `error_model`)."),
        "error_model": KeyInfo("", "`learned` or `worst-case`", NLP,
                               "The tracked objective's model of the position error's growth: "
                               "learned in flight at each re-entry, or the worst-case bound "
                               "(the certificate always uses the worst case)."),
        "error_margin": KeyInfo("", ">= 0 and <= 10 (standard deviations)", NLP,
                                "The learned model's confidence margin."),
        "error_forgetting": KeyInfo("", "> 0 and <= 1", NLP,
                                    "The learned model's forgetting factor: the older samples' "
                                    "weight is multiplied by it at each new sample."),
        "anchor_smoothing": KeyInfo("s", ">= 0 and <= 10", BOTH,
                                    "Window over which the anchors are averaged where `F`'s "
                                    "closest-point map has kinks (corners); 0: none."),
    },
    "simulation": {
        "duration": KeyInfo("s", "> 0; 10 to 5e7 steps of `dt`", LOOP,
                            "Mission time of each closed-loop run."),
        "dt": KeyInfo("s", "> 0 and <= 0.05", LOOP, "Fixed step of the closed loop."),
        "seed": KeyInfo("", "an integer from 0 to 2^32 - 1", LOOP,
                        "First seed (runs take `seed` to `seed + runs - 1`)."),
        "runs": KeyInfo("", "an integer from 1 to 10000", LOOP,
                        "Closed-loop runs per design."),
    },
}
"""Every key of every section (``region`` also for each ``[[regions]]`` table, and
``region.motion`` for a region's motion table)."""


UNDOCUMENTED = KeyInfo("?", "see the section's docstring", "?",
                       "(not in planner/keys.py yet: add it there)")
"""What the reference shows for a key that :data:`KEYS` lacks (a test fails on it)."""


def unit_of(section: str, key: str) -> str:
    """The unit of a key, ``""`` for none or an unknown key.

    Examples
    --------
    >>> unit_of("region", "angle"), unit_of("design", "cycles"), unit_of("regions", "center")
    ('rad', '', 'm')
    >>> unit_of("regions.motion", "spin")
    'rad/s'
    """
    section = "region" + section[len("regions"):] if section.startswith("regions") else section
    info = KEYS.get(section, {}).get(key)
    return info.unit if info else ""

