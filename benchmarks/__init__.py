"""Benchmarks of dwellplan, apart from the tests: ``python -m benchmarks [--quick] [--json F]``.

They time, on ``paper-simulation``: the NLP design's online replanning (cold and warm solves of
its excursion program) and offline planning (1 to 50 cycles, build apart from solve, with the
fitted growth exponent); the closed loop's throughput (one run, 1000 runs batched, and in
several processes); a 1000-run Monte Carlo of both designs. Next to them, in the same process:
the same excursion program in numpy solved by SciPy's SLSQP (:mod:`benchmarks.slsqp`), the
closed loop integrated by SciPy's ``solve_ivp`` (:mod:`benchmarks.ivp`), and the paper's
closed-form design as the latency floor. Medians and spread over repeats; the machine may be
shared, so the report also gives the load average and the CPU time of the batched runs.
"""
