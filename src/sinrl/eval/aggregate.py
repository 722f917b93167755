"""Aggregation over seeds: one row of means and standard deviations per cell."""

from __future__ import annotations

import math
from collections import defaultdict
from typing import Any

import numpy as np


def aggregate(results: list[dict[str, Any]]) -> list[dict[str, Any]]:
    """Rows of mean ± std across seeds. Each result has ``algo``, ``train_scenario``,
    ``eval_scenario``, ``seed`` and ``metrics`` (and maybe the run's ``path``); results that
    agree on every other key (e.g. ``awareness``, ``n_agents``) form one row."""
    groups: dict[tuple, list[dict[str, Any]]] = defaultdict(list)
    for r in results:
        key = tuple(sorted((k, v) for k, v in r.items()
                           if k not in ("metrics", "seed", "path")))
        groups[key].append(r["metrics"])
    rows = []
    for key, ms in sorted(groups.items(), key=lambda kv: [str(v) for _, v in kv[0]]):
        row: dict[str, Any] = {**dict(key), "seeds": len(ms),
                               "episodes": sum(m["episodes"] for m in ms)}
        for name, metric in (("goal", "goal_rate"), ("collision", "collision_rate"),
                             ("timeout", "timeout_rate"), ("pv", "pv")):
            values = np.array([m[metric] for m in ms], dtype=float)
            row[f"{name}_mean"], row[f"{name}_std"] = float(values.mean()), float(values.std())
        for name, metric in (("collision_human", "collision_human_rate"),
                             ("collision_obstacle", "collision_obstacle_rate")):
            # evaluations from before obstacles: every collision was with a human
            fallback = "collision_rate" if name == "collision_human" else None
            values = np.array([m.get(metric, m[fallback] if fallback else 0.0) for m in ms],
                              dtype=float)
            row[f"{name}_mean"] = float(values.mean())
        for metric in ("speed_near_humans", "speed_away", "pass_behind_rate", "time_to_goal_s",
                       "path_length_success", "goal_left_share"):
            values = np.array([m.get(metric, np.nan) for m in ms], dtype=float)
            row[metric] = float(np.nanmean(values)) if np.isfinite(values).any() else math.nan
        n = np.array([m["episodes"] for m in ms], dtype=float)
        mu = np.array([m["dr_mean"] for m in ms])
        sd = np.array([m["dr_std"] for m in ms])
        pooled = float((n * mu).sum() / n.sum())
        var = float((n * (sd**2 + (mu - pooled) ** 2)).sum() / n.sum())
        row["dr_mean"], row["dr_std"] = pooled, math.sqrt(var)
        rows.append(row)
    return rows
