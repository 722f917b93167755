"""Imitation of a model-based teacher: the initial policy of the PPO algorithms.

1. ``episodes`` episodes of the teacher (the ORCA robot, by default the cautious variant that
   takes all of each avoidance, ``responsibility`` 1) in the run's own scenario and crowd,
   on seeds of their own; every visited observation is kept with the teacher's normalized
   action and the discounted return of the socially integrated reward that followed it.
2. ``epochs`` epochs of supervised learning on them (Adam, ``learning_rate``, minibatches of
   ``batch_size``): the policy's action mean regresses onto the teacher's actions and its
   value onto the returns (MSE each, summed), through the same spiking blocks and
   surrogate gradients as PPO's updates.
3. PPO starts from there.

Why (measured, ``docs/training.md``): among humans that often do not yield, PPO from the
paper's initial policy (drive straight at ``v_pref``) learns to drive straight faster
(32 % goal after 1.3M steps under ``mixed``); with more steering or speed noise it settles on
standing still (99 % timeouts); a curriculum from yielding humans loses its goal rate as the
blind share grows. Avoiding a human that does not yield means slowing, waiting or turning
well before the encounter, a behaviour too far from driving straight to be found by local
exploration; the teacher shows it, and PPO then improves on the teacher.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import asdict, dataclass, replace
from pathlib import Path
from typing import Any

import numpy as np
import torch
from tqdm.auto import tqdm

from sinrl.configs import check_choice, check_range, check_types, from_mapping
from sinrl.envs.vec_env import CrowdNavVecEnv
from sinrl.files import csv_text, replacing, write_text
from sinrl.policies.model_based import ROBOT_MODELS, ModelBasedPolicy
from sinrl.snn.blocks import frozen_weights
from sinrl.train import checkpoints


@dataclass(frozen=True)
class ImitationConfig:
    """The teacher and the supervised fit (``episodes = 0``: no imitation)."""

    episodes: int = 0
    teacher: str = "orca"
    responsibility: float = 1.0
    epochs: int = 20
    batch_size: int = 256
    learning_rate: float = 1e-3
    value_weight: float = 1.0
    dagger_rounds: int = 0
    dagger_episodes: int = 250
    dagger_epochs: int = 5

    def __post_init__(self) -> None:
        check_types(self, "imitation")
        check_range("imitation.episodes", self.episodes, 0)
        check_choice("imitation teacher", self.teacher, ROBOT_MODELS)
        check_range("imitation.responsibility", self.responsibility, 0.0, 1.0, low_open=True)
        for name, high in (("epochs", 10_000), ("batch_size", 1_000_000),
                           ("dagger_episodes", 1_000_000), ("dagger_epochs", 10_000)):
            check_range(f"imitation.{name}", getattr(self, name), 1, high)
        check_range("imitation.episodes", self.episodes, 0, 1_000_000)
        check_range("imitation.dagger_rounds", self.dagger_rounds, 0, 100)
        check_range("imitation.learning_rate", self.learning_rate, 0.0, low_open=True)
        check_range("imitation.value_weight", self.value_weight, 0.0)

    def to_dict(self) -> dict[str, Any]:
        return asdict(self)

    @classmethod
    def from_dict(cls, data: dict[str, Any]) -> ImitationConfig:
        """From JSON; unknown keys and wrong types are refused."""
        return from_mapping(cls, data, "imitation")


def discounted_returns(rewards: np.ndarray, discount: float) -> np.ndarray:
    """``G_t = r_t + discount G_{t+1}`` of one episode's rewards ``(L,)``."""
    out = np.empty(len(rewards))
    total = 0.0
    for t in range(len(rewards) - 1, -1, -1):
        total = rewards[t] + discount * total
        out[t] = total
    return out


def teacher_rollouts(env: CrowdNavVecEnv, teacher: ModelBasedPolicy, n_episodes: int,
                     gamma: float, record: Callable[[CrowdNavVecEnv, np.ndarray], np.ndarray],
                     progress: bool = False, desc: str = "teacher episodes",
                     driver: Callable[[np.ndarray], np.ndarray] | None = None
                     ) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """``n_episodes`` episodes (env seeded, not yet reset) driven by ``teacher``, or by
    ``driver(obs) -> actions`` (DAgger: the student drives, the teacher labels).

    Returns ``record(env, obs)``'s per-env rows stacked over every visited step ``(M, ...)``,
    the teacher's actions there ``(M, 2)`` and the discounted returns that followed in the
    driven episodes ``(M,)``.
    """
    config = env.core.sim_config
    obs = env.reset()
    rows: list[list[tuple[np.ndarray, np.ndarray, float]]] = [[] for _ in range(env.num_envs)]
    kept: list[tuple[np.ndarray, np.ndarray, np.ndarray]] = []
    bar = tqdm(total=n_episodes, desc=desc, disable=not progress)
    while len(kept) < n_episodes:
        seen = record(env, obs)
        action = teacher.predict_state(env.core.sim.state, config)
        driven = action if driver is None else np.asarray(driver(obs), dtype=np.float32)
        obs, reward, done, _ = env.step(driven)
        for e in range(env.num_envs):
            rows[e].append((seen[e], action[e], float(reward[e])))
            if done[e]:
                if len(kept) < n_episodes:
                    states, actions, rewards = zip(*rows[e], strict=True)
                    kept.append((np.stack(states), np.stack(actions),
                                 discounted_returns(np.array(rewards), gamma)))
                    bar.update(1)
                rows[e] = []
    bar.close()
    return (np.concatenate([k[0] for k in kept]), np.concatenate([k[1] for k in kept]),
            np.concatenate([k[2] for k in kept]).astype(np.float32))


def mixed_rollouts(env: Any, teacher: ModelBasedPolicy, n_episodes: int, gamma: float,
                   record: Callable[[CrowdNavVecEnv, np.ndarray], np.ndarray],
                   progress: bool = False, desc: str = "teacher episodes",
                   driver: Callable[[np.ndarray], np.ndarray] | None = None
                   ) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """:func:`teacher_rollouts` on ``env``, or on each part of a training mix
    (:class:`~sinrl.envs.mixture.MixtureVecEnv`) with the episodes shared as its
    environments are (at least one each), the parts' rows one after the other."""
    parts = getattr(env, "parts", None)
    if parts is None:
        return teacher_rollouts(env, teacher, n_episodes, gamma, record, progress, desc, driver)
    total = sum(p.num_envs for p in parts)
    found = [teacher_rollouts(part, teacher, max(1, round(n_episodes * part.num_envs / total)),
                              gamma, record, progress,
                              f"{desc}: {part.core.sim_config.scenario}", driver)
             for part in parts]
    return tuple(np.concatenate(columns) for columns in zip(*found, strict=True))


def latents(policy, obs: torch.Tensor) -> tuple[torch.Tensor, torch.Tensor]:
    """An SB3 policy's ``(latent_pi, latent_vf)``; the spiking policies' own fast path
    (``SpikingActorCriticPolicy.latents``) where they have one."""
    own = getattr(policy, "latents", None)
    return own(obs) if own is not None else policy.mlp_extractor(policy.extract_features(obs))


def fit_policy(policy, obs: np.ndarray, actions: np.ndarray, returns: np.ndarray,
               config: ImitationConfig, seed: int = 0, progress: bool = False,
               saved: Path | None = None, run_config: dict[str, Any] | None = None
               ) -> list[dict[str, float]]:
    """Regress an SB3 ``ActorCriticPolicy``'s action mean onto ``actions`` and its value onto
    ``returns``; returns each epoch's mean losses.

    With ``saved`` (a folder) the fit checkpoints itself after every epoch there
    (:mod:`sinrl.train.checkpoints`, checked against ``run_config``) and continues from the
    newest intact checkpoint it finds: a killed fit loses at most one epoch. Epoch ``k``
    shuffles with its own generator (``seed``, ``k``), so a continued fit is the fit that
    was interrupted.
    """
    policy.set_training_mode(True)
    optimizer = torch.optim.Adam(policy.parameters(), lr=config.learning_rate)
    x, a = torch.as_tensor(obs, dtype=torch.float32), torch.as_tensor(actions)
    g = torch.as_tensor(returns)
    history: list[dict[str, float]] = []
    if saved is not None and checkpoints.checkpoints(saved):
        state, _, _ = checkpoints.load_newest(saved, {"policy": policy},
                                              {"policy": optimizer}, run_config or {})
        history = state["history"]
    for epoch in tqdm(range(len(history), config.epochs), desc="imitation",
                      disable=not progress, initial=len(history), total=config.epochs):
        generator = torch.Generator().manual_seed(seed * 1_000_003 + epoch)
        order = torch.randperm(len(x), generator=generator)
        sums = np.zeros(2)
        for lo in range(0, len(x), config.batch_size):
            idx = order[lo:lo + config.batch_size]
            latent_pi, latent_vf = latents(policy, x[idx])
            mean = policy.action_net(latent_pi)
            value = policy.value_net(latent_vf).squeeze(-1)
            pi_loss = torch.mean((mean - a[idx]) ** 2)
            vf_loss = torch.mean((value - g[idx]) ** 2)
            optimizer.zero_grad()
            (pi_loss + config.value_weight * vf_loss).backward()
            optimizer.step()
            sums += [pi_loss.item() * len(idx), vf_loss.item() * len(idx)]
        history.append({"epoch": epoch + 1, "action_mse": sums[0] / len(x),
                        "value_mse": sums[1] / len(x)})
        if saved is not None:
            checkpoints.save_checkpoint(saved, epoch + 1, {"policy": policy},
                                        {"policy": optimizer}, {"history": history},
                                        run_config or {})
    policy.set_training_mode(False)
    return history


#: where a run keeps its imitation's dataset and fit checkpoints (``imitation/``)
FOLDER = "imitation"


def imitate(policy, env: CrowdNavVecEnv, config: ImitationConfig, gamma: float, seed: int,
            out: Path, progress: bool = False, run_config: dict[str, Any] | None = None
            ) -> list[dict[str, float]]:
    """Steps 1-2 of the module docstring on ``policy``, then ``dagger_rounds`` rounds of
    DAgger (Ross et al. 2011): the student drives ``dagger_episodes`` episodes, the teacher
    labels every state it visits, and the student refits on everything gathered so far for
    ``dagger_epochs`` epochs (its value on the returns of its own episodes). Writes
    ``out/imitation.csv``.

    Each round's dataset is kept under ``out/imitation/`` and every fit checkpoints each
    epoch beside it, so an imitation killed half-way continues where it stopped when called
    again on the same ``out``.
    """
    folder = out / FOLDER
    folder.mkdir(parents=True, exist_ok=True)
    teacher = ModelBasedPolicy(config.teacher, responsibility=config.responsibility)

    def student(obs: np.ndarray) -> np.ndarray:
        with frozen_weights(policy), torch.no_grad():
            return policy.predict(obs, deterministic=True)[0]

    data = [_dataset(folder / "dataset.npz", lambda: mixed_rollouts(
        env, teacher, config.episodes, gamma, lambda _env, o: o, progress,
        "teacher episodes"))]
    history = fit_policy(policy, *data[0], config, seed, progress, saved=folder / "fit",
                         run_config=run_config)
    rows = [{"round": 0, **h} for h in history]
    for k in range(1, config.dagger_rounds + 1):
        data.append(_dataset(folder / f"dagger_{k}.npz", lambda k=k: mixed_rollouts(
            env, teacher, config.dagger_episodes, gamma, lambda _env, o: o, progress,
            f"DAgger round {k}", driver=student)))
        merged = [np.concatenate(parts) for parts in zip(*data, strict=True)]
        refit = replace(config, epochs=config.dagger_epochs)
        history = fit_policy(policy, *merged, refit, seed + 1_000 * k, progress,
                             saved=folder / f"fit_dagger_{k}", run_config=run_config)
        rows += [{"round": k, **h} for h in history]
    fields = ("round", "epoch", "action_mse", "value_mse")
    write_text(out / "imitation.csv",
               csv_text([fields, *([row[f] for f in fields] for row in rows)]))
    return rows


def _dataset(path: Path, collect: Callable[[], tuple[np.ndarray, ...]]
             ) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """``(obs, actions, returns)`` from ``path``, or collected and saved there."""
    if path.exists():
        with np.load(path) as saved:
            return saved["obs"], saved["actions"], saved["returns"]
    obs, actions, returns = collect()
    with replacing(path) as tmp:
        with tmp.open("wb") as f:
            np.savez(f, obs=obs, actions=actions, returns=returns)
    return obs, actions, returns
