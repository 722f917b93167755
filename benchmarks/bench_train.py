"""End-to-end PPO training speed on ``circle_crossing`` for every algorithm.

Each algorithm trains ``--steps`` env-steps with its paper hyperparameters (n_steps, batch
256, 4 epochs, 16 envs) through :func:`sinrl.train.runner.learn` (model construction and one
warm-up rollout outside the timer, for every contender); SB3's plain
``PPO("MlpPolicy", net_arch=[128, 128, 128, 128])`` (an ANN of the SAN's widths) runs with the
SD hyperparameters on the same batched env in the same process, one torch thread.

    python benchmarks/bench_train.py [--json] [--steps N] [--out FILE]
"""

from __future__ import annotations

import sys
import tempfile
import time
from pathlib import Path

import torch
from common import emit, parser
from stable_baselines3 import PPO
from stable_baselines3.common.vec_env import VecMonitor

import sinrl
from sinrl.train import ALGORITHMS, resolve_config
from sinrl.train.runner import build_model, learn


def sinrl_rate(algo: str, steps: int) -> float:
    """Steps/s of ``sinrl.train.learn`` (checkpoints, curve CSV, TensorBoard included);
    building the model stays outside the timer, as for the MLP."""
    config = resolve_config(algo, "circle_crossing", 0, steps, None, "orca", None)
    with tempfile.TemporaryDirectory() as tmp:
        model, _ = build_model(config, Path(tmp) / algo)
        model.learn(model.n_steps * model.n_envs)  # warm-up: compiled kernels, allocations
        config = {**config, "steps": model.num_timesteps + steps}
        start = time.perf_counter()
        learn(model, config, Path(tmp) / algo, steps, progress=False)
        return steps / (time.perf_counter() - start)


def mlp_rate(steps: int) -> float:
    ppo = ALGORITHMS["spiking-ppo-sd"].ppo
    torch.set_num_threads(1)
    env = VecMonitor(sinrl.make_vec_env("circle_crossing", ppo.n_envs, seed=0))
    model = PPO("MlpPolicy", env, policy_kwargs={"net_arch": [128, 128, 128, 128]},
                device="cpu", seed=0, **ppo.sb3_kwargs())
    model.learn(model.n_steps * model.n_envs)  # the same warm-up
    start = time.perf_counter()
    model.learn(steps, reset_num_timesteps=False)
    return steps / (time.perf_counter() - start)


def main(argv: list[str] | None = None) -> dict:
    cli = parser(__doc__)
    cli.add_argument("--steps", type=int, default=30_720)
    args = cli.parse_args(argv)
    rates = {algo: sinrl_rate(algo, args.steps) for algo in ALGORITHMS}
    rates["sb3-mlp"] = mlp_rate(args.steps)
    print("| algorithm | env-steps/s | vs sb3-mlp |")
    print("|---|---:|---:|")
    for name, v in rates.items():
        print(f"| {name} | {v:,.0f} | {v / rates['sb3-mlp']:.2f}x |")
    result = {"env_steps_per_s": {k: round(v, 1) for k, v in rates.items()},
              "steps": args.steps}
    return emit(result, args)


if __name__ == "__main__":
    main(sys.argv[1:])
