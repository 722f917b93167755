"""Figures: trajectories, training curves, energy bars, tables."""

from sinrl.viz.curves import plot_training_curves, read_curve
from sinrl.viz.trajectory import plot_episode

__all__ = ["plot_episode", "plot_training_curves", "read_curve"]
