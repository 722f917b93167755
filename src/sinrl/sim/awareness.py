"""How much each human yields to the robot: the per-human awareness ``c_i``.

With every human fully reciprocal toward the robot (ORCA's usual half-and-half share of the
avoidance) a robot that ignores humans reaches every goal, so nothing social can be learned
(measured: ``docs/awareness.md``). Each human therefore draws, per episode, a hidden share
``c_i`` of the avoidance between itself and the robot:

* ``c_i = 0.5``: reciprocal ORCA (both sides take half), the simulator before awareness;
* ``c_i = 0``: the robot is invisible to that human (no ORCA half-plane, no proxemic zone kept
  from it; no social-force repulsion);
* in between: an ORCA half-plane toward the robot with responsibility ``c_i`` (the human takes
  that share of the avoidance) and the proxemic zone kept from the robot scaled by
  ``c_i / 0.5``; the social force of the robot is scaled by ``c_i / 0.5``;
* up to ``1``: the human takes all of the avoidance (and keeps twice its zone).

Why the zone scales too (measured, ``docs/awareness.md``): ORCA re-plans every step, so any
share ``c_i > 0`` converges to the same full avoidance of a robot that does not react; with
the responsibility alone, the gap a human leaves to a straight-driving robot does not grow
with ``c_i`` (0.50 m at 0.05, 0.40 m at 0.5, mean over 64 circle_crossing episodes).

Human-human pairs always stay at 0.5. The robot never observes ``c_i``; it must infer it from
how a human moves, as it infers the proxemic radius.

A distribution of ``c_i`` is an :class:`AwarenessMix`: each human is blind (``c_i = 0``) with
probability ``blind``, otherwise ``c_i ~ U[low, high]``. :data:`AWARENESS_PRESETS` names the
ones the project uses; ``mixed`` is the default, calibrated in ``docs/awareness.md``.
"""

from __future__ import annotations

from dataclasses import asdict, dataclass
from typing import Any

import numpy as np

from sinrl.configs import check_types, from_mapping

#: the responsibility of a reciprocal ORCA pair (and of every human-human pair)
RECIPROCAL = 0.5
#: the largest share a human may take (all of the avoidance)
MAX_AWARENESS = 1.0


@dataclass(frozen=True)
class AwarenessMix:
    """Per-episode distribution of a human's awareness ``c_i`` of the robot.

    Attributes:
        blind: probability that a human does not see the robot at all (``c_i = 0``).
        low, high: otherwise ``c_i ~ U[low, high]`` (``low == high``: a constant).
    """

    blind: float = 0.0
    low: float = RECIPROCAL
    high: float = RECIPROCAL

    def __post_init__(self) -> None:
        check_types(self, "awareness")
        for name in ("blind", "low", "high"):
            value = getattr(self, name)
            top = 1.0 if name == "blind" else MAX_AWARENESS
            if not 0.0 <= value <= top:
                raise ValueError(f"awareness.{name} must be a number in [0, {top}], "
                                 f"got {value!r}")
        if self.low > self.high:
            raise ValueError(f"awareness needs low <= high, got low={self.low!r}, "
                             f"high={self.high!r}")

    @property
    def constant(self) -> float | None:
        """The value every human gets when the mix draws nothing at random, else ``None``."""
        if self.blind >= 1.0:
            return 0.0
        if self.blind <= 0.0 and self.low == self.high:
            return float(self.low)
        return None

    def sample(self, rng: np.random.Generator, n: int) -> np.ndarray:
        """``(n,)`` awareness values drawn from ``rng`` (no draw at all for a constant mix,
        so a constant preset leaves every other random draw of the episode unchanged)."""
        value = self.constant
        if value is not None:
            return np.full(n, value)
        u = rng.random(2 * n)
        share = self.low + (self.high - self.low) * u[n:]
        return np.where(u[:n] < self.blind, 0.0, share)

    def describe(self) -> str:
        """A short human-readable form, e.g. ``40 % blind, else U[0.1, 0.5]``."""
        value = self.constant
        if value is not None:
            return f"all {value:g}"
        rest = f"{self.low:g}" if self.low == self.high else f"U[{self.low:g}, {self.high:g}]"
        return f"{100 * self.blind:g} % blind, else {rest}" if self.blind else rest

    def to_dict(self) -> dict[str, float]:
        return asdict(self)


def blend(start: AwarenessMix, end: AwarenessMix, t: float) -> AwarenessMix:
    """The mix a fraction ``t`` in ``[0, 1]`` of the way from ``start`` to ``end`` (every
    parameter linearly): a curriculum from yielding humans toward the target crowd."""
    t = min(max(float(t), 0.0), 1.0)
    return AwarenessMix(*(a + t * (b - a) for a, b in (
        (start.blind, end.blind), (start.low, end.low), (start.high, end.high))))


#: the named distributions; ``mixed`` (the default) is calibrated in ``docs/awareness.md``
AWARENESS_PRESETS: dict[str, AwarenessMix] = {
    "courteous": AwarenessMix(0.0, RECIPROCAL, RECIPROCAL),
    "mixed": AwarenessMix(0.4, 0.0, RECIPROCAL),
    "invisible": AwarenessMix(1.0, 0.0, 0.0),
}
#: the presets of every robustness table, from the most to the least yielding crowd
ROBUSTNESS_PRESETS = ("courteous", "mixed", "invisible")


def resolve_awareness(spec: str | AwarenessMix | dict[str, Any]) -> AwarenessMix:
    """The :class:`AwarenessMix` of a preset name, a mix, or a ``{"blind", "low", "high"}``
    mapping.

    Raises:
        ValueError: an unknown preset name (the message lists the valid ones) or a bad mix.
    """
    if isinstance(spec, AwarenessMix):
        return spec
    if isinstance(spec, str):
        if spec not in AWARENESS_PRESETS:
            raise ValueError(f"unknown awareness preset {spec!r}; valid presets: "
                             f"{', '.join(AWARENESS_PRESETS)} (or a mapping with keys "
                             "blind, low, high)")
        return AWARENESS_PRESETS[spec]
    if isinstance(spec, dict):
        return from_mapping(AwarenessMix, spec, "awareness")
    raise ValueError(f"awareness must be a preset name ({', '.join(AWARENESS_PRESETS)}) or a "
                     f"mapping with keys blind, low, high; got {spec!r}")
