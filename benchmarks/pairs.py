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


def measure(what: str) -> dict:
    """The figures of the checkout on ``sys.path`` (run in the child process)."""
    from benchmarks import suite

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
    ap.add_argument("--what", choices=("both", "replan", "batched"), default="both")
    ap.add_argument("--json", help="write the pairs here")
    ap.add_argument("--child", choices=("both", "replan", "batched"), help=argparse.SUPPRESS)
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
        print(f"pair {i + 1}: " + "; ".join(
            f"{k} {got[args.old][k]:.4g} -> {got[args.new][k]:.4g}" for k, _ in FIGURES
            if got[args.old].get(k) is not None), flush=True)
    if args.json:
        with open(args.json, "w") as fh:
            json.dump(rows, fh)
    print(table(rows, os.path.basename(args.old.rstrip("/")),
                os.path.basename(args.new.rstrip("/"))))
    return 0


if __name__ == "__main__":
    sys.exit(main())
