"""The navigation study's table (docs/training.md, "Through the crowd"), from the kept runs'
own evaluation files (``tools/experiment_eval.sh``), never typed in.

    python tools/experiment_table.py docs/experiments/navigation

Each kept run ``FOLDER/VARIANT/seed_K`` holds ``eval/circle_crossing/metrics.json`` and
``eval/random/metrics.json`` (200 episodes each) and the suites ``eval/walls``,
``eval/real`` and ``eval/generalization`` (``suite.json``). One row per run: circle
crossing's goal / collision %, distance ratio of the successes, time to goal and path
length, turning side; random's goal; the walls' three goals; the mean goal over the recorded
scenes; the generalization suite's lowest condition. Then the references under the same
settings: the ORCA robot and the blind goal-seeker (the suites' own rows; circle crossing
and random from ``FOLDER/references`` and the generalization suite), and the paper-reward
Spiking-PPO-SD of ``docs/results`` (``FOLDER/references``). A cell a run was not evaluated
on is ``–``.
"""

from __future__ import annotations

import json
import sys
from pathlib import Path
from typing import Any

import numpy as np

from sinrl.sim import SimConfig
from sinrl.viz.tables import human_settings, number

WALLS = ("corridor", "doorway", "room")
#: the paper-reward grid's references (``tools/grid_table.py``): the same 200 circle-crossing
#: episodes under the same humans
GRID_REFERENCES = Path(__file__).resolve().parents[1] / "docs" / "grid_references"
HEAD = ["run", "CC goal / col. %", "CC DR", "CC time (s)", "CC path (m)", "CC goal left %",
        "random goal %",
        "walls: corridor / doorway / room", "real: mean goal % (episodes per condition)",
        "generalization: lowest"]


def _read(path: Path) -> Any:
    return json.loads(path.read_text()) if path.exists() else None


def _own(suite: dict | None) -> dict | None:
    """A suite's row of the evaluated run (the one that is not a reference)."""
    if suite is None:
        return None
    return next(v for k, v in suite.items() if k not in ("goal-seeker", "orca"))


def get(metrics: dict | None, fmt: str, *keys: str) -> str:
    """``fmt`` of ``metrics``' values at ``keys``; ``–`` where one is missing or NaN."""
    values = [None if metrics is None else metrics.get(k) for k in keys]
    if any(number(v, "") == "–" for v in values):  # missing, or NaN: nothing to measure
        return "–"
    return fmt.format(*values)


def _cells(cc: dict | None, rnd: dict | None, walls: dict | None, real: dict | None,
           general: dict | None) -> list[str]:
    wall = "–" if walls is None else " / ".join(f"{walls[c]['goal_rate']:.0f}" for c in WALLS)
    if real is None:
        real_cell = "–"
    else:
        goals = [m["goal_rate"] for m in real.values()]
        real_cell = f"{np.mean(goals):.1f} ({next(iter(real.values()))['episodes']})"
    low = "–"
    if general is not None:
        name, worst = min(general.items(), key=lambda kv: kv[1]["goal_rate"])
        low = f"{worst['goal_rate']:.0f} ({name})"
    return [get(cc, "{:.1f} / {:.1f}", "goal_rate", "collision_rate"),
            get(cc, "{:.2f}", "dr_success_mean"), get(cc, "{:.1f}", "time_to_goal_s"),
            get(cc, "{:.1f}", "path_length_success"), get(cc, "{:.0f}", "goal_left_share"),
            get(rnd, "{:.1f}", "goal_rate"), wall, real_cell, low]


def rows(folder: Path, prefixes: tuple[str, ...] = ("",)) -> tuple[list[str], set[str]]:
    lines, humans = [], set()
    for run in [r for prefix in prefixes for r in sorted(folder.glob(f"{prefix}*/seed_*"))]:
        ev = run / "eval"
        if not ev.is_dir():
            continue
        config = _read(ev / "circle_crossing" / "config.json")
        if config is not None:
            humans.add(human_settings(SimConfig.from_dict(config["sim"])))
        cells = _cells(_read(ev / "circle_crossing" / "metrics.json"),
                       _read(ev / "random" / "metrics.json"),
                       _own(_read(ev / "walls" / "suite.json")),
                       _own(_read(ev / "real" / "suite.json")),
                       _own(_read(ev / "generalization" / "suite.json")))
        lines.append(f"| {run.parent.name} {run.name} | " + " | ".join(cells) + " |")
    return lines, humans


def _suite_of(folder: Path, name: str, reference: str) -> dict | None:
    """``reference``'s row of suite ``name`` from the kept run evaluated on the most
    episodes (the suites seed their episodes alike: the same episodes as the runs')."""
    found = [suite[reference] for path in sorted(folder.glob(f"*/seed_*/eval/{name}/suite.json"))
             if reference in (suite := _read(path))]
    return max(found, key=lambda row: next(iter(row.values()))["episodes"], default=None)


def references(folder: Path) -> list[str]:
    refs = folder / "references"
    lines = []
    for name in ("orca", "goal-seeker"):
        general = _suite_of(folder, "generalization", name)
        rnd = None if general is None else general.get("random")
        cc = _read(refs / f"cc_{name}" / "metrics.json") or _read(GRID_REFERENCES / name / "eval"
                                                                 / "cc_mixed.json")
        cells = _cells(cc, rnd,
                       _suite_of(folder, "walls", name), _suite_of(folder, "real", name),
                       general)
        lines.append(f"| {name} (reference) | " + " | ".join(cells) + " |")
    paper = _cells(_read(refs / "cc_spiking-ppo-sd" / "metrics.json"), None, None,
                   _own(_read(refs / "real_spiking-ppo-sd" / "suite.json")), None)
    lines.append("| spiking-ppo-sd, paper reward (docs/results) | " + " | ".join(paper) + " |")
    return lines


def table(folder: Path, prefixes: tuple[str, ...] = ("",)) -> list[str]:
    """The table of the runs ``FOLDER/PREFIX*/seed_K`` (each prefix in turn) and the
    references."""
    body, humans = rows(folder, prefixes)
    if len(humans) > 1:
        raise SystemExit(f"{folder}: evaluations under different humans: {sorted(humans)}")
    caption = (f"Humans: {humans.pop() if humans else 'none evaluated'} on circle crossing and "
               "random; the suites' own human models elsewhere (`replay`, `replay_reactive` "
               "among the recorded pedestrians). Deterministic, evaluation seed 0; DR and "
               "time to goal over the successes; goal left: of the moving steps with the goal "
               "more than 45° off the heading, the share with the goal on the left; real: the "
               "mean over its ten conditions (five scenes, replayed and reactive).")
    return [caption, "", "| " + " | ".join(HEAD) + " |", "|---|" + "---:|" * (len(HEAD) - 1),
            *body, *references(folder)]


CONFIRM_HEAD = ["run", "PPO steps", "training goal at the end", "first 95 % (training)",
                "goal / col. / TO %", "DR", "time to goal (s)"]


def _confirm_cells(metrics: dict | None) -> list[str]:
    return [get(metrics, "{:.1f} / {:.1f} / {:.1f}", "goal_rate", "collision_rate",
                "timeout_rate"),
            get(metrics, "{:.2f}", "dr_success_mean"), get(metrics, "{:.1f}", "time_to_goal_s")]


def confirm_table(folder: Path) -> list[str]:
    """A confirmation of training settings on fresh seeds (docs/training.md, "Training in
    minutes"): per run ``FOLDER/seed_K`` its training curve (the rolling goal rate of the last
    100 training episodes: at the end, and the step it first reached 95 %) and its
    deterministic circle-crossing evaluation, beside the ORCA robot and the goal-seeker."""
    from sinrl.train.callbacks import read_curve

    lines, humans = [], set()
    for run in sorted(folder.glob("seed_*"), key=lambda p: int(p.name.split("_")[1])):
        curve = read_curve(run / "training_curve.csv")
        hits = (curve["goal_rate"] >= 0.95).nonzero()[0]
        first = f"{curve['timesteps'][hits[0]] / 1e6:.2f}M" if len(hits) else "never"
        config = _read(run / "eval" / "circle_crossing" / "config.json")
        if config is not None:
            humans.add(human_settings(SimConfig.from_dict(config["sim"])))
        lines.append(f"| {run.name} | {curve['timesteps'][-1] / 1e6:.2f}M | "
                     f"{100 * curve['goal_rate'][-1]:.0f} % | {first} | " + " | ".join(
                         _confirm_cells(_read(run / "eval/circle_crossing/metrics.json"))) + " |")
    for name in ("orca", "goal-seeker"):
        cells = _confirm_cells(_read(GRID_REFERENCES / name / "eval" / "cc_mixed.json"))
        lines.append(f"| {name} (reference) | – | – | – | " + " | ".join(cells) + " |")
    caption = (f"Humans: {humans.pop() if len(humans) == 1 else 'none evaluated'} "
               "on circle crossing; 200 deterministic evaluation episodes, evaluation seed 0; "
               "DR and time to goal over the successes; the training goal rate is the last "
               "100 (stochastic) training episodes of the training distribution.")
    return [caption, "", "| " + " | ".join(CONFIRM_HEAD) + " |",
            "|---|" + "---:|" * (len(CONFIRM_HEAD) - 1), *lines]


if __name__ == "__main__":
    for arg in sys.argv[1:]:
        make = confirm_table if Path(arg).name.startswith("confirm") else table
        print("\n".join(make(Path(arg))))
