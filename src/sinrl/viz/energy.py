"""Energy bar chart (paper Fig. "Estimated energy consumption"): devices × scenarios."""

from __future__ import annotations

from collections.abc import Mapping
from pathlib import Path

import numpy as np

from sinrl.viz.figures import pyplot, save_figure


def plot_energy(reports: Mapping[str, dict], path: str | Path, title: str = "") -> Path:
    """``reports[scenario]`` = ``energy.json`` content; log-scale bars with std error bars."""
    plt = pyplot()

    scenarios = list(reports)
    devices = list(next(iter(reports.values()))["devices"])
    width = 0.8 / max(len(scenarios), 1)
    fig, ax = plt.subplots(figsize=(7, 3.4), layout="constrained")
    x = np.arange(len(devices))
    for k, scenario in enumerate(scenarios):
        dev = reports[scenario]["devices"]
        mean = [dev[d]["energy_uj_mean"] for d in devices]
        std = [dev[d]["energy_uj_std"] for d in devices]
        ax.bar(x + (k - (len(scenarios) - 1) / 2) * width, mean, width, yerr=std, capsize=2,
               label=scenario.replace("_", " "))
    ax.set_xticks(x, [d.replace("_", " ") for d in devices])
    ax.set_yscale("log")
    ax.set_ylabel("energy per inference (µJ)")
    ax.set_title(title)
    ax.grid(axis="y", alpha=0.3, which="both")
    ax.legend(fontsize=8)
    return save_figure(fig, path)
