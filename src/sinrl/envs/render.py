"""A top-down RGB frame of one environment (matplotlib, Agg backend)."""

from __future__ import annotations

import numpy as np

from sinrl.sim.state import CrowdState


def render_frame(state: CrowdState, env: int = 0, size: int = 400,
                 extent: float = 6.0) -> np.ndarray:
    """``(size, size, 3)`` uint8 image of environment ``env``: robot (red), humans with their
    proxemic zones, goals as crosses."""
    from matplotlib.backends.backend_agg import FigureCanvasAgg
    from matplotlib.figure import Figure
    from matplotlib.patches import Circle

    fig = Figure(figsize=(size / 100, size / 100), dpi=100)
    canvas = FigureCanvasAgg(fig)
    ax = fig.add_axes((0, 0, 1, 1))
    ax.set_xlim(-extent, extent)
    ax.set_ylim(-extent, extent)
    ax.set_aspect("equal")
    ax.axis("off")
    pos, goal, r, prox = state.pos[env], state.goal[env], state.radius[env], state.proxemic[env]
    for i in range(1, pos.shape[0]):
        ax.add_patch(Circle(pos[i], r[i] + prox[i], color="tab:blue", alpha=0.12))
        ax.add_patch(Circle(pos[i], r[i], color="tab:blue"))
        ax.plot(*goal[i], "x", color="tab:blue", ms=4)
    ax.add_patch(Circle(pos[0], r[0], color="tab:red"))
    h = state.heading[env]
    ax.plot([pos[0, 0], pos[0, 0] + r[0] * np.cos(h)], [pos[0, 1], pos[0, 1] + r[0] * np.sin(h)],
            color="k", lw=1.5)
    ax.plot(*goal[0], "*", color="tab:red", ms=12)
    canvas.draw()
    return np.asarray(canvas.buffer_rgba())[..., :3].copy()
