"""Random numbers per sub-environment and episode, drawn for the whole batch at once.

A draw is a hash (splitmix64) of (seed, row, episode, draw index), so a row's episodes depend on nothing
but its own index and how many episodes it has started: resetting some rows leaves the others' futures
alone, and a partial reset gives a row what a full reset would (the environment contract's partial
resets and seeding). No generator object per sub-environment.

>>> rows, episodes = np.array([0, 1]), np.array([1, 1])
>>> a = uniform(7, rows, episodes, 3)
>>> a.shape, bool(((0 <= a) & (a < 1)).all()), bool((a == uniform(7, rows, episodes, 3)).all())
((2, 3), True, True)
"""

from __future__ import annotations

import secrets

import numpy as np

_GOLDEN = np.uint64(0x9E3779B97F4A7C15)
_MIX1 = np.uint64(0xBF58476D1CE4E5B9)
_MIX2 = np.uint64(0x94D049BB133111EB)


def _splitmix(x: np.ndarray) -> np.ndarray:
    x = x + _GOLDEN
    x = (x ^ (x >> np.uint64(30))) * _MIX1
    x = (x ^ (x >> np.uint64(27))) * _MIX2
    return x ^ (x >> np.uint64(31))


def uniform(seed: int, rows: np.ndarray, episodes: np.ndarray, draws: int) -> np.ndarray:
    """``[len(rows), draws]`` floats in [0, 1): the draws of each row's current episode."""
    with np.errstate(over="ignore"):
        key = _splitmix(np.full(len(rows), seed % 2**64, dtype=np.uint64))
        key = _splitmix(key ^ rows.astype(np.uint64))
        key = _splitmix(key ^ episodes.astype(np.uint64))
        bits = _splitmix(key[:, None] ^ np.arange(1, draws + 1, dtype=np.uint64)[None, :])
    return (bits >> np.uint64(11)).astype(np.float64) / float(2**53)


def fresh_seed() -> int:
    """A seed from the operating system, for an environment made without one."""
    return secrets.randbits(63)
