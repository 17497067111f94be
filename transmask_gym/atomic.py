"""Writing result files atomically: a temporary file in the same directory, then a rename.

- :func:`atomic_write_text`: text to a file.
- :func:`atomic_write_json`: a JSON document (indented, keys in insertion order) to a file.
- :func:`atomic_path`: a context manager yielding a temporary path that is renamed on success.

A reader never sees a half-written file: it sees the old file or the new one.

Example:
    >>> import json, tempfile, pathlib
    >>> path = pathlib.Path(tempfile.mkdtemp()) / "result.json"
    >>> atomic_write_json(path, {"b": 1, "a": [1.5]})
    >>> json.loads(path.read_text())
    {'b': 1, 'a': [1.5]}
"""

from __future__ import annotations

import contextlib
import json
import os
import tempfile
from collections.abc import Iterator
from pathlib import Path
from typing import Any

__all__ = ["atomic_path", "atomic_write_json", "atomic_write_text"]


@contextlib.contextmanager
def atomic_path(path: Path | str) -> Iterator[Path]:
    """Yields a temporary path next to ``path``; renames it onto ``path`` if the block succeeds."""
    target = Path(path)
    target.parent.mkdir(parents=True, exist_ok=True)
    handle, name = tempfile.mkstemp(prefix=f".{target.name}.", suffix=".tmp", dir=target.parent)
    os.close(handle)
    temporary = Path(name)
    # mkstemp creates the file readable by its owner only; give it the usual umask mode.
    umask = os.umask(0)
    os.umask(umask)
    temporary.chmod(0o666 & ~umask)
    try:
        yield temporary
        os.replace(temporary, target)
    finally:
        temporary.unlink(missing_ok=True)


def atomic_write_text(path: Path | str, text: str) -> None:
    """Writes ``text`` to ``path`` atomically."""
    with atomic_path(path) as temporary:
        temporary.write_text(text)


def atomic_write_json(path: Path | str, data: Any) -> None:
    """Writes ``data`` as indented JSON to ``path`` atomically (key order kept: group order)."""
    atomic_write_text(path, json.dumps(data, indent=2) + "\n")
