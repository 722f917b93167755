"""Figures: trajectories, training curves, energy bars, tables."""

from sinrl.viz.trajectory import plot_episode

__all__ = ["plot_episode"]
