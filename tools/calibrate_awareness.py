"""Calibrate the ``mixed`` awareness preset: candidate distributions of the humans' awareness
of the robot x the untrained robots (blind goal-seeker, ORCA robot, SFM robot) x scenarios.

    python tools/calibrate_awareness.py --episodes 200 --out docs/awareness_calibration.json

The criterion (``docs/awareness.md``): the blind goal-seeker reaches at most 50 % of its goals
on circle_interaction and circle_crossing while the ORCA robot keeps at least 80 % on every
scenario. Prints a Markdown table; ``--out`` also writes every number as JSON.
"""

from __future__ import annotations

import argparse
import json
from pathlib import Path

from sinrl.eval.evaluate import evaluate
from sinrl.eval.paper import PAPER_SCENARIOS as SCENARIOS
from sinrl.sim import AWARENESS_PRESETS, AwarenessMix, SimConfig
from sinrl.train import load_policy

#: candidate mixes beside the presets: (blind probability, low, high)
CANDIDATES = {
    "uniform": AwarenessMix(0.0, 0.0, 0.5),
    "25 % blind": AwarenessMix(0.25, 0.5, 0.5),
    "half blind": AwarenessMix(0.5, 0.5, 0.5),
    "30 % blind, U[0, 0.5]": AwarenessMix(0.3, 0.0, 0.5),
    "50 % blind, U[0, 0.5]": AwarenessMix(0.5, 0.0, 0.5),
    "50 % blind, U[0.25, 0.5]": AwarenessMix(0.5, 0.25, 0.5),
    "75 % blind": AwarenessMix(0.75, 0.5, 0.5),
}
ROBOTS = ("goal-seeker", "orca", "sfm")


def calibrate(episodes: int, seed: int = 0) -> list[dict]:
    rows = []
    mixes = {**{name: AWARENESS_PRESETS[name] for name in AWARENESS_PRESETS}, **CANDIDATES}
    for name, mix in mixes.items():
        for scenario in SCENARIOS:
            for robot in ROBOTS:
                m, _ = evaluate(load_policy(robot), SimConfig(scenario=scenario, awareness=mix),
                                episodes, seed)
                rows.append({"candidate": name, "mix": mix.to_dict(), "scenario": scenario,
                             "robot": robot, "goal": m["goal_rate"],
                             "collision": m["collision_rate"], "timeout": m["timeout_rate"],
                             "pv": m["pv"]})
    return rows


def passes(rows: list[dict], name: str) -> bool:
    """The calibration criterion for candidate ``name``."""
    mine = [r for r in rows if r["candidate"] == name]
    blind = all(r["goal"] <= 50 for r in mine if r["robot"] == "goal-seeker"
                and r["scenario"] != "random")
    return blind and all(r["goal"] >= 80 for r in mine if r["robot"] == "orca")


def markdown(rows: list[dict]) -> str:
    names = list(dict.fromkeys(r["candidate"] for r in rows))
    head = ["awareness (c_i)", "criterion"] + [f"{s.replace('_', ' ')}: {robot}"
                                              for s in SCENARIOS for robot in ROBOTS]
    lines = ["| " + " | ".join(head) + " |", "|---|---|" + "---:|" * (len(head) - 2)]
    for name in names:
        mine = {(r["scenario"], r["robot"]): r for r in rows if r["candidate"] == name}
        mix = AwarenessMix(**next(r["mix"] for r in rows if r["candidate"] == name))
        cells = [f"{name} ({mix.describe()})", "yes" if passes(rows, name) else "no"]
        for s in SCENARIOS:
            for robot in ROBOTS:
                r = mine[(s, robot)]
                cells.append(f"{r['goal']:.0f} / {r['collision']:.0f} / {r['timeout']:.0f} / "
                             f"{r['pv']}")
        lines.append("| " + " | ".join(cells) + " |")
    return "\n".join(lines)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--episodes", type=int, default=200)
    parser.add_argument("--seed", type=int, default=0)
    parser.add_argument("--out", help="JSON file for every number")
    args = parser.parse_args()
    rows = calibrate(args.episodes, args.seed)
    if args.out:
        Path(args.out).write_text(json.dumps({"episodes": args.episodes, "seed": args.seed,
                                              "rows": rows}, indent=1))
    print(markdown(rows))


if __name__ == "__main__":
    main()
