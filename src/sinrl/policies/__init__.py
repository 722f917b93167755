"""Robot policies: learned (SB3) and model-based, all with ``predict(obs, deterministic)``."""

from sinrl.policies.scripted import GoalSeekingPolicy

__all__ = ["GoalSeekingPolicy"]
