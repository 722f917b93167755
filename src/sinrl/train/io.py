"""Saving and loading trained policies without pickle: safetensors weights + a JSON spec.

``<dir>/model.safetensors`` holds the policy's state dict; ``<dir>/policy.json`` holds what
rebuilds the policy (algorithm, observation and policy settings, spaces) and the weights'
SHA-256. SB3 zips under ``checkpoints/`` are only for resuming one's own runs.
"""

from __future__ import annotations

import hashlib
import json
from pathlib import Path
from typing import Any

import torch
from safetensors import SafetensorError
from safetensors.torch import load_file, save_file
from stable_baselines3.common.policies import ActorCriticPolicy

from sinrl.envs.observation import ObservationConfig
from sinrl.envs.reward import RewardConfig
from sinrl.envs.vec_env import ACTION_SPACE, observation_space
from sinrl.files import replacing, write_json
from sinrl.policies import NAMED_MODELS, GoalSeekingPolicy, ModelBasedPolicy, named_policy
from sinrl.policies.sarl import SarlConfig, SarlPolicy, ValueNetwork
from sinrl.train.algorithms import ALGORITHMS, get_algorithm, policy_kwargs, with_overrides

FORMAT = "sinrl-policy-v1"
WEIGHTS, SPEC = "model.safetensors", "policy.json"


def _sha256(path: Path) -> str:
    return hashlib.sha256(path.read_bytes()).hexdigest()


def read_spec(path: Path) -> dict[str, Any]:
    """A ``policy.json``, checked: a JSON object of this format with the weights' SHA-256,
    a known ``algo`` and (PPO) an ``obs_config`` object; else a ``ValueError`` naming it."""
    try:
        spec = json.loads(path.read_text())
    except (json.JSONDecodeError, UnicodeDecodeError) as err:
        raise ValueError(f"{path} is not valid JSON: {err}") from err
    if not isinstance(spec, dict):
        raise ValueError(f"{path} must hold a JSON object, got {type(spec).__name__}")
    if spec.get("format") != FORMAT:
        raise ValueError(f"{path} has format {spec.get('format')!r}, expected {FORMAT!r}")
    if not isinstance(spec.get("sha256"), str):
        raise ValueError(f"{path} has no sha256 of its weights: the model cannot be verified "
                         "(save it with sinrl.save_policy)")
    known = (*ALGORITHMS, "sarl")
    if spec.get("algo") not in known:
        raise ValueError(f"{path} has algo {spec.get('algo')!r}; valid: {', '.join(known)}")
    if spec["algo"] != "sarl" and not isinstance(spec.get("obs_config"), dict):
        raise ValueError(f"{path} needs obs_config, an object of observation settings, got "
                         f"{spec.get('obs_config')!r}")
    return spec


def build_policy(spec: dict[str, Any]) -> ActorCriticPolicy | SarlPolicy:
    """A fresh (untrained) policy from a ``policy.json`` spec."""
    if spec.get("algo") == "sarl":
        network = ValueNetwork(SarlConfig.from_dict(spec.get("sarl", {})))
        network.eval()
        return SarlPolicy(network, RewardConfig.from_dict(spec.get("reward", {})), spec)
    algo = get_algorithm(spec["algo"])
    obs_config = spec["obs_config"]
    ppo = with_overrides(algo.ppo, spec.get("ppo", {}))
    kwargs = policy_kwargs(algo, obs_config, spec.get("policy", {}), ppo)
    space = observation_space(ObservationConfig.from_dict(obs_config))
    policy = algo.policy(space, ACTION_SPACE, lambda _: ppo.learning_rate, **kwargs)
    policy.set_training_mode(False)
    return policy


def _module(policy: ActorCriticPolicy | SarlPolicy) -> torch.nn.Module:
    """The torch module holding a policy's weights."""
    return policy.network if isinstance(policy, SarlPolicy) else policy


def save_policy(policy: torch.nn.Module, directory: str | Path, spec: dict[str, Any]) -> Path:
    """Write ``model.safetensors`` and ``policy.json`` (``spec`` + format + hash)."""
    directory = Path(directory)
    directory.mkdir(parents=True, exist_ok=True)
    weights = directory / WEIGHTS
    state = {k: v.detach().contiguous().clone() for k, v in _module(policy).state_dict().items()}
    with replacing(weights) as tmp:
        save_file(state, str(tmp))
    full = {"format": FORMAT, **spec, "sha256": _sha256(weights)}
    write_json(directory / SPEC, full)
    return directory


def load_policy(directory: str | Path
                ) -> ActorCriticPolicy | SarlPolicy | ModelBasedPolicy | GoalSeekingPolicy:
    """Rebuild a saved policy, or name one that needs no training (``orca``, ``sfm``,
    ``goal-seeker``).

    PPO policies and the goal-seeker have ``predict(obs, deterministic=True)``; SARL and the
    model-based policies plan on the simulator state with ``predict_state(state, sim_config)``.

    Raises:
        FileNotFoundError: no such directory or no saved model in it.
        ValueError: a corrupt or mismatched model file (the message says which).
    """
    if str(directory) in NAMED_MODELS and not Path(directory).is_dir():
        return named_policy(str(directory))
    directory = Path(directory)
    if not directory.is_dir():
        raise FileNotFoundError(f"model directory {str(directory)!r} does not exist (give a "
                                f"run folder written by 'sinrl train', or one of "
                                f"{', '.join(NAMED_MODELS)})")
    spec_path, weights = directory / SPEC, directory / WEIGHTS
    for path in (spec_path, weights):
        if not path.exists():
            raise FileNotFoundError(f"{str(directory)!r} holds no saved policy: {path.name} is "
                                    "missing (train one with 'sinrl train')")
    spec = read_spec(spec_path)
    if spec["sha256"] != _sha256(weights):
        raise ValueError(f"{weights} does not match the hash in {SPEC}: the file is corrupt "
                         "or was replaced")
    try:
        state = load_file(str(weights))
    except (SafetensorError, OSError) as err:
        raise ValueError(f"{weights} is not a readable safetensors file: {err}") from err
    try:
        policy = build_policy(spec)
    except (ValueError, KeyError, TypeError) as err:
        raise ValueError(f"{spec_path} does not describe a policy this version can build: "
                         f"{err}") from err
    expected = _module(policy).state_dict()
    missing, extra = set(expected) - set(state), set(state) - set(expected)
    wrong = [k for k in set(expected) & set(state) if expected[k].shape != state[k].shape]
    if missing or extra or wrong:
        raise ValueError(f"{weights} does not fit the policy of {SPEC} (algo "
                         f"{spec['algo']!r}): missing {sorted(missing)[:5]}, unexpected "
                         f"{sorted(extra)[:5]}, wrong shapes {sorted(wrong)[:5]}")
    _module(policy).load_state_dict(state)
    policy.spec = spec
    return policy


__all__ = ["build_policy", "load_policy", "save_policy"]
