"""The bounds loss on the action mean (sinrl.policies.bounds)."""

import torch

from sinrl.policies.bounds import bounded, bounds_loss


def push_out(coef, steps=400):
    """Gradient descent on ``-mean`` (a loss that pushes the mean out of the box)."""
    mean = torch.full((8, 2), 0.5, requires_grad=True)
    opt = torch.optim.SGD([mean], lr=0.05)
    for _ in range(steps):
        opt.zero_grad()
        (-bounded(mean, coef).mean()).backward()
        opt.step()
    return mean.detach()


def test_mean_stays_near_the_bounds_under_a_push():
    assert push_out(0.0).min() > 1.7  # without the term it keeps leaving the box
    held = push_out(10.0)
    # equilibrium: d(-mean)/dmu = -1/16 meets 2 * coef * excess / 8
    torch.testing.assert_close(held, torch.full((8, 2), 1.025), atol=1e-3, rtol=0)


def test_identity_forward_and_gradient_of_the_loss():
    mean = torch.tensor([[1.5, -0.2], [-1.3, 0.9]], requires_grad=True)
    out = bounded(mean, 2.0)
    assert torch.equal(out, mean)
    out.sum().backward()
    ref = mean.detach().clone().requires_grad_(True)
    (ref.sum() + 2.0 * bounds_loss(ref)).backward()
    torch.testing.assert_close(mean.grad, ref.grad)
