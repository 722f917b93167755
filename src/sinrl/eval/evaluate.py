"""Evaluate any policy on a scenario: deterministic actions, batched env, fresh seeds."""

from __future__ import annotations

from functools import partial
from pathlib import Path
from typing import Any

import numpy as np

from sinrl import seeds
from sinrl.configs import check_seed
from sinrl.envs import ActionConfig, ObservationConfig, make_vec_env
from sinrl.eval.energy import ObservationRecorder, energy_of_counts
from sinrl.eval.metrics import summarize
from sinrl.eval.rollout import Episodes, Policy, StatePolicy, collect_episodes
from sinrl.files import make_folder, write_json
from sinrl.sim import SimConfig


def observation_config(policy: Policy | StatePolicy) -> ObservationConfig:
    """The observation a policy was trained on: the ``observation_config`` a loaded policy
    carries (:func:`sinrl.load_policy`), else the default."""
    return getattr(policy, "observation_config", None) or ObservationConfig()


def action_config(policy: Policy | StatePolicy) -> ActionConfig:
    """How a policy's actions become commands: the ``action_config`` a loaded policy carries
    (a residual on a planner's), else direct."""
    return getattr(policy, "action_config", None) or ActionConfig()


def evaluate(policy: Policy | StatePolicy, sim: SimConfig | str, episodes: int, seed: int = 0,
             n_envs: int = 16, obs_config: ObservationConfig | None = None,
             progress: bool = False, env_seed: int | None = None
             ) -> tuple[dict[str, Any], Episodes]:
    """Run ``episodes`` deterministic episodes; returns ``(metrics, trajectories)``.

    ``sim``: the full simulator configuration, or a scenario name (default humans: ORCA,
    ``mixed`` awareness). ``obs_config``: default the policy's own. Episode ``k`` is seeded
    by :func:`sinrl.seeds.episode_seed` ``(seed, k)``, so the metrics do not depend on
    ``n_envs``; ``env_seed`` instead seeds env ``e`` with ``env_seed + e`` for all its
    episodes (SB3's convention; ``sinrl tune`` and SARL's validation).
    """
    check_seed(seed)
    sim = SimConfig(scenario=sim) if isinstance(sim, str) else sim
    env = make_vec_env(sim.scenario, min(n_envs, episodes),
                       seed=seeds.eval_seed(seed) if env_seed is None else env_seed,
                       sim_config=sim,
                       obs_config=obs_config or observation_config(policy),
                       action_config=action_config(policy))
    per_episode = None if env_seed is not None else partial(seeds.episode_seed, seed)
    ep = collect_episodes(env, policy, episodes, deterministic=True, progress=progress,
                          episode_seed=per_episode)
    metrics = summarize(ep, sim.goal_tolerance, sim.dt, sim.interaction_radius)
    metrics["sim"] = sim.to_dict()  # under which humans the numbers were made
    metrics["run"] = {"episodes": episodes, "seed": seed, "n_envs": env.num_envs,
                      "episode_seeds": "per episode" if per_episode else f"env {env_seed} + e"}
    return metrics, ep


def evaluate_with_energy(policy: Any, sim: SimConfig, episodes: int, seed: int = 0,
                         n_envs: int = 16, progress: bool = False
                         ) -> tuple[dict[str, Any], Episodes, dict[str, Any]]:
    """:func:`evaluate` a loaded policy and estimate its energy per inference on the very
    observations it acted on: ``(metrics, trajectories, energy report)``.

    Raises:
        ValueError: the policy's approach has no energy estimate (SARL, ORCA, ...).
    """
    approach = getattr(policy, "approach", None)
    if approach is None or approach.count_ops is None:
        name = approach.name if approach is not None else type(policy).__name__
        raise ValueError(f"{name} has no energy estimate; the PPO approaches have one "
                         "(spiking: events of the spiking path; si-ppo: MACs)")
    recorder = ObservationRecorder(policy)
    metrics, ep = evaluate(recorder, sim, episodes, seed, n_envs, observation_config(policy),
                           progress)
    obs = recorder.observations()
    return metrics, ep, energy_of_counts(approach.count_ops(policy, obs), len(obs))


def recorded_observations(policy: Any, episodes: int,
                          scenarios: tuple[str, ...] = ("circle_crossing", "random"),
                          seed: int = 0) -> np.ndarray:
    """``(B, D)`` the observations ``policy`` acted on in ``episodes`` deterministic
    evaluation episodes of each scenario (its default humans), in the order it saw them:
    the inputs an export's consumer must reproduce the policy on."""
    batches = []
    for scenario in scenarios:
        recorder = ObservationRecorder(policy)
        evaluate(recorder, SimConfig(scenario=scenario), episodes, seed,
                 obs_config=observation_config(policy))
        batches.append(recorder.observations())
    return np.concatenate(batches)


def write_results(out: str | Path, metrics: dict[str, Any], ep: Episodes,
                  config: dict[str, Any]) -> Path:
    """``metrics.json``, ``episodes.npz`` and ``config.json`` under ``out``."""
    out = make_folder(out)
    write_json(out / "metrics.json", metrics)
    write_json(out / "config.json", config)
    ep.save(out / "episodes.npz")
    return out
