"""Robot policies: learned (SB3) and model-based, all with ``predict(obs, deterministic)``."""

from sinrl.policies.lstm import LSTMFeaturesExtractor
from sinrl.policies.scripted import GoalSeekingPolicy
from sinrl.policies.spiking import SIPPOPolicy, SpikingActorCriticPolicy, SpikingFeaturesExtractor

__all__ = ["GoalSeekingPolicy", "LSTMFeaturesExtractor", "SIPPOPolicy", "SpikingActorCriticPolicy",
           "SpikingFeaturesExtractor"]
