"""The per-seed tables of docs/generalization.md, from the kept runs' evaluation files.

    python tools/grid_table.py docs/grid docs/grid_earlier/2.5M docs/grid_earlier/4M

Each kept run ``FOLDER/ALGO/SCENARIO/seed_K`` holds ``eval/cc_mixed.json`` and
``eval/cc_invisible.json`` (``sinrl eval`` metrics, 200 episodes of circle crossing) and
``eval/suite.json`` (``sinrl eval --suite generalization``, 100 episodes per condition).
Prints one markdown table per folder: goal / collision / timeout under ``mixed``, the
distance ratio, goal under ``invisible`` and the goal rate of every suite condition, then
the mean and standard deviation of each approach's ``mixed`` goal rate over its seeds.
"""

from __future__ import annotations

import json
import sys
from pathlib import Path

import numpy as np

from sinrl.eval.suite import GENERALIZATION


def table(folder: Path) -> list[str]:
    runs = sorted(folder.glob("*/*/seed_*"), key=lambda p: (p.parent.parent.name, p.name))
    names = [c.name for c in GENERALIZATION]
    head = ["run", "steps", "CC `mixed` G / C / T", "DR", "CC `invisible` G", *names]
    lines = ["| " + " | ".join(head) + " |", "|" + "---|" * len(head)]
    goals: dict[str, list[float]] = {}
    for run in runs:
        ev = run / "eval"
        if not (ev / "suite.json").exists():
            continue
        mixed = json.loads((ev / "cc_mixed.json").read_text())
        invisible = json.loads((ev / "cc_invisible.json").read_text())
        suite = json.loads((ev / "suite.json").read_text())
        own = next(v for k, v in suite.items() if k not in ("goal-seeker", "orca"))
        steps = json.loads((run / "policy.json").read_text())["timesteps"]
        goals.setdefault(run.parent.parent.name, []).append(mixed["goal_rate"])
        lines.append(
            f"| {run.parent.parent.name} {run.name} | {steps / 1e6:.1f}M | "
            f"{mixed['goal_rate']:.1f} / {mixed['collision_rate']:.1f} / "
            f"{mixed['timeout_rate']:.1f} | {mixed['dr_mean']:.2f} | "
            f"{invisible['goal_rate']:.1f} | "
            + " | ".join(f"{own[n]['goal_rate']:.0f}" for n in names) + " |")
        reference = suite
    for name in ("goal-seeker", "orca"):
        lines.append(f"| {name} | | | | | "
                     + " | ".join(f"{reference[name][n]['goal_rate']:.0f}" for n in names)
                     + " |")
    lines.append("")
    for algo, values in goals.items():
        lines.append(f"{algo}: `mixed` goal over {len(values)} seeds {np.mean(values):.1f} ± "
                     f"{np.std(values):.1f} %")
    return lines


if __name__ == "__main__":
    for arg in sys.argv[1:]:
        print(f"{arg}:\n")
        print("\n".join(table(Path(arg))))
        print()
