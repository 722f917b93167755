"""Training callbacks: progress bar, training curve CSV and TensorBoard scalars."""

from __future__ import annotations

import csv
import time
from collections import deque
from pathlib import Path

import numpy as np
from stable_baselines3.common.callbacks import BaseCallback
from tqdm.auto import tqdm

CURVE_FIELDS = ("timesteps", "episodes", "ep_reward_mean", "ep_length_mean", "goal_rate",
                "collision_rate", "timeout_rate", "steps_per_s", "wall_time_s")


class CurveCallback(BaseCallback):
    """Appends one row per rollout to ``training_curve.csv`` (means over the last
    ``window`` episodes), logs the outcome rates to TensorBoard and drives a progress bar
    showing steps/s and the mean episode reward."""

    def __init__(self, path: str | Path, total: int, window: int = 100,
                 progress: bool = True) -> None:
        super().__init__()
        self.path = Path(path)
        self.total = total
        self.outcomes: deque[str] = deque(maxlen=window)
        self.episodes = 0
        self.progress = progress
        self.bar: tqdm | None = None

    def _on_training_start(self) -> None:
        self.start_time = time.perf_counter()
        self.start_steps = self.num_timesteps
        if not self.path.exists():
            with self.path.open("w", newline="") as f:
                csv.writer(f).writerow(CURVE_FIELDS)
        self.bar = tqdm(total=self.total, initial=self.num_timesteps, unit="step",
                        disable=not self.progress, dynamic_ncols=True)

    def _on_step(self) -> bool:
        for done, info in zip(self.locals["dones"], self.locals["infos"], strict=True):
            if done and "episode_metrics" in info:
                self.outcomes.append(info["episode_metrics"]["outcome"])
                self.episodes += 1
        if self.bar is not None:
            self.bar.update(self.training_env.num_envs)
        return True

    def _rates(self) -> dict[str, float]:
        n = max(len(self.outcomes), 1)
        return {f"{k}_rate": sum(o == k for o in self.outcomes) / n
                for k in ("goal", "collision", "timeout")}

    def _on_rollout_end(self) -> None:
        buf = self.model.ep_info_buffer
        reward = float(np.mean([e["r"] for e in buf])) if buf else float("nan")
        length = float(np.mean([e["l"] for e in buf])) if buf else float("nan")
        elapsed = time.perf_counter() - self.start_time
        speed = (self.num_timesteps - self.start_steps) / max(elapsed, 1e-9)
        rates = self._rates()
        for k, v in rates.items():
            self.logger.record(f"sinrl/{k}", v)
        self.logger.record("sinrl/steps_per_s", speed)
        row = [self.num_timesteps, self.episodes, reward, length, rates["goal_rate"],
               rates["collision_rate"], rates["timeout_rate"], speed, elapsed]
        with self.path.open("a", newline="") as f:
            csv.writer(f).writerow(row)
        if self.bar is not None:
            self.bar.set_postfix(steps_s=f"{speed:,.0f}", reward=f"{reward:.2f}",
                                 goal=f"{rates['goal_rate']:.0%}")

    def _on_training_end(self) -> None:
        if self.bar is not None:
            self.bar.close()
