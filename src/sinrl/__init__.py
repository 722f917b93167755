"""SINRL: socially integrated robot navigation in crowds with spiking neural networks."""

from sinrl.envs import ENV_IDS, make_vec_env, register_envs

__version__ = "0.1.0"

register_envs()

__all__ = ["ENV_IDS", "__version__", "make_vec_env", "register_envs"]
