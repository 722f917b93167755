"""The thread budget of a process: how many threads numba, OpenMP and torch may use.

The budget is ``--threads N`` (``SINRL_THREADS``), else ``OMP_NUM_THREADS`` where set, else
:data:`DEFAULT_THREADS` (one); it never exceeds the CPUs this process may actually use: its
CPU affinity, capped by a cgroup CPU quota (a container or a cluster job often gets fewer
cores than the node has, and the libraries' defaults count the node's). It is applied to
numba's parallel kernels (simulator, neurons) and to torch's batched work (PPO updates,
SARL lookaheads); rollouts keep torch on one thread.

Why one thread by default (measured, ``docs/threads.md``): at the paper's 16 envs the
parallel kernels do not pay (one thread trains as fast as two on two cores), and two
trainings of two threads each on two cores spin in OpenMP barriers waiting for each other
(each kept 25 % of its alone speed; 100 % with one sleeping thread each, ``sinrl`` sets
``OMP_WAIT_POLICY=PASSIVE`` at import). More threads pay for large batches (``--n-envs`` of
several hundred, long evaluations): ask for them with ``--threads``.
"""

from __future__ import annotations

import math
import os
from collections.abc import Iterator
from contextlib import contextmanager
from pathlib import Path

import torch

CGROUP_V2 = Path("/sys/fs/cgroup/cpu.max")
CGROUP_V1 = (Path("/sys/fs/cgroup/cpu/cpu.cfs_quota_us"),
             Path("/sys/fs/cgroup/cpu/cpu.cfs_period_us"))


def cgroup_cpus() -> float | None:
    """The cgroup CPU quota in CPUs (``None`` without one)."""
    try:
        if CGROUP_V2.exists():
            quota, period = CGROUP_V2.read_text().split()[:2]
            return None if quota == "max" else int(quota) / int(period)
        quota_path, period_path = CGROUP_V1
        if quota_path.exists():
            quota = int(quota_path.read_text())
            return None if quota <= 0 else quota / int(period_path.read_text())
    except (OSError, ValueError):
        return None
    return None


def available_cpus() -> int:
    """CPUs this process may use: its affinity, capped by the cgroup quota (at least 1)."""
    cpus = len(os.sched_getaffinity(0)) if hasattr(os, "sched_getaffinity") else (
        os.cpu_count() or 1)
    quota = cgroup_cpus()
    return max(1, min(cpus, math.floor(quota)) if quota else cpus)


def _positive(name: str, text: str) -> int:
    if not text.strip().isdigit() or int(text) < 1:
        raise ValueError(f"{name} must be a positive integer, got {text!r}")
    return int(text)


#: threads of a process that asks for none (see the module docstring)
DEFAULT_THREADS = 1


def thread_budget(requested: int | None = None) -> int:
    """``requested`` (``--threads``), else ``SINRL_THREADS``, else ``OMP_NUM_THREADS``, else
    :data:`DEFAULT_THREADS`; at most :func:`available_cpus` (more threads than CPUs only
    make them wait for each other)."""
    if requested is not None:
        if isinstance(requested, bool) or not isinstance(requested, int) or requested < 1:
            raise ValueError(f"threads must be a positive integer, got {requested!r}")
        if requested > MAX_THREADS:
            raise ValueError(f"--threads {requested:,} is more than any machine has (at most "
                             f"{MAX_THREADS}); this one has {available_cpus()} CPUs for it")
        return min(requested, available_cpus())
    for name in ("SINRL_THREADS", "OMP_NUM_THREADS"):
        if os.environ.get(name, "").strip():
            return min(_positive(name, os.environ[name]), available_cpus())
    return min(DEFAULT_THREADS, available_cpus())


#: the most threads one may ask for (a larger number is a typo, not a machine)
MAX_THREADS = 4096

_budget: int | None = None


def set_threads(n: int) -> int:
    """Use ``n`` threads from now on: numba's parallel kernels and torch's batched work."""
    global _budget
    import numba

    _budget = thread_budget(n)
    numba.set_num_threads(min(_budget, numba.config.NUMBA_NUM_THREADS))
    return _budget


def batch_threads() -> int:
    """The torch threads of large batched work (PPO updates, SARL lookaheads)."""
    return _budget if _budget is not None else thread_budget()


@contextmanager
def torch_threads(n: int) -> Iterator[None]:
    """torch on ``n`` threads inside the block, its previous count after."""
    before = torch.get_num_threads()
    torch.set_num_threads(n)
    try:
        yield
    finally:
        torch.set_num_threads(before)
