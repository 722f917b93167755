"""Episode animation (GIF with Pillow, MP4 with imageio-ffmpeg's ffmpeg when installed)."""

from __future__ import annotations

from pathlib import Path

import numpy as np

from sinrl.eval.rollout import Episodes
from sinrl.viz.trajectory import ROBOT_COLOR, draw_obstacles, in_scene


def animate_episode(episodes: Episodes, index: int, path: str | Path, title: str = "",
                    fps: int = 8) -> Path:
    """Write episode ``index`` as ``.gif`` or ``.mp4`` (by suffix)."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    from matplotlib import animation
    from matplotlib.patches import Circle

    path = Path(path)
    if path.suffix not in (".gif", ".mp4"):
        raise ValueError(f"--video writes .gif or .mp4, got {path.name!r}")
    n = int(episodes.length[index])
    robot = episodes.robot_pos[index, : n + 1]
    humans = in_scene(episodes.human_pos[index, : n + 1])
    both = np.concatenate([robot, humans.reshape(-1, 2)])
    lo, hi = np.nanmin(both, axis=0) - 1.0, np.nanmax(both, axis=0) + 1.0
    fig, ax = plt.subplots(figsize=(5, 5), layout="constrained")
    ax.set_xlim(lo[0], hi[0])
    ax.set_ylim(lo[1], hi[1])
    ax.set_aspect("equal")
    ax.set_title(title, fontsize=8)
    ax.plot(*episodes.goal[index], "*", color=ROBOT_COLOR, ms=12)
    draw_obstacles(ax, episodes, index)
    start = np.nan_to_num(humans[0], nan=0.0)
    bodies = [Circle(start[i], episodes.human_radius[index, i], color="tab:blue")
              for i in range(humans.shape[1])]
    zones = [Circle(start[i], episodes.human_radius[index, i]
                    + episodes.proxemic_radius[index, i], fill=False, ls=":", color="tab:blue")
             for i in range(humans.shape[1])]
    me = Circle(robot[0], episodes.robot_radius[index], color=ROBOT_COLOR)
    for patch in (*bodies, *zones, me):
        ax.add_patch(patch)
    (trail,) = ax.plot([], [], color=ROBOT_COLOR, lw=1)
    label = ax.text(0.02, 0.97, "", transform=ax.transAxes, va="top", fontsize=8)

    def draw(t: int):
        for i, (b, z) in enumerate(zip(bodies, zones, strict=True)):
            here = bool(np.isfinite(humans[t, i, 0]))
            b.set_visible(here)
            z.set_visible(here)
            if here:
                b.center = z.center = humans[t, i]
        me.center = robot[t]
        trail.set_data(robot[: t + 1, 0], robot[: t + 1, 1])
        label.set_text(f"step {t}")
        return (*bodies, *zones, me, trail, label)

    anim = animation.FuncAnimation(fig, draw, frames=n + 1, interval=1000 / fps, blit=True)
    if path.suffix == ".gif":
        writer = animation.PillowWriter(fps=fps)
    else:
        try:
            import imageio_ffmpeg
        except ImportError as err:
            raise ValueError("an .mp4 needs imageio-ffmpeg (pip install 'sinrl[video]'); "
                             "or write a .gif") from err

        matplotlib.rcParams["animation.ffmpeg_path"] = imageio_ffmpeg.get_ffmpeg_exe()
        writer = animation.FFMpegWriter(fps=fps)
    path.parent.mkdir(parents=True, exist_ok=True)
    anim.save(path, writer=writer)
    plt.close(fig)
    return path
