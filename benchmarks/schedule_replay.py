"""The test tiers' schedule, replayed: ``python -m benchmarks.schedule_replay LOG... [--dist
load|worksteal] [--quick] [--scale S]``.

Each collected item becomes a sleep of its measured duration (the ``--durations=0`` lines of
the pytest logs given; setup, call and teardown summed; a later log overrides an earlier one)
times ``S``, run through pytest-xdist's own scheduler on two workers. It prints each worker's
work in unscaled seconds and when it ended: a scheduler that leaves one worker idle at the end
shows as two unequal totals (tests/README.md, "Scheduling"). Items no log measured count
``--assume PREFIX=SECONDS`` where their node id starts with ``PREFIX``, else ``--default``
seconds.
"""

from __future__ import annotations

import argparse
import collections
import json
import os
import re
import subprocess
import sys
import tempfile
import time
from pathlib import Path

_LINE = re.compile(r"^([\d.]+)s (setup|call|teardown)\s+(\S+)")


def durations_from_log(text: str) -> dict:
    """Seconds per node id in the ``--durations`` lines of one pytest log.

    Examples
    --------
    >>> durations_from_log("1.50s call     t.py::a\\n0.25s setup    t.py::a\\n2.00s call  t.py::b")
    {'t.py::a': 1.75, 't.py::b': 2.0}
    """
    out: dict = collections.defaultdict(float)
    for line in text.splitlines():
        m = _LINE.match(line)
        if m:
            out[m.group(3)] += float(m.group(1))
    return dict(out)


def pytest_runtest_protocol(item, nextitem):
    """In a replay (``REPLAY_DURATIONS`` set), sleep instead of running the item."""
    path = os.environ.get("REPLAY_DURATIONS")
    if not path:
        return None
    table = _table(path)
    nodeid = item.nodeid.split("@")[0]
    seconds = table["durations"].get(nodeid)
    if seconds is None:
        seconds = next((s for prefix, s in table["assume"] if nodeid.startswith(prefix)),
                       table["default"])
    time.sleep(seconds * table["scale"])
    with open(os.environ["REPLAY_LOG"], "a") as log:
        log.write(f"{os.environ.get('PYTEST_XDIST_WORKER', 'main')}\t{time.time():.4f}\t"
                  f"{seconds}\t{item.nodeid}\n")
    return True


_TABLES: dict = {}


def _table(path: str) -> dict:
    if path not in _TABLES:
        _TABLES[path] = json.loads(Path(path).read_text())
    return _TABLES[path]


def replay(durations: dict, *, dist: str = "worksteal", quick: bool = False,
           scale: float = 0.02, default: float = 0.03, assume=(),
           root: Path | None = None) -> dict:
    """Run the collection of ``root`` (default: this repository) as sleeps on two workers;
    ``assume``: ``(prefix, seconds)`` pairs for the items no duration was measured for.

    Returns
    -------
    dict
        Per worker: ``{"work": s, "end": s}``, both unscaled.
    """
    here = Path(__file__).resolve().parents[1]
    root = Path(root or here)
    with tempfile.TemporaryDirectory() as tmp:
        table, log = Path(tmp) / "durations.json", Path(tmp) / "replay.log"
        table.write_text(json.dumps({"durations": durations, "scale": scale,
                                     "default": default, "assume": list(assume)}))
        env = dict(os.environ, REPLAY_DURATIONS=str(table), REPLAY_LOG=str(log),
                   PYTHONPATH=os.pathsep.join([str(here), os.environ.get("PYTHONPATH", "")]))
        args = [sys.executable, "-m", "pytest", "-q", "-n", "2", "--dist", dist,
                "-p", "benchmarks.schedule_replay", "-p", "no:cacheprovider"]
        if quick:
            args += ["-m", "not slow"]
        subprocess.run(args, cwd=root, env=env, capture_output=True, check=False)
        rows = [line.split("\t") for line in log.read_text().splitlines()]
    t0 = min(float(r[1]) for r in rows)
    out = {}
    for worker in sorted({r[0] for r in rows}):
        mine = [r for r in rows if r[0] == worker]
        out[worker] = {"work": sum(float(r[2]) for r in mine),
                       "end": (max(float(r[1]) for r in mine) - t0) / scale}
    return out


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(prog="python -m benchmarks.schedule_replay",
                                 description=__doc__.split("\n\n")[0])
    ap.add_argument("logs", nargs="+", help="pytest logs with --durations=0 lines")
    ap.add_argument("--dist", default="worksteal", help="pytest-xdist's --dist (load, ...)")
    ap.add_argument("--quick", action="store_true", help="the quick tier (-m 'not slow')")
    ap.add_argument("--scale", type=float, default=0.02, help="sleep per measured second")
    ap.add_argument("--default", type=float, default=0.03, help="seconds of an unmeasured item")
    ap.add_argument("--assume", action="append", default=[], metavar="PREFIX=SECONDS",
                    help="seconds of the unmeasured items whose node id starts with PREFIX")
    a = ap.parse_args(argv)
    assume = []
    for spec in a.assume:
        prefix, _, seconds = spec.rpartition("=")
        if not prefix:
            ap.error(f"--assume {spec}: allowed: PREFIX=SECONDS")
        assume.append((prefix, float(seconds)))
    durations: dict = {}
    for path in a.logs:
        durations.update(durations_from_log(Path(path).read_text()))
    res = replay(durations, dist=a.dist, quick=a.quick, scale=a.scale, default=a.default,
                 assume=assume)
    for worker, r in res.items():
        print(f"{worker}: work {r['work']:.0f} s, ended at {r['end']:.0f} s (--dist {a.dist})")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
