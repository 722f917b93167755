"""SINRL: socially integrated robot navigation in crowds with spiking neural networks."""

from sinrl._runtime import configure_process

# before numba's and torch's OpenMP runtimes load: sleeping OpenMP waits, an allocator that
# keeps freed memory (sinrl/_runtime.py, docs/threads.md)
configure_process()

from sinrl import plugins  # noqa: E402
from sinrl._version import __version__  # noqa: E402
from sinrl.envs import ENV_IDS, make_vec_env, register_envs  # noqa: E402
from sinrl.train.approaches import load_policy  # noqa: E402
from sinrl.train.io import save_policy  # noqa: E402

# last: every registry is complete and every module a plug-in imports is initialized
plugins.load()
register_envs()

__all__ = ["ENV_IDS", "__version__", "load_policy", "make_vec_env", "register_envs",
           "save_policy"]
