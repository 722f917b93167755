"""The behaviour figure: Spiking-PPO-SD and SARL on the same episode, the way the paper's
"socially integrated" figure shows a robot that slows down and passes behind a human.

The episode is picked by a fixed rule, so the figure is not chosen by eye: among the report's
evaluation episodes on circle_crossing (same seeds, hence the same layouts and the same
humans for both policies), the lowest-index one in which both robots reach their goal and
Spiking-PPO-SD passes behind a human whose awareness is at most :data:`LOW_AWARENESS` (a
human that yields little or not at all); else the lowest-index one both reach the goal; else
episode 0. Each policy is the lowest seed trained on circle_crossing.
"""

from __future__ import annotations

from collections.abc import Sequence
from pathlib import Path
from typing import Any

from sinrl.eval.evaluate import evaluate
from sinrl.eval.metrics import encounter_list
from sinrl.eval.paper import MAIN_SCENARIO
from sinrl.eval.rollout import Episodes
from sinrl.sim import SimConfig
from sinrl.train import load_policy
from sinrl.viz.trajectory import plot_episodes

LOW_AWARENESS = 0.25
POLICIES = ("spiking-ppo-sd", "sarl")


def pick_episode(first: Episodes, second: Episodes) -> tuple[int, str]:
    """The episode index by the rule of the module docstring, and the rule that chose it."""
    both = [k for k in range(len(first.length))
            if first.outcome[k] == "goal" and second.outcome[k] == "goal"]
    for k in both:
        if any(behind and first.awareness[k, i] <= LOW_AWARENESS
               for i, _, behind in encounter_list(first, k)):
            return k, (f"the first episode where both reach the goal and Spiking-PPO-SD passes "
                       f"behind a human of awareness <= {LOW_AWARENESS}")
    if both:
        return both[0], "the first episode where both reach the goal"
    return 0, "episode 0 (no episode where both reach the goal)"


def behaviour_figure(runs: Sequence[Any], sim: SimConfig, episodes: int, seed: int,
                     path: str | Path) -> str | None:
    """Draw the figure to ``path`` from the lowest-seed circle_crossing runs of
    :data:`POLICIES`; returns the caption, or ``None`` when one of them is missing."""
    chosen = {}
    for algo in POLICIES:
        mine = [r for r in runs if r.algo == algo and r.train_scenario == MAIN_SCENARIO]
        if not mine:
            return None
        chosen[algo] = min(mine, key=lambda r: r.seed)
    recorded = {}
    for algo, run in chosen.items():
        policy = load_policy(run.path)
        _, recorded[algo] = evaluate(policy, sim, episodes, seed)
    sd, sarl = (recorded[a] for a in POLICIES)
    k, rule = pick_episode(sd, sarl)
    panels = [(f"{algo} (seed {chosen[algo].seed}): {ep.outcome[k]} after "
               f"{int(ep.length[k])} steps", ep, k) for algo, ep in recorded.items()]
    plot_episodes(panels, path, suptitle=f"circle crossing, evaluation episode {k} (seed "
                                         f"{seed}): {rule}")
    return (f"Evaluation episode {k} of {episodes} on {MAIN_SCENARIO}, {rule}; humans coloured "
            "by their awareness of the robot (dashed: the robot is invisible to them).")
