"""Fluents of the corridor: ``at_<colour>`` (the agent stands on a cell of that colour), ``at_end``."""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np

from rbp_example.env import COLOURS, Corridor
from rbplatform.vocabulary import Vocabulary

ATOMS = {f"at_{c}": (f"{c} cell", c) for c in COLOURS} | {"at_end": ("end", "last cell", "exit")}


class CorridorFluents:
    """Grounds ``at_<colour>`` and ``at_end`` on a :class:`Corridor`.

    >>> CorridorFluents(["at_red"]).reset(Corridor(length=4)).tolist()
    [True]
    """

    def __init__(self, atoms: Sequence[str]):
        self.vocabulary().check(atoms)
        self.atoms = tuple(atoms)

    @staticmethod
    def vocabulary() -> Vocabulary:
        return Vocabulary.from_mapping(ATOMS, name="the corridor fluents")

    def _read(self, corridor: Corridor) -> np.ndarray:
        here = corridor.colour(corridor.position)
        at_end = corridor.position == corridor.length - 1
        return np.array([a == f"at_{here}" or (a == "at_end" and at_end) for a in self.atoms], dtype=bool)

    def reset(self, env: Corridor) -> np.ndarray:
        return self._read(env)

    def step(self, env: Corridor, action: int) -> np.ndarray:
        return self._read(env)
