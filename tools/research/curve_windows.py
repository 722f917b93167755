"""Training curves read at marks: one Markdown row per run, each cell a column of its
``training_curve.csv`` (default the training goal rate of the last 100 episodes) averaged
over the curve rows in the window of ``--window`` steps that ends at the mark. The tables of
docs/training.md ("The step budget of the grid") come from it.

    python tools/curve_windows.py docs/grid/*/circle_interaction/seed_* --marks 2e6:6e6:5e5
    python tools/curve_windows.py RUN ... --marks 1e6:1e7:1e6 --column goal_rate ep_reward_mean

A mark past a run's last row, or with no row in its window, reads ``-``.
"""

from __future__ import annotations

import argparse
from pathlib import Path

import numpy as np

from sinrl.train.callbacks import read_curve


def parse_marks(text: str) -> list[int]:
    """``"2e6:4e6:5e5"`` (start:stop:step, stop included) or ``"1e6,2e6"`` to steps."""
    if ":" in text:
        start, stop, step = (float(v) for v in text.split(":"))
        if step <= 0 or stop < start:
            raise ValueError(f"--marks {text!r}: need start <= stop and step > 0")
        return [int(round(v)) for v in np.arange(start, stop + step / 2, step)]
    return [int(float(v)) for v in text.split(",")]


def window_means(curve: dict[str, np.ndarray], column: str, marks: list[int],
                 window: int) -> list[float | None]:
    """Mean of ``column`` over rows with ``mark - window < timesteps <= mark``, per mark."""
    if column not in curve:
        raise KeyError(f"no column {column!r} in the curve; columns: {sorted(curve)}")
    steps = curve["timesteps"]
    means: list[float | None] = []
    for mark in marks:
        inside = (steps > mark - window) & (steps <= mark)
        past_end = not len(steps) or mark > steps[-1]
        means.append(None if past_end or not inside.any() else float(curve[column][inside].mean()))
    return means


def _cell(values: list[float | None]) -> str:
    return "-" if any(v is None for v in values) else " / ".join(f"{v:.2f}" for v in values)


def table(runs: list[Path], columns: list[str], marks: list[int], window: int) -> str:
    """The Markdown table: one row per run, one column per mark."""
    head = "| run | " + " | ".join(f"{m / 1e6:g}M" for m in marks) + " |"
    lines = [head, "|---|" + "---:|" * len(marks)]
    for run in runs:
        curve = read_curve(run / "training_curve.csv")
        per_column = [window_means(curve, c, marks, window) for c in columns]
        cells = [_cell([values[i] for values in per_column]) for i in range(len(marks))]
        lines.append(f"| {run} | " + " | ".join(cells) + " |")
    return "\n".join(lines)


def main(argv: list[str] | None = None) -> None:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("runs", nargs="+", type=Path, help="run folders with a training_curve.csv")
    p.add_argument("--marks", default="1e6:4e6:1e6", help="start:stop:step or a,b,c (steps)")
    p.add_argument("--window", type=float, default=250_000, help="steps averaged before a mark")
    p.add_argument("--column", nargs="+", default=["goal_rate"], help="curve columns, '/'-joined")
    args = p.parse_args(argv)
    missing = [str(r) for r in args.runs if not (r / "training_curve.csv").exists()]
    if missing:
        p.error(f"no training_curve.csv in: {', '.join(missing)}")
    print(table(args.runs, args.column, parse_marks(args.marks), int(args.window)))


if __name__ == "__main__":
    main()
