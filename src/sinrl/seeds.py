"""The one seed scheme of the project: which environment seeds each phase of a run uses.

A run (or an evaluation) has a seed ``k``; its batched env ``e`` is seeded
``phase offset + k * STRIDE + e`` (SB3's convention: env ``e`` of a batch seeded ``s``
replays a single env seeded ``s + e``). The phases' ranges are disjoint, so no evaluation
episode was ever a training, imitation or validation episode (``docs/decisions.md``,
Seeding).
"""

from __future__ import annotations

import numpy as np

#: seeds of one run's envs are ``k * STRIDE + e``: up to 10,000 envs per batch stay disjoint
STRIDE = 10_000
TRAIN_OFFSET = 0
TUNE_OFFSET = 300_000_000
VALIDATION_OFFSET = 500_000_000
IMITATION_OFFSET = 700_000_000
EVAL_OFFSET = 1_000_000_000


def train_seed(seed: int) -> int:
    """The first training env's seed of run seed ``seed``."""
    return TRAIN_OFFSET + seed * STRIDE


def validation_seed(seed: int) -> int:
    """The first validation env's seed (SARL's model selection) of run seed ``seed``."""
    return VALIDATION_OFFSET + seed * STRIDE


def tune_seed(seed: int = 0) -> int:
    """The first env's seed of ``sinrl tune``'s scoring episodes (the same for every trial,
    disjoint from training, validation, imitation and evaluation)."""
    return TUNE_OFFSET + seed * STRIDE


def imitation_seed(seed: int) -> int:
    """The first env's seed of the imitation episodes (initial policy) of run seed ``seed``."""
    return IMITATION_OFFSET + seed * STRIDE


def eval_seed(seed: int) -> int:
    """The first env's seed of evaluation seed ``seed`` (``sinrl eval --seed``)."""
    return EVAL_OFFSET + seed * STRIDE


def episode_seed(seed: int, episode: int) -> np.random.SeedSequence:
    """The generator seed of evaluation episode ``episode`` of evaluation seed ``seed``:
    the same episode whichever environment of however large a batch runs it."""
    return np.random.SeedSequence((EVAL_OFFSET, seed, episode))


def resumed_seed(seed: int, steps: int) -> int:
    """Training envs' seed after ``steps`` steps of a resumed run: fresh episodes (the envs'
    states are not checkpointed)."""
    return train_seed(seed) + 1 + steps
