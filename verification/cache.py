"""On-disk cache of case results, keyed by the case's inputs hash.

``<cache_dir>/<hash>/`` holds ``record.json`` (the results.json record), ``meta.json``
(case id, tier, when and at which commit it was computed, the inputs, and the sha256 of
every stored file under ``files``) and the ``tables/`` and ``figures/`` the case wrote.
The default ``.cache/verify/`` is ignored by git. Entries are written into a temporary
sibling and renamed into place, so a killed run leaves either a whole entry or none.

An entry is only trusted when every file its record lists is there with the recorded
hash: a truncated figure or an emptied table is damage, and damage is a miss
(:meth:`ResultCache.lookup` says what is wrong, so the builder can say it too).
"""

from __future__ import annotations

import hashlib
import json
import os
import shutil
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from core.atomic import write_bytes, write_json, write_text


@dataclass(frozen=True)
class CacheEntry:
    key: str
    folder: Path
    record: dict[str, Any]
    meta: dict[str, Any]


def sha256_file(path: Path) -> str:
    return hashlib.sha256(path.read_bytes()).hexdigest()


def listed_files(record: dict[str, Any]) -> list[str]:
    """The files a record says the case wrote (relative paths), tables first."""
    return [*record.get("tables", []), *record.get("figures", [])]


def file_problems(folder: Path, rels: list[str], hashes: dict[str, str] | None) -> list[str]:
    """What is wrong with the files ``rels`` under ``folder`` against recorded ``hashes``
    (``"figures/a.png: hash mismatch"``, ``": missing"``); empty when all are intact."""
    if hashes is None:
        return ["no content hashes recorded"]
    problems = []
    for rel in rels:
        path = folder / rel
        if not path.is_file():
            problems.append(f"{rel}: missing")
        elif rel not in hashes:
            problems.append(f"{rel}: no recorded hash")
        elif sha256_file(path) != hashes[rel]:
            problems.append(f"{rel}: hash mismatch")
    return problems


def _json_default(x: Any) -> Any:
    return x.tolist() if hasattr(x, "tolist") else repr(x)


class ResultCache:
    def __init__(self, root: Path | str) -> None:
        self.root = Path(root)

    def _folder(self, key: str) -> Path:
        return self.root / key

    def lookup(self, key: str) -> tuple[CacheEntry | None, str | None]:
        """``(entry, None)`` for an intact entry, ``(None, None)`` when there is none, and
        ``(None, problem)`` for a damaged one (unreadable JSON, a missing file, a file whose
        content is not what was stored, or no recorded hashes: an entry from before they
        existed cannot be checked)."""
        folder = self._folder(key)
        if not folder.is_dir():
            return None, None
        try:
            record = json.loads((folder / "record.json").read_text())
            meta = json.loads((folder / "meta.json").read_text())
        except (OSError, ValueError) as exc:
            return None, f"unreadable record.json or meta.json ({type(exc).__name__})"
        if not isinstance(meta.get("files"), dict):
            return None, "no content hashes recorded (an older cache entry)"
        problems = file_problems(folder, listed_files(record), meta["files"])
        if problems:
            return None, "; ".join(problems)
        return CacheEntry(key, folder, record, meta), None

    def get(self, key: str) -> CacheEntry | None:
        """The stored entry for ``key``, or None (missing or damaged: treated as a miss)."""
        return self.lookup(key)[0]

    def put(self, key: str, record: dict[str, Any], meta: dict[str, Any],
            files_dir: Path) -> CacheEntry:
        """Store ``record`` with the files it lists (relative to ``files_dir``); ``meta``
        gains ``files``, the sha256 of each file stored."""
        self.root.mkdir(parents=True, exist_ok=True)
        tmp = self.root / f".{key}.tmp-{os.getpid()}"
        if tmp.exists():
            shutil.rmtree(tmp)
        tmp.mkdir()
        meta = dict(meta, files={})
        try:
            for rel in listed_files(record):
                src = files_dir / rel
                if src.is_file():  # a listed file the case never wrote makes the entry a miss
                    data = src.read_bytes()
                    write_bytes(tmp / rel, data)
                    meta["files"][rel] = hashlib.sha256(data).hexdigest()
            # not write_json: its sorted keys would lose the order the case checked its
            # criteria and recorded its metrics in, which the report shows
            write_text(tmp / "record.json",
                       json.dumps(record, indent=2, default=_json_default) + "\n")
            write_json(tmp / "meta.json", meta, default=_json_default)
            final = self._folder(key)
            if final.exists():
                shutil.rmtree(final)
            os.replace(tmp, final)
        except BaseException:
            shutil.rmtree(tmp, ignore_errors=True)
            raise
        return CacheEntry(key, final, record, meta)
