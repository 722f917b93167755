"""Run folders are owned: a manifest, a lock, --force that deletes only sinrl's own files."""

import os
import subprocess
import sys
import textwrap
from pathlib import Path

import pytest

from sinrl.train.runs import LOCK, MANIFEST, read_manifest, run_folder


def foreign_folder(root: Path) -> Path:
    """Someone else's files under the names of run files, and no manifest."""
    folder = root / "theirs"
    (folder / "checkpoints").mkdir(parents=True)
    (folder / "checkpoints" / "other_model.ckpt").write_text("weights")
    (folder / "tb").mkdir()
    (folder / "tb" / "events.out").write_text("events")
    (folder / "config.json").write_text('{"mine": true}')
    return folder


def test_force_refuses_files_sinrl_did_not_write(tmp_path):
    folder = foreign_folder(tmp_path)
    with pytest.raises(ValueError, match="manifest .* does not list"):
        with run_folder(folder, force=True):
            pass
    assert (folder / "checkpoints" / "other_model.ckpt").read_text() == "weights"
    assert (folder / "tb" / "events.out").exists()
    assert (folder / "config.json").read_text() == '{"mine": true}'


def test_a_new_run_claims_only_what_it_creates(tmp_path):
    folder = tmp_path / "run"
    folder.mkdir()
    (folder / "notes.txt").write_text("mine")
    with run_folder(folder) as out:
        (out / "config.json").write_text("{}")
        (out / "checkpoints").mkdir()
    assert "config.json" in read_manifest(folder) and "notes.txt" not in read_manifest(folder)
    with run_folder(folder, force=True):
        assert not (folder / "config.json").exists() and not (folder / "checkpoints").exists()
    assert (folder / "notes.txt").read_text() == "mine"


def test_force_removes_a_symlink_without_following_it(tmp_path):
    keep = tmp_path / "elsewhere"
    keep.mkdir()
    (keep / "precious").write_text("x")
    folder = tmp_path / "run"
    with run_folder(folder):
        (folder / "checkpoints").symlink_to(keep, target_is_directory=True)
    with run_folder(folder, force=True):
        assert not (folder / "checkpoints").exists()
    assert (keep / "precious").read_text() == "x"


@pytest.mark.parametrize("where", ["~", "/"])
def test_home_and_root_are_refused(where):
    with pytest.raises(ValueError, match="a filesystem root or a home folder"):
        with run_folder(Path(where).expanduser(), force=True):
            pass


def test_a_live_folder_is_locked(tmp_path):
    folder = tmp_path / "run"
    with run_folder(folder):
        for kwargs in ({}, {"resume": True}, {"force": True}):
            with pytest.raises(ValueError, match="in use by another sinrl process"):
                with run_folder(folder, **kwargs):
                    pass
    with run_folder(folder, resume=True):  # released at the end of the block
        pass


def test_the_lock_dies_with_its_process(tmp_path):
    folder = tmp_path / "run"
    code = textwrap.dedent(f"""
        import os, signal
        from sinrl.train.runs import run_folder
        with run_folder({str(folder)!r}):
            print("locked", flush=True)
            os.kill(os.getpid(), signal.SIGKILL)
    """)
    proc = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True)
    assert "locked" in proc.stdout and proc.returncode == -9
    assert (folder / LOCK).exists() and (folder / MANIFEST).exists()
    with run_folder(folder, resume=True):
        pass


def test_leftover_temporary_files_are_cleaned(tmp_path):
    folder = tmp_path / "run"
    (folder / "checkpoints").mkdir(parents=True)
    torn = [folder / ".config.json.abc.json.tmp", folder / "checkpoints" / ".x.safetensors.tmp"]
    for path in torn:
        path.write_text("half")
    (folder / ".user.tmp.keep").write_text("not ours")
    with run_folder(folder, resume=True):
        assert not any(p.exists() for p in torn)
    assert (folder / ".user.tmp.keep").exists()
    assert os.listdir(folder)
