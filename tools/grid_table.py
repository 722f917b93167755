"""The per-seed tables of docs/generalization.md, from the kept runs' evaluation files.

    python tools/grid_table.py docs/grid docs/grid_earlier/2.5M docs/grid_earlier/4M

Each kept run ``FOLDER/ALGO/circle_crossing/seed_K`` (the runs of other training scenarios are
left out: these are circle-crossing tables) holds ``eval/cc_mixed.json`` and
``eval/cc_invisible.json`` (``sinrl eval`` metrics, 200 episodes of circle crossing) and
``eval/suite.json`` (``sinrl eval --suite generalization``, 100 episodes per condition).
Prints one markdown table per folder, captioned with the humans of its evaluations (read
from the ``*.config.json`` saved beside them): goal / collision / timeout under ``mixed``,
the distance ratio, goal under ``invisible`` and the goal rate of every suite condition; the
blind goal-seeker and the ORCA robot under the same settings (the suite's own reference rows,
the goal-seeker's circle-crossing evaluations from ``docs/grid_references``); then the mean
and standard deviation of each approach's ``mixed`` goal rate over its seeds.
"""

from __future__ import annotations

import json
import sys
from pathlib import Path

import numpy as np

from sinrl.eval.suite import GENERALIZATION
from sinrl.sim import SimConfig
from sinrl.viz.tables import human_settings

REFERENCES = Path(__file__).resolve().parents[1] / "docs" / "grid_references"


def _settings(config: Path) -> SimConfig:
    return SimConfig.from_dict(json.loads(config.read_text())["sim"])


def _circle_crossing(ev: Path) -> tuple[dict, dict, SimConfig, SimConfig]:
    """The ``mixed`` and ``invisible`` metrics of an ``eval/`` folder and their humans."""
    return (json.loads((ev / "cc_mixed.json").read_text()),
            json.loads((ev / "cc_invisible.json").read_text()),
            _settings(ev / "cc_mixed.config.json"), _settings(ev / "cc_invisible.config.json"))


def table(folder: Path) -> list[str]:
    runs = sorted(folder.glob("*/circle_crossing/seed_*"),  # the table is circle crossing's
                  key=lambda p: (p.parent.parent.name, p.name))
    names = [c.name for c in GENERALIZATION]
    head = ["run", "steps", "CC `mixed` G / C / T", "DR", "CC `invisible` G", *names]
    lines = ["| " + " | ".join(head) + " |", "|" + "---|" * len(head)]
    goals: dict[str, list[float]] = {}
    humans: set[tuple[str, str]] = set()
    for run in runs:
        ev = run / "eval"
        if not (ev / "suite.json").exists():
            continue
        mixed, invisible, sim_m, sim_i = _circle_crossing(ev)
        humans.add((human_settings(sim_m), human_settings(sim_i)))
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
        cc = "| | |"
        ev = REFERENCES / name / "eval"
        if (ev / "cc_mixed.json").exists():
            mixed, invisible, sim_m, sim_i = _circle_crossing(ev)
            if (human_settings(sim_m), human_settings(sim_i)) in humans:
                cc = (f"{mixed['goal_rate']:.1f} / {mixed['collision_rate']:.1f} / "
                      f"{mixed['timeout_rate']:.1f} | {mixed['dr_mean']:.2f} | "
                      f"{invisible['goal_rate']:.1f} |")
        lines.append(f"| {name} | | {cc} "
                     + " | ".join(f"{reference[name][n]['goal_rate']:.0f}" for n in names)
                     + " |")
    if len(humans) != 1:
        raise SystemExit(f"{folder}: evaluations under different humans: {sorted(humans)}")
    (mixed_humans, invisible_humans), = humans
    lines.insert(0, f"Humans: {mixed_humans} (the `invisible` column: {invisible_humans}); "
                    "the suite's conditions under the first.")
    lines.insert(1, "")
    lines.append("")
    for algo, values in goals.items():
        lines.append(f"{algo}: `mixed` goal over {len(values)} seeds {np.mean(values):.1f} ± "
                     f"{np.std(values):.1f} %")
    return lines


def headline(folder: Path, paper: dict) -> list[str]:
    """The README's headline: per approach, its circle-crossing seeds' mean goal rate, path
    efficiency, time to goal and path length, and the goal rate on ``random`` (a scenario it
    never trained on), beside the paper's numbers (``paper``: ``paper_results.json``) and the
    blind goal-seeker and the ORCA robot under the same humans."""
    rows: dict[str, list[tuple[dict, dict]]] = {}
    humans = set()
    for run in sorted(folder.glob("*/circle_crossing/seed_*")):
        ev = run / "eval"
        if not (ev / "suite.json").exists():
            continue
        mixed, _, sim_m, _ = _circle_crossing(ev)
        humans.add(human_settings(sim_m))
        suite = json.loads((ev / "suite.json").read_text())
        own = next(v for k, v in suite.items() if k not in ("goal-seeker", "orca"))
        rows.setdefault(run.parent.parent.name, []).append((mixed, own["random"]))
        reference = suite
    if len(humans) != 1:
        raise SystemExit(f"{folder}: evaluations under different humans: {sorted(humans)}")
    lines = [f"Humans: {humans.pop()}; 200 circle-crossing episodes per seed, 100 on "
             "`random` (deterministic, evaluation seed 0); mean ± std over seeds.", "",
             "| approach | seeds | circle crossing: goal % | DR (successes) | time to goal (s) "
             "| path (m) | random (unseen): goal % | paper: circle crossing / random goal % |",
             "|---|---:|---:|---:|---:|---:|---:|---|"]

    def spread(values: list[float], digits: int = 1) -> str:
        tail = f" ± {np.std(values):.{digits}f}" if len(values) > 1 else ""
        return f"{np.mean(values):.{digits}f}{tail}"

    for algo in ("spiking-ppo-sd", "spiking-ppo-cuba", "si-ppo", "sarl"):
        if algo not in rows:
            continue
        cc, rnd = zip(*rows[algo], strict=True)
        ours = paper["circle_crossing"].get(algo)
        theirs = f"{ours['circle_crossing'][0]:.2f} / {ours['random'][0]:.2f}" if ours else ""
        lines.append(f"| {algo} | {len(cc)} | {spread([m['goal_rate'] for m in cc])} | "
                     f"{spread([m['dr_success_mean'] for m in cc], 2)} | "
                     f"{spread([m['time_to_goal_s'] for m in cc])} | "
                     f"{spread([m['path_length_success'] for m in cc])} | "
                     f"{spread([m['goal_rate'] for m in rnd])} | {theirs} |")
    for name in ("goal-seeker", "orca"):
        ev = REFERENCES / name / "eval"
        if not (ev / "cc_mixed.json").exists():
            continue
        mixed, _, sim_m, _ = _circle_crossing(ev)
        lines.append(f"| {name} (reference) | | {mixed['goal_rate']:.1f} | "
                     f"{mixed['dr_success_mean']:.2f} | {mixed['time_to_goal_s']:.1f} | "
                     f"{mixed['path_length_success']:.1f} | "
                     f"{reference[name]['random']['goal_rate']:.1f} | |")
    return lines


if __name__ == "__main__":
    for arg in sys.argv[1:]:
        print(f"{arg}:\n")
        print("\n".join(table(Path(arg))))
        print()
