"""The ``sinrl`` command line: argument parsing only; the work is done by the rooms below."""

from __future__ import annotations

import argparse
import json
import sys
from pathlib import Path

from sinrl.sim import HUMAN_MODELS, SCENARIOS


def _demo(args: argparse.Namespace) -> int:
    from sinrl.envs import make_vec_env
    from sinrl.eval import collect_episodes
    from sinrl.policies import GoalSeekingPolicy
    from sinrl.viz import plot_episode

    out = Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    env = make_vec_env(args.scenario, 1, seed=args.seed, human_model=args.human_model)
    episodes = collect_episodes(env, GoalSeekingPolicy(), 1)
    figure = plot_episode(episodes, 0, out / "trajectory.png",
                          title=f"goal-seeking robot among {args.human_model.upper()} humans "
                                f"({args.scenario}, seed {args.seed})")
    episodes.save(out / "episodes.npz")
    config = {"command": "demo", "scenario": args.scenario, "seed": args.seed,
              "human_model": args.human_model, "sim": env.core.sim_config.to_dict()}
    (out / "config.json").write_text(json.dumps(config, indent=1))
    (out / "metrics.json").write_text(json.dumps(episodes.metrics[0], indent=1))
    print(f"{episodes.outcome[0]} after {episodes.length[0]} steps; wrote {figure}")
    return 0


def build_parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(prog="sinrl", description=__doc__)
    sub = parser.add_subparsers(dest="command", required=True)
    demo = sub.add_parser("demo", help="run a scripted episode and draw its trajectory")
    demo.add_argument("--out", default="runs/demo")
    demo.add_argument("--scenario", default="circle_crossing", choices=SCENARIOS)
    demo.add_argument("--human-model", default="orca", choices=HUMAN_MODELS)
    demo.add_argument("--seed", type=int, default=0)
    demo.set_defaults(func=_demo)
    return parser


def main(argv: list[str] | None = None) -> int:
    args = build_parser().parse_args(argv)
    return args.func(args)


if __name__ == "__main__":
    sys.exit(main())
