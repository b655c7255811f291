"""Atomic file writes: a reader (or a run killed half-way) sees the old file or the new one,
never a part of it.

Every file the suite writes goes through here. The content goes to a temporary sibling (same
folder, so the same file system), is flushed and fsynced, and is renamed over the target
with ``os.replace`` (atomic on POSIX and Windows); the folder is fsynced too where the
platform allows it, so the rename itself survives a power cut. On any error the temporary
file is removed and the target is left as it was.

``atomic_path(target)`` is the general form, for writers that want a path of their own
(``np.savez``, a VTK writer): write to the yielded path, and on a normal exit of the
``with`` block it replaces the target.
"""

from __future__ import annotations

import contextlib
import json
import os
import time
from collections.abc import Callable, Iterator
from pathlib import Path
from typing import Any


def fsync_folder(folder: Path) -> None:
    """Make a rename inside ``folder`` durable (no-op where folders cannot be opened)."""
    try:
        fd = os.open(folder, os.O_RDONLY)
    except OSError:  # e.g. Windows: folders cannot be opened
        return
    try:
        os.fsync(fd)
    except OSError:
        pass
    finally:
        os.close(fd)


def _fsync_file(path: Path) -> None:
    fd = os.open(path, os.O_RDONLY)
    try:
        os.fsync(fd)
    finally:
        os.close(fd)


def temporary_sibling(path: Path, suffix: str = "") -> Path:
    """A fresh name beside ``path`` (hidden, unique per process and call). ``suffix``: for
    writers that insist on an extension (``np.savez`` appends ``.npz`` otherwise)."""
    return path.with_name(f".{path.name}.{os.getpid()}.{time.monotonic_ns()}.tmp{suffix}")


@contextlib.contextmanager
def atomic_path(path: Path | str, suffix: str = "") -> Iterator[Path]:
    """Yield a temporary path; when the block ends normally, fsync it and move it over
    ``path`` (creating ``path``'s folder first). On an exception nothing is replaced."""
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    tmp = temporary_sibling(path, suffix)
    try:
        yield tmp
        _fsync_file(tmp)
        os.replace(tmp, path)
    except BaseException:
        with contextlib.suppress(OSError):
            tmp.unlink()
        raise
    fsync_folder(path.parent)


def write_bytes(path: Path | str, data: bytes) -> Path:
    path = Path(path)
    with atomic_path(path) as tmp, open(tmp, "wb") as fh:
        fh.write(data)
    return path


def write_text(path: Path | str, text: str) -> Path:
    """Write ``text`` (UTF-8, newlines as given) atomically; return the path."""
    return write_bytes(path, text.encode("utf-8"))


def write_json(path: Path | str, obj: Any, *, indent: int | None = 2,
               default: Callable[[Any], Any] | None = None) -> Path:
    """``obj`` as JSON (sorted keys, a final newline), atomically. It is serialized before
    anything is opened, so a value that is not JSON-able leaves no file behind."""
    text = json.dumps(obj, indent=indent, sort_keys=True, default=default) + "\n"
    return write_text(path, text)
