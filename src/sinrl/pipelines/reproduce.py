"""The paper's experiment grid in one call: train every approach on every scenario for every
seed, then :func:`sinrl.pipelines.report.report` (``sinrl reproduce``).

Budgets: ``full`` is the paper's (PPO approaches: 6e6 steps on the circle scenarios, 1e7 on
``random``, 10 seeds; SARL: 3,000 imitation episodes + 1e6 RL steps, 5 seeds as in the paper;
200 evaluation episodes; the ORCA and SFM robots are evaluated beside them); ``smoke`` is a
tiny grid that checks the whole pipeline in minutes (without the robustness table, the
density sweep and the generalization suite, which ``tests/pipelines/test_report.py`` covers).
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass
from pathlib import Path

from sinrl.eval.paper import PAPER_APPROACHES, PAPER_SCENARIOS
from sinrl.outputs import refuse_special
from sinrl.pipelines.executors import Job, execute
from sinrl.pipelines.report import report
from sinrl.train.approaches import PAPER


@dataclass(frozen=True)
class Plan:
    """How one approach trains in a budget: steps per scenario, seeds, config overrides."""

    steps: Mapping[str, int]
    seeds: int
    overrides: dict | None = None


@dataclass(frozen=True)
class Budget:
    """The plan of each of the paper's approaches, the evaluation episodes, and whether the
    report runs its robustness table."""

    plans: Mapping[str, Plan]
    episodes: int
    robustness: bool = True

    def __post_init__(self) -> None:
        missing = [a for a in PAPER_APPROACHES if a not in self.plans]
        if missing:
            raise ValueError(f"a budget needs a plan for every approach of the paper's grid; "
                             f"missing: {', '.join(missing)}")


def _ppo_and_sarl(ppo: Plan, sarl: Plan) -> dict[str, Plan]:
    """The paper's grid: the three PPO approaches on one plan, SARL (imitation + value RL)
    on its own."""
    return {"spiking-ppo-sd": ppo, "spiking-ppo-cuba": ppo, "si-ppo": ppo, "sarl": sarl}

BUDGETS = {
    "full": Budget(_ppo_and_sarl(
        Plan({"circle_interaction": 6_000_000, "circle_crossing": 6_000_000,
              "random": 10_000_000}, seeds=10),
        Plan(dict.fromkeys(PAPER_SCENARIOS, 1_000_000), seeds=5)), episodes=200),
    "smoke": Budget(_ppo_and_sarl(
        Plan(dict.fromkeys(PAPER_SCENARIOS, 256), seeds=1,
             overrides={"ppo": {"n_steps": 32, "batch_size": 64, "n_envs": 4},
                        "imitation": {"episodes": 4, "epochs": 1}}),
        Plan(dict.fromkeys(PAPER_SCENARIOS, 64), seeds=1,
             overrides={"sarl_train": {"il_episodes": 4, "il_epochs": 1, "n_envs": 4,
                                       "batch_size": 32, "val_episodes": 4}})),
        episodes=4, robustness=False),
}


def grid(budget: str, out: str | Path) -> list[Job]:
    """The runs of budget ``budget``'s grid, under ``out/runs/<algo>/<scenario>/seed_<k>``,
    each with the paper's settings (the preset ``paper``, whatever an approach's default)."""
    if budget not in BUDGETS:
        raise ValueError(f"unknown budget {budget!r}; valid: {', '.join(BUDGETS)}")
    b = BUDGETS[budget]
    jobs = []
    for algo, plan in b.plans.items():
        for scenario in PAPER_SCENARIOS:
            jobs += [Job(algo, scenario, seed, plan.steps[scenario],
                         Path(out) / "runs" / algo / scenario / f"seed_{seed}",
                         {"preset": PAPER, **(plan.overrides or {})})
                     for seed in range(plan.seeds)]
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
