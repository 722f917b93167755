"""Regenerate the README's generated sections from files the code wrote.

Each section lives between ``<!-- NAME:start -->`` and ``<!-- NAME:end -->``; its content is
made here from a result file, never typed in:

* ``bench_sim``: the table of ``benchmarks/results/bench_sim.json`` (``make bench``).
* ``bench_snn``: the table of ``benchmarks/results/bench_snn.json`` (``make bench``).
* ``bench_train``: ``benchmarks/results/bench_train.json`` (``make bench``).
* ``bench_baselines``: ``benchmarks/results/bench_baselines.json`` (``make bench``).
* ``train_results``: evaluations under ``runs/readme`` (``bash tools/readme_runs.sh``).
* ``report_results``: ``runs/grid_report`` (``sinrl report``) next to the paper's numbers.
* ``demo``: ``runs/demo/results.md`` and its figures (``make demo``), copied to ``docs/``.
* ``calibration``: ``docs/awareness_calibration.json`` (``tools/calibrate_awareness.py``),
  in the README and in ``docs/awareness.md``.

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
        if "lean_infer_b1_ms" in v:
            rows.append(f"| {label}, lean inference (rollouts, evaluation) | "
                        f"{v['lean_infer_b1_ms']:.2f} | {v['lean_infer_b16_ms']:.2f} | — |")
    return "\n".join(rows) + (f"\n\nSD forward+backward / MLP = {r['sd_fwd_bwd_over_mlp']}x "
                              f"(CUBA {r['cuba_fwd_bwd_over_mlp']}x), torch threads = "
                              f"{r['threads']}.")


def _budget(run: Path) -> str:
    """The training a row's policy had: RL env-steps (and SARL's imitation episodes)."""
    spec_path = run / "policy.json"
    if not spec_path.exists():
        return "none (model-based)"
    spec = json.loads(spec_path.read_text())
    text = f"{spec['timesteps']:.0e}".replace("e+0", "e") + " steps"
    il = spec.get("sarl_train", {}).get("il_episodes")
    return f"IL {il:,} ORCA episodes + {text}" if il else text


def train_results() -> str | None:
    root = ROOT / "runs/readme"
    runs = sorted(root.glob("*/circle_crossing/seed_0/eval_circle_crossing/metrics.json"))
    if not runs:
        return None
    from sinrl.viz import plot_training_curves

    rows = ["| approach (trained on circle crossing, seed 0) | training | Goal % | Col. % | "
            "TO % | PV | DR (mean ± std) | training env-steps/s |",
            "|---|---|---:|---:|---:|---:|---:|---:|"]
    curves = {}
    for path in runs:
        algo, run = path.parents[3].name, path.parents[1]
        m = json.loads(path.read_text())
        curve = run / "training_curve.csv"
        keep = ROOT / "docs/results" / algo  # the files behind the row, kept in the repo
        keep.mkdir(parents=True, exist_ok=True)
        speed = "—"
        if curve.exists():
            speed = f"{float(curve.read_text().splitlines()[-1].split(',')[7]):,.0f}"
            curves[algo] = [curve]
        for src in (path, curve, run / "config.json", run / "policy.json",
                    run / "model.safetensors"):
            if src.exists():
                shutil.copy(src, keep / src.name)
        rows.append(f"| {algo} | {_budget(run)} | {m['goal_rate']:.1f} | "
                    f"{m['collision_rate']:.1f} | {m['timeout_rate']:.1f} | {m['pv']} | "
                    f"{m['dr_mean']:.2f} ± {m['dr_std']:.2f} | {speed} |")
    figure = plot_training_curves({"circle_crossing": curves},
                                  ROOT / "docs/training_circle_crossing.png")
    rows.append("")
    rows.append(f"![training curves]({figure.relative_to(ROOT)})")
    return "\n".join(rows)


def bench_train() -> str | None:
    path = ROOT / "benchmarks/results/bench_train.json"
    if not path.exists():
        return None
    result = json.loads(path.read_text())
    r = result["env_steps_per_s"]
    ratios = result.get("vs_sb3_mlp") or {k: v / r["sb3-mlp"] for k, v in r.items()}
    rows = ["| algorithm | training env-steps/s | vs SB3 MlpPolicy |", "|---|---:|---:|"]
    for name, v in r.items():
        rows.append(f"| {name} | {v:,.0f} | {ratios[name]:.2f}x |")
    return "\n".join(rows)


def bench_baselines() -> str | None:
    path = ROOT / "benchmarks/results/bench_baselines.json"
    if not path.exists():
        return None
    r = json.loads(path.read_text())["env_steps_per_s"]
    sizes = list(next(iter(r.values())))
    rows = ["| policy | " + " | ".join(f"{n} envs" for n in sizes) + " |",
            "|---|" + "---:|" * len(sizes)]
    for name, by_n in r.items():
        rows.append(f"| {name} | " + " | ".join(f"{by_n[n]:,.0f}" for n in sizes) + " |")
    return "\n".join(rows) + "\n\nEnv-steps/s in the batched env (`circle_crossing`)."


def report_results() -> str | None:
    """The cross-validation table of ``sinrl report runs/grid --out runs/grid_report`` next
    to the paper's rows for the same training scenario."""
    ours = ROOT / "runs/grid_report/results.md"
    if not ours.exists():
        return None
    for name in ("training_rewards.png", "energy_spiking-ppo-sd.png"):
        if (ROOT / "runs/grid_report" / name).exists():
            shutil.copy(ROOT / "runs/grid_report" / name, ROOT / f"docs/report_{name}")
    shutil.copy(ours, ROOT / "docs/report_results.md")
    paper = json.loads((ROOT / "src/sinrl/eval/paper_results.json").read_text())
    head = ["approach", *(f"{ev.replace('_', ' ')}: Goal / Col. / TO / PV / DR"
                          for ev in ("circle_interaction", "circle_crossing", "random"))]
    rows = ["| " + " | ".join(head) + " |", "|" + "---|" * len(head)]
    for algo, evals in paper["circle_crossing"].items():
        cells = [algo]
        for ev in ("circle_interaction", "circle_crossing", "random"):
            g, c, t, pv, dr, sd = evals[ev]
            cells.append(f"{g:.2f} / {c:.2f} / {t:.2f} / {pv} / {dr:.2f} ± {sd:.2f}")
        rows.append("| " + " | ".join(cells) + " |")
    return "\n".join([
        "Ours (`sinrl report runs/grid --out runs/grid_report`; mean ± std over seeds):", "",
        ours.read_text().strip(), "",
        "![training rewards](docs/report_training_rewards.png)", "",
        "![energy](docs/report_energy_spiking-ppo-sd.png)", "",
        "The paper (Table \"Evaluation results\", trained on circle crossing, 10 seeds):", "",
        *rows])


def demo() -> str | None:
    results = ROOT / "runs/demo/results.md"
    if not results.exists():
        return None
    for name in ("trajectory.png", "energy.png"):
        shutil.copy(ROOT / "runs/demo" / name, ROOT / f"docs/demo_{name}")
    text = results.read_text().replace("](trajectory.png)", "](docs/demo_trajectory.png)")
    text = text.replace("](energy.png)", "](docs/demo_energy.png)")
    lines = text.splitlines()
    return "\n".join(lines[2:] if lines and lines[0].startswith("# ") else lines).strip()


def calibration() -> str | None:
    path = ROOT / "docs/awareness_calibration.json"
    if not path.exists():
        return None
    from calibrate_awareness import markdown

    data = json.loads(path.read_text())
    return (markdown(data["rows"]) + f"\n\nEach cell: Goal / Col. / TO (%) / PV over "
            f"{data['episodes']} episodes (seed {data['seed']}), ORCA humans, default crowds.")


def replace(text: str, name: str, body: str) -> str:
    pattern = re.compile(rf"(<!-- {name}:start -->).*?(<!-- {name}:end -->)", re.S)
    return pattern.sub(lambda m: f"{m.group(1)}\n{body}\n{m.group(2)}", text)


def main() -> None:
    readme = ROOT / "README.md"
    text = readme.read_text()
    table = calibration()
    if table is not None:
        doc = ROOT / "docs/awareness.md"
        doc.write_text(replace(doc.read_text(), "calibration", table))
    makers = {"calibration": calibration, "bench_sim": bench_sim, "bench_snn": bench_snn,
              "bench_train": bench_train, "bench_baselines": bench_baselines,
              "train_results": train_results, "report_results": report_results,
              "demo": demo}
    for name, make in makers.items():
        body = make()
        if body is not None:
            text = replace(text, name, body)
    readme.write_text(text)


if __name__ == "__main__":
    main()
