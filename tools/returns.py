"""The return each policy collects under a reward: which behaviour the reward prefers
(docs/training.md, "Waiting outside the crowd" and "Through the crowd").

    python tools/returns.py [--episodes 200] [--scenario circle_crossing]
        [--reward paper navigation ...] MODEL ...

MODEL is a run folder or a named policy (``orca``, ``goal-seeker``, ...); ``orca-cautious``
is the imitation's teacher (the ORCA robot taking all of each avoidance). Prints, per policy,
the mean undiscounted and discounted (gamma 0.99) return over deterministic evaluation
episodes, the goal rate and the distance ratio, under each reward preset given
(``sinrl.envs.reward.REWARD_PRESETS``; the same episodes under each).
"""

from __future__ import annotations

import argparse

import numpy as np

from sinrl import seeds
from sinrl.envs import RewardConfig, make_vec_env
from sinrl.envs.reward import REWARD_PRESETS, reward_preset
from sinrl.eval.evaluate import action_config, observation_config
from sinrl.eval.rollout import act
from sinrl.policies import ModelBasedPolicy
from sinrl.sim import SimConfig
from sinrl.train import load_policy


def returns(policy, sim: SimConfig, episodes: int, gamma: float = 0.99,
            reward: RewardConfig | None = None) -> dict[str, float]:
    env = make_vec_env(sim.scenario, 16, sim_config=sim, obs_config=observation_config(policy),
                       reward_config=reward, action_config=action_config(policy))
    started = iter(range(10**9))  # episode k gets evaluation seed 0's episode seed k
    env.episode_seeds = lambda envs: [seeds.episode_seed(0, next(started)) for _ in envs]
    obs = env.reset()
    total, disc, t = np.zeros(16), np.zeros(16), np.zeros(16, int)
    done_returns, outcomes, ratios, lengths = [], [], [], []
    while len(done_returns) < episodes:
        obs, reward, done, infos = env.step(act(policy, env, obs))
        total += reward
        disc += reward * gamma ** t
        t += 1
        for e in np.flatnonzero(done):
            done_returns.append((total[e], disc[e]))
            outcomes.append(infos[e]["event"])
            ratios.append(infos[e]["episode_metrics"]["distance_ratio"])
            lengths.append(int(t[e]))
            total[e] = disc[e] = t[e] = 0
    r = np.array(done_returns[:episodes])
    return {"return": float(r[:, 0].mean()), "discounted": float(r[:, 1].mean()),
            "goal_rate": 100 * float(np.mean([o == "goal" for o in outcomes[:episodes]])),
            "dr_mean": float(np.mean(ratios[:episodes])),
            "steps": float(np.mean(lengths[:episodes]))}


def main() -> None:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--episodes", type=int, default=200)
    p.add_argument("--scenario", default="circle_crossing")
    p.add_argument("--reward", nargs="+", default=["paper"], choices=list(REWARD_PRESETS))
    p.add_argument("models", nargs="+")
    args = p.parse_args()
    sim = SimConfig(scenario=args.scenario)
    print("| policy | reward | return | discounted return | goal % | DR |\n"
          "|---|---|---:|---:|---:|---:|")
    for name in args.models:
        policy = ModelBasedPolicy("orca", responsibility=1.0) if name == "orca-cautious" \
            else load_policy(name)
        for preset in args.reward:
            r = returns(policy, sim, args.episodes, reward=reward_preset(preset))
            print(f"| {name} | {preset} | {r['return']:.2f} | {r['discounted']:.2f} | "
                  f"{r['goal_rate']:.1f} | {r['dr_mean']:.2f} |")


if __name__ == "__main__":
    main()
