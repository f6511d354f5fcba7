"""Two checkouts side by side: issue 25's measurement in interleaved pairs, ratios per pair.

``python -m benchmarks.pairs OLD NEW --pairs 4 --what both`` runs, in one venv, each
checkout's own ``benchmarks.suite.replan_nlp(solves=100, cold=5)`` and
``throughput_batched(runs=200, duration=30.0, repeats=3)`` in a fresh process with
``PYTHONPATH`` at that checkout, the two in alternating order, and prints each pair and a
markdown table (values per pair, ratio NEW / OLD per pair, their median). The warm solves are
also timed in CPU time (the suite's ``timed`` on :func:`time.process_time`): on a shared
machine the wall times are erratic, the CPU times less so. Make the checkouts with
``git worktree add --detach DIR COMMIT``.
"""

from __future__ import annotations

import argparse
import json
import os
import statistics
import subprocess
import sys
import time

FIGURES = [("warm_cpu_ms", "warm replanning, median CPU per solve (ms)"),
           ("warm_ms", "warm replanning, median wall per solve (ms, the suite's figure)"),
           ("cold_ms", "cold replanning, median wall (ms)"),
           ("steps_per_cpu_s", "batched closed loop (steps per CPU s)"),
           ("steps_per_s", "batched closed loop (steps per wall s, the suite's figure)")]


PARTS = [("sim.closed_loop", "Batch", "_switch"), ("sim.closed_loop", "Batch", "_ref_all"),
         ("sim.closed_loop", "Batch", "_inside"), ("sim.closed_loop", "Batch", "_draw"),
         ("sim.montecarlo", "_FigureSink", "step"), ("sim.montecarlo", None, "_figures")]
"""The closed loop's parts timed by ``--what parts`` (CPU time of each, summed)."""


def parts() -> dict:
    """CPU time (s) of :data:`PARTS` and of the whole 200-run, 30 s batch of the paper's design
    (``throughput_batched``'s Monte Carlo, once), each method wrapped."""
    import importlib

    from benchmarks import suite
    from planner.plan import online_policy

    acc = {}

    def wrap(owner, name):
        fn = getattr(owner, name)

        def timed_part(*a, **kw):
            c = time.process_time()
            try:
                return fn(*a, **kw)
            finally:
                acc[name] = acc.get(name, 0.0) + time.process_time() - c
        setattr(owner, name, timed_part)

    for module, cls, name in PARTS:
        mod = importlib.import_module(module)
        wrap(getattr(mod, cls) if cls else mod, name)
    mc = importlib.import_module("sim.montecarlo")
    sc, factory = suite._scenario(), online_policy("smootherstep")
    mc.montecarlo(sc, factory, range(5), duration=1.0, progress=False)
    acc.clear()
    c = time.process_time()
    mc.montecarlo(sc, factory, range(200), duration=30.0, progress=False)
    return {"batch_cpu_s": time.process_time() - c, **{f"{k}_cpu_s": v for k, v in acc.items()}}


def measure(what: str) -> dict:
    """The figures of the checkout on ``sys.path`` (run in the child process)."""
    from benchmarks import suite

    if what == "parts":
        return parts()

    def timed_cpu(fn, *args, **kw):
        c = time.process_time()
        out = fn(*args, **kw)
        return out, time.process_time() - c

    suite.timed = timed_cpu     # warm_wall becomes the solves' CPU time
    out = {}
    if what in ("both", "replan"):
        r = suite.replan_nlp(solves=100, cold=5)
        out.update(warm_ms=r["warm"]["median"], warm_cpu_ms=r["warm_wall"]["median"],
                   cold_ms=r["cold"]["median"], statuses=r["warm_statuses"])
    if what in ("both", "batched"):
        b = suite.throughput_batched(runs=200, duration=30.0, repeats=3)
        out.update(steps_per_s=b["steps_per_s"], steps_per_cpu_s=b.get("steps_per_cpu_s"))
    return out


def _child(checkout: str, what: str) -> dict:
    env = dict(os.environ, PYTHONPATH=os.path.abspath(checkout))
    # this file runs as a script (the checkout may not have it); ``benchmarks`` is the checkout's
    p = subprocess.run([sys.executable, os.path.abspath(__file__), "--child", what], env=env,
                       capture_output=True, text=True, cwd=os.path.abspath(checkout))
    if p.returncode:
        raise SystemExit(f"{checkout}: {p.stderr.strip().splitlines()[-1:]}")
    return json.loads(p.stdout.strip().splitlines()[-1])


def table(rows, a: str, b: str) -> str:
    """Markdown: each figure's values per pair for both checkouts and the ratios ``b / a``."""
    lines = [f"| figure | {a} | {b} | ratio per pair | median ratio |", "|---|---|---|---|---|"]
    for key, label in FIGURES:
        va = [r[0].get(key) for r in rows]
        vb = [r[1].get(key) for r in rows]
        if not va or None in va or None in vb:
            continue
        rat = [y / x for x, y in zip(va, vb)]
        f = (lambda v: f"{v:.3g}") if "steps" in key else (lambda v: f"{v:.2f}")
        lines.append(f"| {label} | {', '.join(map(f, va))} | {', '.join(map(f, vb))} | "
                     f"{', '.join(f'{x:.2f}' for x in rat)} | {statistics.median(rat):.2f} |")
    return "\n".join(lines)


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(prog="python -m benchmarks.pairs", description=__doc__)
    ap.add_argument("old", nargs="?", help="checkout of the reference commit")
    ap.add_argument("new", nargs="?", help="checkout of the commit compared with it")
    ap.add_argument("--pairs", type=int, default=4)
    ap.add_argument("--what", choices=("both", "replan", "batched", "parts"), default="both")
    ap.add_argument("--json", help="write the pairs here")
    ap.add_argument("--child", choices=("both", "replan", "batched", "parts"),
                    help=argparse.SUPPRESS)
    args = ap.parse_args(argv)
    if args.child:
        print(json.dumps(measure(args.child)))
        return 0
    if not (args.old and args.new):
        ap.error("OLD and NEW checkouts are needed")
    rows = []
    for i in range(args.pairs):
        order = (args.old, args.new) if i % 2 == 0 else (args.new, args.old)
        got = {c: _child(c, args.what) for c in order}
        rows.append((got[args.old], got[args.new]))
        keys = [k for k, _ in FIGURES] if args.what != "parts" else list(got[args.old])
        print(f"pair {i + 1}: " + "; ".join(
            f"{k} {got[args.old][k]:.4g} -> {got[args.new].get(k, float('nan')):.4g}"
            for k in keys if isinstance(got[args.old].get(k), float)), flush=True)
    if args.json:
        with open(args.json, "w") as fh:
            json.dump(rows, fh)
    print(table(rows, os.path.basename(args.old.rstrip("/")),
                os.path.basename(args.new.rstrip("/"))))
    return 0


if __name__ == "__main__":
    sys.exit(main())
