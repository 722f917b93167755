"""Where a grid of training runs executes: here, one after the other (``local``), or as one
Ray task per run on a Ray cluster (``ray``).

A :class:`Job` is one run (approach, scenario, seed, steps, settings, folder). Either
executor skips a job whose folder already holds a finished run (``policy.json``) and resumes
one that holds a started run, so a restarted grid continues where it stopped. On Ray, each job
is a task reserving ``cpus_per_run`` CPUs, which are also the run's thread budget; a task
whose worker process dies is retried (``max_retries``) and resumes from its last checkpoint.
The run folders must be on a path every worker sees (one machine, or a shared file system).

Ray is an optional dependency (``pip install 'sinrl[cluster]'``); it is imported only when
the ``ray`` executor is used.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from sinrl.train import resolve_config, train_run
from sinrl.train.threads import available_cpus

EXECUTORS = ("local", "ray")


@dataclass(frozen=True)
class Job:
    """One training run of a grid."""

    algo: str
    scenario: str
    seed: int
    steps: int
    out: Path
    overrides: dict[str, Any] = field(default_factory=dict)
    human_model: str = "orca"
    checkpoint_every: int | None = None
    n_envs: int | None = None

    @property
    def finished(self) -> bool:
        return (self.out / "policy.json").exists()


def run_job(job: Job, threads: int | None = None, progress: bool = False) -> Path:
    """Train ``job`` into its folder: resumed when it holds a started run (its
    ``config.json``: from its last checkpoint, inside its imitation, or from step 0 when it
    stopped before either), else from the start."""
    if job.finished:
        return job.out
    config = resolve_config(job.algo, job.scenario, job.seed, job.steps, job.n_envs,
                            job.human_model, job.overrides, threads)
    resume = (job.out / "config.json").is_file()
    return train_run(config, job.out, resume=resume, force=not resume, progress=progress,
                     checkpoint_every=job.checkpoint_every)


def run_local(jobs: Sequence[Job], threads: int | None = None,
              progress: bool = True) -> list[Path]:
    """Every job here, one after the other."""
    return [run_job(job, threads, progress) for job in jobs]


def run_ray(jobs: Sequence[Job], address: str | None = None, cpus_per_run: int = 1,
            max_retries: int = 3) -> list[Path]:
    """Every unfinished job as a Ray task: on the cluster at ``address`` (``"auto"``: the
    one ``ray start`` runs on this machine), or on a local one started for the grid."""
    import ray  # optional: sinrl[cluster]

    todo = [job for job in jobs if not job.finished]
    if not todo:
        return [job.out for job in jobs]
    started = not ray.is_initialized()
    if started:
        ray.init(address=address, num_cpus=None if address else available_cpus(),
                 include_dashboard=False, log_to_driver=False, configure_logging=False)
    try:
        task = ray.remote(num_cpus=cpus_per_run, max_retries=max_retries)(run_job)
        ray.get([task.remote(job, cpus_per_run) for job in todo])
    finally:
        if started:
            ray.shutdown()
    return [job.out for job in jobs]


def execute(jobs: Sequence[Job], executor: str = "local", address: str | None = None,
            cpus_per_run: int = 1, progress: bool = True) -> list[Path]:
    """Run ``jobs`` with the named executor (:data:`EXECUTORS`)."""
    if executor not in EXECUTORS:
        raise ValueError(f"unknown executor {executor!r}; valid: {', '.join(EXECUTORS)}")
    if executor == "ray":
        return run_ray(jobs, address, cpus_per_run)
    return run_local(jobs, progress=progress)
