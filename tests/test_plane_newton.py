"""The optimal family's warm fast path: Newton on the last active set, IPOPT behind it."""

import time

import numpy as np
import pytest

from planner.certificate import certify
from planner.nlp import NlpOptions, record_solves
from planner.nlp.ladder import Outcome, climb
from planner.nlp.plane import PlaneStart, program
from planner.nlp.plane_newton import FAST_FAILED, FAST_STATUS, PlaneKKT, warm_newton
from planner.nlp.unpack import phases_to_segments
from planner.problem import as_problem
from planner.reference import Reference

OPTIMAL = NlpOptions(transitions="optimal")


def _start(pb, name):
    if name == "paper-simulation":      # leaving the disk at 0.5 m/s (tests/test_optimal.py)
        return PlaneStart((0.976, 0.0), (0.5, 0.0)), 5.54, 37.6
    p = pb.point_at_depth(pb.exit_depth(), 0.0)[list(pb.geometry.position)]
    return PlaneStart(tuple(p)), pb.limits.speed, pb.limits.accel


CHANGED = {"paper-simulation": dict(dE2=1.0, dt=0.0, dv=0.7),
           "mocap-rectangle": dict(dE2=1.0, dt=0.1, dv=1.0)}
"""Per geometry, a next solve whose optimum has another active set than the last one (one
round of Newton on the last one's does not reach it): a lower speed limit, a later start."""


@pytest.fixture(scope="module", params=[
    "paper-simulation", pytest.param("mocap-rectangle", marks=pytest.mark.slow)])  # 1.5-2 s each
def cold(request):
    """A disk and a rounded rectangle: the program over "XS", solved cold from the exit
    state."""
    pb = as_problem(request.param)
    start, vmax, amax = _start(pb, request.param)
    E1, E2 = pb.exit_state()
    prog = program(pb, "XS", OPTIMAL)
    sol = prog.solve(0.0, E1, E2, start, vmax=vmax, amax=amax)
    assert sol.success
    return request.param, pb, prog, sol, (E1, E2, start, vmax, amax)


def _warm_problem(cold, dE2=1.05, dt=0.01, dv=1.0):
    """The next solve, a little later, with a larger bound (or a lower speed limit): its
    positional and keyword arguments."""
    *_, sol, (E1, E2, start, vmax, amax) = cold
    vmax = vmax * dv if vmax is not None else None
    return (dt, E1, E2 * dE2, start), dict(vmax=vmax, amax=amax, warm=sol.warm_start)


def _newton_start(prog, args, kw):
    """The parameters, the start and the crossing features of a warm solve, as
    :meth:`PlaneProgram.solve` makes them."""
    p = prog.parameters(*args, kw["vmax"], kw["amax"])
    x0 = prog.repair(prog.continuous(prog.shifted(kw["warm"], args[0]), p), p)
    return p, x0, prog.crossing_choice(x0, p)[0]


def test_the_fast_path_finds_ipopts_optimum_on_the_same_warm_problem(cold):
    _, _, prog, _, _ = cold
    args, kw = _warm_problem(cold)
    with record_solves() as rec:
        fast = prog.solve(*args, **kw)
        ipopt = prog.solve(*args, **kw, fast_path=False)
    assert [r.method for r in rec.records] == ["newton", "ipopt"]
    assert fast.status == FAST_STATUS and fast.iterations == 0
    assert ipopt.success and ipopt.status != FAST_STATUS and ipopt.iterations > 0
    # Newton lands on a KKT point of IPOPT's: IPOPT started there stays there. IPOPT's own
    # warm path may end at another local optimum (a brake's shape is nearly free: on the
    # rectangle it ends 8.6e-5 lower), never a better one here
    again = prog.solve(*args, vmax=kw["vmax"], amax=kw["amax"], guess=fast.warm_start.x,
                       fast_path=False)
    assert again.success and fast.share == pytest.approx(again.share, abs=1e-6)
    assert fast.share >= ipopt.share - 1e-6
    same = ipopt if fast.share == pytest.approx(ipopt.share, abs=1e-6) else again
    # the pieces' durations (a brake's knots are nearly free: they may differ by 2 cm/s^2)
    durations = lambda s: [p.duration for ph in s.phases for p in ph.pieces]  # noqa: E731
    assert np.allclose(durations(fast), durations(same), atol=1e-4)
    # its point satisfies every row of the program (IPOPT's tolerance)
    p, _, choice = _newton_start(prog, args, kw)
    g = prog.constraints(fast.warm_start.x, prog.with_features(p, choice))
    assert np.all(g <= prog.ubg + 1e-7) and np.all(g >= prog.lbg - 1e-7)


def test_an_active_set_that_changes_is_left_to_ipopt(cold):
    name, _, prog, _, _ = cold
    args, kw = _warm_problem(cold, **CHANGED[name])
    p, x0, choice = _newton_start(prog, args, kw)
    # on the last solve's active set alone (one round), Newton's point is not the optimum
    assert warm_newton(prog, x0, kw["warm"], p, choice, args[0], time.perf_counter(),
                       rounds=1) is None
    # the whole solve: the fast path does not take it, IPOPT does, as without the fast path
    sol = prog.solve(*args, **kw)
    alone = prog.solve(*args, **kw, fast_path=False)
    assert sol.success and sol.status != FAST_STATUS
    assert sol.iterations == alone.iterations and sol.share == alone.share
    assert np.array_equal(sol.warm_start.x, alone.warm_start.x)


def test_the_fast_path_alone_never_runs_ipopt(cold):
    """``fast_only``: the fast path's plan where it takes the point (the same as the warm
    solve's), a failed solve of no iterations where it does not; never a solve without a
    warm start."""
    name, _, prog, _, _ = cold
    args, kw = _warm_problem(cold)
    with record_solves() as rec:
        alone = prog.solve(*args, **kw, fast_only=True)
    assert [r.method for r in rec.records] == ["newton"]
    assert alone.status == FAST_STATUS and alone.share == prog.solve(*args, **kw).share
    args, kw = _warm_problem(cold, **CHANGED[name])
    with record_solves() as rec:
        refused = prog.solve(*args, **kw, fast_only=True)
    assert (refused.success, refused.status, refused.iterations) == (False, FAST_FAILED, 0)
    assert refused.warm_start is None and rec.records[0].solution is refused
    with pytest.raises(ValueError, match="fast_only needs a warm start"):
        prog.solve(*args, vmax=kw["vmax"], amax=kw["amax"], fast_only=True)


def test_the_ladders_fast_rung_then_ipopt_from_the_same_start(cold):
    """The ``"fast"`` rung, not taken: the ``"warm"`` rung after it is IPOPT's solve from
    the same warm start, without trying the fast path again (the same iterations and point
    as a warm solve with the fast path off)."""
    name, pb, prog, _, (E1, _, _, vmax, _) = cold
    args, kw = _warm_problem(cold, **CHANGED[name])
    t0, _, E2, start = args
    with record_solves() as rec:
        res = climb(prog, ["fast", "warm"], t0=t0, E1=E1, E2=E2, depth=start,
                    vmax=kw["vmax"], amax=kw["amax"], warm=kw["warm"],
                    segments_of=lambda sol: phases_to_segments(t0, 0.0, sol.phases),
                    certify=lambda segs, lim: certify(Reference(pb.geometry, list(segs)), pb,
                                                      E1, E2, limits=lim,
                                                      first_stable_relaxed=False))
    assert [str(a).split(":")[0] for a in res.attempts][:2] == ["fast", "warm"]
    assert str(res.attempts[0]) == "fast: Newton's point not taken"
    assert res.attempts[0].outcome is Outcome.SOLVER_FAILED
    assert rec.records[1].kwargs["fast_path"] is False
    alone = prog.solve(*args, **kw, fast_path=False)
    assert rec.records[1].iterations == alone.iterations
    assert np.array_equal(rec.records[1].solution.warm_start.x, alone.warm_start.x)


@pytest.mark.parametrize("claimed", [1.0, 3.0])
def test_the_certificate_judges_the_fast_paths_plan(cold, claimed):
    """The plan certified from the bound state it was solved for, and from three times its
    ``E2`` (the certificate fails: the ladder goes on to its next rung, IPOPT's)."""
    _, pb, prog, _, (E1, _, _, vmax, amax) = cold
    args, kw = _warm_problem(cold)
    t0, _, E2, start = args
    judged = []

    def judge(segs, lim):
        cert = certify(Reference(pb.geometry, list(segs)), pb, E1, claimed * E2, limits=lim,
                       first_stable_relaxed=False)
        judged.append(cert.passed)
        return cert

    res = climb(prog, ["warm", "last point"], t0=t0, E1=E1, E2=E2, depth=start, vmax=vmax,
                amax=amax, warm=kw["warm"],
                segments_of=lambda sol: phases_to_segments(t0, 0.0, sol.phases),
                certify=judge)
    first = res.attempts[0]
    assert first.name == "warm" and first.status == FAST_STATUS
    # the ladder took the certificate's word on the fast path's plan, as on IPOPT's
    assert judged[0] == (claimed == 1.0)
    assert (first.outcome is Outcome.CERTIFIED) == judged[0]
    if judged[0]:
        assert res.found and res.certificate.passed and res.solution.status == FAST_STATUS
    else:
        assert first.outcome is Outcome.NOT_CERTIFIED and not res.found
        assert res.attempts[1].name == "last point"
        assert res.attempts[1].status != FAST_STATUS      # IPOPT solved the next rung


def test_the_sparse_kkt_system_is_the_derivative_of_the_programs_rows(cold):
    """The Hessian (its upper triangle mirrored) and the active Jacobian rows against central
    differences of the gradient of the Lagrangian and of the rows, along a random direction."""
    _, _, prog, sol, _ = cold
    kkt = PlaneKKT(prog)
    ws = sol.warm_start
    x, lam = ws.x, ws.lam_g
    E1, E2, start, vmax, amax = cold[4]
    p0 = prog.parameters(0.0, E1, E2, start, vmax, amax)
    p = kkt.newton_parameters(prog.with_features(p0, prog.crossing_choice(x, p0)[0]))
    A = np.flatnonzero(np.abs(lam) > 1e-8)
    grad, g, JA, H = kkt.kkt_system(x, lam, p, A)
    assert np.allclose(g, prog.constraints(x, p), atol=1e-12)
    d = np.random.default_rng(0).standard_normal(x.size)
    h = 1e-6
    gp, gm = (kkt.kkt_system(x + s * h * d, lam, p, A) for s in (1.0, -1.0))
    assert np.allclose(H @ d, (gp[0] - gm[0]) / (2 * h), rtol=1e-4, atol=1e-5)
    assert np.allclose(JA @ d, (gp[1][A] - gm[1][A]) / (2 * h), rtol=1e-4, atol=1e-5)
    assert np.allclose(H.toarray(), H.toarray().T)


@pytest.mark.parametrize("seed", range(6))
def test_the_kkt_matrix_filled_by_its_layout_is_scipys_entry_for_entry(seed):
    """:class:`planner.nlp.newton._SparseLayout` fills the active-set KKT matrix by one sum
    per Newton iteration: the same compressed-column matrix as scipy's conversion of its
    triplets (indices, pointers and values, bit for bit), on random structures with held
    variables and a diagonal of ``H``, and again with new values on the same structure."""
    import scipy.sparse as sp

    from planner.nlp.newton import _SparseLayout

    rng = np.random.default_rng(seed)
    n, nA = int(rng.integers(5, 40)), int(rng.integers(1, 20))
    H = sp.random(n, n, density=0.2, random_state=seed)
    H = (H + H.T).tocoo()
    H.setdiag(rng.normal(size=n))
    H = H.tocoo()
    JA = sp.random(nA, n, density=0.2, random_state=seed + 100).tocoo()
    B = np.sort(rng.choice(n, size=int(rng.integers(0, 5)), replace=False))
    layout = _SparseLayout(H, JA, B)
    for _ in range(2):
        nB, N = B.size, n + nA + B.size
        iB, diag = n + nA + np.arange(nB), np.arange(N)
        scipys = sp.csc_matrix((
            np.concatenate([H.data, JA.data, JA.data, np.ones(2 * nB),
                            np.where(diag < n, 1e-10, -1e-10)]),
            (np.concatenate([H.row, n + JA.row, JA.col, iB, B, diag]),
             np.concatenate([H.col, JA.col, n + JA.row, B, iB, diag]))), shape=(N, N))
        ours = layout.matrix(H, JA)
        assert ours.has_canonical_format and scipys.has_canonical_format
        for a, b in ((ours.indptr, scipys.indptr), (ours.indices, scipys.indices),
                     (ours.data, scipys.data)):
            assert np.array_equal(a, b)
        H.data, JA.data = rng.normal(size=H.nnz), rng.normal(size=JA.nnz)


def test_newton_asks_no_hessian_on_the_iteration_that_ends_it():
    """A program that gives its KKT residual and Hessian apart (``PlaneKKT``) is asked the
    Hessian only where a Newton step is taken: on an equality-constrained QP, Newton's
    method ends in one step, two residuals and one Hessian (the same point as IPOPT's)."""
    import casadi as ca

    from planner.nlp.newton import SparseKKT, active_set_newton

    w, p = ca.SX.sym("w", 2), ca.SX.sym("p")
    nlp = {"x": w, "p": p, "f": ca.sumsqr(w), "g": w[0] + w[1] - p}
    kkt = SparseKKT(ca.nlpsol("s", "ipopt", nlp, {"ipopt.print_level": 0, "print_time": False}))
    asked = {"residual": 0, "hessian": 0}

    class Program:
        lbw, ubw = np.full(2, -np.inf), np.full(2, np.inf)
        lbg = ubg = np.zeros(1)

        def kkt_residual(self, x, lam, p, A):
            asked["residual"] += 1
            return kkt.residual(x, lam, p, A)

        def kkt_hessian(self, x, lam, p):
            asked["hessian"] += 1
            return kkt.hessian(x, lam, p)

        def constraints(self, x, p):
            return kkt.constraints(x, p)

        def newton_parameters(self, p):
            return np.asarray(p, float)

    x, lam_x, lam_g, g = active_set_newton(Program(), np.array([1.0, 2.0]), np.zeros(2),
                                           np.array([-2.0]), [3.0])
    assert np.allclose(x, [1.5, 1.5]) and np.allclose(lam_g, [-3.0]) and abs(g[0]) < 1e-9
    assert asked == {"residual": 2, "hessian": 1}
