"""Writing results safely: folders that fail with a one-line error, and atomic writes.

Every JSON, CSV and text result is written to a temporary file beside its target and moved
over it with :func:`os.replace` (atomic on POSIX), so a run killed mid-write leaves either
the old file or the new one, never a torn one.
"""

from __future__ import annotations

import csv
import io
import json
import os
import tempfile
from collections.abc import Iterator, Sequence
from contextlib import contextmanager
from pathlib import Path
from typing import Any


def make_folder(path: str | Path, what: str = "output folder") -> Path:
    """``path`` as a folder (created with its parents), or a ``ValueError`` naming it."""
    path = Path(path)
    try:
        path.mkdir(parents=True, exist_ok=True)
    except OSError as err:
        raise ValueError(f"cannot create the {what} {path}: {err.strerror or err}") from err
    return path


@contextmanager
def replacing(path: str | Path) -> Iterator[Path]:
    """A temporary path beside ``path`` to write to; moved over ``path`` when the block ends
    without an error, deleted otherwise."""
    path = Path(path)
    try:
        fd, tmp = tempfile.mkstemp(dir=path.parent, prefix=f".{path.name}.",
                                   suffix=path.suffix + ".tmp")
    except OSError as err:  # name the file the caller asked for, not the temporary one
        raise OSError(err.errno, f"cannot write {path}: {err.strerror}", str(path)) from err
    os.close(fd)
    try:
        yield Path(tmp)
        os.replace(tmp, path)
    except BaseException:
        Path(tmp).unlink(missing_ok=True)
        raise


def write_text(path: str | Path, text: str) -> Path:
    """Write ``text`` to ``path`` atomically (temporary file + ``os.replace``)."""
    with replacing(path) as tmp:
        with tmp.open("w") as f:
            f.write(text)
            f.flush()
            os.fsync(f.fileno())
    return Path(path)


def csv_text(rows: Sequence[Sequence[Any]]) -> str:
    """Rows as CSV text."""
    buffer = io.StringIO()
    csv.writer(buffer).writerows(rows)
    return buffer.getvalue()


def append_line(path: str | Path, text: str) -> None:
    """Append one line to ``path`` with a single ``write`` (a kill leaves whole lines)."""
    fd = os.open(path, os.O_WRONLY | os.O_APPEND | os.O_CREAT, 0o644)
    try:
        os.write(fd, text.encode())
    finally:
        os.close(fd)


def write_json(path: str | Path, data: Any) -> Path:
    """Write ``data`` as indented JSON to ``path`` atomically."""
    return write_text(path, json.dumps(data, indent=1))
