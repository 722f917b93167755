"""Where a Spiking-PPO-SD training step's time goes: cProfile over a short training.

    python tools/research/profile_training.py [--steps 40960] [--algo spiking-ppo-sd]

Trains ``--steps`` PPO steps (no imitation, one thread) under cProfile and prints the
cumulative seconds of the phases: the whole ``learn``, the rollouts (``collect_rollouts``:
env steps, the policy's inference, SB3's buffer) and the updates (``train``: forward and
backward of the spiking path, the optimizer), each also as a share of ``learn``.
"""

from __future__ import annotations

import argparse
import cProfile
import pstats
import tempfile
from pathlib import Path

from sinrl.train import resolve_config, train_run

PHASES = {"learn": ("on_policy_algorithm.py", "learn"),
          "rollouts": ("on_policy_algorithm.py", "collect_rollouts"),
          "updates": ("ppo.py", "train"),
          "update backward (spiking path)": ("sd_path.py", "backward"),
          "update forward (spiking path)": ("sd_path.py", "forward"),
          "lean SD inference (rollouts and the update forward)": ("inference.py", "__call__"),
          "env steps": ("vec_env.py", "step_wait")}


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("--steps", type=int, default=40_960)
    parser.add_argument("--algo", default="spiking-ppo-sd")
    args = parser.parse_args()
    config = resolve_config(args.algo, "circle_crossing", 0, args.steps, None, "orca",
                            {"imitation": {"episodes": 0}}, threads=1)
    profile = cProfile.Profile()
    with tempfile.TemporaryDirectory() as tmp:
        profile.enable()
        train_run(config, Path(tmp) / "run", progress=False)
        profile.disable()
    stats = pstats.Stats(profile).stats  # (file, line, name) -> (cc, nc, tt, ct, callers)
    totals = {phase: sum(v[3] for (f, _, name), v in stats.items()
                         if f.endswith(suffix) and name == func)
              for phase, (suffix, func) in PHASES.items()}
    learn = totals["learn"] or 1.0
    for phase, seconds in totals.items():
        print(f"{phase}: {seconds:.1f} s ({100 * seconds / learn:.0f} % of learn)")


if __name__ == "__main__":
    main()
