"""The paper's experiment grid in one call: train every approach on every scenario for every
seed, then :func:`sinrl.eval.report.report` (``sinrl reproduce``).

Budgets: ``full`` is the paper's (6e6 steps on the circle scenarios, 1e7 on ``random``, 10
seeds, 200 evaluation episodes); ``smoke`` is a tiny grid that checks the whole pipeline in
minutes. SARL joins the grid when its trainer lands (issue 6).
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

from sinrl.eval.report import report
from sinrl.sim import SCENARIOS
from sinrl.train import resolve_config, train_run

APPROACHES = ("spiking-ppo-sd", "spiking-ppo-cuba", "si-ppo")


@dataclass(frozen=True)
class Budget:
    steps: dict[str, int]
    seeds: int
    episodes: int
    overrides: dict | None = None


BUDGETS = {
    "full": Budget({"circle_interaction": 6_000_000, "circle_crossing": 6_000_000,
                    "random": 10_000_000}, seeds=10, episodes=200),
    "smoke": Budget(dict.fromkeys(SCENARIOS, 256), seeds=1, episodes=4,
                    overrides={"ppo": {"n_steps": 32, "batch_size": 64, "n_envs": 4}}),
}


def reproduce(budget: str, out: str | Path, progress: bool = True) -> Path:
    """Train the grid under ``out/runs`` (finished runs are kept) and report to
    ``out/report``; returns the report's path."""
    if budget not in BUDGETS:
        raise ValueError(f"unknown budget {budget!r}; valid: {', '.join(BUDGETS)}")
    b = BUDGETS[budget]
    out = Path(out)
    for algo in APPROACHES:
        for scenario in SCENARIOS:
            for seed in range(b.seeds):
                run = out / "runs" / algo / scenario / f"seed_{seed}"
                if (run / "policy.json").exists():
                    continue
                config = resolve_config(algo, scenario, seed, b.steps[scenario], None, "orca",
                                        b.overrides)
                train_run(config, run, resume=(run / "checkpoints").exists(),
                          progress=progress)
    return report(out / "runs", out / "report", b.episodes, progress=progress)
