"""One training run, top to bottom: config -> env -> PPO -> learn -> save.

Run folder::

    DIR/config.json          resolved settings and library versions
    DIR/training_curve.csv   one row per rollout
    DIR/tb/                  TensorBoard logs
    DIR/checkpoints/ckpt_<steps>_steps/   pickle-free checkpoints (resume only)
    DIR/model.safetensors    final weights   } sinrl.load_policy(DIR)
    DIR/policy.json          how to rebuild  }

Threads (PD): the run's thread budget (``config["threads"]``: ``--threads``, else
``SINRL_THREADS``, else the CPUs the process may use, :mod:`sinrl.train.threads`) goes to the
simulator's and the neurons' numba kernels and to torch during PPO updates (large batched
matmuls); torch runs on one thread while collecting rollouts (small batches are slower on
two).
"""

from __future__ import annotations

import math
import platform
import re
import shutil
import time
from dataclasses import asdict
from pathlib import Path
from typing import Any

import gymnasium
import numba
import numpy as np
import stable_baselines3
import torch
from stable_baselines3 import PPO
from stable_baselines3.common.callbacks import BaseCallback, CallbackList
from stable_baselines3.common.vec_env import VecMonitor

import sinrl
from sinrl.configs import check_mapping
from sinrl.envs import ObservationConfig, RewardConfig, make_vec_env
from sinrl.files import make_folder, write_json
from sinrl.policies.sarl import SarlConfig
from sinrl.sim import SimConfig
from sinrl.sim.config import SCENARIOS, check_choice, check_seed
from sinrl.snn.blocks import frozen_weights
from sinrl.train import checkpoints
from sinrl.train.algorithms import (
    ALGORITHMS,
    TRAIN_SEED_STRIDE,
    check_policy_kwargs,
    get_algorithm,
    policy_kwargs,
    with_overrides,
)
from sinrl.train.callbacks import CurveCallback
from sinrl.train.curriculum import CurriculumCallback, CurriculumConfig
from sinrl.train.imitation import IMITATION_SEED_OFFSET, ImitationConfig, imitate
from sinrl.train.io import save_policy
from sinrl.train.sarl import SarlTrainConfig, train_sarl
from sinrl.train.threads import batch_threads, set_threads, thread_budget, torch_threads

#: every algorithm ``sinrl train --algo`` accepts
TRAINABLE = (*ALGORITHMS, "sarl")


class SinrlPPO(PPO):
    """SB3 PPO that switches torch's thread count between rollouts and updates and
    quantizes the spiking weights once per rollout (they only change in :meth:`train`)."""

    def collect_rollouts(self, *args, **kwargs) -> bool:
        with frozen_weights(self.policy):
            return super().collect_rollouts(*args, **kwargs)

    def train(self) -> None:
        with torch_threads(batch_threads()):
            super().train()


def versions() -> dict[str, str]:
    return {"sinrl": sinrl.__version__, "torch": torch.__version__, "numpy": np.__version__,
            "numba": numba.__version__, "gymnasium": gymnasium.__version__,
            "stable_baselines3": stable_baselines3.__version__,
            "python": platform.python_version()}


def parse_seeds(text: str) -> list[int]:
    """``"3"`` -> [3]; ``"0-9"`` -> [0..9]; ``"1,4,7"`` -> [1, 4, 7]."""
    seeds: list[int] = []
    for part in text.split(","):
        m = re.fullmatch(r"\s*(\d+)\s*(?:-\s*(\d+)\s*)?", part)
        if not m:
            raise ValueError(f"bad seed list {text!r}; use e.g. 3, 0-9 or 1,4,7")
        lo, hi = int(m.group(1)), int(m.group(2) or m.group(1))
        if hi < lo:
            raise ValueError(f"bad seed range {part!r}: end before start")
        seeds.extend(range(lo, hi + 1))
    return seeds


def resolve_config(algo: str, scenario: str, seed: int, steps: int, n_envs: int | None,
                   human_model: str, overrides: dict[str, Any] | None,
                   threads: int | None = None) -> dict[str, Any]:
    """Every setting of a run, validated; JSON-ready. ``algo`` is a PPO algorithm or
    ``sarl`` (whose sections are ``sarl`` and ``sarl_train`` instead of ``ppo``)."""
    check_choice("algo", algo, TRAINABLE)
    check_choice("scenario", scenario, SCENARIOS)
    check_seed(seed)
    if isinstance(steps, bool) or not isinstance(steps, int) or steps <= 0:
        raise ValueError(f"steps must be a positive integer, got {steps!r}")
    sections = ({"sarl", "sarl_train"} if algo == "sarl"
                else {"ppo", "policy", "curriculum", "imitation"}) | {"sim", "reward", "obs"}
    overrides = check_mapping(overrides or {}, "config")
    unknown = set(overrides) - sections
    if unknown:
        raise ValueError(f"unknown config section(s) {sorted(unknown)} for {algo}; valid: "
                         f"{', '.join(sorted(sections))}")

    def section(name: str, defaults: dict[str, Any] | None = None) -> dict[str, Any]:
        return {**(defaults or {}), **check_mapping(overrides.get(name, {}), name)}

    sim = SimConfig.from_dict({**SimConfig(scenario=scenario, human_model=human_model).to_dict(),
                               **section("sim"), "scenario": scenario})
    reward = RewardConfig.from_dict(section("reward"))
    obs = ObservationConfig.from_dict(section("obs"))
    common = {"algo": algo, "scenario": scenario, "seed": seed, "steps": steps,
              "threads": thread_budget(threads), "sim": sim.to_dict(),
              "reward": reward.to_dict(), "obs": asdict(obs), "versions": versions()}
    if algo == "sarl":
        train = section("sarl_train")
        if n_envs is not None:
            train["n_envs"] = n_envs
        return {**common, "sarl": SarlConfig.from_dict(section("sarl")).to_dict(),
                "sarl_train": asdict(SarlTrainConfig.from_dict(train))}
    spec = get_algorithm(algo)
    ppo_values = section("ppo")
    if n_envs is not None:
        ppo_values["n_envs"] = n_envs
    ppo = with_overrides(spec.ppo, ppo_values)
    curriculum = CurriculumConfig.from_dict(section("curriculum", spec.curriculum))
    imitation = ImitationConfig.from_dict(section("imitation", spec.imitation))
    policy = section("policy", spec.policy_kwargs)
    check_policy_kwargs(spec, policy)
    return {**common, "ppo": asdict(ppo), "policy": policy,
            "imitation": imitation.to_dict(), "curriculum": curriculum.to_dict()}


def build_model(config: dict[str, Any], out: str | Path, resume: bool = False,
                progress: bool = False) -> tuple[SinrlPPO, int]:
    """The PPO model of a run (fresh, its initial policy imitated when the config asks for
    it; or loaded from its last checkpoint when ``resume``) and the steps still to train."""
    out = Path(out)
    out.mkdir(parents=True, exist_ok=True)
    torch.set_num_threads(1)
    spec = get_algorithm(config["algo"])
    ppo = with_overrides(spec.ppo, config["ppo"])
    sim = SimConfig.from_dict(config["sim"])
    obs = ObservationConfig.from_dict(config["obs"])
    reward = RewardConfig.from_dict(config["reward"])
    env = VecMonitor(make_vec_env(sim.scenario, ppo.n_envs,
                                  seed=config["seed"] * TRAIN_SEED_STRIDE, sim_config=sim,
                                  obs_config=obs, reward_config=reward))
    found = checkpoints.check_resume(out, config) if resume else None
    kwargs = policy_kwargs(spec, config["obs"], config["policy"], ppo)
    model = SinrlPPO(spec.policy, env, policy_kwargs=kwargs, seed=config["seed"],
                     device="cpu", tensorboard_log=str(out / "tb"), verbose=0,
                     **ppo.sb3_kwargs())
    if found is not None:
        state, _ = checkpoints.load_checkpoint(found, {"policy": model.policy},
                                               {"policy": model.policy.optimizer}, config)
        model.num_timesteps, model._n_updates = state["num_timesteps"], state["n_updates"]
        # fresh episodes after a resume (the envs' states are not saved): their own seeds
        env.seed(config["seed"] * TRAIN_SEED_STRIDE + 1 + model.num_timesteps)
    else:
        write_json(out / "config.json", config)
        imitation = ImitationConfig.from_dict(config.get("imitation", {}))
        if imitation.episodes > 0:
            teacher_env = make_vec_env(
                sim.scenario, ppo.n_envs,
                seed=IMITATION_SEED_OFFSET + config["seed"] * TRAIN_SEED_STRIDE,
                sim_config=sim, obs_config=obs, reward_config=reward)
            with torch_threads(batch_threads()):
                imitate(model.policy, teacher_env, imitation, ppo.gamma, config["seed"], out,
                        progress)
    return model, config["steps"] - model.num_timesteps


def save_state(model: SinrlPPO, config: dict[str, Any], out: Path) -> Path:
    """A pickle-free checkpoint of a PPO run (:mod:`sinrl.train.checkpoints`)."""
    return checkpoints.save_checkpoint(
        out / "checkpoints", model.num_timesteps, {"policy": model.policy},
        {"policy": model.policy.optimizer},
        {"num_timesteps": int(model.num_timesteps), "n_updates": int(model._n_updates)}, config)


class CheckpointEvery(BaseCallback):
    """A checkpoint after every ``steps`` env-steps or ``seconds`` of wall time, whichever
    comes first, taken between PPO updates (SB3 callback)."""

    def __init__(self, save, steps: int, seconds: float = math.inf) -> None:
        super().__init__()
        self.save, self.steps, self.seconds = save, steps, seconds
        self.last_steps, self.last_time = 0, time.monotonic()

    def _on_training_start(self) -> None:
        self.last_steps, self.last_time = self.num_timesteps, time.monotonic()

    def _on_rollout_start(self) -> None:  # the weights hold every update so far
        due = (self.num_timesteps - self.last_steps >= self.steps
               or time.monotonic() - self.last_time >= self.seconds)
        if due and self.num_timesteps > self.last_steps:
            self.save()
            self.last_steps, self.last_time = self.num_timesteps, time.monotonic()

    def _on_step(self) -> bool:
        return True


def learn(model: SinrlPPO, config: dict[str, Any], out: str | Path, remaining: int,
          progress: bool = True, checkpoint_every: int | None = None) -> None:
    """Train ``remaining`` more steps with checkpoints and the training curve."""
    out = Path(out)
    if remaining <= 0:
        return
    steps, seconds = checkpoints.interval(checkpoint_every)
    callbacks = [
        CheckpointEvery(lambda: save_state(model, config, out), steps, seconds),
        CurveCallback(out / "training_curve.csv", config["steps"], progress=progress),
    ]
    curriculum = CurriculumConfig.from_dict(config.get("curriculum", {}))
    if curriculum.fraction > 0.0:
        callbacks.append(CurriculumCallback(curriculum, SimConfig.from_dict(config["sim"]),
                                            config["steps"]))
    model.learn(remaining, callback=CallbackList(callbacks),
                reset_num_timesteps=model.num_timesteps == 0, tb_log_name="ppo")


def finish(model: SinrlPPO, config: dict[str, Any], out: str | Path) -> Path:
    """Save the resumable checkpoint and the final policy files."""
    out = Path(out)
    save_state(model, config, out)
    save_policy(model.policy, out, {"algo": config["algo"], "obs_config": config["obs"],
                                    "ppo": config["ppo"], "policy": config["policy"],
                                    "trained_on": config["scenario"], "seed": config["seed"],
                                    "timesteps": int(model.num_timesteps),
                                    "human_model": config["sim"]["human_model"]})
    return out


#: what a run folder holds (``--force`` deletes these, nothing else)
RUN_FILES = ("config.json", "training_curve.csv", "validation.csv", "imitation.csv",
             "policy.json", "model.safetensors", "checkpoints", "tb", "eval_cache")


def prepare_run_folder(out: str | Path, resume: bool = False, force: bool = False) -> Path:
    """``out`` ready for a run: created if missing; a folder that already holds a run is
    continued with ``resume``, started over with ``force`` (its run files deleted), and
    refused otherwise, so that no finished run is overwritten by mistake."""
    out = Path(out)
    found = [name for name in RUN_FILES if (out / name).exists()]
    if found and not resume:
        if not force:
            raise ValueError(f"{out} already holds a run ({', '.join(found)}); pass --resume to "
                             "continue it or --force to start over (its run files are deleted)")
        for name in found:
            path = out / name
            shutil.rmtree(path) if path.is_dir() else path.unlink()
    return make_folder(out, "run folder")


def train_run(config: dict[str, Any], out: str | Path, resume: bool = False,
              progress: bool = True, checkpoint_every: int | None = None,
              force: bool = False) -> Path:
    """Train one run described by :func:`resolve_config` into ``out``; returns ``out``.

    A folder that already holds a run needs ``resume`` (continue) or ``force`` (start over).
    Checkpoints: every ``checkpoint_every`` steps, or by default whichever comes first of
    100k steps and 5 minutes; a resume loses at most that much.
    """
    checkpoints.interval(checkpoint_every)
    check_seed(config["seed"])
    set_threads(config.get("threads") or thread_budget())
    out = prepare_run_folder(out, resume, force)
    if config["algo"] == "sarl":
        return train_sarl(config, out, resume, progress, checkpoint_every)
    model, remaining = build_model(config, out, resume, progress)
    learn(model, config, out, remaining, progress, checkpoint_every)
    return finish(model, config, out)
