"""The PPO runner's guards: distributions without argument checks only inside, and a run
whose update leaves parameters that are not finite stops with an error that says so."""

import pytest
import torch

from sinrl.train.runner import check_finite, unchecked_distributions


def test_distribution_checks_are_off_only_inside():
    before = torch.distributions.Distribution._validate_args
    with unchecked_distributions():
        torch.distributions.Normal(torch.tensor([float("nan")]), torch.tensor([1.0]))
    assert torch.distributions.Distribution._validate_args == before
    if before:  # restored: checked again outside
        with pytest.raises(ValueError, match="loc"):
            torch.distributions.Normal(torch.tensor([float("nan")]), torch.tensor([1.0]))


def test_parameters_that_are_not_finite_stop_the_run_naming_them():
    net = torch.nn.Sequential(torch.nn.Linear(2, 2), torch.nn.Linear(2, 1))
    check_finite(net, 100)  # finite: nothing happens
    with torch.no_grad():
        net[1].weight[0, 0] = float("nan")
    with pytest.raises(FloatingPointError,
                       match=r"at 4096 steps the policy.s parameters 1\.weight are not finite"):
        check_finite(net, 4096)
