"""Can a spiking actor (SFE + SAN) learn to turn toward its goal while humans are present?

A supervised probe of the network alone, no simulator: random robot observations (goal at
any bearing, 4 m at most), up to ``--humans`` random human slots (features uniform in [-2, 2],
a random count per sample, 0 to all), and a target that depends on the robot only: turn
``clip(bearing / 45°, -1, 1)``, speed ``max(cos(bearing), 0)``. Adam, MSE, batches of 256;
every 500 steps the error on robots alone and on robots among ``--humans`` humans. A
network whose state carries over the human bins must keep the goal's signal as the crowd
grows; docs/training.md has the measurements.

    python tools/turn_fit.py cuba --humans 8 --steps 1000
    python tools/turn_fit.py cuba --humans 8 --snn '{"san": {"threshold": 0.93, ...}}'
"""

from __future__ import annotations

import argparse
import json
import math
import time

import torch

from sinrl.envs.observation import ROBOT_FEATURES, ObservationConfig
from sinrl.snn.config import SNNConfig
from sinrl.snn.networks import SpikingActor

HUMAN_FEATURES = ObservationConfig().human_features  # the default observation's


def batch(size: int, humans: int, gen: torch.Generator, full: bool = False):
    """``(robot (B, 6), humans (B, H, F), mask (B, H), target (B, 2))`` in the
    observation's layout (``sinrl.envs.observation``); ``full``: every slot holds a human."""
    def uniform(*shape):
        return torch.rand(*shape, generator=gen)
    bearing = (uniform(size) * 2 - 1) * math.pi
    dist = uniform(size) * 3.9 + 0.05
    robot = torch.stack([dist, dist * torch.cos(bearing), dist * torch.sin(bearing),
                         (uniform(size) * 2 - 1) * math.pi, torch.ones(size),
                         0.3 * torch.ones(size)], 1)
    slots = max(humans, 1)
    count = torch.full((size,), humans) if full else torch.randint(0, humans + 1, (size,),
                                                                   generator=gen)
    mask = (torch.arange(slots)[None] < count[:, None]).float()
    crowd = (uniform(size, slots, HUMAN_FEATURES) * 2 - 1) * 2 * mask[:, :, None]
    target = torch.stack([torch.cos(bearing).clamp(min=0),
                          (bearing / (math.pi / 4)).clamp(-1, 1)], 1)
    return robot, crowd, mask, target


def main() -> None:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("neuron", choices=("sd", "cuba"))
    p.add_argument("--humans", type=int, default=8)
    p.add_argument("--steps", type=int, default=1000)
    p.add_argument("--lr", type=float, default=1e-3)
    p.add_argument("--snn", default="{}", help="snn_config overrides (JSON)")
    p.add_argument("--seed", type=int, default=0)
    args = p.parse_args()
    torch.set_num_threads(1)
    torch.manual_seed(args.seed)
    gen = torch.Generator().manual_seed(args.seed)
    config = SNNConfig.from_dict({"neuron": args.neuron, **(
        {"graded_spike": True} if args.neuron == "cuba" else {}), **json.loads(args.snn)})
    net = SpikingActor(ROBOT_FEATURES, HUMAN_FEATURES, config)
    opt = torch.optim.Adam(net.parameters(), lr=args.lr)
    start = time.perf_counter()
    for step in range(args.steps + 1):
        if step % 500 == 0:
            with torch.no_grad():
                robot, crowd, mask, target = batch(2048, 0, gen)
                out = net(robot, crowd, mask)
                err = ((out - target) ** 2).mean(0)
                robot, crowd, mask, target = batch(2048, args.humans, gen, full=True)
                among = ((net(robot, crowd, mask) - target) ** 2).mean(0)
            print(f"step {step}: alone MSE speed {err[0]:.3f} turn {err[1]:.3f}, "
                  f"turn std {out[:, 1].std():.2f}; among {args.humans} humans turn "
                  f"{among[1]:.3f} ({time.perf_counter() - start:.0f} s)", flush=True)
        robot, crowd, mask, target = batch(256, args.humans, gen)
        loss = ((net(robot, crowd, mask) - target) ** 2).mean()
        opt.zero_grad()
        loss.backward()
        opt.step()


if __name__ == "__main__":
    main()
