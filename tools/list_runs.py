"""Every trained run under a folder, one CSV row each, from the runs' own files:
approach, training scenario, seed, steps trained, final training goal / collision / timeout
rate (last 100 episodes), training wall time (summed over resumes), the training
distribution and the folder.

    python tools/list_runs.py runs/grid --out docs/grid_runs.csv
"""

from __future__ import annotations

import argparse
import csv
import io
import json
import os
from pathlib import Path

from sinrl.train.callbacks import read_curve, wall_time

FIELDS = ("algo", "trained_on", "seed", "steps", "goal_rate", "collision_rate", "timeout_rate",
          "wall_time_min", "variation_share", "variation_alone", "folder")


def rows(root: Path) -> list[dict]:
    found = []
    for folder, dirs, files in os.walk(root):
        dirs.sort()
        if "policy.json" not in files:
            continue
        folder = Path(folder)
        spec = json.loads((folder / "policy.json").read_text())
        config = json.loads((folder / "config.json").read_text()) \
            if (folder / "config.json").exists() else {}
        curve = folder / "training_curve.csv"
        variation = config.get("sim", {}).get("variation", {})
        columns = read_curve(curve) if curve.exists() else {}
        last = {k: v[-1] for k, v in columns.items()} if len(columns.get("timesteps", ())) else {}
        found.append({
            "algo": spec["algo"], "trained_on": spec.get("trained_on"),
            "seed": spec.get("seed"), "steps": spec.get("timesteps"),
            "goal_rate": round(100 * float(last["goal_rate"]), 1) if last else "",
            "collision_rate": round(100 * float(last["collision_rate"]), 1) if last else "",
            "timeout_rate": round(100 * float(last["timeout_rate"]), 1) if last else "",
            "wall_time_min": round(wall_time(curve) / 60, 1) if last else "",
            "variation_share": variation.get("share", 0),
            "variation_alone": variation.get("alone", 0),
            "folder": str(folder.relative_to(root))})
    return found


def main(argv: list[str] | None = None) -> None:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("root")
    p.add_argument("--out")
    args = p.parse_args(argv)
    buffer = io.StringIO()
    writer = csv.DictWriter(buffer, fieldnames=FIELDS)
    writer.writeheader()
    writer.writerows(rows(Path(args.root)))
    if args.out:
        Path(args.out).write_text(buffer.getvalue())
    else:
        print(buffer.getvalue(), end="")


if __name__ == "__main__":
    main()
