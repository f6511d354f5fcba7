"""Built programs, shared by every policy and plan of the same problem (building takes ~0.1-2 s).

A program holds no state between solves (warm starts belong to whoever solves), so sharing it
changes no result.
"""

from __future__ import annotations

from collections import OrderedDict

from .options import NlpOptions
from .program import ExcursionProgram

__all__ = ["program", "nominal_start", "short_solution", "clear", "MAX_PROGRAMS"]

MAX_PROGRAMS = 32
"""Programs kept; the least recently used is dropped beyond this."""

_CACHE: OrderedDict = OrderedDict()


def program(problem, pattern: str, options: NlpOptions) -> ExcursionProgram:
    """The program of ``(problem, pattern, options)``, built on first use."""
    key = (problem, pattern, options.key())
    if key in _CACHE:
        _CACHE.move_to_end(key)
        return _CACHE[key]
    prog = ExcursionProgram(problem, pattern, options)
    _CACHE[key] = prog
    while len(_CACHE) > MAX_PROGRAMS:
        _CACHE.popitem(last=False)
    return prog


_NOMINAL: dict = {}


def nominal_start(prog: ExcursionProgram, *, vmax=None, amax=None, first: bool = False):
    """A warm start that depends on nothing but the program and the limits: its optimum from
    its :meth:`~ExcursionProgram.nominal_state` at ``t = 0`` within the limits ``vmax``,
    ``amax`` (default: the scenario's), solved once. A run's first solve of a program starts
    from it (shifted to its time), as its next ones start from the run's own last solve;
    ``first``: the nominal start of a mission's first stable phase, from the scenario's
    initial errors. ``None`` when that solve failed.

    Examples
    --------
    >>> from planner.nlp import NlpOptions
    >>> from planner.problem import as_problem
    >>> prog = program(as_problem("paper-simulation"), "XS", NlpOptions())
    >>> nominal_start(prog, vmax=5.54, amax=37.6).t0
    0.0
    """
    first = first and prog.pattern[0] != "X"     # a mission starts with a stable phase
    key = (prog.problem, prog.pattern, prog.options.key(), vmax, amax, first)
    if key not in _NOMINAL:
        start = None
        state = prog.nominal_state(program(prog.problem, "XS", prog.options), first=first,
                                   vmax=vmax, amax=amax)
        if state is not None:
            E1, E2, depth, speed = state
            sol = prog.solve(0.0, E1, E2, depth, radial_speed=speed, vmax=vmax, amax=amax)
            start = sol.warm_start
        _NOMINAL[key] = start
    return _NOMINAL[key]


_SHORT: dict = {}


def short_solution(prog: ExcursionProgram, t0, E1, E2, depth, vmax=None, amax=None):
    """The warm start of ``prog``'s optimum from ``(t0, E1, E2, depth)`` within the limits,
    solved once (the offline planner tiles it into longer programs); ``None`` when that solve
    failed."""
    key = (prog.problem, prog.pattern, prog.options.key(), t0, E1, E2, depth, vmax, amax)
    if key not in _SHORT:
        _SHORT[key] = prog.solve(t0, E1, E2, depth, vmax=vmax, amax=amax).warm_start
    return _SHORT[key]


def clear() -> None:
    """Drop every built program and its nominal and short starts (the benchmarks time the
    build)."""
    _CACHE.clear()
    _NOMINAL.clear()
    _SHORT.clear()
