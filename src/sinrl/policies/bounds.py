"""A bounded action mean: rl_games' bounds loss, applied as a gradient.

The policies act in ``Box(-1, 1)`` and the environment clips what they send. An action mean
that leaves the box therefore changes nothing the robot does, and PPO's surrogate loss has
nothing to say about it: nothing pulls the mean back, it drifts (Spiking-PPO-CUBA ended at a
speed mean of 1.37-1.49 for every observation, full speed always; ``docs/training.md``), and
once it is far outside, PPO's samples are clipped to the same action and the policy gradient
through them vanishes. rl_games' PPO adds a *bounds loss* for this,
``coef * mean_b sum_d relu(|mu_bd| - bound)^2``. SB3's ``PPO.train`` has no place for an extra
term, so :func:`bounded` adds the term's gradient on the action mean in the backward pass
and is the identity forward: the same update as adding the loss, without rewriting SB3's
training loop. ``docs/training.md`` reports its effect.
"""

from __future__ import annotations

import torch


class _BoundsGradient(torch.autograd.Function):
    @staticmethod
    def forward(ctx, mean: torch.Tensor, coef: float, bound: float):  # noqa: D102
        ctx.save_for_backward(mean)
        ctx.coef, ctx.bound = coef, bound
        return mean.view_as(mean)

    @staticmethod
    def backward(ctx, grad: torch.Tensor):  # noqa: D102
        (mean,) = ctx.saved_tensors
        excess = (mean.abs() - ctx.bound).clamp(min=0.0) * mean.sign()
        return grad + (2.0 * ctx.coef / mean.shape[0]) * excess, None, None


def bounds_loss(mean: torch.Tensor, bound: float = 1.0) -> torch.Tensor:
    """``mean_b sum_d relu(|mu_bd| - bound)^2`` of action means ``(B, A)`` (for logs)."""
    return ((mean.abs() - bound).clamp(min=0.0) ** 2).sum(-1).mean()


def bounded(mean: torch.Tensor, coef: float, bound: float = 1.0) -> torch.Tensor:
    """``mean`` ``(B, A)`` unchanged; its gradient gains that of ``coef * bounds_loss(mean)``
    (only while autograd records, i.e. in training updates and the imitation's fit)."""
    if coef <= 0.0 or not mean.requires_grad:
        return mean
    return _BoundsGradient.apply(mean, float(coef), float(bound))
