"""The solve recorder (:func:`planner.nlp.record_solves`): it sees every solve of the programs
while it is open, and nothing otherwise; nested blocks, exceptions and threads."""

import dataclasses
import threading

import pytest

from planner.nlp import NlpOptions, SolveRecord, plan_offline, record_solves
from planner.nlp import recorder as recorder_module
from planner.nlp.recorder import recorded


class _Program:
    """A program of the recorder's contract, solved in microseconds: ``solve(x, ...)``
    returns ``x`` (or raises, with ``fail=True``)."""

    pattern = "XS"

    def __init__(self):
        self.calls = 0

    @recorded
    def solve(self, x, *, fail=False, warm=None, guess=None):
        self.calls += 1
        if fail:
            raise RuntimeError("the solver broke")
        return x


def test_a_recorder_sees_every_solve_of_a_small_plan():
    """The offline plan's ladder: one record per rung it climbed, in order, each the solve the
    plan itself reports (status and time), the last one the plan's solution."""
    with record_solves() as rec:
        plan = plan_offline("paper-simulation", cycles=1, vmax=5.5, amax=38.0)
    assert len(rec) == len(plan.attempts) >= 1
    assert [r.status for r in rec] == [a.status for a in plan.attempts]
    assert [r.solution.solve_ms for r in rec] == [a.solve_ms for a in plan.attempts]
    last = rec.records[-1]
    assert last.solution is plan.solution and last.start == "cold"
    assert last.program.pattern == "SXS" and last.args[0] == pytest.approx(plan.hold)
    assert last.kwargs["vmax"] == 5.5 and last.kwargs["amax"] == 38.0
    assert last.iterations == plan.solution.iterations > 0
    assert 0 < last.cpu_ms and plan.solution.solve_ms <= last.wall_ms
    assert last.solve_again().share == pytest.approx(plan.solution.share, abs=1e-12)


def test_both_programs_carry_the_hook():
    from planner.nlp import ExcursionProgram
    from planner.nlp.plane import PlaneProgram

    for cls in (ExcursionProgram, PlaneProgram):
        assert cls.solve.__wrapped__.__qualname__ == f"{cls.__name__}.solve"


@pytest.mark.slow   # 7 s: the optimal family's program is built
def test_the_optimal_familys_program_is_recorded_too():
    from planner.nlp.plane import PlaneStart, program

    prog = program("paper-simulation", "XS", NlpOptions(transitions="optimal"))
    start = PlaneStart((0.976, 0.0), (0.5, 0.0))
    with record_solves() as rec:
        sol = prog.solve(0.0, 0.0, 0.0139, start, vmax=5.54, amax=37.6)
        warm = prog.solve(0.0, 0.0, 0.0139, start, vmax=5.54, amax=37.6,
                          warm=sol.warm_start)
    assert [(r.program, r.solution, r.start) for r in rec] == [
        (prog, sol, "cold"), (prog, warm, "warm")]
    assert rec.records[0].args == (0.0, 0.0, 0.0139, start)


def test_nothing_is_recorded_when_no_recorder_is_open(monkeypatch):
    """No recorder: the solve runs as it is (not even a clock read), and a closed recorder
    takes nothing more."""
    prog = _Program()
    with record_solves() as rec:
        prog.solve(1)
    monkeypatch.setattr(recorder_module, "time", None)    # a clock read: an AttributeError
    assert prog.solve(2) == 2 and prog.calls == 2
    assert [r.solution for r in rec] == [1] and not rec.open


def test_nested_recorders_each_see_their_own_span():
    prog = _Program()
    with record_solves() as outer:
        prog.solve(1)
        with record_solves() as inner:
            prog.solve(2, warm="w")
        prog.solve(3, guess="g")
    assert [r.solution for r in outer] == [1, 2, 3]
    assert [r.solution for r in inner] == [2]
    assert inner.records[0] is outer.records[1]            # one record, handed to both
    assert [r.start for r in outer] == ["cold", "warm", "guess"]


def test_an_exception_in_the_block_closes_it_and_keeps_what_was_recorded():
    prog = _Program()
    with pytest.raises(KeyError):
        with record_solves() as rec:
            prog.solve(1)
            raise KeyError("the flow broke")
    prog.solve(2)
    assert [r.solution for r in rec] == [1] and not rec.open


def test_a_solve_that_raises_is_not_recorded_and_its_exception_goes_on():
    prog = _Program()
    with record_solves() as rec:
        with pytest.raises(RuntimeError, match="the solver broke"):
            prog.solve(1, fail=True)
        prog.solve(2)
    assert [r.solution for r in rec] == [2]


def test_on_solve_can_stop_the_flow_once_every_recorder_holds_the_solve():
    """The callback runs as each solve ends; what it raises leaves ``solve`` in place of the
    solution, after the outer recorder too has the record."""
    class Enough(Exception):
        pass

    def stop(record):
        if len(inner) >= 2:
            raise Enough

    prog = _Program()
    with record_solves() as outer:
        with record_solves(on_solve=stop) as inner:
            with pytest.raises(Enough):
                for x in range(10):
                    prog.solve(x)
    assert prog.calls == 2
    assert [r.solution for r in inner] == [r.solution for r in outer] == [0, 1]


def test_solves_in_several_threads_are_all_recorded():
    prog = _Program()
    threads = [threading.Thread(target=lambda: [prog.solve(i) for i in range(200)],
                                name=f"loop-{k}") for k in range(4)]
    with record_solves() as rec:
        for t in threads:
            t.start()
        for t in threads:
            t.join()
    assert len(rec) == 800
    assert {r.thread for r in rec} == {f"loop-{k}" for k in range(4)}
    assert sorted(r.solution for r in rec) == sorted(list(range(200)) * 4)


def test_a_record_is_read_only():
    prog = _Program()
    with record_solves() as rec:
        prog.solve(1, guess="g")
    record = rec.records[0]
    assert isinstance(record, SolveRecord) and record.kwargs == {"guess": "g"}
    with pytest.raises(dataclasses.FrozenInstanceError):
        record.solution = 2
    with pytest.raises(TypeError):
        record.kwargs["guess"] = "h"
    assert record.solve_again(guess=None) == 1 and record.kwargs == {"guess": "g"}
