"""Where PPO's gradients go in a trained run: per parameter, the norm of the policy loss's
and of the value loss's gradient on minibatches of one fresh rollout of the run's last
checkpoint (docs/training.md, "PPO on the CUBA networks").

    python tools/ppo_gradients.py RUN [--batches 8] [--scale-grad S --tau-grad T]

The rollout is the run's own (its envs, ``n_steps`` per env); each minibatch of
``batch_size`` gives PPO's clipped policy loss on normalized advantages and ``vf_coef`` times
the value loss, each backpropagated alone; the medians over ``--batches`` minibatches are
printed per parameter, then the median norm of their sum's gradient, the number PPO clips to
``max_grad_norm``. ``--scale-grad`` / ``--tau-grad`` set every CUBA neuron's surrogate
before the measurement (the forward pass does not depend on them): what the same weights'
gradients would be under another surrogate. The run folder is copied to a temporary one
first, so nothing in RUN is touched.
"""

from __future__ import annotations

import argparse
import json
import shutil
import tempfile
from pathlib import Path

import numpy as np
import torch
from stable_baselines3.common.callbacks import BaseCallback

from sinrl.snn.neurons import CubaNeuron
from sinrl.train.runner import build_model


class _Nothing(BaseCallback):
    def _on_step(self) -> bool:
        return True


def _norm(params) -> float:
    return float(sum(float((p.grad ** 2).sum()) for p in params if p.grad is not None) ** 0.5)


def measure(run: Path, batches: int, surrogate: tuple[float, float] | None) -> dict:
    with tempfile.TemporaryDirectory() as tmp:  # the model writes its TensorBoard log there
        copy = Path(tmp) / "run"
        shutil.copytree(run, copy, ignore=shutil.ignore_patterns("tb", "eval*"))
        config = json.loads((copy / "config.json").read_text())
        config["steps"] = 10 ** 9  # resume accepts any checkpoint below it
        model, _ = build_model(config, copy, resume=True)
        return _gradients(model, batches, surrogate)


def _gradients(model, batches: int, surrogate: tuple[float, float] | None) -> dict:
    policy = model.policy
    if surrogate is not None:
        for module in policy.modules():
            if isinstance(module, CubaNeuron):
                module.scale_grad, module.tau_grad = surrogate
    model._setup_learn(10 ** 9, None, reset_num_timesteps=False)
    callback = _Nothing()
    callback.init_callback(model)
    model.collect_rollouts(model.env, callback, model.rollout_buffer, model.n_steps)
    named = dict(policy.named_parameters())
    found: dict[str, dict[str, list[float]]] = {n: {"policy": [], "value": []} for n in named}
    totals = []
    clip = model.clip_range(1.0)
    for k, data in enumerate(model.rollout_buffer.get(model.batch_size)):
        if k >= batches:
            break
        values, log_prob, _ = policy.evaluate_actions(data.observations, data.actions)
        adv = (data.advantages - data.advantages.mean()) / (data.advantages.std() + 1e-8)
        ratio = torch.exp(log_prob - data.old_log_prob)
        pg = -torch.min(adv * ratio, adv * torch.clamp(ratio, 1 - clip, 1 + clip)).mean()
        vf = model.vf_coef * torch.nn.functional.mse_loss(data.returns, values.flatten())
        for part, loss in (("policy", pg), ("value", vf)):
            policy.zero_grad()
            loss.backward(retain_graph=True)
            for name, p in named.items():
                found[name][part].append(_norm([p]))
        policy.zero_grad()
        (pg + vf).backward()
        totals.append(_norm(named.values()))
    return {"parameters": {n: {part: float(np.median(v)) for part, v in parts.items()}
                           for n, parts in found.items()},
            "total": float(np.median(totals)), "max_grad_norm": model.max_grad_norm}


def main() -> None:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("run", type=Path)
    p.add_argument("--batches", type=int, default=8)
    p.add_argument("--scale-grad", type=float)
    p.add_argument("--tau-grad", type=float)
    args = p.parse_args()
    surrogate = None
    if args.scale_grad is not None or args.tau_grad is not None:
        surrogate = (args.scale_grad or 1.0, args.tau_grad or 1.0)
    torch.manual_seed(0)
    result = measure(args.run, args.batches, surrogate)
    print(f"{args.run}" + (f" (surrogate scale_grad {surrogate[0]}, tau_grad {surrogate[1]})"
                           if surrogate else ""))
    print("| parameter | policy loss | value loss |\n|---|---:|---:|")
    for name, g in result["parameters"].items():
        print(f"| {name} | {g['policy']:.3g} | {g['value']:.3g} |")
    print(f"\nmedian norm of the whole gradient: {result['total']:.3g} (PPO clips it to "
          f"{result['max_grad_norm']})")


if __name__ == "__main__":
    main()
