"""Third-party extensions through Python entry points (the way pytest and Gymnasium find
plug-ins): an installed package declares an entry point in one of sinrl's groups
(``sinrl.approaches``, ``sinrl.scenarios``) and sinrl loads it once per process, before the
CLI builds its choices (``docs/extending.md``)."""

from __future__ import annotations

import importlib.metadata
from collections.abc import Callable


def load_entry_points(group: str, loaded: set[str], kind: type,
                      register: Callable[[object], object]) -> list[str]:
    """Load every entry point of ``group`` not in ``loaded`` (updated in place); returns
    the names loaded now.

    An entry point names a module (its import registers what it brings) or a callable
    returning an instance of ``kind``, which ``register`` then adds. A plug-in that fails to
    load is a ``RuntimeError`` naming it and the group.
    """
    names = []
    for entry in importlib.metadata.entry_points(group=group):
        if entry.name in loaded:
            continue
        try:
            target = entry.load()
            if callable(target) and not isinstance(target, type):
                made = target()
                if isinstance(made, kind):
                    register(made)
        except Exception as err:  # a broken plug-in must say which one it is
            raise RuntimeError(f"sinrl plug-in {entry.name!r} ({entry.value}, entry-point group "
                               f"{group}) failed to load: {err}") from err
        loaded.add(entry.name)
        names.append(entry.name)
    return names


def add_entry(registry: dict, entry: object, kind: type, what: str,
              replace_entry: bool = False) -> object:
    """Add ``entry`` (an instance of ``kind`` with a ``name``) to ``registry``; a wrong type
    is a ``TypeError``, a name already there a ``ValueError`` unless ``replace_entry``."""
    if not isinstance(entry, kind):
        raise TypeError(f"register takes a {kind.__name__}, got {type(entry).__name__}")
    if entry.name in registry and not replace_entry:
        raise ValueError(f"{what} {entry.name!r} is already registered")
    registry[entry.name] = entry
    return entry


def get_entry(registry: dict, name: str, what: str) -> object:
    """``registry[name]``; an unknown name is a ``ValueError`` listing the valid ones."""
    try:
        return registry[name]
    except (KeyError, TypeError):
        raise ValueError(f"unknown {what} {name!r}; valid choices: "
                         f"{', '.join(registry)}") from None
