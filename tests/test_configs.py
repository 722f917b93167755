"""One validation path for every config: wrong types and unknown keys, from Python, from a
``--config`` file and from the command line, are one clear error."""

import json

import numpy as np
import pytest

from sinrl.cli import main
from sinrl.envs import ObservationConfig, RewardConfig, make_vec_env
from sinrl.sim import SimConfig
from sinrl.train import resolve_config
from sinrl.train.algorithms import PPOConfig


@pytest.mark.parametrize("build, message", [
    (lambda: SimConfig(dt=True), r"sim.dt must be a number, got True"),
    (lambda: SimConfig(n_agents=2.5), r"sim.n_agents must be an integer or null, got 2.5"),
    (lambda: SimConfig(respawn="no"), r"sim.respawn must be true or false, got 'no'"),
    (lambda: SimConfig(time_limit=2.5), r"sim.time_limit must be an integer, got 2.5"),
    (lambda: SimConfig(v_pref_range=(0.5, "1")), r"sim.v_pref_range must be a list of 2"),
    (lambda: PPOConfig(n_steps=256.0), r"ppo.n_steps must be an integer, got 256.0"),
    (lambda: RewardConfig(goal="4"), r"reward.goal must be a number"),
    (lambda: ObservationConfig(max_humans=True), r"obs.max_humans must be an integer"),
    (lambda: SimConfig.from_dict({"speed": 1.0}), r"unknown sim setting\(s\) 'speed'; valid:"),
    (lambda: SimConfig.from_dict([1, 2]), r"sim must be an object of settings"),
    (lambda: SimConfig.from_dict({"orca": [1]}), r"sim.orca must be an object of OrcaConfig"),
    (lambda: SimConfig.from_dict({"orca": {"horizon": 1}}), r"unknown sim.orca setting"),
])
def test_wrong_types_and_keys_name_the_setting(build, message):
    with pytest.raises(ValueError, match=message):
        build()


def test_numpy_numbers_and_lists_are_accepted():
    config = SimConfig(n_agents=np.int64(5), dt=np.float32(0.25), v_pref_range=[0.5, 1.0])
    assert config.agents == 5 and config.v_pref_range == (0.5, 1.0)
    assert make_vec_env("random", np.int64(2)).num_envs == 2


@pytest.mark.parametrize("overrides, message", [
    ({"sim": {"respawn": "yes"}}, r"sim.respawn must be true or false"),
    ({"sim": [1]}, r"sim must be an object of settings"),
    ({"ppo": {"n_steps": 256.0}}, r"ppo.n_steps must be an integer"),
    ({"reward": {"bonus": 1}}, r"unknown reward setting\(s\) 'bonus'"),
    ({"policy": {"snn": {}}}, r"unknown policy setting\(s\) 'snn'; valid: critic_arch"),
    ({"policy": {"critic_arch": 128}}, r"policy.critic_arch must be a list of integers"),
    ({"policy": {"snn_config": {"neuron": "lif"}}}, r"unknown neuron 'lif'"),
    ({"imitation": {"episodes": "many"}}, r"imitation.episodes must be an integer"),
    ([1, 2], r"config must be an object of settings"),
])
def test_run_configs_refuse_bad_sections(overrides, message):
    with pytest.raises(ValueError, match=message):
        resolve_config("spiking-ppo-sd", "random", 0, 100, None, "orca", overrides)


def test_a_spiking_approachs_snn_config_keeps_its_neuron():
    # an snn_config replaces the approach's whole one: without "neuron" it would be SD's
    with pytest.raises(ValueError, match=r"runs 'sd' neurons .* not 'cuba': give \"neuron\""):
        resolve_config("spiking-ppo-cuba", "random", 0, 100, None, "orca",
                       {"policy": {"snn_config": {"graded_spike": False}}})
    with pytest.raises(ValueError, match=r"runs 'cuba' neurons .* not 'sd'"):
        resolve_config("spiking-ppo-sd", "random", 0, 100, None, "orca",
                       {"policy": {"snn_config": {"neuron": "cuba"}}})
    config = resolve_config("spiking-ppo-cuba", "random", 0, 100, None, "orca",
                            {"policy": {"snn_config": {"neuron": "cuba", "graded_spike": False}}})
    assert config["policy"]["snn_config"] == {"neuron": "cuba", "graded_spike": False}


@pytest.mark.parametrize("content, message", [
    ({"sim": {"agents": 3}}, "unknown sim setting(s) 'agents'"),
    ({"ppo": {"n_steps": 256.0}}, "ppo.n_steps must be an integer, got 256.0"),
    ({"sim": {"n_agents": 2.5}}, "sim.n_agents must be an integer or null"),
    ([1, 2], "config must be an object of settings"),
    ("not json", "is not valid JSON"),
])
def test_cli_config_errors_are_one_line(tmp_path, capsys, content, message):
    path = tmp_path / "c.json"
    path.write_text(content if isinstance(content, str) else json.dumps(content))
    with pytest.raises(SystemExit) as exc:
        main(["train", "--algo", "spiking-ppo-sd", "--scenario", "random", "--steps", "64",
              "--config", str(path), "--out", str(tmp_path / "run"), "--no-progress"])
    err = capsys.readouterr().err
    assert exc.value.code == 2 and message in err and len(err.strip().splitlines()) == 1
    assert not (tmp_path / "run").exists()  # nothing written for a refused run


NAN = float("nan")


@pytest.mark.parametrize("section, values, message", [
    ("ppo", {"ent_coef": NAN}, r"ppo.ent_coef must be in"),
    ("ppo", {"max_grad_norm": -1}, r"ppo.max_grad_norm must be in \(0.0"),
    ("ppo", {"vf_coef": -5}, r"ppo.vf_coef must be in \[0.0"),
    ("ppo", {"action_bias_init": []}, r"ppo.action_bias_init needs 2 values"),
    ("ppo", {"log_std_init": [1, 2, 3]}, r"ppo.log_std_init needs 1 or 2 values"),
    ("ppo", {"n_envs": 10**12}, r"ppo.n_envs must be in \[1, 10000\]"),
    ("ppo", {"n_envs": 5000, "n_steps": 5000}, r"fit in memory"),
    ("policy", {"critic_arch": [0]}, r"policy.critic_arch widths must be in \[1"),
    ("policy", {"snn_config": {"extra": {"x": 1}}}, r"snn_config.extra is reserved"),
    ("policy", {"snn_config": {"readout_exponent": 400}}, r"readout_exponent must be in"),
    ("policy", {"snn_config": {"action_dim": 3}}, r"action_dim must be 2"),
    ("policy", {"snn_config": {"sfe": {"threshold": 0}}}, r"snn_config.sfe: threshold must"),
    ("sim", {"circle_radius": 1e308}, r"circle_radius must be in \(0.0, 1000.0\]"),
    ("sim", {"time_limit": 10**9}, r"time_limit must be in \[1, 100000\]"),
    ("obs", {"max_humans": 10**8}, r"max_humans must be in \[1, 1000\]"),
])
def test_values_out_of_range_are_refused_before_anything_is_written(section, values, message):
    with pytest.raises(ValueError, match=message):
        resolve_config("spiking-ppo-sd", "circle_crossing", 0, 1000, None, "orca",
                       {section: values})


def test_the_command_line_refuses_conflicts(tmp_path, capsys):
    config = tmp_path / "c.json"
    config.write_text(json.dumps({"sim": {"scenario": "random"}}))
    base = ["train", "--algo", "spiking-ppo-sd", "--steps", "64", "--out", str(tmp_path / "r")]
    for extra, message in (
            (["--scenario", "circle_crossing", "--config", str(config)], "differs from --scenario"),
            (["--scenario", "random", "--sim", "n_agents=4", "n_agents=5"], "sets n_agents twice"),
            (["--scenario", "random", "--seeds", "0-99999999999"], "at most 10,000")):
        with pytest.raises(SystemExit) as stop:
            main(base + extra)
        assert stop.value.code == 2
        assert message in capsys.readouterr().err
    assert not (tmp_path / "r").exists()
