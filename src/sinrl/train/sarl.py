"""SARL training (CrowdNav's recipe): imitation of ORCA, then value-based RL.

1. **Imitation learning**: ``il_episodes`` episodes driven by the ORCA robot policy
   (:class:`~sinrl.policies.model_based.ModelBasedPolicy`) in the batched env; every visited
   state's target is its discounted return ``sum_k gamma^k r_k`` under the
   socially integrated reward; the value network is fitted by MSE for ``il_epochs`` epochs.
2. **RL**: epsilon-greedy lookahead (``epsilon`` decays linearly from ``epsilon_start`` to
   ``epsilon_end`` over ``epsilon_decay`` env-steps), transitions in a replay memory of
   ``capacity`` states, one minibatch per vectorized step on the TD target
   ``r + gamma V_target(s')`` (``r`` alone where the episode ended; ``V_target`` clipped as
   in the lookahead), and the target network copied every ``target_update`` env-steps.
   A ``demo_fraction`` of every minibatch are demonstration states with their returns
   (CrowdNav starts RL on a memory full of its demonstrations; here they stay).
3. **Validation**: ``val_episodes`` greedy episodes on their own seeds after imitation and
   every ``val_every`` env-steps; the best network (goal % minus collision %) is saved.

Where this differs from CrowdNav, and the measurements behind each choice:
``docs/decisions.md`` (Networks and training, SARL).
The pieces: :mod:`sinrl.train.sarl_update` (demonstrations, supervised fit, TD update),
:mod:`sinrl.train.sarl_memory` (replay memory), this module (config, validation, the loop,
checkpoints on the schedule PPO uses). A run folder matches the PPO algorithms':
``config.json``, ``training_curve.csv``, ``validation.csv``, ``tb/``, ``checkpoints/``
(resumable), ``policy.json`` + ``model.safetensors``.
"""

from __future__ import annotations

import copy
import math
from collections import deque
from dataclasses import asdict, dataclass, field
from pathlib import Path
from typing import Any

import numpy as np
import torch
from torch.utils.tensorboard import SummaryWriter

from sinrl import seeds
from sinrl.configs import check_range, check_types, from_mapping
from sinrl.envs import ObservationConfig, RewardConfig, make_vec_env
from sinrl.envs.vec_env import CrowdNavVecEnv
from sinrl.files import append_line, csv_text, write_json, write_text
from sinrl.policies.sarl import SarlConfig, SarlPolicy, ValueNetwork, state_joint
from sinrl.sim import SimConfig, outcome_class
from sinrl.train import checkpoints
from sinrl.train.callbacks import CurveWriter, Report, score
from sinrl.train.io import save_policy
from sinrl.train.sarl_memory import ReplayMemory, mixed_batch
from sinrl.train.sarl_update import demonstrations, fit_values, td_update
from sinrl.train.threads import batch_threads

VAL_FIELDS = ("timesteps", "goal_rate", "collision_rate", "timeout_rate")


@dataclass(frozen=True)
class SarlTrainConfig:
    """Hyperparameters of SARL training (CrowdNav's defaults where it has one)."""

    il_episodes: int = 3000
    il_epochs: int = 50
    il_learning_rate: float = 1e-3
    learning_rate: float = 1e-4
    batch_size: int = 256
    capacity: int = 100_000
    epsilon_start: float = 0.1
    epsilon_end: float = 0.01
    epsilon_decay: int = 100_000
    target_update: int = 10_000
    n_envs: int = 32
    val_every: int = 100_000
    val_episodes: int = 100
    demo_fraction: float = 0.25

    def __post_init__(self) -> None:
        check_types(self, "sarl_train")
        for name in ("il_episodes", "il_epochs", "batch_size", "capacity", "epsilon_decay",
                     "target_update", "n_envs", "val_every", "val_episodes"):
            check_range(f"sarl_train.{name}", getattr(self, name), 0 if "il_" in name else 1)
        for name in ("il_learning_rate", "learning_rate"):
            check_range(f"sarl_train.{name}", getattr(self, name), 0.0, low_open=True)
        for name in ("epsilon_start", "epsilon_end", "demo_fraction"):
            check_range(f"sarl_train.{name}", getattr(self, name), 0.0, 1.0)

    @classmethod
    def from_dict(cls, data: dict[str, Any]) -> SarlTrainConfig:
        """From JSON; unknown keys and wrong types are refused."""
        return from_mapping(cls, data, "sarl_train")


class Curve:
    """A SARL run's :class:`~sinrl.train.callbacks.CurveWriter` (episode returns and lengths
    kept here, as SB3's episode buffer does for PPO), ``validation.csv`` and TensorBoard."""

    def __init__(self, out: Path, total: int, start: int, progress: bool) -> None:
        self.writer = CurveWriter(out / "training_curve.csv", total, start, progress)
        self.validation_path = out / "validation.csv"
        if not self.validation_path.exists():
            write_text(self.validation_path, csv_text([VAL_FIELDS]))
        self.board = SummaryWriter(str(out / "tb" / "sarl"))
        self.returns: deque[float] = deque(maxlen=100)
        self.lengths: deque[int] = deque(maxlen=100)

    def episode(self, outcome: str, ret: float, length: int) -> None:
        self.writer.episode(outcome)
        self.returns.append(ret)
        self.lengths.append(length)

    def row(self, steps: int, loss: float, epsilon: float) -> dict[str, float]:
        reward = float(np.mean(self.returns)) if self.returns else float("nan")
        length = float(np.mean(self.lengths)) if self.lengths else float("nan")
        scalars = self.writer.row(steps, reward, length)
        scalars.update({"rollout/ep_rew_mean": reward, "train/loss": loss,
                        "train/epsilon": epsilon})
        for k, v in scalars.items():
            self.board.add_scalar(k, v, steps)
        return scalars

    def validation(self, steps: int, rates: dict[str, float]) -> None:
        for k, v in rates.items():
            self.board.add_scalar(f"validation/{k}", v, steps)
        append_line(self.validation_path, csv_text([[steps, *rates.values()]]))

    def close(self) -> None:
        self.writer.close()
        self.board.close()


def epsilon_at(steps: int, cfg: SarlTrainConfig) -> float:
    frac = min(steps / cfg.epsilon_decay, 1.0)
    return cfg.epsilon_start + frac * (cfg.epsilon_end - cfg.epsilon_start)


def validate(policy: SarlPolicy, env: CrowdNavVecEnv, episodes: int,
             seed: int) -> dict[str, float]:
    """Outcome rates (%) of ``episodes`` greedy episodes, split evenly over the envs; the env
    is reseeded with ``seed`` each time, so every checkpoint meets the same episodes."""
    env.seed(seed)
    env.reset()
    n = env.num_envs
    quota = episodes // n + (np.arange(n) < episodes % n)
    finished = np.zeros(n, np.int64)
    counts = {"goal": 0, "collision": 0, "timeout": 0}
    while np.any(finished < quota):
        _, _, done, infos = env.step(policy.predict_state(env.core.sim.state,
                                                          env.core.sim_config))
        for e in np.flatnonzero(done & (finished < quota)):
            counts[outcome_class(infos[e]["episode_metrics"]["outcome"])] += 1
            finished[e] += 1
    return {f"{k}_rate": 100.0 * v / episodes for k, v in counts.items()}


@dataclass
class Progress:
    """Everything a checkpoint holds besides the weights."""

    steps: int = 0
    il_losses: list[float] = field(default_factory=list)
    validation: list[dict[str, float]] = field(default_factory=list)  # steps and rates
    best_step: int = -1
    best_score: float = -math.inf


def _checkpoint(out: Path, network, target, optimizer, best, progress: Progress,
                config: dict[str, Any]) -> None:
    checkpoints.save_checkpoint(out / "checkpoints", progress.steps,
                                {"network": network, "target": target},
                                {"optimizer": optimizer}, {"progress": asdict(progress)}, config,
                                extra={"best": best})


def train_sarl(config: dict[str, Any], out: str | Path, resume: bool = False,
               progress: bool = True, checkpoint_every: int | None = None,
               report: Report | None = None) -> Path:
    """Train SARL as described by :func:`sinrl.train.approaches.resolve_config` (algo ``sarl``)
    into ``out``; ``config["steps"]`` counts RL env-steps (imitation comes first).

    The saved policy is the checkpoint with the best validation score (goal % minus
    collision %; ``val_episodes`` greedy episodes on validation seeds every ``val_every``
    env-steps, the imitation-only network included), as CrowdNav's validation does;
    ``policy.json`` records every validation and the chosen step.
    """
    out = Path(out)
    out.mkdir(parents=True, exist_ok=True)
    torch.set_num_threads(batch_threads())  # the lookahead batches are large (E x 102 x n)
    cfg = SarlTrainConfig.from_dict(config["sarl_train"])
    sarl = SarlConfig.from_dict(config["sarl"])
    sim, reward_cfg = SimConfig.from_dict(config["sim"]), RewardConfig.from_dict(config["reward"])
    torch.manual_seed(config["seed"])
    network = ValueNetwork(sarl)
    optimizer = torch.optim.Adam(network.parameters(), lr=cfg.learning_rate)
    env = make_vec_env(sim.scenario, cfg.n_envs, seed=seeds.train_seed(config["seed"]),
                       sim_config=sim, reward_config=reward_cfg)
    val_env = make_vec_env(sim.scenario, min(cfg.n_envs, cfg.val_episodes),
                           sim_config=sim, reward_config=reward_cfg)
    latest = checkpoints.check_resume(out, config) if resume else None
    if latest is not None:
        target = copy.deepcopy(network)
        state, extra, _ = checkpoints.load_newest(
            latest.parent, {"network": network, "target": target}, {"optimizer": optimizer},
            config, extra=("best",))
        best, run = extra["best"], Progress(**state["progress"])
    # the same seeded env gives the same demonstrations again on a resume
    demos = demonstrations(env, cfg.il_episodes, sarl.gamma, progress) \
        if cfg.il_episodes > 0 and (latest is None or cfg.demo_fraction > 0) else None
    if latest is None:
        write_json(out / "config.json", config)
        run = Progress()
        if demos is not None:
            run.il_losses = fit_values(network, *demos, cfg.il_epochs, cfg.il_learning_rate,
                                       cfg.batch_size, config["seed"], progress)
        target, best = copy.deepcopy(network), copy.deepcopy(network.state_dict())
    policy = SarlPolicy(network, reward_cfg)
    best = rl_loop(env, val_env, policy, target, optimizer, cfg, run, best, config["steps"],
                   out, config, progress, checkpoint_every,
                   demos if cfg.demo_fraction > 0 else None, report)
    network.load_state_dict(best)
    spec = {"algo": "sarl", "obs_config": asdict(ObservationConfig()), "sarl": sarl.to_dict(),
            "sarl_train": asdict(cfg), "reward": reward_cfg.to_dict(),
            "trained_on": config["scenario"], "seed": config["seed"],
            "timesteps": config["steps"], "human_model": sim.human_model,
            "il_losses": run.il_losses, "selected_step": run.best_step,
            "validation": run.validation}
    save_policy(network, out, spec)
    return out


def _validate_and_keep(policy, val_env, cfg, run: Progress, best, curve, seed: int) -> dict:
    """Validate the current weights; returns the best weights so far."""
    rates = validate(policy, val_env, cfg.val_episodes,
                     seeds.validation_seed(seed))
    run.validation.append({"steps": run.steps, **rates})
    score = rates["goal_rate"] - rates["collision_rate"]
    curve.validation(run.steps, rates)
    if score >= run.best_score:  # ties: the later, longer-trained network
        run.best_score, run.best_step = score, run.steps
        best = copy.deepcopy(policy.network.state_dict())
    return best


def rl_loop(env: CrowdNavVecEnv, val_env: CrowdNavVecEnv, policy: SarlPolicy,
            target: ValueNetwork, optimizer, cfg: SarlTrainConfig, run: Progress, best: dict,
            total: int, out: Path, config: dict[str, Any], progress: bool,
            checkpoint_every: int | None, demos: tuple[np.ndarray, np.ndarray] | None = None,
            report: Report | None = None) -> dict:
    """Epsilon-greedy RL from ``run.steps`` to ``total`` env-steps (see the module
    docstring); returns the best validated weights."""
    network, sim, seed = policy.network, env.core.sim_config, config["seed"]
    schedule = checkpoints.Schedule(checkpoint_every, run.steps)
    rng = np.random.default_rng([seed, run.steps])
    env.seed(seeds.resumed_seed(seed, run.steps))  # fresh episodes after imitation or a resume
    env.reset()
    memory = ReplayMemory(cfg.capacity, sim.agents - 1)
    curve = Curve(out, total, run.steps, progress)
    if not run.validation:
        best = _validate_and_keep(policy, val_env, cfg, run, best, curve, seed)
    ep_return, ep_length = np.zeros(env.num_envs), np.zeros(env.num_envs, np.int64)
    loss, last_row = float("nan"), run.steps
    joint = state_joint(env.core.sim.state)
    while run.steps < total:
        state = env.core.sim.state
        epsilon = epsilon_at(run.steps, cfg)
        action = policy.predict_state(state, sim, epsilon=epsilon, rng=rng)
        _, reward, done, infos = env.step(action)
        bootstrap = np.where(done, 0.0, policy.config.gamma)
        # after an end the env has reset: that s' is the next episode's start (not bootstrapped)
        nxt = state_joint(env.core.sim.state)
        memory.push(joint, reward, nxt, bootstrap)
        joint = nxt
        ep_return += reward
        ep_length += 1
        for e in np.flatnonzero(done):
            curve.episode(infos[e]["episode_metrics"]["outcome"], ep_return[e], ep_length[e])
            ep_return[e], ep_length[e] = 0.0, 0
        prev = run.steps
        run.steps += env.num_envs
        curve.writer.bar.update(env.num_envs)
        if memory.size >= cfg.batch_size:
            batch = mixed_batch(memory, demos, cfg.batch_size, cfg.demo_fraction, rng)
            loss = td_update(policy, target, optimizer, batch, sim)
        if run.steps // cfg.target_update > prev // cfg.target_update:
            target.load_state_dict(network.state_dict())
        if run.steps - last_row >= 4096 or run.steps >= total:
            scalars = curve.row(run.steps, loss, epsilon)
            if report is not None:
                report(run.steps, score(scalars))
            last_row = run.steps
        if run.steps // cfg.val_every > prev // cfg.val_every or run.steps >= total:
            best = _validate_and_keep(policy, val_env, cfg, run, best, curve, seed)
        if schedule.due(run.steps) or run.steps >= total:
            _checkpoint(out, network, target, optimizer, best, run, config)
            schedule.mark(run.steps)
    curve.close()
    return best
