"""Checks of scenario values: one ``ScenarioError`` line naming the field, its value and what is
allowed."""

from __future__ import annotations

import difflib
import json
import math
from typing import Any

__all__ = [
    "ScenarioError", "MAX_MAGNITUDE", "MAX_STEPS", "MAX_GAIN_STEP", "MAX_PATH_STEP",
    "MAX_STABLE_S", "show_value", "type_name", "fail", "finite", "vector", "integer", "choice",
    "check_kind_keys", "pairs", "built", "plain", "did_you_mean",
]


class ScenarioError(ValueError):
    """A scenario that cannot be used; the message is one line naming the field.

    Examples
    --------
    >>> from planner.scenario import load_scenario
    >>> try:
    ...     load_scenario("paper-simulaton")
    ... except ScenarioError as exc:
    ...     print(str(exc)[:61])
    scenario = 'paper-simulaton': not a file nor a built-in name;
    """


ScenarioError.__module__ = "planner.scenario"   # as users import it (and as pickles name it)


MAX_MAGNITUDE = 1e9
"""Largest magnitude any number of a scenario may have (larger ones overflow the bounds)."""


MAX_STEPS = 5e7
"""Most fixed steps one run may take (``simulation.duration / simulation.dt``)."""


MAX_GAIN_STEP = 0.2
"""Largest ``gain x simulation.dt``: the fixed-step closed loop loses accuracy beyond it and
diverges from 2 on."""


MAX_PATH_STEP = 0.05
"""Largest angle (rad) the path may turn in one simulation step."""


MAX_STABLE_S = 60.0
"""Longest stable phase the NLP may plan (s); ``design.alpha`` must not exceed it."""


def show_value(value: Any) -> str:
    """A value as TOML writes it (``true``, ``"text"``, ``[1, 2]``, ``{k = 1}``), on one line,
    at most 80 characters.

    Examples
    --------
    >>> show_value({"k": [True, "a", 1.5, None]})
    '{k = [true, "a", 1.5, (not set)]}'
    """
    def toml(v):
        if v is None:
            return "(not set)"
        if isinstance(v, bool):
            return "true" if v else "false"
        if isinstance(v, str):
            return json.dumps(v)
        if isinstance(v, (int, float)):
            return repr(v)
        if isinstance(v, (list, tuple)):
            return "[" + ", ".join(toml(x) for x in v) + "]"
        if isinstance(v, dict):
            return "{" + ", ".join(f"{k} = {toml(x)}" for k, x in v.items()) + "}"
        return str(v)
    text = " ".join(toml(value).split())
    return text if len(text) <= 80 else text[:77] + "..."


def type_name(value: Any) -> str:
    """What a TOML value is, in words."""
    for types, word in ((bool, "a boolean"), (str, "a string"), ((int, float), "a number"),
                        ((list, tuple), "a list"), (dict, "a table")):
        if isinstance(value, types):
            return word
    return "a " + type(value).__name__


def fail(field_name: str, value: Any, allowed: str) -> None:
    raise ScenarioError(f"{field_name} = {show_value(value)}: {allowed}".replace("\n", " "))


def finite(field_name: str, value: Any, *, low=None, high=None, low_open=False) -> float:
    if isinstance(value, bool) or not isinstance(value, (int, float)):
        fail(field_name, value, f"must be a number (got {type_name(value)})")
    try:
        v = float(value)
    except OverflowError:  # an integer too large for a float
        v = math.inf
    if not math.isfinite(v):
        fail(field_name, value, "must be a finite number")
    if abs(v) > MAX_MAGNITUDE:
        fail(field_name, value, f"must be a finite number of magnitude at most {MAX_MAGNITUDE:g}")
    if low is not None and (v <= low if low_open else v < low):
        fail(field_name, value, f"must be {'>' if low_open else '>='} {low:g}")
    if high is not None and v > high:
        fail(field_name, value, f"must be <= {high:g}")
    return v


def vector(field_name: str, value: Any, length: int | None = None) -> tuple[float, ...]:
    if not isinstance(value, (list, tuple)):
        fail(field_name, value, "must be a list of numbers"
              + (f" with {length} entries" if length is not None else "")
              + f" (got {type_name(value)})")
    if length is not None and len(value) != length:
        fail(field_name, value, f"must have {length} entries (it has {len(value)})")
    return tuple(finite(f"{field_name}[{i}]", v) for i, v in enumerate(value))


def integer(field_name: str, value: Any, low: int, high: int) -> int:
    if isinstance(value, bool) or not isinstance(value, int) or not low <= value <= high:
        fail(field_name, value, f"must be an integer from {low} to {high}")
    return value


def choice(field_name: str, value: Any, allowed: tuple[str, ...]) -> str:
    if not isinstance(value, str) or value not in allowed:
        hint = ""
        if isinstance(value, str):
            close = difflib.get_close_matches(value, allowed, n=1)
            hint = f"; did you mean {close[0]!r}?" if close else ""
        fail(field_name, value, "allowed: " + ", ".join(repr(a) for a in allowed) + hint)
    return value


def check_kind_keys(section: str, kinds: dict, kind: str, given) -> None:
    """Refuse a key given for a kind that does not take it, naming the kinds that do."""
    for key in given:
        if key == "kind" or key in kinds[kind]:
            continue
        owners = [k for k, keys in kinds.items() if key in keys]
        if owners:
            fail(f"{section}.{key}", given[key],
                  f"is a key of kind {' or '.join(map(repr, owners))}, not of {kind!r} "
                  f"(its keys: {', '.join(kinds[kind])})")


def pairs(field_name: str, value: Any, least: int) -> tuple:
    """A list of at least ``least`` ``[x, y]`` pairs of finite numbers."""
    if not isinstance(value, (list, tuple)) or len(value) < least:
        fail(field_name, value, f"must be a list of at least {least} [x, y] pairs")
    return tuple(vector(f"{field_name}[{i}]", v, 2) for i, v in enumerate(value))


def built(section: str, build):
    """Build a region or path object; its one-line ValueError names the field of ``section``."""
    try:
        return build()
    except ValueError as exc:
        msg = str(exc)
        raise ScenarioError(msg if msg.startswith(section) else f"{section}.{msg}") from None


def plain(v):
    """Tuples as lists (TOML arrays)."""
    if isinstance(v, tuple):
        return [plain(x) for x in v]
    return v


def did_you_mean(key: str, names) -> str:
    """``"; did you mean 'x'?"`` for the closest valid name, else ``""``."""
    close = difflib.get_close_matches(str(key), list(names), n=1)
    if not close:
        low = {n.lower(): n for n in names}
        close = [low[str(key).lower()]] if str(key).lower() in low else []
    return f"; did you mean {close[0]!r}?" if close else ""
