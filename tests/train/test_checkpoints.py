"""Pickle-free checkpoints: round trip, settings checks, no unpickling, kill -9 safety."""

import json
import os
import pickle
import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest
import torch

from sinrl.train import checkpoints, resolve_config, train_run
from sinrl.train.checkpoints import load_checkpoint, save_checkpoint

SMALL = {"ppo": {"n_steps": 32, "batch_size": 64, "n_envs": 4},
         "imitation": {"episodes": 2, "epochs": 1, "dagger_episodes": 2, "dagger_epochs": 1}}


def test_round_trip_restores_weights_optimizer_and_generators(tmp_path):
    torch.manual_seed(0)
    net = torch.nn.Linear(3, 2)
    opt = torch.optim.Adam(net.parameters(), lr=1e-3)
    net(torch.randn(5, 3)).sum().backward()
    opt.step()
    config = {"algo": "x", "steps": 10}
    path = save_checkpoint(tmp_path, 7, {"net": net}, {"opt": opt}, {"k": [1, 2]}, config,
                           extra={"best": {"w": torch.ones(2)}})
    expected_draw = torch.rand(3)
    assert sorted(p.suffix for p in path.iterdir()) == [".json"] + [".safetensors"] * 4
    other = torch.nn.Linear(3, 2)
    other_opt = torch.optim.Adam(other.parameters(), lr=5.0)
    state, extra = load_checkpoint(path, {"net": other}, {"opt": other_opt},
                                   {**config, "steps": 99}, extra=("best",))
    assert state == {"k": [1, 2]} and torch.equal(extra["best"]["w"], torch.ones(2))
    assert torch.equal(other.weight, net.weight)
    assert other_opt.param_groups[0]["lr"] == 1e-3
    a, b = opt.state_dict()["state"][0], other_opt.state_dict()["state"][0]
    assert torch.equal(a["exp_avg"], b["exp_avg"]) and torch.equal(a["step"], b["step"])
    assert torch.equal(torch.rand(3), expected_draw)  # torch's generator restored
    with pytest.raises(ValueError, match="belongs to other settings"):
        load_checkpoint(path, {"net": other}, {"opt": other_opt}, {"algo": "y", "steps": 10})


def test_only_the_newest_checkpoints_are_kept(tmp_path):
    net = torch.nn.Linear(1, 1)
    for steps in range(1, 6):
        save_checkpoint(tmp_path, steps, {"net": net}, {}, {}, {})
    assert [p.name for p in checkpoints.checkpoints(tmp_path)] == [
        f"ckpt_{s}_steps" for s in (3, 4, 5)]
    assert not list(tmp_path.glob(".tmp_*"))


def test_resume_unpickles_nothing_and_refuses_other_settings(tmp_path, monkeypatch):
    config = resolve_config("spiking-ppo-sd", "circle_crossing", 0, 128, None, "orca", SMALL)
    run = train_run(config, tmp_path / "run", progress=False, checkpoint_every=128)

    def refuse(*args, **kwargs):
        raise AssertionError("a resume unpickled something")

    monkeypatch.setattr(pickle, "loads", refuse)
    monkeypatch.setattr(pickle, "load", refuse)
    monkeypatch.setattr(torch, "load", refuse)
    longer = {**config, "steps": 256}
    train_run(longer, run, resume=True, progress=False, checkpoint_every=128)
    assert json.loads((run / "policy.json").read_text())["timesteps"] == 256
    other = resolve_config("spiking-ppo-sd", "circle_crossing", 3, 512, None, "orca", SMALL)
    with pytest.raises(ValueError, match=r"settings differ .* seed \(0 -> 3\)"):
        train_run(other, run, resume=True, progress=False)
    scenario = resolve_config("spiking-ppo-sd", "random", 0, 512, None, "orca", SMALL)
    with pytest.raises(ValueError, match=r"scenario \('circle_crossing' -> 'random'\)"):
        train_run(scenario, run, resume=True, progress=False)


def test_kill_9_leaves_every_file_readable_and_resumable(tmp_path):
    cfg = tmp_path / "small.json"
    cfg.write_text(json.dumps(SMALL))
    run = tmp_path / "run"
    cmd = [sys.executable, "-m", "sinrl.cli", "train", "--algo", "spiking-ppo-sd",
           "--scenario", "random", "--steps", "100000", "--config", str(cfg), "--out",
           str(run), "--checkpoint-every", "128", "--no-progress"]
    env = {**os.environ, "NUMBA_NUM_THREADS": "1", "OMP_NUM_THREADS": "1"}
    proc = subprocess.Popen(cmd, env=env, stdout=subprocess.DEVNULL, stderr=subprocess.PIPE)
    deadline = time.monotonic() + 120
    while len(checkpoints.checkpoints(run / "checkpoints")) < 2:
        assert proc.poll() is None, proc.stderr.read().decode()
        assert time.monotonic() < deadline, "no checkpoints within 2 minutes"
        time.sleep(0.05)
    os.kill(proc.pid, signal.SIGKILL)
    proc.wait()
    json.loads((run / "config.json").read_text())
    rows = (run / "training_curve.csv").read_text().splitlines()
    assert all(len(r.split(",")) == len(rows[0].split(",")) for r in rows)
    kept = checkpoints.latest(run / "checkpoints")
    for path in kept.iterdir():
        assert path.suffix in (".json", ".safetensors")
    config = json.loads((run / "config.json").read_text())
    done = int(kept.name.split("_")[1])
    train_run({**config, "steps": done + 128}, run, resume=True, progress=False)
    assert json.loads((run / "policy.json").read_text())["timesteps"] == done + 128


def test_a_corrupt_newest_checkpoint_falls_back_to_the_one_before(tmp_path, capsys):
    net = torch.nn.Linear(3, 2)
    opt = torch.optim.Adam(net.parameters())
    config = {"algo": "x"}
    save_checkpoint(tmp_path, 1, {"net": net}, {"opt": opt}, {"n": 1}, config)
    newest = save_checkpoint(tmp_path, 2, {"net": net}, {"opt": opt}, {"n": 2}, config)
    state = json.loads((newest / "state.json").read_text())
    del state["numpy_global"]  # a state file torn in a way JSON still parses
    (newest / "state.json").write_text(json.dumps(state))
    loaded, _, used = checkpoints.load_newest(tmp_path, {"net": net}, {"opt": opt}, config)
    assert loaded == {"n": 1} and used.name == "ckpt_1_steps"
    assert "skipping checkpoint ckpt_2_steps" in capsys.readouterr().err
    (used / "net.safetensors").write_bytes(b"garbage")
    with pytest.raises(ValueError, match="no checkpoint .* loads"):
        checkpoints.load_newest(tmp_path, {"net": net}, {"opt": opt}, config)


def test_resume_refuses_fewer_steps_than_trained(tmp_path):
    config = resolve_config("spiking-ppo-sd", "circle_crossing", 0, 256, None, "orca", SMALL)
    run = train_run(config, tmp_path / "run", progress=False)
    shorter = {**config, "steps": 128}
    with pytest.raises(ValueError, match="has trained 256 steps already; --steps 128"):
        train_run(shorter, run, resume=True, progress=False)
    assert json.loads((run / "config.json").read_text())["steps"] == 256


def test_a_kill_during_the_imitation_resumes_it(tmp_path):
    """Killed in the middle of the imitation's fit (before any PPO checkpoint): --resume
    continues the fit from its last epoch and gives the run an uninterrupted one gives."""
    slow = {**SMALL, "imitation": {"episodes": 30, "epochs": 40, "dagger_rounds": 0}}
    out = tmp_path / "killed"
    def cmd_for(folder):
        return [sys.executable, "-m", "sinrl.cli", "train", "--algo", "spiking-ppo-sd",
                "--scenario", "circle_crossing", "--steps", "128", "--out", str(folder),
                "--no-progress", "--config", str(tmp_path / "c.json")]

    cmd = cmd_for(out)
    (tmp_path / "c.json").write_text(json.dumps(slow))
    env = {**os.environ, "NUMBA_NUM_THREADS": "1", "OMP_NUM_THREADS": "1"}
    proc = subprocess.Popen(cmd, env=env, stdout=subprocess.DEVNULL, stderr=subprocess.PIPE)
    deadline = time.monotonic() + 240
    fit = out / "imitation" / "fit"
    while len(checkpoints.checkpoints(fit)) < 2:
        assert proc.poll() is None, proc.stderr.read().decode()
        assert time.monotonic() < deadline, "the fit never checkpointed"
        time.sleep(0.05)
    os.kill(proc.pid, signal.SIGKILL)
    proc.wait()
    assert not checkpoints.checkpoints(out / "checkpoints")
    done_epochs = int(checkpoints.latest(fit).name.split("_")[1])
    assert done_epochs < 40
    subprocess.run([*cmd, "--resume"], env=env, check=True, stdout=subprocess.DEVNULL)
    lines = (out / "imitation.csv").read_text().splitlines()
    assert len(lines) == 41  # header + every epoch once
    whole = tmp_path / "whole"
    subprocess.run(cmd_for(whole), env=env, check=True, stdout=subprocess.DEVNULL)
    assert (whole / "imitation.csv").read_text() == (out / "imitation.csv").read_text()


def test_a_run_saved_before_a_setting_existed_resumes_at_its_old_behaviour(tmp_path):
    """A run written before ``imitation.dagger_*`` existed (its config lacks them) resumes
    when today's values do what it did (no DAgger), its checkpoints included; DAgger on is a
    difference."""
    model = torch.nn.Linear(2, 1)
    today = {"algo": "x", "steps": 10, "imitation": {"episodes": 5, "dagger_rounds": 0,
                                                     "dagger_episodes": 250, "dagger_epochs": 5},
             "sim": {"variation": {"share": 0.5, "alone": 0.0}}}
    before = {"algo": "x", "steps": 10, "imitation": {"episodes": 5},
              "sim": {"variation": {"share": 0.5}}}
    (tmp_path / "config.json").write_text(json.dumps(before))
    path = save_checkpoint(tmp_path / "checkpoints", 4, {"m": model}, {}, {}, before)
    checkpoints.check_settings(tmp_path, today, 4)
    load_checkpoint(path, {"m": model}, {}, today)
    between = {**today, "sim": {"variation": {"share": 0.5}}}  # DAgger, but not `alone` yet
    middle = save_checkpoint(tmp_path / "between", 4, {"m": model}, {}, {}, between)
    load_checkpoint(middle, {"m": model}, {}, today)
    with pytest.raises(ValueError, match=r"imitation.dagger_rounds \(None -> 2\)"):
        checkpoints.check_settings(tmp_path, {**today, "imitation": {
            **today["imitation"], "dagger_rounds": 2}}, 4)
    with pytest.raises(ValueError, match=r"sim.variation.alone \(None -> 0.2\)"):
        checkpoints.check_settings(tmp_path, {**today, "sim": {"variation": {
            "share": 0.5, "alone": 0.2}}}, 4)


def test_a_grid_run_saved_before_obstacles_resumes(tmp_path):
    """A grid run's config (written before obstacles, routes and recorded crowds existed)
    agrees with today's full config of the same settings; a new setting changed from its
    old-behaviour value is a difference."""
    from dataclasses import asdict

    from sinrl.envs import ObservationConfig
    from sinrl.sim import SimConfig

    grid = Path(__file__).resolve().parents[2] / "docs" / "grid"
    saved = json.loads(next(grid.glob("spiking-ppo-sd/*/seed_0/config.json")).read_text())
    assert "react_distance" not in saved["sim"] and "max_obstacles" not in saved["obs"]
    today = {**saved, "sim": SimConfig.from_dict(saved["sim"]).to_dict(),
             "obs": asdict(ObservationConfig.from_dict(saved["obs"]))}
    (tmp_path / "config.json").write_text(json.dumps(saved))
    checkpoints.check_settings(tmp_path, today, 0)
    with pytest.raises(ValueError, match=r"obs.max_obstacles \(None -> 4\)"):
        checkpoints.check_settings(tmp_path, {**today, "obs": {**today["obs"],
                                                               "max_obstacles": 4}}, 0)


def test_a_run_killed_before_its_config_resumes_from_step_0(tmp_path):
    # killed after the lock and the manifest were written, before config.json: every later
    # --resume used to be refused, which stopped the grid scripts there
    # the manifest of a start that was killed, rewritten by the resume's own start
    (tmp_path / "sinrl-run.json").write_text(json.dumps({"files": ["config.json"],
                                                        "starts": 2}))
    assert checkpoints.check_resume(tmp_path, {"steps": 8}) is None
    # a folder whose only start is this --resume never held a run: refused as before
    (tmp_path / "sinrl-run.json").write_text(json.dumps({"files": [], "starts": 1}))
    with pytest.raises(FileNotFoundError, match="no run's config.json"):
        checkpoints.check_resume(tmp_path, {"steps": 8})
    with pytest.raises(FileNotFoundError, match="no run's config.json"):
        checkpoints.check_resume(tmp_path / "elsewhere", {"steps": 8})
