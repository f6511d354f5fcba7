"""Tables of study results: the paper's numbers, Markdown tables and comparison rows."""

from __future__ import annotations

import json
import math
from pathlib import Path

import numpy as np

import planner



__all__ = [
    "PAPER_RESULTS", "PACKAGED_RESULTS", "MISSING", "paper_results", "format_value",
    "markdown_table", "comparison_rows",
]


PAPER_RESULTS = (Path(planner.__file__).resolve().parents[2] / "shared" / "reference"
                 / "paper_results.json")
"""The paper's numbers, beside the repository (``../shared/reference/paper_results.json``)."""


PACKAGED_RESULTS = Path(__file__).resolve().parents[1] / "paper_results.json"
"""A copy of the same file shipped with the package, used when the one beside the repository
is missing (a clone on its own)."""


MISSING = "paper_results.json not found"


def paper_results(path: Path | str | None = None) -> dict | None:
    """The paper's numbers, or ``None`` when the file is missing.

    Parameters
    ----------
    path : path, optional
        Default :data:`PAPER_RESULTS`, else :data:`PACKAGED_RESULTS`.

    Examples
    --------
    >>> paper_results("/nonexistent/paper_results.json") is None
    True
    """
    if path is None:
        p = PAPER_RESULTS if PAPER_RESULTS.is_file() else PACKAGED_RESULTS
    else:
        p = Path(path)
    if not p.is_file():
        return None
    return json.loads(p.read_text(encoding="utf-8"))


def format_value(v) -> str:
    if v is None:
        return "-"
    if isinstance(v, bool):
        return "yes" if v else "no"
    if isinstance(v, (int, np.integer)):
        return str(v)
    if isinstance(v, (float, np.floating)):
        if not math.isfinite(v):
            return "-"
        return f"{v:.3g}" if abs(v) < 1e4 else f"{v:.3e}"
    return str(v)


def markdown_table(rows: list[dict], columns: list[str] | None = None) -> str:
    """Rows of dicts as a Markdown table (numbers with 3 significant digits).

    Examples
    --------
    >>> print(markdown_table([{"figure": "max dwell (s)", "paper": 2.16, "ours": 2.1648}]))
    | figure | paper | ours |
    |---|---|---|
    | max dwell (s) | 2.16 | 2.16 |
    """
    columns = columns or list(rows[0])
    lines = ["| " + " | ".join(c.replace("|", "\\|") for c in columns) + " |",
             "|" + "---|" * len(columns)]
    for r in rows:
        lines.append("| " + " | ".join(format_value(r.get(c)).replace("|", "\\|") for c in columns)
                     + " |")
    return "\n".join(lines)


def comparison_rows(figures_by_design: dict, keys=None) -> list[dict]:
    """Section 8 figures (:class:`~sim.metrics.RunFigures`) as rows, one per figure, one column
    per design.

    Examples
    --------
    >>> from sim.metrics import FIGURES, RunFigures
    >>> a = RunFigures(*range(len(FIGURES)))
    >>> comparison_rows({"a": a, "b": a}, ["max_V"])
    [{'figure': 'max_V', 'a': 9, 'b': 9}]
    """
    names = list(figures_by_design)
    per = {n: figures_by_design[n].as_dict() for n in names}
    keys = keys or list(per[names[0]])
    return [{"figure": k, **{n: per[n].get(k) for n in names}} for k in keys]
