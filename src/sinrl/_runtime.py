"""Process settings that ``sinrl`` makes when it is imported, each unless the user's
environment already makes it (``docs/threads.md``).

* ``OMP_WAIT_POLICY=PASSIVE``: OpenMP threads that wait sleep instead of spinning. It must be
  set before numba's and torch's OpenMP runtimes load, which read it once. Beside a busy
  process a run kept 81-86 % of its speed spinning, 104-122 % sleeping; alone one thread is
  as fast either way.
* glibc's allocator keeps freed memory (``mallopt``: ``M_MMAP_THRESHOLD`` 32 MiB,
  ``M_TRIM_THRESHOLD`` 256 MiB). A PPO minibatch allocates dozens of buffers of about a
  megabyte; with glibc's adaptive defaults many were fresh ``mmap`` regions, and touching
  their pages cost ~700-1,000 page faults per minibatch (10-20 % of an update on one thread,
  measured). Settings of the user's own (``MALLOC_*_`` variables, ``GLIBC_TUNABLES``) win.
"""

from __future__ import annotations

import ctypes
import ctypes.util
import os
import sys

M_TRIM_THRESHOLD, M_MMAP_THRESHOLD = -1, -3  # glibc's mallopt parameters (malloc.h)
MMAP_THRESHOLD = 32 * 2**20  # glibc's largest allowed value
TRIM_THRESHOLD = 256 * 2**20
_USER_MALLOC = ("MALLOC_MMAP_THRESHOLD_", "MALLOC_TRIM_THRESHOLD_", "MALLOC_TOP_PAD_",
                "MALLOC_MMAP_MAX_")


def user_sets_malloc(environ: os._Environ | dict[str, str] = os.environ) -> bool:
    """Whether the environment tunes glibc's allocator itself."""
    return (any(name in environ for name in _USER_MALLOC)
            or "glibc.malloc." in environ.get("GLIBC_TUNABLES", ""))


def keep_freed_memory() -> bool:
    """Apply the allocator settings above; ``False`` where it is not glibc or the user
    tunes it."""
    if not sys.platform.startswith("linux") or user_sets_malloc():
        return False
    try:
        libc = ctypes.CDLL(ctypes.util.find_library("c") or "libc.so.6")
        mallopt = libc.mallopt
    except (OSError, AttributeError):  # not glibc (musl has no mallopt)
        return False
    return bool(mallopt(M_MMAP_THRESHOLD, MMAP_THRESHOLD)) and bool(
        mallopt(M_TRIM_THRESHOLD, TRIM_THRESHOLD))


def configure_process() -> None:
    """The settings above, once, at import."""
    os.environ.setdefault("OMP_WAIT_POLICY", "PASSIVE")
    keep_freed_memory()
