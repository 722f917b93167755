"""Evaluation metrics computed from recorded trajectories (docs/decisions.md, Evaluation).

* Goal / Collision / Timeout: percentages of episodes.
* PV: proxemic violations, the (step, human) pairs where the robot enters a zone
  (``gap < r_prox``, gap edge to edge) it was not in at the previous step; a zone occupied
  at the first step counts once. Summed over episodes.
* DR: path length / (start-goal distance - goal tolerance), mean and std over all episodes
  (and over successful ones).
* Also: time to goal, min distance to humans, robot jerk (mean |d^2 v / dt^2|).
* Behaviour (the paper's "slows down and passes behind"): the robot's speed as a fraction of
  its ``v_pref`` on steps with a human centre within the interaction radius (2 m) and on
  steps without; and, over the encounters (a human whose body-edge gap to the robot drops
  below :data:`ENCOUNTER_GAP`), the share where the robot passes *behind* the human: at the
  closest approach the robot lies behind the walking human (``(p_0 - p_i) . v_i < 0``).
"""

from __future__ import annotations

from typing import Any

import numpy as np

from sinrl.eval.rollout import Episodes
from sinrl.sim.dynamics import COLLISION_OUTCOMES


def proxemic_violations(ep: Episodes, k: int) -> int:
    """PV of episode ``k``: entries into human zones over steps ``1..length``."""
    n = int(ep.length[k])
    gap = (np.linalg.norm(ep.human_pos[k, 1:n + 1] - ep.robot_pos[k, 1:n + 1, None], axis=-1)
           - ep.robot_radius[k] - ep.human_radius[k])
    inside = gap < ep.proxemic_radius[k]
    before = np.vstack([np.zeros((1, inside.shape[1]), bool), inside[:-1]])
    return int(np.sum(inside & ~before))


def path_length(ep: Episodes, k: int) -> float:
    n = int(ep.length[k])
    return float(np.linalg.norm(np.diff(ep.robot_pos[k, :n + 1], axis=0), axis=1).sum())


def distance_ratio(ep: Episodes, k: int, goal_tolerance: float) -> float:
    start = np.linalg.norm(ep.goal[k] - ep.robot_pos[k, 0])
    return path_length(ep, k) / max(float(start) - goal_tolerance, 1e-9)


def jerk(ep: Episodes, k: int, dt: float) -> float:
    v = ep.robot_vel[k, 1:int(ep.length[k]) + 1]
    if len(v) < 4:
        return 0.0
    return float(np.linalg.norm(np.diff(v, n=2, axis=0), axis=1).mean() / dt**2)


#: how far off its heading the goal must be for a step to count in the turning side (rad)
OFF_GOAL = np.pi / 4
#: the slowest a robot may move for its heading to be read from its velocity (m/s)
MOVING = 0.05


def turning_sides(ep: Episodes, k: int) -> tuple[int, int]:
    """Episode ``k``'s moving steps with the goal more than :data:`OFF_GOAL` off the
    robot's heading (its velocity's direction): how many with the goal on its left, how many
    on its right. A policy that always loops one way shows as one side only."""
    n = int(ep.length[k])
    vel = ep.robot_vel[k, 1:n + 1]
    to_goal = ep.goal[k] - ep.robot_pos[k, 1:n + 1]
    moving = np.linalg.norm(vel, axis=1) > MOVING
    angle = np.arctan2(to_goal[:, 1], to_goal[:, 0]) - np.arctan2(vel[:, 1], vel[:, 0])
    angle = (angle + np.pi) % (2 * np.pi) - np.pi
    off = moving & (np.abs(angle) > OFF_GOAL)
    return int(np.sum(off & (angle > 0))), int(np.sum(off & (angle < 0)))


#: body-edge gap (m) under which a human and the robot count as an encounter
ENCOUNTER_GAP = 1.0
#: a human slower than this (m/s) at the closest approach has no front or back
WALKING = 0.1


def speed_profile(ep: Episodes, k: int, near: float) -> tuple[np.ndarray, np.ndarray]:
    """Episode ``k``'s robot speed over ``v_pref`` per step ``(n,)`` and whether a human
    centre was within ``near`` metres at that step ``(n,)``."""
    n = int(ep.length[k])
    speed = np.linalg.norm(ep.robot_vel[k, 1:n + 1], axis=-1) / ep.robot_v_pref[k]
    dist = np.linalg.norm(ep.human_pos[k, 1:n + 1] - ep.robot_pos[k, 1:n + 1, None], axis=-1)
    return speed, (dist < near).any(axis=1) if dist.size else np.zeros(n, bool)


def encounter_list(ep: Episodes, k: int) -> list[tuple[int, int, bool]]:
    """Episode ``k``'s encounters (see the module docstring) as ``(human, step of the
    closest approach, the robot passed behind)``."""
    n = int(ep.length[k])
    rel = ep.robot_pos[k, :n + 1, None] - ep.human_pos[k, :n + 1]  # (n+1, humans, 2)
    gap = np.linalg.norm(rel, axis=-1) - ep.robot_radius[k] - ep.human_radius[k]
    found = []
    for i in range(gap.shape[1]):
        t = int(np.argmin(gap[:, i]))
        v = ep.human_vel[k, t, i]
        if gap[t, i] < ENCOUNTER_GAP and np.hypot(*v) >= WALKING:
            found.append((i, t, bool(rel[t, i] @ v < 0.0)))
    return found


def encounters(ep: Episodes, k: int) -> tuple[int, int]:
    """``(encounters, passed behind)`` of episode ``k``."""
    found = encounter_list(ep, k)
    return len(found), sum(behind for _, _, behind in found)


def behaviour(ep: Episodes, near: float = 2.0) -> dict[str, float | int]:
    """Speeds near and away from humans and the pass-behind share over all episodes."""
    profiles = [speed_profile(ep, k, near) for k in range(len(ep.length))]
    speed = np.concatenate([p[0] for p in profiles]) if profiles else np.zeros(0)
    close = np.concatenate([p[1] for p in profiles]) if profiles else np.zeros(0, bool)
    pairs = np.array([encounters(ep, k) for k in range(len(ep.length))]).reshape(-1, 2)
    met, behind = (int(x) for x in pairs.sum(axis=0))
    return {"speed_near_humans": _mean(speed[close]), "speed_away": _mean(speed[~close]),
            "encounters": met,
            "pass_behind_rate": 100.0 * behind / met if met else float("nan")}


def _left_share(sides: list[tuple[int, int]]) -> float:
    """% of all off-goal steps with the goal on the left (NaN without any)."""
    left = sum(s[0] for s in sides)
    total = left + sum(s[1] for s in sides)
    return 100.0 * left / total if total else float("nan")


def _mean(values) -> float:
    arr = np.asarray(values, dtype=float)
    arr = arr[np.isfinite(arr)]
    return float(arr.mean()) if arr.size else float("nan")


def summarize(ep: Episodes, goal_tolerance: float = 0.3, dt: float = 0.25,
              near: float = 2.0) -> dict[str, Any]:
    """The metrics of all episodes of ``ep`` as a JSON-ready dict (``near``: the radius of
    the speed-near-humans measure, the simulator's interaction radius)."""
    n = len(ep.length)
    outcome = np.asarray(ep.outcome)
    success = outcome == "goal"
    dr = np.array([distance_ratio(ep, k, goal_tolerance) for k in range(n)])
    gaps = [m.get("min_distance", np.nan) for m in ep.metrics]
    dev = [m.get("human_speed_deviation", np.nan) for m in ep.metrics]
    return {
        "episodes": n,
        "goal_rate": 100.0 * float(success.mean()),
        "collision_rate": 100.0 * float(np.mean(np.isin(outcome, COLLISION_OUTCOMES))),
        "collision_human_rate": 100.0 * float(np.mean(outcome == "collision")),
        "collision_obstacle_rate": 100.0 * float(np.mean(outcome == "collision_obstacle")),
        "timeout_rate": 100.0 * float(np.mean(outcome == "timeout")),
        "pv": int(sum(proxemic_violations(ep, k) for k in range(n))),
        "dr_mean": float(dr.mean()),
        "dr_std": float(dr.std()),
        "dr_success_mean": float(dr[success].mean()) if success.any() else float("nan"),
        "dr_success_std": float(dr[success].std()) if success.any() else float("nan"),
        "time_to_goal_s": float(ep.length[success].mean() * dt) if success.any() else float("nan"),
        "path_length_success": _mean([m.get("path_length", np.nan) for m, ok in
                                      zip(ep.metrics, success, strict=True) if ok]),
        "min_distance_mean": _mean(gaps),
        "human_speed_deviation_mean": _mean(dev),
        "jerk_mean": float(np.mean([jerk(ep, k, dt) for k in range(n)])),
        "goal_left_share": _left_share([turning_sides(ep, k) for k in range(n)]),
        **behaviour(ep, near),
    }
