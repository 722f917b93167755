"""tools/keep_grid.sh: every run of runs/grid kept as what it is, this checkout's trainings
paused around the copy and continued after, other checkouts' trainings left alone."""

import shutil
import subprocess
import sys
import time
from pathlib import Path

from tests.tools.test_keep_run import ROOT, _run

# keep_run.sh stand-in: records the state letter (R/S running or sleeping, T stopped) of the
# processes $MINE and $THEIRS while it runs. A stopped process shows T only once it has been
# scheduled to take the signal, so it waits up to 10 s for $MINE to show it.
RECORDING_KEEP = """#!/usr/bin/env bash
state() { awk '{print $3}' /proc/$1/stat; }
for _ in $(seq 100); do [ "$(state $MINE)" = T ] && break; sleep 0.1; done
{ state $MINE; state $THEIRS; } >> states.txt
"""


def _repo(tmp_path: Path, name: str, keep_run: str | None = None) -> Path:
    repo = tmp_path / name
    (repo / "tools").mkdir(parents=True)
    for script in ("keep_grid.sh", "keep_run.sh", "grid_lib.sh"):
        shutil.copy(ROOT / "tools" / script, repo / "tools" / script)
    if keep_run is not None:
        (repo / "tools" / "keep_run.sh").write_text(keep_run)
    return repo


def _training(cwd: Path) -> subprocess.Popen:
    """A process that looks like a training (`sinrl.cli train` on its command line)."""
    return subprocess.Popen([sys.executable, "-c", "import time; time.sleep(60)", "sinrl.cli",
                             "train"], cwd=cwd)


def _state(pid: int) -> str:
    return Path(f"/proc/{pid}/stat").read_text().rsplit(")", 1)[1].split()[0]


def test_once_keeps_finished_runs_and_runs_in_training(tmp_path):
    repo = _repo(tmp_path, "repo")
    _run(repo, "a/random/seed_0", 100, 100)
    _run(repo, "a/random/seed_1", 40, 100, checkpoints=(20, 40))
    done = subprocess.run(["bash", "tools/keep_grid.sh"], cwd=repo, text=True,
                          capture_output=True)
    assert done.returncode == 0, done.stderr
    assert (repo / "docs/grid/a/random/seed_0/model.safetensors").exists()
    kept = repo / "docs/grid_partial/a/random/seed_1/checkpoints"
    assert [p.name for p in kept.iterdir()] == ["ckpt_40_steps"]


def test_trainings_of_this_checkout_are_paused_during_the_copy_only(tmp_path):
    repo = _repo(tmp_path, "repo", RECORDING_KEEP)
    other = _repo(tmp_path, "other")
    _run(repo, "a/random/seed_0", 100, 100)
    mine, theirs = _training(repo), _training(other)
    try:
        time.sleep(0.3)
        done = subprocess.run(["bash", "tools/keep_grid.sh"], cwd=repo, text=True,
                              capture_output=True,
                              env={"MINE": str(mine.pid), "THEIRS": str(theirs.pid),
                                   "PATH": "/usr/bin:/bin"})
        assert done.returncode == 0, done.stderr
        during = (repo / "states.txt").read_text().split()
        assert during[0] == "T" and during[1] != "T"
        assert _state(mine.pid) != "T" and _state(theirs.pid) != "T"
    finally:
        for proc in (mine, theirs):
            proc.kill()
            proc.wait()


def test_a_stopped_keeper_continues_the_trainings(tmp_path):
    slow_keep = "#!/usr/bin/env bash\nsleep 2\n"  # the keeper ends after the copy
    repo = _repo(tmp_path, "repo", slow_keep)
    _run(repo, "a/random/seed_0", 100, 100)
    mine = _training(repo)
    try:
        time.sleep(0.3)
        keeper = subprocess.Popen(["bash", "tools/keep_grid.sh"], cwd=repo)
        for _ in range(100):
            if _state(mine.pid) == "T":
                break
            time.sleep(0.05)
        assert _state(mine.pid) == "T"
        keeper.terminate()
        keeper.wait(timeout=10)
        assert _state(mine.pid) != "T"
    finally:
        mine.kill()
        mine.wait()
