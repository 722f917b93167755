"""Training: algorithm registry, run folders, checkpoints, resume, model files."""

from sinrl.train.algorithms import ALGORITHMS, PPOConfig, get_algorithm
from sinrl.train.io import load_policy, save_policy
from sinrl.train.runner import parse_seeds, resolve_config, train_run

__all__ = ["ALGORITHMS", "PPOConfig", "get_algorithm", "load_policy",
           "parse_seeds", "resolve_config", "save_policy", "train_run"]
