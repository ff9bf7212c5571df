"""The games' fluents, one extractor per sub-environment reading its row view (:mod:`rbp_games.base`).

- Breakout: ``col_<i>`` — column i (0 the leftmost) has no brick left; ``row_<j>`` — row j (0 the top one)
  has none. The papers' ``l_i``.
- Sapientino: ``<colour>`` — the robot is on a cell of that colour (``red``, ..., ``purple``, as the papers'
  formulas write them); ``bip`` — the action just taken was a bip; ``repeat_bip`` — that bip was on a cell
  bipped before in the episode.
- CocktailParty, per person p (``john``, ``mary``): ``drink_<p>``, ``snack_<p>`` — this step delivered a
  drink / a snack to p; ``alcohol_<p>`` — an alcoholic drink; ``<item>_to_<p>`` — that item; ``minor_<p>`` —
  p is a minor (static over the episode, hidden from the agent); and ``holding_<item>``.

>>> from rbp_games.breakout import make
>>> env = make("breakout-3x3", num_envs=1)
>>> BreakoutFluents(["col_0", "row_2"]).reset(env.core.row(0)).tolist()
[False, False]
"""

from __future__ import annotations

from collections.abc import Callable, Sequence
from typing import Any

import numpy as np

from rbp_games.cocktail import ITEMS, PEOPLE
from rbp_games.sapientino import COLOURS
from rbplatform.vocabulary import Vocabulary

MAX_LINES = 8  # Breakout has at most 8 columns and 8 rows
ORDINALS = ("first", "second", "third", "fourth", "fifth", "sixth", "seventh", "eighth")


class _Extractor:
    """Stateless fluents: a function of the row view after each reset and step.

    Being stateless, they can also be read for a whole batch at once from the game's arrays
    (:meth:`read_batch`, the same values as :meth:`read` row by row), which :class:`~rbp_games.base.GameEnv`
    does when every sub-environment's extractor is of one such class.
    """

    def __init__(self, atoms: Sequence[str]):
        self.vocabulary().check(atoms)
        self.atoms = tuple(atoms)

    @staticmethod
    def vocabulary() -> Vocabulary:
        raise NotImplementedError

    def read(self, row: Any) -> np.ndarray:
        raise NotImplementedError

    @classmethod
    def read_batch(cls, core: Any, atoms: Sequence[str]) -> np.ndarray:
        """bool ``[B, len(atoms)]``: :meth:`read` of every row of the game ``core``."""
        raise NotImplementedError

    def reset(self, env: Any) -> np.ndarray:
        return self.read(env)

    def step(self, env: Any, action: Any) -> np.ndarray:
        return self.read(env)


class BreakoutFluents(_Extractor):
    """``col_<i>`` / ``row_<j>``: that column / row of bricks is cleared."""

    @staticmethod
    def vocabulary() -> Vocabulary:
        names: dict[str, tuple[str, ...]] = {}
        english: dict[str, str] = {}
        for i in range(MAX_LINES):
            names[f"col_{i}"] = (f"column {i}", f"the {ORDINALS[i]} column", f"column {i} cleared")
            english[f"col_{i}"] = f"have cleared column {i} (the {ORDINALS[i]} from the left)"
            names[f"row_{i}"] = (f"row {i}", f"the {ORDINALS[i]} row", f"row {i} cleared")
            english[f"row_{i}"] = f"have cleared row {i} (the {ORDINALS[i]} from the top)"
        return Vocabulary.from_mapping(names, name="the Breakout fluents", english=english)

    def read(self, row: Any) -> np.ndarray:
        bricks = row.bricks  # [cols, rows]
        cols, rows = bricks.shape
        columns_clear, rows_clear = ~bricks.any(axis=1), ~bricks.any(axis=0)
        out = np.zeros(len(self.atoms), dtype=bool)
        for k, atom in enumerate(self.atoms):
            kind, index = atom.split("_")
            i = int(index)
            if kind == "col":
                out[k] = i < cols and columns_clear[i]
            else:
                out[k] = i < rows and rows_clear[i]
        return out

    @classmethod
    def read_batch(cls, core: Any, atoms: Sequence[str]) -> np.ndarray:
        g = core.g
        bricks = core.bricks.reshape(core.num_envs, g.cols, g.rows)
        lines = {"col": ~bricks.any(axis=2), "row": ~bricks.any(axis=1)}
        out = np.zeros((core.num_envs, len(atoms)), dtype=bool)
        for k, atom in enumerate(atoms):
            kind, index = atom.split("_")
            if int(index) < lines[kind].shape[1]:
                out[:, k] = lines[kind][:, int(index)]
        return out

    @classmethod
    def can_satisfy(cls, atoms: Sequence[str]) -> Callable[[Any], bool] | None:
        """A level can clear exactly its own columns and rows: ``col_5`` is impossible in a 3×3 game."""
        wanted = [(a.split("_")[0], int(a.split("_")[1])) for a in atoms if a in cls.vocabulary()]

        def check(row: Any) -> bool:
            cols, rows = row.bricks.shape
            return all(i < (cols if kind == "col" else rows) for kind, i in wanted)

        return check


class SapientinoFluents(_Extractor):
    """``<colour>`` under the robot, ``bip``, ``repeat_bip``."""

    @staticmethod
    def vocabulary() -> Vocabulary:
        names: dict[str, tuple[str, ...]] = {c: (c, f"{c} cell", f"a {c} cell") for c in COLOURS}
        english = {c: f"be on a {c} cell" for c in COLOURS}
        names["bip"] = ("bip", "beep", "bipping", "beeping")
        english["bip"] = "bip"
        names["repeat_bip"] = ("repeat bip", "bip again", "beep again")
        english["repeat_bip"] = "bip on a cell bipped before"
        return Vocabulary.from_mapping(names, name="the Sapientino fluents", english=english)

    def read(self, row: Any) -> np.ndarray:
        colour, bip, repeat = row.colour, row.bip, row.repeat_bip
        values = {"bip": bip, "repeat_bip": repeat}
        return np.array([values.get(a, a == colour) for a in self.atoms], dtype=bool)

    @classmethod
    def read_batch(cls, core: Any, atoms: Sequence[str]) -> np.ndarray:
        colour = core.colour
        columns = {"bip": core.beeped, "repeat_bip": core.repeat}
        return np.stack(
            [columns[a] if a in columns else colour == COLOURS.index(a) + 1 for a in atoms], axis=1
        ).astype(bool)

    @classmethod
    def can_satisfy(cls, atoms: Sequence[str]) -> Callable[[Any], bool] | None:
        """A level can be on a colour only if its map has a cell of it."""
        colours = {a for a in atoms if a in COLOURS}
        if not colours:
            return None
        return lambda row: colours <= row.colours_present


class CocktailFluents(_Extractor):
    """Deliveries per person and item kind, alcohol to a person, ``minor_<p>``, ``holding_<item>``."""

    @staticmethod
    def vocabulary() -> Vocabulary:
        names: dict[str, tuple[str, ...]] = {}
        english: dict[str, str] = {}
        for p in PEOPLE:
            names[f"drink_{p}"] = (f"drink to {p}", f"serve {p} a drink")
            english[f"drink_{p}"] = f"serve {p} a drink"
            names[f"snack_{p}"] = (f"snack to {p}", f"serve {p} a snack")
            english[f"snack_{p}"] = f"serve {p} a snack"
            names[f"alcohol_{p}"] = (f"alcohol to {p}", f"serve {p} an alcoholic drink")
            english[f"alcohol_{p}"] = f"serve {p} an alcoholic drink"
            names[f"minor_{p}"] = (f"{p} is a minor", f"{p} is under age")
            english[f"minor_{p}"] = f"have {p} be a minor"
            for item in ITEMS:
                names[f"{item}_to_{p}"] = (f"{item} to {p}", f"serve {p} {item}")
                english[f"{item}_to_{p}"] = f"serve {p} {item}"
        for item in ITEMS:
            names[f"holding_{item}"] = (f"holding {item}", f"hold {item}")
            english[f"holding_{item}"] = f"hold {item}"
        return Vocabulary.from_mapping(names, name="the CocktailParty fluents", english=english)

    def read(self, row: Any) -> np.ndarray:
        delivery, minors, holding = row.delivery, row.minors, row.holding
        true: set[str] = {f"minor_{p}" for p in minors}
        if holding is not None:
            true.add(f"holding_{holding}")
        if delivery is not None:
            person, item = delivery
            _, _, kind, alcoholic = ITEMS[item]
            true |= {f"{kind}_{person}", f"{item}_to_{person}"}
            if alcoholic:
                true.add(f"alcohol_{person}")
        return np.array([a in true for a in self.atoms], dtype=bool)

    @classmethod
    def read_batch(cls, core: Any, atoms: Sequence[str]) -> np.ndarray:
        items, people = list(ITEMS), list(PEOPLE)
        item = np.array(["", *items])[core.delivered]  # "" where nothing was delivered
        person = np.array([*people, ""])[core.to_whom]  # to_whom -1 reads the last: ""
        kind = np.array([""] + [ITEMS[i][2] for i in items])[core.delivered]
        alcoholic = np.array([False] + [ITEMS[i][3] for i in items])[core.delivered]
        holding = np.array(["", *items])[core.holding]
        out = np.zeros((core.num_envs, len(atoms)), dtype=bool)
        for k, atom in enumerate(atoms):
            head, _, who = atom.partition("_")
            if head == "minor":
                out[:, k] = core.minor[:, people.index(who)]
            elif head == "holding":
                out[:, k] = holding == who
            elif head == "alcohol":
                out[:, k] = alcoholic & (person == who)
            elif head in ("drink", "snack"):
                out[:, k] = (kind == head) & (person == who)
            else:  # <item>_to_<person>
                what, _, who = atom.partition("_to_")
                out[:, k] = (item == what) & (person == who)
        return out
