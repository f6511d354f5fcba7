"""The README's Python example runs as written (shorter runs: one seed, 3 s)."""

import re
from pathlib import Path

import pytest

README = Path(__file__).resolve().parents[1] / "README.md"


@pytest.mark.slow
def test_readme_python_example_runs():
    blocks = re.findall(r"```python\n(.*?)```", README.read_text(), flags=re.S)
    assert blocks, "the README has a Python example"
    code = "\n".join(blocks)
    short = code.replace("seeds=range(5))", "seeds=range(1), duration=3.0)")
    assert short.count("duration=3.0") == code.count("seeds=range(5))") >= 1
    scope = {}
    exec(compile(short, str(README), "exec"), scope)
    assert scope["p"].certificate.passed
    assert 0 <= scope["f"].certified_tracked_share <= scope["f"].on_path_share
