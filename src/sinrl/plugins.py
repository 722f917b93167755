"""Third-party extensions through Python entry points (the way pytest and Gymnasium find
plug-ins): an installed package declares an entry point in one of sinrl's groups
(:data:`GROUPS`: ``sinrl.approaches``, ``sinrl.scenarios``, ...) and sinrl loads them all once
per process by :func:`load`, which ``import sinrl`` calls last, when every registry is complete
and every module a plug-in imports (``sinrl.train``, ``sinrl.sim``) is fully initialized
(``docs/extending.md``). A plug-in that fails to load is a :class:`PluginWarning` naming it,
never a failed ``import sinrl``: one broken package must not take every command down.
"""

from __future__ import annotations

import importlib.metadata
import warnings
from collections.abc import Callable
from dataclasses import dataclass, field


class PluginWarning(UserWarning):
    """A plug-in failed to load (it is skipped; the message names it and says why)."""


@dataclass
class Group:
    """One entry-point group: what its entry points make and how it is registered."""

    kind: type
    register: Callable[[object], object]
    loaded: set[str] = field(default_factory=set)


#: entry-point group -> :class:`Group`, declared by each registry's module at import
GROUPS: dict[str, Group] = {}


def declare(group: str, kind: type, register: Callable[[object], object]) -> Group:
    """Declare the entry-point ``group`` of a registry (its entries are instances of ``kind``,
    added by ``register``); loading waits for :func:`load`."""
    return GROUPS.setdefault(group, Group(kind, register))


def load(group: str | None = None) -> list[str]:
    """Load the entry points of every declared group (or of ``group``) not loaded yet;
    returns the names loaded now. Each failure is a :class:`PluginWarning`."""
    names: list[str] = []
    done: set[str] = set()
    while True:  # a plug-in may import a module that declares another group
        pending = [g for g in GROUPS if g not in done and group in (None, g)]
        if not pending:
            return names
        for name in pending:
            done.add(name)
            spec = GROUPS[name]
            names += load_entry_points(name, spec.loaded, spec.kind, spec.register)


def load_entry_points(group: str, loaded: set[str], kind: type,
                      register: Callable[[object], object]) -> list[str]:
    """Load every entry point of ``group`` not in ``loaded`` (updated in place, failures
    included: each is tried once); returns the names loaded now.

    An entry point names a module (its import registers what it brings) or a callable
    returning an instance of ``kind``, which ``register`` then adds. A plug-in that fails
    to load is a :class:`PluginWarning` naming it, the group and the error.
    """
    names = []
    for entry in importlib.metadata.entry_points(group=group):
        if entry.name in loaded:
            continue
        loaded.add(entry.name)
        try:
            target = entry.load()
            if callable(target) and not isinstance(target, type):
                made = target()
                if isinstance(made, kind):
                    register(made)
        except Exception as err:  # noqa: BLE001  (a broken plug-in is skipped, named)
            warnings.warn(f"sinrl plug-in {entry.name!r} ({entry.value}, entry-point group "
                          f"{group}) failed to load and is skipped: "
                          f"{type(err).__name__}: {err}", PluginWarning, stacklevel=2)
            continue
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
