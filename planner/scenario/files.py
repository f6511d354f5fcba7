"""Scenarios read from TOML files, dictionaries or built-in names, and written back as TOML."""

from __future__ import annotations

import dataclasses
import difflib
import functools
import json
import tomllib
from dataclasses import fields
from pathlib import Path as FilePath
from typing import Any

import numpy as np

from .builtin import BUILTIN_SCENARIOS
from .model import SECTIONS, Scenario
from .sections import DISTURBANCE_KEYS
from .spatial import PATH_KEYS, REGION_KEYS, Region
from .validation import ScenarioError, check_kind_keys, did_you_mean, fail, finite, show_value

__all__ = [
    "scenario_from_dict", "fit_defaults", "load_scenario", "scenario_to_toml",
]


_CONVERSIONS = {"z_max": ("V_M", lambda z: z * z / 2), "z_min": ("V_T", lambda z: z * z / 2),
                "e_max": ("V_M", lambda e: e * e / 4), "e_min": ("V_T", lambda e: e * e / 4)}


def _homes(key: str) -> str:
    """The sections that have a key of this name, as ``"[a] or [b]"`` (``""`` if none)."""
    secs = [sec for sec, cls in SECTIONS.items()
            if key in [f.name for f in fields(cls)] or (sec == "bounds" and key in _CONVERSIONS)]
    return " or ".join(f"[{sec}]" for sec in secs)


def _unknown(where: str, key: str, value: Any, names) -> None:
    home = _homes(key)
    hint = f"; {key!r} belongs in {home}" if home else did_you_mean(key, names)
    fail(f"{where}.{key}" if where else key, value,
          f"unknown key{hint} (allowed: {', '.join(names)})")


def _section(name: str, cls, raw: Any, given: dict | None = None):
    if not isinstance(raw, dict):
        fail(name, raw, "must be a table (a [section] of key = value lines)")
    raw = dict(raw)
    names = [f.name for f in fields(cls)]
    for key in (given if given is not None else raw):
        if key not in names and not (name == "bounds" and key in _CONVERSIONS):
            _unknown(name, key, raw[key], names + (list(_CONVERSIONS) if name == "bounds"
                                                   else []))
    if name == "bounds":
        for target in ("V_M", "V_T"):
            alts = [k for k, (tg, _) in _CONVERSIONS.items() if tg == target]
            used = [k for k in [target] + alts if k in (given if given is not None else raw)]
            if len(used) > 1:
                fail(f"bounds.{used[1]}", raw[used[1]],
                      f"give only one of {', '.join([target] + alts)} (given: {', '.join(used)})")
        origin = {}
        for key, (target, conv) in _CONVERSIONS.items():
            if key in raw:
                origin[target] = f"bounds.{key} = {show_value(raw[key])}"
                raw[target] = conv(finite(f"bounds.{key}", raw.pop(key), low=0.0, low_open=True))
        try:
            return cls(**raw)
        except ScenarioError as exc:  # name the key the user gave, not the converted one
            msg = str(exc)
            for target, given_as in origin.items():
                if msg.startswith(f"bounds.{target} "):
                    msg += f" (bounds.{target} is given as {given_as})"
            raise ScenarioError(msg) from None
    kinds = {"region": REGION_KEYS, "path": PATH_KEYS, "disturbance": DISTURBANCE_KEYS}.get(
        name.split("[")[0].replace("regions", "region"))
    if kinds is not None and isinstance(raw.get("kind"), str) and raw["kind"] in kinds:
        check_kind_keys(name, kinds, raw["kind"], {k: raw[k] for k in (given if given is not None
                                                                  else raw)})
    for key in ("position", "center", "x0", "xhat0", "partition", "semi_axes", "size", "f"):
        if key in raw and isinstance(raw[key], list):
            raw[key] = tuple(raw[key])
    if name == "system" and isinstance(raw.get("A"), list):
        raw["A"] = tuple(tuple(r) if isinstance(r, list) else r for r in raw["A"])
    try:
        return cls(**raw)
    except TypeError as exc:  # wrong nesting that dataclasses reject
        raise ScenarioError(f"{name}: {exc}") from None
    except ScenarioError as exc:  # a member of [[regions]]: name its index
        if name.startswith("regions["):
            raise ScenarioError(str(exc).replace("region.", f"{name}.", 1)) from None
        raise


def _regions(raw: Any) -> tuple:
    """The ``[[regions]]`` tables: at least two, each a region."""
    if not isinstance(raw, list) or not all(isinstance(r, dict) for r in raw):
        fail("regions", raw, "must be an array of tables ([[regions]], one per region)")
    if len(raw) < 2:
        fail("regions", raw, "give at least two [[regions]] (one region is a [region] table)")
    defaults = {f.name: f.default for f in fields(Region)}
    return tuple(_section(f"regions[{i}]", Region, {**defaults, **r}, r)
                 for i, r in enumerate(raw))


def scenario_from_dict(data: dict, *, base: Scenario | None = None) -> Scenario:
    """Build a scenario from a TOML-shaped dict; missing sections come from ``base``.

    Examples
    --------
    >>> scenario_from_dict({"gains": {"k2": 0.1}})
    Traceback (most recent call last):
    ...
    planner.scenario.ScenarioError: gains.k2 = 0.1: must exceed the Lipschitz constant c = 0.5
    """
    base = base or Scenario()
    if not isinstance(data, dict):
        fail("scenario", data, "must be a table of sections")
    kwargs: dict[str, Any] = {}
    top = ["name"] + list(SECTIONS) + ["regions"]
    if "region" in data and "regions" in data:
        raise ScenarioError("regions: give one [region] table or [[regions]] tables, not both")
    for key, raw in data.items():
        if key == "name":
            kwargs["name"] = raw
        elif key == "regions":
            kwargs["region"] = _regions(raw)
        elif key in SECTIONS:
            own = getattr(base, key)
            if key == "region" and isinstance(own, tuple):
                own = Region()
            merged = {f.name: getattr(own, f.name) for f in fields(SECTIONS[key])}
            if (key == "path" and isinstance(raw, dict) and "others" not in raw
                    and own.others == "polar-angle"
                    and (raw.get("kind", own.kind) != own.kind or raw.get("frame") == "region")):
                merged["others"] = "heading"   # the polar angle is the circle's alone
            if isinstance(raw, dict):
                if key == "bounds" and any(k in raw for k in _CONVERSIONS):
                    for k, (target, _) in _CONVERSIONS.items():
                        if k in raw:
                            merged.pop(target, None)
                merged.update(raw)
            kwargs[key] = _section(key, SECTIONS[key], merged if isinstance(raw, dict) else raw,
                                   raw if isinstance(raw, dict) else None)
        elif isinstance(raw, dict):
            raise ScenarioError(f"[{key}]: unknown section{did_you_mean(key, top)} "
                                f"(allowed: {', '.join(top)})")
        else:
            home = _homes(key)
            hint = (f"; {key!r} is a key of {home}: put it under that section header"
                    if home else did_you_mean(key, top))
            fail(key, raw, f"unknown top-level key{hint} (allowed: {', '.join(top)})")
    try:
        return dataclasses.replace(base, **kwargs)
    except TypeError as exc:  # pragma: no cover - every key is checked above
        raise ScenarioError(f"scenario: {exc}") from None


def fit_defaults(data: dict, base: Scenario) -> Scenario:
    """The scenario of a file, its missing keys from ``base``; a missing key whose default
    does not fit the file's geometry is derived from it instead: ``design.cushion`` at 0.9
    (then 0.8, 0.7, ...) of the shallowest region's depth, ``system.x0`` at ``F``'s deepest
    point (``xhat0`` moved with it). Any other error on a key the file does not set says that
    its value is the default."""
    given = {sec: set(tab) for sec, tab in data.items() if isinstance(tab, dict)}
    for alias, (target, _) in _CONVERSIONS.items():    # bounds.e_min gives V_T, ...
        if alias in given.get("bounds", ()):
            given["bounds"].add(target)
    if isinstance(data.get("regions"), list):
        given["region"] = {k for r in data["regions"] if isinstance(r, dict) for k in r}
    derived: dict = {}
    for _ in range(12):
        trial = {k: (dict(v) if isinstance(v, dict) else v) for k, v in data.items()}
        for (sec, key), value in derived.items():
            trial.setdefault(sec, {})[key] = value
        try:
            sc = scenario_from_dict(trial, base=base)
        except ScenarioError as exc:
            field_name = str(exc).split(" = ")[0].split(": ")[0]
            sec, _, key = field_name.partition(".")
            key = key.split("[")[0].split(".")[0]       # region.motion.rate: the motion
            if sec not in SECTIONS or not key or key in given.get(sec, ()):
                raise
            fit = _fitting(trial, base, sec, key, derived.get((sec, key)))
            if fit is None:
                raise ScenarioError(f"{exc} ({field_name} is not in the file: this is "
                                    f"paper-simulation's default; set {key} in [{sec}])"
                                    ) from None
            derived.update(fit)
            continue
        notes = {f"{sec}.{key}": _DERIVED.get((sec, key), "derived from the file's geometry")
                 for sec, key in derived}
        own_geometry = any(k in data for k in ("region", "regions", "path"))
        if own_geometry and not {"x0", "xhat0"} & given.get("system", set()):
            sc, notes = _start_at_reference(sc, trial, base, notes)
        return sc.with_derived(notes) if notes else sc
    raise ScenarioError("scenario: the defaults could not be fitted to the geometry")


_DERIVED = {("design", "cushion"): "not in the file: a fraction of F's depth",
            ("system", "x0"): "not in the file: moved to F's deepest point",
            ("system", "xhat0"): "not in the file: moved with x0"}


def _start_at_reference(sc: Scenario, trial: dict, base: Scenario, notes: dict):
    """The default start of a file with its own geometry and no ``x0`` nor ``xhat0``: ``x0``
    at the reference's start ``x_d(0)`` (the anchor at the cushion depth), ``xhat0`` at
    ``x0 + START_ERROR`` on each position component. Returns ``(scenario, notes)``; the
    scenario as it was when that start does not pass the checks."""
    from ..geometry import Geometry
    from ..reference import START_ERROR, anchor_state

    geo = Geometry.of_scenario(sc)
    pos = list(sc.system.position)
    member = int(geo.nearest_member(np.asarray(sc.system.x0, float)[pos], 0.0))
    x0 = [float(v) for v in anchor_state(geo, sc.design.cushion, member)]
    xhat0 = list(x0)
    for i in pos:
        xhat0[i] += START_ERROR
    system = dict(trial.get("system", {}), x0=x0, xhat0=xhat0)
    try:
        moved = scenario_from_dict({**trial, "system": system}, base=base)
    except ScenarioError:
        return sc, notes
    return moved, {**notes,
                   "system.x0": "not in the file: the reference's start x_d(0), at the "
                                "cushion depth inside F",
                   "system.xhat0": f"not in the file: x0 + {START_ERROR:g} m on each position "
                                   f"component (a small estimate error)"}


def _fitting(trial: dict, base: Scenario, sec: str, key: str, tried):
    """The next defaults derived from the file's geometry for ``sec.key`` (``{(section, key):
    value}``), or ``None``."""
    members = _trial_regions(trial, base)
    if not members:
        return None
    if (sec, key) == ("design", "cushion"):
        reach = min(r.shape().max_depth for r in members)
        fracs = [0.9, 0.8, 0.7, 0.6, 0.5, 0.4, 0.3, 0.2]
        values = [round(f * reach, 4) for f in fracs]
        later = [v for v in values if tried is None or v < tried]
        return {("design", "cushion"): later[0]} if later else None
    if (sec, key) in (("system", "x0"), ("system", "xhat0")) and tried is None:
        deep = members[0].shape().deepest_point
        if members[0].motion is not None:      # where the region is at t = 0
            deep = members[0].moving().to_world(deep, 0.0)
        sy = base.system
        pos = list(sy.position)
        x0 = list(trial.get("system", {}).get("x0", sy.x0))
        xhat0 = list(trial.get("system", {}).get("xhat0", sy.xhat0))
        shift = [float(deep[0]) - x0[pos[0]], float(deep[1]) - x0[pos[1]]]
        for vec in (x0, xhat0):
            vec[pos[0]] += shift[0]
            vec[pos[1]] += shift[1]
        out = {("system", "x0"): x0}
        if "xhat0" not in trial.get("system", {}) or key == "xhat0":
            out[("system", "xhat0")] = xhat0
        return out
    return None


def _trial_regions(trial: dict, base: Scenario) -> tuple:
    """The file's regions as :class:`Region` objects (``()`` when they do not build)."""
    try:
        if isinstance(trial.get("regions"), list):
            return _regions(trial["regions"])
        raw = trial.get("region")
        if raw is None:
            return base.regions
        own = base.regions[0] if raw.get("kind", base.regions[0].kind) == base.regions[0].kind \
            else Region()
        return (_section("region", Region, {**{f.name: getattr(own, f.name)
                                                for f in fields(Region)}, **raw}, raw),)
    except (ScenarioError, AttributeError, TypeError):
        return ()


@functools.cache
def _builtin(name: str) -> Scenario:
    """The built-in scenario ``name``, built once (a scenario is frozen, so it is shared)."""
    return BUILTIN_SCENARIOS[name]()


def load_scenario(source: str | FilePath) -> Scenario:
    """A built-in scenario by name, or a TOML file.

    Missing sections and keys take the values of ``paper-simulation``, unless that value
    does not fit the file's geometry: ``design.cushion`` is then 0.9 (else 0.8, 0.7, ...) of
    the shallowest region's depth, ``system.x0`` and ``xhat0`` are moved to ``F``'s deepest
    point. An error on any other key the file does not set says that its value is the
    default (docs/scenario-reference.md lists every key with its default).

    Examples
    --------
    >>> load_scenario("paper-experiment").system.drift
    'zero'
    """
    key = str(source)
    if key in BUILTIN_SCENARIOS:
        return _builtin(key)
    path = FilePath(key)
    if not path.is_file():
        close = difflib.get_close_matches(key, list(BUILTIN_SCENARIOS), n=1)
        hint = f"; did you mean {close[0]!r}?" if close else ""
        raise ScenarioError(f"scenario = {key!r}: not a file nor a built-in name{hint} "
                            f"(built-ins: {', '.join(BUILTIN_SCENARIOS)})")
    try:
        raw = path.read_bytes()
    except OSError as exc:
        raise ScenarioError(f"{path}: cannot be read: {' '.join(str(exc).split())}") from None
    try:
        text = raw.decode("utf-8-sig")
    except UnicodeDecodeError as exc:
        line = raw[:exc.start].count(b"\n") + 1
        col = exc.start - (raw.rfind(b"\n", 0, exc.start) + 1) + 1
        raise ScenarioError(f"{path}: not UTF-8 text: byte 0x{raw[exc.start]:02x} at line "
                            f"{line}, column {col} (TOML files are UTF-8)") from None
    try:
        data = tomllib.loads(text)
    except tomllib.TOMLDecodeError as exc:  # the message ends "(at line L, column C)"
        raise ScenarioError(f"{path}: TOML syntax error: {' '.join(str(exc).split())}") from None
    base = BUILTIN_SCENARIOS["paper-simulation"]()
    if "name" not in data:
        stem = "".join(ch if ch.isprintable() else "_" for ch in path.stem)[:100]
        data = {"name": stem or "custom", **data}
    return fit_defaults(data, base)


def _toml_value(v: Any) -> str:
    """One TOML value on one line (arrays inline, nested too)."""
    if isinstance(v, bool):
        return "true" if v else "false"
    if isinstance(v, str):
        return json.dumps(v)
    if isinstance(v, int):
        return str(v)
    if isinstance(v, float):
        return repr(v)
    if isinstance(v, (list, tuple)):
        return "[" + ", ".join(_toml_value(x) for x in v) + "]"
    if isinstance(v, dict):
        return "{" + ", ".join(f"{k} = {_toml_value(x)}" for k, x in v.items()) + "}"
    if callable(v):
        raise ScenarioError(f"system.drift = {getattr(v, '__qualname__', v)!r}: a Python "
                            f"function that is not importable by name (a lambda, a closure, "
                            f"a function of __main__) cannot be written as TOML nor sent to a "
                            f"worker: define it at module level in an importable module, or "
                            f"write the drift as expressions (drift = 'expression')")
    raise TypeError(f"cannot write {v!r} as TOML")


def _toml_table(header: str, table: dict, notes: dict | None = None) -> list:
    from ..keys import unit_of

    section = header.strip("[]")
    lines = ["", header]
    for key, v in table.items():
        unit = unit_of(section, key)
        if v is None:
            lines.append(f"# {key} is not set" + (f" ({unit})" if unit else ""))
        else:
            note = "; ".join(x for x in (unit, (notes or {}).get(f"{section}.{key}")) if x)
            lines.append(f"{key} = {_toml_value(v)}" + (f"  # {note}" if note else ""))
    return lines


def scenario_to_toml(sc: Scenario) -> str:
    """The scenario as TOML that :func:`load_scenario` reads back to an equal scenario.

    A region or a path writes the keys of its kind; several regions are ``[[regions]]``
    tables; a key that is not set is a comment. Each key with a unit has it as a comment
    (``angle = 0.3  # rad``; :mod:`planner.keys`).

    Examples
    --------
    >>> import tomllib
    >>> sc = BUILTIN_SCENARIOS["paper-experiment"]()
    >>> scenario_from_dict(tomllib.loads(scenario_to_toml(sc))) == sc
    True
    """
    lines = ["# a dwellplan scenario: units in comments; every key in docs/scenario-reference.md",
             f"name = {_toml_value(sc.name)}"]
    for name in SECTIONS:
        if name == "region":
            for r in sc.regions:
                head = "regions" if isinstance(sc.region, tuple) else "region"
                lines += _toml_table(f"[[{head}]]" if head == "regions" else "[region]",
                                     r.as_dict())
                if r.motion is not None:
                    lines += _toml_table(f"[{head}.motion]", r.motion.as_dict())
        elif name in ("path", "disturbance"):
            lines += _toml_table(f"[{name}]", getattr(sc, name).as_dict())
        else:
            sec = getattr(sc, name)
            lines += _toml_table(f"[{name}]", {f.name: (dict(getattr(sec, f.name))
                                                         if f.name == "parameters"
                                                         else getattr(sec, f.name))
                                                for f in fields(sec)}, sc.derived)
    return "\n".join(lines) + "\n"


# -- built-ins ---------------------------------------------------------------------------------
