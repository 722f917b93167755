"""How far the actor's and the critic's gradients reach into a spiking policy
(docs/training.md, "Why Spiking-PPO-CUBA did not learn").

The cautious ORCA robot drives ``--episodes`` circle-crossing episodes; the policy imitates
them for ``--epochs`` epochs; then, on 1,024 of its observations, the gradient norms of the
value loss and of a policy loss ``-mean(log pi(a) A)`` with unit random advantages are
measured on the SFE's and the SAN's parameters.

    python tools/gradient_flow.py [--episodes 100] [--epochs 3] [VARIANT=JSON ...]

Each ``VARIANT`` is ``name={"algo": ..., "snn_config": {...}}``; without any, SD and CUBA
with the paper's settings and CUBA with graded spikes.
"""

from __future__ import annotations

import argparse
import json

import torch

from sinrl.envs import make_vec_env
from sinrl.policies.model_based import ModelBasedPolicy
from sinrl.sim import SimConfig
from sinrl.train.approaches import resolve_config
from sinrl.train.imitation import ImitationConfig, fit_policy, teacher_rollouts
from sinrl.train.runner import build_ppo_policy

DEFAULT = {"sd": {"algo": "spiking-ppo-sd"}, "cuba": {"algo": "spiking-ppo-cuba"},
           "cuba_graded": {"algo": "spiking-ppo-cuba",
                           "snn_config": {"neuron": "cuba", "graded_spike": True}}}


def norm(params) -> float:
    return float(sum(float((p.grad ** 2).sum()) for p in params if p.grad is not None) ** 0.5)


def main() -> None:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--episodes", type=int, default=100)
    p.add_argument("--epochs", type=int, default=3)
    p.add_argument("variants", nargs="*")
    args = p.parse_args()
    variants = {k: json.loads(v) for k, v in (a.split("=", 1) for a in args.variants)} \
        or DEFAULT
    torch.set_num_threads(1)
    env = make_vec_env("circle_crossing", 16, seed=5, sim_config=SimConfig())
    obs, act, ret = teacher_rollouts(env, ModelBasedPolicy("orca", responsibility=1.0),
                                     args.episodes, 0.99, lambda _e, o: o)
    x, a, g = (torch.as_tensor(v[:1024]).float() for v in (obs, act, ret))
    adv = torch.randn(len(x), generator=torch.Generator().manual_seed(0))
    print("| variant | actor on SFE | actor on SAN | value on SFE |\n|---|---:|---:|---:|")
    for name, v in variants.items():
        overrides = {"policy": {"snn_config": v["snn_config"]}} if "snn_config" in v else {}
        cfg = resolve_config(v["algo"], "circle_crossing", 0, 1000, None, "orca", overrides)
        spec = {"algo": v["algo"], "obs_config": cfg["obs"], "ppo": cfg["ppo"],
                "policy": cfg["policy"]}
        torch.manual_seed(0)
        policy = build_ppo_policy(spec)
        fit_policy(policy, obs, act, ret, ImitationConfig(episodes=1, epochs=args.epochs))
        policy.set_training_mode(True)
        sfe = [q for n, q in policy.named_parameters() if n.startswith("features_extractor")]
        san = [q for n, q in policy.named_parameters() if ".san." in n]
        value, log_prob, _ = policy.evaluate_actions(x, a)
        policy.zero_grad()
        (-(log_prob * adv).mean()).backward()
        actor = norm(sfe), norm(san)
        value, _, _ = policy.evaluate_actions(x, a)
        policy.zero_grad()
        (0.5 * ((value.squeeze(-1) - g) ** 2).mean()).backward()
        print(f"| {name} | {actor[0]:.2g} | {actor[1]:.2g} | {norm(sfe):.2g} |")


if __name__ == "__main__":
    main()
