"""The drift ``f(x, t)``: text parsed without ``eval``, or a CasADi callable; one CasADi function.

An expression drift is one string per state component, written in ``x1 .. xn`` and ``t`` with
numbers, ``pi``, ``+ - * / **``, unary minus and the calls of :data:`FUNCTIONS`. It is parsed
with Python's :mod:`ast` and walked on an allow-list of node types and names (nothing is
evaluated as Python); a bad token is one line naming the field and the token
(:class:`DriftError`). The expressions, or a Python function of CasADi operations, become one
CasADi function :attr:`Drift.function` ``(x, t) -> f``. From it come the Jacobian whose sampled
norms give the constants ``c`` and ``mu`` (:meth:`Drift.constants`, docs/DESIGN.md, section 3)
and the closed loop's batched step (:meth:`Drift.batch`: RK4 with the inputs held, compiled to
C through :mod:`planner.ccode` when a compiler is there, CasADi's own evaluation otherwise).
"""

from __future__ import annotations

import ast
import importlib
import math
from dataclasses import dataclass, field

import casadi as ca
import numpy as np

__all__ = ["DriftError", "Drift", "FUNCTIONS", "parse_expression", "function_name",
           "import_function", "SAFETY"]

FUNCTIONS = {"sin": (ca.sin, 1), "cos": (ca.cos, 1), "tan": (ca.tan, 1), "exp": (ca.exp, 1),
             "log": (ca.log, 1), "sqrt": (ca.sqrt, 1), "tanh": (ca.tanh, 1),
             "abs": (ca.fabs, 1), "min": (ca.fmin, 2), "max": (ca.fmax, 2)}
"""The calls an expression may make, with their number of arguments."""

MAX_LENGTH = 10000
"""Longest expression (characters)."""

SAFETY = 1.1
"""Factor on the largest sampled Jacobian norm for an estimated ``c``; an estimated ``mu`` is
the largest sampled logarithmic norm plus ``(SAFETY - 1) c``."""

_BINARY = {ast.Add: lambda a, b: a + b, ast.Sub: lambda a, b: a - b,
           ast.Mult: lambda a, b: a * b, ast.Div: lambda a, b: a / b,
           ast.Pow: lambda a, b: a ** b}
_UNARY = {ast.USub: lambda a: -a, ast.UAdd: lambda a: a}
_TOKENS = {ast.BitXor: "^", ast.FloorDiv: "//", ast.Mod: "%", ast.MatMult: "@",
           ast.BitAnd: "&", ast.BitOr: "|", ast.LShift: "<<", ast.RShift: ">>",
           ast.Not: "not", ast.Invert: "~"}


class DriftError(ValueError):
    """A drift that cannot be used; the message is one line naming the field and the token."""


def _names(dim: int, params) -> str:
    extra = "".join(f", {p}" for p in params)
    return f"x1 .. x{dim}, t, pi{extra}"


def parse_expression(text, dim: int, field_name: str, x, t, params=None):
    """The CasADi expression of ``text`` in the symbols ``x`` (``dim`` components) and ``t``.

    Parameters
    ----------
    text : str
        One component of the drift, e.g. ``"-0.4 * (x2 - 1)"``.
    dim : int
        State dimension: the names ``x1 .. x<dim>`` are allowed.
    field_name : str
        The field named in an error (``"system.f[0]"``).
    x, t : casadi.SX
        The symbols.
    params : dict, optional
        Further names and their numbers.

    Raises
    ------
    DriftError
        A syntax error, an unknown name, a call not on the list, a wrong number of arguments,
        a construct that is not arithmetic.

    Examples
    --------
    >>> x, t = ca.SX.sym("x", 2), ca.SX.sym("t")
    >>> e = parse_expression("max(x1, 2) * sin(pi * t / 2)", 2, "f", x, t)
    >>> float(ca.Function("e", [x, t], [e])([5.0, 0.0], 1.0))
    5.0
    >>> parse_expression("y1 + 1", 2, "system.f[0]", x, t)
    Traceback (most recent call last):
    ...
    planner.drift.DriftError: system.f[0] = "y1 + 1": unknown name 'y1' (allowed: x1 .. x2, t, pi)
    """
    params = dict(params or {})
    shown = '"' + " ".join(str(text).split())[:60] + '"'

    def fail(what: str):
        raise DriftError(f"{field_name} = {shown}: {what}")

    if not isinstance(text, str):
        raise DriftError(f"{field_name} = {text!r}: must be a string (an expression in "
                         f"{_names(dim, params)})")
    if not text.strip():
        fail(f"is empty: write an expression in {_names(dim, params)}")
    if len(text) > MAX_LENGTH:
        fail(f"is {len(text)} characters long: at most {MAX_LENGTH}")
    try:
        tree = ast.parse(text.strip(), mode="eval")
    except (RecursionError, MemoryError):
        fail("is nested too deeply")
    except SyntaxError as exc:
        col = (exc.offset or 1) - 1
        line = text.strip()
        token = line[col:col + 1] if 0 <= col < len(line) else "end of text"
        fail(f"syntax error at column {col + 1} (near {token!r}): {exc.msg}")
    src = text.strip()

    def seg(node) -> str:
        return ast.get_source_segment(src, node) or type(node).__name__

    def walk(node):
        if isinstance(node, ast.Expression):
            return walk(node.body)
        if isinstance(node, ast.Constant):
            if isinstance(node.value, bool) or not isinstance(node.value, (int, float)):
                fail(f"{seg(node)!r} is not allowed (numbers only)")
            try:
                v = float(node.value)
            except OverflowError:
                v = math.inf
            if not math.isfinite(v):
                fail(f"{seg(node)[:20]!r} is not a finite number")
            return v
        if isinstance(node, ast.Name):
            name = node.id
            if name == "pi":
                return math.pi
            if name == "t":
                return t
            if name in params:
                return float(params[name])
            if name.startswith("x") and name[1:].isdigit() and name[1] != "0":
                i = int(name[1:])
                if 1 <= i <= dim:
                    return x[i - 1]
            fail(f"unknown name {name!r} (allowed: {_names(dim, params)})")
        if isinstance(node, ast.BinOp):
            op = _BINARY.get(type(node.op))
            if op is None:
                fail(f"operator {_TOKENS.get(type(node.op), type(node.op).__name__)!r} is not "
                     f"allowed (allowed: + - * / **)")
            return op(walk(node.left), walk(node.right))
        if isinstance(node, ast.UnaryOp):
            op = _UNARY.get(type(node.op))
            if op is None:
                fail(f"operator {_TOKENS.get(type(node.op), type(node.op).__name__)!r} is not "
                     f"allowed (allowed: + - * / ** and unary minus)")
            return op(walk(node.operand))
        if isinstance(node, ast.Call):
            name = node.func.id if isinstance(node.func, ast.Name) else seg(node.func)
            if name not in FUNCTIONS:
                fail(f"call {name!r} is not allowed (allowed: {' '.join(FUNCTIONS)})")
            if node.keywords:
                fail(f"{name}: keyword arguments are not allowed")
            fn, nargs = FUNCTIONS[name]
            if len(node.args) != nargs:
                fail(f"{name} takes {nargs} argument{'s' if nargs > 1 else ''} "
                     f"(given {len(node.args)})")
            return fn(*(walk(a) for a in node.args))
        fail(f"{seg(node)!r} is not allowed (an expression of numbers, {_names(dim, params)}, "
             f"+ - * / ** and {' '.join(FUNCTIONS)})")

    try:
        out = walk(tree)
    except RecursionError:
        fail("is nested too deeply")
    return ca.SX(out) if not isinstance(out, ca.SX) else out


def function_name(fn) -> str | None:
    """``"module:qualname"`` of a function that a fresh process can import, else ``None``
    (a lambda, a closure, a function of ``__main__``).

    Examples
    --------
    >>> function_name(math.hypot), function_name(lambda x, t: x)
    ('math:hypot', None)
    """
    module = getattr(fn, "__module__", None)
    qual = getattr(fn, "__qualname__", None)
    if not module or not qual or module == "__main__" or "<" in qual:
        return None
    try:
        return f"{module}:{qual}" if import_function(f"{module}:{qual}") is fn else None
    except DriftError:
        return None


def import_function(name: str):
    """The function ``"module:qualname"`` names (:class:`DriftError` if it cannot be had)."""
    module, _, qual = str(name).partition(":")
    if not module or not qual:
        raise DriftError(f"system.function = {name!r}: must be 'module:function' (an "
                         f"importable module and a function in it)")
    try:
        obj = importlib.import_module(module)
        for part in qual.split("."):
            obj = getattr(obj, part)
    except (ImportError, AttributeError) as exc:
        raise DriftError(f"system.function = {name!r}: cannot be imported: "
                         f"{' '.join(str(exc).split())}") from None
    if not callable(obj):
        raise DriftError(f"system.function = {name!r}: is not callable")
    return obj


@dataclass(frozen=True, eq=False)
class Drift:
    """The drift as one CasADi function, its Jacobian, and the closed loop's batched step.

    Build it with :meth:`from_expressions`, :meth:`from_callable` or :meth:`linear`.

    Attributes
    ----------
    dim : int
    function : casadi.Function
        ``f(x, t)``, ``x`` a column of ``dim``, ``t`` a scalar.
    jacobian : casadi.Function
        ``df/dx (x, t)``, ``dim x dim``.

    Examples
    --------
    >>> d = Drift.from_expressions(("-0.5 * x2", "0.5 * x1"), 2)
    >>> d(np.array([[1.0], [2.0]]), 0.0).ravel().tolist()
    [-1.0, 0.5]
    >>> c, mu, _ = d.constants(np.array([[1.0, 2.0], [0.0, 1.0]]), np.array([0.0, 1.0]))
    >>> round(c, 12), round(mu, 12)
    (0.5, 0.0)
    """

    dim: int
    function: ca.Function = field(repr=False)
    jacobian: ca.Function = field(repr=False)
    _batches: dict = field(default_factory=dict, repr=False)

    @classmethod
    def from_sx(cls, x, t, f) -> "Drift":
        dim = x.shape[0]
        fun = ca.Function("drift", [x, t], [f], ["x", "t"], ["f"])
        jac = ca.Function("drift_jac", [x, t], [ca.jacobian(f, x)], ["x", "t"], ["J"])
        return cls(dim, fun, jac)

    @classmethod
    def from_expressions(cls, texts, dim: int, params=None, field_name: str = "system.f"
                         ) -> "Drift":
        """The drift of one expression per component (:func:`parse_expression`)."""
        if not isinstance(texts, (list, tuple)):
            raise DriftError(f"{field_name} = {texts!r}: must be a list of {dim} strings, one "
                             f"expression per state component")
        if len(texts) != dim:
            raise DriftError(f"{field_name}: has {len(texts)} expressions; system.dim = {dim} "
                             f"needs {dim}, one per state component")
        x, t = ca.SX.sym("x", dim), ca.SX.sym("t")
        f = ca.vertcat(*(parse_expression(s, dim, f"{field_name}[{i}]", x, t, params)
                         for i, s in enumerate(texts)))
        return cls.from_sx(x, t, f)

    @classmethod
    def from_callable(cls, fn, dim: int, field_name: str = "system.drift") -> "Drift":
        """The drift of ``fn(x, t)`` written with CasADi operations (``x`` an SX column)."""
        x, t = ca.SX.sym("x", dim), ca.SX.sym("t")
        what = getattr(fn, "__qualname__", type(fn).__name__)
        try:
            out = fn(x, t)
            if isinstance(out, (list, tuple)):
                out = ca.vertcat(*out)
            f = ca.SX(out)
        except Exception as exc:  # any failure of the user's function on CasADi symbols
            raise DriftError(f"{field_name}: the function {what} failed on CasADi symbols "
                             f"(write it with casadi operations, ca.sin, ...): "
                             f"{type(exc).__name__}: {' '.join(str(exc).split())[:120]}") from None
        if f.numel() != dim:
            raise DriftError(f"{field_name}: the function {what} returned {f.numel()} "
                             f"components; system.dim = {dim} needs {dim}")
        free = [s for s in ca.symvar(f) if not (ca.depends_on(s, x) or ca.depends_on(s, t))]
        if free:
            raise DriftError(f"{field_name}: the function {what} uses symbols other than x "
                             f"and t")
        return cls.from_sx(x, t, ca.reshape(f, dim, 1))

    @classmethod
    def linear(cls, A) -> "Drift":
        """``f(x) = A x``."""
        A = np.asarray(A, float)
        x, t = ca.SX.sym("x", A.shape[0]), ca.SX.sym("t")
        return cls.from_sx(x, t, ca.mtimes(ca.DM(A), x))

    def __call__(self, x, t) -> np.ndarray:
        """``f`` at states ``x`` (``dim x R`` columns) and one time ``t``."""
        x = np.asarray(x, float).reshape(self.dim, -1)
        return np.asarray(self.function.map(x.shape[1])(x, t))

    # -- the constants -----------------------------------------------------------------------
    def jacobians(self, points: np.ndarray, times: np.ndarray) -> np.ndarray:
        """The Jacobians at ``points`` (``dim x N``) and ``times`` (``N``), shape (N, n, n)."""
        N = points.shape[1]
        J = np.asarray(self.jacobian.map(N)(points, np.asarray(times, float).reshape(1, N)))
        return J.reshape(self.dim, N, self.dim).transpose(1, 0, 2)

    def constants(self, points: np.ndarray, times: np.ndarray):
        """The largest sampled ``||J||_2`` and ``lambda_max((J + J^T)/2)`` (the logarithmic
        norm) over the samples, and the sample index of each: ``(c, mu, (ic, imu))``."""
        J = self.jacobians(points, times)
        if not np.all(np.isfinite(J)):
            k = int(np.argmax(~np.isfinite(J).all(axis=(1, 2))))
            raise DriftError(f"system.f: the drift's Jacobian is not finite at x = "
                             f"{_point(points[:, k])}, t = {times[k]:.4g} (it must be "
                             f"Lipschitz over the states the mission reaches)")
        norms = np.linalg.norm(J, 2, axis=(1, 2))
        logs = np.linalg.eigvalsh(0.5 * (J + J.transpose(0, 2, 1)))[:, -1]
        ic, imu = int(np.argmax(norms)), int(np.argmax(logs))
        return float(norms[ic]), float(logs[imu]), (ic, imu)

    # -- the closed loop's step ----------------------------------------------------------------
    def batch(self, runs: int) -> "BatchDrift":
        """The drift and the RK4 step over ``runs`` columns at once (built once per count)."""
        if runs not in self._batches:
            self._batches[runs] = BatchDrift(self, runs)
        return self._batches[runs]


def _point(p) -> str:
    return "(" + ", ".join(f"{v:.4g}" for v in p) + ")"


def _step_function(drift: Drift) -> ca.Function:
    """One RK4 step of ``x' = f(x, t) + u`` for the estimate and the true state, with ``u``
    held: ``xhat`` with ``u_h = w - f(xhat, t)`` (the control cancels the drift at the step's
    start), ``x = xhat + e2`` with ``u_h + u_d``; returns the new ``xhat`` and ``e2``."""
    n = drift.dim
    xh, e2, w, ud = (ca.SX.sym(s, n) for s in ("xh", "e2", "w", "ud"))
    t, h = ca.SX.sym("t"), ca.SX.sym("h")
    f = drift.function
    uh = w - f(xh, t)

    def rk4(y, u):
        k1 = f(y, t) + u
        k2 = f(y + 0.5 * h * k1, t + 0.5 * h) + u
        k3 = f(y + 0.5 * h * k2, t + 0.5 * h) + u
        k4 = f(y + h * k3, t + h) + u
        return y + (h / 6.0) * (k1 + 2.0 * k2 + 2.0 * k3 + k4)

    xh1 = rk4(xh, uh)
    x1 = rk4(xh + e2, uh + ud)
    return ca.Function("drift_step", [xh, e2, w, ud, t, h], [xh1, x1 - xh1])


class BatchDrift:
    """The drift and its step on ``runs`` columns, each column computed alone (the same
    numbers for any number of runs).

    Arrays are ``(n, runs)``; times are scalars. Compiled to C (:mod:`planner.ccode`) when a
    compiler is there, else evaluated by CasADi (the same operations, slower).
    """

    def __init__(self, drift: Drift, runs: int):
        self.n, self.R = drift.dim, runs
        f = drift.function
        step = _step_function(drift)
        X, T = ca.MX.sym("x", drift.dim, runs), ca.MX.sym("t")
        fm = ca.Function(f"drift_f{runs}", [X, T], [f.map(runs)(X, ca.repmat(T, 1, runs))])
        args = [ca.MX.sym(s, drift.dim, runs) for s in ("xh", "e2", "w", "ud")]
        T, H = ca.MX.sym("t"), ca.MX.sym("h")
        out = step.map(runs)(*args, ca.repmat(T, 1, runs), ca.repmat(H, 1, runs))
        sm = ca.Function(f"drift_step{runs}", [*args, T, H], list(out))
        self.compiled = False
        try:
            from .ccode import CompilerError, build
            lib = build([fm, sm], f"drift_{runs}")
            self._f, self._step = lib[fm.name()], lib[sm.name()]
            self.compiled = True
        except (ImportError, CompilerError, OSError):
            self._f, self._step = fm, sm

    def _col(self, a) -> np.ndarray:
        """``(n, R)`` C-order to CasADi's column-major flat order."""
        return np.ascontiguousarray(np.asarray(a, float).T).ravel()

    def _back(self, flat, out) -> np.ndarray:
        out[...] = np.asarray(flat, float).reshape(self.R, self.n).T
        return out

    def f(self, x, t: float, out) -> np.ndarray:
        """``f(x, t)`` for the columns of ``x`` into ``out``."""
        if self.compiled:
            return self._back(self._f(self._col(x), t)[0], out)
        out[...] = np.asarray(self._f(x, t))
        return out

    def step(self, xh, e2, w, ud, t: float, h: float) -> None:
        """Advance ``xhat`` and ``e2`` in place by one RK4 step of length ``h`` from ``t``:
        ``xhat' = f(xhat, s) - f(xhat(t), t) + w`` and ``x' = f(x, s) - f(xhat(t), t) + w +
        ud`` (``w`` and ``ud`` held; ``w - f(xhat(t), t)`` is the applied input plus the
        observer's correction, ``ud`` the disturbance less that correction)."""
        if self.compiled:
            a, b = self._step(self._col(xh), self._col(e2), self._col(w), self._col(ud), t, h)
            self._back(a, xh)
            self._back(b, e2)
            return
        a, b = (np.asarray(v) for v in self._step(xh, e2, w, ud, t, h))
        xh[...] = a
        e2[...] = b
