"""How many torch threads the large batched work uses (PPO updates, SARL lookaheads)."""

from __future__ import annotations

import os


def batch_threads(default: int = 2) -> int:
    """``default`` (this project's 2-core target), or ``OMP_NUM_THREADS`` where it is set.

    Two processes that each spin two OpenMP threads on two cores slow each other down
    several-fold; the test suite runs two workers with ``OMP_NUM_THREADS=1`` for that reason.
    """
    value = os.environ.get("OMP_NUM_THREADS", "")
    return int(value) if value.isdigit() and int(value) > 0 else default
