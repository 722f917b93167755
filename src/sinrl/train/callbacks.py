"""Training callbacks: progress bar, training curve CSV and TensorBoard scalars."""

from __future__ import annotations

import csv
import time
from collections import deque
from collections.abc import Callable
from pathlib import Path

import numpy as np
from stable_baselines3.common.callbacks import BaseCallback
from tqdm.auto import tqdm

from sinrl.files import append_line, csv_text, write_text
from sinrl.sim.dynamics import outcome_class

CURVE_FIELDS = ("timesteps", "episodes", "ep_reward_mean", "ep_length_mean", "goal_rate",
                "collision_rate", "timeout_rate", "steps_per_s", "wall_time_s")


def _rows(path: str | Path) -> list[dict[str, float]]:
    """Complete rows of a ``training_curve.csv`` (an incomplete last row, from a run killed
    while writing it, is left out)."""
    with Path(path).open() as f:
        rows = [r for r in csv.DictReader(f) if None not in r.values() and "" not in
                r.values() and None not in r]
    return [{k: float(v) for k, v in r.items()} for r in rows]


def lineage(rows: list[dict[str, float]]) -> list[dict[str, float]]:
    """The rows of the training that the run's final weights come from: a run resumed from
    a checkpoint before its last rows appends rows from that checkpoint's step on, and the
    rows it re-did (at or after that step) are left out. The file keeps them all."""
    kept: list[dict[str, float]] = []
    for r in rows:
        while kept and kept[-1]["timesteps"] >= r["timesteps"]:
            kept.pop()
        kept.append(r)
    return kept


def with_spent(rows: list[dict[str, float]]) -> list[dict[str, float]]:
    """``rows`` with ``spent_s``: the seconds of training up to each row over every resume
    (also the work a resume re-did). A segment starts where ``wall_time_s`` falls, as it did
    at each resume in curves written before the wall time was carried over."""
    if not rows or "wall_time_s" not in rows[0]:  # a curve without times has none to add
        return rows
    total, last, out = 0.0, 0.0, []
    for r in rows:
        if r["wall_time_s"] < last:
            total += last
        last = r["wall_time_s"]
        out.append({**r, "spent_s": total + last})
    return out


def read_curve(path: str | Path) -> dict[str, np.ndarray]:
    """Columns of a ``training_curve.csv`` as float arrays, steps increasing
    (:func:`lineage`), with ``spent_s`` (:func:`with_spent`)."""
    rows = lineage(with_spent(_rows(path)))
    return {k: np.array([r[k] for r in rows]) for k in (rows[0] if rows else {})}


def wall_time(path: str | Path) -> float:
    """Seconds of training a curve records, over every resume (:func:`with_spent`)."""
    rows = with_spent(_rows(path))
    return rows[-1].get("spent_s", 0.0) if rows else 0.0


def _resumed_from(path: Path, start: int) -> tuple[float, int]:
    """``(wall time, episodes)`` at the last row of ``path`` at or before step ``start``."""
    before = [r for r in lineage(_rows(path)) if r["timesteps"] <= start] if start else []
    return (before[-1]["wall_time_s"], int(before[-1]["episodes"])) if before else (0.0, 0)


class CurveWriter:
    """``training_curve.csv`` and the progress bar of any trainer.

    :meth:`episode` counts outcomes (rates over the last ``window`` episodes), :meth:`row`
    appends one CSV row, shows steps/s, the mean reward and the goal rate on the bar, and
    returns the scalars for TensorBoard. A resumed run (``start > 0``) carries the wall time
    and the episode count on from its curve's row at ``start``; ``steps_per_s`` is the speed
    since the resume.
    """

    def __init__(self, path: str | Path, total: int, start: int, progress: bool = True,
                 window: int = 100) -> None:
        self.path = Path(path)
        if not self.path.exists():
            write_text(self.path, csv_text([CURVE_FIELDS]))
            self.wall0, self.episodes = 0.0, 0
        else:
            self.wall0, self.episodes = _resumed_from(self.path, start)
        self.outcomes: deque[str] = deque(maxlen=window)
        self.start, self.t0 = start, time.perf_counter()
        self.bar = tqdm(total=total, initial=start, unit="step", disable=not progress,
                        dynamic_ncols=True)

    def episode(self, outcome: str) -> None:
        self.outcomes.append(outcome)
        self.episodes += 1

    def row(self, steps: int, reward: float, length: float) -> dict[str, float]:
        n = max(len(self.outcomes), 1)
        rates = {f"{k}_rate": sum(outcome_class(o) == k for o in self.outcomes) / n
                 for k in ("goal", "collision", "timeout")}
        elapsed = time.perf_counter() - self.t0
        speed = (steps - self.start) / max(elapsed, 1e-9)
        append_line(self.path, csv_text([[steps, self.episodes, reward, length,
                                          rates["goal_rate"], rates["collision_rate"],
                                          rates["timeout_rate"], speed,
                                          self.wall0 + elapsed]]))
        self.bar.set_postfix(steps_s=f"{speed:,.0f}", reward=f"{reward:.2f}",
                             goal=f"{rates['goal_rate']:.0%}")
        return {**{f"sinrl/{k}": v for k, v in rates.items()}, "sinrl/steps_per_s": speed}

    def close(self) -> None:
        self.bar.close()


#: ``report(steps, score)``: training progress for a caller that watches a run (a tuner's
#: pruner); ``score`` = goal % - collision % over the last episodes; it may raise to stop
Report = Callable[[int, float], None]


def score(scalars: dict[str, float]) -> float:
    """Goal % minus collision % of a curve row's scalars."""
    return 100.0 * (scalars["sinrl/goal_rate"] - scalars["sinrl/collision_rate"])


class CurveCallback(BaseCallback):
    """SB3 callback: a :class:`CurveWriter` row per rollout (mean reward and length from
    SB3's episode buffer), its scalars logged to TensorBoard and, with ``report``, its
    score reported."""

    def __init__(self, path: str | Path, total: int, window: int = 100,
                 progress: bool = True, report: Report | None = None) -> None:
        super().__init__()
        self.path, self.total, self.window, self.progress = Path(path), total, window, progress
        self.report = report
        self.curve: CurveWriter | None = None

    def _on_training_start(self) -> None:
        self.curve = CurveWriter(self.path, self.total, self.num_timesteps, self.progress,
                                 self.window)

    def _on_step(self) -> bool:
        for done, info in zip(self.locals["dones"], self.locals["infos"], strict=True):
            if done and "episode_metrics" in info:
                self.curve.episode(info["episode_metrics"]["outcome"])
        self.curve.bar.update(self.training_env.num_envs)
        return True

    def _on_rollout_end(self) -> None:
        buf = self.model.ep_info_buffer
        reward = float(np.mean([e["r"] for e in buf])) if buf else float("nan")
        length = float(np.mean([e["l"] for e in buf])) if buf else float("nan")
        scalars = self.curve.row(self.num_timesteps, reward, length)
        for k, v in scalars.items():
            self.logger.record(k, v)
        if self.report is not None:
            self.report(self.num_timesteps, score(scalars))

    def _on_training_end(self) -> None:
        self.curve.close()
