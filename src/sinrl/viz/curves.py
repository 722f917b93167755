"""Training curves (reward and goal rate, mean ± std band over seeds, one column per
training scenario) and the goal rate against crowd size (the density sweep)."""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from pathlib import Path

import numpy as np

from sinrl.eval.paper import run_label
from sinrl.train.callbacks import read_curve
from sinrl.viz.figures import pyplot, save_figure


def band(curves: Sequence[dict[str, np.ndarray]], key: str = "ep_reward_mean",
         points: int = 200) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Common step grid, mean and std over seeds of ``key`` (linear interpolation)."""
    end = min(c["timesteps"][-1] for c in curves)
    grid = np.linspace(0, end, points)
    values = np.stack([np.interp(grid, c["timesteps"], c[key]) for c in curves])
    return grid, values.mean(0), values.std(0)


#: the rows of the training figure: (curve column, axis label, scale to the plotted unit)
TRAINING_PANELS = (("ep_reward_mean", "mean episode reward", 1.0),
                   ("goal_rate", "training goal rate (%)", 100.0))


def plot_training_curves(runs: Mapping[str, Mapping[str, Sequence[str | Path]]],
                         path: str | Path,
                         panels: Sequence[tuple[str, str, float]] = TRAINING_PANELS) -> Path:
    """The paper's training figure: ``runs[scenario][algo]`` = curve CSVs of the seeds; one
    column per training scenario, one row per ``panels`` entry (default: the mean episode
    reward, then the goal rate of the last 100 training episodes), each approach's mean
    over seeds with a ±1 std band."""
    plt = pyplot()

    scenarios = list(runs)
    algos = sorted({algo for scenario in scenarios for algo in runs[scenario]})
    colour = {algo: f"C{i % 10}" for i, algo in enumerate(algos)}  # one per approach, all panels
    fig, axes = plt.subplots(len(panels), len(scenarios),
                             figsize=(4.2 * len(scenarios), 3.0 * len(panels)),
                             squeeze=False, layout="constrained", sharex="col")
    for col, scenario in enumerate(scenarios):
        curves = {algo: [c for c in (read_curve(f) for f in files)
                         if len(c.get("timesteps", [])) > 1]
                  for algo, files in runs[scenario].items()}
        for row, (key, ylabel, scale) in enumerate(panels):
            ax = axes[row][col]
            for algo, found in curves.items():
                if not found:
                    continue
                x, mean, std = band(found, key)
                seeds = f"{len(found)} seed" + ("s" if len(found) > 1 else "")
                ax.plot(x, scale * mean, label=f"{algo} ({seeds})", color=colour[algo])
                ax.fill_between(x, scale * (mean - std), scale * (mean + std), alpha=0.25,
                                color=colour[algo])
            if row == 0:
                ax.set_title(f"trained on {scenario.replace('_', ' ')}")
            if row == len(panels) - 1:
                ax.set_xlabel("environment steps")
            ax.set_ylabel(ylabel)
            ax.grid(alpha=0.3)
            if row == 0 and ax.get_legend_handles_labels()[0]:
                ax.legend(fontsize=7)
    return save_figure(fig, path)


def plot_density(rows: Sequence[Mapping], path: str | Path) -> Path:
    """Goal rate (mean ± std over seeds) against ``n_agents``, one line per approach;
    ``rows`` are aggregated density-sweep rows (``algo``, ``train_scenario``, ``n_agents``,
    ``goal_mean``, ``goal_std``)."""
    plt = pyplot()

    lines: dict[tuple[str, str], list[Mapping]] = {}
    for r in rows:
        lines.setdefault((r["train_scenario"], r["algo"]), []).append(r)
    fig, ax = plt.subplots(figsize=(5.2, 3.6), layout="constrained")
    for (train, algo), points in sorted(lines.items(), key=lambda kv: (
            kv[0][0].startswith("none"), kv[0])):
        points = sorted(points, key=lambda r: r["n_agents"])
        x = [r["n_agents"] for r in points]
        label = run_label(algo, train)
        style = "--" if train.startswith("none") else "-"
        ax.errorbar(x, [r["goal_mean"] for r in points], yerr=[r["goal_std"] for r in points],
                    ls=style, marker="o", ms=4, capsize=3, label=label)
    ax.set_xlabel("agents (robot + humans)")
    ax.set_ylabel("goal rate (%)")
    ax.set_ylim(0, 102)
    ax.grid(alpha=0.3)
    ax.legend(fontsize=7)
    return save_figure(fig, path)


def plot_efficiency(rows: Sequence[Mapping], path: str | Path) -> Path:
    """Success against path efficiency: one row of two panels per evaluation scenario, every
    policy a point (goal % against the distance ratio, and against the time to goal), error
    bars over seeds. ``rows`` are aggregated cross-validation rows (``algo``,
    ``train_scenario``, ``eval_scenario``, ``goal_mean``, ``goal_std``, ``dr_mean``,
    ``time_to_goal_s``)."""
    plt = pyplot()
    scenarios = list(dict.fromkeys(r["eval_scenario"] for r in rows))
    fig, axes = plt.subplots(len(scenarios), 2, figsize=(8.4, 2.9 * len(scenarios)),
                             layout="constrained", squeeze=False)
    markers = "osD^v<>ph*"
    policies = sorted({(r["train_scenario"], r["algo"]) for r in rows},
                      key=lambda k: (k[0].startswith("none"), k))
    for i, scenario in enumerate(scenarios):
        for k, (train, algo) in enumerate(policies):
            found = [r for r in rows if (r["train_scenario"], r["algo"], r["eval_scenario"])
                     == (train, algo, scenario)]
            if not found:
                continue
            r = found[0]
            label = run_label(algo, train)
            style = {"marker": markers[k % len(markers)], "ms": 6, "capsize": 3,
                     "ls": "none", "mfc": "none" if train.startswith("none") else None}
            axes[i, 0].errorbar(r["dr_mean"], r["goal_mean"], yerr=r["goal_std"],
                                label=label, **style)
            axes[i, 1].errorbar(r.get("time_to_goal_s", float("nan")), r["goal_mean"],
                                yerr=r["goal_std"], label=label, **style)
        axes[i, 0].set_xlabel("distance ratio (path / straight line)")
        axes[i, 1].set_xlabel("time to goal (s, successful episodes)")
        for ax in axes[i]:
            ax.set_ylabel(f"goal rate (%), {scenario.replace('_', ' ')}")
            ax.grid(alpha=0.3)
    axes[0, 1].legend(fontsize=7, loc="lower right")
    return save_figure(fig, path)
