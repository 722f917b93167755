"""Spiking path speed: SFE + SAN (SD and CUBA, 9 humans) next to a plain ReLU MLP.

The MLP has the same widths and is applied at every time bin (the same multiply-accumulates,
no spiking logic), then averaged over the valid bins. Reported: inference latency at batch 1
and 16, forward + backward time at batch 256, all with ``torch.set_num_threads(1)``; for SD
also the lean inference path that rollouts and evaluations take
(:class:`sinrl.snn.inference.SDInference`) and the fused path that PPO updates take
(:func:`sinrl.snn.sd_path.sd_path`, forward + backward).

    python benchmarks/bench_snn.py [--json] [--repeats N] [--threads N] [--out FILE]
"""

from __future__ import annotations

import sys
import time

import torch
from common import emit, parser
from torch import nn

from sinrl.envs import ObservationConfig
from sinrl.snn.config import SNNConfig
from sinrl.snn.inference import SDInference
from sinrl.snn.networks import SpikingActor, stack_agents, valid_window, window_mean
from sinrl.snn.sd_path import sd_path

OBS = ObservationConfig(max_humans=9)


class PerBinMLP(nn.Module):
    """ReLU MLP of the SFE + SAN widths applied to every bin of ``stack_agents``."""

    def __init__(self, cfg: SNNConfig) -> None:
        super().__init__()
        widths = [6 + OBS.human_features, *cfg.sfe_layers, *cfg.san_layers]
        layers: list[nn.Module] = []
        for a, b in zip(widths[:-1], widths[1:], strict=True):
            layers += [nn.Linear(a, b), nn.ReLU()]
        self.net = nn.Sequential(*layers, nn.Linear(widths[-1], cfg.action_dim))

    def forward(self, robot, humans, mask):
        x = stack_agents(robot, humans, mask).transpose(1, 2)  # (B, T, H_in)
        return window_mean(self.net(x).transpose(1, 2), valid_window(mask, 0, x.shape[1]))


def inputs(batch: int):
    g = torch.Generator().manual_seed(0)
    robot = torch.rand(batch, 6, generator=g) * 2 - 1
    humans = torch.rand(batch, OBS.max_humans, OBS.human_features, generator=g) * 4 - 2
    return robot, humans, torch.ones(batch, OBS.max_humans)


def timed(fn, repeats: int) -> float:
    for _ in range(3):
        fn()
    best = float("inf")
    for _ in range(repeats):
        start = time.perf_counter()
        fn()
        best = min(best, time.perf_counter() - start)
    return best * 1e3


def measure(net: nn.Module, repeats: int) -> dict[str, float]:
    out = {}
    for batch in (1, 16):
        args = inputs(batch)
        with torch.no_grad():
            out[f"infer_b{batch}_ms"] = timed(lambda args=args: net(*args), repeats)
    args = inputs(256)

    def step():
        net.zero_grad(set_to_none=True)
        net(*args).pow(2).mean().backward()

    out["fwd_bwd_b256_ms"] = timed(step, repeats)
    return out


def main(argv: list[str] | None = None) -> dict:
    cli = parser(__doc__)
    cli.add_argument("--repeats", type=int, default=30)
    cli.add_argument("--threads", type=int, default=1)
    args = cli.parse_args(argv)
    torch.set_num_threads(args.threads)
    torch.manual_seed(0)
    nets = {"sd": SpikingActor(6, OBS.human_features, SNNConfig(neuron="sd")),
            "cuba": SpikingActor(6, OBS.human_features, SNNConfig(neuron="cuba")),
            "mlp": PerBinMLP(SNNConfig())}
    results = {name: measure(net, args.repeats) for name, net in nets.items()}
    lean = SDInference.from_blocks(list(nets["sd"].sfe.blocks), list(nets["sd"].san.blocks))
    for batch in (1, 16):
        parts = inputs(batch)
        results["sd"][f"lean_infer_b{batch}_ms"] = timed(lambda parts=parts: lean(*parts),
                                                         args.repeats)
    sd_net, parts = nets["sd"], inputs(256)

    def fused_step():
        sd_net.zero_grad(set_to_none=True)
        sd_path(list(sd_net.sfe.blocks), list(sd_net.san.blocks), *parts)[0].pow(2).mean() \
            .backward()

    results["sd"]["fused_fwd_bwd_b256_ms"] = timed(fused_step, args.repeats)
    print("| network | infer b=1 (ms) | infer b=16 (ms) | fwd+bwd b=256 (ms) |")
    print("|---|---:|---:|---:|")
    for name, r in results.items():
        print(f"| {name} | {r['infer_b1_ms']:.3f} | {r['infer_b16_ms']:.3f} | "
              f"{r['fwd_bwd_b256_ms']:.3f} |")
    mlp = results["mlp"]["fwd_bwd_b256_ms"]
    summary = {**results, "threads": args.threads,
               "sd_fwd_bwd_over_mlp": round(results["sd"]["fwd_bwd_b256_ms"] / mlp, 2),
               "cuba_fwd_bwd_over_mlp": round(results["cuba"]["fwd_bwd_b256_ms"] / mlp, 2)}
    sd = results["sd"]
    print(f"| sd, lean inference | {sd['lean_infer_b1_ms']:.3f} | {sd['lean_infer_b16_ms']:.3f} "
          "| — |")
    print(f"| sd, fused path (PPO update) | — | — | {sd['fused_fwd_bwd_b256_ms']:.3f} |")
    print(f"SD fwd+bwd / MLP: {summary['sd_fwd_bwd_over_mlp']}x (target <= 3); "
          f"CUBA: {summary['cuba_fwd_bwd_over_mlp']}x")
    return emit(summary, args)


if __name__ == "__main__":
    main(sys.argv[1:])
