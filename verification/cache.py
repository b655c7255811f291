"""On-disk cache of case results, keyed by the case's inputs hash.

``<cache_dir>/<hash>/`` holds ``record.json`` (the results.json record), ``meta.json``
(case id, tier, when it was computed) and the ``tables/`` and ``figures/`` the case wrote.
The default ``.cache/verify/`` is ignored by git. Entries are written into a temporary
sibling and renamed into place, so a killed run leaves either a whole entry or none.
"""

from __future__ import annotations

import json
import os
import shutil
from dataclasses import dataclass
from pathlib import Path
from typing import Any


@dataclass(frozen=True)
class CacheEntry:
    key: str
    folder: Path
    record: dict[str, Any]
    meta: dict[str, Any]


class ResultCache:
    def __init__(self, root: Path | str) -> None:
        self.root = Path(root)

    def _folder(self, key: str) -> Path:
        return self.root / key

    def get(self, key: str) -> CacheEntry | None:
        """The stored entry for ``key``, or None (missing or unreadable: treated as a miss)."""
        folder = self._folder(key)
        try:
            record = json.loads((folder / "record.json").read_text())
            meta = json.loads((folder / "meta.json").read_text())
        except (OSError, ValueError):
            return None
        # An entry whose files went missing is a miss, not a report with holes.
        for rel in (*record.get("tables", []), *record.get("figures", [])):
            if not (folder / rel).is_file():
                return None
        return CacheEntry(key, folder, record, meta)

    def put(self, key: str, record: dict[str, Any], meta: dict[str, Any],
            files_dir: Path) -> CacheEntry:
        """Store ``record`` with the files it lists (relative to ``files_dir``)."""
        self.root.mkdir(parents=True, exist_ok=True)
        tmp = self.root / f".{key}.tmp-{os.getpid()}"
        if tmp.exists():
            shutil.rmtree(tmp)
        tmp.mkdir()
        try:
            for rel in (*record.get("tables", []), *record.get("figures", [])):
                src = files_dir / rel
                if src.is_file():
                    dst = tmp / rel
                    dst.parent.mkdir(parents=True, exist_ok=True)
                    shutil.copy2(src, dst)
            (tmp / "record.json").write_text(json.dumps(record, indent=2, default=repr))
            (tmp / "meta.json").write_text(json.dumps(meta, indent=2, default=repr))
            final = self._folder(key)
            if final.exists():
                shutil.rmtree(final)
            os.replace(tmp, final)
        except BaseException:
            shutil.rmtree(tmp, ignore_errors=True)
            raise
        return CacheEntry(key, final, record, meta)
