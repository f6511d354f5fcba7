"""CasADi functions as C: generated, built by the system C compiler at first use, cached on disk.

:func:`build` writes the C source of a set of CasADi functions (``casadi.CodeGenerator``),
compiles it into a shared library with the system compiler (``$CC``, else ``cc`` or ``gcc``)
unless the cache already holds the library of that very source, and loads it. Each
:class:`CFunction` is then called on numpy buffers through ``ctypes``: no conversion to CasADi's
matrices, a few microseconds a call. The generated functions keep CasADi's calling convention
(``int f(const double** arg, double** res, long long* iw, double* w, int mem)``, work sizes
from ``f_work``), so the same source builds for an embedded target (docs/usage.md, "The
replanner in C").

The cache is ``$DWELLPLAN_CACHE``, else ``~/.cache/dwellplan``; a library is named after the
hash of its source, the compiler and its flags, so a changed program never loads a stale one.
"""

from __future__ import annotations

import ctypes
import hashlib
import os
import shutil
import subprocess
import tempfile
from pathlib import Path

import casadi as ca
import numpy as np

__all__ = ["CFunction", "CompilerError", "build", "export", "compiler", "cache_dir",
           "write_source", "FLAGS"]

FLAGS = ("-O1", "-fPIC", "-shared")
"""Compiler flags of the cached libraries (``-O1``: most of ``-O2``'s speed on this generated
code in a fraction of its compile time; no ``-ffast-math``, so the C evaluates the same
operations in the same order as CasADi's virtual machine)."""


class CompilerError(RuntimeError):
    """No C compiler, or it failed on the generated source."""


def compiler() -> str | None:
    """The system C compiler: ``$CC``, else ``cc``, else ``gcc`` (a path), or ``None``."""
    for name in (os.environ.get("CC"), "cc", "gcc"):
        if name:
            path = shutil.which(name)
            if path:
                return path
    return None


def cache_dir() -> Path:
    """Where the built libraries are kept: ``$DWELLPLAN_CACHE``, else ``~/.cache/dwellplan``."""
    env = os.environ.get("DWELLPLAN_CACHE")
    return Path(env) if env else Path.home() / ".cache" / "dwellplan"


def write_source(functions, directory, name: str) -> Path:
    """Write the C source (and header) of ``functions`` as ``directory/name.c``.

    Examples
    --------
    >>> import tempfile
    >>> x = ca.SX.sym("x")
    >>> src = write_source([ca.Function("twice", [x], [2 * x])], tempfile.mkdtemp(), "demo")
    >>> src.name, "int twice(" in src.read_text()
    ('demo.c', True)
    """
    directory = Path(directory)
    directory.mkdir(parents=True, exist_ok=True)
    cg = ca.CodeGenerator(f"{name}.c", {"with_header": True})
    for f in functions:
        cg.add(f)
    cg.generate(str(directory) + os.sep)
    return directory / f"{name}.c"


class CFunction:
    """One generated function of a loaded library, called on numpy arrays.

    Its inputs are dense columns (their sizes ``n_in``), its outputs dense (sizes ``n_out``);
    the output buffers are reused from call to call (copy what must outlive the next call).
    """

    def __init__(self, lib, fun: ca.Function):
        self.name = fun.name()
        for i in range(fun.n_in()):
            if not fun.sparsity_in(i).is_dense():
                raise ValueError(f"{self.name}: input {i} is not dense")
        for i in range(fun.n_out()):
            if not fun.sparsity_out(i).is_dense():
                raise ValueError(f"{self.name}: output {i} is not dense")
        self.n_in = tuple(fun.nnz_in(i) for i in range(fun.n_in()))
        self.n_out = tuple(fun.nnz_out(i) for i in range(fun.n_out()))
        self._f = getattr(lib, self.name)
        work = getattr(lib, f"{self.name}_work")
        ll = ctypes.c_longlong
        sizes = [ll() for _ in range(4)]
        work(*(ctypes.byref(s) for s in sizes))
        n_arg, n_res, n_iw, n_w = (s.value for s in sizes)
        dp = ctypes.POINTER(ctypes.c_double)
        self._arg = (dp * max(n_arg, len(self.n_in)))()
        self._res = (dp * max(n_res, len(self.n_out)))()
        self._iw = (ll * max(1, n_iw))()
        self._w = (ctypes.c_double * max(1, n_w))()
        # the buffers stay where the pointers point: a call copies the inputs in, nothing else
        self._in = [np.zeros(k) for k in self.n_in]
        self._out = [np.zeros(k) for k in self.n_out]
        for i, a in enumerate(self._in):
            self._arg[i] = a.ctypes.data_as(dp)
        for i, o in enumerate(self._out):
            self._res[i] = o.ctypes.data_as(dp)
        self._f.restype = ctypes.c_int
        self._f.argtypes = [ctypes.POINTER(dp), ctypes.POINTER(dp), ctypes.POINTER(ll),
                            ctypes.POINTER(ctypes.c_double), ctypes.c_int]
        self._call = (self._f, self._arg, self._res, self._iw, self._w)

    def __call__(self, *args) -> list:
        for buf, a in zip(self._in, args):
            buf[:] = a         # raises when the size differs
        f, arg, res, iw, w = self._call
        if f(arg, res, iw, w, 0) != 0:
            raise RuntimeError(f"{self.name}: the generated code failed")
        return self._out


def export(functions, directory, name: str) -> list:
    """Write the C source and header of ``functions`` and build their shared library into
    ``directory`` (``name.c``, ``name.h``, ``name.so``); returns the paths. For a target of
    your own, compile ``name.c`` with its compiler (the header declares the functions).

    Raises
    ------
    CompilerError
        No C compiler on this machine, or the build failed (nothing is written then).
    """
    cc = compiler()
    if cc is None:
        raise CompilerError("no C compiler found ($CC, cc, gcc)")
    directory = Path(directory)
    with tempfile.TemporaryDirectory(prefix="dwellplan-cg-") as tmp:
        src = write_source(functions, tmp, name)
        lib = Path(tmp) / f"{name}.so"
        run = subprocess.run([cc, *FLAGS, str(src), "-o", str(lib), "-lm"],
                             capture_output=True, text=True)
        if run.returncode != 0:
            raise CompilerError(f"{cc} failed on the generated {src.name}: "
                                f"{run.stderr.strip()[:500]}")
        directory.mkdir(parents=True, exist_ok=True)
        out = []
        for f in (src, src.with_suffix(".h"), lib):
            shutil.copyfile(f, directory / f.name)
            out.append(directory / f.name)
    return out


def build(functions, name: str, *, directory=None) -> dict:
    """The functions compiled into one library (built on first use, then from the cache).

    Parameters
    ----------
    functions : list of casadi.Function
        SX functions with dense inputs and outputs, distinct names.
    name : str
        The library's name stem (its file adds the source's hash).
    directory : path, optional
        Where the library is kept (default: :func:`cache_dir`).

    Returns
    -------
    dict
        ``name -> CFunction``.

    Raises
    ------
    CompilerError
        No C compiler on this machine, or the build failed.

    Examples
    --------
    >>> x = ca.SX.sym("x", 2)
    >>> f = build([ca.Function("dot_self", [x], [ca.dot(x, x)])], "doctest")["dot_self"]
    >>> float(f(np.array([3.0, 4.0]))[0][0])
    25.0
    """
    cc = compiler()
    if cc is None:
        raise CompilerError("no C compiler found ($CC, cc, gcc): the generated code cannot "
                            "be built")
    target = Path(directory) if directory is not None else cache_dir()
    target.mkdir(parents=True, exist_ok=True)
    with tempfile.TemporaryDirectory(prefix="dwellplan-cg-") as tmp:
        src = write_source(functions, tmp, name)
        text = src.read_bytes()
        key = hashlib.sha256(text + "\0".join((cc, *FLAGS, ca.__version__)).encode())
        lib_path = target / f"{name}-{key.hexdigest()[:20]}.so"
        if not lib_path.exists():
            part = Path(tmp) / lib_path.name
            run = subprocess.run([cc, *FLAGS, str(src), "-o", str(part), "-lm"],
                                 capture_output=True, text=True)
            if run.returncode != 0:
                raise CompilerError(f"{cc} failed on the generated {src.name}: "
                                    f"{run.stderr.strip()[:500]}")
            # atomic: another process building the same library meanwhile is harmless
            staged = lib_path.with_name(f"{lib_path.name}.{os.getpid()}.part")
            shutil.copyfile(part, staged)
            os.replace(staged, lib_path)
    lib = ctypes.CDLL(str(lib_path))
    return {f.name(): CFunction(lib, f) for f in functions}
