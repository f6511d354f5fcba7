"""Architecture: the layers, one compiled problem through the flow, plotting leaves the backend."""

import ast
import subprocess
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
PACKAGES = ("planner", "sim", "dwellplan")


def test_planner_does_not_import_sim():
    code = ("import sys, pkgutil, importlib, planner\n"
            "for m in pkgutil.walk_packages(planner.__path__, 'planner.'):\n"
            "    if not m.name.endswith('__main__'): importlib.import_module(m.name)\n"
            "bad = [m for m in sys.modules if m.split('.')[0] in ('sim', 'dwellplan')]\n"
            "print(bad)\n"
            "sys.exit(1 if bad else 0)\n")
    r = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True)
    assert r.returncode == 0, r.stdout + r.stderr


def _imports():
    """``(module, imported module, imported name)`` of every from-import of the packages."""
    for pkg in PACKAGES:
        for path in (ROOT / pkg).rglob("*.py"):
            mod = ".".join(path.relative_to(ROOT).with_suffix("").parts)
            mod = mod[:-len(".__init__")] if mod.endswith(".__init__") else mod
            tree = ast.parse(path.read_text(encoding="utf-8"))
            for node in ast.walk(tree):
                if isinstance(node, ast.ImportFrom):
                    base = mod.split(".")
                    if node.level:
                        base = base[:len(base) - node.level + (path.name == "__init__.py")]
                        src = ".".join(base + ([node.module] if node.module else []))
                    else:
                        src = node.module or ""
                    for a in node.names:
                        yield mod, src, a.name


def test_no_module_takes_another_modules_private_names():
    bad = [f"{m} takes {src}.{name}" for m, src, name in _imports()
           if name.startswith("_") and not name.startswith("__") and src != m
           and src.split(".")[0] in PACKAGES]
    assert bad == []


def test_planner_imports_nothing_from_the_layers_above():
    bad = [f"{m} imports {src}" for m, src, _ in _imports()
           if m.split(".")[0] == "planner" and src.split(".")[0] in ("sim", "dwellplan")]
    assert bad == []


@pytest.mark.slow
def test_a_scenario_is_compiled_once_through_a_comparison(monkeypatch):
    """One comparison (closed loops, offline plans, certificates, figures) builds the problem
    once; nothing rebuilds geometry or bounds from the scenario."""
    from dwellplan.report import compare
    from planner import problem
    from planner.scenario import load_scenario

    calls = []
    original = problem.Problem.from_scenario.__func__

    def counting(cls, sc):
        calls.append(sc.name)
        return original(cls, sc)

    problem.compile_scenario.cache_clear()
    monkeypatch.setattr(problem.Problem, "from_scenario", classmethod(counting))
    sc = load_scenario("paper-simulation").replace(simulation__duration=4.0)
    compare(sc, seeds=[0, 1])
    assert calls == ["paper-simulation"]
    problem.compile_scenario.cache_clear()


def test_nothing_builds_geometry_or_bounds_but_the_problem():
    for pkg in PACKAGES:
        for path in (ROOT / pkg).rglob("*.py"):
            if path.name == "problem.py":
                continue
            text = path.read_text(encoding="utf-8")
            assert "from_scenario(" not in text, path
            assert "BoundModel(" not in text or path.name == "bounds.py", path


@pytest.mark.slow
@pytest.mark.parametrize("backend", ["svg", "pdf"])
def test_plotting_and_the_outputs_leave_the_users_backend(backend, tmp_path):
    code = (f"import matplotlib\nmatplotlib.use({backend!r})\n"
            "import matplotlib.pyplot as plt\n"
            "import planner\nfrom dwellplan.report import compare, write_outputs\n"
            "p = planner.plan('paper-simulation', 'smootherstep', cycles=1)\n"
            "ax = p.plot()\n"
            "cmp = compare('paper-simulation', ['smootherstep'], seeds=[0], duration=3.0)\n"
            f"write_outputs(cmp, {str(tmp_path)!r})\n"
            "print(matplotlib.get_backend())\n")
    r = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True,
                       env={"PATH": "", "HOME": str(tmp_path)})
    assert r.returncode == 0, r.stderr
    assert r.stdout.strip().lower() == backend
    assert (tmp_path / "trajectory.png").read_bytes()[:4] == b"\x89PNG"
