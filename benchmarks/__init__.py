"""Benchmarks of dwellplan, apart from the tests: ``python -m benchmarks [--quick] [--json F]``.

They time, on ``paper-simulation``: the NLP design's online replanning (cold and warm solves of
its excursion program) and offline planning (1 to 50 cycles, build apart from solve, with the
fitted growth exponent); the closed loop's throughput (one run, 1000 runs batched, and in
several processes); a 1000-run Monte Carlo of both designs. Next to them, in the same process:
the same excursion program in numpy solved by SciPy's SLSQP (:mod:`benchmarks.slsqp`), the
closed loop integrated by SciPy's ``solve_ivp`` (:mod:`benchmarks.ivp`), and the paper's
closed-form design as the latency floor. The ``"optimal"`` family (transitions optimised in the
plane, any geometry) on every built-in scenario: its warm replanning at the closed loop's exits,
its cold solve, offline plan and whole switch, and one excursion of it written again in rockit
(:mod:`benchmarks.rockit_peer`), optimum and time side by side. Medians and spread over
repeats; the machine may be shared, so the report also gives the load average and the CPU time
of the batched runs.
"""

from dwellplan.threads import one_blas_thread

one_blas_thread()       # before numpy and CasADi load (python -m benchmarks...)
