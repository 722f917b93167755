"""Who walks into whom: the robot's human collisions by the human's awareness and motion.

    python tools/research/collision_blame.py MODEL [MODEL ...] [--scenarios corridor doorway room]
        [--episodes 200]

Each model (a run folder, or ``orca`` / ``goal-seeker``) drives ``--episodes`` deterministic
episodes of each scenario (`mixed` humans, evaluation seed 0, as ``sinrl eval``). For each
episode that ends in a collision with a human, the human nearest the robot at the end is the
one it hit; the table counts those collisions whose human is blind to the robot (awareness
0) and those where the human closed the gap faster than the robot did in the last step (the
components of their velocities along the line between them): a collision the human drove.
Why (docs/training.md, "Residual on the ORCA robot"): whether the walled scenes' target of
95 % can be met under these humans at all.
"""

from __future__ import annotations

import argparse

import numpy as np

from sinrl.eval.evaluate import evaluate
from sinrl.sim import SimConfig
from sinrl.train import load_policy


def blame(model: str, scenario: str, episodes: int) -> dict[str, float]:
    """Counts of the collisions of ``model`` on ``scenario`` (see the module docstring)."""
    _, ep = evaluate(load_policy(model), SimConfig(scenario=scenario), episodes, 0)
    hits = np.flatnonzero(ep.outcome == "collision")
    blind = driven = 0
    for k in hits:
        t = int(ep.length[k])
        gap = ep.human_pos[k, t] - ep.robot_pos[k, t]  # (n, 2), robot to each human
        j = int(np.nanargmin(np.linalg.norm(gap, axis=1)))
        unit = gap[j] / max(np.linalg.norm(gap[j]), 1e-9)
        # index t holds the velocities of the last step (the one that ended in the contact)
        robot_closing = float(ep.robot_vel[k, t] @ unit)
        human_closing = float(-ep.human_vel[k, t, j] @ unit)
        blind += int(ep.awareness[k, j] == 0.0)
        driven += int(human_closing > robot_closing)
    n = max(len(hits), 1)
    return {"goal": 100 * float(np.mean(ep.outcome == "goal")),
            "collisions": 100 * len(hits) / episodes,
            "blind": 100 * blind / n, "human_driven": 100 * driven / n}


def main() -> None:
    cli = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    cli.add_argument("models", nargs="+")
    cli.add_argument("--scenarios", nargs="+", default=["corridor", "doorway", "room"])
    cli.add_argument("--episodes", type=int, default=200)
    args = cli.parse_args()
    print("| model | scenario | goal % | human collisions % | of them: blind human % | "
          "human closed faster % |")
    print("|---|---|---:|---:|---:|---:|")
    for model in args.models:
        for scenario in args.scenarios:
            b = blame(model, scenario, args.episodes)
            print(f"| {model} | {scenario} | {b['goal']:.1f} | {b['collisions']:.1f} | "
                  f"{b['blind']:.0f} | {b['human_driven']:.0f} |")


if __name__ == "__main__":
    main()
