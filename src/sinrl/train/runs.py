"""Run folders: what one holds, how a new run may use one, the versions it records, seeds."""

from __future__ import annotations

import fcntl
import os
import platform
import re
import shutil
from collections.abc import Iterator
from contextlib import contextmanager
from pathlib import Path

import gymnasium
import numba
import numpy as np
import stable_baselines3
import torch

from sinrl._version import __version__
from sinrl.configs import MAX_SEED
from sinrl.files import make_folder, read_json, write_json
from sinrl.outputs import refuse_special


def versions() -> dict[str, str]:
    return {"sinrl": __version__, "torch": torch.__version__, "numpy": np.__version__,
            "numba": numba.__version__, "gymnasium": gymnasium.__version__,
            "stable_baselines3": stable_baselines3.__version__,
            "python": platform.python_version()}


def machine() -> str:
    """This machine in a few words: the CPU's model name (Linux) or architecture, and the
    cores this process may use."""
    name = platform.processor() or platform.machine()
    try:
        for line in Path("/proc/cpuinfo").read_text().splitlines():
            if line.startswith("model name"):
                name = line.split(":", 1)[1].strip()
                break
    except OSError:
        pass
    cores = len(os.sched_getaffinity(0)) if hasattr(os, "sched_getaffinity") else os.cpu_count()
    return f"{name}, {cores} cores"


#: the most seeds one command trains
MAX_SEEDS = 10_000


def parse_seeds(text: str) -> list[int]:
    """``"3"`` -> [3]; ``"0-9"`` -> [0..9]; ``"1,4,7"`` -> [1, 4, 7]."""
    seeds: list[int] = []
    for part in text.split(","):
        m = re.fullmatch(r"\s*(\d+)\s*(?:-\s*(\d+)\s*)?", part)
        if not m:
            raise ValueError(f"bad seed list {text!r}; use e.g. 3, 0-9 or 1,4,7")
        lo, hi = int(m.group(1)), int(m.group(2) or m.group(1))
        if hi < lo:
            raise ValueError(f"bad seed range {part!r}: end before start")
        if hi >= MAX_SEED or len(seeds) + hi - lo + 1 > MAX_SEEDS:
            raise ValueError(f"bad seed list {text!r}: seeds are integers in [0, {MAX_SEED}), "
                             f"at most {MAX_SEEDS:,} of them")
        seeds.extend(range(lo, hi + 1))
    return seeds


#: what a run folder holds (``--force`` deletes these, and only where the manifest says the
#: run created them)
RUN_FILES = ("config.json", "training_curve.csv", "validation.csv", "imitation.csv",
             "policy.json", "model.safetensors", "checkpoints", "imitation", "tb", "eval_cache")
#: the marker of a folder sinrl owns: the run files it created there (``docs/runs.md``)
MANIFEST = "sinrl-run.json"
#: held (``fcntl.flock``) by the process training in the folder; the OS releases it when that
#: process ends, however it ends
LOCK = ".sinrl.lock"


@contextmanager
def run_folder(out: str | Path, resume: bool = False, force: bool = False) -> Iterator[Path]:
    """``out`` ready for a run, locked for as long as the block runs.

    Created if missing. A folder that already holds run files is continued with ``resume``,
    started over with ``force`` -- which deletes only the run files its manifest says sinrl
    created, never following a symbolic link -- and refused otherwise. Home folders and
    filesystem roots are refused; so is a folder another sinrl process is training in.
    Temporary files a killed writer left behind are removed.
    """
    out = Path(out)
    _refuse_special(out)
    make_folder(out, "run folder")
    with _locked(out):
        found = [name for name in RUN_FILES if _exists(out / name)]
        owned = read_manifest(out)
        if found and not resume:
            if not force:
                raise ValueError(
                    f"{out} already holds a run ({', '.join(found)}); pass --resume to continue "
                    "it or --force to start over (only the files sinrl created there are "
                    "deleted)")
            foreign = [name for name in found if name not in owned]
            if foreign:
                raise ValueError(
                    f"--force refused: {out} holds {', '.join(foreign)}, which its manifest "
                    f"({MANIFEST}) does not list as written by sinrl; move them away or "
                    "choose another --out")
            for name in found:
                _remove(out / name)
            found = []
        _clean_temporary(out)
        claimed = sorted(set(owned) | (set(RUN_FILES) - set(found)))
        write_json(out / MANIFEST, {"sinrl": __version__, "files": claimed,
                                    "starts": starts(out) + 1})
        yield out


def starts(out: Path) -> int:
    """How often a training started in ``out`` (its manifest's count; a manifest from
    before the count: 1; none: 0)."""
    try:
        data = read_json(out / MANIFEST)
    except ValueError:
        return 0
    count = data.get("starts", 1) if isinstance(data, dict) else 1
    return count if isinstance(count, int) and not isinstance(count, bool) else 1


def read_manifest(out: Path) -> list[str]:
    """The run files the manifest of ``out`` lists (none without a readable manifest)."""
    try:
        data = read_json(out / MANIFEST)
    except ValueError:
        return []
    files = data.get("files") if isinstance(data, dict) else None
    return [f for f in files if f in RUN_FILES] if isinstance(files, list) else []


def _exists(path: Path) -> bool:
    return path.exists() or path.is_symlink()


def _remove(path: Path) -> None:
    """Delete a run file or folder; a symbolic link is removed, never followed."""
    if path.is_symlink() or not path.is_dir():
        path.unlink()
    else:
        shutil.rmtree(path)


def _refuse_special(out: Path) -> None:
    refuse_special(out, "run folder")


@contextmanager
def _locked(out: Path) -> Iterator[None]:
    path = out / LOCK
    try:
        fd = os.open(path, os.O_RDWR | os.O_CREAT, 0o644)
    except OSError as err:
        raise ValueError(f"cannot lock the run folder {out}: {err.strerror or err}") from err
    try:
        try:
            fcntl.flock(fd, fcntl.LOCK_EX | fcntl.LOCK_NB)
        except BlockingIOError:
            holder = os.pread(fd, 32, 0).decode(errors="replace").strip() or "?"
            raise ValueError(f"{out} is in use by another sinrl process (pid {holder}); wait "
                             "for it to end, or choose another --out") from None
        os.ftruncate(fd, 0)
        os.pwrite(fd, f"{os.getpid()}\n".encode(), 0)
        yield
    finally:
        os.close(fd)  # releases the lock


def _clean_temporary(out: Path) -> None:
    """Remove the ``.NAME.*.tmp`` files of :func:`sinrl.files.replacing` in ``out`` and in
    the run's own subfolders (symbolic links are not followed)."""
    roots = [out] + [out / d for d in RUN_FILES if (out / d).is_dir()
                     and not (out / d).is_symlink()]
    for i, root in enumerate(roots):
        for folder, dirs, files in os.walk(root):
            if i == 0:
                dirs.clear()  # the folder itself: its own files only
            for name in files:
                path = Path(folder) / name
                if name.startswith(".") and name.endswith(".tmp") and not path.is_symlink():
                    path.unlink(missing_ok=True)
            for name in list(dirs):  # a checkpoint that was being written
                path = Path(folder) / name
                if name.startswith(".tmp_ckpt_") and not path.is_symlink():
                    shutil.rmtree(path, ignore_errors=True)
                    dirs.remove(name)
