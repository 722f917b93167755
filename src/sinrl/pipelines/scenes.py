"""The scenes figure: one episode of the ORCA robot in every walled scene and in a recorded
crowd, drawn with their walls (``docs/scenes.png``, ``tools/scenes_figure.py``)."""

from __future__ import annotations

from pathlib import Path

from sinrl.eval.evaluate import evaluate
from sinrl.sim import SimConfig
from sinrl.train import load_policy
from sinrl.viz.trajectory import plot_episodes

#: the panels: scenario, human model, title
PANELS = (("corridor", "orca", "corridor"), ("doorway", "orca", "doorway"),
          ("room", "orca", "room with columns"), ("zara1", "replay", "zara1, replayed"))


def scenes_figure(path: str | Path, seed: int = 0, model: str = "orca") -> Path:
    """Draw the first successful of eight episodes of ``model`` in each panel's scene (the
    first episode when none succeeds) to ``path``."""
    policy = load_policy(model)
    panels = []
    for scenario, humans, title in PANELS:
        sim = SimConfig(scenario=scenario, human_model=humans)
        _, episodes = evaluate(policy, sim, 8, seed, n_envs=8)
        index = next((k for k in range(8) if episodes.outcome[k] == "goal"), 0)
        panels.append((f"{title}: {model} robot, {episodes.outcome[index]} after "
                       f"{int(episodes.length[index])} steps", episodes, index))
    return plot_episodes(panels, path, suptitle="ORCA humans (mixed awareness) between walls; "
                         "ETH/UCY pedestrians on their recorded paths")
