"""Alone training speed of this tree against earlier commits, each with its own defaults.

Spiking-PPO-SD on ``circle_crossing`` (the paper's 16 envs and hyperparameters, no
imitation) trains ``--steps`` steps in a fresh subprocess per tree and round, alone on the
machine; the trees take turns (this machine's speed drifts by 15-30 % within minutes), and
the table gives each tree's median env-steps/s and the median of its per-round ratio to the
first ``--against`` commit. Each commit is checked out into a temporary git worktree and
imported from its ``src/`` with this environment's packages; every process starts with the
defaults of its own code (threads, OpenMP waits, allocator), as ``sinrl train`` would.

    python benchmarks/bench_versions.py --against 7cacb70 [--steps N] [--rounds R] [--json]

``7cacb70`` is the last commit before the thread budget (two spinning threads per run on
two cores): the "today's alone speed" of ``docs/threads.md``.
"""

from __future__ import annotations

import argparse
import json
import os
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

from common import emit, parser

ROOT = Path(__file__).resolve().parents[1]


def single(tree: Path, steps: int) -> None:
    """One contender: the sinrl of ``tree``, warmed up, then ``steps`` timed steps."""
    sys.path.insert(0, str(tree / "src"))
    import torch

    import sinrl  # noqa: F401  (its import-time settings, as a user's process gets them)

    try:
        from sinrl.train import resolve_config
    except ImportError:  # older trees kept it in the runner
        from sinrl.train.runner import resolve_config
    from sinrl.train.runner import build_model, learn

    try:
        from sinrl.train.threads import set_threads, thread_budget
        set_threads(thread_budget())  # what the CLI does first
    except ImportError:
        pass
    config = resolve_config("spiking-ppo-sd", "circle_crossing", 0, 10**9, None, "orca",
                            {"imitation": {"episodes": 0}})
    with tempfile.TemporaryDirectory() as tmp:
        model, _ = build_model(config, Path(tmp) / "run")
        model.learn(model.n_steps * model.n_envs)  # warm-up: compiled kernels, allocations
        start, before = time.perf_counter(), model.num_timesteps
        learn(model, config, Path(tmp) / "run", steps, progress=False)
        rate = (model.num_timesteps - before) / (time.perf_counter() - start)
    import numba
    print(json.dumps({"rate": rate, "torch_threads": torch.get_num_threads(),
                      "numba_threads": numba.get_num_threads(),
                      "sinrl": str(Path(sinrl.__file__).parents[1])}))


def worktree(rev: str, root: Path) -> Path:
    path = root / rev.replace("/", "_")
    subprocess.run(["git", "-C", str(ROOT), "worktree", "add", "--detach", str(path), rev],
                   check=True, capture_output=True)
    return path


def measure(tree: Path, steps: int) -> dict:
    env = {k: v for k, v in os.environ.items() if k != "PYTHONPATH"}
    out = subprocess.run([sys.executable, __file__, "--single", str(tree), "--steps",
                          str(steps)], check=True, capture_output=True, text=True, env=env)
    return json.loads(out.stdout.strip().splitlines()[-1])


def main(argv: list[str] | None = None) -> dict:
    cli = parser(__doc__)
    cli.add_argument("--against", action="append", default=[],
                     help="an earlier commit to compare with (repeatable; needed)")
    cli.add_argument("--steps", type=int, default=65_536,
                     help="timed steps per tree and round (16 rollouts of 256 x 16)")
    cli.add_argument("--rounds", type=int, default=5)
    cli.add_argument("--single", type=Path, help=argparse.SUPPRESS)
    args = cli.parse_args(argv)
    if args.single:
        single(args.single, args.steps)
        return {}
    if not args.against:
        cli.error("--against REV is needed (for example --against 7cacb70)")
    with tempfile.TemporaryDirectory() as tmp:
        trees = {rev: worktree(rev, Path(tmp)) for rev in args.against}
        trees["this tree"] = ROOT
        rounds = []
        try:
            for _ in range(args.rounds):
                rounds.append({name: measure(tree, args.steps) for name, tree in trees.items()})
        finally:
            for rev in args.against:
                subprocess.run(["git", "-C", str(ROOT), "worktree", "remove", "--force",
                                str(trees[rev])], capture_output=True)
    base = args.against[0]
    rates = {name: statistics.median(r[name]["rate"] for r in rounds) for name in trees}
    ratios = {name: statistics.median(r[name]["rate"] / r[base]["rate"] for r in rounds)
              for name in trees}
    result = {"env_steps_per_s": {k: round(v, 1) for k, v in rates.items()},
              "vs": base, "vs_base": {k: round(v, 3) for k, v in ratios.items()},
              "threads": {k: [rounds[-1][k]["torch_threads"], rounds[-1][k]["numba_threads"]]
                          for k in trees},
              "steps": args.steps, "rounds": args.rounds,
              "per_round": [{k: round(v["rate"], 1) for k, v in r.items()} for r in rounds]}
    print(markdown(result))
    return emit(result, args)


def markdown(result: dict) -> str:
    """The table of a result (also ``tools/update_readme.py``'s, for docs/threads.md)."""
    base = result["vs"]
    rows = [f"| tree | torch / numba threads | env-steps/s (median) | vs {base} (median of "
            "rounds) | per round |", "|---|---:|---:|---:|---:|"]
    for name, rate in result["env_steps_per_s"].items():
        torch_threads, numba_threads = result["threads"][name]
        per = [r[name] / r[base] for r in result["per_round"]]
        rows.append(f"| {name} | {torch_threads} / {numba_threads} | {rate:,.0f} | "
                    f"{100 * result['vs_base'][name]:.0f} % | "
                    f"{100 * min(per):.0f}-{100 * max(per):.0f} % |")
    return "\n".join(rows)


if __name__ == "__main__":
    main(sys.argv[1:])
