"""Regenerate the README's generated sections from files the code wrote.

Each section lives between ``<!-- NAME:start -->`` and ``<!-- NAME:end -->``; its content is
made here from a result file, never typed in:

* ``bench_sim``: the table of ``benchmarks/results/bench_sim.json`` (``make bench``).
* ``bench_snn``: the table of ``benchmarks/results/bench_snn.json`` (``make bench``).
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


def bench_snn() -> str | None:
    path = ROOT / "benchmarks/results/bench_snn.json"
    if not path.exists():
        return None
    r = json.loads(path.read_text())
    rows = ["| network | inference b=1 (ms) | inference b=16 (ms) | fwd+bwd b=256 (ms) |",
            "|---|---:|---:|---:|"]
    labels = {"sd": "SFE+SAN, sigma-delta", "cuba": "SFE+SAN, CUBA",
              "mlp": "ReLU MLP per bin (same widths)"}
    for key, label in labels.items():
        v = r[key]
        rows.append(f"| {label} | {v['infer_b1_ms']:.2f} | {v['infer_b16_ms']:.2f} | "
                    f"{v['fwd_bwd_b256_ms']:.2f} |")
    return "\n".join(rows) + (f"\n\nSD forward+backward / MLP = {r['sd_fwd_bwd_over_mlp']}x "
                              f"(CUBA {r['cuba_fwd_bwd_over_mlp']}x), torch threads = "
                              f"{r['threads']}.")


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
    for name, make in {"bench_sim": bench_sim, "bench_snn": bench_snn, "demo": demo}.items():
        body = make()
        if body is not None:
            text = replace(text, name, body)
    readme.write_text(text)


if __name__ == "__main__":
    main()
