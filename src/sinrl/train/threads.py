"""How many torch threads the large batched work uses (PPO updates, SARL lookaheads)."""

from __future__ import annotations

import os
from collections.abc import Iterator
from contextlib import contextmanager

import torch


def batch_threads(default: int = 2) -> int:
    """``default`` (this project's 2-core target), or ``OMP_NUM_THREADS`` where it is set.

    Two processes that each spin two OpenMP threads on two cores slow each other down
    several-fold; the test suite runs two workers with ``OMP_NUM_THREADS=1`` for that reason.
    """
    value = os.environ.get("OMP_NUM_THREADS", "")
    return int(value) if value.isdigit() and int(value) > 0 else default


@contextmanager
def torch_threads(n: int) -> Iterator[None]:
    """torch on ``n`` threads inside the block, its previous count after."""
    before = torch.get_num_threads()
    torch.set_num_threads(n)
    try:
        yield
    finally:
        torch.set_num_threads(before)
