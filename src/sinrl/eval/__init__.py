"""Running episodes with any policy, metrics and aggregation."""

from sinrl.eval.rollout import Episodes, collect_episodes

__all__ = ["Episodes", "collect_episodes"]
