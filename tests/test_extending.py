"""docs/extending.md's recipes, followed as a contributor would: a toy scenario registered in
one entry (and through a plug-in's entry point), a device added to the devices data; each
runs through the simulator, Gymnasium, the CLI's eval and the energy estimate."""

import importlib.metadata
import json
import math
import re
import textwrap

import gymnasium as gym
import numpy as np
import pytest
import torch
from numba import njit

import sinrl
from sinrl.cli import main
from sinrl.eval import energy
from sinrl.sim import SCENARIOS, Scenario, SimConfig, register_scenario, sample_layout
from sinrl.sim import scenarios as scenario_registry
from sinrl.sim.scenarios import fitted_arena, get_scenario, unregister
from sinrl.sim.simulator import CrowdSim
from sinrl.snn.counting import count_events

from .snn.test_counting import two_layer_net


def unused_name(prefix: str, taken) -> str:
    """A name guaranteed not to be registered, whatever is added later."""
    k = 0
    while f"{prefix}_{k}" in taken:
        k += 1
    return f"{prefix}_{k}"


@njit
def draw_corridor(i, n, u, c, circle_r, square):
    """Starts at the left end of a 6 m wide corridor, goals at its right end."""
    half = 0.5 * square
    return -half, 6.0 * u[c] - 3.0, half, 6.0 * u[c + 1] - 3.0, True


def corridor_arena(config):
    from dataclasses import replace
    return replace(config, square_size=max(config.square_size, 2.0 * config.agents))


@pytest.fixture
def corridor():
    name = unused_name("toy_corridor", SCENARIOS)
    entry = register_scenario(Scenario(name, "a corridor", 4, draw_corridor, True,
                                       corridor_arena, respawn="antipode"))
    try:
        yield entry
    finally:
        unregister(name)


def test_a_scenario_is_one_entry(corridor):
    cfg = SimConfig(scenario=corridor.name)
    assert cfg.agents == 4
    rng = np.random.default_rng(0)
    for _ in range(20):
        lay = sample_layout(cfg, rng)
        assert np.all(lay.start[:, 0] == -5.0) and np.all(lay.goal[:, 0] == 5.0)
        d = np.linalg.norm(lay.start[:, None] - lay.start[None], axis=-1) + 9 * np.eye(4)
        assert d.min() >= cfg.min_spacing
    a = sample_layout(cfg, np.random.default_rng(3))
    b = sample_layout(cfg, np.random.default_rng(3))
    np.testing.assert_array_equal(a.start, b.start)
    assert fitted_arena(SimConfig(scenario=corridor.name, n_agents=8)).square_size == 16.0
    sim = CrowdSim(SimConfig(scenario=corridor.name, respawn=True), 2)
    sim.reset(seeds=[0, 1])
    sim.state.pos[:, 1:] = sim.state.goal[:, 1:]  # every human at its goal: sent on
    sim._respawn()
    np.testing.assert_allclose(sim.state.goal[:, 1:], -sim.state.pos[:, 1:])


def test_the_scenario_reaches_gymnasium_and_the_cli(corridor, tmp_path, capsys):
    ids = sinrl.register_envs()
    env_id = next(i for i, s in ids.items() if s == corridor.name)
    env = gym.make(env_id)
    obs, _ = env.reset(seed=1)
    assert env.observation_space.contains(obs)
    env.close()
    out = tmp_path / "eval"
    assert main(["eval", "--model", "goal-seeker", "--scenario", corridor.name,
                 "--episodes", "4", "--out", str(out), "--no-progress"]) == 0
    metrics = json.loads((out / "metrics.json").read_text())
    assert metrics["episodes"] == 4 and math.isfinite(metrics["goal_rate"])


def test_a_scenario_entry_that_misses_a_piece_says_so():
    with pytest.raises(ValueError, match="unknown respawn rule 'teleport'; valid choices"):
        Scenario("x", "x", 4, draw_corridor, True, corridor_arena, respawn="teleport")
    with pytest.raises(ValueError, match="arena must be a function"):
        Scenario("x", "x", 4, draw_corridor, True, None)
    with pytest.raises(ValueError, match="draw must be compiled with numba.njit"):
        Scenario("x", "x", 4, draw_corridor.py_func, True, corridor_arena)
    with pytest.raises(ValueError, match="already registered"):
        register_scenario(get_scenario("random"))
    unknown = unused_name("nowhere", SCENARIOS)
    with pytest.raises(ValueError, match=f"unknown scenario '{unknown}'; valid choices: "
                       "circle_interaction, circle_crossing, random"):
        SimConfig(scenario=unknown)


def test_a_scenario_plugin_registers_through_its_entry_point(monkeypatch):
    name = unused_name("plugin_corridor", SCENARIOS)

    class Entry:
        value = "my_plugin:corridor"

        def __init__(self):
            self.name = name

        def load(self):
            return lambda: Scenario(name, "plug-in", 3, draw_corridor, True, corridor_arena)

    monkeypatch.setattr(importlib.metadata, "entry_points", lambda group=None: [Entry()]
                        if group == scenario_registry.PLUGIN_GROUP else [])
    try:
        assert scenario_registry.load_plugins() == [name]
        assert SimConfig(scenario=name).agents == 3
    finally:
        unregister(name)
        scenario_registry._PLUGINS.discard(name)


def test_a_device_is_one_entry_of_the_devices_data(monkeypatch):
    data = json.loads((energy.resources.files("sinrl.eval") / "devices.json").read_text())
    name = unused_name("toy_chip", data["devices"])
    data["devices"][name] = {"kind": "neuromorphic", "synop": 1e-12, "neuron": 2e-12}
    found = energy.read_devices(data)
    assert found[name].label  # a label is optional: the name stands in
    monkeypatch.setattr(energy, "devices", lambda: found)
    path, x = two_layer_net()
    counts = count_events(path, lambda: path[1][1](path[0][1](x)), torch.tensor([2]))
    report = energy.energy_report(counts)
    assert report[name]["energy_uj_mean"] == pytest.approx((13 * 1e-12 + 12 * 2e-12) * 1e6)
    del data["devices"][name]["synop"]
    with pytest.raises(ValueError, match=f"devices.{name}.*synop"):
        energy.read_devices(data)


def test_the_recipes_of_docs_extending_run_verbatim(tmp_path, monkeypatch, capsys):
    """Every ``python`` block of docs/extending.md, in order, in one namespace, then the
    approach, the scenario, the motion model and the device they add, through the CLI."""
    from pathlib import Path

    from sinrl.envs.observation import ROBOT_FEATURE_ENTRIES
    from sinrl.envs.reward import EXTRA_TERMS
    from sinrl.eval.energy import DEVICES
    from sinrl.sim.motion import MOTION_MODELS
    from sinrl.train.algorithms import ALGORITHMS
    from sinrl.train.approaches import APPROACHES

    doc = Path(__file__).parents[1] / "docs" / "extending.md"
    blocks = re.findall(r"```python\n(.*?)```", doc.read_text(), re.S)
    assert len(blocks) >= 5
    monkeypatch.chdir(tmp_path)
    scope: dict = {}
    try:
        for block in blocks:
            exec(compile(textwrap.dedent(block), str(doc), "exec"), scope)  # noqa: S102
        sinrl.register_envs()
        out = tmp_path / "eval"
        assert main(["eval", "--model", "slow-near-humans", "--scenario", "lane",
                     "--human-model", "standing", "--episodes", "4", "--out", str(out),
                     "--no-progress"]) == 0
        assert json.loads((out / "metrics.json").read_text())["episodes"] == 4
        assert main(["energy", "--model", str(Path(__file__).parents[1] / "docs" / "results"
                                              / "spiking-ppo-sd"),
                     "--scenario", "lane", "--episodes", "1", "--out", str(tmp_path / "e"),
                     "--no-progress"]) == 0
        assert "my_fpga" in json.loads((tmp_path / "e" / "energy.json").read_text())["devices"]
        config = tmp_path / "small.json"
        config.write_text(json.dumps({"ppo": {"n_steps": 32, "batch_size": 64, "n_envs": 2},
                                      "imitation": {"episodes": 2, "epochs": 1},
                                      "policy": {"net_arch": [32]}}))
        run = tmp_path / "mlp"
        assert main(["train", "--algo", "mlp-ppo", "--scenario", "lane", "--steps", "64",
                     "--config", str(config), "--out", str(run), "--no-progress"]) == 0
        assert main(["eval", "--model", str(run), "--scenario", "lane", "--episodes", "2",
                     "--out", str(run / "eval" / "lane"), "--no-progress"]) == 0
        assert sinrl.load_policy(run).spec["policy"] == {"net_arch": [32]}
        config.write_text(json.dumps({**json.loads(config.read_text()),
                                      "reward": {"extra": {"stillness": 0.05}}}))
        assert main(["train", "--algo", "mlp-ppo", "--scenario", "lane", "--steps", "64",
                     "--config", str(config), "--out", str(tmp_path / "still"),
                     "--no-progress"]) == 0
        saved = json.loads((tmp_path / "still" / "config.json").read_text())
        assert saved["reward"]["extra"] == {"stillness": 0.05}
        config.write_text(json.dumps({"ppo": {"n_steps": 32, "batch_size": 64, "n_envs": 2},
                                      "imitation": {"episodes": 2, "epochs": 1},
                                      "obs": {"extra": ["speed"]}}))
        fast = tmp_path / "speed"
        assert main(["train", "--algo", "spiking-ppo-sd", "--scenario", "lane", "--steps",
                     "64", "--config", str(config), "--out", str(fast), "--no-progress"]) == 0
        assert main(["eval", "--model", str(fast), "--scenario", "lane", "--episodes", "2",
                     "--out", str(fast / "eval" / "lane"), "--no-progress"]) == 0
        assert main(["export", "--model", str(fast), "--format", "netx", "--out",
                     str(tmp_path / "speed.net")]) == 0
    finally:
        ROBOT_FEATURE_ENTRIES.pop("speed", None)
        EXTRA_TERMS.pop("stillness", None)
        APPROACHES.pop("mlp-ppo", None)
        ALGORITHMS.pop("mlp-ppo", None)
        APPROACHES.pop("slow-near-humans", None)
        unregister("lane")
        MOTION_MODELS.pop("standing", None)
        DEVICES.pop("my_fpga", None)
