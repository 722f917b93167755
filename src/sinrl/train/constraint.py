"""A reward term as a constraint with a budget (PPO-Lagrangian style) instead of a fixed
penalty: after every rollout the term's weight ``w`` follows the cost its episodes paid,

    w <- clip(w * exp(lr * clip((cost - budget) / budget, -2, 2)), low, high)

so the penalty grows while the episodes pay more than the budget and shrinks while they pay
less: the policy pays the penalty it needs to stay within the budget, and no more (a fixed
collision penalty either lets it collide or drives it around the crowd;
``docs/training.md``, "Through the crowd"). The cost of an episode is the unweighted count of
its term (:data:`COSTS`): 1 for a collision, the number of proxemic zones entered.
Multiplicative steps keep ``w`` positive and move it in proportion whatever its scale; the
relative error is clipped so that one rollout moves it by a factor ``exp(2 lr)`` at most.
The defaults are slow on purpose: with ``lr = 0.05`` and ``high = 32`` a freshly imitated
Spiking-PPO-SD (40 % collisions) drove the collision weight from 4 to 32 in 86k steps, long
before PPO could learn to avoid, and then timed out in 42 % of its episodes (waiting costs 4,
a collision 32); ``lr = 0.01`` needs 35 rollouts (143k steps) to double the weight, and
``high = 12`` keeps a collision at most three goals.

The budget is the run's own scene's: with a training mix (:mod:`sinrl.envs.mixture`) only
the episodes of the run's own scenario pay into the cost (a recorded crowd that walks into
every robot would hold the weight at its bound), and the weight applies to every part.

The weight of each rollout is written to ``constraint.csv`` in the run folder; a resumed run
takes the weight of the row at its checkpoint's step, so a resume continues the schedule.
"""

from __future__ import annotations

import csv
import math
from collections.abc import Callable
from dataclasses import asdict, dataclass, replace
from pathlib import Path
from typing import Any

from stable_baselines3.common.callbacks import BaseCallback

from sinrl.configs import check_choice, check_range, check_types, from_mapping
from sinrl.sim.dynamics import COLLISION_OUTCOMES

#: term -> the cost one finished episode paid in that term's units (from its metrics)
COSTS: dict[str, Callable[[dict[str, Any]], float]] = {
    "collision": lambda metrics: float(metrics["outcome"] in COLLISION_OUTCOMES),
    "proxemic_entry": lambda metrics: float(metrics["proxemic_violations"]),
}
FILE = "constraint.csv"


@dataclass(frozen=True)
class ConstraintConfig:
    """``term`` (``""``: off) kept within ``budget`` per episode (a collision rate, or
    proxemic entries per episode), its weight starting at the reward's own and moved by
    ``lr`` per rollout within ``[low, high]``."""

    term: str = ""
    budget: float = 0.03
    lr: float = 0.01
    low: float = 0.5
    high: float = 12.0

    def __post_init__(self) -> None:
        check_types(self, "constraint")
        if self.term:
            check_choice("constraint.term", self.term, tuple(COSTS))
        check_range("constraint.budget", self.budget, 0.0, 1e6, low_open=True)
        check_range("constraint.lr", self.lr, 0.0, 10.0)
        check_range("constraint.low", self.low, 0.0, self.high)
        check_range("constraint.high", self.high, self.low, 1e6)

    @property
    def active(self) -> bool:
        return bool(self.term)

    def step(self, weight: float, cost: float) -> float:
        """The weight after a rollout whose episodes paid ``cost`` on average."""
        error = min(max((cost - self.budget) / self.budget, -2.0), 2.0)
        moved = weight * math.exp(self.lr * error)
        return min(max(moved, self.low), self.high)

    def to_dict(self) -> dict[str, Any]:
        return asdict(self)

    @classmethod
    def from_dict(cls, data: dict[str, Any]) -> ConstraintConfig:
        return from_mapping(cls, data, "constraint")


def weight_at(out: Path, steps: int) -> float | None:
    """The weight the run in ``out`` used at ``steps`` (the last row at or before it)."""
    path = out / FILE
    if not path.exists():
        return None
    weight = None
    with path.open(newline="") as f:
        for row in csv.DictReader(f):
            if int(row["timesteps"]) <= steps:
                weight = float(row["weight"])
    return weight


class ConstraintCallback(BaseCallback):
    """Moves the constrained term's weight after each rollout (SB3 callback)."""

    def __init__(self, config: ConstraintConfig, weight: float, out: Path) -> None:
        super().__init__()
        self.config, self.weight, self.out = config, weight, out
        self.costs: list[float] = []

    def _envs(self) -> list[Any]:
        env = self.training_env
        while hasattr(env, "venv"):  # VecMonitor and other wrappers
            env = env.venv
        return list(getattr(env, "parts", [env]))

    def _apply(self) -> None:
        for env in self._envs():  # the term's RewardConfig field has the term's name
            env.core.reward_config = replace(env.core.reward_config,
                                             **{self.config.term: self.weight})

    def _on_training_start(self) -> None:
        resumed = weight_at(self.out, self.num_timesteps) if self.num_timesteps else None
        self.weight = self.weight if resumed is None else resumed
        if self.num_timesteps == 0:
            self._write(0, float("nan"))
        self._apply()

    def _on_step(self) -> bool:
        cost = COSTS[self.config.term]
        own = self._envs()[0].num_envs  # a training mix: the run's own scene comes first
        for info in self.locals.get("infos", ())[:own]:
            if "episode_metrics" in info:
                self.costs.append(cost(info["episode_metrics"]))
        return True

    def _on_rollout_end(self) -> None:
        if not self.costs:
            return
        mean = sum(self.costs) / len(self.costs)
        self.costs = []
        self.weight = self.config.step(self.weight, mean)
        self._apply()
        self._write(self.num_timesteps, mean)
        self.logger.record("sinrl/constraint_weight", self.weight)

    def _write(self, steps: int, cost: float) -> None:
        path = self.out / FILE
        new = not path.exists() or steps == 0
        with path.open("w" if new else "a", newline="") as f:
            if new:
                f.write("timesteps,cost,weight\n")
            f.write(f"{steps},{cost:.6g},{self.weight:.6g}\n")
