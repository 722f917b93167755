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


def comparison_figure(path: str | Path, models: dict[str, str | Path], sim: SimConfig,
                      seed: int = 0, episodes: int = 16, reference: str = "orca") -> Path:
    """The same episode of every model in ``models`` (title -> run folder or untrained
    name) side by side in ``sim``'s scene, picked by a rule, not by eye: the lowest-index of
    ``episodes`` evaluation episodes (seed ``seed``) in which the ``reference`` model reaches
    its goal and some model does not; else the first the reference finishes; else 0."""
    runs = {}
    for title, model in {**models, "_reference": reference}.items():
        _, runs[title] = evaluate(load_policy(model), sim, episodes, seed, n_envs=8)
    ref = runs.pop("_reference")
    finished = [k for k in range(episodes) if ref.outcome[k] == "goal"]
    differ = [k for k in finished if any(ep.outcome[k] != "goal" for ep in runs.values())]
    index = (differ or finished or [0])[0]
    rule = "the first where the {0} robot reaches its goal and another does not" if differ \
        else "the first the {0} robot finishes"
    panels = [(f"{title}: {ep.outcome[index]} after {int(ep.length[index])} steps", ep, index)
              for title, ep in runs.items()]
    humans = f"{sim.human_model.upper()} humans" if sim.human_model in ("orca", "sfm") else (
        f"recorded pedestrians ({sim.human_model})")
    return plot_episodes(panels, path, suptitle=f"{sim.scenario}, {humans}, evaluation seed "
                         f"{seed}, episode {index} ({rule.format(reference)})")
