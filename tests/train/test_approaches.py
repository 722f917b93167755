"""The approach registry: the built-in entries, and a throwaway approach that goes through
``sinrl train``, ``sinrl eval`` and ``sinrl report`` by registering one entry (the recipe of
``docs/extending.md``)."""

from __future__ import annotations

import json
from pathlib import Path
from typing import Any

import numpy as np
import pytest
import torch

from sinrl.cli import main
from sinrl.envs.observation import ROBOT_FEATURES, ObservationConfig
from sinrl.files import write_json
from sinrl.snn.config import PAPER_PARAMS, SNNConfig
from sinrl.snn.networks import SpikingActor
from sinrl.train import (
    APPROACHES,
    Approach,
    get_approach,
    load_policy,
    register,
    save_policy,
    trainable,
    unregister,
    untrained,
)
from sinrl.train.algorithms import ALGORITHMS, get_algorithm


def test_the_built_in_approaches_are_registered_with_what_they_can_do():
    # subsets: a registered plug-in or a new approach adds to these, it breaks nothing
    assert {"spiking-ppo-sd", "spiking-ppo-cuba", "si-ppo", "sarl"} <= set(trainable())
    assert {"orca", "sfm", "goal-seeker"} <= set(untrained())
    assert {"sarl", "orca", "sfm"} <= {n for n, a in APPROACHES.items() if a.acts_on == "state"}
    assert {"spiking-ppo-sd", "spiking-ppo-cuba"} <= {
        n for n, a in APPROACHES.items() if set(a.exporters) == {"netx", "nir"}}
    assert not set(trainable()) & set(untrained())
    assert all(get_approach(n).count_ops is not None for n in ALGORITHMS)
    assert get_approach("sarl").count_ops is None and not get_approach("si-ppo").exporters


@pytest.mark.parametrize("name", ["orca", "sfm", "goal-seeker"])
def test_a_named_policy_declares_what_its_entry_says(name):
    policy = load_policy(name)
    assert policy.acts_on == get_approach(name).acts_on
    assert policy.approach is get_approach(name)


def test_an_unknown_approach_lists_the_valid_ones():
    with pytest.raises(ValueError, match="unknown approach 'ppo-x'.*spiking-ppo-sd.*sarl"):
        get_approach("ppo-x")


def test_registering_a_name_twice_is_refused():
    with pytest.raises(ValueError, match="already registered"):
        register(get_approach("orca"))


class Straight(torch.nn.Module):
    """The toy policy: drive toward the goal at a trained speed."""

    acts_on = "observation"

    def __init__(self) -> None:
        super().__init__()
        self.speed = torch.nn.Parameter(torch.tensor(0.5))

    def predict(self, obs: np.ndarray, state: Any = None, episode_start: Any = None,
                deterministic: bool = True) -> tuple[np.ndarray, None]:
        robot = np.atleast_2d(obs)[:, :ROBOT_FEATURES]
        turn = np.clip(np.arctan2(robot[:, 2], robot[:, 1]) / (np.pi / 4), -1, 1)
        speed = np.full(len(turn), 2 * float(self.speed.detach()) - 1)
        return np.stack([speed, turn], 1).astype(np.float32), None


def train_straight(config: dict[str, Any], out: Path, resume: bool, progress: bool,
                   checkpoint_every: int | None, report=None) -> Path:
    """'Training': the speed becomes ``toy.speed``; the model files as every run has them."""
    write_json(out / "config.json", config)
    policy = Straight()
    with torch.no_grad():
        policy.speed.fill_(config["toy"]["speed"])
    return save_policy(policy, out, {"algo": "toy", "obs_config": config["obs"],
                                     "trained_on": config["scenario"], "seed": config["seed"]})


@pytest.fixture
def toy():
    register(Approach("toy", "drives straight at a trained speed", "observation",
                      build=lambda spec: Straight(), sections=("toy",),
                      configure=lambda section, n_envs: {"toy": section("toy", {"speed": 0.9})},
                      train=train_straight, module=lambda policy: policy))
    yield
    unregister("toy")


def test_a_registered_approach_trains_evaluates_and_reports(toy, tmp_path):
    run = tmp_path / "runs" / "toy" / "seed_0"
    config = tmp_path / "toy.json"
    config.write_text(json.dumps({"toy": {"speed": 0.75}}))
    assert main(["train", "--algo", "toy", "--scenario", "circle_crossing", "--steps", "1",
                 "--config", str(config), "--out", str(run), "--no-progress"]) == 0
    policy = load_policy(run)
    assert float(policy.speed.detach()) == 0.75 and policy.approach.name == "toy"
    assert main(["eval", "--model", str(run), "--scenario", "random", "--episodes", "2",
                 "--out", str(tmp_path / "eval"), "--no-progress"]) == 0
    metrics = json.loads((tmp_path / "eval" / "metrics.json").read_text())
    assert metrics["episodes"] == 2
    assert main(["report", str(tmp_path / "runs"), "--out", str(tmp_path / "report"),
                 "--episodes", "2", "--baselines", "--no-robustness", "--no-progress"]) == 0
    results = (tmp_path / "report" / "results.md").read_text()
    assert "| toy |" in results
    with pytest.raises(SystemExit) as exit_:
        main(["energy", "--model", str(run), "--scenario", "random", "--episodes", "1",
              "--out", str(tmp_path / "energy")])
    assert exit_.value.code == 2  # no energy estimate declared: a one-line error


def test_the_cuba_approach_trains_the_network_that_can_turn():
    """Spiking-PPO-CUBA's network (docs/training.md): graded spikes and decays of 1 in every
    layer (tests/snn: such a layer reads each bin alone)."""
    config = SNNConfig.from_dict(get_algorithm("spiking-ppo-cuba").policy_kwargs["snn_config"])
    assert config.neuron == "cuba" and config.graded_spike
    for layer in (config.sfe, config.san):
        assert (layer.current_decay, layer.voltage_decay) == (1.0, 1.0)
    net = SpikingActor(6, ObservationConfig().human_features, config)
    assert net.san.blocks[-1].current_decay == net.san.blocks[-1].voltage_decay == 4096


@pytest.mark.parametrize("approach", [True, False])
def test_the_cuba_approach_passes_the_gradient_of_its_graded_forward(approach):
    """A graded spike is ``v H(v - theta)``: slope 1 where the unit fires, 0 where it is
    silent. The approach's surrogate passes that slope above the threshold and almost nothing
    a few thresholds below it; lava-dl's surrogate with the paper's parameters passes about a
    quarter to a firing unit and nearly as much to a silent one, and PPO made such a policy
    worse (docs/training.md)."""
    from sinrl.snn.neurons import CubaNeuron

    params = SNNConfig.from_dict(get_algorithm("spiking-ppo-cuba").policy_kwargs[
        "snn_config"]).san if approach else PAPER_PARAMS["cuba"]["san"]
    neuron = CubaNeuron(threshold=1 / 16, current_decay=1.0, voltage_decay=1.0,
                        tau_grad=params.tau_grad, scale_grad=params.scale_grad,
                        graded_spike=True, quantized=False)
    voltage = torch.tensor([0.5, -0.25], requires_grad=True)  # firing; four thresholds below
    neuron.spike(voltage).sum().backward()
    firing, silent = voltage.grad.tolist()
    assert (abs(firing - 1.0) < 1e-6 and silent < 0.01) == approach
