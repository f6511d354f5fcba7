"""Architecture: planner never imports the simulator."""

import subprocess
import sys


def test_planner_does_not_import_sim():
    code = ("import sys, pkgutil, importlib, planner\n"
            "for m in pkgutil.iter_modules(planner.__path__):\n"
            "    if m.name != '__main__': importlib.import_module('planner.' + m.name)\n"
            "bad = [m for m in sys.modules if m == 'sim' or m.startswith('sim.')]\n"
            "print(bad)\n"
            "sys.exit(1 if bad else 0)\n")
    r = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True)
    assert r.returncode == 0, r.stdout + r.stderr
