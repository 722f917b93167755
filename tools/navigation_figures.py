"""Draw the navigation study's trajectory figures: a policy beside the paper-reward
Spiking-PPO-SD and the ORCA robot on the same episode of each suite (``random``, the walled
``doorway``, the recorded ``zara1`` crowd replayed), one figure per suite
(docs/training.md, "Residual on the ORCA robot").

    python tools/navigation_figures.py MODEL [--label NAME] [--out-dir docs/navigation]
"""

from __future__ import annotations

import argparse
from pathlib import Path

from sinrl.pipelines.scenes import comparison_figure
from sinrl.sim import SimConfig

ROOT = Path(__file__).resolve().parents[1]
PAPER_SD = ROOT / "docs" / "results" / "spiking-ppo-sd"
#: suite -> the scene of its figure
SUITES = {"random": SimConfig(scenario="random"),
          "walls": SimConfig(scenario="doorway"),
          "real": SimConfig(scenario="zara1", human_model="replay")}


def main(argv: list[str] | None = None) -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("model")
    parser.add_argument("--label", default="new Spiking-PPO-SD")
    parser.add_argument("--out-dir", type=Path, default=ROOT / "docs" / "navigation")
    parser.add_argument("--seed", type=int, default=0)
    args = parser.parse_args(argv)
    models = {args.label: args.model, "Spiking-PPO-SD, paper reward": PAPER_SD,
              "ORCA robot": "orca"}
    args.out_dir.mkdir(parents=True, exist_ok=True)
    for suite, sim in SUITES.items():
        path = comparison_figure(args.out_dir / f"{suite}.png", models, sim, args.seed)
        print(f"wrote {path}")


if __name__ == "__main__":
    main()
