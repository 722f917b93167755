"""Time to a trained policy: env-steps and wall-clock until the training goal rate first
reaches 90 % and 95 %, per approach and seed, on ``circle_crossing`` under ``mixed`` humans.

Each run is a plain ``sinrl train`` (the approach's defaults: its imitation, its training
distribution, its PPO hyperparameters; ``--preset`` names other settings, and each row says
the preset its run's ``config.json`` records) in
``--runs DIR/<approach>/circle_crossing/seed_<k>`` (the layout of ``tools/readme_runs.sh``,
whose grid it can read), ``--jobs``
single-threaded runs at a time; a run already there is resumed or, when finished, only read
again, so the benchmark continues where it stopped. The rate is the training curve's
``goal_rate``: the last 100 (stochastic) training episodes, of the training distribution.
Wall-clock is the PPO phase's time up to that row, after the imitation, summed over resumes
(``spent_s`` of :func:`sinrl.train.callbacks.read_curve`); rows a resume re-did are left out
of the steps. Runs trained two at a time share the two cores, as the grid's do.

    python benchmarks/bench_learn.py [--steps N] [--seeds K-L] [--algos A B] [--runs DIR]
                                     [--jobs 2] [--preset NAME] [--json] [--out FILE]
"""

from __future__ import annotations

import json
import os
import subprocess
import sys
from concurrent.futures import ThreadPoolExecutor
from pathlib import Path

from common import emit, parser

from sinrl.train import parse_seeds
from sinrl.train.callbacks import read_curve

ALGOS = ("spiking-ppo-sd", "spiking-ppo-cuba", "si-ppo")
LEVELS = (90.0, 95.0)


def train(algo: str, seed: int, steps: int, folder: Path, preset: str | None = None) -> None:
    if (folder / "policy.json").exists():
        return
    resume = ["--resume"] if (folder / "config.json").is_file() else []  # any started run
    named = ["--preset", preset] if preset else []
    env = {**os.environ, "NUMBA_NUM_THREADS": "1", "OMP_NUM_THREADS": "1"}
    subprocess.run([sys.executable, "-m", "sinrl.cli", "train", "--algo", algo, "--scenario",
                    "circle_crossing", "--seed", str(seed), "--steps", str(steps), "--out",
                    str(folder), "--threads", "1", "--no-progress", *named, *resume],
                   check=True, env=env, stdout=subprocess.DEVNULL)


def preset_of(folder: Path) -> str:
    """The preset a run trained with (its ``config.json``; a run from before presets
    trained the paper's settings)."""
    return json.loads((folder / "config.json").read_text()).get("preset", "paper")


def first_reach(columns: dict) -> dict[str, dict[str, float] | None]:
    """``{level: {"env_steps", "wall_s"}}`` of the first row of a curve's columns
    (:func:`~sinrl.train.callbacks.read_curve`) at or above each level."""
    found: dict[str, dict[str, float] | None] = {}
    for level in LEVELS:
        hits = (100 * columns["goal_rate"] >= level).nonzero()[0]
        found[f"{level:.0f}"] = None if not len(hits) else {
            "env_steps": int(columns["timesteps"][hits[0]]),
            "wall_s": float(columns["spent_s"][hits[0]])}
    return found


def seeds_of(algo: str, seeds: str | None) -> list[int]:
    """``--seeds`` for every approach, else the grid's: five for Spiking-PPO-SD, three for the
    others (``tools/readme_runs.sh``)."""
    return parse_seeds(seeds or ("0-4" if algo == "spiking-ppo-sd" else "0-2"))


def markdown(result: dict) -> str:
    rows = ["| approach | preset | seed | steps trained | final goal % | to 90 %: steps / wall | "
            "to 95 %: steps / wall |", "|---|---|---:|---:|---:|---|---|"]
    for r in result["runs"]:
        cells = []
        for level in ("90", "95"):
            hit = r["reach"][level]
            cells.append("not reached" if hit is None else
                         f"{hit['env_steps'] / 1e6:.2f}M / {hit['wall_s'] / 60:.0f} min")
        rows.append(f"| {r['algo']} | {r.get('preset', 'paper')} | {r['seed']} | "
                    f"{r['steps'] / 1e6:.1f}M | "
                    f"{r['final_goal']:.0f} | {cells[0]} | {cells[1]} |")
    return "\n".join(rows)


def main() -> None:
    p = parser(__doc__)
    p.add_argument("--steps", type=int, default=4_000_000)
    p.add_argument("--seeds", default=None, help="default: SD 0-4, the others 0-2")
    p.add_argument("--algos", nargs="+", default=list(ALGOS))
    p.add_argument("--runs", default="runs/grid")
    p.add_argument("--jobs", type=int, default=2)
    p.add_argument("--preset", help="the runs' training settings (default: each approach's)")
    args = p.parse_args()
    jobs = [(a, s, Path(args.runs) / a / "circle_crossing" / f"seed_{s}") for a in args.algos
            for s in seeds_of(a, args.seeds)]
    with ThreadPoolExecutor(args.jobs) as pool:
        list(pool.map(lambda job: train(job[0], job[1], args.steps, job[2], args.preset),
                      jobs))
    runs = []
    for algo, seed, folder in jobs:
        columns = read_curve(folder / "training_curve.csv")
        runs.append({"algo": algo, "preset": preset_of(folder), "seed": seed,
                     "steps": int(columns["timesteps"][-1]),
                     "final_goal": 100 * float(columns["goal_rate"][-1]),
                     "reach": first_reach(columns)})
    result = {"scenario": "circle_crossing", "awareness": "mixed", "levels": list(LEVELS),
              "runs": runs}
    print(markdown(result))
    emit(result, args)


if __name__ == "__main__":
    main()
