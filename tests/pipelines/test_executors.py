"""The grid on Ray: the same results as the local executor; a task whose worker dies is
retried and resumes from its checkpoint."""

from __future__ import annotations

import json
import subprocess
import threading
import time

import pytest

from sinrl.cli import main
from sinrl.pipelines.executors import Job, execute, run_ray

pytest.importorskip("ray")

TINY = {"ppo": {"n_steps": 32, "batch_size": 64, "n_envs": 4},
        "imitation": {"episodes": 4, "epochs": 1, "dagger_episodes": 2, "dagger_epochs": 1}}


def test_reproduce_on_ray_reports_what_the_local_executor_reports(tmp_path):
    for executor in ("local", "ray"):
        assert main(["reproduce", "--budget", "smoke", "--out", str(tmp_path / executor),
                     "--executor", executor, "--no-progress"]) == 0
        assert (tmp_path / executor / "report" / "report.md").exists()
        assert len(list((tmp_path / executor / "runs").rglob("policy.json"))) == 12
    local, ray = ((tmp_path / e / "report" / "results.csv").read_text()
                  for e in ("local", "ray"))
    assert local == ray
    # finished runs are skipped on a restart: nothing is trained again
    before = (tmp_path / "ray" / "runs").rglob("model.safetensors")
    stamps = {p: p.stat().st_mtime_ns for p in before}
    assert main(["reproduce", "--budget", "smoke", "--out", str(tmp_path / "ray"),
                 "--executor", "ray", "--no-progress"]) == 0
    assert all(p.stat().st_mtime_ns == t for p, t in stamps.items())


def test_a_task_whose_worker_dies_is_retried_and_resumes(tmp_path):
    job = Job("spiking-ppo-sd", "circle_crossing", 0, 16_384, tmp_path / "run", TINY,
              checkpoint_every=512)
    thread = threading.Thread(target=run_ray, args=([job],), kwargs={"max_retries": 2})
    thread.start()
    deadline = time.monotonic() + 300
    while not list((tmp_path / "run" / "checkpoints").glob("ckpt_*")):
        assert time.monotonic() < deadline, "no checkpoint appeared"
        time.sleep(0.2)
    killed = subprocess.run(["pkill", "-9", "-f", "ray::run_job"], check=False)
    assert killed.returncode == 0, "no Ray worker was running the task"
    thread.join(timeout=600)
    spec = json.loads((tmp_path / "run" / "policy.json").read_text())
    assert spec["timesteps"] >= 16_384


def test_an_unknown_executor_lists_the_valid_ones():
    with pytest.raises(ValueError, match="unknown executor 'slurm'; valid: local, ray"):
        execute([], "slurm")
