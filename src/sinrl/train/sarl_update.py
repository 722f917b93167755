"""SARL's learning steps: the ORCA demonstrations and their supervised fit (imitation), and
the TD update of the value network."""

from __future__ import annotations

import numpy as np
import torch
from tqdm.auto import tqdm

from sinrl.envs.vec_env import CrowdNavVecEnv
from sinrl.policies.model_based import ModelBasedPolicy
from sinrl.policies.sarl import SarlPolicy, ValueNetwork, state_joint
from sinrl.sim.config import SimConfig
from sinrl.train.imitation import teacher_rollouts


def demonstrations(env: CrowdNavVecEnv, n_episodes: int, gamma: float,
                   progress: bool = False) -> tuple[np.ndarray, np.ndarray]:
    """Joint states ``(M, n, 13)`` and discounted returns ``(M,)`` of ``n_episodes`` ORCA-robot
    episodes (env already seeded)."""
    states, _, returns = teacher_rollouts(
        env, ModelBasedPolicy("orca"), n_episodes, gamma,
        lambda e, _obs: state_joint(e.core.sim.state), progress, "ORCA demonstrations")
    return states, returns


def fit_values(network: ValueNetwork, states: np.ndarray, targets: np.ndarray, epochs: int,
               learning_rate: float, batch_size: int, seed: int = 0,
               progress: bool = False) -> list[float]:
    """Supervised MSE fit of ``V(states) -> targets``; returns the mean loss of each epoch."""
    optimizer = torch.optim.Adam(network.parameters(), lr=learning_rate)
    x, y = torch.from_numpy(states), torch.from_numpy(targets)
    gen = torch.Generator().manual_seed(seed)
    losses = []
    for _ in tqdm(range(epochs), desc="imitation epochs", disable=not progress):
        order = torch.randperm(len(x), generator=gen)
        total = 0.0
        for i in range(0, len(x), batch_size):
            idx = order[i:i + batch_size]
            loss = torch.nn.functional.mse_loss(network(x[idx]), y[idx])
            optimizer.zero_grad()
            loss.backward()
            optimizer.step()
            total += loss.item() * len(idx)
        losses.append(total / len(x))
    return losses


def td_update(policy: SarlPolicy, target: ValueNetwork, optimizer, batch,
              sim_config: SimConfig) -> float:
    """One step on ``(V(s) - r - bootstrap * V_target(s'))^2``, ``V_target`` clipped as in
    the lookahead (:meth:`SarlPolicy.bounded`, whose discounted ceiling needs the training
    env's ``sim_config``)."""
    state, reward, nxt, bootstrap = batch
    network = policy.network
    with torch.no_grad():
        y = reward + bootstrap * policy.bounded(target(nxt), nxt, sim_config)
    loss = torch.nn.functional.mse_loss(network(state), y)
    optimizer.zero_grad()
    loss.backward()
    optimizer.step()
    return loss.item()
