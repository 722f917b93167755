"""Trajectory figures in the style of the paper's qualitative figures.

All agents' paths, their positions marked every few steps with step numbers, each human's
proxemic zone at the marks, and the robot's speed profile below. Humans are coloured by their
awareness of the robot ``c_i`` (:mod:`sinrl.sim.awareness`: 0 = the robot is invisible to
them, dashed; 0.5 = reciprocal), which the robot never observes.
"""

from __future__ import annotations

from collections.abc import Sequence
from pathlib import Path

import numpy as np

from sinrl.eval.rollout import Episodes
from sinrl.sim.routes import polygons_of
from sinrl.viz.figures import pyplot, save_figure

ROBOT_COLOR = "#d62728"
AWARENESS_CMAP = "viridis"


def _marks(n: int, every: int) -> list[int]:
    marks = list(range(0, n + 1, every))
    return marks if marks[-1] == n else [*marks, n]


WALL_COLOR = "0.2"
#: farther from the origin than this a human is parked, out of the scene (absent humans
#: wait 10 km away, :data:`sinrl.sim.scenarios.PARK`): not drawn
OFF_SCENE = 1000.0


def in_scene(points: np.ndarray) -> np.ndarray:
    """``points (..., 2)`` with the parked ones (out of the scene) replaced by NaN."""
    far = np.linalg.norm(points, axis=-1) > OFF_SCENE
    return np.where(far[..., None], np.nan, points)


def draw_obstacles(ax, episodes: Episodes, index: int) -> None:
    """Episode ``index``'s obstacles on ``ax``: every edge a dark line, closed polygons
    filled grey."""
    vertex, nxt = episodes.obstacle_vertex[index], episodes.obstacle_next[index]
    for v in np.flatnonzero(nxt >= 0):
        w = nxt[v]
        ax.plot([vertex[v, 0], vertex[w, 0]], [vertex[v, 1], vertex[w, 1]], color=WALL_COLOR,
                lw=2.5, solid_capstyle="butt", zorder=1)
    for polygon in polygons_of(vertex, nxt):
        if len(polygon) > 2:
            ax.fill(polygon[:, 0], polygon[:, 1], color="0.75", zorder=1)


def draw_trajectory(ax, episodes: Episodes, index: int, every: int = 10):
    """Episode ``index`` on ``ax``; returns the awareness colour map's mappable."""
    plt = pyplot()
    from matplotlib.colors import Normalize
    from matplotlib.patches import Circle

    n = int(episodes.length[index])
    robot = episodes.robot_pos[index, : n + 1]
    humans = in_scene(episodes.human_pos[index, : n + 1])
    cmap, norm = plt.get_cmap(AWARENESS_CMAP), Normalize(0.0, 0.5)
    marks = _marks(n, every)
    draw_obstacles(ax, episodes, index)
    for i in range(humans.shape[1]):
        aware = float(episodes.awareness[index, i])
        c = cmap(norm(min(aware, 0.5)))
        ax.plot(humans[:, i, 0], humans[:, i, 1], color=c, lw=1.0,
                ls="--" if aware <= 0.0 else "-")
        for t in marks:
            if not np.isfinite(humans[t, i, 0]):
                continue
            ax.add_patch(Circle(humans[t, i], episodes.human_radius[index, i], color=c,
                                alpha=0.15 + 0.6 * t / max(n, 1), lw=0))
            ax.add_patch(Circle(humans[t, i], episodes.human_radius[index, i]
                                + episodes.proxemic_radius[index, i], fill=False, ls=":",
                                lw=0.6, color=c))
        if np.isfinite(in_scene(episodes.human_goal[index, i])).all():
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
    ax.legend(loc="upper right", fontsize=8)
    return plt.cm.ScalarMappable(norm=norm, cmap=cmap)


def draw_speed(ax, episodes: Episodes, index: int, steps: int | None = None) -> None:
    """Episode ``index``'s robot speed over the steps, ``v_pref`` dotted."""
    n = int(episodes.length[index])
    speed = np.linalg.norm(episodes.robot_vel[index, 1 : n + 1], axis=-1)
    ax.plot(np.arange(1, n + 1), speed, color=ROBOT_COLOR)
    ax.axhline(episodes.robot_v_pref[index], color="0.5", ls=":", lw=0.8)
    ax.set_xlabel("step")
    ax.set_ylabel("robot speed (m/s)")
    ax.set_xlim(0, max(steps or n, 1))
    ax.set_ylim(0, None)


def plot_episode(episodes: Episodes, index: int, path: str | Path, every: int = 10,
                 title: str | None = None) -> Path:
    """Draw episode ``index`` of ``episodes`` to ``path`` (PNG or PDF, by suffix)."""
    return plot_episodes([(title or f"episode {index}: {episodes.outcome[index]} after "
                           f"{int(episodes.length[index])} steps", episodes, index)],
                         path, every)


def plot_episodes(panels: Sequence[tuple[str, Episodes, int]], path: str | Path,
                  every: int = 10, suptitle: str | None = None) -> Path:
    """Episodes side by side, each ``(title, episodes, index)``: trajectory above, speed
    below, one awareness colour bar; the speed axes share their step range."""
    plt = pyplot()
    fig, axes = plt.subplots(2, len(panels), figsize=(6 * len(panels), 7.5),
                             height_ratios=[4, 1], squeeze=False, layout="constrained")
    steps = max(int(ep.length[k]) for _, ep, k in panels)
    for col, (title, episodes, index) in enumerate(panels):
        mappable = draw_trajectory(axes[0, col], episodes, index, every)
        axes[0, col].set_title(title, fontsize=10)
        draw_speed(axes[1, col], episodes, index, steps)
    fig.colorbar(mappable, ax=axes[0, :].tolist(), shrink=0.6,
                 label="human awareness of the robot c_i (0: blind, dashed)")
    if suptitle:
        fig.suptitle(suptitle, fontsize=10)
    return save_figure(fig, path)
