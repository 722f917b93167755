"""SINRL: socially integrated robot navigation in crowds with spiking neural networks."""

from sinrl.envs import ENV_IDS, make_vec_env, register_envs

__version__ = "0.1.0"

register_envs()


def load_policy(directory):
    """Rebuild a trained policy saved by ``sinrl train`` (see :mod:`sinrl.train.io`)."""
    from sinrl.train.io import load_policy as _load

    return _load(directory)


__all__ = ["ENV_IDS", "__version__", "load_policy", "make_vec_env", "register_envs"]
