"""The one output rule of every command that writes (``docs/runs.md``, "Where commands
write"): a command writes only into a folder it creates or one whose manifest says sinrl
wrote there, adds itself to that manifest, refuses filesystem roots, system folders and home
folders (resolved through links), never replaces a file it did not write, and never writes
into a training run's own folder.

``sinrl train`` keeps its own, stricter manifest (``sinrl-run.json``, :mod:`sinrl.train.runs`);
every other command's folder carries ``sinrl-output.json``: which commands wrote there and
the files each wrote.
"""

from __future__ import annotations

from collections.abc import Sequence
from pathlib import Path

from sinrl.files import make_folder, read_json, write_json

OUTPUT_MANIFEST = "sinrl-output.json"
#: the marker of a training run's folder (:data:`sinrl.train.runs.MANIFEST`)
RUN_MANIFEST = "sinrl-run.json"
#: folders of the operating system no command writes into (nor below, for the first group)
SYSTEM = ("/bin", "/boot", "/dev", "/etc", "/lib", "/lib32", "/lib64", "/proc", "/run",
          "/sbin", "/sys", "/usr", "/var")
#: shared folders no command writes into directly (a folder of one's own below is fine)
SHARED = ("/tmp", "/opt", "/srv", "/mnt", "/media", "/home")


def refuse_special(path: str | Path, what: str = "output folder") -> Path:
    """``path`` resolved (links followed); ``ValueError`` for a filesystem root, a home
    folder, a system folder or anything below one, or a shared folder itself."""
    target = Path(path).expanduser().resolve()
    if target == Path(target.anchor) or target == Path.home().resolve():
        raise ValueError(f"refusing {path} as the {what}: a filesystem root or a home folder; "
                         "give a folder of its own, e.g. runs/NAME")
    for system in SYSTEM:
        if target == Path(system) or Path(system) in target.parents:
            raise ValueError(f"refusing {path} as the {what}: {system} is a system folder")
    if str(target) in SHARED:
        raise ValueError(f"refusing {path} as the {what}: {target} is shared by everyone; "
                         f"give a folder of its own below it, e.g. {target}/NAME")
    return target


def read_output_manifest(folder: Path) -> dict[str, list[str]]:
    """``{command: files}`` of a folder's manifest (empty without a readable one)."""
    try:
        data = read_json(folder / OUTPUT_MANIFEST)
    except ValueError:
        return {}
    written = data.get("written") if isinstance(data, dict) else None
    if not isinstance(written, dict):
        return {}
    return {str(k): [str(f) for f in v] for k, v in written.items() if isinstance(v, list)}


def output_folder(path: str | Path, command: str, files: Sequence[str] | None,
                  force: bool = False) -> Path:
    """``path`` ready for ``command`` to write ``files`` (names relative to it; ``None``: the
    command owns the whole folder, as ``report`` and ``tune`` do), or a ``ValueError`` saying
    why not.

    A missing folder is created. An existing one is used when it is empty or its manifest
    says sinrl wrote there; a file about to be written that exists must be listed in the
    manifest (``command``'s own files are replaced; another command's only with ``force``).
    A training run's folder is refused: an evaluation of a run goes to ``RUN/eval/NAME``.
    """
    refuse_special(path)
    folder = Path(path)
    if folder.exists() and not folder.is_dir():
        raise ValueError(f"{folder} is a file, not a folder; give a folder for the output")
    if (folder / RUN_MANIFEST).exists() or (folder / "policy.json").exists():
        raise ValueError(f"{folder} is a training run's folder; its files are the run's own. "
                         f"Write the {command} output to a folder of its own, e.g. "
                         f"{folder / 'eval' / command}")
    written = read_output_manifest(folder) if folder.is_dir() else {}
    if folder.is_dir() and not written and _written_before_manifests(folder, command):
        written = {command: sorted(p.name for p in folder.iterdir())}
    if folder.is_dir() and not written:
        present = sorted(p.name for p in folder.iterdir())
        if present:
            raise ValueError(f"{folder} holds files sinrl did not write ({', '.join(present[:5])}"
                             f"{', ...' if len(present) > 5 else ''}); give a new or empty "
                             "folder")
    if files is None:
        if written and command not in written and not force:
            raise ValueError(f"{folder} holds the output of 'sinrl {next(iter(written))}'; "
                             f"pass --force to write the {command} output there too, or "
                             "choose another --out")
        files = []
    for name in files:
        target = folder / name
        if not (target.exists() or target.is_symlink()):
            continue
        owners = [c for c, fs in written.items() if name in fs]
        if not owners:
            raise ValueError(f"{target} was not written by sinrl; refusing to replace it "
                             "(move it away or choose another --out)")
        if command not in owners and not force:
            raise ValueError(f"{target} was written by 'sinrl {owners[0]}'; pass --force to "
                             f"replace it with the {command} output")
    make_folder(folder)
    written[command] = sorted(set(written.get(command, [])) | set(files))
    write_json(folder / OUTPUT_MANIFEST, {"written": written})
    return folder


#: the file (and the key it holds) by which a folder written before manifests existed shows
#: which command wrote it: such a folder is adopted as that command's
SIGNATURES = {"eval": ("config.json", "command"), "energy": ("energy.json", "devices"),
              "report": ("report.json", "runs"), "tune": ("best.json", None),
              "demo": ("results.md", None)}


def _written_before_manifests(folder: Path, command: str) -> bool:
    name, key = SIGNATURES.get(command, (None, None))
    if name is None or not (folder / name).is_file() or (folder / name).is_symlink():
        return False
    if key is None:
        return True
    try:
        data = read_json(folder / name)
    except ValueError:
        return False
    if not isinstance(data, dict) or key not in data:
        return False
    return key != "command" or data["command"] == command


def output_file(path: str | Path, force: bool = False) -> Path:
    """``path`` ready to be written as a single file: its folder made, an existing file only
    replaced with ``force``."""
    path = Path(path)
    refuse_special(path.parent, "output file's folder")
    if path.is_dir():
        raise ValueError(f"{path} is a folder; give a file name")
    if (path.parent / RUN_MANIFEST).exists() or (path.parent / "policy.json").exists():
        raise ValueError(f"{path.parent} is a training run's folder; its files are the run's "
                         f"own. Write {path.name} to a folder of its own, e.g. "
                         f"{path.parent / 'export' / path.name}")
    if (path.exists() or path.is_symlink()) and not force:
        raise ValueError(f"{path} exists; pass --force to replace it")
    make_folder(path.parent)
    return path
