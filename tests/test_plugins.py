"""Plug-ins installed as a user installs them: a real distribution (a ``dist-info`` with its
``entry_points.txt`` on ``sys.path``) whose module imports sinrl the way docs/extending.md
says, run through ``sinrl train``, ``eval`` and ``report`` in a fresh process; a broken one
beside it is a warning, never a failed command."""

import json
import os
import subprocess
import sys
import textwrap
from pathlib import Path

import pytest

PLUGIN = textwrap.dedent('''
    """A toy plug-in: a scenario, a scripted approach, a PPO variant, a motion model and a
    device."""
    from dataclasses import replace

    from numba import njit

    from sinrl.eval.energy import Device
    from sinrl.policies import GoalSeekingPolicy, SIPPOPolicy
    from sinrl.sim import Scenario, register_scenario
    from sinrl.sim.motion import MotionModel
    from sinrl.sim.motion import register as register_motion
    from sinrl.train import Approach, PPOConfig, register
    from sinrl.train.algorithms import Algorithm
    from sinrl.train.approaches import register_ppo


    @njit(cache=False)
    def draw_lane(i, n, u, c, circle_radius, square_size):
        half = 0.5 * square_size
        return -half, 6.0 * u[c] - 3.0, half, 6.0 * u[c + 1] - 3.0, True


    def make_scenario():
        return Scenario("toy_lane", "a lane", 4, draw_lane, True,
                        lambda c: replace(c, square_size=max(c.square_size, 2.0 * c.agents)))


    def make_approach():
        return Approach("toy-robot", "drives to its goal", "observation",
                        lambda spec: GoalSeekingPolicy())


    def make_device():
        return Device("toy_chip", 1e-12, 2e-12, "neuromorphic")


    def standing(state, config, pref, first, last, out):
        out[:, first:last] = 0.0  # every human stands where it is


    register(Approach(
        "toy-robot-2", "the same, registered at import", "observation",
        lambda spec: GoalSeekingPolicy()))
    register_motion(MotionModel("toy_standing", "humans that stand still", standing, plans=False))
    register_ppo(Algorithm("toy-mlp", "PPO with tanh MLPs", SIPPOPolicy, {"net_arch": [32]},
                           PPOConfig(), kwargs=lambda kw, obs: {"net_arch": kw["net_arch"]},
                           types={"net_arch": tuple[int, ...]}))
''')

ENTRY_POINTS = textwrap.dedent('''
    [sinrl.scenarios]
    toy_lane = toy_sinrl_plugin:make_scenario

    [sinrl.approaches]
    toy-robot = toy_sinrl_plugin:make_approach
    toy-module = toy_sinrl_plugin
    broken = no_such_module_anywhere:make

    [sinrl.devices]
    toy_chip = toy_sinrl_plugin:make_device
''')


@pytest.fixture(scope="module")
def installed(tmp_path_factory):
    """A folder holding the plug-in as pip installs it (module + dist-info)."""
    site = tmp_path_factory.mktemp("site")
    (site / "toy_sinrl_plugin.py").write_text(PLUGIN)
    info = site / "toy_sinrl_plugin-0.1.dist-info"
    info.mkdir()
    (info / "METADATA").write_text("Metadata-Version: 2.1\nName: toy-sinrl-plugin\n"
                                   "Version: 0.1\n")
    (info / "entry_points.txt").write_text(ENTRY_POINTS)
    return site


def sinrl(site, *args, cwd):
    env = {**os.environ, "PYTHONPATH": os.pathsep.join(
        [str(site), *filter(None, [os.environ.get("PYTHONPATH")])])}
    return subprocess.run([sys.executable, "-m", "sinrl.cli", *args], capture_output=True,
                          text=True, env=env, cwd=cwd, timeout=600)


def test_an_installed_plugin_runs_through_train_eval_and_report(installed, tmp_path):
    run = tmp_path / "runs" / "spiking-ppo-sd" / "toy_lane" / "seed_0"
    config = tmp_path / "small.json"
    config.write_text(json.dumps({"ppo": {"n_steps": 32, "batch_size": 64, "n_envs": 2},
                                  "imitation": {"episodes": 0}}))
    done = sinrl(installed, "train", "--algo", "spiking-ppo-sd", "--scenario", "toy_lane",
                 "--steps", "64", "--config", str(config), "--out", str(run), "--no-progress",
                 cwd=tmp_path)
    assert done.returncode == 0, done.stderr
    assert "plug-in 'broken'" in done.stderr and "skipped" in done.stderr
    assert json.loads((run / "policy.json").read_text())["trained_on"] == "toy_lane"
    mlp = tmp_path / "runs" / "toy-mlp" / "toy_lane" / "seed_0"
    done = sinrl(installed, "train", "--algo", "toy-mlp", "--scenario", "toy_lane",
                 "--steps", "64", "--config", str(config), "--out", str(mlp), "--no-progress",
                 cwd=tmp_path)
    assert done.returncode == 0, done.stderr
    done = sinrl(installed, "eval", "--model", "toy-robot", "--scenario", "toy_lane",
                 "--human-model", "toy_standing", "--episodes", "3", "--out",
                 str(tmp_path / "eval"), "--no-progress", cwd=tmp_path)
    assert done.returncode == 0, done.stderr
    metrics = json.loads((tmp_path / "eval" / "metrics.json").read_text())
    assert metrics["episodes"] == 3
    done = sinrl(installed, "eval", "--model", "toy-robot-2", "--scenario", "random",
                 "--episodes", "2", "--out", str(tmp_path / "eval2"), "--no-progress",
                 cwd=tmp_path)
    assert done.returncode == 0, done.stderr
    done = sinrl(installed, "report", str(tmp_path / "runs"), "--out", str(tmp_path / "report"),
                 "--episodes", "2", "--baselines", "toy-robot", "--no-progress", cwd=tmp_path)
    assert done.returncode == 0, done.stderr
    assert (tmp_path / "report" / "report.json").is_file()


def test_import_sinrl_survives_a_broken_plugin(installed, tmp_path):
    env = {**os.environ, "PYTHONPATH": str(installed)}
    done = subprocess.run([sys.executable, "-c", "import sinrl, warnings; "
                           "from sinrl.train import APPROACHES; print('toy-robot' in APPROACHES)"],
                          capture_output=True, text=True, env=env, cwd=tmp_path, timeout=300)
    assert done.returncode == 0, done.stderr
    assert done.stdout.strip() == "True"
    assert "PluginWarning" in done.stderr and "no_such_module_anywhere" in done.stderr


def test_an_installed_device_and_a_user_file_reach_the_energy_estimate(installed, tmp_path):
    mine = tmp_path / "mine.json"
    mine.write_text(json.dumps({"devices": {"my_fpga": {"kind": "conventional",
                                                        "synop": 5e-12, "neuron": 1e-12}}}))
    model = Path(__file__).parents[1] / "docs" / "results" / "spiking-ppo-sd"
    done = sinrl(installed, "energy", "--model", str(model), "--scenario", "circle_crossing",
                 "--episodes", "1", "--out", str(tmp_path / "energy"), "--devices", str(mine),
                 "--no-progress", cwd=tmp_path)
    assert done.returncode == 0, done.stderr
    found = json.loads((tmp_path / "energy" / "energy.json").read_text())["devices"]
    assert {"loihi", "toy_chip", "my_fpga"} <= set(found)
    done = sinrl(installed, "energy", "--model", str(model), "--scenario", "circle_crossing",
                 "--episodes", "1", "--out", str(tmp_path / "again"), "--devices",
                 str(mine), str(mine), "--no-progress", cwd=tmp_path)
    assert done.returncode == 2 and "my_fpga are registered already" in done.stderr
