"""BufferedFunction: the same numbers as the CasADi call, per thread, after pickling."""

import pickle
import threading

import casadi as ca
import numpy as np
import pytest

from planner.nlp import ExcursionProgram, NlpOptions
from planner.nlp.evaluate import BufferedFunction


def _fun():
    x, p = ca.SX.sym("x", 3), ca.SX.sym("p", 2)
    y = ca.vertcat(ca.sin(x[0]) * p[0], ca.exp(x[1] * x[2]) + p[1], 0.0, ca.sumsqr(x) / p[0])
    return ca.Function("f", [x, p], [y, ca.jacobian(y, x)])


def test_same_numbers_as_the_casadi_call():
    f = _fun()
    bf = BufferedFunction(f)
    rng = np.random.default_rng(0)
    for _ in range(20):
        x, p = rng.normal(size=3), rng.uniform(0.5, 2.0, size=2)
        got = bf(x, p)
        want = [np.array(o).ravel(order="F") for o in f(x, p)]
        assert len(got) == 2
        for g, w in zip(got, want):
            assert g.tobytes() == w.tobytes()   # bit for bit
    # the returned arrays are copies: a later call leaves them alone
    a = bf(np.ones(3), np.ones(2))[0]
    keep = a.copy()
    bf(np.zeros(3), np.ones(2))
    assert np.array_equal(a, keep)


def test_sparse_input_refused():
    x = ca.SX.sym("x", ca.Sparsity.diag(2))
    with pytest.raises(ValueError, match="dense inputs"):
        BufferedFunction(ca.Function("g", [x], [ca.densify(x)]))


def test_threads_and_pickling_keep_their_own_buffers():
    bf = pickle.loads(pickle.dumps(BufferedFunction(_fun())))
    out = {}

    def work(k):
        x = np.full(3, 0.1 * k)
        out[k] = [bf(x, np.array([1.0 + k, 2.0]))[0] for _ in range(200)]

    ts = [threading.Thread(target=work, args=(k,)) for k in range(4)]
    [t.start() for t in ts]
    [t.join() for t in ts]
    f = _fun()
    for k, vals in out.items():
        want = np.array(f(np.full(3, 0.1 * k), np.array([1.0 + k, 2.0]))[0]).ravel()
        assert all(v.tobytes() == want.tobytes() for v in vals)


def test_fast_path_kkt_equals_the_plain_casadi_system():
    """The program's KKT system (common subexpressions, buffers) gives the numbers of the
    plain CasADi function of the same expressions, bit for bit."""
    prog = ExcursionProgram("paper-simulation", "XS", NlpOptions())
    sol = prog.solve(3.0, 1e-3, 0.01, 0.04, vmax=5.54, amax=37.6)
    prog.prepare_fast_path()
    W, G, p, f = prog._symbols
    lam = ca.SX.sym("lam", G.shape[0])
    lag = f + ca.dot(lam, G)
    plain = ca.Function("kkt", [W, lam, p], [ca.vertcat(
        ca.gradient(lag, W), G, ca.vec(ca.densify(ca.jacobian(G, W)).T),
        ca.vec(ca.densify(ca.hessian(lag, W)[0])))])
    assert prog._kkt.n_instructions() < plain.n_instructions()
    pv = prog.parameters(3.0, 1e-3, 0.011, 0.045, 5.54, 37.6)
    x, lg = sol.warm_start.x, sol.warm_start.lam_g
    want = np.array(plain(x, lg, pv)).ravel()
    m = prog.lbg.size
    grad, gv, JA, H = prog.kkt_system(x, lg, prog.newton_parameters(pv), np.arange(m))
    got = np.concatenate([grad, gv, JA.ravel(), H.ravel()])
    assert got.tobytes() == want.tobytes()
