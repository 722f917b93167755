"""``sinrl report``: evaluate every trained run on every scenario and aggregate over seeds.

Runs are found by their ``policy.json`` under a folder; each is evaluated on all three
scenarios (cached in ``<run>/eval_cache/`` by model hash and evaluation settings), the
metrics are aggregated per (approach, training scenario, evaluation scenario) as mean ± std
across seeds (DR: pooled over all episodes of all seeds, as the paper's μ ± σ), and the table,
the training-reward figure, the energy figure and a Markdown report are written.
"""

from __future__ import annotations

import hashlib
import json
import math
from collections import defaultdict
from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np
from tqdm.auto import tqdm

from sinrl.envs import ObservationConfig
from sinrl.eval.evaluate import evaluate
from sinrl.sim import SCENARIOS


@dataclass(frozen=True)
class Run:
    path: Path
    algo: str
    train_scenario: str
    seed: int
    sha256: str


def find_runs(root: str | Path) -> list[Run]:
    """Every trained run (a folder with ``policy.json``) below ``root``."""
    runs = []
    for spec_path in sorted(Path(root).rglob("policy.json")):
        spec = json.loads(spec_path.read_text())
        if "algo" in spec and "trained_on" in spec:
            runs.append(Run(spec_path.parent, spec["algo"], spec["trained_on"],
                            int(spec.get("seed", 0)), spec.get("sha256", "")))
    return runs


def cached_evaluation(run: Run, scenario: str, episodes: int, seed: int) -> dict[str, Any]:
    """The metrics of ``run`` on ``scenario``, from the cache when the model and settings
    are unchanged."""
    from sinrl.train import load_policy

    key = hashlib.sha256(json.dumps([run.sha256, scenario, episodes, seed]).encode())
    path = run.path / "eval_cache" / f"{scenario}_{key.hexdigest()[:16]}.json"
    if path.exists():
        return json.loads(path.read_text())
    policy = load_policy(run.path)
    metrics, _ = evaluate(policy, scenario, episodes, seed,
                          obs_config=ObservationConfig(**policy.spec["obs_config"]))
    path.parent.mkdir(exist_ok=True)
    path.write_text(json.dumps(metrics, indent=1))
    return metrics


def aggregate(results: list[dict[str, Any]]) -> list[dict[str, Any]]:
    """Rows of mean ± std across seeds; each result has algo, train/eval scenario, metrics."""
    groups: dict[tuple[str, str, str], list[dict[str, Any]]] = defaultdict(list)
    for r in results:
        groups[(r["train_scenario"], r["algo"], r["eval_scenario"])].append(r["metrics"])
    rows = []
    for (train, algo, ev), ms in sorted(groups.items()):
        row: dict[str, Any] = {"train_scenario": train, "algo": algo, "eval_scenario": ev,
                               "seeds": len(ms), "episodes": sum(m["episodes"] for m in ms)}
        for key, name in (("goal", "goal_rate"), ("collision", "collision_rate"),
                          ("timeout", "timeout_rate"), ("pv", "pv")):
            values = np.array([m[name] for m in ms], dtype=float)
            row[f"{key}_mean"], row[f"{key}_std"] = float(values.mean()), float(values.std())
        n = np.array([m["episodes"] for m in ms], dtype=float)
        mu = np.array([m["dr_mean"] for m in ms])
        sd = np.array([m["dr_std"] for m in ms])
        pooled = float((n * mu).sum() / n.sum())
        var = float((n * (sd**2 + (mu - pooled) ** 2)).sum() / n.sum())
        row["dr_mean"], row["dr_std"] = pooled, math.sqrt(var)
        rows.append(row)
    return rows


#: the training-scenario label of the model-based rows
UNTRAINED = "none (model-based)"


def report(root: str | Path, out: str | Path, episodes: int = 200, seed: int = 0,
           energy_episodes: int = 50, progress: bool = True,
           baselines: Sequence[str] = ("orca", "sfm")) -> Path:
    """Evaluate, aggregate and write every artefact under ``out``; returns ``report.md``.

    ``baselines``: model-based robot policies evaluated beside the runs (no training).
    """
    from sinrl.eval.energy import ObservationRecorder, energy_of_policy
    from sinrl.train import load_policy
    from sinrl.viz import plot_training_curves
    from sinrl.viz.energy import plot_energy
    from sinrl.viz.tables import latex, markdown, write_csv

    runs = find_runs(root)
    if not runs:
        raise FileNotFoundError(f"no trained runs (policy.json) under {str(root)!r}")
    out = Path(out)
    out.mkdir(parents=True, exist_ok=True)
    results = []
    jobs = [(run, sc) for run in runs for sc in SCENARIOS]
    for run, scenario in tqdm(jobs, desc="evaluating", disable=not progress):
        results.append({"algo": run.algo, "train_scenario": run.train_scenario,
                        "eval_scenario": scenario, "seed": run.seed,
                        "metrics": cached_evaluation(run, scenario, episodes, seed)})
    for name in tqdm(baselines, desc="model-based baselines", disable=not progress):
        policy = load_policy(name)
        for scenario in SCENARIOS:
            metrics, _ = evaluate(policy, scenario, episodes, seed)
            results.append({"algo": name, "train_scenario": UNTRAINED, "eval_scenario": scenario,
                            "seed": seed, "metrics": metrics})
    rows = aggregate(results)
    write_csv(rows, out / "results.csv")
    (out / "results.md").write_text(markdown(rows) + "\n")
    (out / "results.tex").write_text(latex(rows) + "\n")
    curves: dict[str, dict[str, list[Path]]] = defaultdict(lambda: defaultdict(list))
    for run in runs:
        if (run.path / "training_curve.csv").exists():
            curves[run.train_scenario][run.algo].append(run.path / "training_curve.csv")
    plot_training_curves(curves, out / "training_rewards.png")
    energy: dict[str, dict[str, Any]] = {}
    for algo in sorted({r.algo for r in runs}):
        first = min((r for r in runs if r.algo == algo), key=lambda r: r.seed)
        policy = load_policy(first.path)
        if not hasattr(policy, "predict"):  # SARL: no spiking path, no energy model
            continue
        per_scenario = {}
        for scenario in SCENARIOS:
            rec = ObservationRecorder(policy)
            evaluate(rec, scenario, energy_episodes, seed,
                     obs_config=ObservationConfig(**policy.spec["obs_config"]))
            per_scenario[scenario] = energy_of_policy(policy, rec.observations())
        energy[algo] = per_scenario
        plot_energy(per_scenario, out / f"energy_{algo}.png",
                    title=f"{algo} (trained on {first.train_scenario}, seed {first.seed})")
    (out / "energy.json").write_text(json.dumps(energy, indent=1))
    lines = ["# SINRL report", "", f"Runs under `{root}`: {len(runs)}; {episodes} evaluation "
             f"episodes per run and scenario (seed {seed}).", "", "## Cross-validation", "",
             markdown(rows), "", "CSV: `results.csv`, LaTeX: `results.tex`.", "",
             "## Training rewards", "", "![training rewards](training_rewards.png)", "",
             "## Energy per inference", ""]
    for algo in energy:
        lines += [f"![energy {algo}](energy_{algo}.png)", ""]
    path = out / "report.md"
    path.write_text("\n".join(lines))
    return path
