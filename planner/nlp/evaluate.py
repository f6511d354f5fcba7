"""CasADi functions evaluated into numpy buffers: the fast path's calls without DM conversions."""

from __future__ import annotations

import threading

import casadi as ca
import numpy as np

__all__ = ["BufferedFunction"]


class BufferedFunction:
    """A CasADi function of dense inputs and outputs, called on numpy arrays.

    The call copies the arguments into buffers the function reads and returns copies of the
    buffers it writes (:meth:`casadi.Function.buffer`): no ``DM`` is built or converted, the
    arithmetic is the function's own (the same numbers as ``fun(*args)``, bit for bit). Each
    thread has its own buffers; a pickled copy rebuilds them.

    Parameters
    ----------
    fun : casadi.Function
        Of vectors; every input dense (an output's structural zeros are written as zeros).
    sparse_out : bool
        Return each output's nonzeros instead (in CasADi's order: column by column), the
        outputs' sparsity kept (a sparse Jacobian or Hessian).

    Examples
    --------
    >>> import casadi as ca
    >>> x = ca.SX.sym("x", 2)
    >>> f = BufferedFunction(ca.Function("f", [x], [ca.vertcat(x * 2, ca.sumsqr(x))]))
    >>> f([1.0, 2.0])[0].tolist()
    [2.0, 4.0, 5.0]
    >>> f([1.0, 2.0])[0].tolist() == np.array(f.fun([1.0, 2.0])).ravel().tolist()
    True
    """

    def __init__(self, fun: ca.Function, sparse_out: bool = False):
        for k in range(fun.n_in()):
            if not fun.sparsity_in(k).is_dense():
                raise ValueError(f"input {k} of {fun.name()}: dense inputs only")
        if not sparse_out and not all(fun.sparsity_out(k).is_dense()
                                      for k in range(fun.n_out())):
            # structural zeros written as zeros (an SX function: the same expressions)
            ins = fun.sx_in()
            fun = ca.Function(fun.name(), ins, [ca.densify(o) for o in fun.call(ins)])
        self.fun = fun
        self._local = threading.local()

    def _buffers(self):
        loc = self._local
        if not hasattr(loc, "call"):
            f = self.fun
            loc.args = [np.zeros(f.nnz_in(k)) for k in range(f.n_in())]
            loc.res = [np.zeros(f.nnz_out(k)) for k in range(f.n_out())]
            buf, loc.call = f.buffer()
            for k, a in enumerate(loc.args):
                buf.set_arg(k, memoryview(a))
            for k, r in enumerate(loc.res):
                buf.set_res(k, memoryview(r))
            loc.buf = buf      # the buffer object holds the memory the trigger uses
        return loc

    def __call__(self, *args) -> list:
        """The outputs at ``args`` (array-likes of each input's size), as new 1-D arrays."""
        loc = self._buffers()
        for dst, a in zip(loc.args, args):
            dst[:] = np.ravel(a) if np.ndim(a) else a
        loc.call()
        return [r.copy() for r in loc.res]

    def __getstate__(self):
        return {"fun": self.fun}

    def __setstate__(self, state):
        self.fun = state["fun"]
        self._local = threading.local()
