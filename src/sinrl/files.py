"""Writing results safely: folders that fail with a one-line error, and atomic writes.

Every JSON, CSV and text result is written to a temporary file beside its target and moved
over it with :func:`os.replace` (atomic on POSIX), so a run killed mid-write leaves either
the old file or the new one, never a torn one.
"""

from __future__ import annotations

import csv
import hashlib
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


#: the largest JSON file sinrl reads (bytes) and its deepest nesting: far beyond any file
#: sinrl writes (a run config nests 4 deep), near enough that no file can make a reader
#: recurse out of the stack or take minutes
MAX_JSON_BYTES = 64 * 2**20
MAX_JSON_DEPTH = 64


def parse_json(text: str, what: str) -> Any:
    """``text`` parsed as JSON, or a ``ValueError`` naming ``what``: invalid JSON, longer
    than :data:`MAX_JSON_BYTES` or nested deeper than :data:`MAX_JSON_DEPTH`."""
    if len(text) > MAX_JSON_BYTES:
        raise ValueError(f"{what} is larger than {MAX_JSON_BYTES // 2**20} MiB; not a file "
                         "sinrl wrote")
    depth = deepest = 0
    in_string = escaped = False
    for char in text:  # nesting counted before parsing: json's parser recurses
        if in_string:
            if escaped:
                escaped = False
            elif char == "\\":
                escaped = True
            elif char == '"':
                in_string = False
        elif char == '"':
            in_string = True
        elif char in "[{":
            depth += 1
            deepest = max(deepest, depth)
            if deepest > MAX_JSON_DEPTH:
                raise ValueError(f"{what} nests deeper than {MAX_JSON_DEPTH} levels; not a "
                                 "file sinrl wrote")
        elif char in "]}":
            depth -= 1
    try:
        return json.loads(text)
    except (json.JSONDecodeError, RecursionError) as err:
        raise ValueError(f"{what} is not valid JSON: {err}") from err


def read_json(path: str | Path, what: str | None = None) -> Any:
    """The JSON in ``path`` through :func:`parse_json`; an unreadable file is a
    ``ValueError`` too (one error path for every reader of sinrl's files)."""
    path = Path(path)
    what = what or str(path)
    try:
        if path.stat().st_size > MAX_JSON_BYTES:
            raise ValueError(f"{what} is larger than {MAX_JSON_BYTES // 2**20} MiB; not a "
                             "file sinrl wrote")
        text = path.read_text()
    except (OSError, UnicodeDecodeError) as err:
        raise ValueError(f"{what} is unreadable: {err}") from err
    return parse_json(text, what)


def sha256_of(path: str | Path) -> str:
    """The SHA-256 of a file, hex."""
    return hashlib.sha256(Path(path).read_bytes()).hexdigest()
