"""One validation path for every configuration dataclass of the project.

Every config (``SimConfig``, ``ObservationConfig``, ``RewardConfig``, ``PPOConfig``, ...) is a
frozen dataclass that calls :func:`check_types` first in its ``__post_init__``, and is built
from JSON by :func:`from_mapping`. Together they refuse, with a ``ValueError`` that names the
section, the key, the value and what is valid:

* an unknown key (the valid ones are listed) and a section that is not a mapping;
* a value of the wrong JSON type for its field's annotation: a bool is not a number, a float
  is not an int (``n_steps: 256.0``), a string is not a bool (``respawn: "yes"``), a list is
  not a section.

Numpy integers count as ints and floats; an int is a valid float; a list is a valid tuple (it
becomes one). Ranges and choices stay in each class's own ``__post_init__``.

Written here rather than with pydantic: the configs stay plain frozen dataclasses (saved
with ``asdict``, compared with ``==``), and the checks need only the handful of JSON types the
configs use.
"""

from __future__ import annotations

import math
import numbers
import types
import typing
from collections.abc import Mapping
from dataclasses import MISSING, fields, is_dataclass
from functools import cache
from typing import Any

import numpy as np


@cache
def _hints(cls: type) -> dict[str, Any]:
    return typing.get_type_hints(cls)


def _is_tuple(tp: Any) -> bool:
    return typing.get_origin(tp) is tuple


def _options(tp: Any) -> tuple[Any, ...]:
    """The members of a union annotation, or the annotation alone."""
    if typing.get_origin(tp) in (typing.Union, types.UnionType):
        return typing.get_args(tp)
    return (tp,)


def fits(value: Any, tp: Any) -> bool:
    """Whether ``value`` is a valid value of annotation ``tp`` (the rules of the module)."""
    if tp is Any:
        return True
    if len(_options(tp)) > 1:
        return any(fits(value, option) for option in _options(tp))
    if tp is type(None):
        return value is None
    if tp is bool:
        return isinstance(value, bool | np.bool_)
    if tp is int:
        return isinstance(value, int | np.integer) and not isinstance(value, bool)
    if tp is float:
        return isinstance(value, int | float | np.integer | np.floating) and not isinstance(
            value, bool)
    if _is_tuple(tp):
        args = typing.get_args(tp)
        if not isinstance(value, tuple | list):
            return False
        if len(args) == 2 and args[1] is Ellipsis:
            return all(fits(v, args[0]) for v in value)
        return len(value) == len(args) and all(fits(v, a) for v, a in zip(value, args,
                                                                           strict=True))
    origin = typing.get_origin(tp) or tp
    return isinstance(value, origin)


def describe(tp: Any) -> str:
    """A short name of what an annotation accepts, for error messages."""
    if len(_options(tp)) > 1:
        return " or ".join(describe(option) for option in _options(tp))
    names = {bool: "true or false", int: "an integer", float: "a number", str: "a string",
             type(None): "null", dict: "an object"}
    if tp in names:
        return names[tp]
    if _is_tuple(tp):
        args = typing.get_args(tp)
        plural = {int: "integers", float: "numbers", str: "strings", bool: "booleans"}
        inner = plural.get(args[0], describe(args[0]))
        return f"a list of {inner}" if args[-1] is Ellipsis else f"a list of {len(args)} {inner}"
    if is_dataclass(tp):
        return f"an object of {tp.__name__} settings"
    origin = typing.get_origin(tp) or tp
    return names.get(origin, getattr(origin, "__name__", str(origin)))


def check_types(config: Any, section: str) -> None:
    """Refuse a field of dataclass instance ``config`` whose value does not fit its
    annotation; lists given for tuple fields become tuples (in place, frozen or not)."""
    for f in fields(config):
        tp, value = _hints(type(config))[f.name], getattr(config, f.name)
        if not fits(value, tp):
            raise ValueError(f"{section}.{f.name} must be {describe(tp)}, got {value!r}")
        if isinstance(value, list) and any(_is_tuple(t) for t in _options(tp)):
            object.__setattr__(config, f.name, tuple(value))


def check_mapping(data: Any, section: str) -> Mapping:
    """``data`` when it is a mapping (a JSON object), else a ``ValueError``."""
    if not isinstance(data, Mapping):
        raise ValueError(f"{section} must be an object of settings (a JSON mapping), got "
                         f"{type(data).__name__} {_short(data)}")
    return data


def check_keys(data: Any, valid: typing.Iterable[str], section: str) -> None:
    """Refuse ``data`` unless it is a mapping whose keys are all in ``valid``."""
    check_mapping(data, section)
    unknown = sorted(set(data) - set(valid))
    if unknown:
        raise ValueError(f"unknown {section} setting(s) {', '.join(map(repr, unknown))}; "
                         f"valid: {', '.join(sorted(valid))}")


def from_mapping(cls: type, data: Any, section: str) -> Any:
    """An instance of dataclass ``cls`` from a JSON mapping ``data``; fields annotated with a
    dataclass (or a union holding one) are built from nested mappings the same way."""
    check_keys(data, [f.name for f in fields(cls)], section)
    required = [f.name for f in fields(cls) if f.default is MISSING
                and f.default_factory is MISSING]
    missing = [name for name in required if name not in data]
    if missing:
        raise ValueError(f"{section} lacks the setting(s) {', '.join(missing)}; it needs "
                         f"{', '.join(required)} (and may set "
                         f"{', '.join(f.name for f in fields(cls) if f.name not in required)})")
    values = dict(data)
    for name, value in values.items():
        nested = [t for t in _options(_hints(cls)[name]) if is_dataclass(t)]
        if nested and isinstance(value, Mapping):
            where = f"{section}.{name}"
            try:
                values[name] = from_mapping(nested[0], value, where)
            except ValueError as err:  # name the section the bad value sits in
                if where in str(err):
                    raise
                raise ValueError(f"{where}: {err}") from err
    return cls(**values)


def check_choice(name: str, value: str, choices: tuple[str, ...]) -> None:
    """Raise ``ValueError`` if ``value`` is not one of ``choices``."""
    if value not in choices:
        raise ValueError(f"unknown {name} {value!r}; valid choices: {', '.join(choices)}")


def check_range(name: str, value: float, low: float, high: float = math.inf,
                low_open: bool = False) -> None:
    """Raise ``ValueError`` unless ``value`` is a finite number in ``[low, high]``.

    ``low_open`` makes the lower bound exclusive (``value > low``).
    """
    ok = isinstance(value, numbers.Real) and not isinstance(value, bool) and math.isfinite(value)
    ok = ok and (value > low if low_open else value >= low) and value <= high
    if not ok:
        bracket = "(" if low_open else "["
        raise ValueError(f"{name} must be in {bracket}{low}, {high}], got {value!r}")


#: seeds are integers in ``[0, MAX_SEED)`` everywhere (training, evaluation, rendering, reports)
MAX_SEED = 2**31


def check_seed(seed: int, name: str = "seed") -> int:
    """``seed`` when it is an integer in ``[0, MAX_SEED)``, else a ``ValueError``."""
    if isinstance(seed, bool) or not isinstance(seed, numbers.Integral) or not (
            0 <= seed < MAX_SEED):
        raise ValueError(f"{name} must be an integer in [0, {MAX_SEED}), got {seed!r}")
    return int(seed)


def check_interval(name: str, interval: tuple[float, float], low: float = 0.0) -> None:
    """Raise ``ValueError`` unless ``interval`` is ``(a, b)`` with ``low <= a <= b``."""
    a, b = interval
    check_range(f"{name}[0]", a, low)
    check_range(f"{name}[1]", b, low)
    if a > b:
        raise ValueError(f"{name} must be (low, high) with low <= high, got {interval!r}")


def _short(value: Any, limit: int = 60) -> str:
    text = repr(value)
    return text if len(text) <= limit else text[: limit - 3] + "..."
