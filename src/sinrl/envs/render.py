"""A top-down RGB frame of one environment (matplotlib, Agg backend)."""

from __future__ import annotations

import numpy as np

from sinrl.sim.state import CrowdState


def render_frame(state: CrowdState, env: int = 0, size: int = 400,
                 extent: float = 6.0) -> np.ndarray:
    """``(size, size, 3)`` uint8 image of environment ``env``: robot (red), humans with their
    proxemic zones, goals as crosses, obstacles as dark lines; a scene with obstacles or a
    recording is framed around them, an open one around the origin."""
    from matplotlib.backends.backend_agg import FigureCanvasAgg
    from matplotlib.figure import Figure
    from matplotlib.patches import Circle

    fig = Figure(figsize=(size / 100, size / 100), dpi=100)
    canvas = FigureCanvasAgg(fig)
    ax = fig.add_axes((0, 0, 1, 1))
    pos, goal, r, prox = state.pos[env], state.goal[env], state.radius[env], state.proxemic[env]
    here = state.present[env]
    vertex, nxt = state.obstacle_vertex[env], state.obstacle_next[env]
    points = np.concatenate([pos[here], goal[:1], vertex[nxt >= 0]])
    lo, hi = points.min(axis=0), points.max(axis=0)
    centre = 0.5 * (lo + hi) if len(vertex) or state.track.shape[2] else np.zeros(2)
    extent = max(extent, 0.5 * float(np.max(hi - lo)) + 0.5) if len(vertex) else extent
    ax.set_xlim(centre[0] - extent, centre[0] + extent)
    ax.set_ylim(centre[1] - extent, centre[1] + extent)
    ax.set_aspect("equal")
    ax.axis("off")
    for v in np.flatnonzero(nxt >= 0):
        w = nxt[v]
        ax.plot([vertex[v, 0], vertex[w, 0]], [vertex[v, 1], vertex[w, 1]], color="0.2", lw=2)
    for i in range(1, pos.shape[0]):
        if not here[i]:
            continue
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
