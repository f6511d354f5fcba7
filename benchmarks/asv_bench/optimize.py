"""One ``optimize`` run (``python -m dwellplan``) on paper-simulation and on mocap-rectangle."""

import importlib.util
import os
import subprocess
import sys
import tempfile
import time

from . import source_root

# both designs, one closed-loop run; on the rectangle the NLP needs the optimal family, whose
# run fails there today (issue 20: exit 3, no certified plan, after 788 s on the loaded
# machine): the paper's design alone, one short run
RUNS = {"paper-simulation": ["--design", "both", "--runs", "1", "--duration", "30"],
        "mocap-rectangle": ["--design", "smootherstep", "--runs", "1", "--duration", "10"]}


class Optimize:
    """Wall time (s) of the whole command in a fresh process: the scenario, the plans, the
    closed-loop runs, the report (no figures)."""

    params = list(RUNS)
    param_names = ["scenario"]
    unit = "s"
    timeout = 1200
    number = 1
    repeat = 1

    def setup(self, scenario):
        self.module = "dwellplan" if importlib.util.find_spec("dwellplan") else "planner"
        listed = subprocess.run([sys.executable, "-m", self.module, "--list-scenarios"],
                                capture_output=True, text=True, cwd=source_root())
        if scenario not in listed.stdout:
            raise NotImplementedError(f"no {scenario} in this commit")

    def track_optimize_s(self, scenario):
        with tempfile.TemporaryDirectory() as out:
            cmd = [sys.executable, "-m", self.module, scenario, "--no-figures", "--out", out,
                   *RUNS[scenario]]
            env = dict(os.environ, MPLBACKEND="Agg")
            tic = time.perf_counter()
            done = subprocess.run(cmd, capture_output=True, text=True, env=env)
            wall = time.perf_counter() - tic
        if done.returncode != 0:
            raise RuntimeError(f"{' '.join(cmd[1:])}: exit {done.returncode}: "
                               f"{done.stderr.strip().splitlines()[-1:]}")
        return wall
