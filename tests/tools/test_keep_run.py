"""tools/keep_run.sh: finished runs and runs in training copied into docs/, in a scratch
copy of the repository layout (the script works relative to its own folder)."""

import json
import shutil
import subprocess
from pathlib import Path

ROOT = Path(__file__).resolve().parents[2]


def _repo(tmp_path: Path) -> Path:
    (tmp_path / "tools").mkdir()
    for name in ("keep_run.sh", "grid_lib.sh"):
        shutil.copy(ROOT / "tools" / name, tmp_path / "tools" / name)
    return tmp_path


def _run(repo: Path, rel: str, steps: int, asked: int, checkpoints: tuple[int, ...] = (),
         finished: bool = True) -> Path:
    run = repo / "runs" / "grid" / rel
    run.mkdir(parents=True)
    (run / "config.json").write_text(json.dumps({"steps": asked}))
    (run / "training_curve.csv").write_text("timesteps,goal_rate\n")
    if finished:
        (run / "policy.json").write_text(json.dumps({"timesteps": steps}))
        (run / "model.safetensors").write_bytes(b"weights")
    for n in checkpoints:
        (run / "checkpoints" / f"ckpt_{n}_steps").mkdir(parents=True)
        (run / "checkpoints" / f"ckpt_{n}_steps" / "state.json").write_text("{}")
    return run


def _keep(repo: Path, *args: str) -> subprocess.CompletedProcess:
    return subprocess.run(["bash", "tools/keep_run.sh", *args], cwd=repo, text=True,
                          capture_output=True)


def test_every_finished_run_is_kept_not_only_the_first(tmp_path):
    repo = _repo(tmp_path)
    _run(repo, "a/circle_crossing/seed_0", 100, 100)
    _run(repo, "b/circle_crossing/seed_0", 100, 100)
    done = _keep(repo, "runs/grid/a/circle_crossing/seed_0", "runs/grid/b/circle_crossing/seed_0")
    assert done.returncode == 0, done.stderr
    for rel in ("a", "b"):
        kept = repo / "docs/grid" / rel / "circle_crossing/seed_0"
        assert (kept / "policy.json").exists() and (kept / "model.safetensors").exists()
    assert done.stdout.count("kept ") == 2


def test_a_run_still_training_is_skipped_and_the_rest_kept(tmp_path):
    repo = _repo(tmp_path)
    _run(repo, "a/random/seed_0", 40, 100)  # resumed to a longer budget: not finished
    _run(repo, "b/random/seed_0", 100, 100)
    done = _keep(repo, "runs/grid/a/random/seed_0", "runs/grid/b/random/seed_0")
    assert done.returncode == 0, done.stderr
    assert "skip runs/grid/a/random/seed_0" in done.stderr
    assert not (repo / "docs/grid/a").exists()
    assert (repo / "docs/grid/b/random/seed_0/policy.json").exists()


def test_partial_keeps_the_newest_checkpoint_and_finishing_supersedes_it(tmp_path):
    repo = _repo(tmp_path)
    run = _run(repo, "a/random/seed_0", 0, 100, checkpoints=(20, 100, 60), finished=False)
    done = _keep(repo, "--partial", "runs/grid/a/random/seed_0")
    assert done.returncode == 0, done.stderr
    partial = repo / "docs/grid_partial/a/random/seed_0"
    assert [p.name for p in (partial / "checkpoints").iterdir()] == ["ckpt_100_steps"]
    assert (partial / "config.json").exists()
    _run(repo, "b/random/seed_0", 0, 100, finished=False)  # no checkpoint yet
    assert "no checkpoint yet" in _keep(repo, "--partial", "runs/grid/b/random/seed_0").stderr
    # the run goes on past its partial copy and finishes: the copy of the earlier point goes
    (run / "policy.json").write_text(json.dumps({"timesteps": 200}))
    (run / "config.json").write_text(json.dumps({"steps": 200}))
    assert _keep(repo, "runs/grid/a/random/seed_0").returncode == 0
    assert not partial.exists()
    assert not (repo / "docs/grid_partial/a").exists()  # nor the folders left empty
    assert (repo / "docs/grid/a/random/seed_0/policy.json").exists()


def test_auto_keeps_each_run_as_what_it_is(tmp_path):
    repo = _repo(tmp_path)
    _run(repo, "a/random/seed_0", 100, 100)
    _run(repo, "a/random/seed_1", 40, 100, checkpoints=(40, 60))  # resumed to a longer budget
    _run(repo, "a/random/seed_2", 0, 100, finished=False)  # started, no checkpoint yet
    done = _keep(repo, "--auto", *(f"runs/grid/a/random/seed_{k}/" for k in range(3)))
    assert done.returncode == 0, done.stderr
    assert (repo / "docs/grid/a/random/seed_0/policy.json").exists()
    assert not (repo / "docs/grid/a/random/seed_1").exists()
    kept = repo / "docs/grid_partial/a/random/seed_1/checkpoints"
    assert [p.name for p in kept.iterdir()] == ["ckpt_60_steps"]
    assert "skip runs/grid/a/random/seed_2: no checkpoint yet" in done.stderr
