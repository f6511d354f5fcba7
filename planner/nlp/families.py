"""The program families: how each phase's transitions are shaped, as variables and constraints.

- :class:`BlendFamily` (``"paper-blends"``, ``"quintic"``): the paper's blends between the path
  and points inside ``F``. Per stable phase the duration ``Ta`` and end depth ``eta``; per
  excursion the partitions ``T1, T2, T3`` and the cushion depth ``delta``. ``"quintic"`` gives
  the blends free end slopes (radial speeds through the switches).
- :class:`FreeFamily` (``"free"``): the exit is one piece from the moving exit point; the return
  runs in two pieces through a free via point and arrives at the cushion depth moving; a stable
  phase brakes (to rest at a free depth, through the region's centre if that pays), holds and
  launches. A stable phase that starts at rest (pattern letter ``"R"``) has no brake.

Each family adds one phase at a time to a :class:`~planner.nlp.program.Builder` and gives a
paper-like initial guess for it.
"""

from __future__ import annotations

import math

import casadi as ca

__all__ = ["BlendFamily", "FreeFamily", "FAMILIES"]


def _speed_slopes(kin, t_start, T, a, b, ends):
    """Blend slopes of a piece whose end radial speeds are ``ends`` (zero when it does not
    move radially, or for the path)."""
    if ends is None:
        return 0.0, 0.0
    v0, v1 = ends
    dr0 = kin.radius(t_start, b) - kin.radius(t_start, a)
    dr1 = kin.radius(t_start + T, b) - kin.radius(t_start + T, a)
    flat = ca.logic_or(dr0 == 0, dr1 == 0)
    return (ca.if_else(flat, 0.0, v0 * T / ca.if_else(dr0 == 0, 1.0, dr0)),
            ca.if_else(flat, 0.0, v1 * T / ca.if_else(dr1 == 0, 1.0, dr1)))


class BlendFamily:
    """The paper's smootherstep blends (``quintic``: with free end slopes)."""

    def __init__(self, quintic: bool):
        self.quintic = quintic

    def stable(self, b, k, kind, state):
        t, e1, e2, dep, vr = state
        d, kin, bm = b.problem.design, b.kin, b.bm
        vfree = 1e3 if self.quintic else 0.0   # junction speeds: free, or zero (smootherstep)
        Ta = b.var(f"Ta{k}", d.alpha, 60.0)
        eta = b.var(f"eta{k}", 0.0, 0.98 * b.Rmax)
        vexit = b.var(f"vexit{k}", 0.0, vfree)
        n = len(b.w)
        b.var_index.append(("S", [n - 3, n - 2, n - 1]))
        # radial speeds at the ends set the slopes (all anchors lie on one ray)
        dr = kin.radius(t, eta) - kin.radius(t, dep)
        if self.quintic:
            b.con(dr, 0.02, ca.inf, f"outward S{k}")
            s0, s1 = vr * Ta / dr, vexit * Ta / dr
        else:
            s0 = s1 = 0.0
        ins, centre = [], []
        for r in b.rs_inside[1:]:
            sd = kin.blend(t, Ta, dep, eta, s0, s1, r)[0]
            ins.append((sd, *bm.decay(e1, e2, r * Ta)))
            centre.append(-sd / b.Rmax)
        b.inside(ins, f"S{k}")
        if self.quintic:
            b.upper(centre, 0.98, 4000.0, f"not past the centre S{k}")
        b.blend_limits(t, Ta, dep, eta, s0, s1, f"S{k}")
        return b.close_stable(k, t, e1, e2, Ta, eta, vexit, [("stable", dep, eta, Ta, s0, s1)])

    def excursion(self, b, k, state):
        t, e1, e2, dep, vr = state
        d, opt, kin = b.problem.design, b.options, b.kin
        vfree = 1e3 if self.quintic else 0.0
        T1 = b.var(f"T1_{k}", opt.min_partition, 60.0)
        T2 = b.var(f"T2_{k}", 0.0, 60.0)
        T3 = b.var(f"T3_{k}", opt.min_partition, 60.0)
        delta = b.var(f"delta{k}", 0.0, b.Rmax)
        ventry = b.var(f"ventry{k}", 0.0, vfree if opt.entry_speed else 0.0)
        n = len(b.w)
        b.var_index.append(("X", list(range(n - 5, n))))
        t3 = t + T1 + T2
        tend = t3 + T3
        if self.quintic:
            s0_1 = vr * T1 / (kin.radius(t, None) - kin.radius(t, dep))
            s1_3 = ventry * T3 / (kin.radius(tend, None) - kin.radius(tend, delta))
        else:
            s0_1 = s1_3 = 0.0
        b.blend_limits(t, T1, dep, None, s0_1, 0.0, f"X{k} exit")
        b.blend_limits(t3, T3, None, delta, 0.0, s1_3, f"X{k} return")
        b.single_crossing(t, T1, dep, None, e1, e2, 0.0, f"X{k} exit", outward=True,
                          slopes=(s0_1, 0.0))
        b.single_crossing(t3, T3, None, delta, e1, e2, T1 + T2, f"X{k} return", outward=False,
                          slopes=(0.0, s1_3))
        if d.v_cross is not None and d.v_cross > 0:
            b.crossing(t, T1, dep, None, s0_1, 0.0, +1, f"X{k} exit")
            b.crossing(t3, T3, None, delta, 0.0, s1_3, -1, f"X{k} return")
        b.outside(t, e1, e2, T1, T2, f"X{k}")
        return b.close_excursion(k, t, e1, e2, (T1, T2, T3), delta, ventry,
                                 [("exit", dep, None, T1, s0_1, 0.0),
                                  ("path", None, None, T2, 0.0, 0.0),
                                  ("return", None, delta, T3, 0.0, s1_3)])

    def guess(self, prog, kind, state):
        """Values of a phase's variables like the paper's design, and the state after it."""
        pb, bm = prog.problem, prog.bm
        d, R = pb.design, pb.max_depth
        t, e1, e2, dep = state
        if kind == "X":
            Tx = 0.8 * float(bm.max_dwell(e1, e2))
            values = [0.35 * Tx, 0.3 * Tx, 0.35 * Tx, min(0.95 * R, 0.95 * d.cushion + 0.05),
                      0.0]
            e1, e2 = (float(v) for v in bm.grow(e1, e2, Tx))
            return values, (t + Tx, e1, e2, dep)
        Ta = max(d.alpha, float(bm.min_dwell(e1, e2))) * 1.5 + 0.2
        eta = min(0.05 + 3 * math.sqrt(2 * pb.V_T), 0.5 * R)
        e1, e2 = (float(v) for v in bm.decay(e1, e2, Ta))
        return [Ta, eta, 0.0], (t + Ta, e1, e2, dep)


class FreeFamily:
    """Free-form quintic pieces with free end speeds (see the module's notes)."""

    def centre(self, b, t_start, T, a, bb, ends, tag):
        """Off the polar case, a piece between depths keeps off the region's centre (the
        anchors' radii are distances there); the polar pieces may pass through it."""
        if not b.kin.polar:
            deep = [-b.kin.piece(t_start, T, a, bb, ends, r)[0] / b.Rmax for r in b.rs[1:-1]]
            b.upper(deep, 0.95, 4000.0, f"not past the centre {tag}")

    def _pieces(self, b, t, specs):
        """Pieces ``(label, start, end, duration, slope0, slope1)`` from specs with end speeds,
        laid end to end from ``t``."""
        out = []
        for label, a, bb, T, ends in specs:
            out.append((label, a, bb, T, *_speed_slopes(b.kin, t, T, a, bb, ends)))
            t = t + T
        return out

    def stable(self, b, k, kind, state):
        # brake (to rest at depth q), hold at q, launch (to the exit depth, moving);
        # "R", a stable phase from rest: hold and launch only
        t, e1, e2, dep, vr = state
        d, opt, kin, bm = b.problem.design, b.options, b.kin, b.bm
        rest = kind == "R"
        if rest:
            Tb, q = 0.0, dep
        else:
            Tb = b.var(f"Tb{k}", opt.min_partition, 60.0)
            q = b.var(f"q{k}", 0.0, (1.9 if kin.polar else 0.98) * b.Rmax)
        Th = b.var(f"Th{k}", 0.0, 60.0)
        Tl = b.var(f"Tl{k}", opt.min_partition, 60.0)
        eta = b.var(f"eta{k}", 0.0, 0.98 * b.Rmax)
        vexit = b.var(f"vexit{k}", 0.0, 1e3)
        n = 4 if rest else 6
        b.var_index.append((kind, list(range(len(b.w) - n, len(b.w)))))
        if not rest:
            b.con(q - dep, 0.01, ca.inf, f"brake inward S{k}")
        b.con(q - eta, 0.02, ca.inf, f"launch outward S{k}")
        sb = (vr, 0.0)
        sl = (0.0, vexit)
        tl = t + Tb + Th
        specs = ([] if rest else [("stable", dep, q, Tb, sb)]) + [("stable", q, q, Th, None),
                                                                 ("stable", q, eta, Tl, sl)]
        ins = []
        blends = [(tl, Tl, q, eta, sl, Tb + Th)]
        if not rest:
            blends.insert(0, (t, Tb, dep, q, sb, 0.0))
        else:
            ins.append((kin.depth_point_sd(t, dep), *bm.decay(e1, e2, 0.0)))
        for t_start, T, a, bb, ends, off in blends:
            for r in b.rs_inside[1:]:
                sd = kin.piece(t_start, T, a, bb, ends, r)[0]
                ins.append((sd, *bm.decay(e1, e2, off + r * T)))
        b.inside(ins, f"S{k}")
        if not rest:
            self.centre(b, t, Tb, dep, q, sb, f"S{k}")
            b.piece_limits(t, Tb, dep, q, sb, f"S{k} brake")
        self.centre(b, tl, Tl, q, eta, sl, f"S{k} launch")
        b.piece_limits(tl, Tl, q, eta, sl, f"S{k} launch")
        Ta = Tb + Th + Tl
        b.con(Ta, d.alpha, ca.inf, f"alpha S{k}")
        return b.close_stable(k, t, e1, e2, Ta, eta, vexit, self._pieces(b, t, specs))

    def excursion(self, b, k, state):
        # exit (one piece from the moving exit point), path, return in two pieces through a
        # free via point, arriving at the cushion depth moving
        t, e1, e2, dep, vr = state
        d, opt, kin = b.problem.design, b.options, b.kin
        T1 = b.var(f"T1_{k}", opt.min_partition, 60.0)
        T2 = b.var(f"T2_{k}", 0.0, 60.0)
        T3a = b.var(f"T3a_{k}", opt.min_partition, 60.0)
        T3b = b.var(f"T3b_{k}", opt.min_partition, 60.0)
        m = b.var(f"m{k}", -ca.inf, 0.98 * b.Rmax)
        u = b.var(f"u{k}", -1e3, 1e3)
        delta = b.var(f"delta{k}", 0.0, 0.98 * b.Rmax)
        vin = b.var(f"ventry{k}", 0.0, 1e3)
        n = len(b.w)
        b.var_index.append(("X", list(range(n - 8, n))))
        t3 = t + T1 + T2
        tm = t3 + T3a
        b.con(kin.radius(tm, None) - kin.radius(tm, m), 0.01, ca.inf, f"via inside path X{k}")
        b.con(delta - m, 0.01, ca.inf, f"via before cushion X{k}")
        s1_ = (vr, 0.0)
        s3a = (0.0, u)
        s3b = (u, -vin)
        b.piece_limits(t, T1, dep, None, s1_, f"X{k} exit")
        b.piece_limits(t3, T3a, None, m, s3a, f"X{k} return")
        b.piece_limits(tm, T3b, m, delta, s3b, f"X{k} entry")
        b.single_crossing(t, T1, dep, None, e1, e2, 0.0, f"X{k} exit", outward=True, ends=s1_)
        b.single_crossing(t3, T3a, None, m, e1, e2, T1 + T2, f"X{k} return", outward=False,
                          ends=s3a)
        b.single_crossing(tm, T3b, m, delta, e1, e2, T1 + T2 + T3a, f"X{k} entry",
                          outward=False, ends=s3b, whole=True)
        self.centre(b, tm, T3b, m, delta, s3b, f"X{k}")
        if d.v_cross is not None and d.v_cross > 0:
            # the crossings: in the exit blend and in the first return blend
            b.con(m, 0.0, ca.inf, f"via inside F X{k}")
            dr1 = kin.radius(t, None) - kin.radius(t, dep)
            b.crossing(t, T1, dep, None, vr * T1 / dr1, 0.0, +1, f"X{k} exit")
            dr3 = kin.radius(tm, m) - kin.radius(tm, None)
            b.crossing(t3, T3a, None, m, 0.0, u * T3a / dr3, -1, f"X{k} return")
        b.outside(t, e1, e2, T1, T2, f"X{k}")
        specs = [("exit", dep, None, T1, s1_), ("path", None, None, T2, None),
                 ("return", None, m, T3a, s3a), ("return", m, delta, T3b, s3b)]
        return b.close_excursion(k, t, e1, e2, (T1, T2, T3a + T3b), delta, vin,
                                 self._pieces(b, t, specs))

    def guess(self, prog, kind, state):
        """Values of a phase's variables like the paper's design, and the state after it."""
        pb, bm = prog.problem, prog.bm
        d, R = pb.design, pb.max_depth
        t, e1, e2, dep = state
        if kind == "X":
            Tx = 0.9 * float(bm.max_dwell(e1, e2))
            gap = pb.path_clearance
            delta = min(0.95 * R, 0.95 * d.cushion + 0.05)
            # a smootherstep-like excursion, its return split at its midpoint (where a
            # smootherstep blend is at its top speed, 1.875 times the mean)
            T3 = 0.22 * Tx
            values = [0.18 * Tx, 0.6 * Tx, 0.5 * T3, 0.5 * T3, 0.5 * (delta - gap),
                      -1.875 * (gap + delta) / T3, delta, 0.0]
            e1, e2 = (float(v) for v in bm.grow(e1, e2, Tx))
            return values, (t + Tx, e1, e2, delta)
        Ta = max(d.alpha, float(bm.min_dwell(e1, e2))) * 1.2 + 0.2
        q = min(max(dep + 0.05, 0.85 * R), 0.97 * R)
        eta = min(0.05 + 3 * math.sqrt(2 * pb.V_T), 0.5 * R)
        Tb = 0.1 if kind == "S" else 0.0
        values = ([Tb, q] if kind == "S" else []) + [max(0.0, Ta - 0.45), 0.35, eta, 1.0]
        Ta = Tb + 0.35 + max(0.0, Ta - 0.45)
        e1, e2 = (float(v) for v in bm.decay(e1, e2, Ta))
        return values, (t + Ta, e1, e2, eta)


FAMILIES = {"paper-blends": BlendFamily(quintic=False), "quintic": BlendFamily(quintic=True),
            "free": FreeFamily()}
"""The families by name (``NlpOptions.transitions``)."""
