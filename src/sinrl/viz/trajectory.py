"""Trajectory figure in the style of the paper's qualitative figures.

All agents' paths, their positions marked every few steps with step numbers, each human's
proxemic zone at the marks, and the robot's speed profile below.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

from sinrl.eval.rollout import Episodes
from sinrl.viz.figures import pyplot, save_figure

ROBOT_COLOR = "#d62728"


def plot_episode(episodes: Episodes, index: int, path: str | Path, every: int = 10,
                 title: str | None = None) -> Path:
    """Draw episode ``index`` of ``episodes`` to ``path`` (PNG or PDF, by suffix)."""
    plt = pyplot()
    from matplotlib.patches import Circle

    n = int(episodes.length[index])
    robot = episodes.robot_pos[index, : n + 1]
    humans = episodes.human_pos[index, : n + 1]
    fig, (ax, ax_v) = plt.subplots(2, 1, figsize=(6, 7.5), height_ratios=[4, 1],
                                   layout="constrained")
    palette = [c for k, c in enumerate(plt.get_cmap("tab10").colors) if k != 3]  # no red
    marks = list(range(0, n + 1, every))
    if marks[-1] != n:
        marks.append(n)
    for i in range(humans.shape[1]):
        c = palette[i % len(palette)]
        ax.plot(humans[:, i, 0], humans[:, i, 1], color=c, lw=1.0, alpha=0.8)
        for t in marks:
            ax.add_patch(Circle(humans[t, i], episodes.human_radius[index, i], color=c,
                                alpha=0.15 + 0.6 * t / max(n, 1), lw=0))
            ax.add_patch(Circle(humans[t, i], episodes.human_radius[index, i]
                                + episodes.proxemic_radius[index, i], fill=False, ls=":",
                                lw=0.6, color=c))
        ax.plot(*episodes.human_goal[index, i], "x", color=c, ms=5)
    ax.plot(robot[:, 0], robot[:, 1], color=ROBOT_COLOR, lw=1.8)
    for t in marks:
        ax.add_patch(Circle(robot[t], episodes.robot_radius[index], color=ROBOT_COLOR,
                            alpha=0.3 + 0.7 * t / max(n, 1)))
        ax.annotate(str(t), robot[t], xytext=(4, 4), textcoords="offset points", fontsize=7)
    ax.plot(*episodes.goal[index], "*", color=ROBOT_COLOR, ms=14, label="robot goal")
    ax.set_aspect("equal")
    ax.set_xlabel("x (m)")
    ax.set_ylabel("y (m)")
    ax.set_title(title or f"episode {index}: {episodes.outcome[index]} after {n} steps")
    ax.legend(loc="upper right", fontsize=8)
    speed = np.linalg.norm(episodes.robot_vel[index, 1 : n + 1], axis=-1)
    ax_v.plot(np.arange(1, n + 1), speed, color=ROBOT_COLOR)
    ax_v.set_xlabel("step")
    ax_v.set_ylabel("robot speed (m/s)")
    ax_v.set_xlim(0, max(n, 1))
    ax_v.set_ylim(0, None)
    return save_figure(fig, path)
