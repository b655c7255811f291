"""Text written from the schema: the TOML of a canonical scene dict (:func:`dump_toml`,
``Scene.to_toml``) and the key reference of ``scenes/README.md`` (:func:`reference_markdown`,
printed by ``python -m core.scene --reference``; tests/test_scene.py checks that the README
holds it between :data:`README_BEGIN` and :data:`README_END`, so the docs cannot drift from
the code).
"""

from __future__ import annotations

import json
from collections.abc import Mapping
from typing import Any

from core.scene.schema import REQUIRED, TABLES, TOP_KEYS, Key, show_value

README_BEGIN = "<!-- BEGIN GENERATED KEY REFERENCE (python -m core.scene --reference) -->"
README_END = "<!-- END GENERATED KEY REFERENCE -->"


# --- TOML writer (for the canonical dict) -----------------------------------------------------

def _toml_value(v: Any) -> str:
    if isinstance(v, bool):
        return "true" if v else "false"
    if isinstance(v, (int, float)):
        return repr(v)
    if isinstance(v, str):
        return json.dumps(v, ensure_ascii=False).replace("\x7f", "\\u007f")
    if isinstance(v, (list, tuple)):
        return "[" + ", ".join(_toml_value(x) for x in v) + "]"
    raise TypeError(f"cannot write {type(v).__name__} as TOML")


def dump_toml(d: Mapping[str, Any]) -> str:
    """TOML text of a scene dict (scalars at the top, then one [table] each)."""
    lines = [f"{k} = {_toml_value(v)}" for k, v in d.items() if not isinstance(v, Mapping)]
    for k, v in d.items():
        if isinstance(v, Mapping):
            lines += ["", f"[{k}]", *(f"{kk} = {_toml_value(vv)}" for kk, vv in v.items())]
    return "\n".join(lines) + "\n"


# --- generated reference -------------------------------------------------------------------------

def _default_text(key: Key) -> str:
    if key.default is REQUIRED:
        return "one of group" if key.group else "**required**"
    if key.default is None:
        return "none"
    if isinstance(key.default, bool):
        return "`true`" if key.default else "`false`"
    if isinstance(key.default, str):
        return f'`"{key.default}"`'
    if isinstance(key.default, tuple):
        return "`" + json.dumps(list(key.default)) + "`"
    if isinstance(key.default, int):
        return f"`{key.default:_}`" if key.default >= 100_000 else f"`{key.default}`"
    return f"`{key.default!r}`"


def reference_markdown() -> str:
    """The key reference of ``scenes/README.md``, generated from :data:`TABLES`."""
    out = ["### Top level", "", "| key | type and range | default | unit | meaning |",
           "|---|---|---|---|---|"]
    out += [f"| `{k.name}` | {k.allowed()} | {_default_text(k)} | | {k.doc} |" for k in TOP_KEYS]
    for tbl in TABLES.values():
        req = "required table" if tbl.required else "optional table"
        out += ["", f"### `[{tbl.name}]` ({req}, `{tbl.cls.__name__}`)", "", tbl.doc, "",
                "| key | type and range | default | unit | meaning |", "|---|---|---|---|---|"]
        for k in tbl.keys:
            doc = k.doc
            if k.when:
                sel, opts = k.when
                doc += f" *(only with {sel} = {' or '.join(show_value(o) for o in opts)})*"
            allowed, doc = (t.replace("|", "\\|") for t in (k.allowed(), doc))
            out.append(f"| `{k.name}` | {allowed} | {_default_text(k)} | {k.unit} | {doc} |")
    return "\n".join(out) + "\n"

