"""A record of the programs' solves: each solve's program, inputs, statistics and result.

:func:`record_solves` opens a recorder; while it is open, every solve of an
:class:`~planner.nlp.ExcursionProgram` or a :class:`~planner.nlp.plane.PlaneProgram` in this
process, in any thread, is handed to it as a :class:`SolveRecord`. The programs' ``solve``
methods carry the hook (:func:`recorded`); with no recorder open it costs a call and a test
of an empty tuple per solve (no clock is read, nothing is kept). Tests and benchmarks read the
product's own solves through it (the knife-edge test, the replanning benchmarks) instead of
patching the programs' methods.
"""

from __future__ import annotations

import functools
import threading
import time
from contextlib import contextmanager
from dataclasses import dataclass
from types import MappingProxyType
from typing import Any, Callable, Iterator, Mapping

__all__ = ["SolveRecord", "SolveRecorder", "record_solves", "recorded"]


@dataclass(frozen=True)
class SolveRecord:
    """One solve of a program, as it was made.

    Attributes
    ----------
    program : ExcursionProgram or PlaneProgram
        The program solved (programs are built once and shared; they hold no state between
        solves, so solving it again with the same inputs is the same solve).
    args : tuple
        The positional arguments of ``program.solve``: ``(t0, E1, E2, depth)``.
    kwargs : Mapping
        Its keyword arguments (read-only): ``vmax``, ``amax``, ``warm``, ``guess``, ... as the
        caller passed them.
    solution : ProgramSolution
        What the solve returned (the same object the caller got).
    cpu_ms : float
        CPU time of the solving thread over the whole call, ms (``time.thread_time``).
    wall_ms : float
        Wall time of the whole call, ms (``solution.solve_ms`` is the program's own timing of
        the solver alone).
    thread : str
        The name of the thread that solved.
    """

    program: Any
    args: tuple
    kwargs: Mapping[str, Any]
    solution: Any
    cpu_ms: float
    wall_ms: float
    thread: str

    @property
    def status(self) -> str:
        """IPOPT's return status (``"Active_Set_Newton"`` for the fast path)."""
        return self.solution.status

    @property
    def method(self) -> str:
        """What solved it: ``"newton"`` (the warm fast path, :mod:`planner.nlp.newton`) or
        ``"ipopt"`` (IPOPT, also after a fast path that did not converge or whose point was
        not taken)."""
        return "newton" if self.solution.status == "Active_Set_Newton" else "ipopt"

    @property
    def success(self) -> bool:
        return self.solution.success

    @property
    def iterations(self) -> int:
        """IPOPT's iterations (0 for the fast path)."""
        return self.solution.iterations

    @property
    def share(self) -> float:
        return self.solution.share

    @property
    def start(self) -> str:
        """Where the solve started: ``"warm"`` (a last solution and its multipliers),
        ``"guess"`` (a point, no multipliers) or ``"cold"`` (the program's initial guess)."""
        if self.kwargs.get("warm") is not None:
            return "warm"
        return "guess" if self.kwargs.get("guess") is not None else "cold"

    def solve_again(self, **changes):
        """Solve the same program again from the same inputs, ``changes`` replacing keyword
        arguments (``guess=..., warm=None``); returns its ``ProgramSolution``."""
        return self.program.solve(*self.args, **{**self.kwargs, **changes})


class SolveRecorder:
    """The solves seen while a :func:`record_solves` block is open.

    ``records`` is a snapshot (a tuple, in the order the solves ended); ``len(recorder)`` and
    iteration read it too. Appending is locked, so solves in several threads are all kept.
    """

    def __init__(self, on_solve: Callable[[SolveRecord], None] | None = None):
        self._records: list[SolveRecord] = []
        self._lock = threading.Lock()
        self._on_solve = on_solve
        self.open = True

    @property
    def records(self) -> tuple[SolveRecord, ...]:
        with self._lock:
            return tuple(self._records)

    def __len__(self) -> int:
        return len(self._records)

    def __iter__(self) -> Iterator[SolveRecord]:
        return iter(self.records)

    def __repr__(self) -> str:
        return f"SolveRecorder({len(self)} solves, {'open' if self.open else 'closed'})"

    def _add(self, record: SolveRecord) -> bool:
        """Keep ``record`` if still open; whether it was kept."""
        with self._lock:
            if self.open:
                self._records.append(record)
            return self.open

    def _close(self) -> None:
        with self._lock:
            self.open = False


_ACTIVE: tuple[SolveRecorder, ...] = ()
"""The open recorders, outermost first (replaced whole under :data:`_LOCK`, read unlocked)."""
_LOCK = threading.Lock()


@contextmanager
def record_solves(on_solve: Callable[[SolveRecord], None] | None = None
                  ) -> Iterator[SolveRecorder]:
    """Record every program solve made while the block is open.

    Parameters
    ----------
    on_solve : callable, optional
        ``on_solve(record)``, called in the solving thread as each solve ends, once every
        open recorder holds it. An exception it raises leaves ``solve`` (the caller sees it
        in place of the solution): a way to stop a flow after enough solves.

    Yields
    ------
    SolveRecorder
        Its ``records`` hold a :class:`SolveRecord` per solve, in the order they ended.

    Notes
    -----
    A solve is recorded by every recorder open both when it starts and when it ends: nested
    blocks each see their own span, and the outer one sees the inner one's solves too. A solve
    that raises is not recorded (the exception goes on). The block closes however it is left;
    an exception inside it goes on, the solves before it stay recorded. Solves are seen in this
    process only: closed-loop runs in worker processes (``workers=``, a dask cluster) are not.

    Examples
    --------
    >>> from planner.nlp import ExcursionProgram, NlpOptions, record_solves
    >>> prog = ExcursionProgram("paper-simulation", "XS", NlpOptions())
    >>> with record_solves() as rec:
    ...     sol = prog.solve(0.0, 0.0, 0.01, 0.02, vmax=5.54, amax=37.6)
    ...     again = prog.solve(0.0, 0.0, 0.01, 0.02, vmax=5.54, amax=37.6,
    ...                        warm=sol.warm_start)
    >>> [(r.program.pattern, r.start, r.status) for r in rec.records]
    [('XS', 'cold', 'Solve_Succeeded'), ('XS', 'warm', 'Active_Set_Newton')]
    >>> first = rec.records[0]
    >>> first.solution is sol, first.iterations == sol.iterations, first.args
    (True, True, (0.0, 0.0, 0.01, 0.02))
    >>> first.solve_again().share == sol.share, len(rec)      # the recorder is closed now
    (True, 2)
    """
    global _ACTIVE
    recorder = SolveRecorder(on_solve)
    with _LOCK:
        _ACTIVE = _ACTIVE + (recorder,)
    try:
        yield recorder
    finally:
        recorder._close()
        with _LOCK:
            _ACTIVE = tuple(r for r in _ACTIVE if r is not recorder)


def recorded(solve):
    """The hook on a program's ``solve(self, *args, **kwargs)``: with a recorder open
    (:func:`record_solves`), the call is timed and handed to each open recorder as a
    :class:`SolveRecord`; with none, ``solve`` runs as it is."""

    @functools.wraps(solve)
    def hooked(self, *args, **kwargs):
        active = _ACTIVE
        if not active:
            return solve(self, *args, **kwargs)
        cpu, wall = time.thread_time(), time.perf_counter()
        solution = solve(self, *args, **kwargs)
        cpu, wall = time.thread_time() - cpu, time.perf_counter() - wall
        record = SolveRecord(self, tuple(args), MappingProxyType(dict(kwargs)), solution,
                             cpu * 1e3, wall * 1e3, threading.current_thread().name)
        kept = [r for r in active if r._add(record)]
        for recorder in kept:            # every recorder has it before any callback runs
            if recorder._on_solve is not None:
                recorder._on_solve(record)
        return solution

    return hooked
