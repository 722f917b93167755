"""What a Spiking-PPO-SD update's time is made of (docs/benchmarks.md): one dense product at
a minibatch's shape against a large one (how close the small products run to the core's
peak) and against the sigma-delta kernels, and how many of the dense layers' inputs are
non-zero on observations the policy acted on (whether sparse products could pay).

    python tools/research/update_costs.py [MODEL ...] [--bins 8] [--batch 256]

One thread; the figures are of this run, so compare them with each other.
"""

from __future__ import annotations

import argparse
import time

import numba
import numpy as np
import torch

from sinrl import load_policy
from sinrl.envs.observation import split_observation
from sinrl.eval.evaluate import recorded_observations
from sinrl.snn import kernels
from sinrl.snn.inference import SDInference, Trace


def per_call(fn, repeats: int = 100) -> float:
    """Seconds per call of ``fn`` (after one warm-up call)."""
    fn()
    start = time.perf_counter()
    for _ in range(repeats):
        fn()
    return (time.perf_counter() - start) / repeats


def products_and_kernels(bins: int, batch: int, width: int = 128) -> None:
    rng = np.random.default_rng(0)
    x = (0.1 * rng.standard_normal((bins, batch, width))).astype(np.float32)
    bias, theta = np.zeros(width, np.float32), np.float32(0.01)
    events, active, grad = np.zeros_like(x), np.zeros(x.shape, np.uint8), np.zeros_like(x)
    none3, none2 = np.zeros((0, 0, 0), np.float32), np.zeros((0, 0), np.float32)
    forward = per_call(lambda: kernels.sd_forward(x, bias, theta, True, True, events, active,
                                                  none3))
    backward = per_call(lambda: kernels.sd_backward(x, active, True, grad, none2, none2))
    small_a, small_b = torch.randn(bins * batch, width), torch.randn(width, width)
    small = per_call(lambda: small_a @ small_b)
    big_a = torch.randn(2048, 2048)
    big = per_call(lambda: big_a @ big_a, 5)
    flops = 2 * bins * batch * width * width
    print(f"({bins * batch}, {width}) x ({width}, {width}) product: {small * 1e3:.2f} ms, "
          f"{flops / small / 1e9:.0f} GFLOP/s (2048^3: {2 * 2048**3 / big / 1e9:.0f} GFLOP/s); "
          f"sigma-delta kernels: forward {forward * 1e3:.2f} ms, backward {backward * 1e3:.2f} ms")


def event_density(model: str, episodes: int = 2) -> None:
    policy = load_policy(model)
    obs = torch.as_tensor(recorded_observations(policy, episodes))
    extractor = policy.features_extractor
    robot, humans, mask = split_observation(obs, extractor.obs_config)
    plan = SDInference.from_blocks(extractor.sfe.blocks, policy.mlp_extractor.san.blocks)
    trace = Trace()
    plan(robot, humans, mask, trace)
    shares = ", ".join(f"{np.count_nonzero(np.asarray(i)) / np.asarray(i).size:.0%}"
                       for i in trace.inputs)
    print(f"{model}: non-zero inputs of the dense layers over {len(obs)} inferences: {shares}")


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("models", nargs="*", default=["docs/results/spiking-ppo-sd"])
    parser.add_argument("--bins", type=int, default=8)
    parser.add_argument("--batch", type=int, default=256)
    args = parser.parse_args()
    torch.set_num_threads(1)
    numba.set_num_threads(1)
    products_and_kernels(args.bins, args.batch)
    for model in args.models:
        event_density(model)


if __name__ == "__main__":
    main()
