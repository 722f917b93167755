"""Evaluation throughput of the state-planning baselines in the batched env.

SARL's lookahead scores every action of every env in one forward pass of the value network
(``E x 102`` predicted states); ORCA and SFM robots run the simulator's compiled human models.
Setting: ``circle_crossing`` (8 agents), deterministic actions, episodes auto-reset, an
untrained SARL network (the cost does not depend on the weights), torch on 2 threads.

    python benchmarks/bench_baselines.py [--json] [--seconds S] [--out FILE]
"""

from __future__ import annotations

import sys
import time

import torch
from common import emit, parser

import sinrl
from sinrl.policies import ModelBasedPolicy, SarlPolicy, ValueNetwork


def rate(policy, n_envs: int, seconds: float) -> float:
    """Env-steps/s of ``policy`` acting in ``n_envs`` batched envs."""
    env = sinrl.make_vec_env("circle_crossing", n_envs, seed=0)
    env.reset()
    core = env.core

    def one() -> None:
        env.step(policy.predict_state(core.sim.state, core.sim_config))

    for _ in range(5):  # warm-up
        one()
    steps, start = 0, time.perf_counter()
    while time.perf_counter() - start < seconds:
        one()
        steps += 1
    return steps * n_envs / (time.perf_counter() - start)


def main(argv: list[str] | None = None) -> dict:
    cli = parser(__doc__)
    cli.add_argument("--seconds", type=float, default=3.0)
    args = cli.parse_args(argv)
    torch.set_num_threads(2)
    torch.manual_seed(0)
    policies = {"sarl": SarlPolicy(ValueNetwork()), "orca": ModelBasedPolicy("orca"),
                "sfm": ModelBasedPolicy("sfm")}
    result: dict = {"env_steps_per_s": {}, "scenario": "circle_crossing"}
    print("| policy | n_envs | env-steps/s |")
    print("|---|---:|---:|")
    for name, policy in policies.items():
        for n in (1, 16, 64):
            v = rate(policy, n, args.seconds)
            result["env_steps_per_s"].setdefault(name, {})[str(n)] = round(v, 1)
            print(f"| {name} | {n} | {v:,.0f} |")
    return emit(result, args)


if __name__ == "__main__":
    main(sys.argv[1:])
