"""Evaluate any policy on a scenario: deterministic actions, batched env, fresh seeds."""

from __future__ import annotations

from pathlib import Path
from typing import Any

from sinrl.envs import ObservationConfig, make_vec_env
from sinrl.eval.metrics import summarize
from sinrl.eval.rollout import Episodes, Policy, StatePolicy, collect_episodes
from sinrl.files import make_folder, write_json
from sinrl.sim import SimConfig
from sinrl.sim.config import check_seed

#: Evaluation env ``e`` of seed ``k`` is seeded ``EVAL_SEED_OFFSET + k * 10_000 + e``.
EVAL_SEED_OFFSET = 1_000_000_000


def evaluate(policy: Policy | StatePolicy, sim: SimConfig | str, episodes: int, seed: int = 0,
             n_envs: int = 16, obs_config: ObservationConfig | None = None,
             progress: bool = False) -> tuple[dict[str, Any], Episodes]:
    """Run ``episodes`` deterministic episodes; returns ``(metrics, trajectories)``.

    ``sim``: the full simulator configuration, or a scenario name (default humans: ORCA,
    ``mixed`` awareness).
    """
    check_seed(seed)
    sim = SimConfig(scenario=sim) if isinstance(sim, str) else sim
    env = make_vec_env(sim.scenario, min(n_envs, episodes),
                       seed=EVAL_SEED_OFFSET + seed * 10_000, sim_config=sim,
                       obs_config=obs_config or ObservationConfig())
    ep = collect_episodes(env, policy, episodes, deterministic=True, progress=progress)
    metrics = summarize(ep, sim.goal_tolerance, sim.dt, sim.interaction_radius)
    metrics["sim"] = sim.to_dict()  # under which humans the numbers were made
    return metrics, ep


def write_results(out: str | Path, metrics: dict[str, Any], ep: Episodes,
                  config: dict[str, Any]) -> Path:
    """``metrics.json``, ``episodes.npz`` and ``config.json`` under ``out``."""
    out = make_folder(out)
    write_json(out / "metrics.json", metrics)
    write_json(out / "config.json", config)
    ep.save(out / "episodes.npz")
    return out
