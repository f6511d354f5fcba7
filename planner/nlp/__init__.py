"""The NLP design: a CasADi program that chooses stable durations, partition durations and depths.

The reference is the paper's family (smootherstep blends between the path and points inside
``F``), so the comparison with the paper's design is like for like; other families shape the
transitions more freely (:mod:`planner.nlp.families`). The program maximises the share of time
on ``x_d`` subject to the conditions of docs/DESIGN.md, section 4. One job per module:

- :mod:`~planner.nlp.options`: :class:`NlpOptions`;
- :mod:`~planner.nlp.families`: the program families;
- :mod:`~planner.nlp.program`: one program, its variables, constraints and solve;
- :mod:`~planner.nlp.newton`: the warm solve's active-set Newton fast path;
- :mod:`~planner.nlp.unpack`: the solution as typed phases and segments;
- :mod:`~planner.nlp.ladder`: the retry ladder, for the online policy and the offline planner;
- :mod:`~planner.nlp.diagnose`: the binding condition of an infeasible scenario;
- :mod:`~planner.nlp.cache`: built programs, shared;
- :mod:`~planner.nlp.recorder`: a record of the programs' solves (:func:`record_solves`);
- :mod:`~planner.nlp.online` and :mod:`~planner.nlp.offline`: the two modes.
"""

from .diagnose import Diagnosis, diagnose
from .ladder import Attempt, Outcome
from . import offline as _offline
from .offline import OfflinePlan
from .online import NlpPolicy
from .options import TRANSITIONS, NlpOptions
from ..problem import as_problem
from ..scenario import ScenarioError
from .program import ExcursionProgram, ProgramSolution, WarmStart, limit_samples
from .plane_plans import plan_offline_plane
from .recorder import SolveRecord, SolveRecorder, record_solves
from .unpack import Piece, PlannedExcursion, PlannedStable, phases_to_segments


def plan_offline(problem, *, cycles=None, options=None, vmax=None, amax=None,
                 start="initial") -> OfflinePlan:
    """The offline NLP plan of the family ``options.transitions``: the blend families'
    (:func:`planner.nlp.offline.plan_offline`) or the ``"optimal"`` one's
    (:func:`planner.nlp.plane_plans.plan_offline_plane`); the same arguments and result.
    Without ``options``, the geometry's family
    (:attr:`~planner.problem.Problem.default_transitions`).

    Examples
    --------
    >>> plan_offline("paper-simulation", cycles=2, vmax=5.5, amax=38.0).certificate.passed
    True
    """
    if options is None:         # the geometry's family: optimal off the disk and circle
        options = NlpOptions(transitions=as_problem(problem).default_transitions)
    family = options.transitions
    refusal = as_problem(problem).family_error(family)
    if refusal is not None:
        raise ScenarioError(refusal)
    if family == "optimal":
        return plan_offline_plane(problem, cycles=cycles, options=options, vmax=vmax,
                                  amax=amax, start=start)
    return _offline.plan_offline(problem, cycles=cycles, options=options, vmax=vmax,
                                 amax=amax, start=start)

__all__ = ["NlpOptions", "TRANSITIONS", "ExcursionProgram", "ProgramSolution", "WarmStart",
           "limit_samples", "NlpPolicy", "plan_offline", "OfflinePlan", "Attempt", "Outcome",
           "Diagnosis", "diagnose", "Piece", "PlannedStable", "PlannedExcursion",
           "phases_to_segments", "record_solves", "SolveRecord", "SolveRecorder"]
