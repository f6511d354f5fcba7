"""Options of the NLP design: bound method, sampling, margins, the program family, solver."""

from __future__ import annotations

import warnings
from dataclasses import dataclass, field
from numbers import Real

__all__ = ["NlpOptions", "TRANSITIONS", "DEPRECATED_TRANSITIONS", "ON_FAILURE"]

ON_FAILURE = ("error", "warn", "fallback")
"""What the NLP does where it finds no certified plan (``NlpOptions.on_failure``)."""

TRANSITIONS = ("paper-blends", "quintic", "free", "optimal")
"""The program families (``NlpOptions.transitions``); ``"paper-blends"`` is the default."""

DEPRECATED_TRANSITIONS = {"smootherstep": "paper-blends"}
"""Old spellings of the families, accepted with a :class:`DeprecationWarning` (``"smootherstep"``
was also the name of the paper's design, ``--design smootherstep``)."""


@dataclass(frozen=True)
class NlpOptions:
    """Options of the NLP design.

    Attributes
    ----------
    method : {"tight", "paper", "single-integrator"}
        Bound method of the constraints.
    samples : int
        Samples per blend for the limits and the inside condition.
    backoff : float
        Relative back-off of the sampled limits (the certificate checks the exact ones).
    min_partition : float
        Smallest ``T1``, ``T3`` (s).
    margin : float
        Depth margin (m) kept by the inside and cushion constraints, so that the
        certificate's grid agrees with the program's samples.
    v_margin : float
        Relative margin kept below ``V_T`` and ``V_M``. A sampled closed loop measures the
        errors at the first step after a scheduled switch, up to one step late; inside ``F``
        they have decayed a little by then, so a plan from that measurement is optimistic by
        up to ``exp(2 (k2 - c) dt) - 1`` in ``V`` (0.5 % at ``dt = 1 ms`` on
        ``paper-simulation``). The default covers steps up to 2 ms.
    solver_options : dict
        Passed to ``casadi.nlpsol`` (for example ``{"ipopt.tol": 1e-10}``).
    on_failure : {"error", "warn", "fallback"}
        When no certified plan comes out of the retry ladder (the paper's design as a
        fallback included): ``"error"`` raises :class:`~planner.policy.PlanningError`;
        ``"fallback"`` (what the ``optimize`` command runs): online, the safety net of
        :mod:`planner.nlp.fallback` flies, in this order, the rest of the last certified
        plan, the paper design's phase, or a hold inside ``F``, whichever passes the
        certificate first, says so in a :class:`~planner.nlp.fallback.FallbackWarning`,
        counts it (``Policy.fallbacks``, the figure ``fallbacks``) and plans with the NLP
        again at the next switch; offline (:func:`planner.plan`) the paper design's plan is
        returned, its own certificate stated (a :class:`~planner.policy.PlanningWarning`);
        ``"warn"`` warns (:class:`~planner.policy.PlanningWarning`) and goes on with the
        last certified plan: online, the rest of the horizon certified at the previous
        switch (its bounds still hold the measured errors); offline
        (:func:`planner.plan`), the paper's design when it passes the certificate. Where
        there is nothing certified to go on with (a run's first switch, an uncertified
        fallback), ``"warn"`` raises as ``"error"`` does; :func:`dwellplan.report.compare`
        then leaves the NLP out of the comparison with a warning.
    transitions : {"paper-blends", "quintic", "free", "optimal"}
        ``"paper-blends"``: the paper's smootherstep blends, at rest relative to their
        anchors at every switch (like for like; the old spelling ``"smootherstep"`` is
        deprecated: it is also the name of the paper's design). ``"quintic"``: the same
        blends with free end slopes (:func:`planner.reference.blend_shape`), so the
        reference keeps its radial speed
        through the switches: it accelerates while the stable phase waits for ``V_T`` and
        crosses the boundary moving. ``"free"``: the return in two blends through a free via
        point, entering ``F`` at speed; the stable phase brakes, holds and launches (see the
        module's notes). Its program is larger and more nonlinear: tens of milliseconds a
        solve, IPOPT with a monotone barrier. ``"optimal"``: the exit, the return and the
        motion inside ``F`` optimised directly as trajectories in the plane
        (:mod:`planner.nlp.plane`), in any geometry: the program also chooses when to leave,
        where to meet and leave the path, and which region to return to.
    fast_path : bool
        Warm solves first try Newton's method on the last solve's active set (a few
        hundred microseconds for the blend families; milliseconds for the ``"optimal"``
        family's sparse program, :mod:`planner.nlp.plane_newton`); the result is taken only
        when it satisfies every constraint with multipliers of the right signs, that is when
        it is the optimum IPOPT would return. Otherwise IPOPT runs.
    codegen : bool
        Evaluate the fast path's KKT system by C code generated from the program's own
        expressions (:mod:`planner.ccode`: built by the system C compiler when the program is
        built, kept in a cache on disk; a few seconds the first time, then none). The same
        Newton iterations on the same numbers to rounding, several times faster. Raises
        :class:`~planner.ccode.CompilerError` at the build when no C compiler is found.
    aggregate : bool
        Gather the samples of each blend into one smooth constraint (Kreisselmeier-Steinhauser,
        conservative by at most ``ln(n)/rho``); otherwise one constraint per sample.
    remeasure : float or None
        Online, with free transitions: while the planned stable phase holds the reference at
        rest inside ``F``, measure the errors again every ``remeasure`` seconds and plan the
        rest of the phase anew (a checkpoint, see :class:`planner.policy.Policy`). The bound
        assumes the worst disturbance; the measured errors usually fall faster, so the
        stable phase ends sooner. ``None``: no checkpoints.
    entry_speed : bool
        With quintic transitions, let the reference also enter ``F`` moving (it then brakes
        in the stable phase). Off by default: in closed loop the stable phase after an
        excursion is short, and braking there costs more than the return saves.

    Examples
    --------
    >>> NlpOptions().transitions, NlpOptions(transitions="free", remeasure=0.1).remeasure
    ('paper-blends', 0.1)
    >>> NlpOptions(method="exact")
    Traceback (most recent call last):
    ...
    ValueError: method = 'exact': allowed: 'tight', 'paper', 'single-integrator'
    """

    method: str = "tight"
    samples: int = 9
    backoff: float = 5e-3
    min_partition: float = 0.05
    margin: float = 2e-3
    v_margin: float = 1e-2
    solver_options: dict = field(default_factory=dict)
    on_failure: str = "error"
    transitions: str = "paper-blends"
    remeasure: float | None = None
    entry_speed: bool = False
    aggregate: bool = True
    fast_path: bool = True
    codegen: bool = False

    def __post_init__(self):
        if self.transitions in DEPRECATED_TRANSITIONS:
            new = DEPRECATED_TRANSITIONS[self.transitions]
            warnings.warn(f"transitions = {self.transitions!r} is deprecated: use {new!r} (the "
                          f"same family; 'smootherstep' names the paper's design)",
                          DeprecationWarning, stacklevel=3)
            object.__setattr__(self, "transitions", new)
        for name, allowed in (("method", ("tight", "paper", "single-integrator")),
                              ("on_failure", ON_FAILURE),
                              ("transitions", TRANSITIONS)):
            if getattr(self, name) not in allowed:
                raise ValueError(f"{name} = {getattr(self, name)!r}: allowed: "
                                 + ", ".join(repr(a) for a in allowed))
        if (isinstance(self.v_margin, bool) or not isinstance(self.v_margin, Real)
                or not 0.0 <= self.v_margin < 0.5):
            raise ValueError(f"v_margin = {self.v_margin!r}: allowed: 0 <= v_margin < 0.5")
        for name in ("fast_path", "codegen", "aggregate", "entry_speed"):
            if not isinstance(getattr(self, name), bool):
                raise ValueError(f"{name} = {getattr(self, name)!r}: allowed: True, False")
        if self.remeasure is not None:
            if (isinstance(self.remeasure, bool) or not isinstance(self.remeasure, Real)
                    or not 0.01 <= self.remeasure <= 10):
                raise ValueError(f"remeasure = {self.remeasure!r}: allowed: a time from 0.01 "
                                 f"to 10 s, or None (no checkpoints)")
            if self.transitions not in ("free", "optimal"):
                raise ValueError("remeasure needs transitions = 'free' or 'optimal' (the "
                                 "stable phase must hold the reference at rest to be cut at a "
                                 "checkpoint)")

    def key(self) -> tuple:
        """What the built program depends on (the cache key; not ``remeasure`` nor
        ``on_failure``, which only the policies read)."""
        return (self.method, self.samples, self.backoff, self.min_partition, self.margin,
                self.v_margin,
                self.transitions, self.entry_speed, self.aggregate, self.fast_path,
                self.codegen, tuple(sorted(self.solver_options.items())))


