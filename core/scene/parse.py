"""Scene parsing: the values of a scene mapping checked against the key schema.

:func:`parse_scene` (a mapping, as read from TOML) and :func:`load_scene` (a ``.toml`` path)
return a frozen :class:`~core.scene.model.Scene`, or raise ONE
:class:`~core.scene.schema.SceneError` listing every problem: first each key on its own
(type, range, choices; unknown keys with the closest allowed one; keys
that do not apply to their table's selector; missing required keys and exclusive groups),
then the checks across keys and tables (``core.scene.sanity``) on the tables that parsed.
"""

from __future__ import annotations

import math
import numbers
import tomllib
from collections.abc import Mapping
from pathlib import Path
from typing import Any

import numpy as np

from core.scene.model import Scene
from core.scene.sanity import check_scene
from core.scene.schema import (
    REQUIRED,
    TABLES,
    TOP_KEYS,
    Key,
    SceneError,
    Table,
    describe_value,
    key_hint,
    name_error,
    show_value,
    unknown_key,
    value_hint,
)

# --- values -----------------------------------------------------------------------------------

class _Invalid(Exception):
    """A value that its key refuses; the message says why (without the key's name)."""


def _is_bool(v: Any) -> bool:
    return isinstance(v, (bool, np.bool_))


def _as_float(v: Any) -> float:
    if _is_bool(v) or not isinstance(v, numbers.Real):
        raise _Invalid(f"expected a float, got {describe_value(v)}")
    try:
        f = float(v)
    except (OverflowError, ValueError):
        raise _Invalid("not a finite float") from None
    if not math.isfinite(f):
        raise _Invalid("NaN and inf are not allowed")
    return f


def _as_int(v: Any) -> int:
    if _is_bool(v) or not isinstance(v, numbers.Integral):
        raise _Invalid(f"expected an integer, got {describe_value(v)}")
    return int(v)


def _as_list(v: Any) -> list:
    if not isinstance(v, (list, tuple)):
        raise _Invalid(f"expected an array, got {describe_value(v)}")
    return list(v)


def _check_value(key: Key, v: Any) -> Any:
    """Convert and range-check one value; raises _Invalid with the problem."""
    t = key.type
    if t == "float" or t == "int":
        x = _as_float(v) if t == "float" else _as_int(v)
        if not key.in_range(x):
            raise _Invalid(f"out of range (must be {key.range_text()})")
        return x
    if t == "str":
        if not isinstance(v, str):
            raise _Invalid(f"expected a string, got {describe_value(v)}")
        if key.choices and v not in key.choices:
            raise _Invalid(f"not one of the allowed values{value_hint(v, key.choices)}")
        return v
    if t == "bool":
        if not _is_bool(v):
            raise _Invalid(f"expected true or false, got {describe_value(v)}")
        return bool(v)
    items = _as_list(v)
    if t == "vec2":
        if len(items) != 2:
            raise _Invalid(f"expected 2 numbers [u, v], got {len(items)}")
        return tuple(_as_float(x) for x in items)
    if t == "floats":
        out = []
        for i, x in enumerate(items):
            try:
                f = _as_float(x)
            except _Invalid as e:
                raise _Invalid(f"element {i}: {e}") from None
            if not key.in_range(f):
                raise _Invalid(f"element {i} = {f!r} out of range (must be {key.range_text()})")
            out.append(f)
        return tuple(sorted(set(out)))
    if t == "strs":
        for i, x in enumerate(items):
            if not isinstance(x, str):
                raise _Invalid(f"element {i}: expected a string, got {describe_value(x)}")
            if x not in key.choices:
                raise _Invalid(f"element {i} = {show_value(x)} is not one of the allowed "
                               f"values{value_hint(x, key.choices)}")
        if not items:
            raise _Invalid("must not be empty")
        if len(set(items)) != len(items):
            raise _Invalid("elements must be distinct")
        return tuple(c for c in key.choices if c in items)
    if t == "bands":
        if not items:
            raise _Invalid("must not be empty")
        bands = []
        for i, b in enumerate(items):
            try:
                b = _as_list(b)
                if len(b) != 3:
                    raise _Invalid(f"expected [start, end, h], got {len(b)} numbers")
                s, e, h = (_as_float(x) for x in b)
            except _Invalid as err:
                raise _Invalid(f"band {i}: {err}") from None
            if not (e > s and h > 0 and h <= e - s):
                raise _Invalid(f"band {i} = [{s!r}, {e!r}, {h!r}]: need end > start and "
                               "0 < h <= end - start")
            if bands and s < bands[-1][1]:
                raise _Invalid(f"band {i} starts at {s!r}, before band {i - 1} ends "
                               f"({bands[-1][1]!r}): bands must increase")
            bands.append((s, e, h))
        return tuple(bands)
    raise AssertionError(t)  # pragma: no cover


def _key_error(path: str, key: Key, v: Any, problem: str) -> str:
    return f"{path} = {show_value(v)}: {problem}; allowed: {key.allowed()}"


def _applies(key: Key, vals: Mapping[str, Any]) -> bool | None:
    """True/False, or None when the selector itself is invalid."""
    if key.when is None:
        return True
    sel, options = key.when
    if vals.get(sel) is None:
        return None
    return vals[sel] in options


def _parse_table(tbl: Table, raw: Any, errors: list[str]) -> dict | None:
    """Validated values of one table (defaults filled), or None if it has errors."""
    head = f"[{tbl.name}]"
    if not isinstance(raw, Mapping):
        errors.append(f"{head}: must be a table, got {describe_value(raw)}")
        return None
    n0 = len(errors)
    names = [k.name for k in tbl.keys]
    for name in raw:
        if name not in names:
            errors.append(unknown_key(f"{head} {name}", str(name), names))
    vals: dict[str, Any] = {}
    for key in tbl.keys:  # selectors come before the keys that depend on them
        path = f"{head} {key.name}"
        present = raw.get(key.name) is not None
        applies = _applies(key, vals)
        if applies is False:
            if present:
                sel, options = key.when
                errors.append(f"{path}: not used with {sel} = {show_value(vals[sel])} (only with "
                              f"{sel} in {{{', '.join(show_value(o) for o in options)}}})")
            vals[key.name] = None
            continue
        if present:
            try:
                vals[key.name] = _check_value(key, raw[key.name])
            except _Invalid as e:
                errors.append(_key_error(path, key, raw[key.name], str(e)))
                vals[key.name] = None
        elif key.required and applies:
            what = f"{key.allowed()}{', ' + key.unit if key.unit else ''}"
            errors.append(f"{path}: required key missing ({what}: {key.doc})")
            vals[key.name] = None
        else:
            vals[key.name] = None if key.default is REQUIRED else key.default
    groups = {k.group for k in tbl.keys if k.group}
    for g in sorted(groups):
        members = [k.name for k in tbl.keys if k.group == g]
        given = [m for m in members if raw.get(m) is not None]
        if len(given) != 1:
            state = "none given" if not given else f"{' and '.join(given)} given"
            errors.append(f"{head} {' / '.join(members)}: give exactly one of "
                          f"{', '.join(members)} ({state})")
    return vals if len(errors) == n0 else None



# --- entry points ---------------------------------------------------------------------------

def parse_scene(data: Mapping[str, Any], source: str | None = None) -> Scene:
    """Validate a scene mapping (as read from TOML) and return the Scene. ``None`` values
    count as absent keys. Raises one SceneError listing every problem."""
    if not isinstance(data, Mapping):
        raise SceneError([f"scene: expected a table of tables, got {describe_value(data)}"],
                         source)
    err: list[str] = []
    warn: list[str] = []
    top = _parse_top(data, err)
    objs: dict[str, Any] = {}
    for tbl in TABLES.values():
        raw = data.get(tbl.name)
        if raw is None:
            if tbl.required:
                err.append(f"[{tbl.name}]: required table missing ({tbl.doc})")
                objs[tbl.name] = None
            else:
                objs[tbl.name] = tbl.cls() if tbl.name == "output" else None
            continue
        vals = _parse_table(tbl, raw, err)
        objs[tbl.name] = tbl.cls(**vals) if vals is not None else None
    check_scene(objs, data.get("contact") is not None, err, warn)
    if err:
        raise SceneError(err, source)
    return Scene(name=top["name"], description=top["description"], domain=objs["domain"],
                 grid=objs["grid"], fluid=objs["fluid"], body=objs["body"],
                 contact=objs["contact"], run=objs["run"], output=objs["output"],
                 lubrication=objs["lubrication"],
                 warnings=tuple(warn), source=source)


def _parse_top(data: Mapping[str, Any], err: list[str]) -> dict[str, Any]:
    """The top-level keys (``name``, ``description``); unknown top-level keys and tables."""
    allowed = [k.name for k in TOP_KEYS] + list(TABLES)
    for k in data:
        if k not in allowed:
            word = str(k)
            what = "table" if isinstance(data[k], Mapping) else "key"
            err.append(f"[{word}]: unknown {what}{key_hint(word, allowed)}; allowed top-level "
                       f"keys and tables: {', '.join(allowed)}")
    top: dict[str, Any] = {}
    for key in TOP_KEYS:
        v = data.get(key.name)
        if v is None:
            if key.required:
                err.append(f"{key.name}: required key missing ({key.allowed()}: {key.doc})")
            top[key.name] = key.default if not key.required else None
            continue
        try:
            top[key.name] = _check_value(key, v)
        except _Invalid as e:
            err.append(_key_error(key.name, key, v, str(e)))
            continue
        if key.name == "name" and name_error(v):
            err.append(name_error(v))
    return top


def load_scene(path: str | Path) -> Scene:
    """Read and validate a TOML scene file. Raises SceneError (never anything else) for an
    unreadable file, a TOML syntax error or an invalid scene."""
    src = str(path)
    try:
        text = Path(path).read_bytes().decode("utf-8")
    except OSError as e:
        raise SceneError([f"cannot read the file ({e.strerror or e})"], src) from None
    except UnicodeDecodeError as e:
        raise SceneError([f"the file is not UTF-8 text ({e})"], src) from None
    try:
        data = tomllib.loads(text)
    except tomllib.TOMLDecodeError as e:
        raise SceneError([f"TOML syntax error: {e}"], src) from None
    return parse_scene(data, source=src)

