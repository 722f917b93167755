"""Regenerate the README's generated sections from files the code wrote.

Each section lives between ``<!-- NAME:start -->`` and ``<!-- NAME:end -->``; its content is
made here from a result file, never typed in:

* ``bench_sim``: the table of ``benchmarks/results/bench_sim.json`` (``make bench``).
* ``demo``: the trajectory figure of ``runs/demo`` (``make demo``), copied to ``docs/``.

    python tools/update_readme.py
"""

from __future__ import annotations

import json
import re
import shutil
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]


def bench_sim() -> str | None:
    path = ROOT / "benchmarks/results/bench_sim.json"
    if not path.exists():
        return None
    r = json.loads(path.read_text())
    loop = r["pyrvo_loop_env_steps_per_s"]
    rows = ["| n_envs | SINRL VecEnv env-steps/s | pyrvo loop env-steps/s | ratio |",
            "|---:|---:|---:|---:|"]
    for n, v in r["sinrl_env_steps_per_s"].items():
        rows.append(f"| {n} | {v:,.0f} | {loop:,.0f} | {v / loop:.1f}x |")
    machine = r.get("machine", "")
    return "\n".join(rows) + (f"\n\nMeasured on {machine}." if machine else "")


def demo() -> str | None:
    src = ROOT / "runs/demo/trajectory.png"
    if not src.exists():
        return None
    shutil.copy(src, ROOT / "docs/demo_trajectory.png")
    return "![demo trajectory](docs/demo_trajectory.png)"


def replace(text: str, name: str, body: str) -> str:
    pattern = re.compile(rf"(<!-- {name}:start -->).*?(<!-- {name}:end -->)", re.S)
    return pattern.sub(lambda m: f"{m.group(1)}\n{body}\n{m.group(2)}", text)


def main() -> None:
    readme = ROOT / "README.md"
    text = readme.read_text()
    for name, make in {"bench_sim": bench_sim, "demo": demo}.items():
        body = make()
        if body is not None:
            text = replace(text, name, body)
    readme.write_text(text)


if __name__ == "__main__":
    main()
