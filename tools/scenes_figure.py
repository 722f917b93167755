"""Draw ``docs/scenes.png``: the ORCA robot in the walled scenes and in a recorded crowd.

    python tools/scenes_figure.py [--out docs/scenes.png] [--seed 0]
"""

from __future__ import annotations

import argparse
from pathlib import Path

from sinrl.pipelines.scenes import scenes_figure


def main(argv: list[str] | None = None) -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("--out", type=Path,
                        default=Path(__file__).resolve().parents[1] / "docs" / "scenes.png")
    parser.add_argument("--seed", type=int, default=0)
    args = parser.parse_args(argv)
    print(f"wrote {scenes_figure(args.out, args.seed)}")


if __name__ == "__main__":
    main()
