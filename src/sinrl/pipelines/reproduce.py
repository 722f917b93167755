"""The paper's experiment grid in one call: train every approach on every scenario for every
seed, then :func:`sinrl.pipelines.report.report` (``sinrl reproduce``).

Budgets: ``full`` is the paper's (PPO approaches: 6e6 steps on the circle scenarios, 1e7 on
``random``, 10 seeds; SARL: 3,000 imitation episodes + 1e6 RL steps, 5 seeds as in the paper;
200 evaluation episodes; the ORCA and SFM robots are evaluated beside them); ``smoke`` is a
tiny grid that checks the whole pipeline in minutes (without the robustness table, the
density sweep and the generalization suite, which ``tests/pipelines/test_report.py`` covers).
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

from sinrl.eval.paper import PAPER_SCENARIOS
from sinrl.outputs import refuse_special
from sinrl.pipelines.executors import Job, execute
from sinrl.pipelines.report import report

APPROACHES = ("spiking-ppo-sd", "spiking-ppo-cuba", "si-ppo", "sarl")


@dataclass(frozen=True)
class Budget:
    """Steps per scenario, seeds and config overrides of the PPO approaches; SARL's own."""

    steps: dict[str, int]
    seeds: int
    episodes: int
    overrides: dict | None = None
    sarl_steps: int = 1_000_000
    sarl_seeds: int = 5
    sarl_overrides: dict | None = None
    robustness: bool = True

    def plan(self, algo: str, scenario: str) -> tuple[int, int, dict | None]:
        """``(steps, seeds, overrides)`` of one approach on one scenario."""
        if algo == "sarl":
            return self.sarl_steps, self.sarl_seeds, self.sarl_overrides
        return self.steps[scenario], self.seeds, self.overrides


BUDGETS = {
    "full": Budget({"circle_interaction": 6_000_000, "circle_crossing": 6_000_000,
                    "random": 10_000_000}, seeds=10, episodes=200),
    "smoke": Budget(dict.fromkeys(PAPER_SCENARIOS, 256), seeds=1, episodes=4,
                    overrides={"ppo": {"n_steps": 32, "batch_size": 64, "n_envs": 4},
                               "imitation": {"episodes": 4, "epochs": 1}},
                    sarl_steps=64, sarl_seeds=1,
                    sarl_overrides={"sarl_train": {"il_episodes": 4, "il_epochs": 1,
                                                   "n_envs": 4, "batch_size": 32,
                                                   "val_episodes": 4}},
                    robustness=False),
}


def grid(budget: str, out: str | Path) -> list[Job]:
    """The runs of budget ``budget``'s grid, under ``out/runs/<algo>/<scenario>/seed_<k>``."""
    if budget not in BUDGETS:
        raise ValueError(f"unknown budget {budget!r}; valid: {', '.join(BUDGETS)}")
    b = BUDGETS[budget]
    jobs = []
    for algo in APPROACHES:
        for scenario in PAPER_SCENARIOS:
            steps, seeds, overrides = b.plan(algo, scenario)
            jobs += [Job(algo, scenario, seed, steps,
                         Path(out) / "runs" / algo / scenario / f"seed_{seed}", overrides or {})
                     for seed in range(seeds)]
    return jobs


def reproduce(budget: str, out: str | Path, progress: bool = True, executor: str = "local",
              address: str | None = None, cpus_per_run: int = 1) -> Path:
    """Train the grid under ``out/runs`` (finished runs are kept, interrupted ones resume)
    with ``executor`` (:mod:`sinrl.pipelines.executors`), then report to ``out/report``;
    returns the report's path."""
    refuse_special(out, "reproduce folder")
    jobs = grid(budget, out)
    execute(jobs, executor, address, cpus_per_run, progress)
    b = BUDGETS[budget]
    return report(Path(out) / "runs", Path(out) / "report", b.episodes, progress=progress,
                  robustness=b.robustness)
