"""Built programs, shared by every policy and plan of the same problem (building takes ~0.1-2 s).

A program holds no state between solves (warm starts belong to whoever solves), so sharing it
changes no result.
"""

from __future__ import annotations

from collections import OrderedDict

from .options import NlpOptions
from .program import ExcursionProgram

__all__ = ["program", "clear", "MAX_PROGRAMS"]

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


def clear() -> None:
    """Drop every built program (the benchmarks time the build)."""
    _CACHE.clear()
